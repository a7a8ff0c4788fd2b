//! The count `#{λ > σ}` of the pencil `(iV, M)` (eqs. 21–22, in the u-form of eq. 15) in O(N):
//! the capacitance matrix `S(σ)` of the low-rank part, from the count kernel's sums over the
//! mode pairs where `Z ⊆ {0, N/2}` ([`FastCapacitance`]) or term by term for the few modes on a
//! zero of the diagonal, and `#{λ > σ} = #{k ∉ Z : d_k(σ) > 0} + π(S(σ)) − 1` (Haynsworth;
//! module docs of [`super`], "Counting eigenvalues"). Also `S(σ)` of all modes in index order,
//! which the eigenvector takes where the count's pass does not apply.

use super::count_kernel::{CountShift, KernelSums};
use super::inertia::positive;
use super::{StructuredPencil, x_hat_of};
use crate::OptimError;
use faer::c64;

/// The capacitance matrix of the count's pass (`Z ⊆ {0, N/2}`, row-major in `s`, size `m`) and
/// the number of positive `d_k` outside `Z`.
pub(super) struct FastCapacitance {
    pub(super) s: [c64; 16],
    pub(super) m: usize,
    pub(super) z: [usize; 2],
    pub(super) zs: usize,
    pos: usize,
    pub(super) delta: f64,
}

impl StructuredPencil {
    /// The capacitance matrix `S(σ)` (row-major into `s`, size `2 + |Z|`) from the sums over
    /// the modes outside `Z` (`q22 = Σ|ê_k|²/D̃_k`) and the sorted singular set `Z` (`0 ∈ Z`).
    fn capacitance_matrix(
        &self,
        sigma: f64,
        delta: f64,
        (q11, q12, q22): (f64, c64, f64),
        z: &[usize],
        s: &mut [c64],
    ) {
        let m = 2 + z.len();
        s[..m * m].fill(c64::new(0.0, 0.0));
        s[0] = c64::new(-q11, 0.0);
        s[1] = c64::new(-1.0, 0.0) - q12;
        s[m] = s[1].conj();
        s[m + 1] = c64::new(-q22, 0.0);
        for (c, &k) in z.iter().enumerate() {
            // (W^H D̃⁻¹ W)_{1,z} = conj(x̂_k)/δ, (·)_{2,z} = conj(ê_k)/δ, (·)_{z,z} = 1/δ
            let j = 2 + c;
            s[j] = -self.x_hat(k, sigma).conj() / delta;
            s[j * m] = s[j].conj();
            s[m + j] = -self.e_hat(k).conj() / delta;
            s[j * m + 1] = s[m + j].conj();
            let dk = self.diag(k, sigma);
            // 1/(δ − d) − 1/δ without its cancellation for small d
            s[j * m + j] = c64::new(dk / (delta * (delta - dk)), 0.0);
        }
    }

    /// The capacitance matrix `S(σ)` of all `N` modes in index order (row-major), its size,
    /// `Z` and `δ`: what the eigenvector needs.
    pub(super) fn capacitance(&self, sigma: f64) -> (Vec<c64>, usize, Vec<usize>, f64) {
        let (delta, tol) = self.delta_tol(sigma);
        let mut z = vec![0];
        let (mut q11, mut q12, mut q22) = (0.0, c64::new(0.0, 0.0), 0.0);
        let (g0, g1, gk0, a_c) = (self.g_c0, self.g_c1, self.g_k0, self.a_c);
        self.for_each_mode(sigma, |k, er, ei, x| {
            let d = if k == 0 {
                delta
            } else {
                if x.abs() <= tol {
                    z.push(k);
                    delta
                } else {
                    x
                }
            };
            let e = c64::new(er, ei);
            let x = x_hat_of(k, e, sigma, a_c, g0, g1, gk0);
            let inv = 1.0 / d;
            q11 += x.norm_sqr() * inv;
            q12 += x.conj() * e * inv;
            q22 += e.norm_sqr() * inv;
        });
        let m = 2 + z.len();
        let mut s = vec![c64::new(0.0, 0.0); m * m];
        self.capacitance_matrix(sigma, delta, (q11, q12, q22), &z, &mut s);
        (s, m, z, delta)
    }

    /// The number of eigenvalues of the pencil greater than `σ`, in O(N): one pass over the
    /// modes `k ≤ N/2`, each with its partner `N − k` (`ê_{N−k} = conj ê_k`,
    /// `i v̂_{N−k} = −i v̂_k`, `m̂_{N−k} = m̂_k`, `â_k = â` and `ĝ_k = ĝ⁰ + ĝ¹ ê_k` for `k ≠ 0`),
    /// branch-free with independent accumulators (module docs, "The count kernel"); a shift
    /// with a diagonal entry in `Z` other than `k = 0` and the middle mode `N/2` is counted by
    /// the general pass (`count_with_zeros`).
    pub fn count_above(&self, sigma: f64) -> Result<usize, OptimError> {
        if let Some(sk) = &self.skew {
            return sk.count_above(sigma);
        }
        match self.fast_capacitance(sigma) {
            Some(c) => self.combine(sigma, c.pos, positive(&c.s, c.m)?),
            None => self.count_with_zeros(sigma),
        }
    }

