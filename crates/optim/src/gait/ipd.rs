//! The identical-phase-difference (IPD) fit of section 3.2: least squares `ρ_n ≈ ρ̄`,
//! `ϑ_n ≈ nϑ* + ϑ₀`, its relative errors and the regression sums, lane by lane.

use super::IpdFit;
use crate::kernel::Dispatch;
use faer::c64;
use std::f64::consts::PI;

/// Least-squares IPD fit `ρ_n ≈ ρ̄`, `ϑ_n ≈ nϑ* + ϑ₀` of a gait given by its moduli and phase
/// steps (phases unwrapped by accumulating the steps from `ϑ_1 = 0`).
pub fn ipd_fit(moduli: &[f64], phase_steps: &[f64]) -> IpdFit {
    let (rho, step, theta0, theta) = ipd_regression(moduli, phase_steps, true);
    // |ρ_n e^{iϑ_n} − ρ̄ e^{iφ_n}| = |ρ_n − ρ̄ e^{i(φ_n − ϑ_n)}|: one sin_cos per segment
    let relative_errors: Vec<f64> = (0..moduli.len())
        .map(|i| {
            let (s, c) = ((i as f64 + 1.0) * step + theta0 - theta[i]).sin_cos();
            let (re, im) = (moduli[i] - rho * c, rho * s);
            (re * re + im * im).sqrt() / moduli[i].max(f64::MIN_POSITIVE)
        })
        .collect();
    IpdFit::new(rho, step, theta0, relative_errors)
}

/// [`ipd_fit`] of a gait given by its complex amplitudes as well (`a_n = ρ_n e^{i(ϑ_n + ϑ_a)}`
/// for one constant `ϑ_a`, as [`GaitProblem::solve`](super::GaitProblem::solve) builds them): the same regression, and
/// the relative errors without a sine per segment, `|a_n u − ρ̄ E_n|/ρ_n` with
/// `u = conj(a_1)/|a_1|` (so `a_n u = ρ_n e^{iϑ_n}`) and `E_n = e^{i(nϑ* + ϑ₀)}` from two
/// tables of `⌈√(N+1)⌉` phasors, `E_n = e^{iϑ₀} e^{i⌊n/B⌋Bϑ*} e^{i(n mod B)ϑ*}` (each table
/// entry one `sin_cos` of an argument rounded once, as `nϑ* + ϑ₀` is in [`ipd_fit`]; the
/// products add a few ulps). The loop runs the kernel in effect on this thread
/// ([`crate::kernel`]; the same bits on every kernel), auto if `PERISTALSIS_KERNEL` is invalid
/// (which the solvers report).
pub fn ipd_fit_amplitudes(amplitudes: &[c64], moduli: &[f64], phase_steps: &[f64]) -> IpdFit {
    let (rho, step, theta0, _) = ipd_regression(moduli, phase_steps, false);
    let d = Dispatch::current().unwrap_or_else(|_| Dispatch::auto());
    ipd_fit_amplitudes_with(amplitudes, moduli, (rho, step, theta0), d)
}

/// [`ipd_fit_amplitudes`] given its regression `(ρ̄, ϑ*, ϑ₀)`.
pub(crate) fn ipd_fit_amplitudes_with(
    amplitudes: &[c64],
    moduli: &[f64],
    (rho, step, theta0): (f64, f64, f64),
    d: Dispatch,
) -> IpdFit {
    let n = moduli.len();
    let b = ((n + 1) as f64).sqrt().ceil() as usize;
    let phasor = |x: f64| {
        let (s, c) = x.sin_cos();
        c64::new(c, s)
    };
    let lo: Vec<c64> = (0..b).map(|l| phasor(l as f64 * step)).collect();
    let hi: Vec<c64> = (0..=(n / b))
        .map(|m| phasor((m * b) as f64 * step) * phasor(theta0) * rho)
        .collect();
    let a1 = amplitudes.first().copied().unwrap_or(c64::new(1.0, 0.0));
    let u = a1.conj()
        * (1.0
            / moduli
                .first()
                .copied()
                .unwrap_or(1.0)
                .max(f64::MIN_POSITIVE));
    IpdFit::new(
        rho,
        step,
        theta0,
        relative_errors(amplitudes, moduli, u, (&lo, &hi, b), d),
    )
}

