//! Optimal gaits of heterogeneous bodies (issue 20, `optim::body`): the body's `V` and `D(ε)`
//! against finite differences of an independent force balance and a polarised friction power,
//! the reduction to the homogeneous matrices and gaits with equal values, the restricted
//! eigenproblem against an independent nalgebra solve of the projected reference matrices, and
//! the predicted displacement against the nonlinear dynamics as the cost vanishes.

use super::hetero::BodySpec;
use faer::Mat;
use peristalsis_dynamics::{Body, Crawler, period_displacement};
use peristalsis_kinematics::Harmonics;
use peristalsis_optim::{
    BodyGait, BodyGaitProblem, CostMatrix, GaitProblem, OptimError, Solver,
    body_dissipation_matrix, body_g_matrix, body_v_matrix, g_matrix, restrict, v_matrix,
};
use peristalsis_suite::{BodyRef, pmodel, top_pencil_eigenpair};

pub(crate) fn max_abs(m: &Mat<f64>) -> f64 {
    let mut x: f64 = 0.0;
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            x = x.max(m[(i, j)].abs());
        }
    }
    x
}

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

pub(crate) fn problem(
    body: Body,
    w: f64,
    a: CostMatrix,
    b: CostMatrix,
    cost: f64,
) -> BodyGaitProblem {
    BodyGaitProblem {
        body,
        w,
        period: 1.0,
        cost,
        a,
        b,
    }
}

/// Heterogeneous test bodies: (lengths, μ, p, passive segments).
fn bodies() -> Vec<BodySpec> {
    vec![
        (vec![1.0, 0.5], vec![1.0, 3.0], vec![3.0, 0.5], vec![]),
        (
            vec![0.3, 1.1, 0.8, 2.0, 0.6],
            vec![3.0, 1.0, 1.0, 0.2, 1.0],
            vec![2.0, 2.0, 0.5, 7.0, 3.0],
            vec![1],
        ),
        (
            vec![1.0; 8],
            vec![3.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 5.0],
            vec![3.0; 8],
            vec![1, 8],
        ),
        (
            vec![0.5, 1.5, 1.0, 1.0, 0.25, 2.5, 0.7],
            vec![1.0, 2.0, 0.5, 1.0, 1.0, 1.0, 4.0],
            vec![2.0, 0.0, 1.0, 6.0, 1.5, 0.3, 2.0],
            vec![4],
        ),
    ]
}

/// The skew part of the reference Jacobian restricted to `keep`.
fn skew_restricted(jac: &[Vec<f64>], keep: &[usize]) -> Vec<Vec<f64>> {
    keep.iter()
        .map(|&k| {
            keep.iter()
                .map(|&j| 0.5 * (jac[k][j] - jac[j][k]))
                .collect()
        })
        .collect()
}

/// Finite-difference step of the reference Jacobian and its error bound relative to `max |V|`:
/// truncation `h² |∂³v|/6` with `|∂³c_n|/c_n ≤ (p+1)³ ≤ 512` for `p ≤ 7` gives `≤ 9e-9`,
/// rounding `ε/h ≈ 2e-11`; 1e-7 leaves a factor 10.
const FD_STEP: f64 = 1e-5;
const FD_TOL: f64 = 1e-7;

#[test]
fn body_v_is_the_skew_part_of_the_jacobian_of_an_independent_force_balance() {
    for (lengths, mus, ps, passive) in bodies() {
        let b = body(&lengths, &mus, &ps, &passive);
        let reference = BodyRef {
            lengths: lengths.clone(),
            mus: mus.clone(),
            ps: ps.clone(),
        };
        let keep = b.actuated_indices();
        let want = skew_restricted(&reference.velocity_jacobian(FD_STEP), &keep);
        let got = body_v_matrix(&b).unwrap();
        assert_eq!(got.nrows(), keep.len());
        let scale = max_abs(&got);
        assert!(scale > 0.0);
        for x in 0..keep.len() {
            for y in 0..keep.len() {
                assert!(
                    (got[(x, y)] - want[x][y]).abs() <= FD_TOL * scale,
                    "N = {}, ({x}, {y}): {} vs {}",
                    lengths.len(),
                    got[(x, y)],
                    want[x][y]
                );
            }
        }
    }
}

