//! The `p = ∞` (free-slip / perfect-grip) N-segment crawler against references that do not
//! share the library's switch finder: the lowest group read off the strains between switch
//! times found independently (half-angle roots for harmonics, sampling and bisection for
//! Fourier series and splines, linear roots for linear tables), the finite-p law at large p,
//! and the library's own three integrations (interval sums, quadrature, ODE) of one schedule.

use peristalsis_dynamics::{
    Crawler, GripSchedule, SimulationOptions, exact_period_displacement, integrate,
    period_displacement, simulate,
};
use peristalsis_kinematics::{Fourier, Harmonics, Interpolation, StrainHistory, Tabulated};
use peristalsis_suite::{
    grip_displacement_reference, harmonic_pair_roots, pmodel, rel, sampled_pair_roots,
};
use std::f64::consts::{PI, TAU};

/// xorshift64*: reproducible random numbers without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

fn grip(n: usize, length: f64) -> Crawler {
    Crawler::new(n, length, pmodel(f64::INFINITY), 1.0).unwrap()
}

/// The scale of x0 over a period: `L Σ_n max_t |ε_n|`; displacements are compared relative to
/// it (the interval sums add terms of this size, so their rounding is a few ulp of it).
fn scale(length: f64, mean: &[f64], amp: &[f64]) -> f64 {
    length
        * mean
            .iter()
            .zip(amp)
            .map(|(m, a)| m.abs() + a.abs())
            .sum::<f64>()
}

#[test]
fn exact_grip_matches_the_independent_envelope_for_random_harmonics() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    for n in [2usize, 3, 4, 5, 8, 13, 30, 64, 120, 200] {
        for case in 0..3 {
            let length = rng.range(0.1, 2.0);
            let period = rng.range(0.5, 3.0);
            let mean: Vec<f64> = (0..n)
                .map(|_| if case == 2 { rng.range(-0.1, 0.1) } else { 0.0 })
                .collect();
            let amp: Vec<f64> = (0..n).map(|_| rng.range(-0.5, 0.5)).collect();
            let phase: Vec<f64> = (0..n).map(|_| rng.range(0.0, TAU)).collect();
            let h = Harmonics::with_mean(mean.clone(), amp.clone(), phase.clone(), period).unwrap();
            let exact = exact_period_displacement(&grip(n, length), &h, 0.0).unwrap();
            let events = harmonic_pair_roots(&mean, &amp, &phase, period);
            let reference = grip_displacement_reference(&h, length, &events, 0.0);
            let s = scale(length, &mean, &amp);
            assert!(
                (exact - reference).abs() <= 1e-12 * s,
                "N = {n}, case {case}: exact {exact} vs reference {reference} (scale {s})"
            );
        }
    }
}

#[test]
fn ties_of_identical_segments_share_the_grip() {
    // the README's gait at p = ∞: Δφ = 2π/10, so segments n and n + 10 are identical and the
    // lowest set is a tie of 5 at all times
    let (n, length) = (50, 1.0);
    let h = Harmonics::peristalsis(n, 0.3, 0.6283185307179586, 1.0).unwrap();
    let c = grip(n, length);
    let schedule = GripSchedule::new(&h).unwrap();
    for iv in schedule.intervals() {
        assert_eq!(iv.group.len(), 5, "{iv:?}");
        let r = iv.group[0] % 10;
        assert!(iv.group.iter().all(|g| g % 10 == r), "{iv:?}");
    }
    assert_eq!(schedule.intervals().len(), 10);
    let exact = exact_period_displacement(&c, &h, 0.0).unwrap();
    // the reference shares the grip between strains within 1e-12 of the minimum
    let events: Vec<f64> = (0..=20).map(|k| k as f64 / 20.0).collect();
    let amp = vec![0.3; n];
    let phase: Vec<f64> = (1..=n).map(|k| k as f64 * 0.6283185307179586).collect();
    let mut all = harmonic_pair_roots(&vec![0.0; n], &amp, &phase, 1.0);
    all.extend(events);
    let reference = grip_displacement_reference(&h, length, &all, 1e-12);
    assert!(
        rel(exact, reference, 1e-300) <= 1e-12,
        "{exact} vs {reference}"
    );
    // the quadrature and the simulation agree with it, and the CLI's failing case runs
    let quad = period_displacement(&c, &h, 0.0, 1e-13).unwrap();
    assert!(rel(quad, exact, 1e-300) <= 1e-12, "{quad} vs {exact}");
    let traj = simulate(&c, &h, 0.0, 5, &SimulationOptions::default()).unwrap();
    assert!(rel(traj.displacement, 5.0 * exact, 1e-300) <= 1e-14);
    // p > 1 against a wave travelling left (0 < Δφ < π): retrograde, to the right
    assert!(
        exact > 0.0,
        "retrograde motion expected at p = ∞, got {exact}"
    );
}

