//! Problem (29) on heterogeneous bodies (issue 20, `optim::nonlinear::body`): the gradients and
//! the Hessian against central differences (tolerance from the difference's own error
//! estimate), the quadratures against an independent force balance and friction power and
//! against time integration of `Crawler::with_body`, the quadratic part against the body's
//! `V`, `G`, the small-cost limit at the derived O(c) rate, a converged optimum of a body with a
//! passive heavy head, the reduction to the homogeneous problem, and the errors.

use peristalsis_dynamics::{Body, Crawler, SimulationOptions, period_displacement, simulate};
use peristalsis_kinematics::Fourier;
use peristalsis_optim::{
    BodyNonlinearProblem, HarmonicGait, NonlinearProblem, OptimError, SolveOptions, body_g_matrix,
    body_v_matrix,
};
use peristalsis_suite::{BodyRef, pmodel, rel};
use std::f64::consts::TAU;

/// Lengths, μ, p all different, segment 3 passive (its p is ignored).
fn random_body() -> Body {
    Body::new(
        6,
        vec![0.6, 1.2, 0.8, 1.0, 0.5, 0.9],
        vec![2.5, 1.0, 0.7, 1.5, 1.2, 0.8],
        vec![5.0, 0.4, 7.0, 12.0, 1.7, 3.0],
        &[3],
    )
    .unwrap()
}

/// Eight segments, a passive heavy head (segment 1: μ = 5, longer).
fn heavy_head() -> Body {
    Body::new(
        8,
        vec![1.4, 1.0, 1.0, 0.9, 1.0, 1.1, 1.0, 0.8],
        vec![5.0, 1.0, 1.0, 1.2, 1.0, 0.9, 1.0, 1.0],
        vec![4.0, 4.0, 4.0, 5.0, 4.0, 3.0, 4.0, 4.0],
        &[1],
    )
    .unwrap()
}

fn spec(body: &Body) -> BodyRef {
    BodyRef {
        lengths: body.lengths().to_vec(),
        mus: body.mus().to_vec(),
        ps: body.exponents().iter().map(|e| e.p()).collect(),
    }
}

/// A smooth gait of `rows` rows of largest strain about `amp` from a seed.
fn gait(rows: usize, k: usize, amp: f64, seed: u64) -> HarmonicGait {
    let x: Vec<f64> = (0..2 * rows * k)
        .map(|i| ((seed as f64 + 1.7) * (i as f64 + 0.37)).sin())
        .collect();
    let scale = amp / (k as f64).sqrt();
    HarmonicGait::from_flat(rows, k, &x.iter().map(|v| v * scale).collect::<Vec<_>>())
}

/// ε(t), ε̇(t) of a gait of all N rows, term by term.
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

/// Central difference `(f(x+h) − f(x−h))/2h` of component `i`, at `h` and `h/2`, and its error
/// bound: the truncation error of the `h/2` difference is `|D(h) − D(h/2)|/3` to leading order
/// (Richardson, `O(h²)`), doubled for safety, plus the rounding `2δ/h` of values computed to
/// `δ = 1e-11·max(|f|, floor)` (the trapezoid sums of O(10²) node terms that may cancel to a
/// hundredth of their size).
fn central(
    f: &dyn Fn(&[f64]) -> Vec<f64>,
    x: &[f64],
    i: usize,
    h: f64,
    floor: f64,
) -> (Vec<f64>, Vec<f64>) {
    let at = |h: f64| {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[i] += h;
        xm[i] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        let d: Vec<f64> = fp
            .iter()
            .zip(&fm)
            .map(|(a, b)| (a - b) / (2.0 * h))
            .collect();
        let mag: Vec<f64> = fp
            .iter()
            .zip(&fm)
            .map(|(a, b)| a.abs().max(b.abs()).max(floor))
            .collect();
        (d, mag)
    };
    let (d1, _) = at(h);
    let (d2, mag) = at(0.5 * h);
    let bound = d1
        .iter()
        .zip(&d2)
        .zip(&mag)
        .map(|((a, b), m)| 2.0 * (a - b).abs() / 3.0 + 2.0 * 1e-11 * m / (0.5 * h))
        .collect();
    (d2, bound)
}

