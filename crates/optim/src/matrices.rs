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
//!
//! # Heterogeneous bodies (issue 20)
//!
//! For a [`Body`] with lengths `L_n`, coefficients `μ_n`, exponents `p_n` (eq. 11 re-derived in
//! `peristalsis_dynamics::body`: `v_k = −L_k (c_k/2 + Σ_{n>k} c_n)/C`,
//! `c_n = μ_n L_n (1+ε_n)^{1−p_n}`, `C = Σ c_n`), write `a_n = μ_n L_n` (the weights at rest),
//! `A = Σ a_n`, the prefix and suffix sums `u_k = Σ_{n<k} a_n + a_k/2`, `r_k = Σ_{n>k} a_n + a_k/2`
//! (so `u_k + r_k = A`), and `β_j = (1−p_j) a_j / A` (`∂c_j/∂ε_j = (1−p_j) a_j` at rest).
//!
//! **V.** Differentiating `v_k` at `ε = 0`,
//! `∂v_k/∂ε_j = L_k β_j (r_k/A − δ_{kj}/2 − [j > k])`; the diagonal cancels in the skew part and
//! `r_k/A − 1 = −u_k/A`, so for `k < j`
//!
//! `V_{kj} = −(L_k β_j u_k + L_j β_k r_j) / (2A)`, `V_{jk} = −V_{kj}`, `V_{kk} = 0`
//!
//! (both products have the sign of `1 − p`; no cancellation when the `p_n` agree). With equal
//! values `a_n = a`, `u_k + r_j = a (N + k − j)` and this is the paper's Toeplitz `V`.
//!
//! **D(ε).** The friction power is, segment by segment (the same integral as above with
//! per-segment `L_n`, `μ_n`, `w_n = (1+ε_n)^{1−p_n}`),
//! `d₁ = Σ_n μ_n w_n (L_n c_n² + L_n² c_n ε̇_n + L_n³ ε̇_n²/3)`, `c_n = ẋ0 + Σ_{m<n} L_m ε̇_m = C_n·ε̇`,
//! `C_{n,i} = v_i + L_i [i < n]`. With `b_n = μ_n w_n L_n`, `B = Σ_n b_n` and `T_k = Σ_{n>k} b_n`
//! the sum over `n` collapses (`Σ_n b_n [i<n][j<n] = T_{max(i,j)}`), so each entry is O(1):
//!
//! `D_{ij} = v_i v_j B + v_i L_j T_j + v_j L_i T_i + L_i L_j T_{max(i,j)}`
//! `       + (L_j²/2) μ_j w_j C_{j,i} + (L_i²/2) μ_i w_i C_{i,j} + δ_{ij} (L_i³/3) μ_i w_i`.
//!
//! This `D` carries the coefficients `μ_n` as given: the friction power itself, so a heavier
//! segment dissipates more; the homogeneous [`dissipation_matrix`] is this at `μ = 1`
//! ("divided by μ"). **G** `= D(0) + w I` with `w_n = 1`, `b_n = a_n`, `v = v(0)`.
//!
//! **Passive segments** have `ε̇_n ≡ 0`: the quadratic forms `ε̇·Vε` and `ε̇·Gε̇` only see the
//! actuated rows and columns, so the body's matrices ([`body_v_matrix`], [`body_g_matrix`],
//! [`body_dissipation_matrix`]) are those `M × M` blocks, in the order of
//! `Body::actuated_indices`. They do not depend on which segments are passive beyond that
//! (`a_n`, `A`, `u`, `r` sum over every segment; a passive segment's exponent would only enter
//! its own column), so they are the blocks of the all-actuated body's matrices, which the suite
//! checks. Passive segments' exponents are ignored; an actuated `p = ∞` is refused as above.

use crate::OptimError;
use faer::Mat;
use peristalsis_dynamics::{Body, Crawler};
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
    if !(MIN_LENGTH..=MAX_LENGTH).contains(&length) {
        return Err(OptimError::InvalidParameter {
            name: "length",
            value: length,
            allowed: "1e-100 ≤ L ≤ 1e100: the dissipation D(0) scales as L³, which must stay a normal f64 (rescale the unit of length)",
        });
    }
    Ok(())
}