#[test]
fn the_reported_time_reversal_case_is_exact() {
    // issue 16: the time-reversed gait gave 0.07743325974008507 when switches were sampled;
    // its exact value is the mirror image of the original gait's −0.0774334484631215
    let amp = vec![
        -0.3792664616261517,
        0.0,
        -0.2877167160609798,
        -0.2773520370013308,
    ];
    let phase = vec![
        2.9379455585094716,
        0.0,
        0.3941242461877217,
        2.8345983406937814,
    ];
    let c = grip(4, 0.8);
    let d = |amp: &[f64], phase: &[f64]| {
        let h = Harmonics::new(amp.to_vec(), phase.to_vec(), 1.0).unwrap();
        (
            exact_period_displacement(&c, &h, 0.0).unwrap(),
            period_displacement(&c, &h, 0.0, 1e-13).unwrap(),
            grip_displacement_reference(
                &h,
                0.8,
                &harmonic_pair_roots(&[0.0; 4], amp, phase, 1.0),
                0.0,
            ),
        )
    };
    let reversed: Vec<f64> = phase.iter().map(|f| PI - f).collect();
    let mirrored_a: Vec<f64> = amp.iter().rev().copied().collect();
    let mirrored_p: Vec<f64> = phase.iter().rev().copied().collect();
    let s = scale(0.8, &[0.0; 4], &amp);
    let cases = [
        (d(&amp, &phase), -0.0774334484631215),
        (d(&amp, &reversed), 0.0774334484631215),
        (d(&mirrored_a, &mirrored_p), 0.0774334484631215),
    ];
    for ((exact, quad, reference), expected) in cases {
        for v in [exact, quad, reference] {
            assert!((v - expected).abs() <= 1e-12 * s, "{v} vs {expected}");
        }
    }
}

#[test]
fn large_p_converges_to_the_exact_limit() {
    // the finite-p law knows nothing of envelopes: its weights tend to the indicator of the
    // lowest segment, with switches smeared over times O(1/p), so Δx0(p) → Δx0(∞)
    let mut rng = Rng(7);
    let n = 6;
    let amp: Vec<f64> = (0..n).map(|_| rng.range(-0.3, 0.3)).collect();
    let phase: Vec<f64> = (0..n).map(|_| rng.range(0.0, TAU)).collect();
    let h = Harmonics::new(amp.clone(), phase, 1.0).unwrap();
    let exact = exact_period_displacement(&grip(n, 1.0), &h, 0.0).unwrap();
    let s = scale(1.0, &vec![0.0; n], &amp);
    let mut last = f64::INFINITY;
    for p in [1e2, 1e3, 1e4] {
        let c = Crawler::new(n, 1.0, pmodel(p), 1.0).unwrap();
        let err = (period_displacement(&c, &h, 0.0, 1e-13).unwrap() - exact).abs() / s;
        assert!(
            err < last / 5.0,
            "p = {p}: error {err} not decreasing (was {last})"
        );
        last = err;
    }
    assert!(last < 1e-5, "p = 1e4: relative error {last}");
}

