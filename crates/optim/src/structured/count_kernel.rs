//! The count kernel: one branch-free pass over the mode pairs `(k, N − k)` that gives the sums
//! entering the capacitance matrix `S(σ)` at a shift (module docs of [`super`], "The count
//! kernel" and "The loop"). It owns the constants of a shift ([`CountShift`]), the σ-free
//! factors every count streams ([`PairFactors`]: `ρ_k`, `w_k`, and `c_k` or its affine form),
//! the kernel's sums ([`KernelSums`]) and the pair sums of `S` assembled from them
//! ([`PairSums`]), and the loop in the three forms the pencil's kernel selects
//! ([`crate::kernel`]): AVX-512 (Newton reciprocal, fused multiply-adds), AVX2 intrinsics and
//! the portable lanes ([`Lanes`]), the last two the same bits.

use crate::kernel::Dispatch;

/// The constants of the count at one shift (see
/// [`StructuredPencil::count_above`](super::StructuredPencil::count_above)).
pub(super) struct CountShift {
    pub(super) sigma: f64,
    /// `σ²`.
    pub(super) s2: f64,
    /// `|σ|` and the tolerance of a zero of the diagonal: what the kernel depends on.
    pub(super) sabs: f64,
    pub(super) tol: f64,
    /// `δ`, the diagonal's scale
    /// ([`StructuredPencil::delta_tol`](super::StructuredPencil::delta_tol)).
    pub(super) delta: f64,
    /// `cv √N`: `i v̂_k = cv √N Im ê_k`.
    pub(super) cvsq: f64,
    pub(super) a_c: f64,
    pub(super) g0r: f64,
    pub(super) g1r: f64,
    /// `σ ĝ¹`.
    pub(super) sg1: f64,
}

/// The σ-free factors of the count kernel for the stored pairs `k = 1..=⌊(N−1)/2⌋` (module
/// docs, "The count kernel"): `ρ_k = |i v̂_k/m̂_k|`, `w_k = 1/m̂_k`, and `c_k = Re ê_k/m̂_k`,
/// stored only where it is not the affine function `A w_k + B` of `w_k`.
#[derive(Debug, Clone)]
pub(super) struct PairFactors {
    pub(super) rho: Vec<f64>,
    pub(super) w: Vec<f64>,
    /// `c_k`, empty when `affine` gives it.
    c: Vec<f64>,
    /// `(A, B)` with `c_k = A w_k + B`, when that is well conditioned.
    affine: Option<(f64, f64)>,
}

/// How much larger than the natural size `w_k/√N` of `c_k` its parts `|A| w_k`, `|B|` may be
/// for the affine form to be used (their rounding then adds at most this many ulps of
/// `w_k/√N` to a term, within the kernel's rounding bound; module docs, "The count kernel").
const AFFINE_GROWTH: f64 = 8.0;

impl PairFactors {
    /// From `Re ê_k`, `m̂_k` of the stored modes and `ρ_k`, `w_k` of the pairs
    /// `k = 1..=rho.len()`, with `isq = 1/√N` and the coefficients of `m̂ = c₀ + c₁ sin²(θ/2)`:
    /// then `√N Re ê = 1 − 2 sin²(θ/2)` is affine in `m̂`, `c_k = A/m̂_k + B` with
    /// `A = (1 + 2c₀/c₁)/√N`, `B = −2/(c₁√N)`, unless `c₁` (nearly) vanishes.
    pub(super) fn new(
        er: &[f64],
        dm: &[f64],
        (rho, w): (Vec<f64>, Vec<f64>),
        isq: f64,
        (c0, c1): (f64, f64),
    ) -> PairFactors {
        let ks = 1..=rho.len();
        let affine = Some(((1.0 + 2.0 * c0 / c1) * isq, -2.0 / c1 * isq)).filter(|&(a, b)| {
            a.is_finite()
                && b.is_finite()
                && w.iter()
                    .all(|&wk| a.abs() * wk + b.abs() <= AFFINE_GROWTH * wk * isq)
        });
        PairFactors {
            rho,
            c: if affine.is_some() {
                Vec::new()
            } else {
                ks.map(|k| er[k] / dm[k]).collect()
            },
            w,
            affine,
        }
    }
}

