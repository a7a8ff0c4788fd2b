//! The gait's arrays in one pass (amplitudes, moduli, phases, phase steps and the IPD
//! regression's sums), with a branchless `atan2` that gives the same bits on every kernel path.

use super::ipd::{REGRESSION_LANES, RegressionLanes};
use crate::kernel::Dispatch;
use faer::c64;
use std::f64::consts::{PI, TAU};

/// [`wrap_angle`] for a difference of two angles in `(−π, π]`, i.e. `x ∈ (−2π, 2π)`: one
/// comparison instead of a floating-point remainder.
#[inline(always)]
pub(super) fn wrap_difference(x: f64) -> f64 {
    if x > PI {
        x - TAU
    } else if x <= -PI {
        x + TAU
    } else {
        x
    }
}

/// `(−1)^k/(2k + 1)`, `k = 0..20`: the Taylor series `atan t = t Σ (−1)^k t^{2k}/(2k + 1)`,
/// whose 20 terms leave a relative error below 0.8 ulp for `|t| ≤ tan(π/8)` (the first term
/// left out is `t^41/41 < 2⁻⁵³ t` there; measured against `long double` with 2·10⁵ points).
const ATAN_TAYLOR: [f64; 20] = {
    let mut c = [0.0; 20];
    let mut k = 0;
    while k < 20 {
        let v = 1.0 / (2 * k + 1) as f64;
        c[k] = if k % 2 == 0 { v } else { -v };
        k += 1;
    }
    c
};

/// `π − fl(π)`: with `fl(π)` the two-term `π` (and its halves and quarters, exactly).
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// `atan2(y, x)` without branches, for vectorised loops: the octant by `|x|`, `|y|`, a swap
/// and one division (`t = min/max`, or `(t − 1)/(t + 1)` past `tan(π/8)`, so `|t| ≤ tan(π/8)`),
/// the Taylor series of [`ATAN_TAYLOR`], then `π/4 +`, `π/2 −`, `π −` with two-term constants,
/// and the sign of `y`. Within 2 ulps of the correctly rounded value (unit test against
/// `f64::atan2`); the same IEEE operations on every target (no fused multiply-add), so the
/// same bits. `atan2(±0, −0)` gives `±0` where `f64::atan2` gives `±π`.
#[inline(always)]
pub(super) fn atan2_branchless(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    let big = num > TAN_PI_8 * den;
    let (p, q) = if big {
        (num - den, num + den)
    } else {
        (num, den)
    };
    let t = if q > 0.0 { p / q } else { 0.0 };
    // atan t = t + t z Q(z), Q = Σ_{k≥1} (−1)^k z^{k−1}/(2k + 1): the correction is below
    // z/3 < 6 % of t, so its rounding adds < 0.06 ulp
    let z = t * t;
    let mut s = ATAN_TAYLOR[19];
    for k in (1..19).rev() {
        s = s * z + ATAN_TAYLOR[k];
    }
    let mut r = t + (t * z) * s;
    r = if big {
        FRAC_PI_4 + (r + 0.25 * PI_LO)
    } else {
        r
    };
    r = if swap {
        (FRAC_PI_2 - r) + 0.5 * PI_LO
    } else {
        r
    };
    r = if x < 0.0 { (PI - r) + PI_LO } else { r };
    r.copysign(y)
}

/// What [`amplitudes_moduli_phases`] computes in its pass.
pub(crate) struct GaitArrays {
    pub(crate) amplitudes: Vec<c64>,
    pub(crate) moduli: Vec<f64>,
    pub(crate) phases: Vec<f64>,
    pub(crate) steps: Vec<f64>,
    /// [`regression_sums`] of the moduli and steps (the same bits).
    pub(crate) sums: (f64, f64, f64),
}

