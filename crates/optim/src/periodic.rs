//! The periodic ("infinite") crawler of section 3.2, "The Edge-Effect", eqs. (35)–(42).
//!
//! Periodicity of `u` imposes `Σ_n ε_n = 0` (eq. 37). With `ε = J_per u` (eq. 40–41) the
//! matrices `V_u* = J_perᵀ V J_per` and `G_u* = J_perᵀ G J_per` are circulant, so the Fourier
//! modes `f_k = (e^{2πikn/N})_n` diagonalise both and the pencil `(iV_u*, G_u*)` has the mode
//! eigenvalues `μ_k = i v̂_k / ĝ_k`, `v̂_k = Σ_j c^V_j e^{2πijk/N}`, `ĝ_k = Σ_j c^G_j e^{2πijk/N}`
//! (`c` the first rows). The constant mode `k = 0` is the kernel of `J_per` (both circulants
//! vanish on it) and is excluded. The optimal periodic gait is the mode `k*` with the largest
//! `μ_k` — exact peristalsis, wavenumber `k*`, phase step `2πk*/N`.
//!
//! First rows in O(N): `J_per e_0 = (e_0 − e_1)/L`, so `c^V = ((V_0 − V_1)/L) J_per` with `V_i`
//! the rows of `V` (closed form), and likewise for `G`. The mode eigenvalues come from one FFT
//! of each first row (rustfft).
//!
//! **Wavenumber.** Both circulants have the band structure seen in the first rows: `c^V` is
//! non-zero only at `j = ±1` (`c^V_{±1} = ±(p−1)/(2NL)`), and `c^G` takes one value `c₀` at
//! `j = 0`, `c₁` at `j = ±1` and a constant `c'` elsewhere. For `k ≠ 0` this gives
//! `μ(θ) = −2c^V_1 sin θ / (c₀ − c' + 2(c₁ − c') cos θ)`, `θ = 2πk/N`, whose only critical point
//! in `(0, π)` is `cos θ* = −2(c₁ − c')/(c₀ − c')`; with the closed forms of V and G this is the
//! paper's `cos θ* = ½(6w − L³)/(3w + L³)`. So `μ` is unimodal in `θ` and **the optimal
//! wavenumber is `⌊κ⌋` or `⌈κ⌉` (whichever has the larger `μ`, clamped to `1..=⌊N/2⌋`), with
//! `κ = N θ*/(2π)`** — the precise meaning of the paper's "an integer close to". The tests
//! check the unimodality claim and this relation against the FFT eigenvalues.

use crate::OptimError;
use crate::kernel::{Dispatch, FftKind, Planner};
use crate::matrices::{g_entries, g_matrix, v_entries, v_matrix};
use faer::Mat;
use peristalsis_friction::PModel;
use rustfft::num_complex::Complex;
use std::cell::RefCell;
use std::f64::consts::TAU;

thread_local! {
    /// One planner per kind ([`FftKind`]: auto, scalar, AVX), made when first used.
    static PLANNERS: RefCell<[Option<Planner>; 3]> = const { RefCell::new([None, None, None]) };
}

/// `J_per` of eq. (41): `(1/L)` on the diagonal, `−1/L` below it and in the top-right corner.
pub fn j_periodic(n: usize, length: f64) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        if i == j {
            1.0 / length
        } else if j + 1 == i || (i == 0 && j == n - 1) {
            -1.0 / length
        } else {
            0.0
        }
    })
}

/// `J` of eq. (15) as a faer matrix.
pub fn j_finite(n: usize, length: f64) -> Mat<f64> {
    Mat::from_fn(n, n, |i, j| {
        if i == j {
            1.0 / length
        } else if j + 1 == i {
            -1.0 / length
        } else {
            0.0
        }
    })
}

/// The u-coordinate matrices of the finite and the periodic crawler and the corrections
/// `E_V = JᵀVJ − J_perᵀVJ_per`, `E_G = JᵀGJ − J_perᵀGJ_per` (computed, not copied: the
/// extraction lost their entries).
#[derive(Debug, Clone)]
pub struct UMatrices {
    pub v_u: Mat<f64>,
    pub g_u: Mat<f64>,
    pub v_u_star: Mat<f64>,
    pub g_u_star: Mat<f64>,
    pub e_v: Mat<f64>,
    pub e_g: Mat<f64>,
}

