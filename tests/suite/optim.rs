//! The small-deformation optimal-control results of sections 2.2 and 3.2: matrices against the
//! dynamics crate, the eigen solver against an independent solver, the optimal gait against
//! the nonlinear dynamics as the cost vanishes, and the symmetry theorems as property tests.

use faer::Mat;
use peristalsis_dynamics::{Crawler, period_displacement};
use peristalsis_kinematics::Harmonics;
use peristalsis_optim::{
    CostMatrix, GaitProblem, OptimError, Solver, dissipation_matrix, g_matrix, ipd_fit,
    largest_eigenpair, reflect, v_matrix,
};
use peristalsis_suite::{brute_force_optimum, dissipation_by_quadrature, pmodel};
use proptest::prelude::*;
use std::f64::consts::TAU;

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn max_abs(m: &Mat<f64>) -> f64 {
    let mut x: f64 = 0.0;
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            x = x.max(m[(i, j)].abs());
        }
    }
    x
}

fn problem(n: usize, p: f64, w: f64, a: CostMatrix, b: CostMatrix, cost: f64) -> GaitProblem {
    GaitProblem {
        segments: n,
        length: 1.0,
        friction: pmodel(p),
        w,
        period: 1.0,
        cost,
        a,
        b,
    }
}

#[test]
fn v_closed_form_is_the_skew_part_of_the_jacobian_of_v() {
    for (n, l, p) in [
        (2, 1.0, 0.0),
        (5, 0.7, 3.0),
        (12, 1.3, 100.0),
        (9, 1.0, 0.5),
    ] {
        let crawler = Crawler::new(n, l, pmodel(p), 1.0).unwrap();
        let h = 1e-6;
        let mut jac = vec![vec![0.0; n]; n];
        for k in 0..n {
            let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
            plus[k] = h;
            minus[k] = -h;
            let (mut vp, mut vm) = (vec![0.0; n], vec![0.0; n]);
            crawler.velocity_coefficients(&plus, &mut vp).unwrap();
            crawler.velocity_coefficients(&minus, &mut vm).unwrap();
            for i in 0..n {
                jac[i][k] = (vp[i] - vm[i]) / (2.0 * h);
            }
        }
        let v = v_matrix(n, l, pmodel(p)).unwrap();
        let scale = max_abs(&v);
        for i in 0..n {
            for j in 0..n {
                let skw = 0.5 * (jac[i][j] - jac[j][i]);
                assert!(
                    (skw - v[(i, j)]).abs() <= 1e-8 * scale,
                    "N={n} p={p} ({i},{j}): {skw} vs {}",
                    v[(i, j)]
                );
            }
        }
    }
}

#[test]
fn g_closed_form_is_the_exact_dissipation_at_rest_plus_w() {
    for (n, l, w) in [(2, 1.0, 0.0), (7, 0.6, 1.5), (20, 1.0, 10.0)] {
        for p in [0.0, 5.0] {
            let crawler = Crawler::new(n, l, pmodel(p), 1.0).unwrap();
            let d = dissipation_matrix(&crawler, &vec![0.0; n]).unwrap();
            let g = g_matrix(n, l, w).unwrap();
            let scale = max_abs(&g);
            for i in 0..n {
                for j in 0..n {
                    let dd = d[(i, j)] + if i == j { w } else { 0.0 };
                    assert!(
                        (dd - g[(i, j)]).abs() <= 1e-13 * scale,
                        "N={n} ({i},{j}): {dd} vs {}",
                        g[(i, j)]
                    );
                }
            }
        }
    }
}

#[test]
fn exact_dissipation_matches_quadrature_of_the_friction_power() {
    let strain = [0.2, -0.3, 0.1, 0.35, -0.15];
    let rate = [0.4, -0.9, 1.3, 0.2, -0.5];
    for p in [0.0, 2.0, 7.5] {
        let crawler = Crawler::new(5, 0.8, pmodel(p), 1.0).unwrap();
        let d = dissipation_matrix(&crawler, &strain).unwrap();
        let mut quad_form = 0.0;
        for i in 0..5 {
            for j in 0..5 {
                quad_form += rate[i] * d[(i, j)] * rate[j];
            }
        }
        let reference = dissipation_by_quadrature(&strain, &rate, 0.8, p, 4000);
        assert!(
            (quad_form - reference).abs() <= 1e-7 * reference,
            "p={p}: {quad_form} vs {reference}"
        );
    }
}

