//! The Fourier side of the structured pencil: the half angles `sin(πk/N)`, `cos(πk/N)` that
//! its closed-form modes and `ê_k = e^{2πik/N}/√N` are built from ([`half_angles`]: Taylor
//! polynomials, so the loop vectorises and gives the same bits with every kernel), the inverse
//! DFT `u = F z` by this thread's cached plan of the pencil's planner ([`inverse_fft`]), and the
//! strains `e = J u` (eq. 15) of a Fourier eigenvector `z` ([`scaled_strains`]).

use crate::kernel::{Dispatch, FftKind, Planner};
use faer::c64;
use rustfft::Fft;
use std::cell::RefCell;
use std::sync::Arc;

thread_local! {
    /// The last inverse FFT plan of this thread: planning a transform of length 10⁶ (its
    /// twiddle factors) costs about as much as running it, and repeated solves of one size
    /// (benches, sweeps over w) reuse it. A plan depends only on the length and the planner
    /// ([`FftKind`]; the auto planner also on the CPU, which rustfft inspects when planning),
    /// so the results do not depend on which thread or which earlier solve made it. With it,
    /// its scratch buffer: `process` would allocate and zero one of the transform's length on
    /// every call (3 % of a solve at N = 10⁶); the transform only writes and reads it, so its
    /// contents never reach a result.
    static INVERSE_PLAN: RefCell<Option<InversePlan>> = const { RefCell::new(None) };
}

/// An inverse FFT plan, its scratch buffer (`get_inplace_scratch_len` entries) and its planner.
type InversePlan = (Arc<dyn Fft<f64>>, Vec<c64>, FftKind);

/// `(−1)^j/(2j + 1)!` and `(−1)^j/(2j)!`, `j = 1..=9`: the Taylor series of `sin` and `cos`,
/// whose terms past these are below `2⁻⁶³` of the value for `|x| ≤ π/4` (`x¹⁹/19!`, `x²⁰/20!`).
const SIN_TAYLOR: [f64; 9] = taylor(1);
const COS_TAYLOR: [f64; 9] = taylor(0);

const fn taylor(odd: u64) -> [f64; 9] {
    let mut c = [0.0; 9];
    let mut j = 1;
    while j <= 9 {
        // every i! up to 19! is exact in f64: its odd part is below 2⁵³
        let mut f = 1.0;
        let mut i = 2;
        while i <= 2 * j + odd {
            f *= i as f64;
            i += 1;
        }
        c[j as usize - 1] = if j % 2 == 1 { -1.0 / f } else { 1.0 / f };
        j += 1;
    }
    c
}

/// `sin(πk/N)`, `cos(πk/N)` for `k = 0..=count` (`πk/N ≤ π/4` for `count ≤ N/4`, or up to `π/2`
/// for odd N, where `count = ⌊N/2⌋` and `x > π/4` is reduced by `sin x = cos(π/2 − x)` with
/// `π/2 − x` in two parts): Taylor polynomials, within an ulp or two of `sin_cos` (unit test),
/// without branches, so the loop is vectorised (compiled for AVX-512 with that kernel; no
/// fused multiply-adds, so the same bits on every path).
pub(super) fn half_angles(n: usize, count: usize, d: Dispatch) -> (Vec<f64>, Vec<f64>) {
    #[inline(always)]
    fn run(n: usize, count: usize) -> (Vec<f64>, Vec<f64>) {
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        // π/2 − fl(π/2)
        const HALF_PI_LO: f64 = 6.123_233_995_736_766e-17;
        let nf = n as f64;
        let one = |k: usize| {
            let x = PI * k as f64 / nf;
            let far = x > FRAC_PI_4;
            let y = if far { (FRAC_PI_2 - x) + HALF_PI_LO } else { x };
            let z = y * y;
            let mut ps = SIN_TAYLOR[8];
            let mut pc = COS_TAYLOR[8];
            for j in (0..8).rev() {
                ps = ps * z + SIN_TAYLOR[j];
                pc = pc * z + COS_TAYLOR[j];
            }
            let (s, c) = (y + (y * z) * ps, 1.0 + z * pc);
            if far { (c, s) } else { (s, c) }
        };
        // a plain loop (an iterator chain's closures would not be inlined, see `phases_of`)
        let (mut s, mut c) = (vec![0.0; count + 1], vec![0.0; count + 1]);
        for (k, (sk, ck)) in s.iter_mut().zip(c.iter_mut()).enumerate() {
            (*sk, *ck) = one(k);
        }
        (s, c)
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn wide(n: usize, count: usize) -> (Vec<f64>, Vec<f64>) {
            run(n, count)
        }
        if d.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe { wide(n, count) };
        }
    }
    run(n, count)
}

