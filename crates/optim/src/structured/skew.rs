//! The identity cost `M = I`: `iV` is a skew-circulant plus a rank-2 term, and its spectrum
//! solves a scalar secular equation (what the structured solver uses for [`Cost::Identity`](super::Cost::Identity)).
//!
//! **Why not the u-form.** The congruence by `J` that makes `(iV, G)` quasi-circulant turns
//! `(iV, I)` into `(iV_u, JᵀJ)`, and `J` has condition number ~N. The count's capacitance sums
//! then cancel (the bisected λ was off by 1.5e-8 relative at N = 10⁵, which `refine` reported
//! as an error), and the strains `e = J u` of the kernel vector are a small difference of large
//! parts (residual ~N²ε). Here nothing is mapped: the pencil is the Hermitian matrix `iV`.
//!
//! **Decomposition.** `V_ij = s(N − (j − i))` for `i < j` (eq. 23) is `V = sN Σ − s D`, with
//! `Σ_ij = sign(j − i)` and `D_ij = j − i`. `Σ` is skew-circulant (`t_{d−N} = −t_d`), so it is
//! diagonal in the twisted Fourier basis `U_jk = ζ_k^j/√N`, `ζ_k = e^{iφ_k}`,
//! `φ_k = π(2k + 1)/N` (`ζ_k^N = −1`), with eigenvalues `Σ_{d≥1} ζ^d = (1 + ζ)/(1 − ζ) =
//! i cot(φ/2)`. `D = 1 j̃ᵀ − j̃ 1ᵀ` with the centred ramp `j̃_j = j − (N − 1)/2` (adding a
//! multiple of `1` to `j` leaves `D` unchanged). So
//!
//! `U^H (iV) U = Λ + Ŵ Γ Ŵ^H`, `μ_k = −sN cot h_k` (`h_k = φ_k/2`), `Ŵ = U^H [1, j̃]`,
//! `Γ = s [[0, −i], [i, 0]]`,
//!
//! and, summing the geometric series (`x = e^{−iφ}`, `xᴺ = −1`),
//! `1̂_k = −i e^{ih_k} a_k`, `ĵ_k = −e^{ih_k} b_k` with `a_k = 1/(√N sin h_k)`,
//! `b_k = cos h_k/(2√N sin² h_k) = −a_k μ_k/(2sN)`: real amplitudes on one phase.
//!
//! **The secular equation.** Inertia additivity as in the module above gives
//! `#{λ > σ} = #{μ_k > σ} + π(S) − 1` with the 2 × 2 capacitance `S = −Γ⁻¹ − Ŵ^H(Λ − σ)⁻¹Ŵ`
//! (`π(−Γ⁻¹) = 1`). With `f(σ) = Σ_k a_k²/(μ_k − σ)`, `b = −aμ/(2sN)` and the exact sums
//! `Σ a_k² = N` (`Σ_k csc²(π(2k+1)/(2N)) = N²`) and `Σ a_k² μ_k = 0` (the modes pair as
//! `μ_{N−1−k} = −μ_k`), its entries reduce to `f` alone:
//!
//! `S₁₁ = −f`, `S₂₂ = −(Nσ + σ²f)/(4s²N²)`, `S₁₂ = i(N − σf)/(2sN)`,
//! **`det S = (3σ f(σ) − N)/(4s²N)`**:
//!
//! the eigenvalues of `iV` other than the `μ_k` are the roots of `3σ f(σ) = N`, and `π(S)` is
//! 1 where `3σf < N`, otherwise 2 or 0 by the sign of `S₁₁ = −f` (`det > 0` makes `S₁₁` and
//! `S₂₂` of one sign). Pairing `k` with `N − 1 − k` (`ρ_k = |μ_k|`, same `a_k`),
//! `f(σ) = 2σ Σ_pairs a_k²/((ρ_k − |σ|)(ρ_k + |σ|)) − [N odd]/(Nσ)`: one division a pair,
//! like the count kernel of the u-form, and no cancellation but that of the sum's signs
//! (compensated).
//!
//! **The eigenvector in closed form.** At a root `λ` the kernel of `S` is `y ∝ (iλ, sN)`, so
//! `x = −(Λ − λ)⁻¹ Ŵ y` is, up to a factor, `x_k = e^{ih_k} a_k (λ + μ_k/2)/(λ − μ_k)`, and
//! `e = U x` is one inverse FFT and a twist `e^{iπj/N}`: the strains themselves, with no
//! differencing. Its Rayleigh quotient in these coordinates is
//! `(Σ a²μc² − (Σ a²c)(Σ a²μc)/N) / Σ a²c²`, `c_k = (λ + μ_k/2)/(λ − μ_k)`.
//!
//! **Continuum limit.** With `σ = (p − 1)L τ/π` (`sN cot h_k → 2sN²/(π(2k + 1))`) the secular
//! equation tends to `(24/π²) Σ_k τ²/(1 − (2k + 1)²τ²) = −1`, and by
//! `Σ_k 1/((2k + 1)² − x²) = (π/(4x)) tan(πx/2)` to `tan u = −u/3`, `u = π/(2τ)`: the top
//! eigenvalue tends to `(p − 1)L/(2u*)`, `u*` the root in `(π/2, π)` (tested).
//!
//! Measured (unit and suite tests, and `peristalsis gait --b identity`): counts equal dense
//! eigenvalue counts at every shift tried, including shifts on the `μ_k`; residuals stay at
//! rounding (3e-16 at N = 50, 1.5e-15 at 2·10⁴, 1.2e-14 at 10⁶, against 1.5e-9 at 2·10⁴ by the
//! u-form); eigenvalues agree with the dense solver's to ~1e-15 (N ≤ 5000, p = 0 … 100, and
//! `L` from 1e-5 to 1e5); N = 10⁶ takes 0.22–0.53 s end to end in the CLI (133 MB).

