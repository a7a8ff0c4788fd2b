//! `peristalsis gait`: the optimal gait of the small-deformation regime (sections 2.2, 3.2).
//!
//! ```
//! use peristalsis::scenario::{Scenario, Source};
//!
//! // Figure 6: N = 15, p = 100, w = 1, cost 1 per period T = 1
//! let src = Source::inline("command = \"gait\"\nsegments = 15\nlength = 1.0\np = 100\nw = 1.0\n");
//! let Scenario::Gait(args) = Scenario::parse(&src)? else { unreachable!() };
//! let r = peristalsis::gait::run(&args, Some(&src), false)?.result;
//! // the predicted displacement per period is λ c T / 2π (k = 1)
//! let predicted = r.eigenvalue * r.cost * r.period / std::f64::consts::TAU;
//! assert!((r.displacement_per_period - predicted).abs() <= 1e-14 * predicted);
//! // §3.2: the optimal moduli are symmetric, ρ_n = ρ_{N+1−n}
//! let moduli = r.moduli.expect("without --summary the per-segment arrays are there");
//! for n in 0..15 {
//!     assert!((moduli[n] - moduli[14 - n]).abs() <= 1e-10 * moduli[n]);
//! }
//! # Ok::<(), peristalsis::Error>(())
//! ```

use crate::args::{CostArg, DirectionArg, GaitArgs, SolverArg};
use crate::limits::Need;
use crate::output::{Computed, Outcome, Table, columns};
use crate::results::{Band, GaitResult, IpdSummary, SolverUsed};
use crate::scenario::{Source, describe};
use crate::want::Want;
use crate::{Error, Result};
use peristalsis_dynamics::Body;
use peristalsis_dynamics::{Crawler, period_displacement};
use peristalsis_friction::PModel;
use peristalsis_kinematics::Harmonics;
use peristalsis_optim::{CostMatrix, GaitProblem, OptimError, Solver};
use serde_json::{Map, Value, json};
use std::borrow::Cow;
use std::f64::consts::TAU;

mod body;
mod chain;
use chain::Chain;
pub use chain::{STRAIN_LOG_MAX_SEGMENTS, STRAIN_LOG_SAMPLES};

fn cost(c: CostArg) -> CostMatrix {
    match c {
        CostArg::Zero => CostMatrix::Zero,
        CostArg::Identity => CostMatrix::Identity,
        CostArg::Dissipation => CostMatrix::Dissipation,
    }
}

fn explain(e: OptimError, src: Option<&Source>) -> Error {
    match &e {
        OptimError::InvalidParameter {
            name,
            value,
            allowed,
        } => Error::invalid(
            src,
            name,
            format!("{name} = {value:?} is not allowed: {allowed}"),
        ),
        OptimError::NoMotion => Error::invalid(src, "p", e),
        OptimError::Overflow { what } if what.contains("p − 1") => Error::invalid(src, "p", e),
        OptimError::NoCost | OptimError::HarmonicSearch { .. } => Error::invalid(src, "b", e),
        OptimError::NotPositiveDefinite { .. } => Error::invalid(src, "w", e),
        _ => Error::from(e),
    }
}