/// The kernel's sums over the mode pairs, `x_k = (ρ_k − |σ|)(ρ_k + |σ|)`, `y_k = 1/x_k`:
/// `Σ w y`, `Σ ρ² y`, `Σ c y`, the number of negative `x_k` and the smallest
/// `|ρ_k − |σ|| − tol w_k` (`≤ 0` where a diagonal entry `m̂_k|ρ_k − |σ||` is within `tol` of
/// zero).
#[derive(Clone, Copy, Debug)]
pub(super) struct KernelSums {
    pub(super) w: f64,
    pub(super) q: f64,
    pub(super) c: f64,
    neg: u64,
    pub(super) min_gap: f64,
}

impl KernelSums {
    /// The sums over no pair.
    pub(super) const EMPTY: KernelSums = KernelSums {
        w: 0.0,
        q: 0.0,
        c: 0.0,
        neg: 0,
        min_gap: f64::INFINITY,
    };

    /// Adds the sums of more pairs (`a < b ? a : b` for the minimum, as in the lanes).
    #[inline(always)]
    pub(super) fn add(&mut self, t: KernelSums) {
        self.w += t.w;
        self.q += t.q;
        self.c += t.c;
        self.neg += t.neg;
        self.min_gap = if t.min_gap < self.min_gap {
            t.min_gap
        } else {
            self.min_gap
        };
    }
}

/// The sums over the pairs that enter `S(σ)` (`q11 = Σ|x̂_k|²/d_k`, `q12 = Σ conj(x̂_k) ê_k/d_k`,
/// `Σ 1/d_k`) and the number of positive `d_k`.
#[derive(Clone, Copy)]
pub(super) struct PairSums {
    pub(super) q11: f64,
    pub(super) q12r: f64,
    pub(super) q12i: f64,
    pub(super) inv: f64,
    pub(super) pos: u64,
}

/// Independent accumulators of the portable count loop: four pairs per step, each lane its
/// own sums (no dependency between lanes, so the compiler keeps them in SIMD registers).
pub(super) const LANES: usize = 4;
const _: () = assert!(
    LANES == 4,
    "the AVX2 kernel holds four lanes in one 256-bit register"
);

impl CountShift {
    /// The terms of the pair `k`, `N − k` (module docs, "The count kernel"):
    /// `x = (ρ − |σ|)(ρ + |σ|) = h₁h₂/m̂_k²`, `y = 1/x`; the smaller of `|h₁|`, `|h₂|` is
    /// `m̂|ρ − |σ||`.
    #[inline(always)]
    fn pair(&self, rho: f64, w: f64, c: f64) -> KernelSums {
        let a = rho - self.sabs;
        let x = a * (rho + self.sabs);
        let y = 1.0 / x;
        KernelSums {
            w: w * y,
            q: (rho * rho) * y,
            c: c * y,
            neg: (x < 0.0) as u64,
            min_gap: a.abs() - self.tol * w,
        }
    }

    /// The pair sums of `S(σ)` from the kernel's three sums over the `pairs` pairs of `N`
    /// modes, by the identities of the module docs ("The count kernel"): `t = y/m̂²`, so
    /// `Σ t m̂ = Σ w y`, `Σ t (Im ê)² = Σ r² y/(cv²N)`, `Σ t Re ê m̂ = Σ c y`. The signs: `h₂ − h₁
    /// = 2σm̂`, so for `σ ≥ 0` a pair with `x > 0` has one positive `d` and one with `x < 0`
    /// none; for `σ < 0`, one and two.
    pub(super) fn assemble(
        &self,
        k: KernelSums,
        n: usize,
        f: &PairFactors,
        pairs: usize,
    ) -> PairSums {
        let (sigma, c, a, g0, g1) = (self.sigma, self.cvsq, self.a_c, self.g0r, self.g1r);
        let nf = n as f64;
        let s2 = self.s2;
        // Σ c y, or A Σ w y + B Σ y in the affine form
        let cy = match f.affine {
            Some((fa, fb)) => fa * k.w + fb * k.c,
            None => k.c,
        };
        let (tdm, te2, trdm) = (k.w, k.q / (c * c), cy);
        let k1 = s2 * (g0 * g0 + g1 * g1 / nf) + a * a;
        let pos = if sigma < 0.0 {
            pairs as u64 + k.neg
        } else {
            pairs as u64 - k.neg
        };
        PairSums {
            q11: 2.0 * sigma * (k1 * tdm + 2.0 * s2 * g0 * g1 * trdm - 2.0 * a * g1 * c * te2),
            q12r: 2.0 * (a * c * te2 - s2 * (g0 * trdm + g1 / nf * tdm)),
            q12i: -2.0 * sigma * (c * g0 * te2 + a * trdm),
            inv: 2.0 * sigma * tdm,
            pos,
        }
    }