#[test]
fn gradients_match_central_differences_for_a_heterogeneous_body() {
    for force in [0.0, 0.6] {
        let prob = BodyNonlinearProblem::new(random_body(), 0.7, 1.3, 2, force, 0.1).unwrap();
        assert!(!prob.is_homogeneous());
        let m = prob.actuated().len();
        assert_eq!(m, 5);
        let g = gait(m, 2, 0.25, 4);
        let nodes = 128;
        let ev = prob.evaluate(&g, nodes).unwrap();
        let x = g.flat();
        let f = |y: &[f64]| {
            let e = prob
                .evaluate(&HarmonicGait::from_flat(m, 2, y), nodes)
                .unwrap();
            vec![e.displacement, e.cost]
        };
        let sd = ev
            .displacement_gradient
            .iter()
            .map(|v| v.abs())
            .fold(0.0, f64::max);
        let sc = ev.cost_gradient.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for i in 0..x.len() {
            let (d, bound) = central(&f, &x, i, 1e-4, 0.0);
            // the bound is tight enough for the comparison to mean something
            assert!(bound[0] <= 1e-6 * sd && bound[1] <= 1e-6 * sc, "{bound:?}");
            assert!(
                (d[0] - ev.displacement_gradient[i]).abs() <= bound[0],
                "F={force} ∂Δ/∂x_{i}: {} vs {} (bound {:.1e})",
                ev.displacement_gradient[i],
                d[0],
                bound[0]
            );
            assert!(
                (d[1] - ev.cost_gradient[i]).abs() <= bound[1],
                "F={force} ∂D/∂x_{i}: {} vs {} (bound {:.1e})",
                ev.cost_gradient[i],
                d[1],
                bound[1]
            );
        }
    }
}

#[test]
fn hessian_matches_central_differences_of_the_gradient_for_a_body() {
    // node counts below and across the assembly's blocks of 32 nodes
    for (force, lambda, nodes) in [(0.0, 0.3, 20), (-0.5, 1.1, 72)] {
        let prob = BodyNonlinearProblem::new(random_body(), 0.4, 1.3, 2, force, 0.1).unwrap();
        let m = prob.actuated().len();
        let g = gait(m, 2, 0.15, 9);
        let inner = prob.problem();
        let hess = inner.lagrangian_hessian_of(&g, nodes, lambda).unwrap();
        let x = g.flat();
        let grad = |y: &[f64]| {
            let ev = inner
                .evaluate(&HarmonicGait::from_flat(m, 2, y), nodes)
                .unwrap();
            ev.displacement_gradient
                .iter()
                .zip(&ev.cost_gradient)
                .map(|(a, b)| a - lambda * b)
                .collect::<Vec<_>>()
        };
        let scale = hess.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
        let gmax = grad(&x).iter().map(|v| v.abs()).fold(0.0, f64::max);
        for j in 0..x.len() {
            let (d, bound) = central(&grad, &x, j, 1e-4, gmax);
            for i in 0..x.len() {
                let b = bound[i];
                assert!(b <= 1e-6 * scale);
                assert!(
                    (d[i] - hess[i][j]).abs() <= b,
                    "H[{i}][{j}] = {} vs {} (bound {b:.1e})",
                    hess[i][j],
                    d[i]
                );
            }
        }
    }
}

