//! The small-deformation matrices of section 2.2 and 3.2.
//!
//! **V** (Appendix A, re-derived): with `w_m = (1+ε_m)^{1−p}`, `∂w_m/∂ε_k = (1−p)δ_{mk}` at
//! `ε = 0`, and eq. (11), `∂v_n/∂ε_k|_0 = −(L/2)(1−p)[(δ_{nk} + 2[k>n])/N − (2(N−n)+1)/N²]`.
//! Its skew part is the Toeplitz matrix
//! `V_{ij} = L(p−1)(N + i − j)/(2N²)` for `i < j`, `V_{ji} = −V_{ij}`, `V_{ii} = 0`,
//! which is the paper's formula. [`v_matrix`] is this closed form; the tests compare it with
//! a finite-difference Jacobian of `v(ε)` from the dynamics crate.
//!
//! **D(ε)** (Appendix C, re-derived): the dissipation rate
//! `d₁ = ∫_0^{NL} (1+ε)^{1−p} (ẋ0 + ṡ)² dX` is, segment by segment, exact for the affine
//! `ṡ = S_{n−1} + ξ ε̇_n` (eq. 10), `S_{n−1} = L Σ_{j<n} ε̇_j`, `ξ ∈ [0, L]`:
//! `∫_0^L (c_n + ξ ε̇_n)² dξ = L (c_n² + L c_n ε̇_n + L² ε̇_n²/3)`, `c_n = ẋ0 + S_{n−1}`. With
//! `ẋ0 = v(ε)·ε̇` every `c_n = C_n·ε̇` is linear in `ε̇`, so `d₁ = ε̇·D(ε)ε̇` with
//! `D(ε) = L Σ_n w_n [C_nᵀC_n + (L/2)(C_nᵀe_nᵀ + e_nC_n) + (L²/3) e_ne_nᵀ]` ([`dissipation_matrix`]).
//!
//! **G** `= D(0) + w I` has the closed form of section 3.2 ([`g_matrix`], 1-based `i, j`):
//! `G_{ij} = L³/(4N) (2i−1)(2(N−j)+1)` for `i < j`, `G_{ii} = L³/(12N)[4N(3i−2) − 3(2i−1)²] + w`;
//! the tests compare it with `dissipation_matrix(0)`.

use crate::OptimError;
use faer::Mat;
use peristalsis_dynamics::Crawler;
use peristalsis_friction::{Exponent, PModel};

pub(crate) fn check(n: usize, length: f64) -> Result<(), OptimError> {
    if n < 2 {
        return Err(OptimError::InvalidParameter {
            name: "segments",
            value: n as f64,
            allowed: "N ≥ 2 (a single segment cannot produce net motion: V = 0 for N = 1)",
        });
    }
    if !(length.is_finite() && length > 0.0) {
        return Err(OptimError::InvalidParameter {
            name: "length",
            value: length,
            allowed: "a finite number > 0",
        });
    }
    Ok(())
}

/// The exponent as a finite number; `p = ∞` has no small-deformation theory.
pub(crate) fn finite_p(friction: PModel) -> Result<f64, OptimError> {
    match friction.exponent() {
        Exponent::Finite(p) => Ok(p),
        Exponent::Infinite => Err(OptimError::InvalidParameter {
            name: "p",
            value: f64::INFINITY,
            allowed: "a finite p: V is proportional to p − 1, so the small-deformation theory has no p = ∞ limit",
        }),
    }
}

pub(crate) fn check_w(w: f64) -> Result<(), OptimError> {
    if w.is_finite() {
        Ok(())
    } else {
        Err(OptimError::InvalidParameter {
            name: "w",
            value: w,
            allowed: "a finite number (w ≥ 0 keeps G positive definite)",
        })
    }
}

