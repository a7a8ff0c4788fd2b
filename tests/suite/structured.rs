//! The structured O(N log N) solver (issue 7) against dense linear algebra: its pieces (mode
//! eigenvalues of the circulants, edge vectors) against the dense u-matrices, its eigenvalue
//! counts against a dense eigensolve at many shifts (including shifts on a diagonal zero), and
//! its top eigenpairs against the dense solver, with every kernel the CPU runs.
//!
//! Tolerances come from stated error bounds, never from one CPU's last bits (the kernels and
//! rustfft's planners round differently): the solver's accuracy requirement
//! [`RESIDUAL_BOUND`], a-posteriori eigenvalue bounds from residuals ([`eigenvalue_bound`]),
//! or rounding bounds `c·N·ε` whose constant is given where they are used.

use faer::{Mat, Side, c64};
use peristalsis_optim::matrices::{g_matrix, v_matrix};
use peristalsis_optim::periodic::{j_finite, j_periodic};
use peristalsis_optim::structured::ldl_inertia;
use peristalsis_optim::{Cost, Kernel, StructuredPencil, largest_eigenpair, with_kernel};
use peristalsis_suite::pmodel;
use proptest::prelude::*;

/// The accuracy the structured solver is built to, for every N, kernel and CPU: the relative
/// residual `‖(iV − λM)e‖ / (‖V‖_F ‖e‖) ≤ 1e-10` of its eigenpairs. Rounding leaves 2e-16 to
/// 2e-13 up to N = 8·10⁴ with the portable and AVX2 kernels (printed by
/// `every_kernel_solves_the_representative_problems` and `near_pole_eigenpairs_are_refined`).
const RESIDUAL_BOUND: f64 = 1e-10;

/// A tenth of [`RESIDUAL_BOUND`], for the eigenpairs next to a mode eigenvalue (N = 20000,
/// p = 100, L = 1, w = 1): the defect the refinement cures (a wrong count next to the pole,
/// the first eigenvector's residual 3.8e-10) lies 38 times above it, rounding (≤ 1.8e-13 on
/// the kernels measured) 50 times below.
const NEAR_POLE_BOUND: f64 = RESIDUAL_BOUND / 10.0;

/// An a-posteriori bound on `|λ − λ_j|` for the eigenvalue `λ_j` of `(iV, M)` nearest `lambda`,
/// from the vector `e` (any normalisation) and `μ ≤ λ_min(M)` (`w` for `G = D(0) + wI`, whose
/// `D(0)` is positive semidefinite; 1 for `I`). With `M = LLᴴ` the Hermitian `L⁻¹(iV)L⁻ᴴ`
/// has, for `x = Lᴴe` and `r = iVe − λMe`, an eigenvalue within
/// `δ = ‖L⁻¹r‖/‖x‖ ≤ ‖r‖/√(μ eᴴMe)` of `λ` (the residual bound for Hermitian matrices); when
/// `lambda` is the Rayleigh quotient of `e` and `gap` a lower bound on its distance to every
/// other eigenvalue, within `δ²/gap` (Kato–Temple). `‖r‖` is the O(N) residual sweep's plus
/// a bound on that sweep's rounding, `8√N·ε(‖Ve‖ + |λ|‖Me‖)` (its prefix sums and products:
/// the probabilistic bound `√N·ε` of a sum of N terms, Higham & Mary 2019, with a constant 8
/// for the two products and the difference); `16ε|λ|` covers the rounding of `λ` itself (the
/// Rayleigh quotient's compensated sums).
fn eigenvalue_bound(
    sp: &StructuredPencil,
    lambda: f64,
    e: &[c64],
    mu: f64,
    gap: Option<f64>,
) -> f64 {
    let norm = |x: &[c64]| x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let (ve, me) = (sp.apply_v(e), sp.apply_cost(e));
    let ehme: f64 = e.iter().zip(&me).map(|(a, b)| (a.conj() * b).re).sum();
    let en = norm(e);
    let rounding =
        8.0 * (e.len() as f64).sqrt() * f64::EPSILON * (norm(&ve) + lambda.abs() * norm(&me));
    let r = sp.residual(lambda, e) * sp.v_frobenius() * en + rounding;
    let delta = r / (mu * ehme).sqrt();
    let q = match gap {
        Some(g) if g > 0.0 => delta.min(delta * delta / g),
        _ => delta,
    };
    q + 16.0 * f64::EPSILON * lambda.abs()
}

/// `μ ≤ λ_min(M)` of [`eigenvalue_bound`].
fn cost_floor(cost: Cost) -> f64 {
    match cost {
        Cost::Dissipation { w } => w,
        Cost::Identity => 1.0,
    }
}

fn cost_matrix(n: usize, l: f64, cost: Cost) -> Mat<f64> {
    match cost {
        Cost::Dissipation { w } => g_matrix(n, l, w).unwrap(),
        Cost::Identity => Mat::identity(n, n),
    }
}

/// All eigenvalues of (iV, M), ascending, by a dense Cholesky reduction to the Hermitian L⁻¹(iV)L⁻ᴴ.
fn dense_eigenvalues(v: &Mat<f64>, m: &Mat<f64>) -> Vec<f64> {
    let n = v.nrows();
    let l = m.llt(Side::Lower).unwrap().L().to_owned();
    // explicit inverse of L by solving L X = I
    let mut x = Mat::<f64>::identity(n, n);
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(
        l.as_ref(),
        x.as_mut(),
        faer::Par::Seq,
    );
    let s = &x * v * x.transpose();
    let h = Mat::<c64>::from_fn(n, n, |i, j| c64::new(0.0, 0.5 * (s[(i, j)] - s[(j, i)])));
    h.self_adjoint_eigenvalues(Side::Lower).unwrap()
}

const CASES: [(f64, f64, Cost); 5] = [
    (100.0, 1.0, Cost::Dissipation { w: 1.0 }),
    (0.3, 0.7, Cost::Dissipation { w: 0.0 }),
    (5.0, 1.3, Cost::Dissipation { w: 10.0 }),
    (100.0, 1.0, Cost::Identity),
    (0.0, 2.0, Cost::Dissipation { w: 0.1 }),
];