/// The optimal gait of the periodic crawler (exact peristalsis), in the shape of the finite one.
fn periodic_gait(
    a: &GaitArgs,
    friction: PModel,
    src: Option<&Source>,
) -> Result<peristalsis_optim::OptimalGait> {
    use faer::c64;
    let identity = match (a.a, a.b) {
        (CostArg::Zero, CostArg::Dissipation) => false,
        (CostArg::Zero, CostArg::Identity) => true,
        _ => {
            return Err(Error::invalid(
                src,
                "a",
                "--periodic supports a = zero with b = dissipation or identity",
            ));
        }
    };
    for (name, v) in [("period", a.period), ("cost", a.cost)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::invalid(
                src,
                name,
                format!("{name} = {v} is not allowed: a finite number > 0"),
            ));
        }
    }
    let n = a.segments;
    let opt = peristalsis_optim::periodic_optimum_with(n, a.length(), friction, a.w, identity)
        .map_err(|e| explain(e, src))?;
    let k = opt.wavenumber;
    let theta = TAU * k as f64 / n as f64;
    // eigenvector of +|μ| in ε-coordinates: f_k if μ_k > 0, its conjugate otherwise
    let sgn = if opt.mode_eigenvalues[k] > 0.0 {
        1.0
    } else {
        -1.0
    };
    let e: Vec<c64> = (0..n)
        .map(|j| c64::from_polar(1.0, sgn * theta * j as f64))
        .collect();
    // cost of ε = Re(a e^{2πit/T}): (T/2)(2π/T)² a^H B a. With ε = J_per u, e = f_k is
    // J_per applied to u = L f_k/(1 − e^{−iθ}), so e^H G e = u^H G_u* u
    // = N L² ĝ_k / (4 sin²(θ/2)), ĝ_k the mode eigenvalue of the circulant G_u*: O(N), not the
    // O(N²) quadratic form (for the identity cost ĝ_k = 4 sin²(θ/2)/L², so e^H e = N)
    let ebe = if identity {
        n as f64
    } else {
        let (_, cg) = peristalsis_optim::periodic::circulant_rows(n, a.length(), friction, a.w)
            .map_err(|e| explain(e, src))?;
        let g_hat: f64 = cg
            .iter()
            .enumerate()
            .map(|(j, c)| c * (theta * j as f64).cos())
            .sum();
        let s = (0.5 * theta).sin();
        let plain = n as f64 * a.length() * a.length() * g_hat / (4.0 * s * s);
        if plain.is_normal() {
            plain
        } else {
            // L² underflows below L ~ 1e-154 while ĝ_k ~ w/L² does not: the same product in an
            // order that stays in range (the bits of ordinary cases are the plain order's)
            n as f64 * (a.length() * (a.length() * g_hat)) / (4.0 * s * s)
        }
    };
    if !(ebe.is_normal() && ebe > 0.0) {
        return Err(Error::numerical(format!(
            "numerical failure: the cost e^H B e = {ebe:e} of the periodic gait's mode is not a positive normal number ({}, {}: the length or w is too small or too large for f64)",
            describe(src, "length"),
            describe(src, "w")
        )));
    }
    let omega = TAU / a.period;
    let alpha = (2.0 * a.cost / (a.period * omega * omega * ebe)).sqrt();
    let amplitudes: Vec<c64> = e.iter().map(|z| z.conj() * alpha).collect();
    let moduli: Vec<f64> = amplitudes.iter().map(|z| z.norm()).collect();
    let arg0 = amplitudes[0].arg();
    let phases: Vec<f64> = amplitudes
        .iter()
        .map(|z| peristalsis_optim::wrap_angle(z.arg() - arg0))
        .collect();
    let phase_steps: Vec<f64> = phases
        .windows(2)
        .map(|w| peristalsis_optim::wrap_angle(w[1] - w[0]))
        .collect();
    let ipd = peristalsis_optim::ipd_fit(&moduli, &phase_steps);
    let mu = opt.eigenvalue;
    let residual = periodic_residual(n, a.length(), friction, a.w, identity, mu, &e)
        .map_err(|e| explain(e, src))?;
    let mut sorted: Vec<f64> = opt.mode_eigenvalues.iter().map(|m| m.abs()).collect();
    sorted.sort_by(|x, y| y.total_cmp(x));
    // each |μ| appears twice (modes k and N − k); the next distinct value is the gap
    let second = sorted
        .iter()
        .copied()
        .find(|&m| m < mu * (1.0 - 1e-12))
        .unwrap_or(0.0);
    Ok(peristalsis_optim::OptimalGait {
        eigen: peristalsis_optim::Eigenpair {
            lambda: mu,
            vector: e,
            second,
            relative_gap: (mu - second) / mu,
            residual,
        },
        harmonic: 1,
        amplitudes,
        moduli,
        phases,
        phase_steps,
        ipd,
        predicted_displacement: mu * a.cost * a.period / TAU,
        harmonics_examined: vec![(1, mu * a.cost * a.period / TAU)],
    })
}

/// The wavenumber of the periodic optimum and the paper's κ (what the outputs `wavenumber` and
/// `wavenumber_formula` of [`compute`] hold), in O(1) without the gait, or `None`: then the
/// caller computes the gait. [`compute`] takes the mode with the largest `|μ_k|` of the FFT of
/// the circulant rows (`periodic_optimum_with`); here the closed forms of the mode eigenvalues
/// (`optimal_wavenumber`, `mode_closed_forms`) give the same mode whenever they separate it
/// from the next best (a neighbour: `μ` is unimodal in `θ`) by more than the FFT path's
/// rounding could reverse ([`fft_margin`]). Closer than that (a near-tie), or for options the
/// closed form does not take, the answer is `None`, so the wavenumber is always the one
/// [`compute`] reports.
fn periodic_wavenumber(a: &GaitArgs, friction: PModel, want: &Want) -> Option<Map<String, Value>> {
    let identity = match (a.a, a.b) {
        (CostArg::Zero, CostArg::Dissipation) => false,
        (CostArg::Zero, CostArg::Identity) => true,
        _ => return None,
    };
    // what `compute` refuses, it refuses with its own message
    if a.band.is_some()
        || [a.period, a.cost]
            .iter()
            .any(|v| !(v.is_finite() && *v > 0.0))
    {
        return None;
    }
    let n = a.segments;
    let (k, mu) =
        peristalsis_optim::optimal_wavenumber(n, a.length(), friction, a.w, identity).ok()?;
    let modulus = |j: usize| {
        let (v, m) = peristalsis_optim::periodic::mode_closed_forms(
            n,
            a.length(),
            a.p().0,
            a.w,
            identity,
            j,
        );
        (v / m).abs()
    };
    let next = [k - 1, k + 1]
        .into_iter()
        .filter(|j| (1..=n / 2).contains(j))
        .map(modulus)
        .fold(0.0, f64::max);
    if !(mu - next > fft_margin(n, a.length(), a.w) * mu) {
        return None;
    }
    let mut s = Map::new();
    if want.wants("wavenumber") {
        s.insert("wavenumber".into(), json!(k));
    }
    if want.wants("wavenumber_formula") {
        s.insert(
            "wavenumber_formula".into(),
            json!(peristalsis_optim::wavenumber_formula(n, a.length(), a.w)),
        );
    }
    #[cfg(test)]
    counters::CLOSED_FORM_WAVENUMBERS.with(|c| c.set(c.get() + 1));
    Some(s)
}