use super::{CompensatedLanes, LANES, half_angles, inverse_fft, positive};
use crate::OptimError;
use crate::kernel::Dispatch;
use faer::c64;

/// The twisted Fourier modes of `iV` (module docs), stored as pairs `(k, N − 1 − k)`,
/// `k < (N − 1)/2`, plus the middle mode `k = (N − 1)/2` (`μ = 0`) of odd `N`.
#[derive(Debug, Clone)]
pub(super) struct SkewModes {
    n: usize,
    /// `s` of `V_ij = s(N + i − j)`.
    s: f64,
    /// `sin h_k`, `cos h_k`, `h_k = π(2k + 1)/(2N) < π/2`.
    sin: Vec<f64>,
    cos: Vec<f64>,
    /// `ρ_k = |s| N cot h_k = |μ_k|`.
    rho: Vec<f64>,
    /// `a_k² = 1/(N sin² h_k)`.
    a2: Vec<f64>,
    rho_max: f64,
    /// The twist `e^{iπj/N}` is `angle(2j)`: a table of `sin`, `cos` of `πm/(2N)`,
    /// `m = 0..=⌊N/2⌋`, the other angles by symmetry.
    tab_sin: Vec<f64>,
    tab_cos: Vec<f64>,
    /// The kernel of the table's loop and of the FFT (the pencil's).
    dispatch: Dispatch,
}

impl SkewModes {
    pub(super) fn new(n: usize, s: f64, dispatch: Dispatch) -> SkewModes {
        let nf = n as f64;
        let (tab_sin, tab_cos) = half_angles(2 * n, n / 2, dispatch);
        let pairs = n / 2;
        let mut m = SkewModes {
            n,
            s,
            sin: Vec::with_capacity(pairs),
            cos: Vec::with_capacity(pairs),
            rho: Vec::with_capacity(pairs),
            a2: Vec::with_capacity(pairs),
            rho_max: 0.0,
            tab_sin,
            tab_cos,
            dispatch,
        };
        for k in 0..pairs {
            let (sh, ch) = m.angle(2 * k + 1);
            m.sin.push(sh);
            m.cos.push(ch);
            m.rho.push(s.abs() * nf * ch / sh);
            m.a2.push(1.0 / (nf * sh * sh));
        }
        m.rho_max = m.rho.iter().fold(0.0, |a: f64, &b| a.max(b));
        m
    }

