//! Exact optimal gaits of long crawlers in O(N log N): the periodic part by FFT plus the rank-2
//! edge correction (section 3.2, "The Edge-Effect"; issue 7).
//!
//! **Quasi-circulant structure.** With `ε = J u` (eq. 15) the pencil `(iV, M)`, `M = G` or `I`,
//! is congruent to `(iV_u, M_u)`, `V_u = JᵀVJ`, `M_u = JᵀMJ`: same eigenvalues, eigenvectors
//! mapped by `J`. `J` differs from `J_per` (eq. 41) in one entry, `J = J_per + r e₀e_{N−1}ᵀ`,
//! `r = 1/L`, so (with `Vᵀ = −V`, `Mᵀ = M`, `e₀ᵀVe₀ = 0`)
//!
//! `V_u = V_u* + a e_{N−1}ᵀ − e_{N−1} aᵀ`, `a = r J_perᵀ V e₀`;
//! `M_u = M_u* + g e_{N−1}ᵀ + e_{N−1} gᵀ`, `g = r J_perᵀ M e₀ + ½ r² M₀₀ e_{N−1}`,
//!
//! and `V_u*`, `M_u*` are circulant (first rows in O(N) from the closed forms, see
//! [`crate::periodic`]). With the unitary DFT `F` (columns `f_k/√N`), for a shift `σ`
//!
//! `F^H (iV_u − σM_u) F = D(σ) + x̂ ê^H + ê x̂^H`, `D = diag(i v̂_k − σ m̂_k)`,
//! `x̂ = F^H(i a − σ g)`, `ê = F^H e_{N−1}` (`ê_k = e^{2πik/N}/√N`):
//!
//! a real diagonal plus a Hermitian rank-2 term `W Γ W^H`, `W = [x̂, ê]`, `Γ = [[0,1],[1,0]]`.
//!
//! **Counting eigenvalues (Sylvester, Haynsworth).** For a Hermitian-definite pencil the number
//! of eigenvalues above `σ` is the number of positive eigenvalues of `iV_u − σM_u`. The diagonal
//! is singular at the constant mode `k = 0` (both circulants vanish there) and wherever `σ`
//! equals a periodic mode eigenvalue; those indices `Z` get the value `δ > 0` in `D̃` and the
//! difference `d_k − δ` joins the low-rank part, `W = [x̂, ê, e_k (k ∈ Z)]`,
//! `Γ = diag([[0,1],[1,0]], d_k − δ)`. Inertia additivity on the bordered matrix
//! `[[D̃, W], [W^H, −Γ⁻¹]]` gives `In(D̃ + WΓW^H) = In(D̃) + In(S) − In(−Γ⁻¹)` with the
//! capacitance matrix `S = −Γ⁻¹ − W^H D̃⁻¹ W` (size `2 + |Z|`), and `π(−Γ⁻¹) = 1 + |Z|`, so
//!
//! **`#{λ > σ} = #{k ∉ Z : d_k(σ) > 0} + π(S(σ)) − 1`**, in O(N) per shift.
//!
//! **The count kernel.** A solve takes 38–83 counts (N = 10⁶ … 10³), and a count is a pass
//! over the modes, so this loop is a large part of the solver's time ([`StructuredPencil::count_above`]). The modes `k`
//! and `N − k` share `Re ê_k` and `m̂_k` (`ê_{N−k} = conj ê_k`, `i v̂_{N−k} = −i v̂_k`), so one
//! step handles a pair. Write `v = i v̂_k = C Im ê_k` (`C = cv√N`), `r = v/m̂`,
//! `h₁ = v − σm̂ = d_k`, `h₂ = v + σm̂ = −d_{N−k}` and `t = 1/(h₁h₂)`, so that
//! `1/d_k + 1/d_{N−k} = 2σm̂ t` and `1/d_k − 1/d_{N−k} = 2v t`. With `x̂ = −σγ + i(a ∓ s)`
//! for `k` and `N − k` (`γ = ĝ⁰ + ĝ¹ Re ê`, `s = σĝ¹ Im ê`, `a = â`) and `|ê|² = 1/N`, the pair's
//! contributions to the three sums of `S(σ)` are
//!
//! `|x̂|²/d`: `2σ t [(σ²(ĝ⁰² + ĝ¹²/N) + a²) m̂ + 2σ²ĝ⁰ĝ¹ Re ê m̂ − 2aĝ¹C (Im ê)²]`,
//! `Re conj(x̂)ê/d`: `2t [aC (Im ê)² − σ²(ĝ⁰ Re ê m̂ + (ĝ¹/N) m̂)]`,
//! `Im conj(x̂)ê/d`: `−2σ t [Cĝ⁰ (Im ê)² + a Re ê m̂]`, `1/d`: `2σ t m̂`,
//!
//! so a count is three dot products of `t` with σ-free factors, `Σ t m̂`, `Σ t (Im ê)²`,
//! `Σ t Re ê m̂` (`CountShift::assemble` applies the coefficients). With `h₁h₂ = m̂²x`,
//! `x = (ρ − |σ|)(ρ + |σ|)`, `ρ = |r|`, and `y = 1/x`: `t m̂ = w y`, `t (Im ê)² = ρ² y/C²`,
//! `t Re ê m̂ = c y` with the stored factors `ρ`, `w = 1/m̂`, `c = Re ê/m̂` (`PairFactors`), so
//! the kernel is one subtraction, one addition, one product, one reciprocal and three
//! multiply-adds per pair (`KernelSums`). Both costs have `m̂ = c₀ + c₁ sin²(θ/2)` and
//! `√N Re ê = 1 − 2 sin²(θ/2)`, so `c = A w + B` (`A = (1 + 2c₀/c₁)/√N`, `B = −2/(c₁√N)`) and
//! `Σ c y = A Σ w y + B Σ y`: the pass streams 16 bytes a pair instead of 24, what bounds it at
//! N = 10⁶. Where that form is ill conditioned (`c₁` near 0, `m̂` nearly constant: `|A|w + |B|`
//! more than 8 times `w/√N`) `c` is stored and streamed (tested with `c₁ = 0`). The signs come from `x` alone
//! (`h₂ − h₁ = 2σm̂`: for `σ ≥ 0` a pair with `x > 0` has one positive `d`, with `x < 0`
//! none; for `σ < 0` one and two), and the smaller of `|h₁|`, `|h₂|` is `m̂|ρ − |σ||`, so a zero
//! of the diagonal (`|d| ≤ tol`) is `|ρ − |σ|| − tol·w ≤ 0`, tracked in the loop; such a rare
//! shift is recounted with those modes in `Z` (the kernel over the other pairs, the flagged
//! ones term by term).
//!
//! **One diagonal everywhere.** Every count, capacitance matrix and eigenvector takes the
//! diagonal in the same form, `d_k = m̂_k(r_k − σ)` from the stored `r_k` (`diag`). This is
//! not a detail. Near the top of the spectrum `λ₁` lies within ~1e-9 (relative) of the
//! clustered mode eigenvalues. So if the count's pencil differs from the eigenvector's by one
//! rounding of `i v̂_k` (`(v − σm̂)` against `m̂(r − σ)`), the bisected `λ` is an eigenvalue of
//! the one but not of the other, and the kernel vector's residual grew from 7e-14 to 2e-10 at
//! N = 10⁵ (measured).
//!
//! **Rounding.** The first-order error of these sums is that of the term-by-term formulas
//! (`x̂_k` is a difference of parts of size `X_k` either way). A unit test bounds both by
//! `64ε Σ_k n_k(1 + D_k/|d_k|)/|d_k|` against a compensated term-by-term sum. `x` is a normal
//! number whenever the diagonal's scale `δ` lies within 1e±100 (other shifts, and sums that are
//! not finite, take the general pass).
//!
//! **The loop.** It has no branch (signs are counted as integers) and runs four independent
//! lanes of accumulators, summed in a fixed order at the end. On x86-64 it is also written
//! with intrinsics, chosen at run time by the pencil's kernel ([`crate::kernel`]: the best the
//! CPU has, or one forced by [`StructuredPencil::with_kernel`], [`crate::with_kernel`] or
//! `PERISTALSIS_KERNEL`; the portable kernel also takes rustfft's scalar FFT):
//! - AVX2: the same IEEE operations on the same lanes in the same order (Rust never fuses a
//!   multiply and an add), hence the same bits as the baseline build (unit test).
//! - AVX-512: eight pairs a step, the reciprocal from `vrcp14pd` and two Newton steps, and
//!   fused multiply-adds. A division costs ~16 cycles per eight lanes here, this ~5
//!   operations. The result is within a few ulps of the others (unit test, with the same
//!   counts and the same zero test); on one machine it is the same bits at any thread count.
//!
//! It runs at 0.39–0.45 ns per pair with AVX-512 at N = 10⁴–10⁵, and at 0.56 ns at N = 10⁶,
//! where the 8 MB it streams leave the cache; the AVX2 division kernel of the previous layout
//! took 0.63–0.69 ns and 0.85 ns, the term-by-term loop 1.6–1.8 ns (`benches/README.md`).
//!
//! **Bisection.** The top `K` eigenvalues are bisected together
//! ([`StructuredPencil::largest_eigenvalues`]): each round takes the midpoints of the open
//! brackets (one count while brackets coincide), two at a time in one pass over the modes
//! ([`StructuredPencil::count_above_two`]), and every count narrows every bracket it falls in.
//! These are the shifts of bisecting one eigenvalue after the other, so the results are the
//! same bits (unit test). The brackets start from counts at the top periodic mode eigenvalues,
//! which λ₁ lies just above (5e-12 relative at N = 10⁶, `initial_counts`): at N = 10⁶ a solve
//! takes 5 counts to start and 33 in 18 passes to bisect λ₁ and λ₂ (from `[0, 2r_(1)]` it took
//! 105 counts in 54 passes).
//!
//! **Inertia of the capacitance matrix.** `π(S)` comes from a Bunch–Kaufman LDL^H factorisation
//! of `S` equilibrated by powers of two (exact; `S` is strongly graded, diagonal ~5 and ~5·10⁹
//! at N = 10⁶) and Sylvester's law of inertia, certified by a backward-error bound
//! ([`ldl_inertia`]); when the bound cannot certify the signs (a shift within ~1e-12 relative
//! of an eigenvalue: the last ~10 steps of each bisection) the count asks faer's eigensolver,
//! as it did for every count before. That removed most of the ~1.2 µs per count that the
//! eigensolver cost (the solver's floor at small N).
//!
//! **Eigenpairs.** Bisection on the count gives the largest eigenvalues; the eigenvalue
//! returned is the Rayleigh quotient of the eigenvector computed there
//! ([`StructuredPencil::refine`]), accurate to rounding (its sums are compensated). At an eigenvalue `λ` the kernel of
//! `D̃ + WΓW^H` is `z = −D̃⁻¹ W y` with `S(λ) y = 0` (derivation: `z = −D̃⁻¹WΓW^H z`, so
//! `y = ΓW^H z` satisfies `Γ⁻¹y = −W^H D̃⁻¹ W y`); `u = F z` by one inverse FFT and `e = J u`.
//! The residual `‖iVe − λMe‖ / (‖V‖_F ‖e‖)` is evaluated with O(N) products by `V` (Toeplitz
//! with linear entries: prefix sums) and `G` (semiseparable `f(min) h(max)` off the diagonal:
//! prefix sums; `residual_sums` runs them in eight consecutive ranges at once, each range
//! started from the totals of the ranges before it, so the sweep is a vector loop).
//! **Accuracy of the eigenvector:** by the Davis–Kahan theorem the angle to the
//! exact eigenvector is at most `‖r‖ / (gap·λ_min(M))`-ish; in the `M`-inner product,
//! `sin∠ ≤ ‖M^{-1/2} r‖ / (λ₁ − λ₂)` with `r = iVe − λ₁Me`, `e^H M e = 1`.
//! With the cost `G` the residual stays at rounding (1e-15 to 2e-13 up to N = 10⁶).
//!
//! **The identity cost takes another form** ([`skew`]). In the u-form its residual grows like
//! N²ε (4e-11 at N = 1000, 5e-10 at 2000, 1.5e-9 at 2·10⁴; a dense product gives the same
//! residual, so it is the vector's), and at N = 10⁵ the count's capacitance sums cancel so far
//! that the bisected λ and the Rayleigh quotient of its eigenvector differ by 1.5e-8
//! (`refine` reported it as an error). The congruence by `J` (condition number ~N) is the
//! cause: the optimum is a near-uniform contraction, `u` a ramp, and `e = J F z` a small
//! difference of large parts; differencing in Fourier space, inverse iteration on `S` and
//! moving small `|d_k|` into `Z` did not cure it (measured). With `M = I` no congruence is
//! needed: `iV` is a skew-circulant plus rank 2, its eigenvalues are the roots of the scalar
//! secular equation `3σ f(σ) = N` and its eigenvectors are closed forms summed by one FFT
//! ([`skew`]). Residuals there are 3e-16 to 1.2e-14 up to N = 10⁶, and the top eigenvalue
//! converges to the continuum limit `(p − 1)L/(2u*)`, `tan u* = −u*/3`, like `1.6756/N²`
//! (relative; suite test `identity_cost_eigenpairs_stay_at_rounding`). The u-form functions
//! ([`fourier_eigenvector`](StructuredPencil::fourier_eigenvector),
//! [`strains_and_residual`](StructuredPencil::strains_and_residual)) still accept the
//! identity cost; the solver ([`refine`](StructuredPencil::refine), the counts,
//! [`eigenvector`](StructuredPencil::eigenvector)) does not use them for it.