#[test]
fn the_ode_path_stops_at_every_switch() {
    let mut rng = Rng(11);
    for n in [3usize, 10, 40] {
        let amp: Vec<f64> = (0..n).map(|_| rng.range(-0.4, 0.4)).collect();
        let phase: Vec<f64> = (0..n).map(|_| rng.range(0.0, TAU)).collect();
        let h = Harmonics::new(amp.clone(), phase, 2.0).unwrap();
        let c = grip(n, 0.5);
        let exact = exact_period_displacement(&c, &h, 0.0).unwrap();
        let samples: Vec<f64> = (0..=40).map(|k| k as f64 * 0.1).collect();
        let (x, steps) =
            integrate(&c, &h, &|_| 0.0, &samples, &SimulationOptions::default()).unwrap();
        assert!(steps > 0);
        let traj = simulate(
            &c,
            &h,
            0.0,
            2,
            &SimulationOptions {
                samples_per_period: 20,
                ..Default::default()
            },
        )
        .unwrap();
        let s = scale(0.5, &vec![0.0; n], &amp);
        // integrate at rtol 1e-10 against the exact samples of simulate (t = 0, 0.1, .., 4)
        for (k, xk) in x.iter().enumerate() {
            assert!(
                (xk - traj.x0[k]).abs() <= 1e-8 * s,
                "N = {n}, t = {}: ODE {xk} vs exact {}",
                samples[k],
                traj.x0[k]
            );
        }
        assert!((x[40] - 2.0 * exact).abs() <= 1e-8 * s);
    }
}

#[test]
fn fourier_and_tabulated_histories_switch_where_their_strains_cross() {
    let mut rng = Rng(3);
    let n = 7;
    let k = 3;
    let mean: Vec<f64> = (0..n).map(|_| rng.range(-0.05, 0.05)).collect();
    let cos: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..k)
                .map(|j| rng.range(-0.2, 0.2) / (j + 1) as f64)
                .collect()
        })
        .collect();
    let sin: Vec<Vec<f64>> = (0..n)
        .map(|_| {
            (0..k)
                .map(|j| rng.range(-0.2, 0.2) / (j + 1) as f64)
                .collect()
        })
        .collect();
    let f = Fourier::new(mean, cos, sin, 1.5).unwrap();
    let c = grip(n, 0.7);
    let exact = exact_period_displacement(&c, &f, 0.0).unwrap();
    let reference = grip_displacement_reference(&f, 0.7, &sampled_pair_roots(&f, 20000), 0.0);
    assert!((exact - reference).abs() <= 1e-12, "{exact} vs {reference}");
    assert!(
        rel(
            period_displacement(&c, &f, 0.0, 1e-13).unwrap(),
            exact,
            1e-12
        ) <= 1e-11
    );

    // the same body as a table of 97 samples, linear and cubic
    let m = 97;
    let times: Vec<f64> = (0..m).map(|j| j as f64 * 1.5 / m as f64 + 0.2).collect();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let rows: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| {
            f.eval(t, &mut e, &mut r);
            e.clone()
        })
        .collect();
    for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
        let tab = Tabulated::new(times.clone(), rows.clone(), 1.5, interp).unwrap();
        let exact = exact_period_displacement(&c, &tab, 0.0).unwrap();
        let events = match interp {
            // linear pieces: the roots of each pair's difference, piece by piece
            Interpolation::Linear => {
                let mut ev: Vec<f64> = times.clone();
                for i in 0..n {
                    for j in i + 1..n {
                        for p in 0..m {
                            let q = (p + 1) % m;
                            let (da, db) = (rows[p][i] - rows[p][j], rows[q][i] - rows[q][j]);
                            if (da >= 0.0) != (db >= 0.0) {
                                ev.push(times[p] + 1.5 / m as f64 * da / (da - db));
                            }
                        }
                    }
                }
                ev
            }
            Interpolation::CubicSpline => sampled_pair_roots(&tab, 40000),
        };
        let reference = grip_displacement_reference(&tab, 0.7, &events, 0.0);
        assert!(
            (exact - reference).abs() <= 1e-12,
            "{interp:?}: {exact} vs {reference}"
        );
    }
}

