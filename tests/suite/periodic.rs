//! The periodic crawler (section 3.2 "The Edge-Effect", "Wavenumber"): circulant u-matrices,
//! the quasi-circulant corrections, the FFT mode eigenvalues against a dense eigensolve, and
//! the relation between the optimal wavenumber and the paper's formula.

use faer::Mat;
use peristalsis_optim::periodic::{circulant_rows, mode_eigenvalues};
use peristalsis_optim::{
    largest_eigenpair, optimal_wavenumber, periodic_optimum, periodic_optimum_with, u_matrices,
    wavenumber_formula,
};
use peristalsis_suite::pmodel;
use proptest::prelude::*;

fn max_abs(m: &Mat<f64>) -> f64 {
    let mut x: f64 = 0.0;
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            x = x.max(m[(i, j)].abs());
        }
    }
    x
}

#[test]
fn u_star_matrices_are_circulant_and_corrections_live_in_the_last_row_and_column() {
    for (n, p, w) in [(3, 0.0, 0.0), (8, 100.0, 10.0), (21, 3.0, 0.5)] {
        let u = u_matrices(n, 1.0, pmodel(p), w).unwrap();
        let (cv, cg) = circulant_rows(n, 1.0, pmodel(p), w).unwrap();
        for (m, row) in [(&u.v_u_star, &cv), (&u.g_u_star, &cg)] {
            let s = max_abs(m);
            for i in 0..n {
                for j in 0..n {
                    // circulant: M_ij = c_{(j − i) mod N}, with c the O(N) first row
                    assert!(
                        (m[(i, j)] - row[(j + n - i) % n]).abs() <= 1e-12 * s,
                        "N={n} ({i},{j})"
                    );
                }
            }
        }
        for (e, s) in [(&u.e_v, max_abs(&u.v_u)), (&u.e_g, max_abs(&u.g_u))] {
            for i in 0..n - 1 {
                for j in 0..n - 1 {
                    assert!(
                        e[(i, j)].abs() <= 1e-12 * s,
                        "N={n}: E has an entry at ({i},{j})"
                    );
                }
            }
            assert!(max_abs(e) > 1e-6 * s, "the correction is not zero");
        }
    }
}

#[test]
fn fft_mode_eigenvalues_match_a_dense_eigensolve() {
    for n in [3usize, 8, 17, 40, 80] {
        for (p, w) in [(100.0, 1.0), (0.0, 10.0), (5.0, 0.0)] {
            let u = u_matrices(n, 1.0, pmodel(p), w).unwrap();
            // the constant vector spans the common kernel; adding 𝟙𝟙ᵀ to G_u* makes it definite
            // without moving the other eigenvalues
            let g = Mat::from_fn(n, n, |i, j| u.g_u_star[(i, j)] + 1.0);
            let dense = largest_eigenpair(&u.v_u_star, &g, "G_u* + 11ᵀ").unwrap();
            let opt = periodic_optimum(n, 1.0, pmodel(p), w).unwrap();
            assert!(
                (dense.lambda - opt.eigenvalue).abs() <= 1e-11 * opt.eigenvalue,
                "N={n} p={p} w={w}: dense {} vs FFT {}",
                dense.lambda,
                opt.eigenvalue
            );
            // the dense eigenvector is the Fourier mode of the optimal wavenumber
            let e = &dense.vector;
            let k = opt.wavenumber as f64;
            let step = std::f64::consts::TAU * k / n as f64;
            for i in 1..n {
                let r = e[i] / e[i - 1];
                assert!((r.norm() - 1.0).abs() < 1e-8, "equal moduli");
                let d = (r.arg().abs() - step).abs();
                assert!(
                    d < 1e-8 || opt.wavenumber * 2 == n,
                    "phase step ±2πk/N: {} vs {step}",
                    r.arg()
                );
            }
        }
    }
}

