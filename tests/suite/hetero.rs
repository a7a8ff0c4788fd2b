//! Heterogeneous bodies (issue 20) in the dynamics: eq. (11) of `dynamics::body` against a
//! direct force balance, the reduction to the homogeneous crawler with equal values (to the bit
//! where the arithmetic is the same, to a stated rounding bound where it is not), passive
//! segments, the refusals, and the p = ∞ grip of a body against an independent envelope.

use peristalsis_dynamics::{
    Body, Crawler, DynamicsError, PerSegment, SimulationOptions, Workspace,
    exact_period_displacement, integrate, load_line, period_displacement, simulate,
};
use peristalsis_kinematics::{Fourier, Harmonics, StrainHistory};
use peristalsis_suite::{BodyRef, body_grip_displacement_reference, harmonic_pair_roots, pmodel};

/// Pseudo-random numbers in `[0, 1)` (xorshift64): the same on every machine.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A body as (lengths, μ, p, passive segments).
pub(crate) type BodySpec = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<usize>);

pub(crate) fn body(lengths: &[f64], mus: &[f64], ps: &[f64], passive: &[usize]) -> Body {
    Body::new(
        lengths.len(),
        lengths.to_vec(),
        mus.to_vec(),
        ps.to_vec(),
        passive,
    )
    .unwrap()
}

/// A strain vector and rates, zero on the passive segments (1-based numbers).
fn state(n: usize, passive: &[usize], rng: &mut impl FnMut() -> f64) -> (Vec<f64>, Vec<f64>) {
    let mut e: Vec<f64> = (0..n).map(|_| 0.8 * rng() - 0.4).collect();
    let mut r: Vec<f64> = (0..n).map(|_| 2.0 * rng() - 1.0).collect();
    for &s in passive {
        e[s - 1] = 0.0;
        r[s - 1] = 0.0;
    }
    (e, r)
}

/// The rounding scale of eq. (11) for a body: `Σ_n c_n (|P_n| + L_n|ε̇_n|) / Σ c_n + |F|/Σ c_n`
/// with `|P_n| ≤ Σ_{m<n} L_m|ε̇_m|` (plain powers, moderate p). The library's one-pass sums are
/// within `γ_{4N} ≈ 4Nε` of the value relative to it.
fn velocity_scale(b: &BodyRef, strain: &[f64], rate: &[f64], force: f64) -> f64 {
    let (mut num, mut den, mut prefix) = (0.0, 0.0, 0.0);
    for i in 0..strain.len() {
        let c = b.mus[i] * b.lengths[i] * (1.0 + strain[i]).powf(1.0 - b.ps[i]);
        num += c * (prefix + b.lengths[i] * rate[i].abs());
        den += c;
        prefix += b.lengths[i] * rate[i].abs();
    }
    (num + force.abs()) / den
}

#[test]
fn body_velocity_matches_a_direct_force_balance() {
    let mut rng = uniform(0x5eed_0020);
    let cases: Vec<BodySpec> = vec![
        (vec![0.7], vec![1.3], vec![2.0], vec![]),
        (vec![1.0, 0.5], vec![1.0, 3.0], vec![0.0, 4.0], vec![]),
        (
            vec![0.3, 1.1, 0.8, 2.0, 0.6],
            vec![3.0, 1.0, 1.0, 0.2, 1.0],
            vec![2.0, 2.0, 0.5, 7.0, 30.0],
            vec![1],
        ),
        (
            vec![1.0; 9],
            vec![3.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 5.0],
            vec![3.0; 9],
            vec![1, 9],
        ),
        (
            vec![0.5, 1.5, 1.0, 1.0, 0.25, 2.5],
            vec![1.0; 6],
            vec![1.0, 0.0, 1.0, 12.0, 1.0, 0.3],
            vec![3],
        ),
    ];
    for (lengths, mus, ps, passive) in cases {
        let n = lengths.len();
        let crawler = Crawler::with_body(body(&lengths, &mus, &ps, &passive));
        let reference = BodyRef {
            lengths: lengths.clone(),
            mus: mus.clone(),
            ps: ps.clone(),
        };
        for trial in 0..8 {
            let (e, r) = state(n, &passive, &mut rng);
            for force in [0.0, 0.7, -2.5] {
                let got = crawler
                    .body_velocity(&e, &r, force, &mut Workspace::new(n))
                    .unwrap();
                let want = reference.velocity(&e, &r, force);
                // library: γ_{4N} of its scale; reference: LU, cond·(N+1)·ε of |ẋ|∞
                let xs = reference.node_velocities(&e, &r, force);
                let xmax = xs.iter().fold(0.0f64, |a, x| a.max(x.abs()));
                let tol = f64::EPSILON
                    * (4.0 * n as f64 * velocity_scale(&reference, &e, &r, force)
                        + reference.condition(&e) * (n + 1) as f64 * xmax);
                assert!(
                    (got - want).abs() <= tol,
                    "N = {n}, trial {trial}, F = {force}: {got:e} vs {want:e} (tol {tol:e})"
                );
                // the coefficient form v·ε̇ + qF is the same number
                let mut v = vec![0.0; n];
                let q = crawler.velocity_coefficients(&e, &mut v).unwrap();
                let coef: f64 = v.iter().zip(&r).map(|(a, b)| a * b).sum::<f64>() + q * force;
                assert!(
                    (coef - want).abs() <= 2.0 * tol,
                    "N = {n}: {coef} vs {want}"
                );
            }
        }
    }
}