#[test]
fn body_dissipation_is_the_polarised_friction_power() {
    let mut rng = super::hetero::uniform(0xd155);
    for (lengths, mus, ps, passive) in bodies() {
        let n = lengths.len();
        let b = body(&lengths, &mus, &ps, &passive);
        let reference = BodyRef {
            lengths: lengths.clone(),
            mus: mus.clone(),
            ps: ps.clone(),
        };
        let keep = b.actuated_indices();
        for trial in 0..4 {
            let mut e: Vec<f64> = (0..n).map(|_| 0.8 * rng() - 0.4).collect();
            if trial == 0 {
                e = vec![0.0; n];
            }
            for &s in &passive {
                e[s - 1] = 0.0;
            }
            let got = body_dissipation_matrix(&b, &e).unwrap();
            let want = reference.dissipation_matrix(&e);
            // both exact up to rounding: the reference's LU (cond·(N+1)·ε of the node
            // velocities, squared into d₁ and polarised: ×16) and the library's O(N) sums
            let scale = max_abs(&got);
            let tol = scale
                * f64::EPSILON
                * (16.0 * reference.condition(&e) * (n + 1) as f64 + 32.0 * n as f64);
            for (x, &i) in keep.iter().enumerate() {
                for (y, &j) in keep.iter().enumerate() {
                    assert!(
                        (got[(x, y)] - want[i][j]).abs() <= tol,
                        "N = {n}, trial {trial}, ({i}, {j}): {} vs {} (tol {tol:e})",
                        got[(x, y)],
                        want[i][j]
                    );
                }
            }
            if trial == 0 {
                let g = body_g_matrix(&b, 0.7).unwrap();
                for x in 0..keep.len() {
                    for y in 0..keep.len() {
                        let d = if x == y { 0.7 } else { 0.0 };
                        assert_eq!(g[(x, y)], got[(x, y)] + d);
                    }
                }
            }
        }
    }
}

/// Equal values: the body's matrices are the paper's closed forms to rounding (`D` carries `μ`,
/// the homogeneous `G` is at `μ = 1`), and with passive segments their actuated blocks.
#[test]
fn equal_values_give_the_homogeneous_matrices_to_rounding() {
    for (n, l, p, mu, passive) in [
        (2, 1.0, 0.0, 1.0, vec![]),
        (7, 0.37, 3.0, 1.0, vec![]),
        (30, 1.7, 40.0, 2.5, vec![]),
        (9, 1.0, 3.0, 1.0, vec![1]),
        (12, 0.8, 0.5, 0.4, vec![1, 6, 12]),
    ] {
        let b = Body::new(n, l, mu, p, &passive).unwrap();
        let keep = b.actuated_indices();
        let v = restrict(&v_matrix(n, l, pmodel(p)).unwrap(), &keep);
        let w = 0.3;
        // μ D₁(0) + w I = μ G₁(w/μ)
        let g1 = restrict(&g_matrix(n, l, w / mu).unwrap(), &keep);
        let (bv, bg) = (body_v_matrix(&b).unwrap(), body_g_matrix(&b, w).unwrap());
        // both forms are sums of O(N) terms of one sign (V: the two products of the docs)
        let (sv, sg) = (max_abs(&v), mu * max_abs(&g1));
        let tol = 16.0 * n as f64 * f64::EPSILON;
        for x in 0..keep.len() {
            for y in 0..keep.len() {
                assert!(
                    (bv[(x, y)] - v[(x, y)]).abs() <= tol * sv,
                    "V, N = {n}: {} vs {}",
                    bv[(x, y)],
                    v[(x, y)]
                );
                assert!(
                    (bg[(x, y)] - mu * g1[(x, y)]).abs() <= tol * sg,
                    "G, N = {n}: {} vs {}",
                    bg[(x, y)],
                    mu * g1[(x, y)]
                );
            }
        }
    }
}

fn same_bits(a: &peristalsis_optim::OptimalGait, b: &peristalsis_optim::OptimalGait) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(a.eigen.lambda.to_bits(), b.eigen.lambda.to_bits());
    assert_eq!(a.harmonic, b.harmonic);
    assert_eq!(bits(&a.moduli), bits(&b.moduli));
    assert_eq!(bits(&a.phases), bits(&b.phases));
    assert_eq!(bits(&a.phase_steps), bits(&b.phase_steps));
    assert_eq!(
        a.predicted_displacement.to_bits(),
        b.predicted_displacement.to_bits()
    );
    assert_eq!(a.ipd, b.ipd);
    assert_eq!(a.harmonics_examined, b.harmonics_examined);
}