    /// The count's pass: `S(σ)` with `Z ⊆ {0, N/2}` and the number of positive `d_k` outside
    /// `Z`; `None` when another diagonal entry vanishes (or `σ` is not finite).
    pub(super) fn fast_capacitance(&self, sigma: f64) -> Option<FastCapacitance> {
        let shift = self.fast_shift(sigma)?;
        let k = shift.sums(&self.pairs, self.dispatch);
        self.fast_capacitance_from(&shift, k)
    }

    /// The kernel's constants at `σ`, or `None` where the count takes the general pass (`σ` not
    /// finite, or an extreme scale).
    fn fast_shift(&self, sigma: f64) -> Option<CountShift> {
        if !sigma.is_finite() {
            return None;
        }
        let shift = self.shift(sigma);
        // the kernel's products d₁d₂ lie in (tol², δ²] = (1e-26 δ², δ²]: normal numbers (no
        // underflow, no overflow) when δ is within 1e±100; other scales take the general pass
        (shift.delta > 1e-100 && shift.delta < 1e100).then_some(shift)
    }

    /// The counts at two shifts (what a bisection of two separated eigenvalues needs at each
    /// step): the same numbers as two calls of [`count_above`](Self::count_above), with one
    /// pass over the modes for both where the AVX-512 kernel runs (the pass is bound by its
    /// loads at large N).
    pub fn count_above_two(&self, a: f64, b: f64) -> Result<(usize, usize), OptimError> {
        if let Some(sk) = &self.skew {
            return Ok((sk.count_above(a)?, sk.count_above(b)?));
        }
        let (Some(sa), Some(sb)) = (self.fast_shift(a), self.fast_shift(b)) else {
            return Ok((self.count_above(a)?, self.count_above(b)?));
        };
        let (ka, kb) = CountShift::sums_two(&sa, &sb, &self.pairs, self.dispatch);
        let count = |sigma: f64, shift: &CountShift, k: KernelSums| match self
            .fast_capacitance_from(shift, k)
        {
            Some(c) => self.combine(sigma, c.pos, positive(&c.s, c.m)?),
            None => self.count_with_zeros(sigma),
        };
        Ok((count(a, &sa, ka)?, count(b, &sb, kb)?))
    }

    /// The rest of the count's pass from the kernel's sums at `σ`.
    fn fast_capacitance_from(&self, shift: &CountShift, k: KernelSums) -> Option<FastCapacitance> {
        let n = self.n;
        let (sigma, delta, tol) = (shift.sigma, shift.delta, shift.tol);
        let f = &self.pairs;
        // a diagonal entry within `tol` of zero (or sums that are not finite)
        if !(k.min_gap > 0.0 && k.w.is_finite() && k.q.is_finite() && k.c.is_finite()) {
            return None;
        }
        let t = shift.assemble(k, n, f, f.rho.len());
        // k = 0 is in Z: D̃ = δ
        let x0 = self.x_hat(0, sigma);
        let inv0 = 1.0 / delta;
        let c0 = x0.conj() * self.e_hat(0) * inv0;
        let (mut q11, mut q12r, mut q12i, mut inv_sum) = (x0.norm_sqr() * inv0, c0.re, c0.im, inv0);
        q11 += t.q11;
        q12r += t.q12r;
        q12i += t.q12i;
        inv_sum += t.inv;
        let mut pos = t.pos as usize;
        let mut z = [0, 0];
        let mut zs = 1;
        if n.is_multiple_of(2) {
            // the middle mode k = N/2 of even N (a zero of the diagonal at σ = 0)
            let k = n / 2;
            let d = self.diag(k, sigma);
            let dd = if d.abs() <= tol {
                z[1] = k;
                zs = 2;
                delta
            } else {
                pos += (d > 0.0) as usize;
                d
            };
            let (er, ei) = (self.er[k], self.ei[k]);
            let inv = 1.0 / dd;
            let xr = -sigma * (self.g_c0 + self.g_c1 * er);
            let xi = self.a_c - sigma * self.g_c1 * ei;
            q11 += (xr * xr + xi * xi) * inv;
            q12r += (xr * er + xi * ei) * inv;
            q12i += (xr * ei - xi * er) * inv;
            inv_sum += inv;
        }
        let mut s = [c64::new(0.0, 0.0); 16];
        let q = (q11, c64::new(q12r, q12i), inv_sum / n as f64);
        self.capacitance_matrix(sigma, delta, q, &z[..zs], &mut s);
        Some(FastCapacitance {
            s,
            m: 2 + zs,
            z,
            zs,
            pos,
            delta,
        })
    }