/// Dense `V_u, G_u, V_u*, G_u*, E_V, E_G` (O(N³); for checks and small N).
pub fn u_matrices(
    n: usize,
    length: f64,
    friction: PModel,
    w: f64,
) -> Result<UMatrices, OptimError> {
    let v = v_matrix(n, length, friction)?;
    let g = g_matrix(n, length, w)?;
    let j = j_finite(n, length);
    let jp = j_periodic(n, length);
    let v_u = j.transpose() * &v * &j;
    let g_u = j.transpose() * &g * &j;
    let v_u_star = jp.transpose() * &v * &jp;
    let g_u_star = jp.transpose() * &g * &jp;
    let e_v = &v_u - &v_u_star;
    let e_g = &g_u - &g_u_star;
    Ok(UMatrices {
        v_u,
        g_u,
        v_u_star,
        g_u_star,
        e_v,
        e_g,
    })
}

/// First rows of the circulants `V_u*` and `G_u*` in O(N) from the closed forms.
pub fn circulant_rows(
    n: usize,
    length: f64,
    friction: PModel,
    w: f64,
) -> Result<(Vec<f64>, Vec<f64>), OptimError> {
    // rows 0 and 1 of V and G from the closed forms (O(N) entries each)
    let row = |m: &dyn Fn(usize, usize) -> f64| -> Vec<f64> {
        let d: Vec<f64> = (0..n).map(|j| (m(0, j) - m(1, j)) / length).collect();
        // (d J_per)_j = (d_j − d_{j+1 mod N}) / L
        (0..n).map(|j| (d[j] - d[(j + 1) % n]) / length).collect()
    };
    let v = v_entries(n, length, friction)?;
    let g = g_entries(n, length, w)?;
    Ok((row(&v), row(&g)))
}

/// The mode eigenvalues `μ_k` of `(iV_u*, G_u*)` for `k = 0..N` (`μ_0 = 0` by convention: the
/// constant mode is the kernel of `J_per`), by FFT of the first rows.
pub fn mode_eigenvalues(
    n: usize,
    length: f64,
    friction: PModel,
    w: f64,
) -> Result<Vec<f64>, OptimError> {
    let (cv, cg) = circulant_rows(n, length, friction, w)?;
    mode_eigenvalues_for(&cv, &cg)
}

/// First row of `J_perᵀ J_per` (the identity cost in u-coordinates): `(2, −1, 0, …, 0, −1)/L²`.
pub fn identity_row(n: usize, length: f64) -> Vec<f64> {
    let mut r = vec![0.0; n];
    let l2 = length * length;
    r[0] += 2.0 / l2;
    r[1 % n] -= 1.0 / l2;
    r[(n - 1) % n] -= 1.0 / l2;
    r
}

/// `μ_k = i v̂_k / m̂_k` for the circulant first rows `cv` (of `V_u*`) and `cm` (of the cost).
pub fn mode_eigenvalues_for(cv: &[f64], cg: &[f64]) -> Result<Vec<f64>, OptimError> {
    let n = cv.len();
    // Σ_j c_j e^{+2πijk/N} is the inverse transform (unnormalised); the planner (the FFT of
    // the kernel in effect, `crate::kernel`) is kept per thread, so a sweep over many N plans
    // each length once (plans depend only on the length and the planner)
    let d = Dispatch::current()?;
    let slot = match d.fft() {
        FftKind::Auto => 0,
        FftKind::Scalar => 1,
        FftKind::Avx => 2,
    };
    let fft = PLANNERS.with_borrow_mut(|p| {
        p[slot]
            .get_or_insert_with(|| Planner::new(d))
            .plan_inverse(n)
    });
    let mut bv: Vec<Complex<f64>> = cv.iter().map(|&x| Complex::new(x, 0.0)).collect();
    let mut bg: Vec<Complex<f64>> = cg.iter().map(|&x| Complex::new(x, 0.0)).collect();
    fft.process(&mut bv);
    fft.process(&mut bg);
    let mut mu = vec![0.0; n];
    for k in 1..n {
        // i v̂_k / ĝ_k: v̂ is imaginary (skew), ĝ real and positive for k ≠ 0
        let num = Complex::new(0.0, 1.0) * bv[k];
        if !(bg[k].re > 0.0) {
            return Err(OptimError::NotPositiveDefinite {
                matrix: "G_u* (the periodic cost)",
                pivot: k + 1,
            });
        }
        mu[k] = num.re / bg[k].re;
    }
    Ok(mu)
}