/// A uniform body of `μ = 1` is the paper's problem: every solver gives `GaitProblem`'s bits,
/// with every cost case (the harmonic search included) and the band.
#[test]
fn a_uniform_body_gives_the_gait_problems_bits() {
    let cases = [
        (CostMatrix::Zero, CostMatrix::Dissipation),
        (CostMatrix::Identity, CostMatrix::Zero),
        (CostMatrix::Identity, CostMatrix::Dissipation),
        (CostMatrix::Dissipation, CostMatrix::Identity),
    ];
    for (n, l, p) in [(6, 1.0, 3.0), (30, 0.6, 20.0)] {
        for (a, bm) in cases {
            let gp = GaitProblem {
                segments: n,
                length: l,
                friction: pmodel(p),
                w: 0.5,
                period: 1.0,
                cost: 0.1,
                a,
                b: bm,
            };
            let bp = gp.for_body(Body::uniform(n, l, pmodel(p), 1.0).unwrap());
            for solver in [Solver::Dense, Solver::Structured, Solver::Auto] {
                let got = bp.solve_with(solver).unwrap();
                same_bits(&got.gait, &gp.solve_with(solver).unwrap());
                assert_eq!(got.solver, solver.resolve(n));
                assert_eq!(got.moduli, got.gait.moduli);
            }
        }
        let gp = GaitProblem {
            segments: n,
            length: l,
            friction: pmodel(p),
            w: 0.5,
            period: 1.0,
            cost: 0.1,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        };
        let bp = gp.for_body(Body::uniform(n, l, pmodel(p), 1.0).unwrap());
        for solver in [Solver::Dense, Solver::Structured] {
            let (got, want) = (bp.band(2, solver).unwrap(), gp.band(2, solver).unwrap());
            assert_eq!(got.next.to_bits(), want.next.to_bits());
            for (g, w) in got.gaits.iter().zip(&want.gaits) {
                same_bits(&g.gait, w);
            }
        }
    }
}

/// A uniform body of coefficient `μ`: `G = μ G₁(w/μ)`, so `λ = λ₁(w/μ)/μ` (module docs of
/// `optim::body`); the dense path solves a different matrix (`μ·G₁`), so to rounding.
#[test]
fn a_uniform_body_of_coefficient_mu_scales_the_eigenvalue() {
    let (n, l, p, w, mu) = (8, 0.9, 4.0, 0.6, 2.5);
    let gp = GaitProblem {
        segments: n,
        length: l,
        friction: pmodel(p),
        w: w / mu,
        period: 1.0,
        cost: 0.2,
        a: CostMatrix::Zero,
        b: CostMatrix::Dissipation,
    };
    let want = gp.solve().unwrap();
    let mut bp = gp.for_body(Body::uniform(n, l, pmodel(p), mu).unwrap());
    bp.w = w;
    for solver in [Solver::Dense, Solver::Structured] {
        let got = bp.solve_with(solver).unwrap();
        let rel = (got.gait.eigen.lambda * mu - want.eigen.lambda).abs() / want.eigen.lambda;
        assert!(rel <= 1e-13, "{solver:?}: relative {rel:e}");
        // the same gait shape; its amplitudes scale as 1/√μ at the same cost
        for k in 0..n {
            let r = got.moduli[k] * mu.sqrt() - want.moduli[k];
            assert!(r.abs() <= 1e-10 * want.moduli[k].max(1e-300), "modulus {k}");
        }
    }
}

/// Passive segments get modulus 0, phase 0; the all-segment arrays are the actuated gait's.
fn check_embedding(g: &BodyGait, b: &Body) {
    assert_eq!(g.actuated, b.actuated_indices());
    for s in b.passive_segments() {
        assert_eq!(g.moduli[s - 1], 0.0);
        assert_eq!(g.phases[s - 1], 0.0);
        assert_eq!(g.amplitudes[s - 1].re, 0.0);
        assert_eq!(g.amplitudes[s - 1].im, 0.0);
    }
    for (j, &i) in g.actuated.iter().enumerate() {
        assert_eq!(g.moduli[i], g.gait.moduli[j]);
        assert_eq!(g.phases[i], g.gait.phases[j]);
    }
}