/// Equal values, given as lists: `Crawler::with_body` runs the homogeneous arithmetic, so every
/// result is the bits of `Crawler::new` (for p = 0, 1, 2.5, 30, 10⁴ and ∞).
#[test]
fn equal_values_reduce_to_the_homogeneous_crawler_bit_for_bit() {
    let h = Harmonics::with_mean(
        vec![0.02, -0.01, 0.0, 0.03, -0.02],
        vec![0.2, 0.15, 0.25, 0.1, 0.2],
        vec![0.0, 0.9, 2.1, 3.0, 4.4],
        1.3,
    )
    .unwrap();
    let n = 5;
    for p in [0.0, 1.0, 2.5, 30.0, 1e4, f64::INFINITY] {
        let (l, mu) = (0.7, 1.9);
        let old = Crawler::new(n, l, pmodel(p), mu).unwrap();
        let b = Body::new(
            n,
            vec![l; n],
            PerSegment::Each(vec![mu; n]),
            PerSegment::from_list(vec![p]),
            &[],
        )
        .unwrap();
        assert!(b.is_uniform());
        let new = Crawler::with_body(b);
        assert!(!new.is_heterogeneous());
        assert_eq!(
            (new.length(), new.mu(), new.friction()),
            (old.length(), old.mu(), old.friction())
        );
        let opts = SimulationOptions::default();
        let (t_old, t_new) = (
            simulate(&old, &h, 0.0, 2, &opts).unwrap(),
            simulate(&new, &h, 0.0, 2, &opts).unwrap(),
        );
        assert_eq!(t_old, t_new, "simulate, p = {p}");
        let bits = |x: f64| x.to_bits();
        assert_eq!(
            bits(period_displacement(&old, &h, 0.0, 1e-12).unwrap()),
            bits(period_displacement(&new, &h, 0.0, 1e-12).unwrap()),
            "p = {p}"
        );
        let samples = [0.1, 0.5, 1.3, 2.0];
        let force = |t: f64| 0.3 * t.sin();
        if p.is_finite() {
            assert_eq!(
                integrate(&old, &h, &force, &samples, &opts).unwrap(),
                integrate(&new, &h, &force, &samples, &opts).unwrap(),
                "p = {p}"
            );
            assert_eq!(
                load_line(&old, &h, 1e-12).unwrap(),
                load_line(&new, &h, 1e-12).unwrap(),
                "p = {p}"
            );
        } else {
            assert_eq!(
                bits(exact_period_displacement(&old, &h, 0.0).unwrap()),
                bits(exact_period_displacement(&new, &h, 0.0).unwrap())
            );
        }
        let (e, r) = ([0.1, -0.2, 0.05, 0.3, -0.1], [0.4, -0.3, 1.0, 0.2, -0.6]);
        let (mut va, mut vb) = (vec![0.0; n], vec![0.0; n]);
        assert_eq!(
            old.velocity_coefficients(&e, &mut va).unwrap().to_bits(),
            new.velocity_coefficients(&e, &mut vb).unwrap().to_bits()
        );
        assert_eq!(va, vb);
        let mut ws = Workspace::new(n);
        assert_eq!(
            bits(old.body_velocity(&e, &r, 0.8, &mut ws).unwrap()),
            bits(new.body_velocity(&e, &r, 0.8, &mut ws).unwrap())
        );
    }
}