/// The entries `V_{ij}` (0-based) of the closed form, validated once; O(1) per entry, so
/// structured callers (the periodic crawler) need not form the matrix.
pub fn v_entries(
    n: usize,
    length: f64,
    friction: PModel,
) -> Result<impl Fn(usize, usize) -> f64, OptimError> {
    check(n, length)?;
    let p = finite_p(friction)?;
    let nf = n as f64;
    let scale = length * (p - 1.0) / (2.0 * nf * nf);
    Ok(move |i: usize, j: usize| {
        if i < j {
            scale * (nf + i as f64 - j as f64)
        } else if i > j {
            -scale * (nf + j as f64 - i as f64)
        } else {
            0.0
        }
    })
}

/// The entries `G_{ij}` (0-based) of the closed form of section 3.2, validated once.
pub fn g_entries(
    n: usize,
    length: f64,
    w: f64,
) -> Result<impl Fn(usize, usize) -> f64, OptimError> {
    check(n, length)?;
    check_w(w)?;
    let nf = n as f64;
    let l3 = length.powi(3);
    Ok(move |i0: usize, j0: usize| {
        let (i, j) = ((i0 + 1) as f64, (j0 + 1) as f64);
        if i0 == j0 {
            l3 / (12.0 * nf) * (4.0 * nf * (3.0 * i - 2.0) - 3.0 * (2.0 * i - 1.0).powi(2)) + w
        } else {
            let (a, b) = if i0 < j0 { (i, j) } else { (j, i) };
            l3 / (4.0 * nf) * (2.0 * a - 1.0) * (2.0 * (nf - b) + 1.0)
        }
    })
}

/// `V = skw(∂v/∂ε at 0)`, closed form (see the module docs). Fails for `p = ∞` (V grows like
/// `p − 1`) and for `N < 2`.
pub fn v_matrix(n: usize, length: f64, friction: PModel) -> Result<Mat<f64>, OptimError> {
    let v = v_entries(n, length, friction)?;
    Ok(Mat::from_fn(n, n, v))
}

/// `G = D(0) + w I`, closed form of section 3.2.
pub fn g_matrix(n: usize, length: f64, w: f64) -> Result<Mat<f64>, OptimError> {
    let g = g_entries(n, length, w)?;
    Ok(Mat::from_fn(n, n, g))
}

/// The exact dissipation matrix `D(ε)` (`d₁ = ε̇·D(ε)ε̇`, divided by μ) for an admissible
/// strain vector, from the weights and `v(ε)` of the dynamics crate.
pub fn dissipation_matrix(crawler: &Crawler, strain: &[f64]) -> Result<Mat<f64>, OptimError> {
    let n = crawler.segments();
    let l = crawler.length();
    let mut v = vec![0.0; n];
    crawler.velocity_coefficients(strain, &mut v)?;
    let mut w = vec![0.0; n];
    let scale = crawler.friction().normalised_weights(strain, &mut w)?;
    let factor = scale.0.exp();
    if !factor.is_finite() {
        return Err(OptimError::Overflow {
            what: "dissipation weights (1+ε)^(1−p)",
        });
    }
    let mut d = Mat::<f64>::zeros(n, n);
    // C_n = v + L·[k < n]
    let mut c = v.clone();
    for seg in 0..n {
        let wn = factor * w[seg] * l;
        for i in 0..n {
            for j in 0..n {
                let mut x = c[i] * c[j];
                if i == seg {
                    x += 0.5 * l * c[j];
                }
                if j == seg {
                    x += 0.5 * l * c[i];
                }
                if i == seg && j == seg {
                    x += l * l / 3.0;
                }
                d[(i, j)] += wn * x;
            }
        }
        c[seg] += l;
    }
    Ok(d)
}

/// The reflection `K` (anti-identity) applied on both sides: `(KᵀMK)_{ij} = M_{N−1−i, N−1−j}`.
pub fn reflect(m: &Mat<f64>) -> Mat<f64> {
    let n = m.nrows();
    Mat::from_fn(n, n, |i, j| m[(n - 1 - i, n - 1 - j)])
}
