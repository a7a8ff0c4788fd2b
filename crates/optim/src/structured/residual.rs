//! The residual `‖iVe − λMe‖ / (‖V‖_F ‖e‖)` of the pencil `(iV, M)` (eqs. 21–22) in O(N),
//! without a matrix: `V` (eq. 11, skew and Toeplitz with linear entries) and `G` (eq. 31,
//! semiseparable `f(min) h(max)` off the diagonal) applied by prefix sums
//! ([`sweep`](StructuredPencil::sweep), [`apply_v`](StructuredPencil::apply_v),
//! [`apply_cost`](StructuredPencil::apply_cost)), and the one pass of the solver that sums
//! `e^H M e`, `‖iVe − λMe‖²` and `‖e‖²` in `RANGES` ranges at once
//! ([`residual_sums`](StructuredPencil::residual_sums); module docs of [`super`],
//! "Eigenpairs").

use super::{Cost, StructuredPencil};
use faer::c64;

/// The consecutive ranges of the vectorised residual sweep
/// ([`StructuredPencil::residual_sums`]).
const RANGES: usize = 8;

impl StructuredPencil {
    /// `‖iVe − λMe‖/(‖V‖_F ‖e‖)` from the sums `r2 = ‖iVe − λMe‖²`, `en2 = ‖e‖²`.
    pub(super) fn relative_residual(&self, r2: f64, en2: f64) -> f64 {
        r2.sqrt() / (self.v_frobenius() * en2.sqrt()).max(f64::MIN_POSITIVE)
    }