/// The restricted optimum against an independent computation: the reference `V` (finite
/// differences of the force balance) and `D(0)` (polarised friction power) of all `N`
/// segments, the passive rows and columns removed, solved by nalgebra (Cholesky, the real
/// embedding of the Hermitian pencil, `SymmetricEigen`). Bound: `M = D(0) + wI ≥ wI`, so
/// `|δλ| ≤ ‖L⁻¹δV L⁻ᵀ‖₂ ≤ ‖δV‖_F / w ≤ M·FD_TOL·max|V| / w` (plus `D`'s rounding, far below).
#[test]
fn the_restricted_optimum_matches_an_independent_dense_solve() {
    let w = 0.5;
    for (lengths, mus, ps, passive) in bodies() {
        let n = lengths.len();
        let b = body(&lengths, &mus, &ps, &passive);
        let reference = BodyRef {
            lengths: lengths.clone(),
            mus: mus.clone(),
            ps: ps.clone(),
        };
        let keep = b.actuated_indices();
        let m = keep.len();
        let v_ref = skew_restricted(&reference.velocity_jacobian(FD_STEP), &keep);
        let d_ref = reference.dissipation_matrix(&vec![0.0; n]);
        let g_ref: Vec<Vec<f64>> = keep
            .iter()
            .map(|&i| {
                keep.iter()
                    .map(|&j| d_ref[i][j] + if i == j { w } else { 0.0 })
                    .collect()
            })
            .collect();
        let (lambda_ref, e_ref, second_ref) = top_pencil_eigenpair(&v_ref, &g_ref);
        let vmax = v_ref.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
        let tol = m as f64 * FD_TOL * vmax / w;
        let pr = problem(b.clone(), w, CostMatrix::Zero, CostMatrix::Dissipation, 0.1);
        let got = pr.solve_with(Solver::Auto).unwrap();
        assert_eq!(got.solver, Solver::Dense);
        check_embedding(&got, &b);
        let lambda = got.gait.eigen.lambda;
        assert!(
            (lambda - lambda_ref).abs() <= tol,
            "N = {n}: λ {lambda} vs {lambda_ref} (tol {tol:e})"
        );
        // the eigenvector: |e_n| (normalised e^H G e = 1 both) up to the gap's amplification
        let gap = if m > 2 {
            lambda_ref - second_ref
        } else {
            lambda_ref
        };
        let emax = e_ref.iter().fold(0.0f64, |a, (x, y)| a.max(x.hypot(*y)));
        for (j, (x, y)) in e_ref.iter().enumerate() {
            let mine = got.gait.eigen.vector[j].norm();
            assert!(
                (mine - x.hypot(*y)).abs() <= 10.0 * tol / gap * emax,
                "N = {n}, |e_{j}|: {mine} vs {}",
                x.hypot(*y)
            );
        }
        // the harmonic search (A = I, B = G) over the same pencil: its λ is that of
        // (iV, I + s_k G) at the harmonic found
        let both = problem(
            b.clone(),
            w,
            CostMatrix::Identity,
            CostMatrix::Dissipation,
            0.1,
        )
        .solve()
        .unwrap();
        let k = both.gait.harmonic;
        let s = (std::f64::consts::TAU * k as f64).powi(2);
        let mk: Vec<Vec<f64>> = (0..m)
            .map(|x| {
                (0..m)
                    .map(|y| s * g_ref[x][y] + if x == y { 1.0 } else { 0.0 })
                    .collect()
            })
            .collect();
        let (lk, _, _) = top_pencil_eigenpair(&v_ref, &mk);
        assert!(
            (both.gait.eigen.lambda - lk).abs() <= m as f64 * FD_TOL * vmax,
            "N = {n}, k = {k}: {} vs {lk}",
            both.gait.eigen.lambda
        );
        // every harmonic examined is below the optimum, and the search stopped by its bound
        for &(_, d) in &both.gait.harmonics_examined {
            assert!(d <= both.gait.predicted_displacement);
        }
    }
}