/// The amplitudes `a_n = conj(e_n)·α`, their moduli `|a_n|`, their phases relative to
/// segment 1, `arg(a_n conj(a_1))` ([`atan2_branchless`]), and the phase steps
/// `wrap(ϑ_{n+1} − ϑ_n)` ([`wrap_difference`]) with the sums of the IPD regression
/// ([`RegressionLanes`], in its order), in one pass over the segments instead of five (at
/// N = 10⁶ the passes are bound by memory; ~10 % of a solve), block by block into the vectors'
/// spare capacity (the steps and sums read each block back while it is in cache);
/// compiled for AVX-512 or AVX2 as `d` selects ([`crate::kernel`]), with the same operations,
/// hence the same bits, on every path (unit test).
pub(crate) fn amplitudes_moduli_phases(e: &[c64], alpha: f64, d: Dispatch) -> GaitArrays {
    /// Segments per block (a multiple of the regression's lanes): the block's moduli and
    /// phases stay in L1 for its steps and sums.
    const BLOCK: usize = 512;
    const W: usize = REGRESSION_LANES;
    const _: () = assert!(BLOCK.is_multiple_of(W));
    #[inline(always)]
    fn run(e: &[c64], alpha: f64) -> GaitArrays {
        let n = e.len();
        let mut lanes = RegressionLanes::new(n);
        let Some(&e0) = e.first() else {
            return GaitArrays {
                amplitudes: Vec::new(),
                moduli: Vec::new(),
                phases: Vec::new(),
                steps: Vec::new(),
                sums: lanes.totals(),
            };
        };
        let r = (e0.conj() * alpha).conj();
        let (mut amp, mut modulus, mut phase, mut steps): (Vec<c64>, Vec<f64>, Vec<f64>, Vec<f64>) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n - 1),
        );
        let mut st = [0.0f64; BLOCK];
        let mut start = 0;
        // plain loops (an iterator chain's closures are not inlined into the target-feature
        // functions); each block written into the vectors' spare capacity, then read back
        while start < n {
            let len = BLOCK.min(n - start);
            let z = &e[start..start + len];
            let (a, m, p) = (
                &mut amp.spare_capacity_mut()[..len],
                &mut modulus.spare_capacity_mut()[..len],
                &mut phase.spare_capacity_mut()[..len],
            );
            for i in 0..len {
                let x = z[i].conj() * alpha;
                a[i].write(x);
                m[i].write((x.re * x.re + x.im * x.im).sqrt());
                let v = x * r;
                p[i].write(atan2_branchless(v.im, v.re));
            }
            // SAFETY: the three vectors had length `start` and capacity `n ≥ start + len`, and
            // the loop above wrote their slots start..start + len.
            unsafe {
                amp.set_len(start + len);
                modulus.set_len(start + len);
                phase.set_len(start + len);
            }
            let (ph, md) = (&phase[start..], &modulus[start..]);
            // the steps into the block's segments: from the previous block's last phase, then
            // within the block (st[0] = 0 for segment 0, which has none)
            st[0] = if start > 0 {
                wrap_difference(ph[0] - phase[start - 1])
            } else {
                0.0
            };
            for i in 1..len {
                st[i] = wrap_difference(ph[i] - ph[i - 1]);
            }
            steps.extend_from_slice(&st[if start > 0 { 0 } else { 1 }..len]);
            // the regression's sums, chunk by chunk (start is a multiple of the lanes)
            let chunks = len / W;
            for c in 0..chunks {
                lanes.add_chunk(start + W * c, &md[W * c..], &st[W * c..]);
            }
            for i in W * chunks..len {
                lanes.add(i % W, (start + i) as f64, md[i], st[i]);
            }
            start += len;
        }
        debug_assert_eq!(steps.len(), n - 1);
        GaitArrays {
            amplitudes: amp,
            moduli: modulus,
            phases: phase,
            steps,
            sums: lanes.totals(),
        }
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn wide(e: &[c64], alpha: f64) -> GaitArrays {
            run(e, alpha)
        }
        #[target_feature(enable = "avx2")]
        fn avx2(e: &[c64], alpha: f64) -> GaitArrays {
            run(e, alpha)
        }
        if d.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe { wide(e, alpha) };
        }
        if d.avx2() {
            // SAFETY: the AVX2 kernel is chosen only where the CPU has AVX2 (`kernel`).
            return unsafe { avx2(e, alpha) };
        }
    }
    run(e, alpha)
}