/// The trapezoid sums equal, node by node, the velocity and friction power of an independent
/// force balance (`BodyRef`: a dense linear system in the current configuration), and `Δx0`
/// equals the time integration of `Crawler::with_body` and the adaptive quadrature of eq. (12).
#[test]
fn quadratures_are_the_body_dynamics_and_its_friction_power() {
    for (w, force) in [(0.8, 0.0), (0.0, 0.9)] {
        let body = random_body();
        let t = 1.3;
        let prob = BodyNonlinearProblem::new(body.clone(), w, t, 3, force, 0.1).unwrap();
        let m = prob.actuated().len();
        let g = prob.embed(&gait(m, 3, 0.12, 21));
        let nodes = 256;
        let ev = prob.evaluate(&g, nodes).unwrap();
        let r = spec(&body);
        let (mut dx, mut cost) = (0.0, 0.0);
        for j in 0..nodes {
            let (e, rate) = strains(&g, t, t * j as f64 / nodes as f64);
            dx += r.velocity(&e, &rate, force);
            cost += r.dissipation(&e, &rate) + w * rate.iter().map(|v| v * v).sum::<f64>();
        }
        let h = t / nodes as f64;
        // the reference's LU: relative error ~ cond·(N+1)·ε per node
        let cond = r.condition(&strains(&g, t, 0.0).0);
        let tol = 1e3 * cond * f64::EPSILON;
        assert!(tol < 1e-9);
        assert!(
            rel(ev.displacement, dx * h, 1e-300) <= tol,
            "Δ {} vs {}",
            ev.displacement,
            dx * h
        );
        assert!(
            rel(ev.cost, cost * h, 1e-300) <= tol,
            "D {} vs {}",
            ev.cost,
            cost * h
        );
        // the trapezoid rule has converged on 256 nodes (geometric for periodic integrands)
        let ev2 = prob.evaluate(&g, 2 * nodes).unwrap();
        assert!(rel(ev.displacement, ev2.displacement, 1e-300) <= 1e-13);
        // time integration of the body's eq. (11): the ODE at rtol 1e-11 and the adaptive
        // Gauss–Legendre quadrature of eq. (12) at 1e-13
        let crawler = Crawler::with_body(body.clone());
        let hist = Fourier::new(vec![0.0; 6], g.cos.clone(), g.sin.clone(), t).unwrap();
        let opts = SimulationOptions {
            rtol: 1e-11,
            ..SimulationOptions::default()
        };
        let traj = simulate(&crawler, &hist, force, 1, &opts).unwrap();
        // default atol = rtol·L̄·N·max|ε|: the integrator's absolute scale, ×100 for the
        // global error over one period
        let atol = 1e-11 * body.total_length();
        assert!(
            (traj.displacement - ev.displacement).abs() <= 100.0 * atol,
            "ODE {} vs quadrature {}",
            traj.displacement,
            ev.displacement
        );
        let gl = period_displacement(&crawler, &hist, force, 1e-13).unwrap();
        assert!(
            rel(gl, ev.displacement, 1e-300) <= 1e-11,
            "{gl} vs {}",
            ev.displacement
        );
    }
}

