//! The eigenvector of the pencil at an eigenvalue `λ` in Fourier coordinates of `u` (eq. 15):
//! the kernel `y` of the capacitance matrix `S(λ)`, then `z = −D̃⁻¹ W y` (module docs of
//! [`super`], "Eigenpairs"), in one pass over the mode pairs with the sums of its Rayleigh
//! quotient (the same bits as the separate
//! [`fourier_rayleigh_quotient`](StructuredPencil::fourier_rayleigh_quotient)), or mode by mode
//! when a diagonal entry other than `k = 0, N/2` vanishes at `λ`; and the public
//! [`eigenvector`](StructuredPencil::eigenvector) in ε-coordinates (`e = J F z`).

use super::compensated::{CompensatedLanes, add_lanes};
use super::count_kernel::{CountShift, LANES};
use super::{StructuredPencil, x_hat_of};
use crate::OptimError;
use faer::{Mat, Side, c64};
use std::mem::MaybeUninit;

impl StructuredPencil {
    /// The eigenvector for the eigenvalue `lambda` (ε-coordinates, `e^H M e = 1`).
    pub fn eigenvector(&self, lambda: f64) -> Result<Vec<c64>, OptimError> {
        if let Some(sk) = &self.skew {
            return Ok(self
                .normalised_with_residual(sk.eigenvector(lambda)?, lambda)?
                .0);
        }
        let z = self.fourier_eigenvector(lambda)?;
        Ok(self.strains_and_residual(z, lambda)?.0)
    }

    /// The eigenvector in Fourier coordinates of `u` (`u = F z`): `z = −D̃⁻¹ W y`, `S(λ) y = 0`
    /// (the u-form, for either cost; the solver's path for the cost `G`).
    pub fn fourier_eigenvector(&self, lambda: f64) -> Result<Vec<c64>, OptimError> {
        Ok(self.fourier_eigenvector_quotient(lambda)?.0)
    }

    /// [`fourier_eigenvector`](Self::fourier_eigenvector) and its
    /// [`fourier_rayleigh_quotient`](Self::fourier_rayleigh_quotient) (the same bits), the
    /// quotient's sums taken in the pass that writes the eigenvector when `Z ⊆ {0, N/2}` (one
    /// pass over the N modes fewer: 5 % of a solve at N = 10⁶).
    pub(super) fn fourier_eigenvector_quotient(
        &self,
        lambda: f64,
    ) -> Result<(Vec<c64>, (f64, f64)), OptimError> {
        let (fast, y, z, delta) = self.capacitance_kernel(lambda)?;
        if fast {
            return Ok(self.pair_eigenvector(lambda, &y, &z, delta));
        }
        let (g0, g1, gk0, a_c) = (self.g_c0, self.g_c1, self.g_k0, self.a_c);
        let mut next_z = 0; // position in the sorted Z
        let mut buf = Vec::with_capacity(self.n);
        self.for_each_mode(lambda, |k, er, ei, dk| {
            let e = c64::new(er, ei);
            let mut wy = x_hat_of(k, e, lambda, a_c, g0, g1, gk0) * y[0] + e * y[1];
            let d = if next_z < z.len() && z[next_z] == k {
                wy += y[2 + next_z];
                next_z += 1;
                delta
            } else {
                dk
            };
            buf.push(-wy * (1.0 / d));
        });
        let parts = self.fourier_quotient_parts(&buf);
        Ok((buf, parts))
    }