    /// The kernel's sums over all pairs, by the kernel `d` selects ([`crate::kernel`]): AVX-512
    /// ([`sums_avx512`](Self::sums_avx512): a reciprocal by Newton steps, fused multiply-adds,
    /// so within a few ulps of the others), AVX2 ([`sums_avx`](Self::sums_avx): the operations
    /// of [`sums_lanes`](Self::sums_lanes) on the same lanes in the same order, so the same
    /// bits: no FMA contraction in Rust, IEEE division, compare-and-select minimum, integer
    /// counts) or [`sums_lanes`](Self::sums_lanes) built for the baseline target (SSE2 on
    /// x86-64). The choice depends only on the kernel, so one machine gives the same bits at
    /// any thread count.
    pub(super) fn sums(&self, f: &PairFactors, d: Dispatch) -> KernelSums {
        self.sums_range(f, 0..f.rho.len(), d)
    }

    /// [`sums`](Self::sums) over the pairs `range` only.
    pub(super) fn sums_range(
        &self,
        f: &PairFactors,
        range: std::ops::Range<usize>,
        d: Dispatch,
    ) -> KernelSums {
        let (rho, w) = (&f.rho[range.clone()], &f.w[range.clone()]);
        if f.affine.is_some() {
            self.sums_of::<false>(rho, w, &[], d)
        } else {
            self.sums_of::<true>(rho, w, &f.c[range], d)
        }
    }

