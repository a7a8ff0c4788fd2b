//! Optimal gaits at large deformations (problem 29, `optim::nonlinear`): the gradients and the
//! Hessian against central differences, the quadratures against the dynamics crate and the
//! exact `D(ε)`, the optimum re-evaluated independently, its convergence evidence, the
//! small-cost rates (gain − 1 = O(c) with K ≥ 2, O(c²) with K = 1), the reflection symmetry,
//! an active margin, and the errors.

use peristalsis_dynamics::{Crawler, Workspace, period_displacement};
use peristalsis_kinematics::Fourier;
use peristalsis_optim::nonlinear::SegmentMinimum;
use peristalsis_optim::{
    HarmonicGait, NonlinearProblem, OptimError, SolveOptions, dissipation_matrix,
};
use peristalsis_suite::{pmodel, rel};
use proptest::prelude::*;
use std::f64::consts::TAU;

fn problem(n: usize, p: f64, w: f64, k: usize) -> NonlinearProblem {
    NonlinearProblem::new(n, 1.0, pmodel(p), w, 1.0, k, 0.0, 1.0, 0.1).unwrap()
}

/// A smooth gait of largest strain about `amp` from a seed.
fn gait(n: usize, k: usize, amp: f64, seed: u64) -> HarmonicGait {
    let x: Vec<f64> = (0..2 * n * k)
        .map(|i| ((seed as f64 + 1.7) * (i as f64 + 0.37)).sin())
        .collect();
    let scale = amp / (k as f64).sqrt();
    HarmonicGait::from_flat(n, k, &x.iter().map(|v| v * scale).collect::<Vec<_>>())
}

/// ε(t), ε̇(t) of a gait, written out term by term.
fn strains(g: &HarmonicGait, period: f64, t: f64) -> (Vec<f64>, Vec<f64>) {
    let w = TAU / period;
    let n = g.segments();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        for k in 0..g.harmonics() {
            let wk = w * (k + 1) as f64;
            let (a, b) = (g.cos[i][k], g.sin[i][k]);
            e[i] += a * (wk * t).cos() + b * (wk * t).sin();
            r[i] += wk * (b * (wk * t).cos() - a * (wk * t).sin());
        }
    }
    (e, r)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// ∇Δx0 and ∇D agree with central differences (loads included).
    #[test]
    fn gradients_match_central_differences(
        n in 2usize..=6,
        k in 1usize..=3,
        p in prop_oneof![0.0..0.9f64, 1.5..60.0f64],
        w in 0.0..3.0f64,
        force in -2.0..2.0f64,
        amp in 0.02..0.3f64,
        seed in 0u64..1000,
    ) {
        let prob = NonlinearProblem::new(n, 0.7, pmodel(p), w, 1.3, k, force, 1.4, 0.1).unwrap();
        let g = gait(n, k, amp, seed);
        let ev = prob.evaluate(&g, 128).unwrap();
        let x = g.flat();
        let h = 1e-6;
        let (sd, sc) = (
            ev.displacement_gradient.iter().map(|v| v.abs()).fold(1e-300, f64::max),
            ev.cost_gradient.iter().map(|v| v.abs()).fold(1e-300, f64::max),
        );
        for i in 0..x.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[i] += h;
            xm[i] -= h;
            let ep = prob.evaluate(&HarmonicGait::from_flat(n, k, &xp), 128).unwrap();
            let em = prob.evaluate(&HarmonicGait::from_flat(n, k, &xm), 128).unwrap();
            let fd = (ep.displacement - em.displacement) / (2.0 * h);
            let fc = (ep.cost - em.cost) / (2.0 * h);
            prop_assert!((fd - ev.displacement_gradient[i]).abs() <= 1e-6 * sd,
                "∂Δ/∂x_{}: {} vs {}", i, ev.displacement_gradient[i], fd);
            prop_assert!((fc - ev.cost_gradient[i]).abs() <= 1e-6 * sc,
                "∂D/∂x_{}: {} vs {}", i, ev.cost_gradient[i], fc);
        }
    }
}

