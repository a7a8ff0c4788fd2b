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
//!
//! **Files.** This file holds the pencil ([`StructuredPencil`]: its data, its constructors in
//! O(N), the accessors of the modes and edge vectors, the one diagonal `d_k`, and
//! [`largest_eigenpair`](StructuredPencil::largest_eigenpair), which ties the rest together);
//! the other files each own one step of the solve:
//! - `count`: `#{λ > σ}`, the capacitance matrix `S(σ)` and the count's passes;
//! - `count_kernel`: the pair kernel of that pass, in AVX-512, AVX2 and portable form;
//! - `inertia`: `π(S)` by a certified LDLᴴ factorisation ([`ldl_inertia`]) or the eigensolver;
//! - `compensated`: compensated sums (the Rayleigh quotient's);
//! - `bisection`: the top eigenvalues from the counts;
//! - `eigenvector`: the kernel of `S(λ)`, `z = −D̃⁻¹ W y` and the Rayleigh quotient in Fourier
//!   coordinates;
//! - `refine`: the eigenpair at a bisected eigenvalue (quotient steps, normalisation);
//! - `residual`: the O(N) products by `V` and `G` and the relative residual;
//! - `fourier`: the half angles of the closed forms and the cached inverse FFT;
//! - [`skew`]: the identity cost.

pub mod skew;

mod bisection;
mod compensated;
mod count;
mod count_kernel;
mod eigenvector;
mod fourier;
mod inertia;
mod refine;
mod residual;

pub use inertia::ldl_inertia;

use crate::OptimError;
use crate::eigen::Eigenpair;
use crate::kernel::{Dispatch, Kernel};
use count_kernel::PairFactors;
use faer::c64;
use fourier::half_angles;
use peristalsis_friction::PModel;

// shared with `skew` (its `use super::…`)
use compensated::CompensatedLanes;
use count_kernel::LANES;
use fourier::inverse_fft;
use inertia::positive;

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