#[test]
fn perfect_grip_ignores_a_force_and_free_slip_refuses_one() {
    let h =
        Harmonics::with_mean(vec![-0.4; 3], vec![0.2, 0.3, 0.1], vec![0.0, 1.0, 2.0], 1.0).unwrap();
    let c = grip(3, 1.0);
    let free = exact_period_displacement(&c, &h, 0.0).unwrap();
    assert_eq!(exact_period_displacement(&c, &h, 2.5).unwrap(), free);
    let ext =
        Harmonics::with_mean(vec![0.4; 3], vec![0.2, 0.3, 0.1], vec![0.0, 1.0, 2.0], 1.0).unwrap();
    assert!(matches!(
        exact_period_displacement(&c, &ext, 1.0),
        Err(peristalsis_dynamics::DynamicsError::FreeSlip { .. })
    ));
    // without a force the extended body still moves by its lowest segment
    assert!(exact_period_displacement(&c, &ext, 0.0).is_ok());
}

#[test]
fn identical_segments_with_rounded_phases_keep_their_whole_group_and_the_ode_runs() {
    // Δφ = π, N = 1000: segments of one parity are identical, but their phases nπ are rounded
    // differently, so the crossings at t = 0 (and T/2) of different pairs land a few ulp of
    // T apart: a sliver of grip at the start and end of the period. Its group must still be
    // the whole parity class, and the ODE path must get over it (it used to fail with
    // "Stop time is at the current state time").
    let n = 1000;
    let h = Harmonics::peristalsis(n, 0.3, PI, 1.0).unwrap();
    let c = grip(n, 1.0);
    let schedule = GripSchedule::new(&h).unwrap();
    for iv in schedule.intervals() {
        assert_eq!(iv.group.len(), n / 2, "[{}, {})", iv.start, iv.end);
        let parity = iv.group[0] % 2;
        assert!(iv.group.iter().all(|g| g % 2 == parity));
    }
    let samples: Vec<f64> = (0..=8).map(|k| k as f64 * 0.25).collect();
    let (x, _) = integrate(&c, &h, &|_| 0.0, &samples, &SimulationOptions::default()).unwrap();
    let traj = simulate(
        &c,
        &h,
        0.0,
        2,
        &SimulationOptions {
            samples_per_period: 4,
            ..Default::default()
        },
    )
    .unwrap();
    let s = scale(1.0, &vec![0.0; n], &vec![0.3; n]);
    for (k, xk) in x.iter().enumerate() {
        assert!(
            (xk - traj.x0[k]).abs() <= 1e-8 * s,
            "t = {}: ODE {xk} vs exact {}",
            samples[k],
            traj.x0[k]
        );
    }
}

#[test]
fn segments_equal_on_a_table_piece_share_the_grip() {
    // two linear-table segments equal on [0.25, 0.5] (not identical elsewhere): the equal
    // weights of every finite p share the grip there, so the limit does too
    let rows = vec![
        vec![0.0, 0.1],
        vec![-0.1, -0.1],
        vec![-0.2, -0.2],
        vec![0.0, -0.1],
    ];
    let times = vec![0.0, 0.25, 0.5, 0.75];
    let tab = Tabulated::new(times.clone(), rows, 1.0, Interpolation::Linear).unwrap();
    let c = grip(2, 1.0);
    let schedule = GripSchedule::new(&tab).unwrap();
    assert_eq!(schedule.group_at(0.3), &[0, 1]);
    let exact = exact_period_displacement(&c, &tab, 0.0).unwrap();
    // the reference shares the grip between segments equal at a piece's middle
    let mut events = times.clone();
    events.extend(sampled_pair_roots(&tab, 40000));
    let reference = grip_displacement_reference(&tab, 1.0, &events, 0.0);
    assert!((exact - reference).abs() <= 1e-14, "{exact} vs {reference}");
    // and the finite-p law converges to it (error O(1/p))
    let finite = Crawler::new(2, 1.0, pmodel(1e5), 1.0).unwrap();
    let d = period_displacement(&finite, &tab, 0.0, 1e-13).unwrap();
    assert!(
        (d - exact).abs() < 1e-3 * exact.abs(),
        "p = 1e5: {d} vs {exact}"
    );

    // three segments, t0 ≠ 0, crossings and a tie starting at knots
    let rows = vec![
        vec![0.0, 0.0, 0.1],
        vec![0.1, -0.1, 0.0],
        vec![-0.1, 0.1, -0.1],
        vec![0.05, 0.05, 0.05],
        vec![0.0, 0.2, 0.1],
    ];
    let times = vec![0.3, 0.5, 0.9, 1.2, 1.6];
    let tab = Tabulated::new(times.clone(), rows, 2.0, Interpolation::Linear).unwrap();
    let c = grip(3, 1.0);
    let exact = exact_period_displacement(&c, &tab, 0.0).unwrap();
    let mut events = times;
    events.extend(sampled_pair_roots(&tab, 40000));
    let reference = grip_displacement_reference(&tab, 1.0, &events, 0.0);
    assert!((exact - reference).abs() <= 1e-14, "{exact} vs {reference}");
    let finite = Crawler::new(3, 1.0, pmodel(1e5), 1.0).unwrap();
    let d = period_displacement(&finite, &tab, 0.0, 1e-13).unwrap();
    assert!(
        (d - exact).abs() < 1e-3 * exact.abs(),
        "p = 1e5: {d} vs {exact}"
    );
}