#[test]
fn pieces_match_the_dense_u_matrices() {
    for n in [2usize, 3, 4, 7, 16, 61, 300] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let v = v_matrix(n, l, pmodel(p)).unwrap();
            let m = cost_matrix(n, l, cost);
            let (j, jp) = (j_finite(n, l), j_periodic(n, l));
            let (vu, mu) = (j.transpose() * &v * &j, j.transpose() * &m * &j);
            let (vs, ms) = (jp.transpose() * &v * &jp, jp.transpose() * &m * &jp);
            // scales of the u-matrices: the largest entries of V and M over L²
            let entry_max = |x: &Mat<f64>| {
                (0..n)
                    .flat_map(|i| (0..n).map(move |j| (i, j)))
                    .map(|(i, j)| x[(i, j)].abs())
                    .fold(0.0, f64::max)
            };
            let scale_v = entry_max(&v) / (l * l);
            let scale_m = entry_max(&m) / (l * l);
            let (dv, dm) = sp.mode_eigenvalues();
            // Bounds of this test: the closed forms are the same bits on every kernel, the dense
            // references are sums of N (or N²) products of entries ≤ scale, so their rounding is
            // ≤ N·ε·scale per sum (Higham, Accuracy and Stability, §3.1); 1e-12·N·scale (and
            // 1e-12·scale for the few-term entries of JᵀVJ) leave a factor ≥ 15 over that at
            // N ≤ 300. f_k^H C f_k / N for the dense circulants, all k at once: diag(F^H C F)
            let f = Mat::<c64>::from_fn(n, n, |i, k| {
                c64::from_polar(1.0, std::f64::consts::TAU * ((i * k) % n) as f64 / n as f64)
            });
            let ivs = Mat::<c64>::from_fn(n, n, |i, j| c64::new(0.0, vs[(i, j)]));
            let msc = Mat::<c64>::from_fn(n, n, |i, j| c64::new(ms[(i, j)], 0.0));
            let (cvf, cmf) = (&ivs * &f, &msc * &f);
            let nf = n as f64;
            for k in 0..n {
                let (mut qv, mut qm) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
                for a in 0..n {
                    qv += f[(a, k)].conj() * cvf[(a, k)];
                    qm += f[(a, k)].conj() * cmf[(a, k)];
                }
                assert!(
                    (qv.re / nf - dv[k]).abs() <= 1e-12 * scale_v * nf,
                    "N={n} p={p} k={k}: iv̂ {} vs {}",
                    dv[k],
                    qv.re / nf
                );
                assert!(
                    (qm.re / nf - dm[k]).abs() <= 1e-12 * scale_m * nf,
                    "N={n} k={k}: m̂ {} vs {}",
                    dm[k],
                    qm.re / nf
                );
            }
            let (a, g) = sp.edge_vectors();
            let last = n - 1;
            for i in 0..n {
                // E_V = a e_Nᵀ − e_N aᵀ and E_G = g e_Nᵀ + e_N gᵀ: read them off the last column
                let ev = vu[(i, last)] - vs[(i, last)];
                let eg = mu[(i, last)] - ms[(i, last)];
                if i < last {
                    assert!(
                        (ev - a[i]).abs() <= 1e-12 * scale_v.max(a[i].abs()),
                        "N={n} a[{i}]"
                    );
                    assert!(
                        (eg - g[i]).abs() <= 1e-12 * scale_m.max(g[i].abs()),
                        "N={n} g[{i}]"
                    );
                } else {
                    assert!(ev.abs() <= 1e-12 * scale_v);
                    assert!(
                        (eg - 2.0 * g[i]).abs() <= 1e-12 * scale_m.max(g[i].abs()),
                        "N={n} g[last]"
                    );
                }
                // and nothing else differs
                for jx in 0..last {
                    if i < last {
                        assert!((vu[(i, jx)] - vs[(i, jx)]).abs() <= 1e-12 * scale_v);
                        assert!((mu[(i, jx)] - ms[(i, jx)]).abs() <= 1e-12 * scale_m.max(1e-300));
                    }
                }
            }
            // the O(N) products by V and M against the dense ones
            let x: Vec<c64> = (0..n)
                .map(|i| c64::new((i as f64 * 0.7).sin(), (i as f64 * 0.3).cos()))
                .collect();
            let (vx, mx) = (sp.apply_v(&x), sp.apply_cost(&x));
            let vmax = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| v[(i, j)].abs())
                .fold(0.0, f64::max);
            let mmax = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| m[(i, j)].abs())
                .fold(0.0, f64::max);
            for i in 0..n {
                let dvx: c64 = (0..n).map(|jx| x[jx] * v[(i, jx)]).sum();
                let dmx: c64 = (0..n).map(|jx| x[jx] * m[(i, jx)]).sum();
                assert!(
                    (vx[i] - dvx).norm() <= 1e-12 * vmax * n as f64,
                    "N={n} Vx[{i}]"
                );
                assert!(
                    (mx[i] - dmx).norm() <= 1e-12 * mmax * n as f64,
                    "N={n} Mx[{i}]"
                );
            }
            // a plain sum of N² positive terms (the same bits on every CPU): its rounding is
            // ≤ N·ε relative by the probabilistic bound (Higham & Mary 2019), 6.7e-14 at N = 300
            let vf: f64 = (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| v[(i, j)].powi(2))
                .sum::<f64>()
                .sqrt();
            assert!((sp.v_frobenius() - vf).abs() <= 1e-12 * vf.max(1e-300));
        }
    }
}

#[test]
fn counts_match_dense_eigenvalues_at_many_shifts() {
    for n in [2usize, 3, 5, 8, 13, 40, 101] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let ev = dense_eigenvalues(
                &v_matrix(n, l, pmodel(p)).unwrap(),
                &cost_matrix(n, l, cost),
            );
            let top = ev[n - 1].abs().max(ev[0].abs());
            let mut shifts: Vec<f64> = ev.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
            shifts.extend([1.5 * top, -1.5 * top, 0.37 * top, -0.61 * top]);
            // shifts on a zero of the diagonal: σ = i v̂_k / m̂_k, a periodic mode eigenvalue
            let (dv, dm) = sp.mode_eigenvalues();
            shifts.extend((1..n).filter(|&k| dm[k] > 0.0).map(|k| dv[k] / dm[k]));
            let mut checked = 0;
            for s in shifts {
                // skip shifts within rounding of an eigenvalue of the pencil: the dense
                // eigenvalues are within c·N·ε·top of the exact ones (a backward-stable Hermitian
                // eigensolve after the reduction), 1e-9·top is c = 4.5e4 at N = 101; farther
                // shifts have exact counts
                if ev.iter().any(|&e| (e - s).abs() <= 1e-9 * top) {
                    continue;
                }
                let expected = ev.iter().filter(|&&e| e > s).count();
                assert_eq!(
                    sp.count_above(s).unwrap(),
                    expected,
                    "N={n} p={p} {cost:?} σ={s}"
                );
                checked += 1;
            }
            assert!(checked >= n.saturating_sub(1), "N={n}: {checked} shifts");
        }
    }
}

