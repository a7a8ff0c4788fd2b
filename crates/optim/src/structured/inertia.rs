//! The inertia of the small Hermitian capacitance matrices `S(σ)` (size `2 + |Z|`) that turn
//! the signs of the diagonal into the count `#{λ > σ} = #{k ∉ Z : d_k(σ) > 0} + π(S(σ)) − 1`
//! of the pencil `(iV, M)` (eqs. 21–22; module docs of [`super`], "Counting eigenvalues" and
//! "Inertia of the capacitance matrix"): a Bunch–Kaufman LDLᴴ factorisation, equilibrated by
//! powers of two and certified by a backward-error bound ([`inertia_in_place`],
//! [`ldl_inertia`]), and faer's eigensolver where that bound cannot certify the signs
//! ([`positive`]).

use crate::OptimError;
use faer::{Mat, MatRef, Side, c64};

/// The largest size of capacitance matrix whose inertia [`ldl_inertia`] computes (larger ones,
/// many shifts on diagonal zeros at once, go to the eigensolver).
const LDL_MAX: usize = 8;

/// `|re| + |im|`, the modulus LAPACK's Hermitian factorisations pivot on.
fn cabs1(z: c64) -> f64 {
    z.re.abs() + z.im.abs()
}

/// `2^e` for `−1022 ≤ e ≤ 1023`, exactly.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// The inertia `(π, ν)` (numbers of positive and negative eigenvalues) of the Hermitian `m × m`
/// matrix `a` (row-major, both triangles, `m ≤ LDL_MAX`; overwritten), or `None` when the
/// factorisation cannot certify it.
///
/// Sylvester's law of inertia on a Bunch–Kaufman factorisation `P Â Pᵀ = L D L^H` (`D` with
/// 1×1 and 2×2 blocks; a 2×2 pivot is chosen only when its off-diagonal entry dominates, so
/// its determinant is negative and it contributes one eigenvalue of each sign), after an
/// equilibration `Â = Δ a Δ` by powers of two (exact, and a congruence: the inertia is that of
/// `a`; it matters because the capacitance matrices are strongly graded, diagonal entries 5 and
/// 5·10⁹ at N = 10⁶). The computed factors are exact for `Â + E` with
/// `‖E‖ ≤ c·m·ε (‖Â‖ + ‖L‖²‖D‖)` (Higham, *Accuracy and Stability*, Thm 11.3), and
/// `|μ(L D L^H)| ≥ min|μ(D)| / ‖L⁻¹‖²` (Ostrowski), so the signs are those of `Â` when
/// `min|μ(D)| / ‖L⁻¹‖_F² > 16 m² ε (‖Â‖_F + 2‖L‖_F² max|μ(D)|)`; otherwise (a pivot tiny
/// relative to the matrix: a shift within ~1e-12 relative of an eigenvalue), and for a zero
/// row, a zero column or a non-finite entry, `None`.
fn inertia_in_place(a: &mut [c64], m: usize) -> Option<(usize, usize)> {
    debug_assert!(m <= LDL_MAX && a.len() >= m * m);
    if a[..m * m]
        .iter()
        .any(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return None;
    }
    // equilibration: twice Δ_ii = 2^(−⌊e_i/2⌋), e_i the binary exponent of the row's largest entry
    for _ in 0..2 {
        let mut f = [1.0f64; LDL_MAX];
        for i in 0..m {
            let rmax = (0..m).map(|j| cabs1(a[i * m + j])).fold(0.0, f64::max);
            let e = ((rmax.to_bits() >> 52) & 0x7ff) as i32;
            if e == 0 || e == 0x7ff {
                return None; // a zero (or subnormal) row: singular
            }
            f[i] = pow2(-(e - 1023).div_euclid(2));
        }
        for i in 0..m {
            for j in 0..m {
                a[i * m + j] *= f[i] * f[j];
            }
        }
    }
    let norm = a[..m * m].iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
    let zero = c64::new(0.0, 0.0);
    let mut l = [zero; LDL_MAX * LDL_MAX];
    for i in 0..m {
        l[i * m + i] = c64::new(1.0, 0.0);
    }
    // symmetric interchange of rows/columns i and j ≥ k (and of the rows of L's first k columns)
    let swap = |a: &mut [c64], l: &mut [c64], k: usize, i: usize, j: usize| {
        if i == j {
            return;
        }
        for c in 0..m {
            a.swap(i * m + c, j * m + c);
        }
        for r in 0..m {
            a.swap(r * m + i, r * m + j);
        }
        for c in 0..k {
            l.swap(i * m + c, j * m + c);
        }
    };
    let alpha = (1.0 + 17f64.sqrt()) / 8.0;
    let (mut pos, mut neg) = (0usize, 0usize);
    let (mut mu_min, mut mu_max) = (f64::INFINITY, 0.0f64);
    let mut k = 0;
    while k < m {
        let akk = a[k * m + k].re.abs();
        let (mut r, mut lam) = (k, 0.0f64);
        for i in k + 1..m {
            let v = cabs1(a[i * m + k]);
            if v > lam {
                lam = v;
                r = i;
            }
        }
        if !(akk.max(lam) > 0.0) {
            return None; // a zero column: singular
        }
        let two = if akk >= alpha * lam {
            false
        } else {
            let sig = (k..m)
                .filter(|&j| j != r)
                .map(|j| cabs1(a[j * m + r]))
                .fold(0.0, f64::max);
            if akk * sig >= alpha * lam * lam {
                false
            } else if a[r * m + r].re.abs() >= alpha * sig {
                swap(a, &mut l, k, k, r);
                false
            } else {
                swap(a, &mut l, k, k + 1, r);
                true
            }
        };
        if !two {
            let d = a[k * m + k].re;
            if d > 0.0 {
                pos += 1;
            } else if d < 0.0 {
                neg += 1;
            } else {
                return None;
            }
            mu_min = mu_min.min(d.abs());
            mu_max = mu_max.max(d.abs());
            for i in k + 1..m {
                l[i * m + k] = a[i * m + k] / d;
            }
            for i in k + 1..m {
                for j in k + 1..m {
                    let u = l[i * m + k] * a[j * m + k].conj();
                    a[i * m + j] -= u;
                }
                a[i * m + i].im = 0.0;
            }
            k += 1;
        } else {
            // E = [[p, conj e], [e, q]], det E < 0 (|pq| < 2α²|e|² < |e|²)
            let (p, q, e) = (
                a[k * m + k].re,
                a[(k + 1) * m + k + 1].re,
                a[(k + 1) * m + k],
            );
            let det = p * q - e.norm_sqr();
            if !(det < 0.0) {
                return None;
            }
            pos += 1;
            neg += 1;
            let big = 0.5 * (p + q).abs() + (0.25 * (p - q) * (p - q) + e.norm_sqr()).sqrt();
            mu_min = mu_min.min(-det / big);
            mu_max = mu_max.max(big);
            for i in k + 2..m {
                let (w0, w1) = (a[i * m + k], a[i * m + k + 1]);
                l[i * m + k] = (w0 * q - w1 * e) / det;
                l[i * m + k + 1] = (w1 * p - w0 * e.conj()) / det;
            }
            for i in k + 2..m {
                for j in k + 2..m {
                    let u = l[i * m + k] * a[j * m + k].conj()
                        + l[i * m + k + 1] * a[j * m + k + 1].conj();
                    a[i * m + j] -= u;
                }
                a[i * m + i].im = 0.0;
            }
            k += 2;
        }
    }
    // ‖L‖_F² and ‖L⁻¹‖_F² (forward substitution, column by column)
    let l_norm2: f64 = l[..m * m].iter().map(|z| z.norm_sqr()).sum();
    let mut linv_norm2 = 0.0;
    for c in 0..m {
        let mut x = [zero; LDL_MAX];
        x[c] = c64::new(1.0, 0.0);
        for i in c + 1..m {
            let mut s = zero;
            for j in c..i {
                s += l[i * m + j] * x[j];
            }
            x[i] = -s;
        }
        linv_norm2 += x[..m].iter().map(|z| z.norm_sqr()).sum::<f64>();
    }
    let mf = m as f64;
    let backward = 16.0 * mf * mf * f64::EPSILON * (norm + 2.0 * l_norm2 * mu_max);
    if mu_min > backward * linv_norm2 {
        Some((pos, neg))
    } else {
        None
    }
}