/// The predicted displacement `2πλc/T` against the nonlinear dynamics of the body (eq. 11 of
/// `dynamics::body`, quadrature) driven by the optimal gait: the relative error is `O(ε²) = O(c)`
/// (the cubic terms average out over a harmonic), so it falls 4× for a 4× smaller cost.
#[test]
fn the_predicted_displacement_is_the_nonlinear_one_as_the_cost_vanishes() {
    for (lengths, mus, ps, passive) in [
        (
            vec![1.0; 10],
            [vec![3.0], vec![1.0; 9]].concat(),
            vec![8.0; 10],
            vec![1],
        ),
        (
            vec![0.6, 1.2, 1.0, 0.8, 1.4, 1.0, 0.9],
            vec![1.0, 2.0, 0.5, 1.0, 1.0, 3.0, 1.0],
            vec![4.0, 6.0, 3.0, 5.0, 4.0, 8.0, 6.0],
            vec![4],
        ),
    ] {
        let b = body(&lengths, &mus, &ps, &passive);
        let crawler = Crawler::with_body(b.clone());
        let mut errs = Vec::new();
        for c in [1e-2, 2.5e-3, 6.25e-4] {
            let g = problem(b.clone(), 1.0, CostMatrix::Zero, CostMatrix::Dissipation, c)
                .solve()
                .unwrap();
            let h = Harmonics::new(g.moduli.clone(), g.phases.clone(), 1.0).unwrap();
            let actual = period_displacement(&crawler, &h, 0.0, 1e-13).unwrap();
            assert!(actual > 0.0, "the right-moving gait moves right");
            let predicted = g.gait.predicted_displacement;
            errs.push((actual - predicted).abs() / predicted);
        }
        for w in errs.windows(2) {
            let ratio = w[0] / w[1];
            assert!(
                (ratio - 4.0).abs() < 0.4,
                "errors {errs:?}: ratio {ratio} for a 4× smaller cost"
            );
        }
        assert!(errs[2] < 1e-2, "{errs:?}");
    }
}

#[test]
fn bad_body_problems_are_refused_with_reasons() {
    let hetero = body(&[1.0, 2.0, 1.0], &[1.0; 3], &[2.0; 3], &[]);
    let pr = problem(
        hetero.clone(),
        1.0,
        CostMatrix::Zero,
        CostMatrix::Dissipation,
        1.0,
    );
    let err = pr.solve_with(Solver::Structured).unwrap_err();
    assert!(
        matches!(&err, OptimError::StructuredNeedsHomogeneousBody { reason } if reason.contains("segment 2 has length 2")),
        "{err}"
    );
    let one = body(&[1.0; 3], &[1.0; 3], &[2.0; 3], &[1, 3]);
    assert_eq!(
        problem(one, 1.0, CostMatrix::Zero, CostMatrix::Dissipation, 1.0)
            .solve()
            .unwrap_err(),
        OptimError::TooFewActuated {
            actuated: 1,
            segments: 3
        }
    );
    let inf = body(&[1.0; 3], &[1.0, 2.0, 1.0], &[f64::INFINITY; 3], &[]);
    assert_eq!(
        problem(inf, 1.0, CostMatrix::Zero, CostMatrix::Dissipation, 1.0)
            .solve()
            .unwrap_err(),
        OptimError::InfiniteSegmentExponent { segment: 1 }
    );
    let neutral = body(&[1.0, 2.0, 1.0], &[1.0; 3], &[1.0; 3], &[]);
    assert_eq!(
        problem(neutral, 1.0, CostMatrix::Zero, CostMatrix::Dissipation, 1.0)
            .solve()
            .unwrap_err(),
        OptimError::NoMotion
    );
    assert_eq!(
        problem(hetero.clone(), 1.0, CostMatrix::Zero, CostMatrix::Zero, 1.0)
            .solve()
            .unwrap_err(),
        OptimError::NoCost
    );
    assert!(matches!(
        problem(
            hetero,
            1.0,
            CostMatrix::Identity,
            CostMatrix::Dissipation,
            1.0
        )
        .band(1, Solver::Dense)
        .unwrap_err(),
        OptimError::InvalidParameter { name: "band", .. }
    ));
}
