//! The largest-modulus eigenpair of the pencil `(iV, B)`, `iV e = λ B e`, for a real
//! skew-symmetric `V` and a symmetric positive definite `B`.
//!
//! faer has no Hermitian-definite generalized solver, so the pencil is reduced with the
//! Cholesky factor `B = L Lᵀ`: `S = L⁻¹ V L⁻ᵀ` is real skew-symmetric, `iS` is Hermitian with
//! the same eigenvalues, and `e = L⁻ᵀ u` for an eigenvector `u` of `iS` (`e^H B e = u^H u = 1`).
//! The eigenvalues come in pairs `±λ` (`e ↦ ē`), so the largest modulus is the largest
//! eigenvalue; its eigenspace is one-dimensional (beyond the ± pair) when it is strictly
//! larger than the next one, which is checked and reported (the optimality theorem of
//! section 2.2 needs it).

use crate::OptimError;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, Par, Side, c64};

/// The top eigenpair with its diagnostics.
#[derive(Debug, Clone)]
pub struct Eigenpair {
    /// The largest eigenvalue `λ > 0` of `iV e = λ B e` (= the largest modulus).
    pub lambda: f64,
    /// Its eigenvector, normalised by `e^H B e = 1`.
    pub vector: Vec<c64>,
    /// The next eigenvalue below `λ` and the relative gap `(λ − λ₂)/λ`.
    pub second: f64,
    pub relative_gap: f64,
    /// `‖iV e − λ B e‖ / (‖V‖_F ‖e‖)`.
    pub residual: f64,
}

/// Relative gap below which the top eigenspace is reported as degenerate.
pub const DEGENERACY_TOLERANCE: f64 = 1e-10;

/// The Cholesky factor `L` of `B` and `Z = (L⁻¹ (L⁻¹ V)ᵀ)` with `S = L⁻¹ V L⁻ᵀ = Zᵀ`;
/// `b_name` names `B` when it is not positive definite.
fn reduce(
    v: &Mat<f64>,
    b: &Mat<f64>,
    b_name: &'static str,
) -> Result<(faer::linalg::solvers::Llt<f64>, Mat<f64>), OptimError> {
    let llt = b.llt(Side::Lower).map_err(|e| match e {
        faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index } => {
            OptimError::NotPositiveDefinite {
                matrix: b_name,
                pivot: index + 1,
            }
        }
    })?;
    let l = llt.L();
    let mut y = v.clone();
    solve_lower_triangular_in_place(l, y.as_mut(), Par::Seq);
    let mut z = y.transpose().to_owned();
    solve_lower_triangular_in_place(l, z.as_mut(), Par::Seq);
    Ok((llt, z))
}

/// Entries of `V` and `B` outside `[2^−RESCALE_RANGE, 2^RESCALE_RANGE]` (in their largest
/// modulus) are brought back to ~1 before the solve.
const RESCALE_RANGE: i32 = 64;

/// An exact rescaling of the pencil `(iV, B)` by powers of two: `V' = 2^−s V`, `B' = 4^−t B`
/// have the eigenvalues `λ' = 2^{2t−s} λ` and the eigenvectors `e' = 2^t e` (`e'^H B' e' = 1`).
/// Every operation of the solve commutes with a power-of-two scale (the square root too, for
/// the even power `4^t`), so the scaled solve gives the unscaled numbers, bit for bit, except
/// where those would have left the range of `f64`: the eigenvalue `λ = σ_max` comes from
/// `SᵀS`, whose entries square `‖V‖/‖B‖`, and at `λ ≲ 10⁻¹⁵⁴` (tiny `L`, huge `w`) they
/// underflowed to `λ = 0`, reported as "p = 1: V = 0"; at `λ ≳ 10¹⁵⁴` (huge `|p − 1|`) they
/// overflowed. Pencils within the range are solved as given (the same bits as before).
struct Rescale {
    v: Option<Mat<f64>>,
    b: Option<Mat<f64>>,
    /// The exponents of `V' = 2^−s V` and `B' = 4^−t B`.
    s: i32,
    t: i32,
}