/// Passive segments with equal values: the homogeneous arithmetic too (a passive segment is a
/// segment with ε ≡ 0), so a history that keeps them at rest gives the bits of `Crawler::new`;
/// their exponent (here p = ∞ on a p = 3 body) is ignored.
#[test]
fn passive_segments_of_an_otherwise_uniform_body_are_segments_at_rest() {
    let n = 6;
    let h = Harmonics::new(
        vec![0.0, 0.2, 0.2, 0.2, 0.2, 0.0],
        vec![0.0, 0.5, 1.0, 1.5, 2.0, 0.0],
        1.0,
    )
    .unwrap();
    let old = Crawler::new(n, 1.0, pmodel(3.0), 1.0).unwrap();
    let b = Body::new(
        n,
        1.0,
        1.0,
        vec![f64::INFINITY, 3.0, 3.0, 3.0, 3.0, 3.0],
        &[1, 6],
    )
    .unwrap();
    assert!(!b.is_uniform() && b.homogeneous().is_some() && !b.is_grip_limit());
    let new = Crawler::with_body(b);
    assert_eq!(
        period_displacement(&old, &h, 0.0, 1e-12).unwrap().to_bits(),
        period_displacement(&new, &h, 0.0, 1e-12).unwrap().to_bits()
    );
    let opts = SimulationOptions::default();
    assert_eq!(
        simulate(&old, &h, 0.5, 1, &opts).unwrap(),
        simulate(&new, &h, 0.5, 1, &opts).unwrap()
    );
}

/// The body's own eq. (11) (`Body::velocity`, always the general weights) with equal values
/// against the homogeneous formula: the same sums, with `L` multiplied in at a different place,
/// so equal to `γ_{4N}` of the rounding scale of [`velocity_scale`].
#[test]
fn the_general_formula_with_equal_values_is_the_homogeneous_one_to_rounding() {
    let mut rng = uniform(77);
    for (n, l, mu, p) in [
        (2, 1.0, 1.0, 0.0),
        (7, 0.37, 2.5, 3.0),
        (30, 1.7, 0.4, 40.0),
    ] {
        let b = Body::uniform(n, l, pmodel(p), mu).unwrap();
        let old = Crawler::new(n, l, pmodel(p), mu).unwrap();
        let reference = BodyRef {
            lengths: vec![l; n],
            mus: vec![mu; n],
            ps: vec![p; n],
        };
        for _ in 0..10 {
            let (e, r) = state(n, &[], &mut rng);
            let force = 1.5 * rng() - 0.5;
            let mut w = vec![0.0; n];
            let general = b.velocity(&e, &r, force, &mut w).unwrap();
            let homogeneous = old
                .body_velocity(&e, &r, force, &mut Workspace::new(n))
                .unwrap();
            let tol = 8.0 * n as f64 * f64::EPSILON * velocity_scale(&reference, &e, &r, force);
            assert!(
                (general - homogeneous).abs() <= tol,
                "N = {n}: {general:e} vs {homogeneous:e}"
            );
            let (mut v1, mut v2) = (vec![0.0; n], vec![0.0; n]);
            let q1 = b.velocity_coefficients(&e, &mut v1).unwrap();
            let q2 = old.velocity_coefficients(&e, &mut v2).unwrap();
            assert!((q1 - q2).abs() <= 4.0 * n as f64 * f64::EPSILON * q2);
            for k in 0..n {
                assert!((v1[k] - v2[k]).abs() <= 4.0 * n as f64 * f64::EPSILON * l);
            }
        }
    }
}

#[test]
fn ode_and_quadrature_agree_for_a_heterogeneous_body_under_load() {
    let lengths = [1.5, 0.8, 1.0, 1.2, 0.5, 1.0, 0.9];
    let mus = [3.0, 1.0, 1.0, 0.5, 1.0, 2.0, 1.0];
    let ps = [2.0, 2.0, 3.0, 5.0, 2.0, 0.5, 2.0];
    let crawler = Crawler::with_body(body(&lengths, &mus, &ps, &[1]));
    assert!(crawler.is_heterogeneous());
    let mut amp = vec![0.25; 7];
    amp[0] = 0.0;
    let phase: Vec<f64> = (0..7).map(|k| 0.8 * k as f64).collect();
    let h = Harmonics::new(amp, phase, 1.0).unwrap();
    let line = load_line(&crawler, &h, 1e-12).unwrap();
    assert!(line.compliance > 0.0);
    for force in [0.0, 0.4, -1.0] {
        let quad = period_displacement(&crawler, &h, force, 1e-12).unwrap();
        let ode = simulate(&crawler, &h, force, 3, &SimulationOptions::default()).unwrap();
        // the ODE's tolerance rtol = 1e-10 on x0 ~ L N max ε; the quadrature's 1e-12
        let scale = 0.25 * lengths.iter().sum::<f64>();
        assert!(
            (ode.displacement_per_period - quad).abs() <= 1e-8 * scale,
            "F = {force}: {} vs {quad}",
            ode.displacement_per_period
        );
        // eq. (12) is affine in a constant force
        assert!(
            (line.displacement(force) - quad).abs() <= 1e-10 * scale,
            "F = {force}: {} vs {quad}",
            line.displacement(force)
        );
        // the current body length Σ L_n (1 + ε_n)
        let mut e = vec![0.0; 7];
        let mut r = vec![0.0; 7];
        h.eval(ode.times[5], &mut e, &mut r);
        let want: f64 = lengths.iter().zip(&e).map(|(l, x)| l * (1.0 + x)).sum();
        assert!((ode.body_length[5] - want).abs() <= 1e-14 * want);
    }
}