#[test]
fn top_eigenpairs_match_the_dense_solver() {
    for n in [3usize, 10, 57, 200, 1000] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let s = sp.largest_eigenpair().unwrap();
            let v = v_matrix(n, l, pmodel(p)).unwrap();
            let m = cost_matrix(n, l, cost);
            let d = largest_eigenpair(&v, &m, "M").unwrap();
            // λ against λ within the two a-posteriori bounds (`eigenvalue_bound`), with
            // μ ≤ λ_min(M) from a dense eigensolve of M less its error bound N·ε·‖M‖₂ (w = 0
            // has no simpler floor)
            let mu = match cost {
                Cost::Identity => 1.0,
                Cost::Dissipation { w } => {
                    let ev = m.self_adjoint_eigenvalues(Side::Lower).unwrap();
                    let floor = ev[0] - n as f64 * f64::EPSILON * ev[n - 1];
                    floor.max(w)
                }
            };
            assert!(mu > 0.0, "N={n} p={p} {cost:?}: no floor for λ_min(M)");
            let bs = eigenvalue_bound(&sp, s.lambda, &s.vector, mu, Some(s.lambda - s.second));
            let bd = eigenvalue_bound(&sp, d.lambda, &d.vector, mu, None);
            let rel = (s.lambda - d.lambda).abs() / d.lambda;
            assert!(
                (s.lambda - d.lambda).abs() <= bs + bd,
                "N={n} p={p} {cost:?}: λ {} vs {} ({rel:.1e}; bounds {bs:.1e}, {bd:.1e})",
                s.lambda,
                d.lambda
            );
            // and the bound is sharp enough to tell λ₁ from λ₂
            assert!(
                bs + bd < 0.5 * (s.lambda - s.second),
                "N={n} p={p} {cost:?}"
            );
            // λ₂ from the full dense spectrum: a backward-stable Hermitian eigensolve of the
            // reduced matrix H (‖H‖ = λ₁) is within c·N·ε·λ₁ of each eigenvalue (Weyl), the
            // bisected λ₂ within 2ε; 1e-11 is c = 225 at N = 200
            if n <= 200 {
                let ev = dense_eigenvalues(&v, &m);
                assert!(
                    (s.second - ev[n - 2]).abs() <= 1e-11 * d.lambda,
                    "N={n}: λ₂ {} vs {}",
                    s.second,
                    ev[n - 2]
                );
            } else {
                // the dense solver's λ₂ = √(λ₂²) from SᵀS, whose eigenvalues are within
                // c·N·ε·λ₁²: relative error c·N·ε/2 for λ₂ ≈ λ₁; 1e-10 is c = 900 at N = 1000
                assert!(
                    (s.second - d.second).abs() <= 1e-10 * d.lambda,
                    "N={n}: λ₂ {} vs {}",
                    s.second,
                    d.second
                );
            }
            assert!(
                s.residual <= RESIDUAL_BOUND,
                "N={n} p={p} {cost:?}: residual {:.1e}",
                s.residual
            );
            // both eigenvectors are M-normalised; they agree up to a phase within the bound the
            // gap allows (Davis–Kahan): 1 − |e_s^H M e_d| ≤ (‖r‖/(gap·λ))² with r the M⁻¹-norm
            // residual, here with the factor 1e3 for ‖M^{-1/2}‖ and both vectors, and a floor
            // 1e-6 (an angle of 1.4e-3) for the dense vector, whose residual is not used
            let md: Vec<c64> = (0..n)
                .map(|i| (0..n).map(|j| d.vector[j] * m[(i, j)]).sum())
                .collect();
            let overlap: c64 = s.vector.iter().zip(&md).map(|(a, b)| a.conj() * b).sum();
            let gap = d.lambda - d.second;
            assert!(
                (1.0 - overlap.norm()).abs()
                    <= 1e-6_f64.max(1e3 * (s.residual * sp.v_frobenius() / gap).powi(2)),
                "N={n} p={p} {cost:?}: |overlap| = {} (gap {gap:.2e})",
                overlap.norm()
            );
        }
    }
}