impl Rescale {
    fn of(v: &Mat<f64>, b: &Mat<f64>) -> Rescale {
        let exponent = |m: &Mat<f64>| {
            let top = (0..m.ncols())
                .flat_map(|j| (0..m.nrows()).map(move |i| (i, j)))
                .map(|(i, j)| m[(i, j)].abs())
                .fold(0.0f64, f64::max);
            if top > 0.0 && top.is_finite() {
                top.log2().floor() as i32
            } else {
                0
            }
        };
        let (ev, eb) = (exponent(v), exponent(b));
        let s = if ev.abs() > RESCALE_RANGE { ev } else { 0 };
        let t = if eb.abs() > RESCALE_RANGE { eb / 2 } else { 0 };
        let scale = |m: &Mat<f64>, k: i32| {
            // 2^−k in two exact steps: each factor is a normal number for |k| ≤ 2046
            let (h1, h2) = (power_of_two(-(k / 2)), power_of_two(-(k - k / 2)));
            Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * h1 * h2)
        };
        Rescale {
            v: (s != 0).then(|| scale(v, s)),
            b: (t != 0).then(|| scale(b, 2 * t)),
            s,
            t,
        }
    }

    /// `λ = 2^{s − 2t} λ'`.
    fn eigenvalue(&self, lambda: f64) -> f64 {
        let k = self.s - 2 * self.t;
        lambda * power_of_two(k / 2) * power_of_two(k - k / 2)
    }

    /// An error when the rescaled pencil's top eigenvalue `λ' > 0` is not a normal `f64` once
    /// scaled back (`λ = 0` or `∞` would be reported as a gait).
    fn in_range(&self, scaled: f64, lambda: f64) -> Result<(), OptimError> {
        if scaled > 0.0 && !(lambda.is_normal()) {
            return Err(OptimError::EigenSolver(format!(
                "the largest eigenvalue of (iV, B), λ = {scaled:e}·2^{}, is outside the range of f64 (its scale is that of |p − 1|·L/(w + L³)): choose units, p or w that bring it into range",
                self.s - 2 * self.t
            )));
        }
        Ok(())
    }

    /// `e = 2^−t e'`.
    fn vector(&self, mut e: Vec<c64>) -> Vec<c64> {
        if self.t != 0 {
            let (h1, h2) = (
                power_of_two(-(self.t / 2)),
                power_of_two(-(self.t - self.t / 2)),
            );
            for z in &mut e {
                *z = c64::new(z.re * h1 * h2, z.im * h1 * h2);
            }
        }
        e
    }
}

/// `2^e`, exactly, for `e` in the normal exponents `[−1022, 1023]`.
fn power_of_two(e: i32) -> f64 {
    f64::from_bits(((e.clamp(-1022, 1023) + 1023) as u64) << 52)
}

/// Solves `iV e = λ B e` for the largest `λ`; `b_name` names `B` in errors.
pub fn largest_eigenpair(
    v: &Mat<f64>,
    b: &Mat<f64>,
    b_name: &'static str,
) -> Result<Eigenpair, OptimError> {
    let n = v.nrows();
    let scaled = Rescale::of(v, b);
    let (v, b) = (
        scaled.v.as_ref().unwrap_or(v),
        scaled.b.as_ref().unwrap_or(b),
    );
    let (llt, z) = reduce(v, b, b_name)?;
    let l = llt.L();
    // S_ij = z_ji, kept exactly skew
    let sk = Mat::<f64>::from_fn(n, n, |i, j| 0.5 * (z[(j, i)] - z[(i, j)]));
    // The eigenvalues of iS are ±σ_i, σ_i the singular values of S; the top eigenspace of the
    // real symmetric M = SᵀS holds x and Sx/σ for the top pair, and u = x + i Sx/σ is the
    // eigenvector of iS for +σ (iS u = iSx − S²x/σ = σ(Sx/σ)i + σx). Real arithmetic is about
    // four times cheaper than the complex Hermitian eigensolver.
    let m = sk.transpose() * &sk;
    // SᵀS squares V's scale |p − 1|·L²: beyond ~10¹⁵⁰ it overflows, and the eigensolver would
    // see inf/NaN (reported before as "V = 0" or as a failure to converge)
    if !(0..n).all(|j| (0..n).all(|i| m[(i, j)].is_finite())) {
        return Err(OptimError::Overflow {
            what: "|p − 1| or L too large for f64 (the gait's shape depends on p − 1 only through its sign, so a smaller |p − 1| gives the same gait): SᵀS of the reduced pencil (iV, B), of size ((p − 1)L)², would",
        });
    }
    let evd = m.self_adjoint_eigen(Side::Lower).map_err(|_| {
        OptimError::EigenSolver("the symmetric eigensolver did not converge".into())
    })?;
    let mu = evd.S();
    let lambda = mu[n - 1].max(0.0).sqrt();
    // the eigenvalues of M come in equal pairs; the next distinct one is two places down (for
    // odd N the lone zero eigenvalue of S sits at the bottom and does not matter here)
    let second = if n >= 3 {
        mu[n - 3].max(0.0).sqrt()
    } else {
        0.0
    };
    if !(lambda > 0.0) {
        return Err(OptimError::NoMotion);
    }
    let relative_gap = (lambda - second) / lambda;
    if relative_gap <= DEGENERACY_TOLERANCE {
        return Err(OptimError::DegenerateEigenspace { lambda, second });
    }
    let x = evd.U().col(n - 1);
    let sx = &sk * x;
    let scale = std::f64::consts::FRAC_1_SQRT_2 / x.norm_l2();
    // e = L⁻ᵀ u, real and imaginary parts separately
    let mut re = Mat::<f64>::from_fn(n, 2, |i, k| {
        if k == 0 {
            scale * x[i]
        } else {
            scale * sx[i] / lambda
        }
    });
    solve_upper_triangular_in_place(l.transpose(), re.as_mut(), Par::Seq);
    let vector: Vec<c64> = (0..n).map(|i| c64::new(re[(i, 0)], re[(i, 1)])).collect();
    let residual = residual(v, b, lambda, &vector);
    let scaled_lambda = lambda;
    let (lambda, second) = (scaled.eigenvalue(lambda), scaled.eigenvalue(second));
    scaled.in_range(scaled_lambda, lambda)?;
    let vector = scaled.vector(vector);
    Ok(Eigenpair {
        lambda,
        vector,
        second,
        relative_gap,
        residual,
    })
}