#[test]
fn hessian_matches_central_differences_of_the_gradient() {
    // node counts below, at and across the assembly's blocks of 32 nodes
    for (n, k, p, force, lambda, nodes) in [
        (4, 2, 5.0, 0.0, 0.3, 64),
        (5, 3, 0.3, 0.7, 1.1, 40),
        (3, 1, 100.0, -0.4, 0.05, 20),
    ] {
        let prob = NonlinearProblem::new(n, 0.8, pmodel(p), 0.5, 1.3, k, force, 1.7, 0.1).unwrap();
        let g = gait(n, k, 0.1, 3);
        let hess = prob.lagrangian_hessian_of(&g, nodes, lambda).unwrap();
        let x = g.flat();
        let grad = |x: &[f64]| {
            let ev = prob
                .evaluate(&HarmonicGait::from_flat(n, k, x), nodes)
                .unwrap();
            ev.displacement_gradient
                .iter()
                .zip(&ev.cost_gradient)
                .map(|(a, b)| a - lambda * b)
                .collect::<Vec<_>>()
        };
        let scale = hess.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
        let h = 1e-6;
        for j in 0..x.len() {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[j] += h;
            xm[j] -= h;
            let (gp, gm) = (grad(&xp), grad(&xm));
            for i in 0..x.len() {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                assert!(
                    (fd - hess[i][j]).abs() <= 1e-6 * scale,
                    "N={n} K={k} p={p} H[{i}][{j}] = {} vs {fd}",
                    hess[i][j]
                );
            }
        }
    }
}

/// The trapezoid sums equal the dynamics crate's body velocity and the exact D(ε) of the
/// matrices module at the same nodes.
#[test]
fn quadratures_are_eq_11_and_the_exact_dissipation() {
    for (p, w, force) in [(0.0, 1.0, 0.0), (4.0, 0.0, 0.6), (60.0, 2.0, -1.0)] {
        let (n, k, t, mu) = (5, 2, 1.7, 1.3);
        let prob = NonlinearProblem::new(n, 0.9, pmodel(p), w, t, k, force, mu, 0.1).unwrap();
        let g = gait(n, k, 0.25, 11);
        let m = 96;
        let ev = prob.evaluate(&g, m).unwrap();
        let crawler = Crawler::new(n, 0.9, pmodel(p), mu).unwrap();
        let mut ws = Workspace::new(n);
        let (mut dx, mut cost) = (0.0, 0.0);
        for j in 0..m {
            let (e, r) = strains(&g, t, t * j as f64 / m as f64);
            dx += crawler.body_velocity(&e, &r, force, &mut ws).unwrap();
            let d = dissipation_matrix(&crawler, &e).unwrap();
            for a in 0..n {
                cost += w * r[a] * r[a];
                for b in 0..n {
                    cost += r[a] * d[(a, b)] * r[b];
                }
            }
        }
        let h = t / m as f64;
        assert!(
            rel(ev.displacement, dx * h, 1e-300) <= 1e-12,
            "p={p}: Δ {} vs {}",
            ev.displacement,
            dx * h
        );
        assert!(
            rel(ev.cost, cost * h, 1e-300) <= 1e-12,
            "p={p}: D {} vs {}",
            ev.cost,
            cost * h
        );
    }
}