    /// `sin`, `cos` of `πm/(2N)` for `0 ≤ m ≤ 2N`, from the table by `x ↦ π/2 − x` and
    /// `x ↦ π − x` (each entry within an ulp or two of `sin_cos`; no rounded angle is reduced).
    fn angle(&self, m: usize) -> (f64, f64) {
        let n = self.n;
        let (m, flip) = if m > n { (2 * n - m, true) } else { (m, false) };
        let (sv, cv) = if 2 * m <= n {
            (self.tab_sin[m], self.tab_cos[m])
        } else {
            (self.tab_cos[n - m], self.tab_sin[n - m])
        };
        if flip { (sv, -cv) } else { (sv, cv) }
    }

    fn odd(&self) -> bool {
        !self.n.is_multiple_of(2)
    }

    /// `μ` of the stored mode `k` (index `k`) and of its partner (index `N − 1 − k`).
    fn mu(&self, k: usize) -> (f64, f64) {
        let m = -self.s.signum() * self.rho[k];
        (m, -m)
    }

    /// `(μ, a, e^{ih})` of the twisted mode of index `k` (`0 ≤ k < N`).
    fn mode(&self, k: usize) -> (f64, f64, c64) {
        let n = self.n;
        if self.odd() && 2 * k + 1 == n {
            return (0.0, 1.0 / (n as f64).sqrt(), c64::new(0.0, 1.0));
        }
        let (j, partner) = if 2 * k + 1 < n {
            (k, false)
        } else {
            (n - 1 - k, true)
        };
        let a = self.a2[j].sqrt();
        let (mu, mu_p) = self.mu(j);
        if partner {
            (mu_p, a, c64::new(-self.cos[j], self.sin[j]))
        } else {
            (mu, a, c64::new(self.cos[j], self.sin[j]))
        }
    }

    /// The tolerance below which `|μ_k − σ|` counts as a zero of the diagonal.
    fn tol(&self) -> f64 {
        1e-13 * self.rho_max
    }

    /// `#{λ > σ}` of `iV` (module docs): one pass over the pairs, or, when `σ` lies on (within
    /// `1e-13 max|μ|` of) a mode eigenvalue, the capacitance with those modes in `Z`.
    pub(super) fn count_above(&self, sigma: f64) -> Result<usize, OptimError> {
        if !sigma.is_finite() {
            return Err(OptimError::EigenSolver(format!(
                "eigenvalue count at a shift that is not finite (σ = {sigma})"
            )));
        }
        let (t, tol, nf) = (sigma.abs(), self.tol(), self.n as f64);
        let mut sums = CompensatedLanes::default();
        let (mut above, mut flagged) = (0usize, false);
        for (k, (&rho, &a2)) in self.rho.iter().zip(&self.a2).enumerate() {
            let (lo, hi) = (rho - t, rho + t);
            flagged |= lo.abs() <= tol;
            sums.add(k % LANES, a2 / (lo * hi));
            // μ = ±ρ: one above σ ≥ 0 when ρ > σ; both above σ < 0 when ρ < |σ|, else one
            above += if sigma >= 0.0 {
                (lo > 0.0) as usize
            } else {
                1 + (lo < 0.0) as usize
            };
        }
        if self.odd() {
            flagged |= t <= tol;
            above += (sigma < 0.0) as usize;
        }
        if flagged {
            return self.count_with_zeros(sigma);
        }
        let odd = if self.odd() { 1.0 } else { 0.0 };
        let f = 2.0 * sigma * sums.value() - odd / (nf * sigma);
        let h = 3.0 * sigma * f - nf;
        let p = if h < 0.0 {
            1
        } else if f < 0.0 {
            if h > 0.0 { 2 } else { 1 }
        } else if f > 0.0 || h > 0.0 {
            0
        } else {
            return self.count_with_zeros(sigma);
        };
        (above + p).checked_sub(1).ok_or_else(|| {
            OptimError::EigenSolver(format!(
                "inconsistent inertia at σ = {sigma} (capacitance matrix has no positive eigenvalue)"
            ))
        })
    }