    /// `e^H M e = Σ Re(conj(x_i)(Mx)_i)`, `‖iVx − λMx‖² = Σ |i(Vx)_i − λ(Mx)_i|²` and
    /// `‖x‖²`: the products of [`sweep`](Self::sweep), its prefix sums run in `RANGES`
    /// consecutive ranges at once (each range's start from the range totals of a first pass),
    /// so that the loop over the ranges is a vector loop (the prefix sums are a chain of
    /// dependent additions, one element at a time in `sweep`). Real and imaginary parts
    /// apart; fixed order, so the same bits on every target.
    pub(super) fn residual_sums(&self, x: &[c64], lambda: f64) -> (f64, f64, f64) {
        #[cfg(target_arch = "x86_64")]
        if self.dispatch.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe { self.residual_sums_wide(x, lambda) };
        }
        self.residual_sums_plain(x, lambda)
    }

    /// [`residual_sums`](Self::residual_sums) compiled for AVX-512 (the same operations).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn residual_sums_wide(&self, x: &[c64], lambda: f64) -> (f64, f64, f64) {
        self.residual_sums_plain(x, lambda)
    }

    #[inline(always)]
    fn residual_sums_plain(&self, x: &[c64], lambda: f64) -> (f64, f64, f64) {
        match self.cost {
            Cost::Identity => self.residual_sums_of::<true>(x, lambda),
            Cost::Dissipation { .. } => self.residual_sums_of::<false>(x, lambda),
        }
    }

    #[inline(always)]
    fn residual_sums_of<const IDENTITY: bool>(&self, x: &[c64], lambda: f64) -> (f64, f64, f64) {
        const R: usize = RANGES;
        type L = [f64; R];
        let n = x.len();
        let nf = n as f64;
        let chunk = n / R;
        let s = self.v_scale;
        let w = match self.cost {
            Cost::Identity => 0.0,
            Cost::Dissipation { w } => w,
        };
        let l3 = self.length.powi(3);
        let (c, cd) = (l3 / (4.0 * nf), l3 / (12.0 * nf));
        // lane r of every [f64; R] is the range r·chunk..(r + 1)·chunk; each statement below is
        // one operation on all lanes (a vector operation)
        let load = |i: usize| -> (L, L, L) {
            let xr: L = std::array::from_fn(|r| x[r * chunk + i].re);
            let xi: L = std::array::from_fn(|r| x[r * chunk + i].im);
            let fj: L = std::array::from_fn(|r| (r * chunk + i) as f64);
            (xr, xi, fj)
        };
        // the ranges' Σ x_j, Σ j x_j
        let (mut s0r, mut s0i, mut s1r, mut s1i) = ([0.0; R], [0.0; R], [0.0; R], [0.0; R]);
        for i in 0..chunk {
            let (xr, xi, fj) = load(i);
            for r in 0..R {
                s0r[r] += xr[r];
                s0i[r] += xi[r];
                s1r[r] += xr[r] * fj[r];
                s1i[r] += xi[r] * fj[r];
            }
        }
        // the prefix sums at each range's start, the totals
        let zero = c64::new(0.0, 0.0);
        let (mut t0, mut t1) = (zero, zero);
        let (mut p0r, mut p0i, mut p1r, mut p1i) = ([0.0; R], [0.0; R], [0.0; R], [0.0; R]);
        for r in 0..R {
            (p0r[r], p0i[r], p1r[r], p1i[r]) = (t0.re, t0.im, t1.re, t1.im);
            t0 += c64::new(s0r[r], s0i[r]);
            t1 += c64::new(s1r[r], s1i[r]);
        }
        let (rest0, rest1) = (t0, t1);
        for (j, xj) in x.iter().enumerate().skip(R * chunk) {
            t0 += xj;
            t1 += xj * j as f64;
        }
        let (mut norm, mut r2, mut en2) = ([0.0; R], [0.0; R], [0.0; R]);
        // one element of the sweep: (Vx)_j, (Mx)_j from x_j and the prefix sums before j
        let body = |fj: f64, (xr, xi): (f64, f64), (q0r, q0i, q1r, q1i): (f64, f64, f64, f64)| {
            let vr = (t0.re * (nf + fj) - t1.re - xr * nf - q0r * (2.0 * nf)) * s;
            let vi = (t0.im * (nf + fj) - t1.im - xi * nf - q0i * (2.0 * nf)) * s;
            let (mr, mi) = if IDENTITY {
                (xr, xi)
            } else {
                let f = 2.0 * fj + 1.0;
                let gii = cd * (4.0 * nf * (3.0 * fj + 1.0) - 3.0 * f * f) + w;
                let (pfr, pfi) = (q1r * 2.0 + q0r, q1i * 2.0 + q0i);
                let shr = (t0.re - q0r - xr) * (2.0 * nf - 1.0) - (t1.re - q1r - xr * fj) * 2.0;
                let shi = (t0.im - q0i - xi) * (2.0 * nf - 1.0) - (t1.im - q1i - xi * fj) * 2.0;
                (
                    (pfr * (2.0 * nf - f) + shr * f) * c + xr * gii,
                    (pfi * (2.0 * nf - f) + shi * f) * c + xi * gii,
                )
            };
            // i v − λ m
            let (rr, ri) = (-vi - lambda * mr, vr - lambda * mi);
            (xr * mr + xi * mi, rr * rr + ri * ri, xr * xr + xi * xi)
        };
        for i in 0..chunk {
            let (xr, xi, fj) = load(i);
            for r in 0..R {
                let (a, b, e) = body(fj[r], (xr[r], xi[r]), (p0r[r], p0i[r], p1r[r], p1i[r]));
                norm[r] += a;
                r2[r] += b;
                en2[r] += e;
                p0r[r] += xr[r];
                p0i[r] += xi[r];
                p1r[r] += xr[r] * fj[r];
                p1i[r] += xi[r] * fj[r];
            }
        }
        let (mut q0, mut q1) = (rest0, rest1);
        let (mut tn, mut tr, mut te) = (0.0, 0.0, 0.0);
        for j in R * chunk..n {
            let (a, b, e) = body(j as f64, (x[j].re, x[j].im), (q0.re, q0.im, q1.re, q1.im));
            tn += a;
            tr += b;
            te += e;
            q0 += x[j];
            q1 += x[j] * j as f64;
        }
        let total = |v: [f64; R], t: f64| v.iter().fold(0.0, |a, b| a + b) + t;
        (total(norm, tn), total(r2, tr), total(en2, te))
    }

    /// The totals `Σ x_j` and `Σ j x_j` (summed in index order) that
    /// [`sweep`](Self::sweep) starts from.
    fn totals(x: &[c64]) -> (c64, c64) {
        let zero = c64::new(0.0, 0.0);
        x.iter()
            .enumerate()
            .fold((zero, zero), |(t0, t1), (j, xj)| {
                (t0 + xj, t1 + xj * j as f64)
            })
    }

    /// `out(i, (Vx)_i, (Mx)_i)` for `i = 0..N` in order, in O(N), from the totals
    /// `T₀ = Σ x_j`, `T₁ = Σ j x_j` and the prefix sums `P₀ = Σ_{j<i} x_j`, `P₁ = Σ_{j<i} j x_j`
    /// (0-based). `V_ij = s(N + i − j)` for `i < j` and `V` skew, so
    /// `(Vx)_i = s[(N + i)(T₀ − P₀ − x_i) − (T₁ − P₁ − i x_i) − (N − i)P₀ − P₁]
    ///        = s[(N + i)T₀ − T₁ − N x_i − 2N P₀]`.
    /// `G` is `c f(min) h(max)` off the diagonal (`f(a) = 2a + 1`, `h(b) = 2N − 2b − 1`,
    /// `c = L³/(4N)`) plus its diagonal `g_ii = (L³/(12N))(4N(3i + 1) − 3(2i + 1)²) + w`, so with
    /// `Σ_{j<i} f(j)x_j = 2P₁ + P₀` and `Σ_{j>i} h(j)x_j = (2N − 1)(T₀ − P₀ − x_i) − 2(T₁ − P₁ − i x_i)`
    /// both products need only `P₀` and `P₁`.
    fn sweep(&self, x: &[c64], (t0, t1): (c64, c64), mut out: impl FnMut(usize, c64, c64)) {
        let n = self.n;
        let nf = n as f64;
        let s = self.v_scale;
        let (w, identity) = match self.cost {
            Cost::Identity => (0.0, true),
            Cost::Dissipation { w } => (w, false),
        };
        let l3 = self.length.powi(3);
        let (c, cd) = (l3 / (4.0 * nf), l3 / (12.0 * nf));
        let zero = c64::new(0.0, 0.0);
        let (mut p0, mut p1) = (zero, zero);
        for (i, &xi) in x.iter().enumerate().take(n) {
            let fi = i as f64;
            let v = (t0 * (nf + fi) - t1 - xi * nf - p0 * (2.0 * nf)) * s;
            let m = if identity {
                xi
            } else {
                let pf = p1 * 2.0 + p0;
                let sh = (t0 - p0 - xi) * (2.0 * nf - 1.0) - (t1 - p1 - xi * fi) * 2.0;
                let f = 2.0 * fi + 1.0;
                let gii = cd * (4.0 * nf * (3.0 * fi + 1.0) - 3.0 * f * f) + w;
                (pf * (2.0 * nf - f) + sh * f) * c + xi * gii
            };
            out(i, v, m);
            p0 += xi;
            p1 += xi * fi;
        }
    }

    /// `V x` in O(N) (prefix sums, see `sweep`).
    pub fn apply_v(&self, x: &[c64]) -> Vec<c64> {
        let mut out = Vec::with_capacity(self.n);
        self.sweep(x, Self::totals(x), |_, v, _| out.push(v));
        out
    }

    /// `M x` in O(N): `G` is `c f(min) h(max)` off the diagonal, `f(i) = 2i + 1`,
    /// `h(j) = 2N − 2j − 1` (0-based), `c = L³/(4N)`, plus its own diagonal.
    pub fn apply_cost(&self, x: &[c64]) -> Vec<c64> {
        let mut out = Vec::with_capacity(self.n);
        self.sweep(x, Self::totals(x), |_, _, m| out.push(m));
        out
    }

    /// `‖V‖_F = s √2 · N(N − 1)/2` (closed form: `N − d` pairs at distance `d`, each `s(N − d)`).
    pub fn v_frobenius(&self) -> f64 {
        let nf = self.n as f64;
        self.v_scale.abs() * std::f64::consts::SQRT_2 * nf * (nf - 1.0) / 2.0
    }

    /// `‖iVe − λMe‖ / (‖V‖_F ‖e‖)` in O(N), without storing `Ve` or `Me`.
    pub fn residual(&self, lambda: f64, e: &[c64]) -> f64 {
        let mut r2 = 0.0;
        self.sweep(e, Self::totals(e), |_, v, m| {
            r2 += (c64::new(0.0, 1.0) * v - m * lambda).norm_sqr()
        });
        let r = r2.sqrt();
        let en: f64 = e.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        r / (self.v_frobenius() * en).max(f64::MIN_POSITIVE)
    }
}