/// The IPD fit a solve reports (relative errors from the amplitudes and tables of phasors)
/// against the definition evaluated directly, `|ρ_n e^{iϑ_n} − ρ̄ e^{i(nϑ* + ϑ₀)}|/ρ_n` with
/// the unwrapped phases and one `from_polar` each, and against [`ipd_fit`] from the moduli and
/// steps (the same regression, so the same bits for `ρ̄`, `ϑ*`, `ϑ₀`); the mirrored fit
/// against [`ipd_fit`] of the negated steps. Both evaluations round `nϑ* + ϑ₀` once, so they
/// may differ by `ε nπ ρ̄/ρ_n`.
#[test]
fn the_reported_ipd_fit_is_the_definition() {
    let cases = [
        (40, 3.0, 0.1, CostMatrix::Identity, Solver::Dense),
        (
            1000,
            100.0,
            1.0,
            CostMatrix::Dissipation,
            Solver::Structured,
        ),
        (
            20_001,
            100.0,
            1.0,
            CostMatrix::Dissipation,
            Solver::Structured,
        ),
        (3000, 0.3, 0.5, CostMatrix::Identity, Solver::Structured),
    ];
    for (n, p, w, b, solver) in cases {
        let g = problem(n, p, w, CostMatrix::Zero, b, 1.0)
            .solve_with(solver)
            .unwrap();
        let fit = &g.ipd;
        let plain = ipd_fit(&g.moduli, &g.phase_steps);
        assert_eq!(
            [fit.rho, fit.step, fit.theta0].map(f64::to_bits),
            [plain.rho, plain.step, plain.theta0].map(f64::to_bits),
            "N = {n}"
        );
        let mut theta = 0.0;
        let mut worst = 0.0f64;
        for i in 0..n {
            if i > 0 {
                theta += g.phase_steps[i - 1];
            }
            let rho_n = g.moduli[i];
            let here = faer::c64::from_polar(rho_n, theta);
            let fitted = faer::c64::from_polar(fit.rho, (i + 1) as f64 * fit.step + fit.theta0);
            let want = (here - fitted).norm() / rho_n;
            let tol =
                8.0 * f64::EPSILON * (1.0 + (n as f64) * std::f64::consts::PI) * fit.rho / rho_n;
            for got in [fit.relative_errors[i], plain.relative_errors[i]] {
                assert!(
                    (got - want).abs() <= tol,
                    "N = {n}, segment {i}: {got:e} against {want:e}"
                );
            }
            worst = worst.max(want);
        }
        assert_eq!(
            fit.max_relative_error.to_bits(),
            fit.relative_errors
                .iter()
                .copied()
                .fold(0.0, f64::max)
                .to_bits()
        );
        assert!(
            (fit.max_relative_error - worst).abs() <= 1e-9 * worst.max(1.0),
            "N = {n}"
        );
        let steps: Vec<f64> = g.phase_steps.iter().map(|s| -s).collect();
        let left = ipd_fit(&g.moduli, &steps);
        let mirrored = fit.mirrored(&g.phase_steps).unwrap();
        assert_eq!(mirrored.step.to_bits(), left.step.to_bits(), "N = {n}");
        assert_eq!(mirrored.theta0.to_bits(), left.theta0.to_bits(), "N = {n}");
        for (a, b) in mirrored.relative_errors.iter().zip(&left.relative_errors) {
            let tol = 8.0 * f64::EPSILON * (1.0 + (n as f64) * std::f64::consts::PI) * 1e3;
            assert!(
                (a - b).abs() <= tol * (1.0 + a.abs()),
                "N = {n}: {a:e} against {b:e}"
            );
        }
    }
}