/// A relative bound, with a wide margin, on how far rounding moves the FFT path's `|μ_k|`
/// from the exact mode eigenvalues at N segments. The first rows are differences of entries
/// of V and G (those of G are `O(N L³ + w)`, their differences `O(L/N)`), so each of the N
/// entries carries an error of `~ε(N L³ + w)/L²` and `ĝ_k ≥ L/3` one of `~εN²(L + w/L²)`; the
/// modes' `sin θ ≥ sin(2π/N)` bounds `v̂`'s relative error by `~εN²` likewise. The FFT adds
/// `O(ε log N)`. The constant leaves room: a test checks that every mode of the FFT path stays
/// within 1 % of this margin of its closed form (N up to 10⁴, both costs, w from 0 to 10³,
/// L from 0.1 to 10), and the decision needs half of it.
fn fft_margin(n: usize, length: f64, w: f64) -> f64 {
    let nf = n as f64;
    1e3 * f64::EPSILON * nf * nf * (1.0 + w.abs() / length.powi(3))
}

/// How often the parts a selection of outputs may skip ran on this thread (tests only).
#[cfg(test)]
pub(crate) mod counters {
    use std::cell::Cell;
    thread_local! {
        pub(crate) static NONLINEAR_CHECKS: Cell<usize> = const { Cell::new(0) };
        pub(crate) static BANDS: Cell<usize> = const { Cell::new(0) };
        pub(crate) static PERIODIC_GAITS: Cell<usize> = const { Cell::new(0) };
        pub(crate) static CLOSED_FORM_WAVENUMBERS: Cell<usize> = const { Cell::new(0) };
    }
}

/// The residual of a periodic eigenpair `(λ, e)`, `e` in ε-coordinates with `Σe = 0`:
/// `‖P(iVe − λMe)‖ / (‖V‖_F ‖e‖)` with `P = I − 11ᵀ/N` (on `Σε = 0` the constraint's multiplier
/// takes the constant part; `J_perᵀ(iV − λM)J_per u = 0` is `(iV − λM)e ∈ span 1` for
/// `e = J_per u`). `V` and `M = G` or `I` are the finite crawler's ε-matrices, applied in O(N)
/// by the structured pencil's products — not the Fourier modes `e` was built from. The
/// normalisation is that of the finite gaits' residuals.
fn periodic_residual(
    n: usize,
    length: f64,
    friction: PModel,
    w: f64,
    identity: bool,
    lambda: f64,
    e: &[faer::c64],
) -> Result<f64, OptimError> {
    use faer::c64;
    let cost = if identity {
        peristalsis_optim::Cost::Identity
    } else {
        peristalsis_optim::Cost::Dissipation { w }
    };
    let pencil = peristalsis_optim::StructuredPencil::new(n, length, friction, cost)?;
    let (ve, me) = (pencil.apply_v(e), pencil.apply_cost(e));
    let r: Vec<c64> = ve
        .iter()
        .zip(&me)
        .map(|(v, m)| c64::new(0.0, 1.0) * v - m * lambda)
        .collect();
    let mean = r.iter().sum::<c64>() / n as f64;
    let centred: Vec<c64> = r.iter().map(|z| z - mean).collect();
    let (rn, en) = (norm2(&centred), norm2(e));
    let denominator = pencil.v_frobenius() * en;
    Ok(if denominator.is_finite() {
        rn / denominator.max(f64::MIN_POSITIVE)
    } else {
        rn / pencil.v_frobenius() / en
    })
}

/// `‖z‖₂`: the plain sum of squares where it neither overflows nor underflows (so the bits of
/// ordinary cases are those of `√Σ|z|²`), else scaled by the largest modulus first (as BLAS's
/// `dznrm2`): at |p − 1| ~ 10²⁰⁰ the residual's entries are ~10²⁰⁷ and their squares overflow.
fn norm2(z: &[faer::c64]) -> f64 {
    let plain: f64 = z.iter().map(|x| x.norm_sqr()).sum();
    if plain.is_finite() && plain >= f64::MIN_POSITIVE / f64::EPSILON {
        return plain.sqrt();
    }
    let scale = z.iter().map(|x| x.norm()).fold(0.0, f64::max);
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    scale * z.iter().map(|x| (x / scale).norm_sqr()).sum::<f64>().sqrt()
}

/// The solver that runs for `a` (the periodic crawler has its own).
fn solver_of(a: &GaitArgs) -> Solver {
    match a.solver {
        SolverArg::Dense => Solver::Dense,
        SolverArg::Structured => Solver::Structured,
        SolverArg::Auto => Solver::Auto,
    }
}