#[test]
fn wavenumber_limits() {
    // w = 0: κ = N/3 exactly; w → ∞: κ → 0 and the wavenumber is 1
    for n in [9, 30, 99] {
        assert!((wavenumber_formula(n, 1.0, 0.0) - n as f64 / 3.0).abs() < 1e-12);
        let k = periodic_optimum(n, 1.0, pmodel(100.0), 0.0)
            .unwrap()
            .wavenumber;
        assert_eq!(k, n / 3, "N={n}");
        assert_eq!(
            periodic_optimum(n, 1.0, pmodel(100.0), 1e6)
                .unwrap()
                .wavenumber,
            1
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The optimal wavenumber is ⌊κ⌋ or ⌈κ⌉ (clamped to 1..=N/2), κ the paper's formula, the
    /// mode eigenvalue is unimodal in k, and neither depends on p.
    #[test]
    fn wavenumber_is_floor_or_ceil_of_the_formula(
        n in 3usize..=250, w in prop_oneof![Just(0.0), 1e-3..1e3f64], l in 0.3..3.0f64, p in prop_oneof![0.0..0.9f64, 1.5..300.0f64]
    ) {
        let opt = periodic_optimum(n, l, pmodel(p), w).unwrap();
        let kappa = wavenumber_formula(n, l, w);
        let half = n / 2;
        let lo = (kappa.floor() as usize).clamp(1, half);
        let hi = (kappa.ceil() as usize).clamp(1, half);
        prop_assert!(opt.wavenumber == lo || opt.wavenumber == hi, "N={} w={}: k*={} κ={}", n, w, opt.wavenumber, kappa);
        let mu: Vec<f64> = opt.mode_eigenvalues[1..=half].iter().map(|m| m.abs()).collect();
        let peak = opt.wavenumber - 1;
        for i in 0..mu.len().saturating_sub(1) {
            if i < peak { prop_assert!(mu[i] <= mu[i + 1] * (1.0 + 1e-12)); }
            if i >= peak { prop_assert!(mu[i + 1] <= mu[i] * (1.0 + 1e-12)); }
        }
        let other = periodic_optimum(n, l, pmodel(if p < 1.0 { 7.0 } else { 0.2 }), w).unwrap();
        prop_assert_eq!(other.wavenumber, opt.wavenumber);
    }
}

#[test]
fn mode_eigenvalues_pair_up() {
    let mu = mode_eigenvalues(12, 1.0, pmodel(100.0), 1.0).unwrap();
    for k in 1..12 {
        assert!((mu[k] + mu[12 - k]).abs() <= 1e-12 * mu[1].abs());
    }
}

#[test]
fn two_segments_cannot_crawl_periodically() {
    assert!(matches!(
        periodic_optimum(2, 1.0, pmodel(3.0), 1.0),
        Err(peristalsis_optim::OptimError::InvalidParameter {
            name: "segments",
            ..
        })
    ));
}

/// The O(1) closed-form path (`optimal_wavenumber`) agrees with the FFT of the circulant first
/// rows on the whole Figure 10 grid (N = 3..250, w = 0 and 60 log-spaced values in [1e-3, 1e2]),
/// for both costs and for p on either side of 1: same wavenumber, eigenvalue to 1e-11 relative (the FFT's rounding
/// grows with N: about 1e-12 at N = 250 with the identity cost, whose k = 1 mode is ill-scaled).
/// A different wavenumber is accepted only at a genuine tie (eigenvalues equal to 1e-12).
#[test]
fn closed_form_wavenumber_matches_the_fft_path_on_the_figure_10_grid() {
    let mut ws = vec![0.0];
    ws.extend((0..60).map(|i| 10f64.powf(-3.0 + 5.0 * i as f64 / 59.0)));
    let mut ties = 0;
    let mut worst: f64 = 0.0;
    for &(p, l) in &[(100.0, 1.0), (0.3, 0.7)] {
        for identity in [false, true] {
            for n in 3..=250 {
                for &w in &ws {
                    let fft = periodic_optimum_with(n, l, pmodel(p), w, identity).unwrap();
                    let (k, mu) = optimal_wavenumber(n, l, pmodel(p), w, identity).unwrap();
                    let rel = (mu - fft.eigenvalue).abs() / fft.eigenvalue;
                    worst = worst.max(rel);
                    assert!(
                        rel <= 1e-11,
                        "N={n} w={w} p={p}: μ {mu} vs {}",
                        fft.eigenvalue
                    );
                    if k != fft.wavenumber {
                        let other = fft.mode_eigenvalues[k].abs();
                        assert!(
                            (other - fft.eigenvalue).abs() <= 1e-12 * fft.eigenvalue,
                            "N={n} w={w} p={p}: k {k} vs {}",
                            fft.wavenumber
                        );
                        ties += 1;
                    }
                }
            }
        }
    }
    // ties are exceptional (κ exactly half-way between two integers)
    assert!(ties <= 10, "{ties} ties");
    eprintln!("closed form vs FFT: worst relative difference {worst:.1e}, {ties} ties");
}

/// `continuum_limit` against the FFT path: at N segments the periodic optimum's `μ·N` is a
/// sample of `|p − 1| sin θ/(L ĝ(θ))` on the grid `θ = 2πk/N`, so it lies below the supremum Λ,
/// by `O((Δθ)²)` = `O(N⁻²)` since the grid point nearest `θ*` is within `π/N`; and a brute scan
/// of the mode eigenvalues at many N never exceeds Λ.
#[test]
fn continuum_limit_bounds_and_is_approached_by_the_fft_optimum() {
    for &(l, p, w) in &[
        (1.0, 100.0, 1.0),
        (0.5, 0.0, 0.0),
        (2.0, 5.0, 10.0),
        (1.0, 100.0, 0.0),
    ] {
        let (theta, limit) = peristalsis_optim::continuum_limit(l, pmodel(p), w).unwrap();
        let n = 2000;
        let opt = periodic_optimum(n, l, pmodel(p), w).unwrap();
        let mu_n = opt.eigenvalue * n as f64;
        let rel = (limit - mu_n) / limit;
        assert!(
            rel >= -1e-12,
            "(L, p, w) = ({l}, {p}, {w}): μN = {mu_n} above Λ = {limit}"
        );
        // the second-order gap, with room: |d²/dθ² log(sin θ/ĝ)| ≲ 3 near θ* here
        let bound = 3.0 * (std::f64::consts::PI / n as f64).powi(2);
        assert!(
            rel <= bound,
            "(L, p, w) = ({l}, {p}, {w}): μN = {mu_n}, Λ = {limit}, rel {rel:e} > {bound:e}"
        );
        // θ* is the optimal mode's angle to within the grid spacing
        let th_k = std::f64::consts::TAU * opt.wavenumber as f64 / n as f64;
        assert!((th_k - theta).abs() <= std::f64::consts::TAU / n as f64);
        for m in [7, 16, 33, 250] {
            let o = periodic_optimum(m, l, pmodel(p), w).unwrap();
            assert!(o.eigenvalue * m as f64 <= limit * (1.0 + 1e-12));
        }
    }
    assert!(peristalsis_optim::continuum_limit(1.0, pmodel(1.0), 1.0).is_err());
    assert!(peristalsis_optim::continuum_limit(1.0, pmodel(2.0), -1.0).is_err());
}