/// The relative errors `|a_n u − E_n|/ρ_n` of [`ipd_fit_amplitudes`] (`E_n = hi[m]·lo[l]`,
/// `n + 1 = m b + l`), block by block, so that no index is divided (an integer division per
/// segment cost ~7 % of a solve at N = 10⁶), into an uninitialised buffer; compiled for
/// AVX-512 or AVX2 as `d` selects (the same IEEE operations, the same bits: unit test).
pub(super) fn relative_errors(
    amplitudes: &[c64],
    moduli: &[f64],
    u: c64,
    tables: (&[c64], &[c64], usize),
    d: Dispatch,
) -> Vec<f64> {
    #[inline(always)]
    fn run(
        amplitudes: &[c64],
        moduli: &[f64],
        u: c64,
        (lo, hi, b): (&[c64], &[c64], usize),
    ) -> Vec<f64> {
        let n = moduli.len();
        let mut out: Vec<f64> = Vec::with_capacity(n);
        let buf = &mut out.spare_capacity_mut()[..n];
        // segment j = i + 1 = m b + l
        for (m, &h) in hi.iter().enumerate() {
            let (start, end) = ((m * b).max(1), ((m + 1) * b).min(n + 1));
            if start >= end {
                continue;
            }
            let (a, r) = (&amplitudes[start - 1..end - 1], &moduli[start - 1..end - 1]);
            let o = &mut buf[start - 1..end - 1];
            let l = &lo[start - m * b..end - m * b];
            // a plain loop (closures are not inlined into the target-feature functions)
            for i in 0..a.len() {
                let d = a[i] * u - h * l[i];
                o[i].write((d.re * d.re + d.im * d.im).sqrt() / r[i].max(f64::MIN_POSITIVE));
            }
        }
        // SAFETY: the blocks m = 0..hi.len() cover the segments 1..=N (hi has ⌊N/b⌋ + 1
        // entries), each writing its slots start − 1..end − 1: all of 0..N.
        debug_assert!(hi.len() * b > n);
        unsafe { out.set_len(n) };
        out
    }
    let (lo, hi, b) = tables;
    // every slot written needs every block: ⌊N/b⌋ + 1 of them
    assert!(hi.len() * b > moduli.len() && amplitudes.len() >= moduli.len() && lo.len() >= b);
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn wide(a: &[c64], m: &[f64], u: c64, t: (&[c64], &[c64], usize)) -> Vec<f64> {
            run(a, m, u, t)
        }
        #[target_feature(enable = "avx2")]
        fn avx2(a: &[c64], m: &[f64], u: c64, t: (&[c64], &[c64], usize)) -> Vec<f64> {
            run(a, m, u, t)
        }
        if d.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe { wide(amplitudes, moduli, u, tables) };
        }
        if d.avx2() {
            // SAFETY: the AVX2 kernel is chosen only where the CPU has AVX2 (`kernel`).
            return unsafe { avx2(amplitudes, moduli, u, tables) };
        }
    }
    run(amplitudes, moduli, u, tables)
}

/// `x.iter().fold(0.0, f64::max)` in eight lanes (elementwise maxima, a vector loop: the fold
/// is a chain of dependent maxima, 1.3 ms at N = 10⁶). A maximum does not depend on the order,
/// NaNs included (`f64::max` ignores them either way), so this is the fold's value.
pub(super) fn lane_max(x: &[f64]) -> f64 {
    let mut m = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..8 {
            m[l] = m[l].max(c[l]);
        }
    }
    for (l, &v) in rest.iter().enumerate() {
        m[l] = m[l].max(v);
    }
    m.iter().copied().fold(0.0, f64::max)
}

impl IpdFit {
    fn new(rho: f64, step: f64, theta0: f64, relative_errors: Vec<f64>) -> IpdFit {
        let max_relative_error = lane_max(&relative_errors);
        IpdFit {
            rho,
            step,
            theta0,
            relative_errors,
            max_relative_error,
        }
    }

    /// The fit of the mirrored gait `ϑ_n → −ϑ_n` (the left-moving one): `ϑ* → −ϑ*`,
    /// `ϑ₀ → −ϑ₀`, the same `ρ̄` and relative errors (those of the complex conjugate). Exactly
    /// the regression [`ipd_fit`] gives for the negated steps, as negation is exact, unless a
    /// step is exactly `π` (wrapped to `π`, not `−π`): `None` then.
    pub fn mirrored(&self, phase_steps: &[f64]) -> Option<IpdFit> {
        if phase_steps.contains(&PI) {
            return None;
        }
        Some(IpdFit {
            step: -self.step,
            theta0: -self.theta0,
            ..self.clone()
        })
    }
}

/// The regression of [`ipd_fit`]: `ρ̄`, `ϑ*`, `ϑ₀` and the unwrapped phases (empty unless
/// `keep`). With `j̄ = (N + 1)/2` exact, `Σ(j − j̄)(ϑ_j − ϑ̄) = Σ(j − j̄)ϑ_j`, and with
/// `ϑ_1 = 0`, `ϑ_j = Σ_{m<j} s_m` (`s_m` the step from segment m to m + 1) both sums of the
/// phases are sums of the steps with integer weights, `Σ_j ϑ_j = Σ_m (N − m) s_m` and
/// `Σ_j (j − j̄)ϑ_j = Σ_m m(N − m)/2 · s_m` (`Σ_{j=m+1}^N (j − j̄) = m(N − m)/2`): no chain of
/// dependent additions, so the sums run in [`REGRESSION_LANES`] lanes (vector operations).
fn ipd_regression(moduli: &[f64], phase_steps: &[f64], keep: bool) -> (f64, f64, f64, Vec<f64>) {
    let n = moduli.len();
    let steps = &phase_steps[..n.saturating_sub(1)];
    let (rho, step, theta0) = regression_from_sums(n, regression_sums(moduli, steps));
    let theta = if keep {
        let mut t = 0.0;
        std::iter::once(0.0)
            .chain(steps.iter().map(|s| {
                t += s;
                t
            }))
            .take(n)
            .collect()
    } else {
        Vec::new()
    };
    (rho, step, theta0, theta)
}