    /// [`sums`](Self::sums) at two shifts: one pass with AVX-512 (the same operations per
    /// shift as [`sums_avx512`](Self::sums_avx512), so the same bits), else two passes.
    pub(super) fn sums_two(
        a: &CountShift,
        b: &CountShift,
        f: &PairFactors,
        d: Dispatch,
    ) -> (KernelSums, KernelSums) {
        #[cfg(target_arch = "x86_64")]
        if d.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe {
                if f.affine.is_some() {
                    Self::sums_two_avx512::<false>(a, b, &f.rho, &f.w, &f.c)
                } else {
                    Self::sums_two_avx512::<true>(a, b, &f.rho, &f.w, &f.c)
                }
            };
        }
        (a.sums(f, d), b.sums(f, d))
    }

    /// The kernel's sums over the pairs of these slices, with `c_k` streamed (`THIRD`) or `Σ y`
    /// in its place (the affine form: 16 bytes a pair instead of 24, what bounds the pass at
    /// N = 10⁶): AVX-512, AVX2 or the portable build, as `d` selects.
    fn sums_of<const THIRD: bool>(
        &self,
        rho: &[f64],
        w: &[f64],
        c: &[f64],
        d: Dispatch,
    ) -> KernelSums {
        #[cfg(target_arch = "x86_64")]
        {
            if d.avx512() {
                // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F.
                return unsafe { self.sums_avx512::<THIRD>(rho, w, c) };
            }
            if d.avx2() {
                // SAFETY: the AVX2 kernel is chosen only where the CPU has AVX2 (`kernel`).
                return unsafe { self.sums_avx::<THIRD>(rho, w, c) };
            }
        }
        self.sums_lanes::<THIRD>(rho, w, c)
    }

    /// The kernel with AVX-512, eight pairs per step: `y = 1/x` from the 14-bit estimate
    /// `vrcp14pd` and two Newton steps `y ← y + y(1 − xy)` (relative error 2⁻¹⁴ → 2⁻²⁸ → ~2⁻⁵⁶,
    /// then rounding: within 2 ulps of the division), the sums by fused multiply-adds. A
    /// division is ~16 cycles per eight lanes here; this is 5 operations. The pairs after the
    /// last full step are added by the portable pair (IEEE division) into a ninth sum.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn sums_avx512<const THIRD: bool>(&self, rho: &[f64], w: &[f64], c: &[f64]) -> KernelSums {
        let [k] = Self::sums_multi_avx512::<THIRD, 1>([self], rho, w, c);
        k
    }

    /// [`sums_avx512`](Self::sums_avx512) at two shifts in one pass.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn sums_two_avx512<const THIRD: bool>(
        a: &CountShift,
        b: &CountShift,
        rho: &[f64],
        w: &[f64],
        c: &[f64],
    ) -> (KernelSums, KernelSums) {
        let [ka, kb] = Self::sums_multi_avx512::<THIRD, 2>([a, b], rho, w, c);
        (ka, kb)
    }

    /// The AVX-512 kernel at `S` shifts, the factors loaded once per step for all of them; each
    /// shift's operations are those of one shift alone, in the same order.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn sums_multi_avx512<const THIRD: bool, const S: usize>(
        shifts: [&CountShift; S],
        rho: &[f64],
        w: &[f64],
        c: &[f64],
    ) -> [KernelSums; S] {
        use std::arch::x86_64::*;
        const W: usize = 8;
        let len = rho.len();
        assert!(w.len() == len && (!THIRD || c.len() == len));
        let main = len - len % W;
        let sg: [__m512d; S] = std::array::from_fn(|i| _mm512_set1_pd(shifts[i].sabs));
        let tol: [__m512d; S] = std::array::from_fn(|i| _mm512_set1_pd(shifts[i].tol));
        let (one, zero) = (_mm512_set1_pd(1.0), _mm512_setzero_pd());
        let (mut aw, mut aq, mut ac) = ([zero; S], [zero; S], [zero; S]);
        let mut neg = [_mm512_setzero_si512(); S];
        let unit = _mm512_set1_epi64(1);
        let mut mn = [_mm512_set1_pd(f64::INFINITY); S];
        for j in (0..main).step_by(W) {
            // SAFETY: j + W ≤ main ≤ len, the length of all three slices.
            let (rv, wv, cv) = unsafe {
                (
                    _mm512_loadu_pd(rho.as_ptr().add(j)),
                    _mm512_loadu_pd(w.as_ptr().add(j)),
                    if THIRD {
                        _mm512_loadu_pd(c.as_ptr().add(j))
                    } else {
                        one
                    },
                )
            };
            let rr = _mm512_mul_pd(rv, rv);
            for i in 0..S {
                let a = _mm512_sub_pd(rv, sg[i]);
                let x = _mm512_mul_pd(a, _mm512_add_pd(rv, sg[i]));
                let y0 = _mm512_rcp14_pd(x);
                let y1 = _mm512_fmadd_pd(y0, _mm512_fnmadd_pd(x, y0, one), y0);
                let y = _mm512_fmadd_pd(y1, _mm512_fnmadd_pd(x, y1, one), y1);
                aw[i] = _mm512_fmadd_pd(wv, y, aw[i]);
                aq[i] = _mm512_fmadd_pd(rr, y, aq[i]);
                ac[i] = if THIRD {
                    _mm512_fmadd_pd(cv, y, ac[i])
                } else {
                    _mm512_add_pd(y, ac[i])
                };
                let below = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(x, zero);
                neg[i] = _mm512_mask_add_epi64(neg[i], below, neg[i], unit);
                // not fused: the same bits as the portable kernel's, so the same decision
                let gap = _mm512_sub_pd(_mm512_abs_pd(a), _mm512_mul_pd(tol[i], wv));
                mn[i] = _mm512_min_pd(gap, mn[i]);
            }
        }
        std::array::from_fn(|i| {
            let mut lanes = [[0.0f64; W]; 4];
            let mut counts = [0u64; W];
            // SAFETY: each store writes W values into an array of W.
            unsafe {
                _mm512_storeu_pd(lanes[0].as_mut_ptr(), aw[i]);
                _mm512_storeu_pd(lanes[1].as_mut_ptr(), aq[i]);
                _mm512_storeu_pd(lanes[2].as_mut_ptr(), ac[i]);
                _mm512_storeu_pd(lanes[3].as_mut_ptr(), mn[i]);
                _mm512_storeu_si512(counts.as_mut_ptr().cast(), neg[i]);
            }
            let total =
                |x: [f64; W]| ((x[0] + x[1]) + (x[2] + x[3])) + ((x[4] + x[5]) + (x[6] + x[7]));
            let mut s = KernelSums {
                w: total(lanes[0]),
                q: total(lanes[1]),
                c: total(lanes[2]),
                neg: counts.iter().sum(),
                min_gap: lanes[3]
                    .iter()
                    .fold(f64::INFINITY, |a, &b| if b < a { b } else { a }),
            };
            let mut rest = KernelSums::EMPTY;
            for j in main..len {
                rest.add(shifts[i].pair(rho[j], w[j], if THIRD { c[j] } else { 1.0 }));
            }
            s.add(rest);
            s
        })
    }

    /// [`sums_lanes`](Self::sums_lanes) written with AVX2 intrinsics: lane `l` of each vector is
    /// lane `l` of the baseline, every operation the same IEEE operation in the same order
    /// (subtract, divide, multiply, add, compare, the sign bit cleared, `a < b ? a : b`), so the
    /// bits are the baseline's. (Left to the auto-vectoriser, LLVM keeps the division scalar.)
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx,avx2")]
    fn sums_avx<const THIRD: bool>(&self, rho: &[f64], w: &[f64], c: &[f64]) -> KernelSums {
        use std::arch::x86_64::*;
        let len = rho.len();
        assert!(w.len() == len && (!THIRD || c.len() == len));
        let main = len - len % LANES;
        let (sg, tol) = (_mm256_set1_pd(self.sabs), _mm256_set1_pd(self.tol));
        let (one, zero) = (_mm256_set1_pd(1.0), _mm256_setzero_pd());
        let magnitude = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
        let (mut aw, mut aq, mut ac) = (zero, zero, zero);
        let mut neg = _mm256_setzero_si256();
        let mut mn = _mm256_set1_pd(f64::INFINITY);
        for j in (0..main).step_by(LANES) {
            // SAFETY: j + LANES ≤ main ≤ len, the length of all three slices.
            let (rv, wv, cv) = unsafe {
                (
                    _mm256_loadu_pd(rho.as_ptr().add(j)),
                    _mm256_loadu_pd(w.as_ptr().add(j)),
                    if THIRD {
                        _mm256_loadu_pd(c.as_ptr().add(j))
                    } else {
                        one
                    },
                )
            };
            let a = _mm256_sub_pd(rv, sg);
            let x = _mm256_mul_pd(a, _mm256_add_pd(rv, sg));
            let y = _mm256_div_pd(one, x);
            aw = _mm256_add_pd(aw, _mm256_mul_pd(wv, y));
            aq = _mm256_add_pd(aq, _mm256_mul_pd(_mm256_mul_pd(rv, rv), y));
            // (c·y with c = 1 is y: the same bits as the portable pair's)
            ac = _mm256_add_pd(ac, _mm256_mul_pd(cv, y));
            // a true comparison is the integer −1
            let below = _mm256_castpd_si256(_mm256_cmp_pd::<_CMP_LT_OQ>(x, zero));
            neg = _mm256_sub_epi64(neg, below);
            let gap = _mm256_sub_pd(_mm256_and_pd(a, magnitude), _mm256_mul_pd(tol, wv));
            mn = _mm256_min_pd(gap, mn);
        }
        let mut lanes = Lanes::default();
        // SAFETY: each store writes LANES values into an array of LANES.
        unsafe {
            _mm256_storeu_pd(lanes.w.as_mut_ptr(), aw);
            _mm256_storeu_pd(lanes.q.as_mut_ptr(), aq);
            _mm256_storeu_pd(lanes.c.as_mut_ptr(), ac);
            _mm256_storeu_si256(lanes.neg.as_mut_ptr().cast(), neg);
            _mm256_storeu_pd(lanes.min_gap.as_mut_ptr(), mn);
        }
        self.finish::<THIRD>(lanes, rho, w, c, main)
    }

    /// The kernel's sums over all pairs, `LANES` independent accumulators (fixed order: the
    /// result does not depend on the instructions chosen).
    fn sums_lanes<const THIRD: bool>(&self, rho: &[f64], w: &[f64], c: &[f64]) -> KernelSums {
        let len = rho.len();
        assert!(w.len() == len && (!THIRD || c.len() == len));
        let main = len - len % LANES;
        let mut lanes = Lanes::default();
        for j in (0..main).step_by(LANES) {
            for l in 0..LANES {
                let cj = if THIRD { c[j + l] } else { 1.0 };
                lanes.add(l, self.pair(rho[j + l], w[j + l], cj));
            }
        }
        self.finish::<THIRD>(lanes, rho, w, c, main)
    }

    /// The pairs after the last full step (`main..`) into lanes `0..`, then the lanes summed in
    /// a fixed order.
    fn finish<const THIRD: bool>(
        &self,
        mut lanes: Lanes,
        rho: &[f64],
        w: &[f64],
        c: &[f64],
        main: usize,
    ) -> KernelSums {
        for j in main..rho.len() {
            let cj = if THIRD { c[j] } else { 1.0 };
            lanes.add(j - main, self.pair(rho[j], w[j], cj));
        }
        let total = |x: [f64; LANES]| (x[0] + x[1]) + (x[2] + x[3]);
        KernelSums {
            w: total(lanes.w),
            q: total(lanes.q),
            c: total(lanes.c),
            neg: lanes.neg.iter().sum(),
            min_gap: lanes
                .min_gap
                .iter()
                .fold(f64::INFINITY, |a, &b| if b < a { b } else { a }),
        }
    }
}