    /// The kernel `y` of the capacitance matrix `S(λ)` (its eigenvector of the eigenvalue
    /// nearest 0), with `Z`, `δ` and whether `S` is the count's (`Z ⊆ {0, N/2}`, formed in its
    /// pass over the pairs) rather than that of all modes (a diagonal entry other than
    /// `k = 0, N/2` vanishes at λ).
    fn capacitance_kernel(
        &self,
        lambda: f64,
    ) -> Result<(bool, Vec<c64>, Vec<usize>, f64), OptimError> {
        let fast = self.fast_capacitance(lambda);
        let (s, m, z, delta) = match &fast {
            Some(c) => (
                c.s[..c.m * c.m].to_vec(),
                c.m,
                c.z[..c.zs].to_vec(),
                c.delta,
            ),
            None => self.capacitance(lambda),
        };
        let s = Mat::from_fn(m, m, |i, j| s[i * m + j]);
        let evd = s.self_adjoint_eigen(Side::Lower).map_err(|_| {
            OptimError::EigenSolver("the capacitance eigensolver did not converge".into())
        })?;
        let vals = evd.S();
        let mut best = 0;
        for i in 0..m {
            if vals[i].re.abs() < vals[best].re.abs() {
                best = i;
            }
        }
        let y: Vec<c64> = (0..m).map(|i| evd.U()[(i, best)]).collect();
        Ok((fast.is_some(), y, z, delta))
    }