/// At amplitude s → 0, `Δx0[sε]/s² → ∫ε̇·V_A ε dt` and `D[sε]/s² → ∫ε̇·G_A ε̇ dt` with the
/// small-deformation body matrices, the relative error O(s) (the cubic terms of a two-harmonic
/// gait do not vanish; in D the quartic term is as large at these amplitudes).
#[test]
fn quadratic_part_is_the_small_deformation_body_v_and_g() {
    let body = random_body();
    let (t, w, k) = (1.3, 0.7, 2);
    let prob = BodyNonlinearProblem::new(body.clone(), w, t, k, 0.0, 0.1).unwrap();
    let m = prob.actuated().len();
    let g = gait(m, k, 1.0, 7);
    let v = body_v_matrix(&body).unwrap();
    let gm = body_g_matrix(&body, w).unwrap();
    // ∫ε̇_i ε_j = Σ_k (T/2) kω (b_i a_j − a_i b_j), ∫ε̇_i ε̇_j = Σ_k (T/2)(kω)² (a_i a_j + b_i b_j)
    let omega = TAU / t;
    let (mut qv, mut qg) = (0.0, 0.0);
    for i in 0..m {
        for j in 0..m {
            for h in 0..k {
                let kw = omega * (h + 1) as f64;
                let (ai, bi, aj, bj) = (g.cos[i][h], g.sin[i][h], g.cos[j][h], g.sin[j][h]);
                qv += v[(i, j)] * 0.5 * t * kw * (bi * aj - ai * bj);
                qg += gm[(i, j)] * 0.5 * t * kw * kw * (ai * aj + bi * bj);
            }
        }
    }
    let errs: Vec<(f64, f64)> = [1e-2, 5e-3, 2.5e-3]
        .iter()
        .map(|&s| {
            let y: Vec<f64> = g.flat().iter().map(|v| v * s).collect();
            let ev = prob
                .evaluate(&HarmonicGait::from_flat(m, k, &y), 128)
                .unwrap();
            (
                ev.displacement / (s * s) / qv - 1.0,
                ev.cost / (s * s) / qg - 1.0,
            )
        })
        .collect();
    for e in errs.windows(2) {
        // Δx0: the cubic term dominates, the error halves with s
        let r = e[1].0 / e[0].0;
        assert!((r - 0.5).abs() < 0.05, "Δx0 O(s) ratio {r} ({errs:?})");
        // D: the cubic and quartic terms are of similar size here, so the ratio lies between
        // the O(s²) value 1/4 and the O(s) value 1/2
        let r = e[1].1 / e[0].1;
        assert!(r > 0.2 && r < 0.55, "D ratio {r} ({errs:?})");
    }
    assert!(errs[2].0.abs() < 1e-2 && errs[2].1.abs() < 1e-2, "{errs:?}");
}

/// As c → 0 the eigen gait's exact Δx0 over the body's small-deformation prediction λcT/2π
/// tends to 1 at O(c) (cubic terms vanish on first harmonics), and the optimum's gain over the
/// eigen gait is 1 + O(c) with K = 2 (module docs of `optim::nonlinear`).
#[test]
fn small_costs_approach_the_small_deformation_body_eigengait_at_rate_c() {
    let prob = BodyNonlinearProblem::new(heavy_head(), 1.0, 1.0, 2, 0.0, 0.1).unwrap();
    let costs = [4e-4, 1e-4, 2.5e-5];
    let runs: Vec<_> = costs
        .iter()
        .map(|&c| prob.solve(c, &SolveOptions::default()).unwrap().optimum)
        .collect();
    for w in runs.windows(2) {
        let lin = |o: &peristalsis_optim::NonlinearOptimum| {
            o.eigen_displacement / o.linear_prediction - 1.0
        };
        let r = lin(&w[0]) / lin(&w[1]);
        assert!((r / 4.0 - 1.0).abs() < 0.05, "eigen/linear − 1 ratio {r}");
        let r = (w[0].gain - 1.0) / (w[1].gain - 1.0);
        assert!((r / 4.0 - 1.0).abs() < 0.05, "gain − 1 ratio {r}");
        let r = (w[0].displacement / w[0].linear_prediction - 1.0)
            / (w[1].displacement / w[1].linear_prediction - 1.0);
        assert!((r / 4.0 - 1.0).abs() < 0.05, "optimum/linear − 1 ratio {r}");
    }
    let last = &runs[2];
    assert!((last.displacement / last.linear_prediction - 1.0).abs() < 1e-3);
}