#[test]
fn optimum_is_converged_reevaluates_and_beats_the_eigen_gait() {
    let prob = problem(8, 100.0, 1.0, 3);
    let o = prob.solve(0.5, &SolveOptions::default()).unwrap();
    assert!(o.gradient_norm <= 1e-9, "gradient {}", o.gradient_norm);
    assert!(o.constraint_residual <= 1e-12);
    assert_eq!(o.starts_agreeing, 3, "{:?}", o.starts);
    assert!(o.quadrature_check <= 1e-11);
    assert!(o.gain > 1.0 && o.displacement > o.eigen_displacement);
    // the eigen gait was rescaled to the same nonlinear cost
    let e = prob
        .evaluate(&o.eigen_gait, 4 * o.quadrature_nodes)
        .unwrap();
    assert!(
        rel(e.cost, 0.5, 1.0) <= 1e-11
            && rel(e.displacement, o.eigen_displacement, 1e-300) <= 1e-11
    );
    // independent: adaptive Gauss–Legendre on eq. (12) of the Fourier history
    let crawler = Crawler::new(8, 1.0, pmodel(100.0), 1.0).unwrap();
    let hist = Fourier::new(vec![0.0; 8], o.gait.cos.clone(), o.gait.sin.clone(), 1.0).unwrap();
    let dx = period_displacement(&crawler, &hist, 0.0, 1e-13).unwrap();
    assert!(
        rel(dx, o.displacement, 1e-300) <= 1e-10,
        "{dx} vs {}",
        o.displacement
    );
    // a tighter tolerance does not change the reported digits
    let tight = prob
        .solve(
            0.5,
            &SolveOptions {
                tolerance: 1e-12,
                ..SolveOptions::default()
            },
        )
        .unwrap();
    assert!(rel(tight.displacement, o.displacement, 1e-300) <= 1e-13);
    // and at the optimum no admissible direction of the same cost does better (first order)
    assert!(o.min_stretch > 0.1 && o.active_margins.is_empty());
}

/// The nonlinear version of the symmetry of §3.2: the gait `ε_{N+1−n}(−t)` has the same Δx0
/// and cost, and the optimum is its own reflection (moduli of every harmonic symmetric about
/// the centre, phase steps reflection symmetric).
#[test]
fn optimum_is_reflection_symmetric() {
    let (n, k) = (7, 3);
    let prob = problem(n, 30.0, 0.5, k);
    let g = gait(n, k, 0.2, 5);
    let reflected = HarmonicGait {
        cos: g.cos.iter().rev().cloned().collect(),
        sin: g
            .sin
            .iter()
            .rev()
            .map(|r| r.iter().map(|v| -v).collect())
            .collect(),
    };
    let (a, b) = (
        prob.evaluate(&g, 128).unwrap(),
        prob.evaluate(&reflected, 128).unwrap(),
    );
    assert!(rel(a.displacement, b.displacement, 1e-300) <= 1e-12);
    assert!(rel(a.cost, b.cost, 1e-300) <= 1e-12);
    let o = prob.solve(2.0, &SolveOptions::default()).unwrap();
    for kk in 0..k {
        let m: Vec<f64> = (0..n)
            .map(|i| o.gait.cos[i][kk].hypot(o.gait.sin[i][kk]))
            .collect();
        let top = m.iter().copied().fold(0.0, f64::max);
        for i in 0..n {
            assert!(
                (m[i] - m[n - 1 - i]).abs() <= 1e-8 * top,
                "k={} {m:?}",
                kk + 1
            );
        }
    }
    let s = &o.phase_steps;
    for i in 0..s.len() {
        assert!((s[i] - s[s.len() - 1 - i]).abs() <= 1e-8, "{s:?}");
    }
}