/// The optimal periodic gait: wavenumber `k*` in `1..=⌊N/2⌋`, its eigenvalue, and the
/// continuous maximiser `κ = Nθ*/(2π)` of the paper's formula.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicOptimum {
    pub wavenumber: usize,
    pub eigenvalue: f64,
    /// `N/(2π) arccos(½(6w − L³)/(3w + L³))`.
    pub kappa: f64,
    /// All `μ_k`, `k = 0..N`.
    pub mode_eigenvalues: Vec<f64>,
}

/// `p ≠ 1` and `N ≥ 3`, the conditions of a moving periodic crawler.
fn check_periodic(n: usize, friction: PModel) -> Result<(), OptimError> {
    if friction.is_neutral() {
        return Err(OptimError::NoMotion);
    }
    if n < 3 {
        return Err(OptimError::InvalidParameter {
            name: "segments",
            value: n as f64,
            allowed: "N ≥ 3 for the periodic crawler (with N = 2, Σε = 0 leaves the single mode k = 1 = N/2, which does not move the body)",
        });
    }
    Ok(())
}

/// The paper's `κ = N/(2π) arccos(½ (6w − L³)/(3w + L³))`.
pub fn wavenumber_formula(n: usize, length: f64, w: f64) -> f64 {
    let l3 = length.powi(3);
    let x = (0.5 * (6.0 * w - l3) / (3.0 * w + l3)).clamp(-1.0, 1.0);
    n as f64 / TAU * x.acos()
}

/// Solves the periodic problem (38) through its Fourier modes.
pub fn periodic_optimum(
    n: usize,
    length: f64,
    friction: PModel,
    w: f64,
) -> Result<PeriodicOptimum, OptimError> {
    periodic_optimum_with(n, length, friction, w, false)
}

/// As [`periodic_optimum`], with the identity instead of `G` as the cost when `identity_cost`.
pub fn periodic_optimum_with(
    n: usize,
    length: f64,
    friction: PModel,
    w: f64,
    identity_cost: bool,
) -> Result<PeriodicOptimum, OptimError> {
    check_periodic(n, friction)?;
    let (cv, cg) = circulant_rows(n, length, friction, w)?;
    let cm = if identity_cost {
        identity_row(n, length)
    } else {
        cg
    };
    let mu = mode_eigenvalues_for(&cv, &cm)?;
    // the ± pairs: μ_{N−k} = −μ_k; the top modulus is attained for some k ≤ N/2 up to sign
    let (mut best, mut arg) = (f64::NEG_INFINITY, 1);
    for (k, &m) in mu.iter().enumerate().take(n / 2 + 1).skip(1) {
        if m.abs() > best * (1.0 + 1e-14) {
            best = m.abs();
            arg = k;
        }
    }
    Ok(PeriodicOptimum {
        wavenumber: arg,
        eigenvalue: best,
        kappa: wavenumber_formula(n, length, w),
        mode_eigenvalues: mu,
    })
}

/// The mode eigenvalues `(i v̂_k, m̂_k)` of the circulants `iV_u*` and `M_u*` (`M = G` or, with
/// `identity`, `I`) for `k ≠ 0`, in closed form: with `θ = 2πk/N` and `s = sin(θ/2)`,
///
/// `i v̂_k = −(p − 1) sin θ / (N L)`, `ĝ_k = L (1 − ⅔ s²) + 4 w s² / L²`, `Î_k = 4 s² / L²`.
///
/// Derivation: the first rows (module docs) are `c^V_{±1} = ±(p − 1)/(2NL)` and, for `G`,
/// `c₀ = L(⅔ − 1/N) + 2w/L²`, `c₁ = L(⅙ − 1/N) − w/L²`, `c' = −L/N`; the band sum gives
/// `ĝ = c₀ − c' + 2(c₁ − c') cos θ`, rewritten with `cos θ = 1 − 2s²`. Written in `s` the small
/// modes keep full relative accuracy (an FFT of the first row loses `ε/θ²` there). The tests
/// check these against the FFT of the first rows and against the dense circulants.
pub fn mode_closed_forms(
    n: usize,
    length: f64,
    p: f64,
    w: f64,
    identity: bool,
    k: usize,
) -> (f64, f64) {
    let nf = n as f64;
    let th = TAU * k as f64 / nf;
    let s = (0.5 * th).sin();
    let s2 = s * s;
    let l2 = length * length;
    let v = -(p - 1.0) * th.sin() / (nf * length);
    let m = if identity {
        4.0 * s2 / l2
    } else {
        length * (1.0 - 2.0 / 3.0 * s2) + 4.0 * w * s2 / l2
    };
    (v, m)
}