/// Checks what needs no computation — options that do not apply, the dense solver's cap —
/// and returns the memory the gait needs: O(N²) dense or O(N) structured/periodic, the
/// per-segment arrays of the JSON, the band and the tables.
pub fn needs(a: &GaitArgs, src: Option<&Source>, tables: bool) -> Result<Need> {
    use crate::limits::*;
    check_options(a, src)?;
    let n = a.segments;
    let nf = n as f64;
    let hetero = a.has_body_options() && resolve(a, src)?.1.is_some();
    let dense = hetero || (!a.periodic && solver_of(a).resolve(n) == Solver::Dense);
    let at = || describe(src, "segments");
    let setting = format!("segments = {n}");
    let mut need = if dense {
        Need::new().add(
            at(),
            setting.clone(),
            "the dense pencil and its factors, O(N²)",
            nf * nf * DENSE_PER_ENTRY,
        )
    } else {
        Need::new().add(
            at(),
            setting.clone(),
            "the solver's O(N) vectors",
            nf * STRUCTURED_PER_SEGMENT,
        )
    };
    if !a.summary {
        need = need.add(
            at(),
            setting.clone(),
            "the per-segment arrays of the JSON (--summary leaves them out)",
            nf * GAIT_JSON_PER_SEGMENT,
        );
    }
    // the library refuses K > N/2 with its own message; the estimate stops there
    let k = a.band.unwrap_or(0).min(n / 2) as f64;
    if k > 0.0 {
        need = need.add(
            describe(src, "band"),
            format!("band = {}", a.band.unwrap_or(0)),
            "the band's gaits",
            k * nf * (BAND_PER_SEGMENT + if tables { PER_ROW } else { 0.0 }),
        );
    }
    if tables {
        need = need.add(at(), setting, "gait.csv", nf * PER_ROW);
        if !a.summary {
            need = need.add(
                describe(src, "field-samples"),
                format!("field-samples = {}", a.field_samples),
                "field.csv, (field-samples + 1) × N rows",
                (a.field_samples as f64 + 1.0) * nf * PER_ROW,
            );
        }
    }
    Ok(need)
}

/// The checks of [`needs`] that are not about memory: options that do not apply, the dense
/// solver's cap.
fn check_options(a: &GaitArgs, src: Option<&Source>) -> Result<()> {
    use crate::limits::DENSE_MAX_SEGMENTS;
    if let (_, Some(b)) = resolve(a, src)? {
        return body::check_options(a, &b, src);
    }
    if a.periodic && a.solver != SolverArg::Auto {
        return Err(Error::invalid(
            src,
            "solver",
            "solver applies to the finite crawler; --periodic solves by Fourier modes (drop solver or periodic)",
        ));
    }
    let n = a.segments;
    let dense = !a.periodic && solver_of(a).resolve(n) == Solver::Dense;
    if dense && n > DENSE_MAX_SEGMENTS {
        return Err(Error::invalid(
            src,
            "segments",
            format!(
                "segments = {n} is above the dense solver's limit of {DENSE_MAX_SEGMENTS}: its work is O(N³) (6.6 s at N = 2000, minutes at {DENSE_MAX_SEGMENTS}; see --help); use solver = structured or auto"
            ),
        ));
    }
    Ok(())
}

/// Relative gap below which the JSON warns that the optimum is nearly degenerate.
const NEAR_DEGENERATE: f64 = 1e-6;

/// Why the nonlinear check of a gait cannot resolve its displacement, if it cannot: the
/// quadrature of `ẋ0 = v(ε)·ε̇` over a period (eq. 11) sums a first-order part `v(0)·ε̇`
/// whose integral is exactly zero but whose rounding is `~ ε_mach · T · |v(0)| · max|ε̇|
/// ≤ 2πk ε_mach (Σ L_n) max ρ_n` (|v_n(0)| ≤ Σ L_n, |ε̇_n| ≤ 2πk ρ_n/T), while the displacement
/// is second order, `∝ ρ²` (`gait --cost 1e-280` printed 1.6e-157 for a predicted 1.3e-281).
/// Evaluated only when 16 times that floor is below 10⁻⁶ of the predicted displacement.
pub(crate) fn below_rounding(
    predicted: f64,
    moduli: &[f64],
    total_length: f64,
    harmonic: usize,
) -> Option<String> {
    let rho = moduli.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let floor = 16.0 * std::f64::consts::TAU * harmonic as f64 * f64::EPSILON * total_length * rho;
    (floor > 1e-6 * predicted.abs()).then(|| {
        format!(
            "not evaluated: at these amplitudes (max ρ = {rho:e}) the displacement per period (∝ ρ², predicted {predicted:e}) is below 10⁶ times the quadrature's rounding floor (∝ ρ, {floor:e}); the small-deformation prediction is exact to O(ρ³) here"
        )
    })
}

/// The nonlinear check of a gait of harmonic `k` (its history over one sub-period): the
/// displacement per period through eq. (11), or the note saying why it is not evaluated
/// ([`below_rounding`], or the dynamics' error). Shared by the homogeneous and body paths.
pub(crate) fn nonlinear_check(
    crawler: &Crawler,
    history: &Harmonics,
    result: &GaitResult,
    moduli: &[f64],
    total_length: f64,
    k: usize,
) -> (Option<f64>, Option<String>) {
    if let Some(note) = below_rounding(result.displacement_per_period, moduli, total_length, k) {
        return (None, Some(note));
    }
    match period_displacement(crawler, history, 0.0, 1e-12) {
        Ok(d) => (Some(k as f64 * d), None),
        Err(e) => (None, Some(format!("not evaluated: {e}"))),
    }
}

/// Largest N for which the gait's nonlinear displacement is evaluated by default.
const NONLINEAR_CHECK_MAX: usize = 5000;

/// The computation behind the subcommand: its JSON summary and (when `tables`) its CSV tables.
pub fn compute(a: &GaitArgs, src: Option<&Source>, tables: bool) -> Result<Computed> {
    compute_for(a, src, tables, &Want::all())
}