/// The accumulators of the portable count kernel, one per lane.
struct Lanes {
    w: [f64; LANES],
    q: [f64; LANES],
    c: [f64; LANES],
    neg: [u64; LANES],
    min_gap: [f64; LANES],
}

impl Default for Lanes {
    fn default() -> Lanes {
        Lanes {
            w: [0.0; LANES],
            q: [0.0; LANES],
            c: [0.0; LANES],
            neg: [0; LANES],
            min_gap: [f64::INFINITY; LANES],
        }
    }
}

impl Lanes {
    #[inline(always)]
    fn add(&mut self, l: usize, t: KernelSums) {
        self.w[l] += t.w;
        self.q[l] += t.q;
        self.c[l] += t.c;
        self.neg[l] += t.neg;
        self.min_gap[l] = if t.min_gap < self.min_gap[l] {
            t.min_gap
        } else {
            self.min_gap[l]
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use crate::structured::compensated::Compensated;
    use crate::structured::{Cost, StructuredPencil, x_hat_of};
    use peristalsis_friction::PModel;

    /// The pair kernel's sums (three dot products and the identities of "The count kernel")
    /// against the scalar formulas summed term by term with compensation, at shifts around the
    /// top eigenvalue, far from it, negative, and next to a mode eigenvalue. Both evaluations
    /// are within rounding of the exact sums in the sense of the first-order bound
    /// `B = Σ_k n_k (1 + D_k/|d_k|)/|d_k|` (`n_k = X_k²`, `X_k E` or `1` for `q11`, `q12`, `Σ1/d`;
    /// `X_k = |a| + |σ|(|ĝ⁰| + |ĝ¹||Re ê_k| + |ĝ¹||Im ê_k|)` the size of the parts of `x̂_k`,
    /// `E = |ê_k|`, `D_k = |v_k| + |σ m̂_k|` that of `d_k`): what perturbing every input and
    /// intermediate by a relative ε moves the sum by. They must agree within 64ε·B. Away from
    /// the mode eigenvalues `B ≈ Σ|term|`, so an identity wrong by anything but rounding fails.
    /// (Near a mode eigenvalue, where `x̂_k` nearly vanishes, `B ≫ Σ|term|` for both formulas:
    /// `x̂_k` is a difference of O(X_k) parts either way.)
    #[test]
    fn pair_kernel_sums_match_the_termwise_sums() {
        let cases = [
            (100.0, 1.0, Cost::Dissipation { w: 1.0 }),
            (0.3, 0.7, Cost::Dissipation { w: 0.0 }),
            (5.0, 1.3, Cost::Dissipation { w: 10.0 }),
            (100.0, 1.0, Cost::Identity),
            (0.0, 2.0, Cost::Dissipation { w: 0.1 }),
            // m̂ constant (c₁ = 4w/L² − 2L/3 = 0) and nearly so: c_k streamed, not affine
            (100.0, 1.0, Cost::Dissipation { w: 1.0 / 6.0 }),
            (3.0, 1.0, Cost::Dissipation { w: 0.17 }),
        ];
        let mut worst = 0.0f64;
        let mut forms = [0usize; 2];
        for n in [3usize, 4, 7, 16, 61, 300, 2001, 100_000] {
            for (p, l, cost) in cases {
                let sp = StructuredPencil::new(n, l, PModel::new(p).unwrap(), cost).unwrap();
                forms[sp.pairs.affine.is_some() as usize] += 1;
                let top = sp.largest_eigenvalues(1).unwrap()[0];
                let (v1, m1) = sp.modes(1);
                let near_mode = v1 / m1 * (1.0 + 1e-6);
                for sigma in [
                    0.0,
                    top,
                    top * (1.0 + 1e-9),
                    0.37 * top,
                    -0.8 * top,
                    3.0 * top,
                    near_mode,
                ] {
                    let half = (n - 1) / 2;
                    let shift = sp.shift(sigma);
                    // every kernel the CPU runs
                    let fasts: Vec<(Kernel, PairSums)> = Kernel::supported()
                        .into_iter()
                        .map(|k| {
                            let d = Dispatch::forced(k, "test").unwrap();
                            let sums = shift.sums(&sp.pairs, d);
                            (k, shift.assemble(sums, n, &sp.pairs, half))
                        })
                        .collect();
                    let mut want = [Compensated::default(); 4];
                    let mut size = [0.0f64; 4];
                    let (mut pos, mut min_abs) = (0u64, f64::INFINITY);
                    for k in (1..=half).chain(n - half..n) {
                        let e = sp.e_hat(k);
                        let (v, m) = sp.modes(k);
                        let d = sp.diag(k, sigma);
                        let x = x_hat_of(k, e, sigma, sp.a_c, sp.g_c0, sp.g_c1, sp.g_k0);
                        let c = x.conj() * e / d;
                        let parts = sp.a_c.abs()
                            + sigma.abs()
                                * (sp.g_c0.abs() + sp.g_c1.abs() * (e.re.abs() + e.im.abs()));
                        let f = (1.0 + (v.abs() + (sigma * m).abs()) / d.abs()) / d.abs();
                        let scale = [parts * parts, parts * e.norm(), parts * e.norm(), 1.0];
                        let terms = [x.norm_sqr() / d, c.re, c.im, 1.0 / d];
                        for j in 0..4 {
                            want[j].add(terms[j]);
                            size[j] += scale[j] * f;
                        }
                        pos += (d > 0.0) as u64;
                        min_abs = min_abs.min(d.abs());
                    }
                    if min_abs <= sp.delta_tol(sigma).1 {
                        // a zero of the diagonal: the count takes the general pass
                        assert!(
                            sp.fast_capacitance(sigma).is_none(),
                            "N = {n}, σ = {sigma:e}"
                        );
                        continue;
                    }
                    for (kernel, fast) in &fasts {
                        let got = [fast.q11, fast.q12r, fast.q12i, fast.inv];
                        for j in 0..4 {
                            let err = (got[j] - want[j].value()).abs();
                            // plus the error bound of recursive summation in four lanes
                            let c = 64.0 + (half / LANES) as f64;
                            let bound = c * f64::EPSILON * size[j];
                            worst = worst.max(err / (f64::EPSILON * size[j]) / c);
                            assert!(
                                err <= bound,
                                "N = {n}, p = {p}, {cost:?}, σ = {sigma:e}, sum {j}, kernel \
                                 {kernel}: {:e} against {:e} (B = {:e})",
                                got[j],
                                want[j].value(),
                                size[j]
                            );
                        }
                        assert_eq!(fast.pos, pos, "N = {n}, σ = {sigma:e}, kernel {kernel}");
                    }
                }
            }
        }
        eprintln!("pair kernel: worst error / bound = {worst:.3e}");
        // both forms of c_k were exercised
        assert!(forms[0] >= 8 && forms[1] >= 8, "{forms:?}");
    }

    /// The count's sums are the same bits whether the lane loop runs as AVX2 intrinsics or as
    /// the baseline (SSE2) build; the AVX-512 kernel (Newton reciprocal, fused multiply-adds)
    /// is within a few ulps of the terms' magnitudes, with the same counts and minimum: on
    /// pseudo-random factors of every length up to a few steps past a multiple of eight.
    #[test]
    fn simd_sums_match_the_baseline() {
        let mut uniform = crate::uniform(0x2545_f491_4f6c_dd1d);
        let mut next = move || uniform() - 0.5;
        let mut worst = 0.0f64;
        for len in (0..40).chain([1000, 4099]) {
            let rho: Vec<f64> = (0..len).map(|_| 2.0 * next().abs()).collect();
            let w: Vec<f64> = (0..len).map(|_| 1.0 + next()).collect();
            let c: Vec<f64> = (0..len).map(|_| next()).collect();
            let sigma = 0.3 + next();
            let shift = CountShift {
                sigma,
                s2: sigma * sigma,
                sabs: sigma.abs(),
                tol: 1e-3 * next().abs(),
                delta: 1.0,
                cvsq: -2.0 + next(),
                a_c: next(),
                g0r: next(),
                g1r: next(),
                sg1: next(),
            };
            let factors = PairFactors {
                rho: rho.clone(),
                w: w.clone(),
                c: c.clone(),
                affine: None,
            };
            let bits = |t: KernelSums| [t.w, t.q, t.c, t.min_gap].map(f64::to_bits);
            let base = shift.sums_lanes::<true>(&rho, &w, &c);
            // the affine form's kernel: Σ y for Σ c y
            let ones = vec![1.0; len];
            let base_y = shift.sums_lanes::<true>(&rho, &w, &ones);
            let plain_y = shift.sums_lanes::<false>(&rho, &w, &[]);
            assert_eq!(bits(base_y), bits(plain_y), "len {len}");
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU supports AVX2 (checked above).
                    let avx = unsafe { shift.sums_avx::<true>(&rho, &w, &c) };
                    // SAFETY: as above.
                    let avx_y = unsafe { shift.sums_avx::<false>(&rho, &w, &[]) };
                    assert_eq!(bits(base_y), bits(avx_y), "len {len}");
                    assert_eq!(bits(base), bits(avx), "len {len}");
                    assert_eq!(base.neg, avx.neg, "len {len}");
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU supports AVX-512F (checked above).
                    let wide = unsafe { shift.sums_avx512::<true>(&rho, &w, &c) };
                    // SAFETY: as above.
                    let wide_y = unsafe { shift.sums_avx512::<false>(&rho, &w, &[]) };
                    let size_y: f64 = (0..len)
                        .map(|j| (1.0 / ((rho[j] - shift.sabs) * (rho[j] + shift.sabs))).abs())
                        .sum();
                    let bound_y = (4.0 + (len / 4 + len / 8 + 4) as f64) * f64::EPSILON * size_y;
                    assert!(
                        (wide_y.c - base_y.c).abs() <= bound_y,
                        "len {len}: Σy {:e} against {:e}",
                        wide_y.c,
                        base_y.c
                    );
                    assert_eq!(base.neg, wide.neg, "len {len}");
                    assert_eq!(base.min_gap.to_bits(), wide.min_gap.to_bits(), "len {len}");
                    let size = |f: &dyn Fn(usize) -> f64| {
                        (0..len)
                            .map(|j| (f(j) / ((rho[j] - shift.sabs) * (rho[j] + shift.sabs))).abs())
                            .sum::<f64>()
                    };
                    let sizes = [size(&|j| w[j]), size(&|j| rho[j] * rho[j]), size(&|j| c[j])];
                    for (s, (a, b)) in
                        sizes
                            .iter()
                            .zip([(base.w, wide.w), (base.q, wide.q), (base.c, wide.c)])
                    {
                        // two roundings of the reciprocal, and both summations' error bounds
                        let bound = (4.0 + (len / 4 + len / 8 + 4) as f64) * f64::EPSILON * s;
                        worst = worst.max((a - b).abs() / bound);
                        assert!((a - b).abs() <= bound, "len {len}: {a:e} against {b:e}");
                    }
                }
            }
            let used = shift.sums(&factors, Dispatch::auto());
            assert_eq!(base.neg, used.neg, "len {len}");
            // the dispatcher runs the kernel it was given: the portable and AVX2 kernels are
            // the baseline's bits, the AVX-512 kernel those of its direct call
            for k in Kernel::supported() {
                let got = shift.sums(&factors, Dispatch::forced(k, "test").unwrap());
                let want = match k {
                    Kernel::Portable | Kernel::Avx2 => base,
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: `supported` lists AVX-512 only where the CPU has AVX-512F.
                    Kernel::Avx512 => unsafe { shift.sums_avx512::<true>(&rho, &w, &c) },
                    #[cfg(not(target_arch = "x86_64"))]
                    Kernel::Avx512 => unreachable!("not supported off x86-64"),
                };
                assert_eq!(
                    (bits(got), got.neg),
                    (bits(want), want.neg),
                    "len {len}, {k}"
                );
            }
        }
        eprintln!("AVX-512 kernel: worst difference / bound = {worst:.3e}");
    }
}