#[test]
fn compliance_sees_a_zero_piece_and_a_short_free_slip_window() {
    // one segment, ε = 0 on [0, 1/4] and negative on (1/4, 1): q = 1/(μL) on the zero piece
    let tab = Tabulated::new(
        vec![0.0, 0.25, 0.5, 0.75],
        vec![vec![0.0], vec![0.0], vec![-0.1], vec![-0.05]],
        1.0,
        Interpolation::Linear,
    )
    .unwrap();
    let (mu, length) = (2.0, 0.5);
    let c = Crawler::new(1, length, pmodel(f64::INFINITY), mu).unwrap();
    let line = peristalsis_dynamics::load_line(&c, &tab, 1e-12).unwrap();
    assert!(
        (line.compliance - 0.25 / (mu * length)).abs() <= 1e-15,
        "{line:?}"
    );
    // −0.1 + 0.1000001 sin: positive on a window of 4.5e-4 T, between the 65 samples of the
    // interval; the certified check (rate bound) finds it
    let h =
        Harmonics::with_mean(vec![-0.1, 0.05], vec![0.1000001, 0.01], vec![0.1, 0.0], 1.0).unwrap();
    assert!(matches!(
        exact_period_displacement(&grip(2, 1.0), &h, 1.0),
        Err(peristalsis_dynamics::DynamicsError::FreeSlip { .. })
    ));
    // touching 0 at one instant (to rounding) is not free slip
    let h = Harmonics::with_mean(vec![-0.1, 0.05], vec![0.1, 0.01], vec![0.1, 0.0], 1.0).unwrap();
    let free = exact_period_displacement(&grip(2, 1.0), &h, 0.0).unwrap();
    assert_eq!(
        exact_period_displacement(&grip(2, 1.0), &h, 1.0).unwrap(),
        free
    );
}

#[test]
fn large_p_quadrature_sees_a_switch_next_to_its_grid() {
    // the lowest segment changes at t_c = 1/16 + 1e-4, next to a point of the quadrature's
    // 16-piece grid: at p ≥ 10⁵ the O(1/p) transition there is invisible to a Gauss–Legendre
    // rule on a piece straddling it unless the partition contains the switch
    let tc = 1.0 / 16.0 + 1e-4;
    let phi = -TAU * tc;
    let h = Harmonics::new(vec![0.2, -0.2, 0.1], vec![phi, phi, 1.0], 1.0).unwrap();
    let exact = exact_period_displacement(&grip(3, 1.0), &h, 0.0).unwrap();
    let s = scale(1.0, &[0.0; 3], &[0.2, 0.2, 0.1]);
    let mut last = f64::INFINITY;
    for p in [1e3, 1e4, 1e5, 1e6] {
        let c = Crawler::new(3, 1.0, pmodel(p), 1.0).unwrap();
        let err = (period_displacement(&c, &h, 0.0, 1e-13).unwrap() - exact).abs() / s;
        assert!(err < last, "p = {p}: error {err}, was {last} at p/10");
        last = err;
    }
    assert!(last < 1e-6, "p = 1e6: relative error {last}");
}