#[test]
fn body_parameters_are_validated_with_the_segment_named() {
    let err = Body::new(4, vec![1.0, 1.0, -0.5, 1.0], 1.0, 2.0, &[]).unwrap_err();
    assert_eq!(
        err,
        DynamicsError::InvalidSegmentParameter {
            name: "lengths",
            segment: 3,
            value: -0.5,
            allowed: "a finite number > 0"
        }
    );
    assert!(err.to_string().contains("segment 3"), "{err}");
    let err = Body::new(4, 1.0, vec![1.0, f64::NAN, 1.0, 1.0], 2.0, &[]).unwrap_err();
    assert!(matches!(
        err,
        DynamicsError::InvalidSegmentParameter {
            name: "mus",
            segment: 2,
            ..
        }
    ));
    let err = Body::new(4, 1.0, 1.0, vec![2.0, 2.0, 2.0, -1.0], &[]).unwrap_err();
    assert!(matches!(
        err,
        DynamicsError::InvalidSegmentParameter {
            name: "ps",
            segment: 4,
            ..
        }
    ));
    let err = Body::new(4, vec![1.0, 2.0, 3.0], 1.0, 2.0, &[]).unwrap_err();
    assert_eq!(
        err,
        DynamicsError::SegmentCount {
            name: "lengths",
            got: 3,
            expected: 4
        }
    );
    assert!(
        err.to_string().contains("one value for all segments"),
        "{err}"
    );
    assert_eq!(
        Body::new(4, 1.0, 1.0, 2.0, &[5]).unwrap_err(),
        DynamicsError::PassiveOutOfRange {
            segment: 5,
            segments: 4
        }
    );
    assert_eq!(
        Body::new(4, 1.0, 1.0, 2.0, &[0]).unwrap_err(),
        DynamicsError::PassiveOutOfRange {
            segment: 0,
            segments: 4
        }
    );
    assert_eq!(
        Body::new(4, 1.0, 1.0, 2.0, &[2, 2]).unwrap_err(),
        DynamicsError::PassiveRepeated { segment: 2 }
    );
    assert!(matches!(
        Body::new(0, 1.0, 1.0, 2.0, &[]).unwrap_err(),
        DynamicsError::InvalidParameter {
            name: "segments",
            ..
        }
    ));
    // p = ∞ mixed with finite p on actuated segments: refused, naming both
    let err = Body::new(4, 1.0, 1.0, vec![2.0, f64::INFINITY, 2.0, 2.0], &[]).unwrap_err();
    assert_eq!(
        err,
        DynamicsError::MixedGripLimit {
            infinite: 2,
            finite: 1,
            p: 2.0
        }
    );
    assert!(err.to_string().contains("large finite p"), "{err}");
    // ... but not when the p = ∞ segment is passive (its exponent never enters)
    assert!(Body::new(4, 1.0, 1.0, vec![2.0, f64::INFINITY, 2.0, 2.0], &[2]).is_ok());
    // every actuated segment at p = ∞, a passive one at p = 2: the grip limit
    assert!(
        Body::new(3, 1.0, 1.0, vec![2.0, f64::INFINITY, f64::INFINITY], &[1])
            .unwrap()
            .is_grip_limit()
    );
}