/// `‖iV e − λ B e‖₂ / (‖V‖_F ‖e‖₂)`.
pub fn residual(v: &Mat<f64>, b: &Mat<f64>, lambda: f64, e: &[c64]) -> f64 {
    let n = v.nrows();
    let (mut num, mut vnorm, mut enorm) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let mut r = c64::new(0.0, 0.0);
        for j in 0..n {
            // (iV e)_i − λ (B e)_i
            r += c64::new(0.0, v[(i, j)]) * e[j] - c64::new(lambda * b[(i, j)], 0.0) * e[j];
            vnorm += v[(i, j)] * v[(i, j)];
        }
        num += r.norm_sqr();
        enorm += e[i].norm_sqr();
    }
    let plain = num.sqrt() / (vnorm.sqrt() * enorm.sqrt()).max(f64::MIN_POSITIVE);
    if plain.is_finite() || n == 0 {
        return plain;
    }
    // the squares overflowed (|p − 1|·L beyond ~10¹⁵⁰): the ratio does not change when V and
    // λB are divided by their largest entry and e by its, so recompute in range
    let s = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|(i, j)| v[(i, j)].abs().max((lambda * b[(i, j)]).abs()))
        .fold(0.0, f64::max);
    let se = e.iter().map(|z| z.norm()).fold(0.0, f64::max);
    if !(s.is_finite() && s > 0.0 && se.is_finite() && se > 0.0) {
        return plain;
    }
    let (mut num, mut vnorm, mut enorm) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let mut r = c64::new(0.0, 0.0);
        for j in 0..n {
            let (vij, bij) = (v[(i, j)] / s, lambda * b[(i, j)] / s);
            r += c64::new(0.0, vij) * (e[j] / se) - c64::new(bij, 0.0) * (e[j] / se);
            vnorm += vij * vij;
        }
        num += r.norm_sqr();
        enorm += (e[i] / se).norm_sqr();
    }
    num.sqrt() / (vnorm.sqrt() * enorm.sqrt()).max(f64::MIN_POSITIVE)
}