#[test]
fn eigenpair_has_small_residual_and_matches_an_independent_solver() {
    for (n, p, w) in [(3, 0.0, 1.0), (15, 100.0, 1.0), (40, 3.0, 0.1)] {
        let v = v_matrix(n, 1.0, pmodel(p)).unwrap();
        let g = g_matrix(n, 1.0, w).unwrap();
        let e = largest_eigenpair(&v, &g, "G").unwrap();
        assert!(e.residual < 1e-13 * n as f64, "residual {}", e.residual);
        // independent: the best displacement over harmonic 1 with cost 1 and A = 0 is λ T/(2π)
        let (best, k) = brute_force_optimum(&rows(&v), None, Some(&rows(&g)), 1.0, 1.0, 1);
        assert_eq!(k, 1);
        let predicted = e.lambda / TAU;
        assert!(
            (best - predicted).abs() <= 1e-10 * predicted,
            "{best} vs {predicted}"
        );
    }
}

#[test]
fn paper_case_prediction_matches_an_independent_optimum() {
    for (n, p, w, t) in [(15, 100.0, 1.0, 1.0), (8, 0.0, 10.0, 2.0)] {
        let mut pr = problem(n, p, w, CostMatrix::Zero, CostMatrix::Dissipation, 0.3);
        pr.period = t;
        let gait = pr.solve().unwrap();
        assert_eq!(gait.harmonic, 1);
        let v = v_matrix(n, 1.0, pmodel(p)).unwrap();
        let g = g_matrix(n, 1.0, w).unwrap();
        let (best, _) = brute_force_optimum(&rows(&v), None, Some(&rows(&g)), t, 0.3, 3);
        assert!(
            (gait.predicted_displacement - best).abs() <= 1e-10 * best,
            "{} vs {best}",
            gait.predicted_displacement
        );
        // Δx0 = λ_B c T / 2π
        assert!(
            (gait.predicted_displacement - gait.eigen.lambda * 0.3 * t / TAU).abs() <= 1e-12 * best
        );
    }
}

#[test]
fn both_cost_terms_pick_a_single_harmonic_which_brute_force_confirms() {
    // A = identity, B = dissipation with a period long enough that k* > 1
    for (n, t) in [(6, 1.0), (6, 30.0), (10, 80.0)] {
        let mut pr = problem(
            n,
            3.0,
            0.5,
            CostMatrix::Identity,
            CostMatrix::Dissipation,
            0.2,
        );
        pr.period = t;
        let gait = pr.solve().unwrap();
        let v = v_matrix(n, 1.0, pmodel(3.0)).unwrap();
        let g = g_matrix(n, 1.0, 0.5).unwrap();
        let id = Mat::<f64>::identity(n, n);
        let kmax = gait.harmonic + 3;
        let (best, kbest) =
            brute_force_optimum(&rows(&v), Some(&rows(&id)), Some(&rows(&g)), t, 0.2, kmax);
        assert_eq!(kbest, gait.harmonic, "T={t}");
        assert!(
            (gait.predicted_displacement - best).abs() <= 1e-9 * best,
            "T={t}: {} vs {best}",
            gait.predicted_displacement
        );
        if t > 10.0 {
            assert!(
                gait.harmonic > 1,
                "T={t}: expected a higher harmonic, got {}",
                gait.harmonic
            );
        }
    }
}

/// The search over harmonics ends by `k ≤ λ_B c T/(2π Δ_1) + 1`; a search that could pass
/// `MAX_HARMONIC` is refused up front. The `scenario_wide` finding (L = 1.68·10⁻¹¹⁸,
/// w = 1.5·10⁻¹⁷⁸: B ≈ 0 against A = I; that length is now refused, 10⁻⁹⁰ makes the same
/// case) had scanned 100000 eigenproblems and reported the last
/// as optimal. A long period with the optimum at a high harmonic is still solved, and brute
/// force over every harmonic up to past it agrees.
#[test]
fn harmonic_search_is_refused_when_it_cannot_end_and_exact_when_it_can() {
    let mut pr = problem(
        10,
        0.0,
        1.535e-178,
        CostMatrix::Identity,
        CostMatrix::Dissipation,
        1.0,
    );
    pr.length = 1e-90;
    match pr.solve() {
        Err(OptimError::HarmonicSearch { bound, max }) => {
            assert_eq!(max, peristalsis_optim::gait::MAX_HARMONIC);
            assert!(bound > max as f64, "{bound:e}");
        }
        other => panic!("{other:?}"),
    }
    let (n, t) = (6, 300.0);
    let mut pr = problem(
        n,
        3.0,
        0.5,
        CostMatrix::Identity,
        CostMatrix::Dissipation,
        0.2,
    );
    pr.period = t;
    let gait = pr.solve().unwrap();
    assert!(gait.harmonic >= 5, "k* = {}", gait.harmonic);
    let v = v_matrix(n, 1.0, pmodel(3.0)).unwrap();
    let g = g_matrix(n, 1.0, 0.5).unwrap();
    let id = Mat::<f64>::identity(n, n);
    let (best, kbest) = brute_force_optimum(
        &rows(&v),
        Some(&rows(&id)),
        Some(&rows(&g)),
        t,
        0.2,
        gait.harmonic + 3,
    );
    assert_eq!(kbest, gait.harmonic);
    assert!((gait.predicted_displacement - best).abs() <= 1e-9 * best);
}

