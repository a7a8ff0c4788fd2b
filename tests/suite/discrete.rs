//! The N-segment crawler of section 2.2: eq. (11) against the force balance, the ODE
//! integrator against an independent quadrature, rigid motions, tabulated histories, the
//! p = ∞ limit, and convergence to the continuous crawler as N grows.

use peristalsis_dynamics::closed_form::smooth_wave_mean_velocity;
use peristalsis_dynamics::{Crawler, SimulationOptions, Workspace, period_displacement, simulate};
use peristalsis_friction::PModel;
use peristalsis_kinematics::{Fourier, Harmonics, Interpolation, StrainHistory, Tabulated};
use peristalsis_suite::{pmodel, rel, velocity_by_force_balance};
use std::f64::consts::{PI, TAU};

#[test]
fn eq11_matches_the_force_balance() {
    let strain = [0.12, -0.3, 0.25, -0.05, 0.4];
    let rate = [0.7, -1.1, 0.2, 0.9, -0.4];
    for p in [0.0, 0.5, 1.0, 2.0, 7.0, 30.0] {
        for force in [0.0, 0.8] {
            let c = Crawler::new(5, 0.7, pmodel(p), 1.3).unwrap();
            let v = c
                .body_velocity(&strain, &rate, force, &mut Workspace::new(5))
                .unwrap();
            let reference = velocity_by_force_balance(&strain, &rate, 0.7, p, 1.3, force, 1);
            assert!(
                rel(v, reference, 1e-12) < 1e-13,
                "p={p}: {v} vs {reference}"
            );
            // the coefficient form v·ε̇ + qF gives the same number
            let mut coef = [0.0; 5];
            let q = c.velocity_coefficients(&strain, &mut coef).unwrap();
            let v2: f64 = coef.iter().zip(&rate).map(|(a, b)| a * b).sum::<f64>() + q * force;
            assert!(rel(v2, v, 1e-12) < 1e-13);
        }
    }
}

#[test]
fn rigid_motion_does_not_move() {
    // ε ≡ 0, and any constant strain: ε̇ = 0 so ẋ0 = 0 at all times
    for mean in [0.0, 0.2, -0.3] {
        let h = Harmonics::with_mean(vec![mean; 6], vec![0.0; 6], vec![0.0; 6], 1.0).unwrap();
        for p in [0.0, 3.0, f64::INFINITY] {
            let c = Crawler::new(6, 1.0, pmodel(p), 1.0).unwrap();
            let t = simulate(&c, &h, 0.0, 3, &SimulationOptions::default()).unwrap();
            assert!(t.x0.iter().all(|x| *x == 0.0), "p={p} mean={mean}");
        }
    }
}

#[test]
fn neutral_friction_gives_no_net_motion_for_any_gait() {
    let h = Fourier::new(
        vec![0.0, 0.1, -0.1],
        vec![vec![0.2, 0.05], vec![-0.1, 0.0], vec![0.0, 0.1]],
        vec![vec![0.0, 0.1], vec![0.15, -0.05], vec![0.2, 0.0]],
        1.0,
    )
    .unwrap();
    let c = Crawler::new(3, 1.0, pmodel(1.0), 1.0).unwrap();
    let t = simulate(&c, &h, 0.0, 2, &SimulationOptions::default()).unwrap();
    assert!(t.displacement.abs() < 1e-9, "ODE: {}", t.displacement);
    let q = period_displacement(&c, &h, 0.0, 1e-13).unwrap();
    assert!(q.abs() < 1e-14, "quadrature: {q}");
    assert!(
        t.x0.iter().any(|x| x.abs() > 1e-3),
        "the body does oscillate"
    );
}

#[test]
fn ode_integrator_matches_quadrature_over_a_period() {
    for (p, force) in [
        (0.0, 0.0),
        (0.5, 0.2),
        (2.0, 0.0),
        (100.0, -0.1),
        (f64::INFINITY, 0.0),
    ] {
        let h = Harmonics::peristalsis(12, 0.3, TAU / 10.0, 1.0).unwrap();
        let c = Crawler::new(12, 1.0, pmodel(p), 1.0).unwrap();
        let traj = simulate(&c, &h, force, 2, &SimulationOptions::default()).unwrap();
        let q = period_displacement(&c, &h, force, 1e-13).unwrap();
        assert!(
            rel(traj.displacement_per_period, q, 1e-9) < 1e-8,
            "p={p}: {} vs {q}",
            traj.displacement_per_period
        );
        assert!(rel(traj.displacement, 2.0 * q, 1e-9) < 1e-8);
    }
}