/// ∇Δx0 − λ∇D with the least-squares λ, with the time-shift direction removed, relative to
/// `|Δx0|/‖x‖` — the KKT residual from `evaluate` alone.
fn kkt_residual(prob: &BodyNonlinearProblem, g: &HarmonicGait, nodes: usize) -> f64 {
    let ev = prob.evaluate(g, nodes).unwrap();
    let x = g.flat();
    let (m, k) = (g.segments(), g.harmonics());
    let omega = TAU / prob.problem().period;
    let mut tau = vec![0.0; x.len()];
    for n in 0..m {
        for h in 0..k {
            let i = (n * k + h) * 2;
            let kw = omega * (h + 1) as f64;
            tau[i] = kw * x[i + 1];
            tau[i + 1] = -kw * x[i];
        }
    }
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    // Gram–Schmidt of (∇D, τ), then project ∇Δx0
    let d = &ev.cost_gradient;
    let nd = dot(d, d).sqrt();
    let e1: Vec<f64> = d.iter().map(|v| v / nd).collect();
    let t2: Vec<f64> = tau
        .iter()
        .zip(&e1)
        .map(|(t, e)| t - dot(&tau, &e1) * e)
        .collect();
    let nt = dot(&t2, &t2).sqrt();
    let e2: Vec<f64> = t2.iter().map(|v| v / nt).collect();
    let gd = &ev.displacement_gradient;
    let (c1, c2) = (dot(gd, &e1), dot(gd, &e2));
    let r: Vec<f64> = (0..x.len())
        .map(|i| gd[i] - c1 * e1[i] - c2 * e2[i])
        .collect();
    dot(&r, &r).sqrt() * dot(&x, &x).sqrt() / ev.displacement.abs()
}

#[test]
fn optimum_of_a_body_with_a_passive_heavy_head_is_converged() {
    let body = heavy_head();
    let prob = BodyNonlinearProblem::new(body.clone(), 1.0, 1.0, 3, 0.0, 0.1).unwrap();
    let c = 2.0;
    let b = prob.solve(c, &SolveOptions::default()).unwrap();
    let o = &b.optimum;
    assert!(o.gradient_norm <= 1e-9, "gradient {}", o.gradient_norm);
    assert!(o.constraint_residual <= 1e-12);
    // different starts agree (the continuation, the rescaled and the perturbed eigen gait)
    assert!(o.starts_agreeing >= 2, "{:?}", o.starts);
    assert!(o.quadrature_check <= 1e-11);
    assert!(o.gain > 1.0 && o.displacement > 0.0);
    // the passive head has no strain; the gait is a large deformation
    assert!(
        b.gait.cos[0]
            .iter()
            .chain(&b.gait.sin[0])
            .all(|v| *v == 0.0)
    );
    assert_eq!(b.actuated, (1..8).collect::<Vec<_>>());
    assert!(o.min_stretch < 0.9, "min stretch {}", o.min_stretch);
    // the KKT residual from evaluate alone
    let kkt = kkt_residual(&prob, &o.gait, 2 * o.quadrature_nodes);
    assert!(kkt <= 1e-8, "KKT residual {kkt}");
    // independent: adaptive Gauss–Legendre on eq. (12) of the body (passive row zero)
    let crawler = Crawler::with_body(body);
    let hist = Fourier::new(vec![0.0; 8], b.gait.cos.clone(), b.gait.sin.clone(), 1.0).unwrap();
    let dx = period_displacement(&crawler, &hist, 0.0, 1e-13).unwrap();
    assert!(
        rel(dx, o.displacement, 1e-300) <= 1e-10,
        "{dx} vs {}",
        o.displacement
    );
    // a tighter tolerance does not change the reported digits
    let tight = prob
        .solve(
            c,
            &SolveOptions {
                tolerance: 1e-12,
                ..SolveOptions::default()
            },
        )
        .unwrap();
    assert!(rel(tight.optimum.displacement, o.displacement, 1e-300) <= 1e-13);
    // eq. (12) for the moduli: all N entries, the head's zero
    assert_eq!(b.moduli.len(), 8);
    assert_eq!(b.moduli[0], 0.0);
}