#[test]
fn frequency_prescribed_case_b_zero() {
    let gait = problem(9, 50.0, 1.0, CostMatrix::Identity, CostMatrix::Zero, 0.4)
        .solve()
        .unwrap();
    let v = v_matrix(9, 1.0, pmodel(50.0)).unwrap();
    let id = Mat::<f64>::identity(9, 9);
    let (best, _) = brute_force_optimum(&rows(&v), Some(&rows(&id)), None, 1.0, 0.4, 1);
    assert!((gait.predicted_displacement - best).abs() <= 1e-10 * best);
    // Δx0 = 2π λ_A c / T
    assert!((gait.predicted_displacement - TAU * gait.eigen.lambda * 0.4).abs() <= 1e-12 * best);
}

fn nonlinear_displacement(
    n: usize,
    p: f64,
    gait: &peristalsis_optim::OptimalGait,
    period: f64,
) -> f64 {
    let sub = period / gait.harmonic as f64;
    let h = Harmonics::new(gait.moduli.clone(), gait.phases.clone(), sub).unwrap();
    let c = Crawler::new(n, 1.0, pmodel(p), 1.0).unwrap();
    gait.harmonic as f64 * period_displacement(&c, &h, 0.0, 1e-13).unwrap()
}

#[test]
fn nonlinear_displacement_approaches_the_prediction_linearly_in_the_cost() {
    let (n, p) = (10, 20.0);
    let mut errs = Vec::new();
    for c in [1e-2, 2.5e-3, 6.25e-4] {
        let gait = problem(n, p, 1.0, CostMatrix::Zero, CostMatrix::Dissipation, c)
            .solve()
            .unwrap();
        let actual = nonlinear_displacement(n, p, &gait, 1.0);
        assert!(actual > 0.0, "the right-moving gait moves right");
        errs.push((actual - gait.predicted_displacement).abs() / gait.predicted_displacement);
    }
    // cubic terms average out over a harmonic: the relative error is O(ε²) = O(c)
    for w in errs.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (ratio - 4.0).abs() < 0.4,
            "errors {errs:?}: ratio {ratio} for a 4× smaller cost"
        );
    }
    assert!(errs[2] < 1e-2);
}

#[test]
fn bad_problems_are_refused_with_reasons() {
    assert_eq!(
        problem(5, 1.0, 1.0, CostMatrix::Zero, CostMatrix::Dissipation, 1.0)
            .solve()
            .unwrap_err(),
        OptimError::NoMotion
    );
    assert_eq!(
        problem(5, 2.0, 1.0, CostMatrix::Zero, CostMatrix::Zero, 1.0)
            .solve()
            .unwrap_err(),
        OptimError::NoCost
    );
    match problem(
        5,
        2.0,
        -50.0,
        CostMatrix::Zero,
        CostMatrix::Dissipation,
        1.0,
    )
    .solve()
    {
        Err(OptimError::NotPositiveDefinite { matrix, .. }) => assert!(matrix.contains("G")),
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        problem(1, 2.0, 1.0, CostMatrix::Zero, CostMatrix::Dissipation, 1.0).solve(),
        Err(OptimError::InvalidParameter {
            name: "segments",
            ..
        })
    ));
    assert!(matches!(
        problem(
            5,
            f64::INFINITY,
            1.0,
            CostMatrix::Zero,
            CostMatrix::Dissipation,
            1.0
        )
        .solve(),
        Err(OptimError::InvalidParameter { name: "p", .. })
    ));
}