/// The `k` largest eigenvalues of `iV e = λ B e` with their eigenvectors (`e^H B e = 1`) and
/// residuals, and the eigenvalue after them (0 if there is none above 0), by the complex
/// Hermitian eigensolver on `L⁻¹ (iV) L⁻ᵀ` (dense, O(N³)).
#[allow(clippy::type_complexity)]
pub fn top_eigenpairs(
    v: &Mat<f64>,
    b: &Mat<f64>,
    k: usize,
    b_name: &'static str,
) -> Result<(Vec<(f64, Vec<c64>, f64)>, f64), OptimError> {
    let n = v.nrows();
    let scaled = Rescale::of(v, b);
    let (v, b) = (
        scaled.v.as_ref().unwrap_or(v),
        scaled.b.as_ref().unwrap_or(b),
    );
    let (llt, z) = reduce(v, b, b_name)?;
    let l = llt.L();
    let h = Mat::<c64>::from_fn(n, n, |i, j| c64::new(0.0, 0.5 * (z[(j, i)] - z[(i, j)])));
    let evd = h.self_adjoint_eigen(Side::Lower).map_err(|_| {
        OptimError::EigenSolver("the Hermitian eigensolver did not converge".into())
    })?;
    let vals = evd.S();
    let mut out = Vec::with_capacity(k);
    for j in 0..k.min(n) {
        let idx = n - 1 - j;
        let lambda = vals[idx].re;
        let u = evd.U().col(idx);
        let mut re = Mat::<f64>::from_fn(n, 2, |i, c| if c == 0 { u[i].re } else { u[i].im });
        solve_upper_triangular_in_place(l.transpose(), re.as_mut(), Par::Seq);
        let e: Vec<c64> = (0..n).map(|i| c64::new(re[(i, 0)], re[(i, 1)])).collect();
        let r = residual(v, b, lambda, &e);
        if j == 0 {
            scaled.in_range(lambda, scaled.eigenvalue(lambda))?;
        }
        out.push((scaled.eigenvalue(lambda), scaled.vector(e), r));
    }
    let next = if n > k {
        scaled.eigenvalue(vals[n - 1 - k].re.max(0.0))
    } else {
        0.0
    };
    Ok((out, next))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense solver's answer does not depend on faer's global parallelism (a process-wide
    /// setting that defaults to rayon; the CLI sets `Par::Seq`, library callers such as the
    /// Python module or a test may not): the pencil of a 240-segment gait (blocked Cholesky,
    /// matmul and eigensolver paths) is solved under both and must agree to the bit.
    #[test]
    fn dense_answer_is_the_same_under_any_global_parallelism() {
        let n = 240;
        let p = peristalsis_friction::PModel::new(3.0).expect("a finite p");
        let v = crate::matrices::v_matrix(n, 0.7, p).expect("V of a valid body");
        let g = crate::matrices::g_matrix(n, 0.7, 0.25).expect("G of a valid body");
        let solve = |par| {
            faer::set_global_parallelism(par);
            largest_eigenpair(&v, &g, "G").expect("a simple top eigenvalue")
        };
        let seq = solve(Par::Seq);
        let par = solve(Par::rayon(2));
        faer::set_global_parallelism(Par::Seq);
        assert_eq!(seq.lambda.to_bits(), par.lambda.to_bits());
        assert_eq!(seq.residual.to_bits(), par.residual.to_bits());
        for (a, b) in seq.vector.iter().zip(&par.vector) {
            assert_eq!(
                (a.re.to_bits(), a.im.to_bits()),
                (b.re.to_bits(), b.im.to_bits())
            );
        }
    }

    /// V is linear in p − 1 (`matrices::v_entries`): at p = 10¹⁰ the eigenvalue is
    /// (10¹⁰ − 1)/(3 − 1) times that of p = 3 and the gait is the same; at p = 1.5·10²⁰⁹, where
    /// SᵀS of the unscaled pencil overflows (reported as such before the pencil was rescaled;
    /// earlier still as "p = 1: V = 0"), the same law holds.
    #[test]
    fn huge_p_scales_the_eigenvalue() {
        let (n, length, w) = (8, 1.0, 10.0);
        let g = crate::matrices::g_matrix(n, length, w).unwrap();
        let solve = |p: f64| {
            let friction = peristalsis_friction::PModel::new(p).unwrap();
            let v = crate::matrices::v_matrix(n, length, friction).unwrap();
            largest_eigenpair(&v, &g, "G").unwrap()
        };
        let base = solve(3.0);
        for p in [1e10, 1.528e209] {
            let big = solve(p);
            let ratio = (p - 1.0) / 2.0;
            assert!((big.lambda / (base.lambda * ratio) - 1.0).abs() <= 1e-12);
            // the same gait: e^H G e = 1 fixes its scale, so the vectors agree up to a phase
            let phase = big.vector[0] / base.vector[0];
            for (a, b) in big.vector.iter().zip(&base.vector) {
                assert!(
                    (*a - *b * phase).norm() <= 1e-12 * b.norm().max(1e-3),
                    "p = {p:e}"
                );
            }
            assert!(big.residual <= 1e-12, "{:e}", big.residual);
        }
    }

    /// The pencil is solved at any scale of `V` and `B` that `f64` holds: `(iV, B)` and
    /// `(2^a iV, 2^b B)` have the eigenvalues `λ 2^{a−b}` and the eigenvectors `2^{−b/2} e`
    /// (exact laws of the pencil). Before the rescaling, `λ ≲ 10⁻¹⁵⁴` underflowed in `SᵀS` to
    /// `λ = 0` and was reported as "p = 1: V = 0" (`gait --w 1e300`, `--length 1e-100`).
    #[test]
    fn pencils_at_extreme_scales_are_solved() {
        let n = 7;
        let friction = peristalsis_friction::PModel::new(4.0).unwrap();
        let v = crate::matrices::v_matrix(n, 0.9, friction).unwrap();
        let g = crate::matrices::g_matrix(n, 0.9, 0.3).unwrap();
        let base = largest_eigenpair(&v, &g, "G").unwrap();
        let (top, next) = top_eigenpairs(&v, &g, 2, "G").unwrap();
        for (a, b) in [
            (-700, 0),
            (0, 700),
            (-400, 400),
            (600, -300),
            (500, 0),
            (0, -800),
        ] {
            let sa = 2f64.powi(a);
            let sb = 2f64.powi(b);
            let vs = Mat::from_fn(n, n, |i, j| v[(i, j)] * sa);
            let gs = Mat::from_fn(n, n, |i, j| g[(i, j)] * sb);
            let law = 2f64.powi(a - b);
            let pair = largest_eigenpair(&vs, &gs, "G").unwrap();
            assert!(
                (pair.lambda / (base.lambda * law) - 1.0).abs() <= 1e-12,
                "{a} {b}"
            );
            assert!(
                (pair.second / (base.second * law) - 1.0).abs() <= 1e-10,
                "{a} {b}"
            );
            assert!(pair.residual <= 1e-12, "{a} {b}: {:e}", pair.residual);
            let unit = 2f64.powf(-b as f64 / 2.0);
            let phase = pair.vector[0] / (base.vector[0] * unit);
            for (x, y) in pair.vector.iter().zip(&base.vector) {
                let want = *y * unit * phase;
                assert!(
                    (*x - want).norm() <= 1e-12 * unit * y.norm().max(1e-3),
                    "{a} {b}"
                );
            }
            let (t2, n2) = top_eigenpairs(&vs, &gs, 2, "G").unwrap();
            for ((l2, _, r2), (l1, _, _)) in t2.iter().zip(&top) {
                assert!((l2 / (l1 * law) - 1.0).abs() <= 1e-12, "{a} {b}");
                assert!(*r2 <= 1e-12);
            }
            assert!((n2 / (next * law) - 1.0).abs() <= 1e-10 || next == 0.0);
        }
        // an eigenvalue beyond the range of f64 is an error, not λ = 0 (or ∞) as a gait
        for (a, b) in [(-1000, 1000), (1000, -1000)] {
            let vs = Mat::from_fn(n, n, |i, j| v[(i, j)] * 2f64.powi(a / 2) * 2f64.powi(a / 2));
            let gs = Mat::from_fn(n, n, |i, j| g[(i, j)] * 2f64.powi(b / 2) * 2f64.powi(b / 2));
            for r in [
                largest_eigenpair(&vs, &gs, "G").map(|_| ()),
                top_eigenpairs(&vs, &gs, 2, "G").map(|_| ()),
            ] {
                match r {
                    Err(OptimError::EigenSolver(m)) => assert!(m.contains("outside the range")),
                    other => panic!("{a} {b}: {other:?}"),
                }
            }
        }
        // within the range nothing is rescaled: the same bits as the plain solve
        let vs = Mat::from_fn(n, n, |i, j| v[(i, j)] * 2f64.powi(60));
        let pair = largest_eigenpair(&vs, &g, "G").unwrap();
        assert_eq!(Rescale::of(&vs, &g).s, 0);
        assert!((pair.lambda / (base.lambda * 2f64.powi(60)) - 1.0).abs() <= 1e-12);
    }

    /// The residual is a ratio, unchanged when V and B are scaled together; at a scale whose
    /// squares overflow (the `scenario_wide` finding at p = 1.5·10²⁹⁰) it is still the same
    /// number, not inf.
    #[test]
    fn residual_is_scale_invariant_beyond_the_range_of_the_squares() {
        let (n, length, w) = (6, 1.0, 0.5);
        let friction = peristalsis_friction::PModel::new(3.0).unwrap();
        let v = crate::matrices::v_matrix(n, length, friction).unwrap();
        let g = crate::matrices::g_matrix(n, length, w).unwrap();
        let pair = largest_eigenpair(&v, &g, "G").unwrap();
        let base = residual(&v, &g, pair.lambda, &pair.vector);
        let s = 1e290;
        let vs = Mat::from_fn(n, n, |i, j| v[(i, j)] * s);
        let big = residual(&vs, &g, pair.lambda * s, &pair.vector);
        assert!(big.is_finite(), "{big:e}");
        assert!(
            (big - base).abs() <= 1e-15 + 1e-6 * base,
            "{big:e} vs {base:e}"
        );
    }
}