/// [`compute`] of the outputs `want` names (a sweep's `[sweep] outputs`): the nonlinear check
/// of eq. (11) runs only for `nonlinear_displacement_per_period` or `nonlinear_note`, the band
/// only for a `band.*` output, and a periodic crawler asked for nothing but `wavenumber` and
/// `wavenumber_formula` gets them from the closed form ([`periodic_wavenumber`]) when it
/// decides the mode beyond rounding; every output computed has the bits of [`compute`]'s.
/// Outputs that are cheap by-products may still be in the summary.
pub fn compute_for(
    a: &GaitArgs,
    src: Option<&Source>,
    tables: bool,
    want: &Want,
) -> Result<Computed> {
    let (a, body) = resolve(a, src)?;
    let a = a.as_ref();
    if let Some(b) = body {
        return body::run(a, b, src, tables, want)?.into_computed();
    }
    if a.periodic && !tables && want.within(&["wavenumber", "wavenumber_formula"]) {
        check_inputs(a, src, tables, want)?;
        let friction = PModel::new(a.p().0).map_err(|e| Error::invalid(src, "p", e))?;
        if let Some(summary) = periodic_wavenumber(a, friction, want) {
            return Ok(Computed {
                summary,
                tables: vec![],
                files: vec![],
                warnings: vec![],
            });
        }
    }
    run_for(a, src, tables, want)?.into_computed()
}

/// The checks `compute` makes before any work: p, field-samples, the options that do not
/// apply and (unless the sweep checked it for the heaviest point) the memory.
fn check_inputs(a: &GaitArgs, src: Option<&Source>, tables: bool, want: &Want) -> Result<()> {
    PModel::new(a.p().0).map_err(|e| Error::invalid(src, "p", e))?;
    if a.field_samples == 0 {
        return Err(Error::invalid(
            src,
            "field-samples",
            "field-samples must be ≥ 1",
        ));
    }
    if want.memory_checked {
        check_options(a, src)
    } else {
        needs(a, src, tables)?.check()
    }
}

/// The computation behind the subcommand: its typed result and (when `tables`) its CSV
/// tables and the files the other commands read.
pub fn run(a: &GaitArgs, src: Option<&Source>, tables: bool) -> Result<Outcome<GaitResult>> {
    let (a, body) = resolve(a, src)?;
    match body {
        Some(b) => body::run(a.as_ref(), b, src, tables, &Want::all()),
        None => run_for(a.as_ref(), src, tables, &Want::all()),
    }
}

/// The body options of `a` resolved ([`crate::body::resolve`]): the scalar crawler's options
/// (`length` and `p` set, no list; the same bits as the scalar options), or a heterogeneous
/// body.
pub(crate) fn resolve<'a>(
    a: &'a GaitArgs,
    src: Option<&Source>,
) -> Result<(Cow<'a, GaitArgs>, Option<Body>)> {
    if !a.has_body_options() && a.length.is_some() && a.p.is_some() {
        return Ok((Cow::Borrowed(a), None));
    }
    // what the small-deformation theory needs of the exponents, blamed on `ps` (a list of equal
    // values is resolved to the scalar `p`, whose messages would name `p`)
    if !a.ps.is_empty() {
        if let Some(i) = a.ps.iter().position(|p| p.0.is_infinite()) {
            return Err(Error::invalid(
                src,
                "ps",
                format!(
                    "segment {}: p = inf is not allowed in gait: the small-deformation theory needs a finite p on every actuated segment (V grows like p − 1); use a large finite p, or make the segment passive",
                    i + 1
                ),
            ));
        }
        let actuated = (1..=a.segments.max(a.ps.len()))
            .filter(|s| !a.passive.contains(s))
            .map(|s| a.ps.get(s - 1).or(a.ps.first()).map(|p| p.0));
        if a.ps.len() <= a.segments.max(1) && actuated.clone().all(|p| p == Some(1.0)) {
            return Err(Error::invalid(
                src,
                "ps",
                "p = 1 on every actuated segment: V = 0, so no gait moves the body at leading order in the strain (the friction is neutral); choose p ≠ 1 on some actuated segment",
            ));
        }
    }
    let options = crate::body::BodyOptions {
        segments: a.segments,
        length: a.length,
        lengths: &a.lengths,
        mu: None,
        mus: &a.mus,
        p: a.p,
        ps: &a.ps,
        passive: &a.passive,
    };
    match crate::body::resolve(&options, src)? {
        crate::body::Resolved::Scalar { length, p, .. } => {
            let mut s = a.clone();
            s.length = Some(length);
            s.p = Some(p);
            s.lengths.clear();
            s.mus.clear();
            s.ps.clear();
            s.passive.clear();
            Ok((Cow::Owned(s), None))
        }
        crate::body::Resolved::Body(b) => Ok((Cow::Borrowed(a), Some(b))),
    }
}