fn params() -> impl Strategy<Value = (usize, f64, f64, f64)> {
    (
        2usize..=60,
        0.3..3.0f64,
        prop_oneof![0.0..0.95f64, 1.05..200.0f64],
        0.0..20.0f64,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn matrices_have_the_papers_symmetries((n, l, p, w) in params()) {
        let v = v_matrix(n, l, pmodel(p)).unwrap();
        let g = g_matrix(n, l, w).unwrap();
        let kvk = reflect(&v);
        let kgk = reflect(&g);
        let (sv, sg) = (max_abs(&v), max_abs(&g));
        for i in 0..n {
            for j in 0..n {
                prop_assert!((v[(i, j)] + v[(j, i)]).abs() <= 1e-15 * sv, "V skew");
                prop_assert!((kvk[(i, j)] + v[(i, j)]).abs() <= 1e-15 * sv, "KᵀVK = −V");
                prop_assert!((g[(i, j)] - g[(j, i)]).abs() <= 1e-15 * sg, "G symmetric");
                prop_assert!((kgk[(i, j)] - g[(i, j)]).abs() <= 1e-13 * sg, "G centrosymmetric");
            }
        }
        prop_assert!(g.llt(faer::Side::Lower).is_ok(), "G positive definite");
        // V is proportional to p − 1
        let v2 = v_matrix(n, l, pmodel(2.0 * p + 1.0)).unwrap();
        for i in 0..n {
            for j in 0..n {
                prop_assert!((v2[(i, j)] * (p - 1.0) - v[(i, j)] * (2.0 * p)).abs() <= 1e-13 * sv.max(1e-300) * (2.0 * p).max(1.0));
            }
        }
    }

    #[test]
    fn optimal_gait_is_reflection_symmetric((n, l, p, w) in params()) {
        let mut pr = problem(n, p, w, CostMatrix::Zero, CostMatrix::Dissipation, 1.0);
        pr.length = l;
        let gait = pr.solve().unwrap();
        let rho_max = gait.moduli.iter().copied().fold(0.0, f64::max);
        for i in 0..n {
            prop_assert!((gait.moduli[i] - gait.moduli[n - 1 - i]).abs() <= 1e-8 * rho_max, "moduli symmetric");
        }
        let m = n - 1;
        for i in 0..m {
            let d = peristalsis_optim::wrap_angle(gait.phase_steps[i] - gait.phase_steps[m - 1 - i]);
            prop_assert!(d.abs() <= 1e-7, "phase steps symmetric: {} vs {}", gait.phase_steps[i], gait.phase_steps[m - 1 - i]);
        }
    }

    #[test]
    fn no_random_gait_of_the_same_cost_beats_the_optimum(
        (n, l, p, w) in params(), seed in prop::collection::vec(-1.0..1.0f64, 240)
    ) {
        let mut pr = problem(n, p, w, CostMatrix::Zero, CostMatrix::Dissipation, 1.0);
        pr.length = l;
        let gait = pr.solve().unwrap();
        let v = v_matrix(n, l, pmodel(p)).unwrap();
        let g = g_matrix(n, l, w).unwrap();
        // a random gait with harmonics 1..=2: a_k = x_k + i y_k, scaled to cost 1 (T = 1)
        let mut disp = 0.0;
        let mut cost = 0.0;
        for k in 1..=2usize {
            let x: Vec<f64> = (0..n).map(|i| seed[(4 * i + 2 * (k - 1)) % 240]).collect();
            let y: Vec<f64> = (0..n).map(|i| seed[(4 * i + 2 * (k - 1) + 1 + 7 * k) % 240]).collect();
            let s = (TAU * k as f64).powi(2);
            for i in 0..n {
                for j in 0..n {
                    disp += TAU * k as f64 * x[i] * v[(i, j)] * y[j];
                    cost += 0.5 * s * g[(i, j)] * (x[i] * x[j] + y[i] * y[j]);
                }
            }
        }
        prop_assume!(cost > 0.0);
        prop_assert!(disp / cost <= gait.predicted_displacement * (1.0 + 1e-12));
    }
}