/// The fused pass of `refine` (strains, normalisation and residual together) gives the vector of
/// `eigenvector` (which uses the same pass, so this part guards the call sites) and the residual
/// of the separate `residual` sweep: at the eigenvalue (both at rounding level) and
/// at a shift off it by 1e-6 relative, where the residual (~1e-7 of `‖V‖‖e‖`) is the shift's
/// error and both must agree to 1e-4 relative (the two evaluations round differently, and `Ve`,
/// `λMe` cancel to the residual; a wrong term would be off by O(1) of it).
#[test]
fn the_fused_residual_is_the_residual_of_the_eigenvector() {
    for n in [3usize, 10, 57, 1000, 2000, 20_000] {
        for (p, l, cost) in CASES {
            let sp = StructuredPencil::new(n, l, pmodel(p), cost).unwrap();
            let top = sp.largest_eigenvalues(1).unwrap()[0];
            for shift in [top, top * (1.0 + 1e-6)] {
                let z = sp.fourier_eigenvector(shift).unwrap();
                // at the eigenvalue: the Rayleigh quotient (what `refine` does)
                let lambda = if shift == top {
                    sp.fourier_rayleigh_quotient(&z)
                } else {
                    shift
                };
                let (e, r) = sp.strains_and_residual(z, lambda).unwrap();
                // `eigenvector` takes this pass for the cost G; for the identity cost it takes
                // the skew-circulant form (`identity_cost_eigenpairs_stay_at_rounding`)
                if !matches!(cost, Cost::Identity) {
                    let want = sp.eigenvector(shift).unwrap();
                    // one kernel on both sides: the two vectors differ by the rounding of their
                    // normalisations (a few ε), 1e-13 leaves a factor ~100
                    let diff: f64 = e.iter().zip(&want).map(|(a, b)| (a - b).norm_sqr()).sum();
                    let size: f64 = want.iter().map(|b| b.norm_sqr()).sum();
                    assert!(
                        diff.sqrt() <= 1e-13 * size.sqrt(),
                        "N={n} p={p} {cost:?}: vectors differ by {:.1e}",
                        (diff / size).sqrt()
                    );
                }
                let r_want = sp.residual(lambda, &e);
                // (with the identity cost the u-form's residual grows like N²ε: 4e-11 at
                // N = 1000, 5e-10 at 2000; module docs of `structured`, "Accuracy of the
                // eigenvector", which is why the solver does not use it there)
                let bounded = n <= 1000 || !matches!(cost, Cost::Identity);
                if shift == top && n <= 2000 && bounded {
                    assert!(
                        r <= RESIDUAL_BOUND && r_want <= RESIDUAL_BOUND,
                        "N={n} p={p} {cost:?}: {r:e} {r_want:e}"
                    );
                }
                if shift != top {
                    assert!(
                        r > 1e-9,
                        "N={n} p={p} {cost:?}: residual {r:e} off the eigenvalue"
                    );
                }
                // rounding-level residuals (~1e-15, growing with N through the prefix sums,
                // which the fused sweep adds in eight ranges and `residual` in one) may differ
                // by any factor; larger ones agree. Both sweeps evaluate one vector with the same
                // operations on every kernel; the floor is 0.045·N·ε (N ≥ 1000), within the
                // worst-case bound N·ε of the sweeps' sums
                let floor = 1e-14 * (n as f64 / 1000.0).max(1.0);
                assert!(
                    (r - r_want).abs() <= 1e-4 * r_want + floor,
                    "N={n} p={p} {cost:?}: residual {r:e} against {r_want:e}"
                );
            }
        }
    }
}

/// The identity cost (`M = I`) by the skew-circulant form of `iV` (`structured::skew`): the
/// top eigenvalues against the dense solver, every residual of the band at rounding up to
/// N = 10⁶ (the u-form gave 1.5e-9 at 2·10⁴ and an inconsistent eigenpair at 10⁵), and the
/// top eigenvalue against its continuum limit `(p − 1)L/(2u*)`, `tan u* = −u*/3`, computed
/// here by bisection: the relative distance to it falls like `C/N²` with one `C` at
/// N = 2000 and 20 000 (a wrong count or eigenvalue at either N would change `C`).
#[test]
fn identity_cost_eigenpairs_stay_at_rounding() {
    // u* in (π/2, π): tan u + u/3 increases from −∞ to π/3 there
    let (mut lo, mut hi) = (std::f64::consts::FRAC_PI_2 + 1e-9, std::f64::consts::PI);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid.tan() + mid / 3.0 < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let u = 0.5 * (lo + hi);
    let mut coefficients = Vec::new();
    for (n, p, l) in [
        (7usize, 100.0, 1.0),
        (40, 0.3, 0.7),
        (333, 5.0, 1.3),
        (2000, 100.0, 1.0),
        (20_000, 100.0, 1.0),
        (1_000_000, 100.0, 1.0),
    ] {
        let sp = StructuredPencil::new(n, l, pmodel(p), Cost::Identity).unwrap();
        let top = sp.largest_eigenpair().unwrap();
        // closed-form entries (a few ε each, one FFT) and a residual sweep of prefix sums over
        // N terms: the probabilistic bound c·√N·ε (Higham & Mary 2019), c = 4.5 (1e-15 ≈ 4.5ε),
        // from N = 100 on (10·ε·4.5 below)
        let bound = 1e-15 * (n as f64).sqrt().max(10.0);
        assert!(
            top.residual <= bound,
            "N={n} p={p}: residual {:.1e}",
            top.residual
        );
        // the returned vector is normalised, and the separate residual sweep is at rounding too
        let norm: f64 = top.vector.iter().map(|z| z.norm_sqr()).sum();
        // the normalisation's sum of N squares: ≤ c·√N·ε relative (probabilistic bound), 1e-12
        // is c = 4.5 at N = 10⁶
        assert!((norm - 1.0).abs() <= 1e-12, "N={n}: e^H e = {norm}");
        let r = sp.residual(top.lambda, &top.vector);
        assert!(r <= bound, "N={n}: residual sweep {r:e}");
        for lambda in sp.largest_eigenvalues(3.min(n / 2)).unwrap() {
            let (_, _, residual) = sp.refine(lambda).unwrap();
            assert!(
                residual <= bound,
                "N={n} λ={lambda}: residual {residual:.1e}"
            );
        }
        if n <= 2000 {
            let v = v_matrix(n, l, pmodel(p)).unwrap();
            let d = largest_eigenpair(&v, &Mat::identity(n, n), "I").unwrap();
            // within the two a-posteriori bounds (`eigenvalue_bound`, μ = 1)
            let bs = eigenvalue_bound(
                &sp,
                top.lambda,
                &top.vector,
                1.0,
                Some(top.lambda - top.second),
            );
            let bd = eigenvalue_bound(&sp, d.lambda, &d.vector, 1.0, None);
            assert!(
                (top.lambda - d.lambda).abs() <= bs + bd,
                "N={n} p={p}: λ {} vs {} (bounds {bs:.1e}, {bd:.1e})",
                top.lambda,
                d.lambda
            );
        }
        if p == 100.0 && n >= 2000 {
            let limit = (p - 1.0) * l / (2.0 * u);
            coefficients.push((n, (limit - top.lambda) / limit * (n * n) as f64));
        }
    }
    // C = N²(limit − λ)/limit moves by N²·δλ/λ: with δλ ≤ 4ε·λ (a bisection to 2ε, the
    // compensated quotient; the identity cost's counts and quotient do not depend on the
    // kernel) 2.1e-7·C at N = 2·10⁴ and 5.3e-4·C at 10⁶, below 1e-5 and 1e-3
    let (c0, c1) = (coefficients[0].1, coefficients[1].1);
    assert!(
        c0 > 0.0 && (c1 - c0).abs() <= 1e-5 * c0,
        "C(N): {coefficients:?}"
    );
    // at N = 10⁶ the distance (1.7e-12) is near rounding: C within 1e-3
    let c2 = coefficients[2].1;
    assert!((c2 - c0).abs() <= 1e-3 * c0, "C(N): {coefficients:?}");
}