/// The inertia `(π, ν)` of a small Hermitian matrix (lower triangle read) by a pivoted LDL^H
/// factorisation, when the factorisation certifies it (see the module docs); `None` when a
/// pivot is too small for that, the matrix is singular or larger than 8×8. What
/// [`StructuredPencil::count_above`](super::StructuredPencil::count_above) uses before falling
/// back to an eigensolver.
pub fn ldl_inertia(s: MatRef<'_, c64>) -> Option<(usize, usize)> {
    let m = s.nrows();
    if m != s.ncols() || m == 0 || m > LDL_MAX {
        return None;
    }
    let mut a = [c64::new(0.0, 0.0); LDL_MAX * LDL_MAX];
    for i in 0..m {
        for j in 0..=i {
            a[i * m + j] = s[(i, j)];
            a[j * m + i] = s[(i, j)].conj();
        }
        a[i * m + i].im = 0.0;
    }
    inertia_in_place(&mut a, m)
}

/// Number of positive eigenvalues of a small Hermitian matrix by its eigenvalues.
fn positive_by_eigenvalues(s: &Mat<c64>) -> Result<usize, OptimError> {
    let ev = s.self_adjoint_eigenvalues(Side::Lower).map_err(|_| {
        OptimError::EigenSolver("the capacitance eigensolver did not converge".into())
    })?;
    Ok(ev.iter().filter(|&&x| x > 0.0).count())
}

/// Number of positive eigenvalues of the Hermitian `m × m` matrix `s` (row-major): by LDL^H
/// ([`inertia_in_place`]) when it certifies the signs, otherwise by the eigensolver.
pub(super) fn positive(s: &[c64], m: usize) -> Result<usize, OptimError> {
    if m <= LDL_MAX {
        let mut a = [c64::new(0.0, 0.0); LDL_MAX * LDL_MAX];
        a[..m * m].copy_from_slice(&s[..m * m]);
        if let Some((p, _)) = inertia_in_place(&mut a, m) {
            return Ok(p);
        }
    }
    positive_by_eigenvalues(&Mat::from_fn(m, m, |i, j| s[i * m + j]))
}