#[test]
fn tighter_tolerance_does_not_change_the_reported_digits() {
    let h = Harmonics::peristalsis(20, 0.3, TAU / 10.0, 1.0).unwrap();
    let c = Crawler::new(20, 1.0, pmodel(100.0), 1.0).unwrap();
    let a = simulate(&c, &h, 0.0, 1, &SimulationOptions::default()).unwrap();
    let b = simulate(
        &c,
        &h,
        0.0,
        1,
        &SimulationOptions {
            rtol: 1e-12,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(rel(a.displacement, b.displacement, 1e-9) < 1e-9);
}

#[test]
fn infinite_p_is_the_limit_of_large_p() {
    let h = Harmonics::peristalsis(8, 0.3, TAU / 5.0, 1.0).unwrap();
    let dinf = period_displacement(
        &Crawler::new(8, 1.0, PModel::free_slip_perfect_grip(), 1.0).unwrap(),
        &h,
        0.0,
        1e-12,
    )
    .unwrap();
    let mut prev = f64::INFINITY;
    for p in [1e2, 1e3, 1e4] {
        let d = period_displacement(
            &Crawler::new(8, 1.0, pmodel(p), 1.0).unwrap(),
            &h,
            0.0,
            1e-12,
        )
        .unwrap();
        let err = (d - dinf).abs();
        assert!(err < prev, "p={p}");
        prev = err;
    }
    assert!(prev < 1e-3 * dinf.abs(), "{prev} vs {dinf}");
}

#[test]
fn tabulated_history_reproduces_the_harmonic_gait() {
    let (n, period) = (6, 1.5);
    let h = Harmonics::peristalsis(n, 0.25, TAU / 6.0, period).unwrap();
    let m = 600;
    let times: Vec<f64> = (0..m).map(|j| j as f64 * period / m as f64).collect();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let rows: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| {
            h.eval(t, &mut e, &mut r);
            e.clone()
        })
        .collect();
    let c = Crawler::new(n, 1.0, pmodel(3.0), 1.0).unwrap();
    let exact = simulate(&c, &h, 0.0, 1, &SimulationOptions::default())
        .unwrap()
        .displacement;
    let spline = Tabulated::new(
        times.clone(),
        rows.clone(),
        period,
        Interpolation::CubicSpline,
    )
    .unwrap();
    let ds = simulate(&c, &spline, 0.0, 1, &SimulationOptions::default())
        .unwrap()
        .displacement;
    assert!(rel(ds, exact, 1e-9) < 1e-7, "spline {ds} vs {exact}");
    let linear = Tabulated::new(times, rows, period, Interpolation::Linear).unwrap();
    let dl = simulate(&c, &linear, 0.0, 1, &SimulationOptions::default())
        .unwrap()
        .displacement;
    let dq = period_displacement(&c, &linear, 0.0, 1e-12).unwrap();
    // 600 kinks per period: the ODE's global error is ~100× its per-step tolerance
    assert!(
        rel(dl, dq, 1e-9) < 1e-7,
        "linear: ODE {dl} vs quadrature {dq}"
    );
    let tight = SimulationOptions {
        rtol: 1e-12,
        ..Default::default()
    };
    let dl = simulate(&c, &linear, 0.0, 1, &tight).unwrap().displacement;
    assert!(
        rel(dl, dq, 1e-9) < 1e-9,
        "linear, rtol 1e-12: ODE {dl} vs quadrature {dq}"
    );
    assert!(rel(dl, exact, 1e-9) < 1e-4, "linear {dl} vs {exact}");
}

/// Discrete crawler with N segments of length L/N sampling the smooth wave at the segment
/// midpoints: `ε_n(t) = ε₀ cos(2π(Y_n − ct)/L) = ε₀ sin(ωt + π/2 − 2πY_n/L)`.
fn discrete_smooth_wave_velocity(n: usize, p: f64) -> f64 {
    let (eps0, c, l) = (0.6, 1.5, 1.0);
    let period = l / c;
    let phase = (0..n)
        .map(|k| PI / 2.0 - TAU * (k as f64 + 0.5) / n as f64)
        .collect();
    let h = Harmonics::new(vec![eps0; n], phase, period).unwrap();
    let crawler = Crawler::new(n, l / n as f64, pmodel(p), 1.0).unwrap();
    period_displacement(&crawler, &h, 0.0, 1e-14).unwrap() / period
}

#[test]
fn discrete_converges_to_continuous_at_second_order() {
    for p in [0.0, 3.0] {
        let exact = smooth_wave_mean_velocity(0.6, 1.5, pmodel(p)).unwrap();
        let ns = [16, 32, 64, 128];
        let errs: Vec<f64> = ns
            .iter()
            .map(|&n| (discrete_smooth_wave_velocity(n, p) - exact).abs())
            .collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (order - 2.0).abs() < 0.1,
                "p={p}: observed order {order} (errors {errs:?})"
            );
        }
    }
}