/// The optimal gait of every (A, B) combination is the same with either solver, the structured
/// one with every kernel the CPU runs: eigenvalue, harmonic, moduli and phases, predicted
/// displacement. Bounds: λ and Δx0 to 1e-12 relative (at these N both eigenvalues'
/// a-posteriori bounds, `eigenvalue_bound`, are ~1e-14 relative: N = 27 in
/// `every_kernel_solves_the_representative_problems`); moduli and phases to 1e-8 (Davis–Kahan:
/// the eigenvector's angle is at most that bound over the relative gap, ~1e-3 at N = 64 for G:
/// ~1e-11).
#[test]
fn structured_gaits_match_dense_gaits_for_every_cost() {
    use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
    let kinds = [
        CostMatrix::Zero,
        CostMatrix::Identity,
        CostMatrix::Dissipation,
    ];
    for (n, kernel) in [4usize, 15, 64]
        .into_iter()
        .flat_map(|n| Kernel::supported().into_iter().map(move |k| (n, k)))
    {
        for a in kinds {
            for b in kinds {
                if a == CostMatrix::Zero && b == CostMatrix::Zero {
                    continue;
                }
                let problem = GaitProblem {
                    segments: n,
                    length: 0.9,
                    friction: pmodel(100.0),
                    w: 1.0,
                    period: 0.8,
                    cost: 0.01,
                    a,
                    b,
                };
                let d = problem.solve_with(Solver::Dense).unwrap();
                let s = with_kernel(kernel, || problem.solve_with(Solver::Structured))
                    .unwrap()
                    .unwrap();
                let tag = format!("N={n} a={a:?} b={b:?} kernel {kernel}");
                assert_eq!(d.harmonic, s.harmonic, "{tag}");
                assert!(
                    (d.eigen.lambda - s.eigen.lambda).abs() <= 1e-12 * d.eigen.lambda,
                    "{tag}: {} vs {}",
                    d.eigen.lambda,
                    s.eigen.lambda
                );
                assert!(
                    (d.predicted_displacement - s.predicted_displacement).abs()
                        <= 1e-12 * d.predicted_displacement,
                    "{tag}"
                );
                for i in 0..n {
                    assert!(
                        (d.moduli[i] - s.moduli[i]).abs() <= 1e-8 * d.moduli[0],
                        "{tag}: ρ_{i}"
                    );
                    let dphi = peristalsis_optim::wrap_angle(d.phases[i] - s.phases[i]);
                    assert!(
                        dphi.abs() <= 1e-8,
                        "{tag}: ϑ_{i} {} vs {}",
                        d.phases[i],
                        s.phases[i]
                    );
                }
            }
        }
    }
}

/// The near-optimal band: the K best eigenvalues and the one after them agree between the
/// solvers, each gait has cost c, and the best one is the optimal gait.
#[test]
fn the_band_of_near_optimal_gaits_agrees_between_solvers() {
    use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
    for (n, b) in [
        (40usize, CostMatrix::Dissipation),
        (31, CostMatrix::Identity),
    ] {
        let problem = GaitProblem {
            segments: n,
            length: 1.0,
            friction: pmodel(100.0),
            w: 1.0,
            period: 1.0,
            cost: 1.0,
            a: CostMatrix::Zero,
            b,
        };
        let k = 5;
        // Bounds: the band's eigenvalues to 1e-11·λ₁ (the dense ones from a backward-stable
        // Hermitian eigensolve, within c·N·ε·λ₁ by Weyl: c = 1100 at N = 40; the bisected ones
        // within 2ε); residuals against RESIDUAL_BOUND; moduli as in the test above
        let d = problem.band(k, Solver::Dense).unwrap();
        let s = problem.band(k, Solver::Structured).unwrap();
        let opt = problem.solve().unwrap();
        assert_eq!(d.gaits.len(), k);
        assert!((d.gaits[0].eigen.lambda - opt.eigen.lambda).abs() <= 1e-12 * opt.eigen.lambda);
        for j in 0..k {
            let (x, y) = (d.gaits[j].eigen.lambda, s.gaits[j].eigen.lambda);
            assert!(
                (x - y).abs() <= 1e-11 * opt.eigen.lambda,
                "N={n} j={j}: {x} vs {y}"
            );
            assert!(
                s.gaits[j].eigen.residual <= RESIDUAL_BOUND
                    && d.gaits[j].eigen.residual <= RESIDUAL_BOUND
            );
            if j > 0 {
                assert!(x < d.gaits[j - 1].eigen.lambda);
            }
        }
        assert!(
            (d.next - s.next).abs() <= 1e-11 * opt.eigen.lambda,
            "{} vs {}",
            d.next,
            s.next
        );
        assert!(d.next < d.gaits[k - 1].eigen.lambda);
        // the moduli of the best band gait are those of the optimal gait
        for i in 0..n {
            assert!((s.gaits[0].moduli[i] - opt.moduli[i]).abs() <= 1e-8 * opt.moduli[0]);
        }
    }
}