/// The long-crawler limit of the optimal gait (issue 7): `(θ*, Λ)` with
/// `θ* = arccos(½ (6w − L³)/(3w + L³))` the optimal phase step per segment and
/// `Λ = sup_θ |μ(θ)|·N = |p − 1| sin θ* / (L ĝ(θ*))`, the value `λ_max · N` approaches as `N` grows
/// at fixed segment length (cost `G`, `w ≥ 0`).
///
/// From [`mode_closed_forms`], `|μ(θ)|·N = |p − 1| sin θ / (L ĝ(θ))` depends on `N` only through
/// `θ = 2πk/N`, whose grid fills `(0, π)`; setting the derivative of `sin θ/ĝ(θ)` to zero
/// (with `ĝ = a + b cos θ`, `a = L(⅔) + 2w/L² `, `b = L/3 − 2w/L²`: `a cos θ + b = 0`) gives `θ*`.
/// The tests check `Λ` against a fine scan of `θ` and against [`optimal_wavenumber`] at large `N`.
pub fn continuum_limit(length: f64, friction: PModel, w: f64) -> Result<(f64, f64), OptimError> {
    crate::matrices::check(2, length)?;
    if !(w.is_finite() && w >= 0.0) {
        return Err(OptimError::InvalidParameter {
            name: "w",
            value: w,
            allowed: "a finite w ≥ 0 for the long-crawler limit",
        });
    }
    let p = crate::matrices::finite_p(friction)?;
    if p == 1.0 {
        return Err(OptimError::NoMotion);
    }
    let l3 = length.powi(3);
    let theta = (0.5 * (6.0 * w - l3) / (3.0 * w + l3))
        .clamp(-1.0, 1.0)
        .acos();
    let s2 = (0.5 * theta).sin().powi(2);
    let g = length * (1.0 - 2.0 / 3.0 * s2) + 4.0 * w * s2 / (length * length);
    Ok((theta, (p - 1.0).abs() * theta.sin() / (length * g)))
}

/// The optimal periodic wavenumber and its eigenvalue in O(1), without forming the circulants:
/// the mode eigenvalues have the closed forms of [`mode_closed_forms`], and `μ` is unimodal on
/// `(0, π)` with its maximum at `θ*`, so only `⌊κ⌋` and `⌈κ⌉` (clamped to `1..=⌊N/2⌋`) need
/// evaluating. With the identity cost, `ĝ(θ) = (2 − 2 cos θ)/L²` and `|μ| ∝ cot(θ/2)` decreases,
/// so `k* = 1`. Ties are broken as in [`periodic_optimum_with`] (the smaller `k` unless the
/// larger one is better by more than a relative `1e-14`). Returns `(k*, μ_{k*})` with
/// `μ_{k*} > 0` the modulus of the mode eigenvalue. The tests check it against the FFT path.
pub fn optimal_wavenumber(
    n: usize,
    length: f64,
    friction: PModel,
    w: f64,
    identity_cost: bool,
) -> Result<(usize, f64), OptimError> {
    check_periodic(n, friction)?;
    crate::matrices::check(n, length)?;
    crate::matrices::check_w(w)?;
    let p = crate::matrices::finite_p(friction)?;
    let mu = |k: usize| -> Result<f64, OptimError> {
        let (v, m) = mode_closed_forms(n, length, p, w, identity_cost, k);
        if !(m > 0.0) {
            return Err(OptimError::NotPositiveDefinite {
                matrix: "G_u* (the periodic cost)",
                pivot: k + 1,
            });
        }
        Ok((v / m).abs())
    };
    let top = n / 2;
    let candidates: Vec<usize> = if identity_cost {
        vec![1]
    } else {
        let kappa = wavenumber_formula(n, length, w);
        let lo = (kappa.floor() as usize).clamp(1, top);
        let hi = (kappa.ceil() as usize).clamp(1, top);
        if lo == hi { vec![lo] } else { vec![lo, hi] }
    };
    let (mut best, mut arg) = (f64::NEG_INFINITY, 1);
    for k in candidates {
        let m = mu(k)?;
        if m > best * (1.0 + 1e-14) {
            best = m;
            arg = k;
        }
    }
    Ok((arg, best))
}