/// [`run`] of the outputs `want` names (see [`compute_for`]); the typed result's optional
/// parts nobody asked for are left out.
fn run_for(
    a: &GaitArgs,
    src: Option<&Source>,
    tables: bool,
    want: &Want,
) -> Result<Outcome<GaitResult>> {
    check_inputs(a, src, tables, want)?;
    let friction = PModel::new(a.p().0).map_err(|e| Error::invalid(src, "p", e))?;
    let problem = GaitProblem {
        segments: a.segments,
        length: a.length(),
        friction,
        w: a.w,
        period: a.period,
        cost: a.cost,
        a: cost(a.a),
        b: cost(a.b),
    };
    let solver = solver_of(a);
    let gait = if a.periodic {
        #[cfg(test)]
        counters::PERIODIC_GAITS.with(|c| c.set(c.get() + 1));
        periodic_gait(a, friction, src)?
    } else {
        problem.solve_with(solver).map_err(|e| explain(e, src))?
    };
    let band = match a.band {
        Some(k) if a.periodic => {
            return Err(Error::invalid(
                src,
                "band",
                format!(
                    "--band is for the finite crawler (the periodic modes are listed by `mode_eigenvalues` in the library); drop --periodic or --band (K = {k})"
                ),
            ));
        }
        Some(k) if want.under("band") => {
            #[cfg(test)]
            counters::BANDS.with(|c| c.set(c.get() + 1));
            Some(problem.band(k, solver).map_err(|e| explain(e, src))?)
        }
        Some(_) | None => None,
    };
    let n = a.segments;
    let k = gait.harmonic;
    // the left-moving gait is the time reverse of the right-moving one: ϑ_n → −ϑ_n
    let sign = match a.direction {
        DirectionArg::Right => 1.0,
        DirectionArg::Left => -1.0,
    };
    let phases: Vec<f64> = gait
        .phases
        .iter()
        .map(|x| peristalsis_optim::wrap_angle(sign * x))
        .collect();
    let steps: Vec<f64> = gait
        .phase_steps
        .iter()
        .map(|x| peristalsis_optim::wrap_angle(sign * x))
        .collect();
    // the library's fit of the right-moving gait, mirrored exactly for the left-moving one
    let ipd = if sign > 0.0 {
        gait.ipd.clone()
    } else {
        gait.ipd
            .mirrored(&gait.phase_steps)
            .unwrap_or_else(|| peristalsis_optim::ipd_fit(&gait.moduli, &steps))
    };
    let predicted = sign * gait.predicted_displacement;

    let solver_used = if a.periodic {
        SolverUsed::Periodic
    } else if solver.resolve(n) == Solver::Structured {
        SolverUsed::Structured
    } else {
        SolverUsed::Dense
    };
    let mut result = GaitResult {
        command: "gait",
        segments: n,
        length: a.length(),
        p: a.p(),
        lengths: None,
        mus: None,
        ps: None,
        passive: None,
        w: a.w,
        a: a.a,
        b: a.b,
        period: a.period,
        cost: a.cost,
        direction: a.direction,
        eigenvalue: gait.eigen.lambda,
        second_eigenvalue: gait.eigen.second,
        relative_gap: gait.eigen.relative_gap,
        warning: None,
        residual: gait.eigen.residual,
        harmonic: k,
        solver: solver_used,
        periodic: a.periodic,
        wavenumber: None,
        wavenumber_formula: None,
        moduli: None,
        phases: None,
        phase_steps: None,
        ipd: IpdSummary::of(&ipd, !a.summary),
        band: None,
        displacement_per_period: predicted,
        nonlinear_note: None,
        nonlinear_displacement_per_period: None,
    };
    if gait.eigen.relative_gap < NEAR_DEGENERATE && !a.periodic {
        result.warning = Some(format!(
            "near-degenerate optimum: the second-best gait's eigenvalue is only {:.1e} (relative) below the best, so gaits mixing the two are almost equally good (list them with --band K)",
            gait.eigen.relative_gap
        ));
    }
    if a.periodic {
        // the wavenumber is the number of waves along the N segments: 2πk/N per segment
        let steps0 = gait.phase_steps.first().copied().unwrap_or(0.0).abs();
        result.wavenumber = Some((steps0 * n as f64 / TAU).round() as usize);
        result.wavenumber_formula = Some(peristalsis_optim::wavenumber_formula(n, a.length(), a.w));
    }
    if !a.summary {
        result.moduli = Some(gait.moduli.clone());
        result.phases = Some(phases.clone());
        result.phase_steps = Some(steps);
    }
    let mut band_table = None;
    if let Some(b) = &band {
        let lam1 = b.gaits[0].eigen.lambda;
        let last = b.gaits.last().map(|g| g.eigen.lambda).unwrap_or(lam1);
        let signed = |x: &[f64]| -> Vec<f64> {
            x.iter()
                .map(|v| peristalsis_optim::wrap_angle(sign * v))
                .collect()
        };
        result.band = Some(Band {
            eigenvalues: b.gaits.iter().map(|g| g.eigen.lambda).collect(),
            displacements_per_period: b
                .gaits
                .iter()
                .map(|g| sign * g.predicted_displacement)
                .collect(),
            relative_gaps: b
                .gaits
                .iter()
                .map(|g| (lam1 - g.eigen.lambda) / lam1)
                .collect(),
            residuals: b.gaits.iter().map(|g| g.eigen.residual).collect(),
            next_eigenvalue: b.next,
            gap_after: (last - b.next) / lam1,
            moduli: (!a.summary).then(|| b.gaits.iter().map(|g| g.moduli.clone()).collect()),
            phases: (!a.summary).then(|| b.gaits.iter().map(|g| signed(&g.phases)).collect()),
        });
        let mut rows = Vec::new();
        for (r, g) in b.gaits.iter().enumerate() {
            let ph = signed(&g.phases);
            for i in 0..n {
                rows.push(vec![
                    (r + 1) as f64,
                    (i + 1) as f64,
                    g.eigen.lambda,
                    g.moduli[i],
                    ph[i],
                ]);
            }
        }
        band_table = Some(Table {
            header: columns(&["rank", "segment", "eigenvalue", "modulus", "phase"]),
            rows,
        });
    }
    // the same gait through the nonlinear dynamics of eq. (11), when it is admissible
    if !want.any(&["nonlinear_displacement_per_period", "nonlinear_note"]) {
        // nobody reads it
    } else if a.periodic {
        result.nonlinear_note = Some(
            "not evaluated: the nonlinear dynamics (eq. 11) is that of the finite crawler".into(),
        );
    } else if n > NONLINEAR_CHECK_MAX {
        result.nonlinear_note = Some(format!(
            "not evaluated: N > {NONLINEAR_CHECK_MAX} (the time quadrature of eq. 11 costs O(N) per node; use `peristalsis simulate` on gait.csv)"
        ));
    } else {
        #[cfg(test)]
        counters::NONLINEAR_CHECKS.with(|c| c.set(c.get() + 1));
        let sub_period = a.period / k as f64;
        let history = Harmonics::new(gait.moduli.clone(), phases.clone(), sub_period)?;
        let crawler = Crawler::new(n, a.length(), friction, 1.0)?;
        let total_length = n as f64 * a.length();
        let (d, note) = nonlinear_check(&crawler, &history, &result, &gait.moduli, total_length, k);
        (
            result.nonlinear_displacement_per_period,
            result.nonlinear_note,
        ) = (d, note);
    }
    if !tables {
        return Ok(Outcome {
            result,
            tables: vec![],
            files: vec![],
            warnings: vec![],
        });
    }
    let segs = Table {
        header: columns(&[
            "segment",
            "modulus",
            "phase",
            "ipd_modulus",
            "ipd_phase",
            "relative_error",
        ]),
        rows: (0..n)
            .map(|i| {
                let j = (i + 1) as f64;
                vec![
                    j,
                    gait.moduli[i],
                    phases[i],
                    ipd.rho,
                    peristalsis_optim::wrap_angle(j * ipd.step + ipd.theta0),
                    ipd.relative_errors[i],
                ]
            })
            .collect(),
    };
    let mut tables = vec![("gait.csv", segs)];
    if let Some(t) = band_table {
        tables.push(("band.csv", t));
    }
    let chain = Chain {
        segments: n,
        length: a.length(),
        p: a.p(),
        period: a.period,
        harmonic: k,
        moduli: &gait.moduli,
        phases: &phases,
        body: None,
    };
    let mut files = vec![
        ("harmonics.toml", chain.simulate_scenario()),
        ("coefficients.json", chain.coefficients_json()?),
    ];
    if n <= STRAIN_LOG_MAX_SEGMENTS {
        tables.push(("strain_log.csv", chain.strain_log()));
    }
    if a.summary {
        files.sort_by_key(|f| f.0);
        return Ok(Outcome {
            result,
            tables,
            files,
            warnings: vec![],
        });
    }
    // ε*(X, t) = ρ_n sin(2πk t/T + ϑ_n) on segment n, over one period (Figure 7)
    let m = a.field_samples;
    let mut field = Vec::with_capacity((m + 1) * n);
    for jt in 0..=m {
        let t = a.period * jt as f64 / m as f64;
        for i in 0..n {
            let e = gait.moduli[i] * (TAU * k as f64 * t / a.period + phases[i]).sin();
            field.push(vec![
                t,
                (i + 1) as f64,
                i as f64 * a.length(),
                (i + 1) as f64 * a.length(),
                e,
            ]);
        }
    }
    let field = Table {
        header: columns(&["t", "segment", "x_left", "x_right", "strain"]),
        rows: field,
    };
    tables.push(("field.csv", field));
    Ok(Outcome {
        result,
        tables,
        files,
        warnings: vec![],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::c64;

    /// `norm2` is `√Σ|z|²` bit for bit where the squares are representable, and right where
    /// they overflow or underflow (references by hand: √2·10²⁰⁰, 5·10⁻²⁰⁰).
    #[test]
    fn norm2_is_exact_beyond_the_range_of_the_squares() {
        let z = [c64::new(0.3, -1.7), c64::new(2.5, 0.125)];
        let plain = z.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
        assert_eq!(norm2(&z).to_bits(), plain.to_bits());
        let big = norm2(&[c64::new(1e200, 0.0), c64::new(0.0, 1e200)]);
        assert!((big / (std::f64::consts::SQRT_2 * 1e200) - 1.0).abs() <= 4.0 * f64::EPSILON);
        let small = norm2(&[c64::new(3e-200, 4e-200)]);
        assert!((small / 5e-200 - 1.0).abs() <= 4.0 * f64::EPSILON);
        assert_eq!(norm2(&[c64::new(0.0, 0.0)]), 0.0);
    }

    /// The `scenario_wide` finding: a periodic gait at p = 1.528·10²⁰⁹ had an infinite
    /// residual (its entries ~10²⁰⁷ squared). V is linear in p − 1 and G does not depend on p,
    /// so the exact eigenpair's relative residual is rounding-sized at any p.
    #[test]
    fn periodic_residual_is_finite_at_huge_p() {
        let (n, length, w) = (8, 1.0, 10.0);
        for p in [1.528e209, 1e300] {
            let friction = PModel::new(p).unwrap();
            let opt =
                peristalsis_optim::periodic_optimum_with(n, length, friction, w, false).unwrap();
            let k = opt.wavenumber;
            let sgn = opt.mode_eigenvalues[k].signum();
            let theta = TAU * k as f64 / n as f64;
            let e: Vec<c64> = (0..n)
                .map(|j| c64::from_polar(1.0, sgn * theta * j as f64))
                .collect();
            let r = periodic_residual(n, length, friction, w, false, opt.eigenvalue, &e).unwrap();
            assert!(r.is_finite() && r <= 1e-14, "p = {p:e}: residual {r:e}");
        }
    }

    /// The `scenario_wide` finding: a periodic gait at L = w = p = 1.535·10⁻¹⁷⁵ had NaN moduli
    /// (L² underflowed in the mode's cost N L² ĝ_k/(4 sin²(θ/2)) while ĝ_k ~ w/L² did not).
    /// Exact peristalsis has equal moduli; at the smallest length allowed (with w and p far
    /// smaller) they are finite, positive and equal; the finding's length is now refused,
    /// naming `length` (`matrices::MIN_LENGTH`).
    #[test]
    fn periodic_moduli_are_finite_for_tiny_lengths() {
        let solve = |length: f64, tiny: f64| {
            let text = format!(
                "command = \"gait\"\nsegments = 8\nlength = {length:e}\np = {tiny:e}\nw = {tiny:e}\nperiod = 1.0\nperiodic = true\n"
            );
            let src = Source::inline(text);
            let crate::scenario::Scenario::Gait(args) =
                crate::scenario::Scenario::parse(&src).unwrap()
            else {
                unreachable!()
            };
            run(&args, Some(&src), false).map(|o| o.result)
        };
        let r = solve(
            peristalsis_optim::matrices::MIN_LENGTH,
            1.5349999999999997e-175,
        )
        .unwrap();
        let moduli = r.moduli.expect("moduli");
        assert!(
            moduli.iter().all(|m| m.is_finite() && *m > 0.0),
            "{moduli:?}"
        );
        for m in &moduli {
            assert!((m / moduli[0] - 1.0).abs() <= 1e-14);
        }
        let e = solve(1.5349999999999997e-175, 1.5349999999999997e-175)
            .map(|_| ())
            .expect_err("refused")
            .to_string();
        assert!(
            e.contains("key `length`") && e.contains("1.5349999999999997e-175"),
            "{e}"
        );
    }

    /// The periodic residual is computed from the finite crawler's products, so it sees a
    /// wrong eigenvalue or a wrong mode (the Fourier construction cannot check itself).
    #[test]
    fn periodic_residual_sees_a_wrong_eigenpair() {
        let (n, length, w) = (12, 1.0, 1.0);
        let friction = PModel::new(100.0).unwrap();
        let opt = peristalsis_optim::periodic_optimum_with(n, length, friction, w, false).unwrap();
        let k = opt.wavenumber;
        let mode = |k: usize, sgn: f64| -> Vec<c64> {
            let theta = TAU * k as f64 / n as f64;
            (0..n)
                .map(|j| c64::from_polar(1.0, sgn * theta * j as f64))
                .collect()
        };
        let sgn = if opt.mode_eigenvalues[k] > 0.0 {
            1.0
        } else {
            -1.0
        };
        let lambda = opt.eigenvalue;
        let r = |l: f64, e: &[c64]| periodic_residual(n, length, friction, w, false, l, e).unwrap();
        let exact = r(lambda, &mode(k, sgn));
        assert!(exact <= 1e-14, "{exact:e}");
        // a relative error δ in λ gives a residual of order δ (‖Ge‖ ~ ‖V‖_F ‖e‖ / λN here)
        let off = r(lambda * (1.0 + 1e-6), &mode(k, sgn));
        assert!(off > 1e3 * exact && off > 1e-10, "{off:e}");
        // the mirror mode (eigenvalue −λ) and another wavenumber are not eigenvectors at λ
        assert!(r(lambda, &mode(k, -sgn)) > 1e-3);
        assert!(r(lambda, &mode(k % (n / 2) + 1, sgn)) > 1e-3);
    }

    /// `fft_margin` bounds the FFT path's rounding with room: over N = 3..=300 and longer
    /// crawlers up to 10⁴ segments (primes among them), both costs, w from 0 to 10³ and lengths
    /// 0.1 to 10, every mode's `|μ_k|` of the FFT path (`periodic_optimum_with`) lies within a
    /// hundredth of the margin (relative to the optimum) of its closed form. The wavenumber of
    /// `periodic_wavenumber` needs it within half the margin.
    #[test]
    fn the_fft_margin_bounds_the_fft_paths_rounding() {
        use peristalsis_optim::periodic::mode_closed_forms;
        let mut worst: f64 = 0.0;
        let ns: Vec<usize> = (3..=300).chain([512, 1000, 1237, 4096, 10007]).collect();
        for &(length, p) in &[(1.0, 100.0), (0.1, 3.0), (10.0, 0.5)] {
            let friction = PModel::new(p).unwrap();
            for identity in [false, true] {
                for &n in &ns {
                    for &w in &[0.0, 1e-3, 0.37, 10.0, 1e3] {
                        let fft = peristalsis_optim::periodic_optimum_with(
                            n, length, friction, w, identity,
                        )
                        .unwrap();
                        let margin = fft_margin(n, length, w);
                        for k in 1..=n / 2 {
                            let (v, m) = mode_closed_forms(n, length, p, w, identity, k);
                            let dev = ((v / m).abs() - fft.mode_eigenvalues[k].abs()).abs();
                            worst = worst.max(dev / fft.eigenvalue / margin);
                        }
                    }
                }
            }
        }
        assert!(worst < 0.01, "deviation {worst} of the margin");
        eprintln!("FFT path vs closed forms: at most {worst:.1e} of the margin");
    }
}