/// The smallest segment length of the small-deformation matrices: `D(0) ∝ L³` stays a normal
/// `f64` (`L³ ≥ 10⁻³⁰⁰`); below it `G = D(0) + wI` loses its dissipation part, and at `w = 0`
/// its Cholesky factor fails for a reason that is not `w`.
pub const MIN_LENGTH: f64 = 1e-100;
/// The largest segment length: `D(0) ∝ L³` (times `N` in its sums) stays finite.
pub const MAX_LENGTH: f64 = 1e100;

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
///
/// A heterogeneous crawler ([`Crawler::with_body`] of a body that is not homogeneous) is
/// refused with [`OptimError::HeterogeneousBody`]: its dissipation is [`body_dissipation_matrix`].
pub fn dissipation_matrix(crawler: &Crawler, strain: &[f64]) -> Result<Mat<f64>, OptimError> {
    if crawler.is_heterogeneous() {
        return Err(OptimError::HeterogeneousBody {
            what: "dissipation_matrix (D/μ of a homogeneous crawler)",
            instead: "body_dissipation_matrix",
        });
    }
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

/// The small-deformation data of a body at rest (module docs): `a_n = μ_n L_n`, `A`, `u_k`, `r_k`.
fn rest_sums(body: &Body) -> (Vec<f64>, f64, Vec<f64>, Vec<f64>) {
    let n = body.segments();
    let a: Vec<f64> = body
        .lengths()
        .iter()
        .zip(body.mus())
        .map(|(l, m)| m * l)
        .collect();
    let (mut u, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut prefix = 0.0;
    for k in 0..n {
        u[k] = prefix + 0.5 * a[k];
        prefix += a[k];
    }
    let mut suffix = 0.0;
    for k in (0..n).rev() {
        r[k] = suffix + 0.5 * a[k];
        suffix += a[k];
    }
    (a, prefix, u, r)
}

/// The actuated segments of a body for the small-deformation matrices: at least two, each with
/// a finite exponent.
pub(crate) fn actuated_for_matrices(body: &Body) -> Result<Vec<usize>, OptimError> {
    let act = body.actuated_indices();
    if act.len() < 2 {
        return Err(OptimError::TooFewActuated {
            actuated: act.len(),
            segments: body.segments(),
        });
    }
    if let Some(&i) = act
        .iter()
        .find(|&&i| body.exponents()[i].exponent() == Exponent::Infinite)
    {
        return Err(OptimError::InfiniteSegmentExponent { segment: i + 1 });
    }
    Ok(act)
}

/// `V = skw(∂v/∂ε at 0)` of a body on its actuated segments (`M × M`, module docs
/// "Heterogeneous bodies"). Fails for fewer than two actuated segments or an actuated `p = ∞`.
pub fn body_v_matrix(body: &Body) -> Result<Mat<f64>, OptimError> {
    let act = actuated_for_matrices(body)?;
    let (_, total, u, r) = rest_sums(body);
    let l = body.lengths();
    let a: Vec<f64> = l.iter().zip(body.mus()).map(|(l, m)| m * l).collect();
    let beta: Vec<f64> = act
        .iter()
        .map(|&j| (1.0 - body.exponents()[j].p()) * a[j] / total)
        .collect();
    let m = act.len();
    let mut v = Mat::<f64>::zeros(m, m);
    for x in 0..m {
        for y in x + 1..m {
            let (k, j) = (act[x], act[y]);
            let e = -(l[k] * beta[y] * u[k] + l[j] * beta[x] * r[j]) / (2.0 * total);
            v[(x, y)] = e;
            v[(y, x)] = -e;
        }
    }
    Ok(v)
}

/// `G = D(0) + w I` of a body on its actuated segments (`M × M`, module docs).
pub fn body_g_matrix(body: &Body, w: f64) -> Result<Mat<f64>, OptimError> {
    check_w(w)?;
    actuated_for_matrices(body)?;
    let mut g = body_dissipation_matrix(body, &vec![0.0; body.segments()])?;
    for i in 0..g.nrows() {
        g[(i, i)] += w;
    }
    Ok(g)
}

/// The exact dissipation matrix `D(ε)` of a body (`d₁ = ε̇·D(ε)ε̇` over the actuated rates,
/// `M × M`, with the coefficients `μ_n` as given; module docs) for an admissible strain vector of
/// all `N` segments (zero on the passive ones), in O(N²).
pub fn body_dissipation_matrix(body: &Body, strain: &[f64]) -> Result<Mat<f64>, OptimError> {
    let n = body.segments();
    actuated_for_matrices(body)?;
    let mut v = vec![0.0; n];
    // the body's own formula (eq. 11 of `peristalsis_dynamics::body`), for every body
    body.velocity_coefficients(strain, &mut v)?;
    let mut w = vec![0.0; n];
    let scale = body.normalised_weights(strain, &mut w)?;
    let factor = scale.exp();
    if !factor.is_finite() {
        return Err(OptimError::Overflow {
            what: "dissipation weights μ L (1+ε)^(1−p)",
        });
    }
    let l = body.lengths();
    // b_n = μ_n w_n L_n = factor · c̃_n; μ_n w_n = b_n / L_n
    let b: Vec<f64> = w.iter().map(|x| factor * x).collect();
    let total: f64 = b.iter().sum();
    let mut tail = vec![0.0; n]; // T_k = Σ_{n>k} b_n
    let mut acc = 0.0;
    for k in (0..n).rev() {
        tail[k] = acc;
        acc += b[k];
    }
    let act = body.actuated_indices();
    let m = act.len();
    let c = |seg: usize, i: usize| v[i] + if i < seg { l[i] } else { 0.0 };
    let mut d = Mat::<f64>::zeros(m, m);
    for x in 0..m {
        let i = act[x];
        for y in x..m {
            let j = act[y];
            let mut e = v[i] * v[j] * total
                + v[i] * l[j] * tail[j]
                + v[j] * l[i] * tail[i]
                + l[i] * l[j] * tail[i.max(j)];
            e += 0.5 * l[j] * b[j] * c(j, i) + 0.5 * l[i] * b[i] * c(i, j);
            if i == j {
                e += l[i] * l[i] * b[i] / 3.0;
            }
            d[(x, y)] = e;
            d[(y, x)] = e;
        }
    }
    Ok(d)
}

/// The rows and columns `keep` of a square matrix (in that order).
pub fn restrict(m: &Mat<f64>, keep: &[usize]) -> Mat<f64> {
    Mat::from_fn(keep.len(), keep.len(), |i, j| m[(keep[i], keep[j])])
}