    /// The count at a shift on zeros of the diagonal: the modes with `|μ_k − σ| ≤ tol` take
    /// `δ` in `D̃` and join the low-rank part (`W = [1̂, ĵ, e_k]`, `Γ̃ = diag(Γ, d_k − δ)`), and
    /// `#{λ > σ} = #{k ∉ Z: d_k > 0} + π(S) − 1` with `S = −Γ̃⁻¹ − W^H D̃⁻¹ W` of size
    /// `2 + |Z|` (the term-by-term sums; a rare shift).
    fn count_with_zeros(&self, sigma: f64) -> Result<usize, OptimError> {
        let (n, tol) = (self.n, self.tol());
        let delta = self.rho_max.max(sigma.abs()).max(f64::MIN_POSITIVE);
        let (s, nf) = (self.s, self.n as f64);
        let mut z: Vec<(usize, f64)> = Vec::new();
        let (mut q11, mut q12, mut q22) = (0.0, c64::new(0.0, 0.0), 0.0);
        let mut pos = 0;
        for k in 0..n {
            let (mu, a, ph) = self.mode(k);
            let d = mu - sigma;
            let dd = if d.abs() <= tol {
                z.push((k, d));
                delta
            } else {
                pos += (d > 0.0) as usize;
                d
            };
            let b = -a * mu / (2.0 * s * nf);
            let (one, ramp) = (c64::new(0.0, -a) * ph, -ph * b);
            q11 += one.norm_sqr() / dd;
            q12 += one.conj() * ramp / dd;
            q22 += ramp.norm_sqr() / dd;
        }
        let m = 2 + z.len();
        let mut sm = vec![c64::new(0.0, 0.0); m * m];
        // −Γ⁻¹ = (1/s)[[0, i], [−i, 0]]
        sm[0] = c64::new(-q11, 0.0);
        sm[1] = c64::new(0.0, 1.0 / s) - q12;
        sm[m] = sm[1].conj();
        sm[m + 1] = c64::new(-q22, 0.0);
        for (c, &(k, dk)) in z.iter().enumerate() {
            let (mu, a, ph) = self.mode(k);
            let b = -a * mu / (2.0 * s * nf);
            let (one, ramp) = (c64::new(0.0, -a) * ph, -ph * b);
            let j = 2 + c;
            sm[j] = -one.conj() / delta;
            sm[j * m] = sm[j].conj();
            sm[m + j] = -ramp.conj() / delta;
            sm[j * m + 1] = sm[m + j].conj();
            sm[j * m + j] = c64::new(1.0 / (delta - dk) - 1.0 / delta, 0.0);
        }
        (pos + positive(&sm, m)?).checked_sub(1).ok_or_else(|| {
            OptimError::EigenSolver(format!(
                "inconsistent inertia at σ = {sigma} (capacitance matrix has no positive eigenvalue)"
            ))
        })
    }

    /// `c_k = (λ + μ_k/2)/(λ − μ_k)` for the stored pairs (mode, partner).
    fn weights(&self, lambda: f64, k: usize) -> (f64, f64) {
        let (m1, m2) = self.mu(k);
        (
            (lambda + 0.5 * m1) / (lambda - m1),
            (lambda + 0.5 * m2) / (lambda - m2),
        )
    }

    /// The Rayleigh quotient of the closed-form eigenvector at `λ` (module docs), from
    /// compensated sums.
    pub(super) fn rayleigh_quotient(&self, lambda: f64) -> f64 {
        // Σ a²c², Σ a²μc², Σ a²c, Σ a²μc
        let mut acc = [CompensatedLanes::default(); 4];
        for k in 0..self.rho.len() {
            let (c1, c2) = self.weights(lambda, k);
            let (m1, _) = self.mu(k);
            let a2 = self.a2[k];
            let l = k % LANES;
            acc[0].add(l, a2 * (c1 * c1 + c2 * c2));
            acc[1].add(l, a2 * m1 * (c1 * c1 - c2 * c2));
            acc[2].add(l, a2 * (c1 + c2));
            acc[3].add(l, a2 * m1 * (c1 - c2));
        }
        if self.odd() {
            // μ = 0, a² = 1/N, c = 1
            let a2 = 1.0 / self.n as f64;
            acc[0].add(0, a2);
            acc[2].add(0, a2);
        }
        let [q, qm, l1, lm] = acc.map(|a| a.value());
        (qm - l1 * lm / self.n as f64) / q
    }