/// Equal values: μ = 1 is the homogeneous problem (same bits); μ ≠ 1 runs the body arithmetic
/// and equals the homogeneous problem at (w/μ, c/μ) with its cost μ times.
#[test]
fn equal_values_reduce_to_the_homogeneous_problem() {
    let (n, l, p, w, k, t) = (6, 0.9, 30.0, 0.5, 2, 1.0);
    let hom = NonlinearProblem::new(n, l, pmodel(p), w, t, k, 0.0, 1.0, 0.1).unwrap();
    let body = Body::uniform(n, l, pmodel(p), 1.0).unwrap();
    let prob = BodyNonlinearProblem::new(body, w, t, k, 0.0, 0.1).unwrap();
    assert!(prob.is_homogeneous());
    let (a, b) = (
        hom.solve(0.3, &SolveOptions::default()).unwrap(),
        prob.solve(0.3, &SolveOptions::default()).unwrap(),
    );
    assert_eq!(a.displacement.to_bits(), b.optimum.displacement.to_bits());
    assert_eq!(a.gait, b.gait);
    assert_eq!(a.iterations, b.optimum.iterations);

    let mu = 2.0;
    let force = 0.4;
    let hom = NonlinearProblem::new(n, l, pmodel(p), w / mu, t, k, force, mu, 0.1).unwrap();
    let body = Body::uniform(n, l, pmodel(p), mu).unwrap();
    let prob = BodyNonlinearProblem::new(body, w, t, k, force, 0.1).unwrap();
    assert!(!prob.is_homogeneous());
    let g = gait(n, k, 0.2, 3);
    let (ea, eb) = (
        hom.evaluate(&g, 128).unwrap(),
        prob.evaluate(&g, 128).unwrap(),
    );
    assert!(rel(eb.displacement, ea.displacement, 1e-300) <= 1e-13);
    assert!(rel(eb.cost, mu * ea.cost, 1e-300) <= 1e-13);
    let c = 0.3;
    let (a, b) = (
        hom.solve(c / mu, &SolveOptions::default()).unwrap(),
        prob.solve(c, &SolveOptions::default()).unwrap(),
    );
    // Δx0 is stationary at the optimum: the two arithmetics agree far below the tolerance
    assert!(rel(b.optimum.displacement, a.displacement, 1e-300) <= 1e-11);
    assert!(rel(b.optimum.cost, mu * a.cost, 1e-300) <= 1e-11);
    assert!(rel(b.optimum.multiplier * mu, a.multiplier, 1e-300) <= 1e-7);
    for (x, y) in b.optimum.moduli.iter().zip(&a.moduli) {
        assert!((x - y).abs() <= 1e-6 * a.moduli[0], "{x} vs {y}");
    }
}

#[test]
fn bad_bodies_are_refused_with_the_reason() {
    let two_passive = Body::new(3, 1.0, 1.0, 3.0, &[1, 3]).unwrap();
    assert!(matches!(
        BodyNonlinearProblem::new(two_passive, 1.0, 1.0, 2, 0.0, 0.1),
        Err(OptimError::TooFewActuated {
            actuated: 1,
            segments: 3
        })
    ));
    let grip = Body::new(3, 1.0, 1.0, f64::INFINITY, &[]).unwrap();
    assert!(matches!(
        BodyNonlinearProblem::new(grip, 1.0, 1.0, 2, 0.0, 0.1),
        Err(OptimError::InfiniteSegmentExponent { segment: 1 })
    ));
    let neutral = Body::new(3, vec![1.0, 2.0, 1.0], 1.0, 1.0, &[]).unwrap();
    assert!(matches!(
        BodyNonlinearProblem::new(neutral, 1.0, 1.0, 2, 0.0, 0.1),
        Err(OptimError::NoMotion)
    ));
    for m in [0.0, 1.0, f64::NAN] {
        match BodyNonlinearProblem::new(random_body(), 1.0, 1.0, 2, 0.0, m) {
            Err(OptimError::InvalidParameter { name, .. }) => assert_eq!(name, "margin"),
            other => panic!("{other:?}"),
        }
    }
    let prob = BodyNonlinearProblem::new(random_body(), 1.0, 1.0, 2, 0.0, 0.1).unwrap();
    let mut g = prob.embed(&gait(5, 2, 0.1, 1));
    g.sin[2][1] = 0.01;
    match prob.evaluate(&g, 64) {
        Err(OptimError::InvalidParameter { name, value, .. }) => {
            assert_eq!(name, "coefficients");
            assert_eq!(value, 0.01);
        }
        other => panic!("{other:?}"),
    }
}
