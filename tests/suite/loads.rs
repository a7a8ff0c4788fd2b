//! Crawling under a constant load: the load line `Δx0(F) = ∫ v·ε̇ dt + F ∫ q dt` of
//! `dynamics::load_line` against the independent quadrature of eq. (12) at many forces, its
//! stall force against a bracketing root finder (Brent) on that quadrature and against the ODE
//! integrator, and the p = ∞ cases (perfect grip: no finite stall force; free slip: an error).

use peristalsis_dynamics::{
    Crawler, DynamicsError, SimulationOptions, load_line, period_displacement, simulate,
};
use peristalsis_kinematics::{Fourier, Harmonics, StrainHistory};
use peristalsis_suite::{pmodel, rel};

/// Brent's method for a root of `f` in `[a, b]` (`f(a)`, `f(b)` of opposite signs).
fn brent(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, tol: f64) -> f64 {
    let (mut fa, mut fb) = (f(a), f(b));
    assert!(
        fa * fb <= 0.0,
        "not a bracket: f({a}) = {fa}, f({b}) = {fb}"
    );
    if fa.abs() < fb.abs() {
        std::mem::swap(&mut a, &mut b);
        std::mem::swap(&mut fa, &mut fb);
    }
    let (mut c, mut fc, mut d) = (a, fa, b - a);
    let mut bisected = true;
    for _ in 0..200 {
        if fb == 0.0 || (b - a).abs() <= tol {
            return b;
        }
        let mut s = if fa != fc && fb != fc {
            a * fb * fc / ((fa - fb) * (fa - fc))
                + b * fa * fc / ((fb - fa) * (fb - fc))
                + c * fa * fb / ((fc - fa) * (fc - fb))
        } else {
            b - fb * (b - a) / (fb - fa)
        };
        let lo = (3.0 * a + b) / 4.0;
        let between = (s > lo.min(b)) && (s < lo.max(b));
        if !between
            || (bisected && (s - b).abs() >= (b - c).abs() / 2.0)
            || (!bisected && (s - b).abs() >= (c - d).abs() / 2.0)
        {
            s = 0.5 * (a + b);
            bisected = true;
        } else {
            bisected = false;
        }
        let fs = f(s);
        d = c;
        c = b;
        fc = fb;
        if fa * fs < 0.0 {
            b = s;
            fb = fs;
        } else {
            a = s;
            fa = fs;
        }
        if fa.abs() < fb.abs() {
            std::mem::swap(&mut a, &mut b);
            std::mem::swap(&mut fa, &mut fb);
        }
    }
    b
}

fn histories() -> Vec<(f64, Box<dyn StrainHistory>)> {
    vec![
        (
            2.0,
            Box::new(Harmonics::peristalsis(12, 0.3, 0.6, 1.0).unwrap()) as Box<dyn StrainHistory>,
        ),
        (
            0.4,
            Box::new(Harmonics::peristalsis(7, 0.5, -1.1, 2.0).unwrap()),
        ),
        (
            40.0,
            Box::new(
                Fourier::new(
                    vec![0.0; 3],
                    vec![vec![0.1, 0.02], vec![-0.05, 0.03], vec![0.0, -0.04]],
                    vec![vec![0.0, 0.01], vec![0.08, 0.0], vec![0.12, 0.02]],
                    1.5,
                )
                .unwrap(),
            ),
        ),
    ]
}

#[test]
fn displacement_is_affine_in_the_force_and_the_stall_force_is_its_root() {
    for (p, h) in histories() {
        let crawler = Crawler::new(h.segments(), 0.8, pmodel(p), 1.7).unwrap();
        let line = load_line(&crawler, h.as_ref(), 1e-13).unwrap();
        assert!(line.compliance > 0.0);
        let stall = line.stall_force().unwrap();
        let scale = line.free_displacement.abs();
        for f in [-3.0, -0.5, 0.0, 0.7, 2.5, stall] {
            let q = period_displacement(&crawler, h.as_ref(), f, 1e-13).unwrap();
            assert!(
                (q - line.displacement(f)).abs() <= 1e-11 * scale.max(line.compliance * f.abs()),
                "p={p} F={f}: quadrature {q} vs line {}",
                line.displacement(f)
            );
        }
        // the root of the quadrature (bracketing) is the closed form −∫v·ε̇ / ∫q
        let g = |f: f64| period_displacement(&crawler, h.as_ref(), f, 1e-13).unwrap();
        let (a, b) = (stall - 1.0 - stall.abs(), stall + 1.0 + stall.abs());
        let root = brent(&g, a, b, 1e-14 * (1.0 + stall.abs()));
        assert!(
            rel(root, stall, 1e-300) <= 1e-9,
            "p={p}: Brent {root} vs {stall}"
        );
        // the ODE integrator at the stall force makes no progress
        let traj = simulate(
            &crawler,
            h.as_ref(),
            stall,
            3,
            &SimulationOptions::default(),
        )
        .unwrap();
        assert!(
            traj.displacement_per_period.abs() <= 1e-8 * scale,
            "p={p}: {} per period at the stall force",
            traj.displacement_per_period
        );
    }
}

#[test]
fn p_infinity_perfect_grip_has_no_finite_stall_force_and_free_slip_is_an_error() {
    let h = Harmonics::peristalsis(10, 0.3, 0.6, 1.0).unwrap();
    let crawler = Crawler::new(10, 1.0, pmodel(f64::INFINITY), 1.0).unwrap();
    let line = load_line(&crawler, &h, 1e-12).unwrap();
    assert_eq!(line.compliance, 0.0);
    assert_eq!(line.stall_force(), None);
    // a single extending-and-relaxing segment: at some times nothing is contracted
    let ext = Fourier::new(vec![0.2], vec![vec![0.1]], vec![vec![0.0]], 1.0).unwrap();
    let one = Crawler::new(1, 1.0, pmodel(f64::INFINITY), 1.0).unwrap();
    assert!(matches!(
        load_line(&one, &ext, 1e-12),
        Err(DynamicsError::FreeSlip { .. })
    ));
}