#[test]
fn a_history_that_deforms_a_passive_segment_is_refused_with_segment_and_time() {
    let crawler = Crawler::with_body(body(&[1.0, 2.0, 1.0], &[3.0, 1.0, 1.0], &[2.0; 3], &[1]));
    let h = Harmonics::new(vec![0.1, 0.2, 0.2], vec![0.0, 1.0, 2.0], 1.0).unwrap();
    let opts = SimulationOptions::default();
    for err in [
        simulate(&crawler, &h, 0.0, 1, &opts).unwrap_err(),
        period_displacement(&crawler, &h, 0.0, 1e-10).unwrap_err(),
        load_line(&crawler, &h, 1e-10).unwrap_err(),
        integrate(&crawler, &h, &|_| 0.0, &[0.5], &opts).unwrap_err(),
    ] {
        assert!(
            matches!(
                err,
                DynamicsError::PassiveStrain {
                    segment: 1,
                    time: Some(_),
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("passive segment 1"), "{err}");
    }
    let err = crawler
        .body_velocity(&[0.1, 0.0, 0.0], &[0.0; 3], 0.0, &mut Workspace::new(3))
        .unwrap_err();
    assert!(matches!(
        err,
        DynamicsError::PassiveStrain {
            segment: 1,
            time: None,
            ..
        }
    ));
    // ε = a (1 − cos 64ωt) is 0 with zero rate at the 64 sample times of the up-front check and
    // its minimum is 0: only the check of every later evaluation can see it
    let mut cos = vec![vec![0.0; 64]; 3];
    cos[0][63] = -0.05;
    let f = Fourier::new(
        vec![0.05, 0.0, 0.0],
        cos,
        vec![
            vec![0.0; 64],
            [vec![0.1], vec![0.0; 63]].concat(),
            [vec![0.0], vec![0.1], vec![0.0; 62]].concat(),
        ],
        1.0,
    )
    .unwrap();
    let err = period_displacement(&crawler, &f, 0.0, 1e-10).unwrap_err();
    assert!(
        matches!(
            err,
            DynamicsError::PassiveStrain {
                segment: 1,
                time: Some(t),
                ..
            } if t > 0.0 && t < 1.0
        ),
        "{err:?}"
    );
}

/// All actuated segments at p = ∞ on a body with unequal lengths and coefficients, a passive
/// head (ε ≡ 0, which grips whenever every actuated segment is extended) and two identical
/// segments (they share the grip in proportion to μ_n L_n): the exact interval sums, the
/// quadrature and the ODE against the independent envelope of the support crate.
#[test]
fn the_grip_limit_of_a_body_matches_an_independent_envelope() {
    let lengths = [2.0, 1.0, 0.5, 1.5, 1.0, 0.8];
    let mus = [3.0, 1.0, 2.0, 1.0, 0.5, 1.0];
    let inf = f64::INFINITY;
    let crawler = Crawler::with_body(body(&lengths, &mus, &[2.0, inf, inf, inf, inf, inf], &[1]));
    let mean = [0.0, 0.05, -0.02, 0.0, 0.05, 0.01];
    let amp = [0.0, 0.3, 0.25, 0.3, 0.3, 0.2];
    let phase = [0.0, 0.4, 1.9, 3.3, 0.4, 5.0];
    let h = Harmonics::with_mean(mean.to_vec(), amp.to_vec(), phase.to_vec(), 1.0).unwrap();
    let events = harmonic_pair_roots(&mean, &amp, &phase, 1.0);
    let want = body_grip_displacement_reference(&h, &lengths, &mus, &events, 1e-12);
    let scale: f64 = lengths.iter().zip(&amp).map(|(l, a)| l * a).sum();
    let exact = exact_period_displacement(&crawler, &h, 0.0).unwrap();
    assert!(
        (exact - want).abs() <= 1e-12 * scale,
        "exact {exact} vs {want}"
    );
    let quad = period_displacement(&crawler, &h, 0.0, 1e-12).unwrap();
    assert!(
        (quad - want).abs() <= 1e-10 * scale,
        "quad {quad} vs {want}"
    );
    let samples: Vec<f64> = (1..=4).map(|k| 0.25 * k as f64).collect();
    let (x, _) = integrate(
        &crawler,
        &h,
        &|_| 0.0,
        &samples,
        &SimulationOptions::default(),
    )
    .unwrap();
    assert!(
        (x[3] - want).abs() <= 1e-8 * scale,
        "ODE {} vs {want}",
        x[3]
    );
    let sim = simulate(&crawler, &h, 0.0, 2, &SimulationOptions::default()).unwrap();
    assert!((sim.displacement_per_period - want).abs() <= 1e-12 * scale);
    // a finite but large common p approaches the limit (the head's exponent is ignored)
    let mut prev = f64::INFINITY;
    for p in [1e2, 1e3, 1e4] {
        let finite = Crawler::with_body(body(&lengths, &mus, &[inf, p, p, p, p, p], &[1]));
        let d = (period_displacement(&finite, &h, 0.0, 1e-12).unwrap() - want).abs();
        assert!(d < prev, "p = {p}: {d} not below {prev}");
        prev = d;
    }
    assert!(
        prev <= 1e-2 * want.abs(),
        "p = 1e4 is {prev} from the limit {want}"
    );
}