    /// The eigenvector of `iV` at the root `λ` of the secular equation, unnormalised:
    /// `e = U x` (module docs) by one inverse FFT and the twist.
    pub(super) fn eigenvector(&self, lambda: f64) -> Result<Vec<c64>, OptimError> {
        let n = self.n;
        let mut x = Vec::with_capacity(n);
        let pairs = self.rho.len();
        // index order: the stored modes 0..pairs, the middle one, the partners N − 1 − k
        // (k = pairs − 1 down to 0)
        for k in 0..pairs {
            let (c1, _) = self.weights(lambda, k);
            x.push(c64::new(self.cos[k], self.sin[k]) * (self.a2[k].sqrt() * c1));
        }
        if self.odd() {
            x.push(c64::new(0.0, 1.0 / (n as f64).sqrt()));
        }
        for k in (0..pairs).rev() {
            let (_, c2) = self.weights(lambda, k);
            x.push(c64::new(-self.cos[k], self.sin[k]) * (self.a2[k].sqrt() * c2));
        }
        if x.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(OptimError::EigenSolver(format!(
                "the identity-cost eigenvector at λ = {lambda} is not finite (λ on a mode eigenvalue)"
            )));
        }
        inverse_fft(&mut x, self.dispatch);
        for (j, v) in x.iter_mut().enumerate() {
            let (sj, cj) = self.angle(2 * j);
            *v *= c64::new(cj, sj);
        }
        Ok(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The crate's closed-form `V` ([`crate::matrices::v_entries`]) with the scale `s`
    /// (`s = L(p − 1)/(2N²)`: `p = 2` for `s > 0`, `p = 0` for `s < 0`), and that scale as
    /// the pencil computes it.
    fn v_with_scale(n: usize, s: f64) -> (impl Fn(usize, usize) -> f64, f64) {
        let nf = n as f64;
        let (p, l) = if s > 0.0 {
            (2.0, 2.0 * nf * nf * s)
        } else {
            (0.0, -2.0 * nf * nf * s)
        };
        let v = crate::matrices::v_entries(n, l, peristalsis_friction::PModel::new(p).unwrap());
        (v.unwrap(), l * (p - 1.0) / (2.0 * nf * nf))
    }

    /// The twisted transforms of `1` and of the centred ramp in closed form against the sums
    /// that define them, the mode eigenvalues against `cot`, and the two exact sums the
    /// reduction to `f` uses.
    #[test]
    fn closed_forms_match_their_definitions() {
        for n in [2usize, 3, 4, 7, 16, 61, 200] {
            let s = 0.37;
            let m = SkewModes::new(n, s, Dispatch::auto());
            let nf = n as f64;
            let mut sum_a2 = 0.0;
            let mut sum_a2mu = 0.0;
            for k in 0..n {
                let (mu, a, ph) = m.mode(k);
                let phi = std::f64::consts::PI * (2 * k + 1) as f64 / nf;
                let (mut one, mut ramp) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0));
                for j in 0..n {
                    let w = c64::new((phi * j as f64).cos(), -(phi * j as f64).sin()) / nf.sqrt();
                    one += w;
                    ramp += w * (j as f64 - (nf - 1.0) / 2.0);
                }
                let b = -a * mu / (2.0 * s * nf);
                let (one_c, ramp_c) = (c64::new(0.0, -a) * ph, -ph * b);
                let scale = nf.powf(2.5);
                assert!((one - one_c).norm() <= 1e-12 * nf, "N={n} k={k}: 1̂");
                assert!((ramp - ramp_c).norm() <= 1e-12 * scale, "N={n} k={k}: ĵ");
                let mu_ref = -s * nf / (phi / 2.0).tan();
                assert!((mu - mu_ref).abs() <= 1e-12 * s * nf * nf, "N={n} k={k}: μ");
                sum_a2 += a * a;
                sum_a2mu += a * a * mu;
            }
            assert!((sum_a2 - nf).abs() <= 1e-12 * nf, "N={n}: Σa² = {sum_a2}");
            assert!(sum_a2mu.abs() <= 1e-12 * s * nf * nf * nf, "N={n}: Σa²μ");
        }
    }

    /// `U Λ U^H + (UŴ) Γ (UŴ)^H` is `iV`, entry by entry, with `Ŵ` and `Γ` as the count uses
    /// them (`UŴ` summed back from the closed forms).
    #[test]
    fn decomposition_rebuilds_iv() {
        for n in [2usize, 5, 12, 33] {
            let (v_entry, s) = v_with_scale(n, -0.8);
            let m = SkewModes::new(n, s, Dispatch::auto());
            let nf = n as f64;
            let u = |j: usize, k: usize| {
                let a = std::f64::consts::PI * ((2 * k + 1) * j) as f64 / nf;
                c64::new(a.cos(), a.sin()) / nf.sqrt()
            };
            let mut uw = vec![[c64::new(0.0, 0.0); 2]; n];
            for (i, w) in uw.iter_mut().enumerate() {
                for k in 0..n {
                    let (mu, a, ph) = m.mode(k);
                    let b = -a * mu / (2.0 * s * nf);
                    w[0] += u(i, k) * (c64::new(0.0, -a) * ph);
                    w[1] += u(i, k) * (-ph * b);
                }
            }
            let gamma = [
                [c64::new(0.0, 0.0), c64::new(0.0, -s)],
                [c64::new(0.0, s), c64::new(0.0, 0.0)],
            ];
            for i in 0..n {
                for j in 0..n {
                    let mut h = c64::new(0.0, 0.0);
                    for k in 0..n {
                        let (mu, _, _) = m.mode(k);
                        h += u(i, k) * mu * u(j, k).conj();
                    }
                    for (p, row) in gamma.iter().enumerate() {
                        for (q, g) in row.iter().enumerate() {
                            h += uw[i][p] * g * uw[j][q].conj();
                        }
                    }
                    let v = v_entry(i, j);
                    assert!(
                        (h - c64::new(0.0, v)).norm() <= 1e-12 * s.abs() * nf,
                        "N={n} ({i},{j}): {h} vs i·{v}"
                    );
                }
            }
        }
    }

    /// Counts at shifts on the mode eigenvalues `μ_k` themselves (the general pass with `Z`),
    /// at `σ = 0` (the middle mode of odd N) and between the eigenvalues, against a dense
    /// eigensolve of `iV`.
    #[test]
    fn counts_on_mode_eigenvalues_match_dense() {
        use faer::{Mat, Side};
        for n in [2usize, 3, 4, 9, 30, 61] {
            for s in [0.37, -0.8] {
                let (v_entry, s) = v_with_scale(n, s);
                let m = SkewModes::new(n, s, Dispatch::auto());
                let h = Mat::<c64>::from_fn(n, n, |i, j| c64::new(0.0, v_entry(i, j)));
                let ev = h.self_adjoint_eigenvalues(Side::Lower).unwrap();
                let scale = ev.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
                let mut shifts: Vec<f64> = (0..n).map(|k| m.mode(k).0).collect();
                let on_modes = shifts.len();
                shifts.push(0.0);
                shifts.extend(ev.windows(2).map(|w| 0.5 * (w[0] + w[1])));
                let mut checked = 0;
                for (i, &sigma) in shifts.iter().enumerate() {
                    if ev.iter().any(|&e| (e - sigma).abs() <= 1e-9 * scale) {
                        continue;
                    }
                    let want = ev.iter().filter(|&&e| e > sigma).count();
                    assert_eq!(m.count_above(sigma).unwrap(), want, "N={n} s={s} σ={sigma}");
                    if i < on_modes {
                        checked += 1;
                    }
                }
                assert!(checked + 1 >= on_modes, "N={n}: {checked} shifts on modes");
            }
        }
    }
}