pub mod skew;

use crate::OptimError;
use crate::eigen::Eigenpair;
use crate::kernel::{Dispatch, FftKind, Kernel, Planner};
use faer::{Mat, MatRef, Side, c64};
use peristalsis_friction::PModel;
use rustfft::Fft;
use std::cell::RefCell;
use std::mem::MaybeUninit;
use std::sync::Arc;

/// Relative gap below which the structured solver reports a degenerate top eigenspace. Its
/// eigenvalues agree with the dense solver's to about 1e-14 relative (tests), so it resolves
/// gaps the dense solver (1e-10, [`crate::eigen::DEGENERACY_TOLERANCE`]) cannot: the gap of the
/// top pair shrinks like N⁻² (6e-12 at N = 10⁶, p = 100, w = 1).
pub const STRUCTURED_DEGENERACY_TOLERANCE: f64 = 1e-13;

/// The cost matrix `M` of the pencil `(iV, M)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cost {
    /// `G = D(0) + w I` (section 3.2).
    Dissipation {
        w: f64,
    },
    Identity,
}

/// The pencil `(iV, M)` of an N-segment crawler in the Fourier/low-rank form of the module docs.
#[derive(Debug, Clone)]
pub struct StructuredPencil {
    n: usize,
    length: f64,
    cost: Cost,
    /// `s` of `V_ij = s(N + i − j)` (i < j).
    v_scale: f64,
    /// The modes `k = 0..=⌊N/2⌋` as a struct of arrays (what each count streams): `Re ê_k`,
    /// `Im ê_k`, `i v̂_k`, `m̂_k`. The other modes are their partners `N − k`:
    /// `ê_{N−k} = conj ê_k`, `i v̂_{N−k} = −i v̂_k`, `m̂_{N−k} = m̂_k`.
    er: Vec<f64>,
    ei: Vec<f64>,
    dv: Vec<f64>,
    dm: Vec<f64>,
    /// `r_k = i v̂_k/m̂_k` (0 where `m̂_k = 0`): the diagonal of every count and eigenvector is
    /// `d_k = m̂_k(r_k − σ)`, `d_{N−k} = −m̂_k(r_k + σ)` (module docs, "The count kernel").
    r: Vec<f64>,
    dv_max: f64,
    dm_max: f64,
    /// What each count streams: the σ-free factors of the pairs.
    pairs: PairFactors,
    /// The edge vectors `a = (s/L²)(N e₀ − 1)`, `g = β 1 + (g₀ − β) e₀ + (g_{N−1} − β) e_{N−1}`:
    /// `−s/L²`, `Ns/L²`, `β`, `g₀`, `g_{N−1}`.
    a_rest: f64,
    a_first: f64,
    beta: f64,
    g_first: f64,
    g_last: f64,
    /// `â_k = a_c`, `ĝ_k = g_c0 + g_c1 ê_k` (`k ≥ 1`; `ĝ_0` adds `g_k0 = β√N`) and
    /// `i v̂_k = cv sin θ_k`.
    a_c: f64,
    g_c0: f64,
    g_c1: f64,
    g_k0: f64,
    cv: f64,
    /// For the identity cost: the twisted Fourier modes of `iV` itself ([`skew`]), which the
    /// counts, eigenvectors and Rayleigh quotients use instead of the u-form (whose congruence
    /// by `J` costs ~N²ε there).
    skew: Option<skew::SkewModes>,
    /// The kernel of every vectorised loop and FFT of this pencil ([`crate::kernel`]).
    dispatch: Dispatch,
}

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
fn half_angles(n: usize, count: usize, d: Dispatch) -> (Vec<f64>, Vec<f64>) {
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
fn inverse_fft(x: &mut [c64], d: Dispatch) {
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

/// The residual above which [`StructuredPencil::refine`] takes more steps: rounding leaves
/// 2e-15..8e-14 for N up to 10⁶ (p = 100, w = 1).
const REFINE_RESIDUAL: f64 = 1e-12;

/// At most this many more steps of [`StructuredPencil::refine`].
const REFINE_STEPS: usize = 3;

/// The inverse FFT of a Fourier eigenvector `z` in place, then its differences times `scale`:
/// `e_j = scale·(u_j − u_{j−1})` (`u_{−1} = 0`), the strains `J F z` up to the factor `L√N`.
fn scaled_strains(e: &mut [c64], scale: f64, d: Dispatch) {
    inverse_fft(e, d);
    let mut prev = c64::new(0.0, 0.0);
    for v in e.iter_mut() {
        let u = *v;
        *v = (u - prev) * scale;
        prev = u;
    }
}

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
/// [`StructuredPencil::count_above`] uses before falling back to an eigensolver.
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
fn positive(s: &[c64], m: usize) -> Result<usize, OptimError> {
    if m <= LDL_MAX {
        let mut a = [c64::new(0.0, 0.0); LDL_MAX * LDL_MAX];
        a[..m * m].copy_from_slice(&s[..m * m]);
        if let Some((p, _)) = inertia_in_place(&mut a, m) {
            return Ok(p);
        }
    }
    positive_by_eigenvalues(&Mat::from_fn(m, m, |i, j| s[i * m + j]))
}

/// A sum with a running compensation of its rounding errors (TwoSum; error ~ε|sum| + Nε²Σ|x|
/// instead of ~Nε Σ|x|).
#[derive(Clone, Copy, Default)]
struct Compensated {
    sum: f64,
    error: f64,
}

impl Compensated {
    fn add(&mut self, x: f64) {
        let t = self.sum + x;
        let z = t - self.sum;
        self.error += (self.sum - (t - z)) + (x - z);
        self.sum = t;
    }

    fn value(&self) -> f64 {
        self.sum + self.error
    }
}

/// `x̂_k = i â_k − σ ĝ_k` from `ê_k` (`â_k = a_c`, `ĝ_k = ĝ⁰ + ĝ¹ ê_k` for `k ≥ 1`; `â_0 = 0`,
/// `ĝ_0` adds `β√N`), as [`StructuredPencil::x_hat`].
#[inline(always)]
fn x_hat_of(k: usize, e: c64, sigma: f64, a_c: f64, g0: f64, g1: f64, gk0: f64) -> c64 {
    let a = c64::new(if k == 0 { 0.0 } else { a_c }, 0.0);
    let mut g = e * g1 + c64::new(g0, 0.0);
    if k == 0 {
        g += c64::new(gk0, 0.0);
    }
    c64::new(0.0, 1.0) * a - g * sigma
}

/// `LANES` independent compensated sums (one chain of additions per lane).
#[derive(Clone, Copy, Default)]
struct CompensatedLanes {
    sum: [f64; LANES],
    error: [f64; LANES],
}

impl CompensatedLanes {
    #[inline(always)]
    fn add(&mut self, l: usize, x: f64) {
        let s = self.sum[l];
        let t = s + x;
        let z = t - s;
        self.error[l] += (s - (t - z)) + (x - z);
        self.sum[l] = t;
    }

    fn value(&self) -> f64 {
        let mut c = Compensated::default();
        for l in 0..LANES {
            c.add(self.sum[l]);
        }
        c.value() + self.error.iter().sum::<f64>()
    }
}

/// Adds the six terms `t` to lane `l` of the six sums of the Rayleigh quotient.
#[inline(always)]
fn add_lanes(acc: &mut [CompensatedLanes; 6], l: usize, t: [f64; 6]) {
    for (a, x) in acc.iter_mut().zip(t) {
        a.add(l, x);
    }
}

/// The capacitance matrix of the count's pass (`Z ⊆ {0, N/2}`, row-major in `s`, size `m`) and
/// the number of positive `d_k` outside `Z`.
struct FastCapacitance {
    s: [c64; 16],
    m: usize,
    z: [usize; 2],
    zs: usize,
    pos: usize,
    delta: f64,
}

/// The constants of the count at one shift (see [`StructuredPencil::count_above`]).
struct CountShift {
    sigma: f64,
    /// `σ²`.
    s2: f64,
    /// `|σ|` and the tolerance of a zero of the diagonal: what the kernel depends on.
    sabs: f64,
    tol: f64,
    /// `δ`, the diagonal's scale ([`StructuredPencil::delta_tol`]).
    delta: f64,
    /// `cv √N`: `i v̂_k = cv √N Im ê_k`.
    cvsq: f64,
    a_c: f64,
    g0r: f64,
    g1r: f64,
    /// `σ ĝ¹`.
    sg1: f64,
}

/// The σ-free factors of the count kernel for the stored pairs `k = 1..=⌊(N−1)/2⌋` (module
/// docs, "The count kernel"): `ρ_k = |i v̂_k/m̂_k|`, `w_k = 1/m̂_k`, and `c_k = Re ê_k/m̂_k`,
/// stored only where it is not the affine function `A w_k + B` of `w_k`.
#[derive(Debug, Clone)]
struct PairFactors {
    rho: Vec<f64>,
    w: Vec<f64>,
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
    fn new(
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
struct KernelSums {
    w: f64,
    q: f64,
    c: f64,
    neg: u64,
    min_gap: f64,
}

impl KernelSums {
    /// The sums over no pair.
    const EMPTY: KernelSums = KernelSums {
        w: 0.0,
        q: 0.0,
        c: 0.0,
        neg: 0,
        min_gap: f64::INFINITY,
    };

    /// Adds the sums of more pairs (`a < b ? a : b` for the minimum, as in the lanes).
    #[inline(always)]
    fn add(&mut self, t: KernelSums) {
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
struct PairSums {
    q11: f64,
    q12r: f64,
    q12i: f64,
    inv: f64,
    pos: u64,
}

/// The consecutive ranges of the vectorised residual sweep
/// ([`StructuredPencil::residual_sums`]).
const RANGES: usize = 8;

/// Independent accumulators of the portable count loop: four pairs per step, each lane its
/// own sums (no dependency between lanes, so the compiler keeps them in SIMD registers).
const LANES: usize = 4;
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
    fn assemble(&self, k: KernelSums, n: usize, f: &PairFactors, pairs: usize) -> PairSums {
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
    fn sums(&self, f: &PairFactors, d: Dispatch) -> KernelSums {
        self.sums_range(f, 0..f.rho.len(), d)
    }

    /// [`sums`](Self::sums) over the pairs `range` only.
    fn sums_range(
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
    fn sums_two(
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

impl StructuredPencil {
    /// Builds the pencil in O(N): the mode eigenvalues and the Fourier transforms of the edge
    /// vectors in closed form, for `k ≤ N/2` (the partners `N − k` follow by symmetry). Its
    /// loops and FFTs run the kernel in effect on this thread ([`crate::kernel`]: forced by
    /// [`crate::with_kernel`] or `PERISTALSIS_KERNEL`, else auto); an unknown or unsupported
    /// kernel in `PERISTALSIS_KERNEL` is the error.
    pub fn new(
        n: usize,
        length: f64,
        friction: PModel,
        cost: Cost,
    ) -> Result<StructuredPencil, OptimError> {
        Self::build(n, length, friction, cost, Dispatch::current()?)
    }

    /// [`new`](Self::new) with `kernel` forced for this pencil (over `with_kernel` and the
    /// environment): its counts, eigenvectors, residuals and FFTs (the scalar FFT planner for
    /// [`Kernel::Portable`]). An error if the CPU cannot run `kernel`
    /// ([`Kernel::is_supported`]).
    pub fn with_kernel(
        n: usize,
        length: f64,
        friction: PModel,
        cost: Cost,
        kernel: Kernel,
    ) -> Result<StructuredPencil, OptimError> {
        let d = Dispatch::forced(kernel, "StructuredPencil::with_kernel")?;
        Self::build(n, length, friction, cost, d)
    }

    /// The kernel of this pencil's loops ([`Kernel::auto`] unless one was forced).
    pub fn kernel(&self) -> Kernel {
        self.dispatch.kernel()
    }

    fn build(
        n: usize,
        length: f64,
        friction: PModel,
        cost: Cost,
        dispatch: Dispatch,
    ) -> Result<StructuredPencil, OptimError> {
        if friction.is_neutral() {
            return Err(OptimError::NoMotion);
        }
        crate::matrices::check(n, length)?;
        let p = crate::matrices::finite_p(friction)?;
        let (w, identity) = match cost {
            Cost::Dissipation { w } => {
                crate::matrices::check_w(w)?;
                (w, false)
            }
            Cost::Identity => (0.0, true),
        };
        let (l, nf) = (length, n as f64);
        let l2 = l * l;
        let sq = nf.sqrt();
        // mode eigenvalues in closed form (crate::periodic::mode_closed_forms, from the half
        // angle: accurate at small θ) and ê_k = F^H e_{N−1} = e^{iθ_k}/√N, for k = 0..=N/2, all
        // from one sin_cos of θ_k/2 = πk/N: sin θ = 2 sin(θ/2) cos(θ/2),
        // cos θ = (cos(θ/2) − sin(θ/2))(cos(θ/2) + sin(θ/2)) (no cancellation). For even N the
        // half angle of N/2 − k is π/2 − πk/N: its sine and cosine are those of k swapped, so the
        // sin_cos of k ≤ N/4 serve both.
        let half = n / 2;
        let npairs = (n - 1) / 2;
        let (mut er, mut ei) = (vec![0.0; half + 1], vec![0.0; half + 1]);
        let (mut dv, mut dm, mut r) = (
            vec![0.0; half + 1],
            vec![0.0; half + 1],
            vec![0.0; half + 1],
        );
        // the count kernel's factors of the pairs k = 1..=⌊(N−1)/2⌋ (PairFactors), in the same
        // loop: one pass over the modes instead of six (5 % of a solve at N = 10⁶)
        let (mut rho, mut wk) = (vec![0.0; npairs], vec![0.0; npairs]);
        let (mut dv_max, mut dm_max) = (0.0f64, 0.0f64);
        let (vc, isq) = (-(p - 1.0) / (nf * l), 1.0 / sq);
        let mut set = |k: usize, s: f64, c: f64| {
            let (sin, cos) = (2.0 * s * c, (c - s) * (c + s));
            er[k] = cos * isq;
            ei[k] = sin * isq;
            if k > 0 {
                let s2 = s * s;
                let (v, m) = (
                    vc * sin,
                    if identity {
                        4.0 * s2 / l2
                    } else {
                        l * (1.0 - 2.0 / 3.0 * s2) + 4.0 * w * s2 / l2
                    },
                );
                dv[k] = v;
                dm[k] = m;
                let rk = if m > 0.0 { v / m } else { 0.0 };
                r[k] = rk;
                dv_max = dv_max.max(v.abs());
                dm_max = dm_max.max(m.abs());
                if k <= npairs {
                    rho[k - 1] = rk.abs();
                    wk[k - 1] = 1.0 / m;
                }
            }
        };
        let even = n.is_multiple_of(2);
        let (hs, hc) = half_angles(n, if even { n / 4 } else { half }, dispatch);
        for (k, (&s, &c)) in hs.iter().zip(&hc).enumerate() {
            set(k, s, c);
            if even && 2 * k != half {
                set(half - k, c, s);
            }
        }
        // edge vectors (module docs), from the first columns of V and M:
        // a = (s/L²)(N e₀ − 1), s = L(p − 1)/(2N²);
        // g = β 1 + (g₀ − β) e₀ + (g_{N−1} − β) e_{N−1} with, for G,
        //   β = L/(2N), g₀ = (L³(3 − N)/(6N) + w)/L², g_{N−1} = (L³(9 − 4N)/(24N) − w/2)/L²,
        // and for I: β = 0, g₀ = 1/L², g_{N−1} = −1/(2L²)
        let s_v = l * (p - 1.0) / (2.0 * nf * nf);
        let (beta, g0, glast) = if identity {
            (0.0, 1.0 / l2, -0.5 / l2)
        } else {
            let l3 = l * l2;
            (
                l / (2.0 * nf),
                (l3 * (3.0 - nf) / (6.0 * nf) + w) / l2,
                (l3 * (9.0 - 4.0 * nf) / (24.0 * nf) - 0.5 * w) / l2,
            )
        };
        let shape = if identity {
            (0.0, 4.0 / l2)
        } else {
            (l, 4.0 * w / l2 - 2.0 / 3.0 * l)
        };
        let pairs = PairFactors::new(&er, &dm, (rho, wk), isq, shape);
        Ok(StructuredPencil {
            n,
            length,
            cost,
            v_scale: s_v,
            er,
            ei,
            dv,
            dm,
            r,
            dv_max,
            dm_max,
            pairs,
            a_rest: -s_v / l2,
            a_first: nf * s_v / l2,
            beta,
            g_first: g0,
            g_last: glast,
            // their unitary DFTs in closed form: F^H e₀ = 1/√N, F^H 1 = √N e₀, F^H e_{N−1} = ê
            a_c: s_v * sq / l2,
            g_c0: (g0 - beta) / sq,
            g_c1: glast - beta,
            g_k0: beta * sq,
            cv: -(p - 1.0) / (nf * l),
            skew: identity.then(|| skew::SkewModes::new(n, s_v, dispatch)),
            dispatch,
        })
    }

    pub fn segments(&self) -> usize {
        self.n
    }

    /// The index of the stored mode of `k` and whether `k` is its partner `N − k`.
    #[inline]
    fn stored(&self, k: usize) -> (usize, bool) {
        if k <= self.n / 2 {
            (k, false)
        } else {
            (self.n - k, true)
        }
    }

    /// `ê_k = e^{2πik/N}/√N`.
    #[inline]
    fn e_hat(&self, k: usize) -> c64 {
        let (j, partner) = self.stored(k);
        c64::new(self.er[j], if partner { -self.ei[j] } else { self.ei[j] })
    }

    /// `i v̂_k` and `m̂_k`.
    #[inline]
    fn modes(&self, k: usize) -> (f64, f64) {
        let (j, partner) = self.stored(k);
        (if partner { -self.dv[j] } else { self.dv[j] }, self.dm[j])
    }

    /// The diagonal entry `d_k(σ) = m̂_k(r_k − σ)` (`r_{N−k} = −r_k`), the one form every count
    /// and eigenvector uses.
    #[inline]
    fn diag(&self, k: usize, sigma: f64) -> f64 {
        let (j, partner) = self.stored(k);
        let r = if partner { -self.r[j] } else { self.r[j] };
        self.dm[j] * (r - sigma)
    }

    /// `x̂_k = i â_k − σ ĝ_k`.
    #[inline]
    fn x_hat(&self, k: usize, sigma: f64) -> c64 {
        x_hat_of(
            k,
            self.e_hat(k),
            sigma,
            self.a_c,
            self.g_c0,
            self.g_c1,
            self.g_k0,
        )
    }

    /// The mode eigenvalues `i v̂_k` of `iV_u*` and `m̂_k` of `M_u*`, `k = 0..N` (0 at `k = 0`).
    pub fn mode_eigenvalues(&self) -> (Vec<f64>, Vec<f64>) {
        (0..self.n).map(|k| self.modes(k)).unzip()
    }

    /// The edge vectors `a` and `g` of `V_u − V_u* = a e_{N−1}ᵀ − e_{N−1}aᵀ` and
    /// `M_u − M_u* = g e_{N−1}ᵀ + e_{N−1}gᵀ`.
    pub fn edge_vectors(&self) -> (Vec<f64>, Vec<f64>) {
        let n = self.n;
        let mut a = vec![self.a_rest; n];
        a[0] += self.a_first;
        let mut g = vec![self.beta; n];
        g[0] = self.g_first;
        g[n - 1] = self.g_last;
        (a, g)
    }

    /// `δ > 0` on the scale of the diagonal (1 if the diagonal vanishes, as for N = 2 at σ = 0)
    /// and the tolerance below which a diagonal entry joins `Z`.
    fn delta_tol(&self, sigma: f64) -> (f64, f64) {
        let scale = self.dv_max + sigma.abs() * self.dm_max;
        let delta = if scale > 0.0 { scale } else { 1.0 };
        (delta, 1e-13 * scale)
    }

    /// Calls `f(k, Re ê_k, Im ê_k, d_k(σ))` for `k = 0..N` in index order (the stored modes,
    /// then the partners).
    #[inline]
    fn for_each_mode(&self, sigma: f64, mut f: impl FnMut(usize, f64, f64, f64)) {
        let (n, half) = (self.n, self.n / 2);
        for k in 0..=half {
            f(k, self.er[k], self.ei[k], self.dm[k] * (self.r[k] - sigma));
        }
        for k in half + 1..n {
            let j = n - k;
            f(
                k,
                self.er[j],
                -self.ei[j],
                self.dm[j] * (-self.r[j] - sigma),
            );
        }
    }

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
    fn capacitance(&self, sigma: f64) -> (Vec<c64>, usize, Vec<usize>, f64) {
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
    fn fast_capacitance(&self, sigma: f64) -> Option<FastCapacitance> {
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
    fn shift(&self, sigma: f64) -> CountShift {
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
    fn fourier_eigenvector_quotient(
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

    /// The eigenvector at a bisected eigenvalue and the eigenvalue refined as its Rayleigh
    /// quotient (error quadratic in the eigenvector's, evaluated in Fourier coordinates). A
    /// refinement that moves the eigenvalue by more than 1e-8 relative means the count and the
    /// eigenvector disagree, and is reported.
    ///
    /// Returns the quotient, the eigenvector (`e^H M e = 1`) and its residual
    /// ([`residual`](Self::residual) at the quotient), the last two from the same two passes
    /// over the strains ([`strains_and_residual`](Self::strains_and_residual)).
    ///
    /// With the identity cost the eigenvector is the closed form of [`skew`] at `lambda` and the
    /// quotient its own, in the twisted Fourier coordinates.
    ///
    /// For the cost `G`, a residual above `REFINE_RESIDUAL` (1e-12) takes up to
    /// `REFINE_STEPS` (3) more steps, each the eigenvector at the previous quotient (a Rayleigh
    /// quotient iteration on the secular form), keeping the best residual. This is for shifts
    /// within ~1e-12 (relative) of a mode eigenvalue `r_k`: at N = 20000 (p = 100, L = 1,
    /// w = 1) λ₁ lies 4.9e-12 above `r_(1)`, the count at `r_(1)(1 + 2⁻⁴⁰)`, between the two,
    /// is 0 (wrong; the likely cause: the sums of `S` are dominated by that one mode, whose
    /// leading parts cancel in `det S`), the bisection stops 4e-12 below λ₁ and the first
    /// quotient's eigenvector has residual 3.8e-10; two more steps give 4.5e-14 and λ₁ to
    /// rounding (suite test `near_pole_eigenpairs_are_refined`). The counts themselves, hence
    /// `second` and the band's bisected eigenvalues, are not corrected there.
    pub fn refine(&self, lambda: f64) -> Result<(f64, Vec<c64>, f64), OptimError> {
        let check = |rq: f64| {
            if (rq - lambda).abs() <= 1e-8 * lambda.abs() {
                Ok(())
            } else {
                Err(OptimError::EigenSolver(format!(
                    "structured solver: bisection gives λ = {lambda}, the Rayleigh quotient of its eigenvector {rq}"
                )))
            }
        };
        if let Some(sk) = &self.skew {
            let rq = sk.rayleigh_quotient(lambda);
            check(rq)?;
            let (e, residual) = self.normalised_with_residual(sk.eigenvector(lambda)?, rq)?;
            return Ok((rq, e, residual));
        }
        let step = |lambda: f64| -> Result<(f64, Vec<c64>, f64), OptimError> {
            let (z, (num, den)) = self.fourier_eigenvector_quotient(lambda)?;
            let rq = num / den;
            let (e, residual) = self.strains_with_residual(z, rq, den)?;
            Ok((rq, e, residual))
        };
        let mut best = step(lambda)?;
        check(best.0)?;
        for _ in 0..REFINE_STEPS {
            if !(best.2 > REFINE_RESIDUAL) {
                break;
            }
            let next = step(best.0)?;
            if !(next.2 < best.2) {
                break;
            }
            best = next;
        }
        Ok(best)
    }

    /// [`strains_and_residual`](Self::strains_and_residual) normalised by `den = z^H F^H M_u F z`
    /// (the quotient's denominator, `= e^H M e` for `e = J F z`): the inverse FFT gives
    /// `√N F z`, so `e = J F z` is `(u_j − u_{j−1})/(L√N)` of its output `u`, and the
    /// normalised strains are those differences times `1/(L√(N den))`, one pass over the strains
    /// fewer than normalising after the residual's sweep. That sweep's `e^H M e` must then be 1;
    /// a departure beyond 1e-6 (rounding leaves ~1e-11 at N = 10⁶) means the Fourier and the
    /// strain forms disagree, and is reported.
    fn strains_with_residual(
        &self,
        mut e: Vec<c64>,
        lambda: f64,
        den: f64,
    ) -> Result<(Vec<c64>, f64), OptimError> {
        let scale = 1.0 / (self.length * (self.n as f64 * den).sqrt());
        if !(scale > 0.0 && scale.is_finite()) {
            return Err(OptimError::EigenSolver(format!(
                "the structured eigenvector has e^H M e = {den:e} in Fourier coordinates"
            )));
        }
        scaled_strains(&mut e, scale, self.dispatch);
        let (norm, r2, en2) = self.residual_sums(&e, lambda);
        if !((norm - 1.0).abs() <= 1e-6) {
            return Err(OptimError::EigenSolver(format!(
                "the structured eigenvector has e^H M e = {norm:e} after its normalisation by the Fourier form"
            )));
        }
        Ok((e, self.relative_residual(r2, en2)))
    }

    /// `‖iVe − λMe‖/(‖V‖_F ‖e‖)` from the sums `r2 = ‖iVe − λMe‖²`, `en2 = ‖e‖²`.
    fn relative_residual(&self, r2: f64, en2: f64) -> f64 {
        r2.sqrt() / (self.v_frobenius() * en2.sqrt()).max(f64::MIN_POSITIVE)
    }

    /// The strains `e = J F z` of the Fourier eigenvector `z`, normalised `e^H M e = 1`, and
    /// their [`residual`](Self::residual) at `lambda`, in two passes after the inverse FFT: the differences `e_i ∝ u_i − u_{i−1}` with
    /// the totals the products by `V` and `M` start from, then one sweep of both products that
    /// sums `e^H M e`, `‖iVe − λMe‖²` and `‖e‖²`. The residual is a ratio, the same for `e` and
    /// any multiple of it, so it is taken before the normalisation.
    pub fn strains_and_residual(
        &self,
        mut e: Vec<c64>,
        lambda: f64,
    ) -> Result<(Vec<c64>, f64), OptimError> {
        // L e = J (√N u) up to the factor (a product by 1 is exact)
        scaled_strains(&mut e, 1.0, self.dispatch);
        self.normalised_with_residual(e, lambda)
    }

    /// `e` normalised `e^H M e = 1` and its [`residual`](Self::residual) at `lambda`, from one
    /// sweep of both products ([`residual_sums`](Self::residual_sums)).
    fn normalised_with_residual(
        &self,
        mut e: Vec<c64>,
        lambda: f64,
    ) -> Result<(Vec<c64>, f64), OptimError> {
        let (norm, r2, en2) = self.residual_sums(&e, lambda);
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(OptimError::EigenSolver(
                "the structured eigenvector vanished".into(),
            ));
        }
        let scale = 1.0 / norm.sqrt();
        for v in &mut e {
            *v *= scale;
        }
        Ok((e, self.relative_residual(r2, en2)))
    }

    /// `e^H M e = Σ Re(conj(x_i)(Mx)_i)`, `‖iVx − λMx‖² = Σ |i(Vx)_i − λ(Mx)_i|²` and
    /// `‖x‖²`: the products of [`sweep`](Self::sweep), its prefix sums run in `RANGES`
    /// consecutive ranges at once (each range's start from the range totals of a first pass),
    /// so that the loop over the ranges is a vector loop (the prefix sums are a chain of
    /// dependent additions, one element at a time in `sweep`). Real and imaginary parts
    /// apart; fixed order, so the same bits on every target.
    fn residual_sums(&self, x: &[c64], lambda: f64) -> (f64, f64, f64) {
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

    /// The counts the bisections of the `k` largest eigenvalues start from: `(0, positive)`,
    /// then shifts that bracket the top of the spectrum.
    ///
    /// For the cost `G` the top eigenvalues lie just above the largest periodic mode
    /// eigenvalues `r_(1) > r_(2) > …` (the distinct positive `r_k`): λ₁ is above `r_(1)` by
    /// 5e-12 (relative) at N = 10⁶ and 10⁵, 6e-8 at 10⁴, 5e-6 at 10³ (p = 100, w = 1), where a
    /// bracket `[r_(1), 2r_(1)]` would cost ~50 bisection steps. So the counts are taken at
    /// `r_(k+2)` (by `#{λ > σ} ≥ #{d_k(σ) > 0} − 1` at least `k` eigenvalues lie above it, a
    /// lower bound for all `k`), at `r_(1)`, and at `r_(1)(1 + 2⁻⁴⁰·16ʲ)`, `j = 0, 1, …`, until
    /// nothing lies above (an upper bound within a factor 16 of the distance). Any shift with
    /// its count is a valid bracket end, so these only shorten the bisections. The identity
    /// cost (its own counts, λ₁ far from the u-form's `r_k`) and a pencil without a positive
    /// `r_k` take the former start: an upper bound doubled from `r_(1)`.
    fn initial_counts(&self, k: usize, positive: usize) -> Result<Vec<(f64, usize)>, OptimError> {
        let mut evaluated: Vec<(f64, usize)> = vec![(0.0, positive)];
        // the k + 2 largest distinct positive r_k, descending (k is small: the band)
        let want = k + 2;
        let mut top: Vec<f64> = Vec::with_capacity(want + 1);
        if self.skew.is_none() && want <= 16 {
            for &r in &self.r[1..] {
                let r = r.abs();
                if r > 0.0 && (top.len() < want || r > top[top.len() - 1]) && !top.contains(&r) {
                    let at = top.partition_point(|&t| t > r);
                    top.insert(at, r);
                    top.truncate(want);
                }
            }
        }
        let r1 = top.first().copied().unwrap_or(0.0);
        let overflow = || OptimError::Overflow {
            what: "the eigenvalue bracket",
        };
        if r1 > 0.0 && r1.is_finite() {
            if top.len() == want {
                let lower = top[want - 1];
                let (cl, c1) = self.count_above_two(lower, r1)?;
                evaluated.push((lower, cl));
                evaluated.push((r1, c1));
            } else {
                evaluated.push((r1, self.count_above(r1)?));
            }
            let mut offset = r1 * 2f64.powi(-40);
            for _ in 0..400 {
                let hi = r1 + offset;
                let c = self.count_above(hi)?;
                evaluated.push((hi, c));
                if c == 0 {
                    return Ok(evaluated);
                }
                offset *= 16.0;
            }
            return Err(overflow());
        }
        // the former start: double a periodic estimate until nothing lies above it
        let mut hi = (1..self.dm.len())
            .filter(|&j| self.dm[j] > 0.0)
            .map(|j| (self.dv[j] / self.dm[j]).abs())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        for _ in 0..2000 {
            let c = self.count_above(hi)?;
            evaluated.push((hi, c));
            if c == 0 {
                return Ok(evaluated);
            }
            hi *= 2.0;
        }
        Err(overflow())
    }

    /// The `k` largest eigenvalues, descending, each to machine precision by bisection on
    /// [`count_above`](Self::count_above). Errors if the pencil has fewer than `k` positive
    /// eigenvalues.
    pub fn largest_eigenvalues(&self, k: usize) -> Result<Vec<f64>, OptimError> {
        if k == 0 {
            return Ok(vec![]);
        }
        self.largest_eigenvalues_above_zero(k, self.count_above(0.0)?)
    }

    /// [`largest_eigenvalues`](Self::largest_eigenvalues) given `positive`, the count at 0
    /// (one pass over the modes fewer for a caller that has it).
    pub(crate) fn largest_eigenvalues_above_zero(
        &self,
        k: usize,
        positive: usize,
    ) -> Result<Vec<f64>, OptimError> {
        if k == 0 {
            return Ok(vec![]);
        }
        if positive < k {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "at most the number of positive eigenvalues, ⌊N/2⌋",
            });
        }
        let mut evaluated = self.initial_counts(k, positive)?;
        // all k bisections at once: bracket j from all counts so far, count(lo) ≥ j > count(hi);
        // each round evaluates the midpoints of the open brackets (one count for brackets that
        // coincide, as they do until the eigenvalues separate), two at a time in one pass over
        // the modes, and every count narrows every bracket it falls in. For a separated pair
        // these are the shifts, hence the results, of bisecting one eigenvalue after the other.
        let bracket = |evaluated: &[(f64, usize)], j: usize| {
            let lo = evaluated
                .iter()
                .filter(|(_, c)| *c >= j)
                .map(|(s, _)| *s)
                .fold(f64::NEG_INFINITY, f64::max);
            let hi = evaluated
                .iter()
                .filter(|(_, c)| *c < j)
                .map(|(s, _)| *s)
                .fold(f64::INFINITY, f64::min);
            (lo, hi)
        };
        let mut lo: Vec<f64> = Vec::with_capacity(k);
        let mut hi: Vec<f64> = Vec::with_capacity(k);
        for j in 1..=k {
            let (l, h) = bracket(&evaluated, j);
            lo.push(l);
            hi.push(h);
        }
        let mut done = vec![false; k];
        for _ in 0..1100 {
            let mut mids: Vec<f64> = Vec::with_capacity(k);
            for j in 0..k {
                if done[j] {
                    continue;
                }
                let mid = 0.5 * (lo[j] + hi[j]);
                if !(mid > lo[j] && mid < hi[j]) || hi[j] - lo[j] <= 2.0 * f64::EPSILON * hi[j] {
                    done[j] = true;
                } else if !mids.contains(&mid) {
                    mids.push(mid);
                }
            }
            if mids.is_empty() {
                break;
            }
            let mut counts = Vec::with_capacity(mids.len());
            for m in mids.chunks(2) {
                match *m {
                    [a, b] => {
                        let (ca, cb) = self.count_above_two(a, b)?;
                        counts.push((a, ca));
                        counts.push((b, cb));
                    }
                    [a] => counts.push((a, self.count_above(a)?)),
                    _ => unreachable!("chunks of two"),
                }
            }
            for &(sigma, c) in &counts {
                evaluated.push((sigma, c));
                for j in 0..k {
                    if c > j {
                        if sigma > lo[j] {
                            lo[j] = sigma;
                        }
                    } else if sigma < hi[j] {
                        hi[j] = sigma;
                    }
                }
            }
        }
        Ok((0..k).map(|j| 0.5 * (lo[j] + hi[j])).collect())
    }

    /// The top eigenpair, the next eigenvalue, the relative gap and the residual, as the dense
    /// solver reports them ([`crate::largest_eigenpair`]).
    pub fn largest_eigenpair(&self) -> Result<Eigenpair, OptimError> {
        // the second eigenvalue below λ₁ is 0 (odd N) or −λ₁ when there is one positive pair
        let positive = self.count_above(0.0)?;
        let top = self.largest_eigenvalues_above_zero(positive.clamp(1, 2), positive)?;
        let lambda = top[0];
        let second = top.get(1).copied().unwrap_or(0.0);
        if !(lambda > 0.0) {
            return Err(OptimError::NoMotion);
        }
        let relative_gap = (lambda - second) / lambda;
        if relative_gap <= STRUCTURED_DEGENERACY_TOLERANCE {
            return Err(OptimError::DegenerateEigenspace { lambda, second });
        }
        let (lambda, vector, residual) = self.refine(lambda)?;
        Ok(Eigenpair {
            lambda,
            vector,
            second,
            relative_gap,
            residual,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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

    /// Two counts in one pass are the counts one at a time, at shifts around the top of the
    /// spectrum, on diagonal zeros and far away, for both forms of `c_k`; and the bisection
    /// that uses them gives the eigenvalues of bisecting one after the other (the same bits):
    /// with every kernel the CPU runs (each side the same kernel).
    #[test]
    fn two_counts_in_one_pass_are_two_counts() {
        let cases = [
            (7usize, 1.0),
            (64, 1.0),
            (1001, 1.0),
            (4096, 1.0 / 6.0),
            (30_000, 0.3),
        ];
        for ((n, w), kernel) in cases
            .into_iter()
            .flat_map(|c| Kernel::supported().into_iter().map(move |k| (c, k)))
        {
            let friction = PModel::new(100.0).unwrap();
            let sp =
                StructuredPencil::with_kernel(n, 1.0, friction, Cost::Dissipation { w }, kernel)
                    .unwrap();
            let top = sp.largest_eigenvalues(3.min(n / 2)).unwrap();
            let (v1, m1) = sp.modes(1);
            let mut shifts = vec![0.0, -top[0], 2.0 * top[0], v1 / m1, f64::NAN];
            for t in &top {
                for f in [1.0 - 1e-6, 1.0 - 1e-13, 1.0, 1.0 + 1e-13, 1.0 + 1e-9] {
                    shifts.push(t * f);
                }
            }
            for &a in &shifts {
                for &b in &shifts {
                    let one = (sp.count_above(a), sp.count_above(b));
                    match (one, sp.count_above_two(a, b)) {
                        ((Ok(ca), Ok(cb)), Ok(two)) => {
                            assert_eq!((ca, cb), two, "N = {n}, {a:e}, {b:e}")
                        }
                        ((Err(_), _) | (_, Err(_)), Err(_)) => {}
                        (one, two) => panic!("N = {n}, {a:e}, {b:e}: {one:?} against {two:?}"),
                    }
                }
            }
            // one after the other, as before the bisections ran together: the same start
            // (`initial_counts`), then eigenvalue j from all counts
            let k = top.len();
            let positive = sp.count_above(0.0).unwrap();
            let mut evaluated = sp.initial_counts(k, positive).unwrap();
            for j in 1..=k {
                let mut lo = evaluated
                    .iter()
                    .filter(|e| e.1 >= j)
                    .map(|e| e.0)
                    .fold(f64::NEG_INFINITY, f64::max);
                let mut hi = evaluated
                    .iter()
                    .filter(|e| e.1 < j)
                    .map(|e| e.0)
                    .fold(f64::INFINITY, f64::min);
                loop {
                    let mid = 0.5 * (lo + hi);
                    if !(mid > lo && mid < hi) || hi - lo <= 2.0 * f64::EPSILON * hi {
                        break;
                    }
                    let c = sp.count_above(mid).unwrap();
                    evaluated.push((mid, c));
                    if c >= j { lo = mid } else { hi = mid }
                }
                let one_by_one = 0.5 * (lo + hi);
                assert_eq!(
                    one_by_one.to_bits(),
                    top[j - 1].to_bits(),
                    "N = {n}, λ_{j}: {one_by_one:e} against {:e}",
                    top[j - 1]
                );
            }
        }
    }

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

    /// The strains normalised by the Fourier form of `e^H M e` (what `refine` returns) against
    /// the strains normalised after the fact in ε-coordinates (`strains_and_residual`), and
    /// `e^H M e = 1` by the O(N) product `apply_cost`: a wrong factor `L√N` would fail both.
    #[test]
    fn fourier_normalisation_gives_unit_cost() {
        for (n, l, w) in [
            (30usize, 1.0, 1.0),
            (257, 0.3, 0.0),
            (1000, 2.0, 10.0),
            (30_000, 1.0, 1.0),
        ] {
            let sp =
                StructuredPencil::new(n, l, PModel::new(100.0).unwrap(), Cost::Dissipation { w })
                    .unwrap();
            let top = sp.largest_eigenvalues(1).unwrap()[0];
            let (rq, e, residual) = sp.refine(top).unwrap();
            let (z, _) = sp.fourier_eigenvector_quotient(top).unwrap();
            let (f, r2) = sp.strains_and_residual(z, rq).unwrap();
            let me = sp.apply_cost(&e);
            // a sum of N prefix-sum products: c·√N·ε (probabilistic bound), c = 26 at N = 30000
            let cost: f64 = e.iter().zip(&me).map(|(a, b)| (a.conj() * b).re).sum();
            assert!((cost - 1.0).abs() <= 1e-12, "N = {n}: e^H M e = {cost}");
            let diff = e
                .iter()
                .zip(&f)
                .map(|(a, b)| (a - b).norm_sqr())
                .sum::<f64>()
                .sqrt();
            let size = f.iter().map(|b| b.norm_sqr()).sum::<f64>().sqrt();
            // two normalisations of one vector (one kernel): their scale factors differ by the
            // rounding of e^H M e, as above
            assert!(diff <= 1e-12 * size, "N = {n}: {diff:e} against {size:e}");
            // both within the solver's requirement 1e-10 (a residual is a ratio, blind to the
            // normalisation; the suite bounds it tighter where that is the point)
            assert!(residual.max(r2) <= 1e-10, "N = {n}: {residual:e} {r2:e}");
        }
    }
}