/// As c → 0 the optimum tends to the eigen gait: with K ≥ 2 the cubic term of the expansion
/// has a gradient in the second harmonic, so gain − 1 = O(c) and the second-harmonic energy is
/// O(c); with K = 1 only the quartic term acts, gain − 1 = O(c²) (module docs).
#[test]
fn small_costs_converge_to_the_eigen_gait_at_the_derived_rates() {
    let costs = [4e-4, 1e-4, 2.5e-5];
    for (k, rate) in [(3usize, 1.0), (1, 2.0)] {
        let prob = problem(10, 100.0, 1.0, k);
        let runs: Vec<_> = costs
            .iter()
            .map(|&c| prob.solve(c, &SolveOptions::default()).unwrap())
            .collect();
        for w in runs.windows(2) {
            let ratio = (w[0].gain - 1.0) / (w[1].gain - 1.0);
            let expected = 4f64.powf(rate);
            assert!(
                (ratio / expected - 1.0).abs() < 0.05,
                "K={k}: (gain−1) ratio {ratio} for costs ×4, expected {expected}"
            );
            if k > 1 {
                let h = w[0].harmonic_content[1] / w[1].harmonic_content[1];
                assert!(
                    (h / 4.0 - 1.0).abs() < 0.05,
                    "second-harmonic share ratio {h}"
                );
            }
        }
        // the gait itself approaches the eigen gait (directions, up to rescaling): O(√c)
        let dist: Vec<f64> = runs
            .iter()
            .map(|o| {
                let (x, y) = (o.gait.flat(), o.eigen_gait.flat());
                let (nx, ny) = (
                    x.iter().map(|v| v * v).sum::<f64>().sqrt(),
                    y.iter().map(|v| v * v).sum::<f64>().sqrt(),
                );
                x.iter()
                    .zip(&y)
                    .map(|(a, b)| (a / nx - b / ny).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect();
        assert!(
            dist[2] < dist[0] && dist[2] < 1e-2,
            "K={k}: distances {dist:?}"
        );
    }
}

#[test]
fn an_active_margin_is_held_and_the_optimum_still_converges() {
    let prob = problem(10, 2.0, 1.0, 3);
    let o = prob.solve(100.0, &SolveOptions::default()).unwrap();
    assert!(!o.active_margins.is_empty());
    assert!((o.min_stretch - 0.1).abs() <= 1e-10, "{}", o.min_stretch);
    assert!(o.gradient_norm <= 1e-9 && o.constraint_residual <= 1e-12);
    let mins: Vec<SegmentMinimum> = prob.minima(&o.gait).unwrap();
    assert!(mins.iter().all(|m| m.stretch >= 0.1 - 1e-10));
    assert!(o.gain > 1.0);
}

#[test]
fn bad_input_is_refused_with_the_parameter_named() {
    let named = |r: Result<NonlinearProblem, OptimError>, name: &str| match r {
        Err(OptimError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
        other => panic!("{name}: {other:?}"),
    };
    named(
        NonlinearProblem::new(5, 1.0, pmodel(2.0), 1.0, 1.0, 0, 0.0, 1.0, 0.1),
        "harmonics",
    );
    for m in [0.0, 1.0, -0.2, f64::NAN] {
        named(
            NonlinearProblem::new(5, 1.0, pmodel(2.0), 1.0, 1.0, 2, 0.0, 1.0, m),
            "margin",
        );
    }
    named(
        NonlinearProblem::new(5, 1.0, pmodel(f64::INFINITY), 1.0, 1.0, 2, 0.0, 1.0, 0.1),
        "p",
    );
    assert!(matches!(
        NonlinearProblem::new(5, 1.0, pmodel(1.0), 1.0, 1.0, 2, 0.0, 1.0, 0.1),
        Err(OptimError::NoMotion)
    ));
    let prob = problem(6, 0.5, 0.0, 3);
    assert!(matches!(
        prob.solve(1e300, &SolveOptions::default()),
        Err(OptimError::CostUnreachable { .. })
    ));
    assert!(matches!(
        problem(10, 0.5, 0.0, 3).solve(100.0, &SolveOptions::default()),
        Err(OptimError::CostUnreachable { .. })
    ));
    match problem(10, 100.0, 1.0, 3).solve(
        1.0,
        &SolveOptions {
            max_iterations: 1,
            ..SolveOptions::default()
        },
    ) {
        Err(OptimError::NotConverged {
            iterations,
            gradient,
            ..
        }) => assert!(iterations >= 1 && gradient > 1e-10),
        other => panic!("{other:?}"),
    }
}