    /// The constants of the count kernel at the shift `σ`.
    pub(super) fn shift(&self, sigma: f64) -> CountShift {
        let (delta, tol) = self.delta_tol(sigma);
        CountShift {
            sigma,
            s2: sigma * sigma,
            sabs: sigma.abs(),
            tol,
            delta,
            cvsq: self.cv * (self.n as f64).sqrt(),
            a_c: self.a_c,
            g0r: self.g_c0,
            g1r: self.g_c1,
            sg1: sigma * self.g_c1,
        }
    }

    /// `#{λ > σ} = pos + π(S) − 1`.
    fn combine(&self, sigma: f64, pos: usize, p: usize) -> Result<usize, OptimError> {
        (pos + p).checked_sub(1).ok_or_else(|| {
            OptimError::EigenSolver(format!(
                "inconsistent inertia at σ = {sigma} (capacitance matrix has no positive eigenvalue)"
            ))
        })
    }

    /// The count of [`count_above`](Self::count_above) for any shift, including shifts on
    /// zeros of the diagonal (the modes `k ≠ 0` with `|d_k| ≤ 1e-13·scale` join `Z`): the
    /// kernel over the ranges of pairs between the few flagged ones, and those pairs (or, at
    /// an extreme scale or with more than 16 flagged, all pairs) one term at a time. About one
    /// shift per solve lands here (within 1e-13 of a mode eigenvalue next to λ₁).
    fn count_with_zeros(&self, sigma: f64) -> Result<usize, OptimError> {
        let n = self.n;
        let (delta, tol) = self.delta_tol(sigma);
        let (a_c, g0r, g1r) = (self.a_c, self.g_c0, self.g_c1);
        // the pairs by the kernel, but for the few whose smaller diagonal entry is within `tol`
        // of zero (the kernel's own test, the same bits), which are taken one mode at a time
        // below; all pairs that way if there are many or the shift is of an extreme scale
        let bulk = self.fast_shift(sigma).and_then(|shift| {
            let f = &self.pairs;
            let len = f.rho.len();
            let flagged: Vec<usize> = (0..len)
                .filter(|&i| !((f.rho[i] - shift.sabs).abs() - shift.tol * f.w[i] > 0.0))
                .collect();
            if flagged.len() > 16 {
                return None;
            }
            let mut total = KernelSums::EMPTY;
            let mut start = 0;
            for &end in flagged.iter().chain(std::iter::once(&len)) {
                if end > start {
                    total.add(shift.sums_range(f, start..end, self.dispatch));
                }
                start = end + 1;
            }
            (total.w.is_finite() && total.q.is_finite() && total.c.is_finite()).then(|| {
                let sums = shift.assemble(total, n, f, len - flagged.len());
                (sums, flagged)
            })
        });
        // k = 0 is in Z: D̃ = δ
        let x0 = self.x_hat(0, sigma);
        let inv0 = 1.0 / delta;
        let c0 = x0.conj() * self.e_hat(0) * inv0;
        let (mut q11, mut q12r, mut q12i, mut inv_sum) = (x0.norm_sqr() * inv0, c0.re, c0.im, inv0);
        let mut pos = 0usize;
        if let Some((t, _)) = &bulk {
            q11 += t.q11;
            q12r += t.q12r;
            q12i += t.q12i;
            inv_sum += t.inv;
            pos += t.pos as usize;
        }
        let mut z: Vec<usize> = vec![0];
        let mut term = |k: usize, er: f64, ei: f64, d: f64| {
            let dd = if d.abs() <= tol {
                z.push(k);
                delta
            } else {
                if d > 0.0 {
                    pos += 1;
                }
                d
            };
            let inv = 1.0 / dd;
            // x = i â − σ ĝ
            let xr = -sigma * (g0r + g1r * er);
            let xi = a_c - sigma * g1r * ei;
            q11 += (xr * xr + xi * xi) * inv;
            // conj(x) ê
            q12r += (xr * er + xi * ei) * inv;
            q12i += (xr * ei - xi * er) * inv;
            inv_sum += inv;
        };
        let half = (n - 1) / 2;
        let one_by_one: Vec<usize> = match &bulk {
            Some((_, flagged)) => flagged.iter().map(|i| i + 1).collect(),
            None => (1..=half).collect(),
        };
        for k in one_by_one {
            let (er, ei) = (self.er[k], self.ei[k]);
            term(k, er, ei, self.diag(k, sigma));
            term(n - k, er, -ei, self.diag(n - k, sigma));
        }
        if n.is_multiple_of(2) {
            let k = n / 2;
            term(k, self.er[k], self.ei[k], self.diag(k, sigma));
        }
        let q22 = inv_sum / n as f64;
        z.sort_unstable();
        let q12 = c64::new(q12r, q12i);
        let m = 2 + z.len();
        let mut s = vec![c64::new(0.0, 0.0); m * m];
        self.capacitance_matrix(sigma, delta, (q11, q12, q22), &z, &mut s);
        self.combine(sigma, pos, positive(&s, m)?)
    }
}