/// The lanes of [`RegressionLanes`]: segment `i` (0-based) goes to lane `i mod 8`, each lane
/// sums in index order, the lanes are added in order (fixed: the same bits on every target and
/// in every pass that feeds them).
pub(super) const REGRESSION_LANES: usize = 8;

/// The three sums of [`ipd_regression`] in [`REGRESSION_LANES`] lanes: `Σ ρ_i`,
/// `Σ (N − i) s_i` and `Σ i(N − i)/2 · s_i` over the segments `i = 0..N` (0-based), `s_i` the
/// phase step into segment `i` (`phase_steps[i − 1]`, and 0 for `i = 0`, whose terms are then
/// `+0`: the same sums as over `m = 1..N−1`).
#[derive(Clone, Copy)]
pub(super) struct RegressionLanes {
    nf: f64,
    r: [f64; REGRESSION_LANES],
    t: [f64; REGRESSION_LANES],
    x: [f64; REGRESSION_LANES],
}

impl RegressionLanes {
    pub(super) fn new(n: usize) -> RegressionLanes {
        RegressionLanes {
            nf: n as f64,
            r: [0.0; REGRESSION_LANES],
            t: [0.0; REGRESSION_LANES],
            x: [0.0; REGRESSION_LANES],
        }
    }

    /// Segment `i = m` in lane `l = i mod 8`; the weights are exact integers (below 2⁵³ for
    /// N < 9·10⁷).
    #[inline(always)]
    pub(super) fn add(&mut self, l: usize, m: f64, modulus: f64, step: f64) {
        let w = self.nf - m;
        self.r[l] += modulus;
        self.t[l] += w * step;
        self.x[l] += (0.5 * m * w) * step;
    }

    /// Segments `i0..i0 + 8`, `i0` a multiple of 8 (one operation per statement on all lanes;
    /// one integer conversion per chunk, as x86-64 before AVX-512DQ converts 64-bit integers
    /// one at a time, and `i0 + l` exact).
    #[inline(always)]
    pub(super) fn add_chunk(&mut self, i0: usize, moduli: &[f64], steps: &[f64]) {
        let (moduli, steps) = (&moduli[..REGRESSION_LANES], &steps[..REGRESSION_LANES]);
        let base = i0 as f64;
        for l in 0..REGRESSION_LANES {
            self.add(l, base + l as f64, moduli[l], steps[l]);
        }
    }

    pub(super) fn totals(&self) -> (f64, f64, f64) {
        let total = |v: &[f64; REGRESSION_LANES]| v.iter().fold(0.0, |a, b| a + b);
        (total(&self.r), total(&self.t), total(&self.x))
    }
}

/// `Σ ρ_j`, `Σ_m (N − m) s_m` and `Σ_m m(N − m)/2 · s_m` (`m = 1..N−1`, `s_m = steps[m − 1]`,
/// `N = moduli.len()`) of [`ipd_regression`], by [`RegressionLanes`].
pub(super) fn regression_sums(moduli: &[f64], steps: &[f64]) -> (f64, f64, f64) {
    const W: usize = REGRESSION_LANES;
    let n = moduli.len();
    let step = |i: usize| if i == 0 { 0.0 } else { steps[i - 1] };
    let mut lanes = RegressionLanes::new(n);
    // the first chunk (its step into segment 0 is 0), the chunks, the rest
    let mut i = 0;
    while i < n.min(W) {
        lanes.add(i, i as f64, moduli[i], step(i));
        i += 1;
    }
    if n >= W {
        for (c, (m, s)) in moduli[W..]
            .chunks_exact(W)
            .zip(steps[W - 1..].chunks_exact(W))
            .enumerate()
        {
            lanes.add_chunk(W * (c + 1), m, s);
        }
        i = W * (n / W);
    }
    for i in i..n {
        lanes.add(i % W, i as f64, moduli[i], step(i));
    }
    lanes.totals()
}

/// `ρ̄`, `ϑ*` and `ϑ₀` from the sums of [`regression_sums`].
pub(crate) fn regression_from_sums(
    n: usize,
    (rho_sum, theta_sum, sxy): (f64, f64, f64),
) -> (f64, f64, f64) {
    let nf = n as f64;
    // regression of ϑ on the index j = 1..N: mean (N + 1)/2 (exact), Σ(j − j̄)² = N(N² − 1)/12
    let jm = 0.5 * (nf + 1.0);
    let rho = rho_sum / nf;
    let tm = theta_sum / nf;
    let sxx = nf * (nf * nf - 1.0) / 12.0;
    let step = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let theta0 = tm - step * jm;
    (rho, step, theta0)
}