    /// `z = −D̃⁻¹ W y` for `Z ⊆ {0, N/2}`, one pass over the pairs `(k, N − k)` with the
    /// count's `d_k` and `x̂_k` (the `D̃` and `W` of the `S` whose kernel `y` is), into an
    /// uninitialised buffer, and the [`fourier_rayleigh_quotient`](Self::fourier_rayleigh_quotient)
    /// of `z` from sums taken in the same pass, in the same order (the same bits); compiled
    /// for AVX-512 with that kernel (the same operations).
    fn pair_eigenvector(
        &self,
        lambda: f64,
        y: &[c64],
        z: &[usize],
        delta: f64,
    ) -> (Vec<c64>, (f64, f64)) {
        #[cfg(target_arch = "x86_64")]
        if self.dispatch.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe { self.pair_eigenvector_wide(lambda, y, z, delta) };
        }
        self.pair_eigenvector_plain(lambda, y, z, delta)
    }

    /// [`pair_eigenvector`](Self::pair_eigenvector) compiled for AVX-512.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn pair_eigenvector_wide(
        &self,
        lambda: f64,
        y: &[c64],
        z: &[usize],
        delta: f64,
    ) -> (Vec<c64>, (f64, f64)) {
        self.pair_eigenvector_plain(lambda, y, z, delta)
    }

    #[inline(always)]
    fn pair_eigenvector_plain(
        &self,
        lambda: f64,
        y: &[c64],
        z: &[usize],
        delta: f64,
    ) -> (Vec<c64>, (f64, f64)) {
        let n = self.n;
        let t = self.shift(lambda);
        let mut out: Vec<c64> = Vec::with_capacity(n);
        let buf = &mut out.spare_capacity_mut()[..n];
        let mut acc = [CompensatedLanes::default(); 6];
        // k = 0 (in Z) and the middle mode, first, as the quotient adds them
        let special = |k: usize, d_plain: f64| {
            let e = self.e_hat(k);
            let mut wy = self.x_hat(k, lambda) * y[0] + e * y[1];
            let d = match z.iter().position(|&kz| kz == k) {
                Some(c) => {
                    wy += y[2 + c];
                    delta
                }
                None => d_plain,
            };
            -wy * (1.0 / d)
        };
        let z0 = special(0, delta);
        buf[0].write(z0);
        add_lanes(&mut acc, 0, self.quotient_single(0, z0));
        if n.is_multiple_of(2) {
            let k = n / 2;
            let zk = special(k, self.diag(k, lambda));
            buf[k].write(zk);
            add_lanes(&mut acc, 1, self.quotient_single(k, zk));
        }
        let (y0, y1) = (y[0], y[1]);
        let half = (n - 1) / 2;
        let one = |k: usize, acc: &mut [CompensatedLanes; 6], buf: &mut [MaybeUninit<c64>]| {
            let (lo, hi) = self.pair_eigenvector_entries(&t, (y0, y1), k);
            buf[k].write(lo);
            buf[n - k].write(hi);
            add_lanes(acc, k % LANES, self.quotient_pair(k, lo, hi));
        };
        // k = 1, 2, 3; then blocks of LANES pairs from k = 4, pair 4b + l in lane l, whose
        // sums (`terms[j][l]`, one vector per sum) are each lane's in the order of k; the rest
        for k in 1..=half.min(LANES - 1) {
            one(k, &mut acc, buf);
        }
        let mut k = LANES;
        while k + LANES - 1 <= half {
            // each statement one operation on all lanes, the operations of
            // `pair_eigenvector_entries` and `quotient_pair` (complex products as
            // `(ac − bd, ad + bc)`, no fused multiply-add): the same bits
            type L = [f64; LANES];
            let load = |v: &[f64]| -> L { std::array::from_fn(|l| v[k + l]) };
            let (er, ei, r, dm, dv) = (
                load(&self.er),
                load(&self.ei),
                load(&self.r),
                load(&self.dm),
                load(&self.dv),
            );
            let (mut z1r, mut z1i, mut z2r, mut z2i) =
                ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
            for l in 0..LANES {
                let (d1, d2) = (dm[l] * (r[l] - t.sigma), dm[l] * (-r[l] - t.sigma));
                let xr = -t.sigma * (t.g0r + t.g1r * er[l]);
                let sge = t.sg1 * ei[l];
                let (x1i, x2i, nei) = (t.a_c - sge, t.a_c + sge, -ei[l]);
                // x y₀ + e y₁
                let p1r = (xr * y0.re - x1i * y0.im) + (er[l] * y1.re - ei[l] * y1.im);
                let p1i = (xr * y0.im + x1i * y0.re) + (er[l] * y1.im + ei[l] * y1.re);
                let p2r = (xr * y0.re - x2i * y0.im) + (er[l] * y1.re - nei * y1.im);
                let p2i = (xr * y0.im + x2i * y0.re) + (er[l] * y1.im + nei * y1.re);
                let (i1, i2) = (1.0 / d1, 1.0 / d2);
                (z1r[l], z1i[l], z2r[l], z2i[l]) = (-p1r * i1, -p1i * i1, -p2r * i2, -p2i * i2);
            }
            for l in 0..LANES {
                buf[k + l].write(c64::new(z1r[l], z1i[l]));
                buf[n - k - l].write(c64::new(z2r[l], z2i[l]));
            }
            for l in 0..LANES {
                let w1 = z1r[l] * z1r[l] + z1i[l] * z1i[l];
                let w2 = z2r[l] * z2r[l] + z2i[l] * z2i[l];
                let (sr, si) = (z1r[l] + z2r[l], z1i[l] + z2i[l]);
                acc[0].add(l, dv[l] * (w1 - w2));
                acc[1].add(l, dm[l] * (w1 + w2));
                acc[2].add(l, sr);
                acc[3].add(l, si);
                acc[4].add(l, er[l] * sr + ei[l] * (z1i[l] - z2i[l]));
                acc[5].add(l, er[l] * si + ei[l] * (z2r[l] - z1r[l]));
            }
            k += LANES;
        }
        for k in k.max(LANES)..=half {
            one(k, &mut acc, buf);
        }
        // SAFETY: the capacity is `n`, and slots 0, 1..=⌊(N−1)/2⌋, their partners
        // N − ⌊(N−1)/2⌋..N and, for even N, N/2 were written above: all of 0..N.
        unsafe { out.set_len(n) };
        (out, self.quotient_value(acc, z0))
    }

    /// The Rayleigh quotient in Fourier coordinates, `z^H (D_V + i(âê^H − êâ^H)) z /
    /// z^H (D_M + ĝê^H + êĝ^H) z = (Σ iv̂_k|z_k|² − 2 Im(conj(â^H z) ê^H z)) / (Σ m̂_k|z_k|² +
    /// 2 Re(conj(ĝ^H z) ê^H z))`, with `â^H z = â Σ_{k≥1} z_k` and
    /// `ĝ^H z = ĝ⁰ Σ z_k + ĝ¹ ê^H z + β√N z₀`: sums of like-signed terms, accurate to rounding
    /// at any N (the ε-space quotient with O(N) prefix sums loses ~N² ε: 9e-12 at N = 10⁶).
    /// The sums are compensated: with the identity cost the two parts of the denominator
    /// cancel (223 against −222 at N = 1000), and plain sums left ~1e-12 relative there.
    pub fn fourier_rayleigh_quotient(&self, z: &[c64]) -> f64 {
        let (num, den) = self.fourier_quotient_parts(z);
        num / den
    }

    /// The numerator and denominator of
    /// [`fourier_rayleigh_quotient`](Self::fourier_rayleigh_quotient).
    fn fourier_quotient_parts(&self, z: &[c64]) -> (f64, f64) {
        let n = self.n;
        // Σ iv̂|z|², Σ m̂|z|², Σ_{k≥1} z_k (re, im), ê^H z (re, im)
        let mut acc = [CompensatedLanes::default(); 6];
        add_lanes(&mut acc, 0, self.quotient_single(0, z[0]));
        if n.is_multiple_of(2) {
            add_lanes(&mut acc, 1, self.quotient_single(n / 2, z[n / 2]));
        }
        for k in 1..=(n - 1) / 2 {
            add_lanes(&mut acc, k % LANES, self.quotient_pair(k, z[k], z[n - k]));
        }
        self.quotient_value(acc, z[0])
    }

    /// `z_k` and `z_{N−k}` of the pair `k` (see [`pair_eigenvector`](Self::pair_eigenvector)).
    #[inline(always)]
    fn pair_eigenvector_entries(
        &self,
        t: &CountShift,
        (y0, y1): (c64, c64),
        k: usize,
    ) -> (c64, c64) {
        let (er, ei, r, dm) = (self.er[k], self.ei[k], self.r[k], self.dm[k]);
        let (d1, d2) = (dm * (r - t.sigma), dm * (-r - t.sigma));
        let xr = -t.sigma * (t.g0r + t.g1r * er);
        let sge = t.sg1 * ei;
        let (x1, x2) = (c64::new(xr, t.a_c - sge), c64::new(xr, t.a_c + sge));
        let (e1, e2) = (c64::new(er, ei), c64::new(er, -ei));
        (
            -(x1 * y0 + e1 * y1) * (1.0 / d1),
            -(x2 * y0 + e2 * y1) * (1.0 / d2),
        )
    }

    /// The quotient's terms of one mode: `k = 0` (not in the sum of `z_k`) and the middle mode
    /// of even N.
    #[inline(always)]
    fn quotient_single(&self, k: usize, zk: c64) -> [f64; 6] {
        let (e, (v, m)) = (self.e_hat(k), self.modes(k));
        let w = zk.norm_sqr();
        let s = if k == 0 { 0.0 } else { 1.0 };
        // conj(ê) z = (ê_r z_r + ê_i z_i) + i (ê_r z_i − ê_i z_r)
        [
            v * w,
            m * w,
            s * zk.re,
            s * zk.im,
            e.re * zk.re + e.im * zk.im,
            e.re * zk.im - e.im * zk.re,
        ]
    }

    /// The quotient's terms of the pair `(k, N − k)`: `ê_{N−k} = conj ê_k`, `iv̂_{N−k} = −iv̂_k`,
    /// `m̂_{N−k} = m̂_k`.
    #[inline(always)]
    fn quotient_pair(&self, k: usize, z1: c64, z2: c64) -> [f64; 6] {
        let (er, ei) = (self.er[k], self.ei[k]);
        let (w1, w2) = (z1.norm_sqr(), z2.norm_sqr());
        [
            self.dv[k] * (w1 - w2),
            self.dm[k] * (w1 + w2),
            z1.re + z2.re,
            z1.im + z2.im,
            er * (z1.re + z2.re) + ei * (z1.im - z2.im),
            er * (z1.im + z2.im) + ei * (z2.re - z1.re),
        ]
    }

    /// The quotient's numerator `z^H F^H iV_u F z` and denominator `z^H F^H M_u F z` from its
    /// sums and `z₀`.
    fn quotient_value(&self, acc: [CompensatedLanes; 6], z0: c64) -> (f64, f64) {
        let [nv, nm, sr, si, pr, pi] = acc.map(|a| a.value());
        let (sum, pe) = (c64::new(sr, si), c64::new(pr, pi));
        // â^H z = â Σ_{k≥1} z_k; ĝ^H z = ĝ⁰ Σ_{k≥1} z_k + ĝ¹ ê^H z + (ĝ⁰ + β√N) z₀
        let pa = sum * self.a_c;
        let pg = sum * self.g_c0 + pe * self.g_c1 + z0 * (self.g_c0 + self.g_k0);
        let num = nv - 2.0 * (pa.conj() * pe).im;
        let den = nm + 2.0 * (pg.conj() * pe).re;
        (num, den)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::structured::Cost;
    use peristalsis_friction::PModel;

    /// The eigenvector pass with the quotient's sums in it (blocks of `LANES` pairs, a scalar
    /// head and tail) gives the bits of the entries one pair at a time and of
    /// `fourier_rayleigh_quotient` of the vector it wrote: odd and even N, N around the block
    /// structure, both costs' u-form and a shift between eigenvalues.
    #[test]
    fn fused_eigenvector_and_quotient_are_the_separate_bits() {
        let mut compared = 0;
        for n in [3usize, 4, 5, 7, 8, 9, 10, 11, 12, 13, 61, 64, 1001, 4096] {
            for (w, kernel) in [1.0, 0.0]
                .into_iter()
                .flat_map(|w| Kernel::supported().into_iter().map(move |k| (w, k)))
            {
                let sp = StructuredPencil::with_kernel(
                    n,
                    1.0,
                    PModel::new(100.0).unwrap(),
                    Cost::Dissipation { w },
                    kernel,
                )
                .unwrap();
                let top = sp.largest_eigenvalues(1).unwrap()[0];
                for lambda in [top, 0.6 * top] {
                    let (z, (num, den)) = sp.fourier_eigenvector_quotient(lambda).unwrap();
                    assert_eq!(z.len(), n);
                    assert_eq!(
                        (num / den).to_bits(),
                        sp.fourier_rayleigh_quotient(&z).to_bits(),
                        "N = {n}, w = {w}"
                    );
                    // the kernel y the pass used (the same eigensolve, the same bits)
                    let (fast, y, _, _) = sp.capacitance_kernel(lambda).unwrap();
                    if !fast {
                        // all modes' S (the separate quotient above is then the only check)
                        continue;
                    }
                    compared += 1;
                    let t = sp.shift(lambda);
                    let (y0, y1) = (y[0], y[1]);
                    for k in 1..=(n - 1) / 2 {
                        let (lo, hi) = sp.pair_eigenvector_entries(&t, (y0, y1), k);
                        assert_eq!(
                            (
                                z[k].re.to_bits(),
                                z[k].im.to_bits(),
                                z[n - k].re.to_bits(),
                                z[n - k].im.to_bits()
                            ),
                            (
                                lo.re.to_bits(),
                                lo.im.to_bits(),
                                hi.re.to_bits(),
                                hi.im.to_bits()
                            ),
                            "N = {n}, w = {w}, pair {k}"
                        );
                    }
                }
            }
        }
        // 14 lengths × 2 costs × 2 shifts per kernel; only the smallest N put λ₁ on a diagonal
        // zero
        assert!(
            compared >= 48 * Kernel::supported().len(),
            "{compared} shifts on the count's path"
        );
    }
}