/// The unnormalised inverse DFT, in place, by the planner `d` selects (auto: rustfft's run-time
/// choice; the portable kernel: the scalar planner).
pub(super) fn inverse_fft(x: &mut [c64], d: Dispatch) {
    INVERSE_PLAN.with_borrow_mut(|cached| {
        if cached
            .as_ref()
            .is_none_or(|(plan, _, kind)| plan.len() != x.len() || *kind != d.fft())
        {
            // the former plan and scratch go first, so that the two never coexist
            *cached = None;
            let plan = Planner::new(d).plan_inverse(x.len());
            let scratch = vec![c64::new(0.0, 0.0); plan.get_inplace_scratch_len()];
            *cached = Some((plan, scratch, d.fft()));
        }
        let (plan, scratch, _) = cached.as_mut().expect("planned just above");
        plan.process_with_scratch(x, scratch);
    });
}

/// The inverse FFT of a Fourier eigenvector `z` in place, then its differences times `scale`:
/// `e_j = scale·(u_j − u_{j−1})` (`u_{−1} = 0`), the strains `J F z` up to the factor `L√N`.
pub(super) fn scaled_strains(e: &mut [c64], scale: f64, d: Dispatch) {
    inverse_fft(e, d);
    let mut prev = c64::new(0.0, 0.0);
    for v in e.iter_mut() {
        let u = *v;
        *v = (u - prev) * scale;
        prev = u;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;

    /// The polynomial half angles against `f64::sin_cos` (glibc's, within an ulp): every
    /// `k` of even and odd `N`, the range up to `π/4` and the reduced one up to `π/2`; and
    /// the same bits with every kernel the CPU runs (no fused multiply-add on any path).
    #[test]
    fn half_angles_are_within_two_ulps_of_sin_cos() {
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs();
        let mut worst = 0;
        for n in [2usize, 3, 4, 7, 64, 1001, 4096, 100_003, 1_000_000] {
            let count = if n % 2 == 0 { n / 4 } else { n / 2 };
            let (s, c) = half_angles(n, count, Dispatch::auto());
            for k in Kernel::supported() {
                let (sk, ck) = half_angles(n, count, Dispatch::forced(k, "test").unwrap());
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!((bits(&sk), bits(&ck)), (bits(&s), bits(&c)), "N = {n}, {k}");
            }
            assert_eq!(s.len(), count + 1);
            for k in 0..=count {
                let (ws, wc) = (std::f64::consts::PI * k as f64 / n as f64).sin_cos();
                let d = ulps(s[k], ws).max(ulps(c[k], wc));
                worst = worst.max(d);
                assert!(
                    d <= 2,
                    "N = {n}, k = {k}: ({:e}, {:e}) against ({ws:e}, {wc:e})",
                    s[k],
                    c[k]
                );
            }
        }
        eprintln!("half angles: worst {worst} ulps");
    }

    /// The inverse FFT runs the planner of its kernel: rustfft's scalar planner for the portable
    /// kernel, its AVX planner for AVX2 and AVX-512, its run-time choice for auto (the bits of
    /// each planner's own transform), at lengths of several of rustfft's algorithms (powers of
    /// two and small primes, a prime, N = 20000) and after a change of kernel at one length
    /// (the cached plan is the kernel's).
    #[test]
    fn inverse_fft_runs_the_planner_of_its_kernel() {
        use rustfft::{FftPlanner, FftPlannerAvx, FftPlannerScalar};
        let mut choices = vec![(None, Dispatch::auto())];
        for k in Kernel::supported() {
            choices.push((Some(k), Dispatch::forced(k, "test").unwrap()));
        }
        for n in [27usize, 1000, 4096, 4099, 20_000] {
            let x: Vec<c64> = (0..n)
                .map(|j| c64::new((0.7 * j as f64).sin(), (0.3 * j as f64).cos()))
                .collect();
            for &(k, d) in choices.iter().chain(choices.iter().rev()) {
                let plan = match k {
                    None => FftPlanner::new().plan_fft_inverse(n),
                    Some(Kernel::Portable) => FftPlannerScalar::new().plan_fft_inverse(n),
                    Some(_) => FftPlannerAvx::new().unwrap().plan_fft_inverse(n),
                };
                let mut want = x.clone();
                plan.process(&mut want);
                let mut got = x.clone();
                inverse_fft(&mut got, d);
                let bits = |v: &[c64]| {
                    v.iter()
                        .map(|z| (z.re.to_bits(), z.im.to_bits()))
                        .collect::<Vec<_>>()
                };
                assert!(bits(&got) == bits(&want), "N = {n}, kernel {k:?}");
            }
        }
    }
}