/// A unitary m×m matrix by modified Gram–Schmidt on the columns `re + i im` (`None` if they are
/// nearly dependent).
fn unitary(m: usize, re: &[f64], im: &[f64]) -> Option<Mat<c64>> {
    let mut u = Mat::<c64>::from_fn(m, m, |i, j| c64::new(re[i * m + j], im[i * m + j]));
    for j in 0..m {
        for k in 0..j {
            let d: c64 = (0..m).map(|i| u[(i, k)].conj() * u[(i, j)]).sum();
            for i in 0..m {
                let x = u[(i, k)] * d;
                u[(i, j)] -= x;
            }
        }
        let norm = (0..m).map(|i| u[(i, j)].norm_sqr()).sum::<f64>().sqrt();
        if !(norm > 1e-3) {
            return None;
        }
        for i in 0..m {
            u[(i, j)] /= norm;
        }
    }
    Some(u)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// The identity cost (skew-circulant form) at random N, p, L: the count at random shifts
    /// (and at the shifts on the top eigenvalues' midpoints) equals the dense count, and the top
    /// eigenpair has the dense eigenvalue and a residual at rounding.
    #[test]
    fn identity_counts_and_eigenpairs_match_dense(
        n in 2usize..90,
        p in prop_oneof![0.0f64..0.95, 1.05f64..300.0],
        log_l in -2.0f64..2.0,
        fractions in prop::collection::vec(-1.3f64..1.3, 12),
    ) {
        let l = 10f64.powf(log_l);
        let sp = StructuredPencil::new(n, l, pmodel(p), Cost::Identity).unwrap();
        let v = v_matrix(n, l, pmodel(p)).unwrap();
        let ev = dense_eigenvalues(&v, &Mat::identity(n, n));
        let top = ev[n - 1].abs().max(ev[0].abs());
        let mut shifts: Vec<f64> = fractions.iter().map(|f| f * top).collect();
        shifts.extend(ev.windows(2).rev().take(4).map(|w| 0.5 * (w[0] + w[1])));
        for s in shifts {
            if ev.iter().any(|&e| (e - s).abs() <= 1e-9 * top) {
                continue;
            }
            let expected = ev.iter().filter(|&&e| e > s).count();
            prop_assert_eq!(sp.count_above(s).unwrap(), expected, "N={} p={} L={} σ={}", n, p, l, s);
        }
        let pair = sp.largest_eigenpair();
        // a degenerate top pair (the dense spectrum tells) is reported, not hidden. λ to
        // 1e-12·top: the dense eigenvalues are within c·N·ε·top (Weyl, backward-stable
        // Hermitian eigensolve), c = 50 at N = 90; the residual as in
        // `identity_cost_eigenpairs_stay_at_rounding` (4.5·√N·ε from N = 100, 1e-14 below)
        if ev.len() >= 2 && (ev[n - 1] - ev[n - 2]) / ev[n - 1] <= 1e-12 {
            prop_assert!(pair.is_err());
        } else {
            let pair = pair.unwrap();
            prop_assert!((pair.lambda - ev[n - 1]).abs() <= 1e-12 * top, "λ {} vs {}", pair.lambda, ev[n - 1]);
            prop_assert!(pair.residual <= 1e-14, "residual {:e}", pair.residual);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    /// The LDL^H inertia of the count's capacitance matrices (`ldl_inertia`) on random Hermitian
    /// 3×3 and 4×4 matrices `U diag(μ) U^H`: well-conditioned, near-singular (smallest |μ| down
    /// to 1e-18, or 0) and graded by powers of two over ±2²⁰ on both sides (a congruence: the
    /// inertia is unchanged, as with the strongly graded capacitance matrices at large N). When
    /// it answers it agrees with the construction and with the eigensolver; it must refuse a
    /// matrix singular to working precision.
    #[test]
    fn ldl_inertia_agrees_with_the_eigensolver(
        m in 3usize..=4,
        re in prop::collection::vec(-1.0f64..1.0, 16),
        im in prop::collection::vec(-1.0f64..1.0, 16),
        positive in prop::collection::vec(any::<bool>(), 4),
        log_mu in prop::collection::vec(-3.0f64..0.0, 4),
        tiny in prop_oneof![
            Just(None),
            (-18.0f64..-6.0).prop_map(Some),
            Just(Some(f64::NEG_INFINITY)),
        ],
        grade in prop::collection::vec(-20i32..=20, 4),
        graded in any::<bool>(),
    ) {
        let u = unitary(m, &re, &im);
        prop_assume!(u.is_some());
        let u = u.unwrap();
        let mut mu: Vec<f64> = (0..m)
            .map(|i| if positive[i] { 1.0 } else { -1.0 } * 10f64.powf(log_mu[i]))
            .collect();
        if let Some(t) = tiny {
            mu[0] = mu[0].signum() * 10f64.powf(t);
        }
        let h = Mat::<c64>::from_fn(m, m, |i, j| {
            (0..m).map(|k| u[(i, k)] * mu[k] * u[(j, k)].conj()).sum()
        });
        let h = Mat::<c64>::from_fn(m, m, |i, j| if i == j { c64::new(h[(i, i)].re, 0.0) } else { h[(i, j)] });
        let expected = (mu.iter().filter(|&&x| x > 0.0).count(), mu.iter().filter(|&&x| x < 0.0).count());
        // the smallest |μ| relative to the largest
        let smallest = mu.iter().fold(f64::INFINITY, |a, &x| a.min(x.abs()))
            / mu.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        // the ungraded matrix: against the eigensolver
        let ev = h.self_adjoint_eigenvalues(Side::Lower).unwrap();
        let norm = ev.iter().fold(0.0f64, |a, &x| a.max(x.abs()));
        match ldl_inertia(h.as_ref()) {
            Some((p, q)) => {
                prop_assert_eq!(p + q, m);
                if ev.iter().all(|x| x.abs() > 1e-14 * norm) {
                    prop_assert_eq!(p, ev.iter().filter(|&&x| x > 0.0).count());
                }
                if smallest >= 1e-12 {
                    prop_assert_eq!((p, q), expected);
                }
                // it answers only where the signs are certain
                prop_assert!(smallest > 1e-15, "answered for a singular matrix: μ = {mu:?}");
            }
            None => prop_assert!(smallest < 1e-9, "refused a matrix with μ = {mu:?}"),
        }
        // graded: D h D with D = diag(2^g) is exact, so its inertia is that of h
        if graded {
            let d: Vec<f64> = grade.iter().map(|&g| 2f64.powi(g)).collect();
            let a = Mat::<c64>::from_fn(m, m, |i, j| h[(i, j)] * (d[i] * d[j]));
            // (equilibration does not undo every grading: it may refuse where the ungraded
            // matrix is fine, and the count then asks the eigensolver)
            if let Some((p, q)) = ldl_inertia(a.as_ref()) {
                prop_assert_eq!(p + q, m);
                if smallest >= 1e-12 {
                    prop_assert_eq!((p, q), expected);
                }
            }
        }
    }
}

/// Shifts within ~1e-12 (relative) of a periodic mode eigenvalue: at N = 20000 (p = 100,
/// L = 1, w = 1) λ₁ lies 4.9e-12 above the largest mode eigenvalue `r_(1)`, a count between
/// them is wrong (`det S` of the count loses ~12 digits to the dominant mode), and the first
/// Rayleigh quotient's eigenvector had residual 3.8e-10 and λ 4.9e-12 low. The refinement's
/// further steps restore both. Checked independently of the counts: the residual by the O(N)
/// ε-space products against [`NEAR_POLE_BOUND`] (1e-11, which the unrefined eigenpair exceeds
/// 38-fold), the ε-space Rayleigh quotient, and λ₁·N, which is the same to ~1e-14 at
/// N = 20000, 40000 and 80000 (the continuum limit at fixed L/N spacing). With the kernel in
/// effect (auto unless `PERISTALSIS_KERNEL` forces one); every kernel the CPU runs solves the
/// N = 20000 case in `every_kernel_solves_the_representative_problems`.
#[test]
fn near_pole_eigenpairs_are_refined() {
    let mut scaled = Vec::new();
    for n in [20_000usize, 40_000, 80_000] {
        let sp =
            StructuredPencil::new(n, 1.0, pmodel(100.0), Cost::Dissipation { w: 1.0 }).unwrap();
        let top = sp.largest_eigenpair().unwrap();
        let r = sp.residual(top.lambda, &top.vector);
        eprintln!(
            "N = {n}, kernel {}: residual {:.3e}, by the sweep {r:.3e}",
            sp.kernel(),
            top.residual
        );
        assert!(
            top.residual <= NEAR_POLE_BOUND && r <= NEAR_POLE_BOUND,
            "N = {n}: residuals {:e}, {r:e}",
            top.residual
        );
        let (ve, me) = (sp.apply_v(&top.vector), sp.apply_cost(&top.vector));
        let num: f64 = top
            .vector
            .iter()
            .zip(&ve)
            .map(|(e, v)| (e.conj() * c64::new(0.0, 1.0) * v).re)
            .sum();
        let den: f64 = top
            .vector
            .iter()
            .zip(&me)
            .map(|(e, m)| (e.conj() * m).re)
            .sum();
        // the two quotients of one vector differ by rounding: the ε-space sums are N terms of
        // O(N) prefix-sum products, ≤ N·ε relative to first order (a wrong term: O(1))
        let rq_error = (num / den - top.lambda).abs() / top.lambda;
        eprintln!("N = {n}: ε-space Rayleigh quotient {rq_error:.3e} away");
        assert!(
            rq_error <= n as f64 * f64::EPSILON,
            "N = {n}: {} against {}",
            num / den,
            top.lambda
        );
        scaled.push(top.lambda * n as f64);
        let bisected = sp.largest_eigenvalues(1).unwrap()[0];
        eprintln!(
            "N = {n}: λ = {:.17e}, bisected {:.3e} away, λN = {:.17e}",
            top.lambda,
            (bisected - top.lambda) / top.lambda,
            top.lambda * n as f64
        );
    }
    // λ₁N: the unrefined λ was 4.9e-12 (relative) low at N = 20000, rounding and the
    // continuum limit's corrections leave ~6e-15 (portable and AVX2 kernels): 1e-12 between
    for s in &scaled {
        assert!(
            (s - scaled[1]).abs() <= 1e-12 * scaled[1],
            "λ₁N: {scaled:?}"
        );
    }
}

/// The structured solver with each kernel forced (`StructuredPencil::with_kernel`; a kernel the
/// CPU cannot run is skipped with a note, so AVX-512 is tested where the CPU has it) on the
/// representative problems: N = 27, 1000 and 20000 (the near-pole case: p = 100, L = 1,
/// w = 1) with the cost G, and the identity cost at the same N. Residuals (reported and by
/// the O(N) sweep) against [`RESIDUAL_BOUND`] ([`NEAR_POLE_BOUND`] next to the pole), the top
/// eigenvalue against the dense solver's (N ≤ 1000) and against every other kernel's (all N),
/// each within the sum of the two a-posteriori bounds of [`eigenvalue_bound`]; and a gait
/// solved under `with_kernel` (the thread-local override) has the eigenpair of the pencil
/// built with that kernel, to the bit (both sides run the same kernel).
#[test]
fn every_kernel_solves_the_representative_problems() {
    use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
    let problems = [
        (27usize, Cost::Dissipation { w: 1.0 }),
        (1000, Cost::Dissipation { w: 1.0 }),
        (20_000, Cost::Dissipation { w: 1.0 }),
        (27, Cost::Identity),
        (1000, Cost::Identity),
        (20_000, Cost::Identity),
    ];
    // (problem, kernel, λ, its bound)
    let mut solved: Vec<(usize, Kernel, f64, f64)> = Vec::new();
    for kernel in Kernel::ALL {
        if !kernel.is_supported() {
            eprintln!("kernel {kernel}: this CPU cannot run it, skipped");
            assert!(
                StructuredPencil::with_kernel(27, 1.0, pmodel(100.0), Cost::Identity, kernel)
                    .is_err()
            );
            continue;
        }
        for (i, &(n, cost)) in problems.iter().enumerate() {
            let sp = StructuredPencil::with_kernel(n, 1.0, pmodel(100.0), cost, kernel).unwrap();
            assert_eq!(sp.kernel(), kernel);
            let top = sp.largest_eigenpair().unwrap();
            let r = sp.residual(top.lambda, &top.vector);
            let near_pole = n == 20_000 && cost != Cost::Identity;
            let bound = if near_pole {
                NEAR_POLE_BOUND
            } else {
                RESIDUAL_BOUND
            };
            eprintln!(
                "kernel {kernel}, N = {n}, {cost:?}: λ = {:.17e}, residual {:.3e} (sweep {r:.3e})",
                top.lambda, top.residual
            );
            assert!(
                top.residual <= bound && r <= bound,
                "kernel {kernel}, N = {n}, {cost:?}: residuals {:e}, {r:e}",
                top.residual
            );
            // λ is the Rayleigh quotient of its vector; λ₂ (from the counts) bounds the gap
            let mu = cost_floor(cost);
            let b = eigenvalue_bound(
                &sp,
                top.lambda,
                &top.vector,
                mu,
                Some(top.lambda - top.second),
            );
            eprintln!(
                "  λ within {:.2e} (relative), gap {:.2e}",
                b / top.lambda,
                top.relative_gap
            );
            if n <= 1000 {
                let v = v_matrix(n, 1.0, pmodel(100.0)).unwrap();
                let d = largest_eigenpair(&v, &cost_matrix(n, 1.0, cost), "M").unwrap();
                // the dense λ need not be its vector's Rayleigh quotient: the first-order bound
                let bd = eigenvalue_bound(&sp, d.lambda, &d.vector, mu, None);
                assert!(
                    (top.lambda - d.lambda).abs() <= b + bd,
                    "kernel {kernel}, N = {n}, {cost:?}: λ {} against dense {} (bounds {b:e}, {bd:e})",
                    top.lambda,
                    d.lambda
                );
            }
            solved.push((i, kernel, top.lambda, b));
        }
        // the thread-local override reaches the pencil a gait builds (A = 0, B = G, T = 1,
        // c = 1, L = 1: the gait's eigenpair is the pencil's)
        let problem = GaitProblem {
            segments: 1000,
            length: 1.0,
            friction: pmodel(100.0),
            w: 1.0,
            period: 1.0,
            cost: 1.0,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        };
        let gait = with_kernel(kernel, || problem.solve_with(Solver::Structured))
            .unwrap()
            .unwrap();
        let sp = StructuredPencil::with_kernel(
            1000,
            1.0,
            pmodel(100.0),
            Cost::Dissipation { w: 1.0 },
            kernel,
        )
        .unwrap();
        let top = sp.largest_eigenpair().unwrap();
        let bits = |v: &[c64]| {
            v.iter()
                .map(|z| (z.re.to_bits(), z.im.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            gait.eigen.lambda.to_bits(),
            top.lambda.to_bits(),
            "{kernel}"
        );
        assert!(
            bits(&gait.eigen.vector) == bits(&top.vector),
            "kernel {kernel}: the gait's eigenvector is not the pencil's"
        );
    }
    // across kernels, problem by problem
    for (a, x) in solved.iter().enumerate() {
        for y in &solved[a + 1..] {
            if x.0 == y.0 {
                assert!(
                    (x.2 - y.2).abs() <= x.3 + y.3,
                    "N = {}, {:?}: λ {} ({}) against {} ({})",
                    problems[x.0].0,
                    problems[x.0].1,
                    x.2,
                    x.1,
                    y.2,
                    y.1
                );
            }
        }
    }
    // the portable kernel runs everywhere
    assert!(solved.len() >= problems.len());
}

/// Gaits at lengths far from 1 (both solvers work at L = 1 with `w/L³` and rescale,
/// `GaitProblem::unit_pencil`), checked with the pencil at the given L: the residual by its
/// O(N) ε-space products, `e^H G e = 1` by its product, and the structured λ against the
/// dense one (N ≤ 1001), whose own residual is checked the same way. Before: at N = 20000,
/// L = 10³, w = 10⁹ the pencil solved at that length gave residual 1.0e-10 (and λ 4.5e-13
/// away); at N = 1001, L = 10⁴ the dense solver on the matrices at that length gave λ 2e-5 off
/// (residual 2.3e-7), and at L = 100 a spurious degeneracy.
#[test]
fn structured_gaits_are_invariant_under_length_scaling() {
    use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
    let mut dense_compared = 0;
    for (n, l, p, w) in [
        (30usize, 1e4, 100.0, 1e6),
        (30, 1e-4, 100.0, 1.0),
        (1001, 1e2, 0.5, 0.0),
        (1001, 1e4, 0.5, 0.0),
        (1001, 1e-2, 100.0, 1.0),
        (20_000, 1e3, 100.0, 1e9),
    ] {
        let problem = GaitProblem {
            segments: n,
            length: l,
            friction: pmodel(p),
            w,
            period: 1.0,
            cost: 1.0,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        };
        let g = problem.solve_with(Solver::Structured).unwrap();
        let sp = StructuredPencil::new(n, l, pmodel(p), Cost::Dissipation { w }).unwrap();
        let r = sp.residual(g.eigen.lambda, &g.eigen.vector);
        // a tenth of the requirement: the pencil built at the length L gave 1.0e-10 here
        assert!(
            r <= RESIDUAL_BOUND / 10.0 && g.eigen.residual <= RESIDUAL_BOUND / 10.0,
            "N = {n}, L = {l}: residual {r:e}"
        );
        // B = G at T = 1: the gait's eigenvector has e^H G e = 1, to the rounding of a sum of
        // N prefix-sum products, c·√N·ε (probabilistic bound): 1e-12 is c = 32 at N = 20000
        let me = sp.apply_cost(&g.eigen.vector);
        let cost: f64 = g
            .eigen
            .vector
            .iter()
            .zip(&me)
            .map(|(a, b)| (a.conj() * b).re)
            .sum();
        assert!(
            (cost - 1.0).abs() <= 1e-12,
            "N = {n}, L = {l}: e^H G e = {cost}"
        );
        if n <= 1001 {
            let d = problem.solve_with(Solver::Dense).unwrap();
            dense_compared += 1;
            // within the two a-posteriori bounds at the length L (`eigenvalue_bound`), μ from a
            // dense eigensolve of G less its error bound N·ε·‖G‖₂
            let ev = g_matrix(n, l, w)
                .unwrap()
                .self_adjoint_eigenvalues(Side::Lower)
                .unwrap();
            let mu = (ev[0] - n as f64 * f64::EPSILON * ev[n - 1]).max(w);
            assert!(mu > 0.0, "N = {n}, L = {l}: no floor for λ_min(G)");
            let bs = eigenvalue_bound(
                &sp,
                g.eigen.lambda,
                &g.eigen.vector,
                mu,
                Some(g.eigen.lambda - g.eigen.second),
            );
            let bd = eigenvalue_bound(&sp, d.eigen.lambda, &d.eigen.vector, mu, None);
            eprintln!(
                "N = {n}, L = {l}: λ {:.2e} apart, bounds {:.2e} {:.2e} (relative), gap {:.2e}",
                (d.eigen.lambda - g.eigen.lambda).abs() / d.eigen.lambda,
                bs / d.eigen.lambda,
                bd / d.eigen.lambda,
                g.eigen.relative_gap
            );
            assert!(
                (d.eigen.lambda - g.eigen.lambda).abs() <= bs + bd,
                "N = {n}, L = {l}: λ {} against dense {}",
                g.eigen.lambda,
                d.eigen.lambda
            );
            let rd = sp.residual(d.eigen.lambda, &d.eigen.vector);
            // the dense solver at the given length gave residual 2.3e-7 here before the
            // unit-length scaling; at unit length it meets the requirement
            assert!(
                rd <= RESIDUAL_BOUND,
                "N = {n}, L = {l}: dense residual {rd:e}"
            );
        }
    }
    assert!(
        dense_compared == 5,
        "{dense_compared} cases compared with the dense solver"
    );
}
