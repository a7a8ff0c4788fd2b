//! `peristalsis load-curve`: the displacement per period of a gait against a constant
//! external force, and its stall force. For a prescribed gait eq. (12) is affine in the force,
//! `Δx0(F) = ∫ v·ε̇ dt + F ∫ q dt`, so the curve is a line computed from two integrals
//! (`dynamics::load_line`); the JSON also holds `linearity_check`, the largest difference
//! between that line and an independent quadrature of eq. (12) at the ends of the range.
//!
//! ```
//! use peristalsis::scenario::{Scenario, Source};
//!
//! // IPD peristalsis, N = 10, p = 10 (configs/load_curve.toml)
//! let src = Source::inline(
//!     "command = \"load-curve\"\nsegments = 10\nlength = 1.0\np = 10\namplitude = 0.2\nphase-step = 0.6283185307179586\nperiod = 1.0\npoints = 5\n",
//! );
//! let Scenario::LoadCurve(args) = Scenario::parse(&src)? else { unreachable!() };
//! let r = peristalsis::load_curve::run(&args, Some(&src), false)?.result;
//! // an independent quadrature of eq. (12) at both ends lies on the line
//! assert!(r.linearity_check < 1e-8, "{}", r.linearity_check);
//! // the stall force pushes against the motion, and stops it
//! assert!(r.stall_force * r.free_displacement < 0.0);
//! assert!((r.free_displacement + r.compliance * r.stall_force).abs() <= 1e-12 * r.free_displacement.abs());
//! assert_eq!((r.forces.len(), r.displacements_per_period.len()), (5, 5));
//! # Ok::<(), peristalsis::Error>(())
//! ```

use crate::args::{Format, InterpolationArg, LoadCurveArgs, SimulateArgs};
use crate::limits::Need;
use crate::output::{Computed, Outcome, Table, columns};
use crate::results::LoadCurveResult;
use crate::scenario::{Source, describe};
use crate::want::Want;
use crate::{Error, Result};
use peristalsis_dynamics::{Crawler, DynamicsError, load_line, period_displacement};
use peristalsis_friction::PModel;
use peristalsis_kinematics::{Fourier, StrainHistory};
use serde_json::Value;
use std::path::PathBuf;

mod body;

/// A gait of Fourier coefficients from the JSON summary of `peristalsis optimize` (keys
/// `coefficients` or `eigen_gait_coefficients`, `period`), and the file's JSON (for the body
/// check of [`body::check_recorded`]).
fn from_json(a: &LoadCurveArgs, src: Option<&Source>, path: &PathBuf) -> Result<(Fourier, Value)> {
    let path = match src {
        Some(s) if path.is_relative() => s.base_dir().join(path),
        _ => path.clone(),
    };
    let shown = path.display();
    let text = std::fs::read_to_string(&path).map_err(|e| {
        Error::invalid(
            src,
            "coefficients-json",
            format!("cannot read {shown}: {e}"),
        )
    })?;
    let v: Value = serde_json::from_str(&text).map_err(|e| {
        Error::input(
            format!("{shown}:{}:{}", e.line(), e.column()),
            format!("not valid JSON: {e}"),
        )
    })?;
    let key = if a.eigen_gait {
        "eigen_gait_coefficients"
    } else {
        "coefficients"
    };
    let c = v.get(key).ok_or_else(|| {
        Error::input(&shown, format!("no key `{key}` (expected {{\"{key}\": {{\"cos\": [[..]], \"sin\": [[..]]}}}}, as written by `peristalsis optimize`)"))
    })?;
    let rows = |name: &str| -> Result<Vec<Vec<f64>>> {
        let bad = || {
            Error::input(
                &shown,
                format!(
                    "`{key}.{name}` must be an array of N arrays of K numbers (one row per segment)"
                ),
            )
        };
        c.get(name)
            .and_then(Value::as_array)
            .ok_or_else(bad)?
            .iter()
            .map(|r| {
                r.as_array()
                    .ok_or_else(bad)?
                    .iter()
                    .map(|x| x.as_f64().ok_or_else(bad))
                    .collect()
            })
            .collect()
    };
    // the gait is optimal for the p and the length it was computed at: another is an error
    // (for a body, or a file of a body, every segment's values: `body::check_recorded`)
    let scalar = !a.has_body_options() && v.get("lengths").is_none();
    for (key, given) in [("p", a.p().0), ("length", a.length())] {
        if !scalar {
            break;
        }
        let recorded = match v.get(key) {
            Some(Value::String(t)) if t == "inf" => Some(f64::INFINITY),
            Some(x) => x.as_f64(),
            None => None,
        };
        if let Some(r) = recorded
            && r != given
        {
            return Err(Error::invalid(
                src,
                key,
                format!(
                    "{key} = {given}, but {shown} was computed at {key} = {r}; give {key} = {r} (or recompute the gait at {key} = {given})"
                ),
            ));
        }
    }
    let (cos, sin) = (rows("cos")?, rows("sin")?);
    let n = cos.len();
    if let Some(seg) = a.segments
        && seg != n
    {
        return Err(Error::invalid(
            src,
            "segments",
            format!("segments = {seg}, but {shown} has {n} rows of coefficients"),
        ));
    }
    let period = match (a.period, v.get("period").and_then(Value::as_f64)) {
        (Some(t), _) | (None, Some(t)) => t,
        (None, None) => {
            return Err(Error::invalid(
                src,
                "period",
                format!("the period is required ({shown} has no `period`)"),
            ));
        }
    };
    if !(period.is_finite() && period > 0.0) {
        return Err(Error::invalid(
            src,
            "period",
            format!("period = {period} is not allowed: a finite number > 0"),
        ));
    }
    let fourier = Fourier::new(vec![0.0; n], cos, sin, period)
        .map_err(|e| Error::input(&shown, format!("`{key}`: {e}")))?;
    Ok((fourier, v))
}

/// The options of `simulate` that describe the gait and the body of `a` (`period` the gait's).
fn simulate_args(a: &LoadCurveArgs, period: f64) -> SimulateArgs {
    SimulateArgs {
        command: None,
        segments: a.segments,
        length: a.length,
        p: a.p,
        lengths: a.lengths.clone(),
        mus: a.mus.clone(),
        ps: a.ps.clone(),
        passive: a.passive.clone(),
        amplitude: a.amplitude,
        phase_step: a.phase_step,
        amplitudes: Vec::new(),
        phases: Vec::new(),
        means: Vec::new(),
        period,
        periods: 1,
        force: 0.0,
        mu: a.mu,
        gait_csv: a.gait_csv.clone(),
        interpolation: a.interpolation,
        rtol: 1e-10,
        samples_per_period: 1,
        nodes: false,
        format: Format::Table,
        out: None,
    }
}

/// The gait: Fourier coefficients from a JSON file (with the file's JSON), or what `simulate`
/// accepts.
fn history(
    a: &LoadCurveArgs,
    src: Option<&Source>,
) -> Result<(Box<dyn StrainHistory>, Option<Value>)> {
    if a.eigen_gait && a.coefficients_json.is_none() {
        return Err(Error::invalid(
            src,
            "eigen-gait",
            "eigen-gait picks the eigen gait of a coefficients-json file; give coefficients-json or drop eigen-gait",
        ));
    }
    if a.interpolation.is_some() && a.gait_csv.is_none() {
        return Err(Error::invalid(
            src,
            "interpolation",
            "interpolation applies to a strain log only; give gait-csv or drop interpolation",
        ));
    }
    if let Some(path) = &a.coefficients_json {
        if a.gait_csv.is_some() || a.amplitude.is_some() || a.phase_step.is_some() {
            return Err(Error::invalid(
                src,
                "coefficients-json",
                "coefficients-json replaces amplitude, phase-step and gait-csv; give one gait",
            ));
        }
        let (fourier, v) = from_json(a, src, path)?;
        return Ok((Box::new(fourier), Some(v)));
    }
    let period = a
        .period
        .ok_or_else(|| Error::invalid(src, "period", "the period of the gait is required"))?;
    let sim = simulate_args(a, period);
    Ok((crate::simulate::history(&sim, src)?, None))
}

/// The option the exponents came from.
fn p_key(a: &LoadCurveArgs) -> &'static str {
    if a.ps.is_empty() { "p" } else { "ps" }
}

fn explain(e: DynamicsError, a: &LoadCurveArgs, src: Option<&Source>) -> Error {
    let gait = if a.coefficients_json.is_some() {
        "coefficients-json"
    } else if a.gait_csv.is_some() {
        "gait-csv"
    } else {
        "amplitude"
    };
    match e {
        DynamicsError::FreeSlip { .. } => Error::invalid(
            src,
            p_key(a),
            "p = ∞ and at some time no segment is contracted: nothing resists a force then (free slip), so the load curve is not defined",
        ),
        DynamicsError::Kinematics(k) => Error::invalid(src, gait, format!("{k}")),
        e @ DynamicsError::PassiveStrain { .. } => {
            Error::invalid(src, gait, format!("{e} ({})", describe(src, "passive")))
        }
        other => crate::wave::explain(other, src),
    }
}

/// The memory of a load curve: O(N) per evaluation of eq. (11)–(12), and the forces.
pub fn needs(a: &LoadCurveArgs, src: Option<&Source>) -> Result<Need> {
    use crate::limits::{PER_FORCE, SIMULATE_PER_SEGMENT};
    let mut need = Need::new().add(
        describe(src, "points"),
        format!("points = {}", a.points),
        "the forces and displacements, their JSON and table",
        a.points as f64 * PER_FORCE,
    );
    if let Some(n) = a.segments {
        need = need.add(
            describe(src, "segments"),
            format!("segments = {n}"),
            "the strains and the quadrature's vectors",
            n as f64 * SIMULATE_PER_SEGMENT,
        );
    }
    Ok(need)
}

/// The computation behind the subcommand: its JSON summary and the CSV of the curve.
pub fn compute(a: &LoadCurveArgs, src: Option<&Source>, tables: bool) -> Result<Computed> {
    run(a, src, tables)?.into_computed()
}

/// [`compute`] of the outputs `want` names (a sweep's `[sweep] outputs`): the two
/// independent quadratures of eq. (12) behind `linearity_check` run only when it is wanted
/// (otherwise it is absent from the summary); every output computed has the bits of
/// [`compute`]'s.
pub fn compute_for(
    a: &LoadCurveArgs,
    src: Option<&Source>,
    tables: bool,
    want: &Want,
) -> Result<Computed> {
    let check = tables || want.wants("linearity_check");
    let mut c = run_for(a, src, check)?.into_computed()?;
    if !check {
        c.summary.remove("linearity_check");
    }
    Ok(c)
}

/// The computation behind the subcommand: its typed result and the CSV of the curve.
pub fn run(
    a: &LoadCurveArgs,
    src: Option<&Source>,
    _tables: bool,
) -> Result<Outcome<LoadCurveResult>> {
    run_for(a, src, true)
}

/// [`run`], with the linearity check only when `check` (NaN otherwise: [`compute_for`]
/// removes it).
fn run_for(
    a: &LoadCurveArgs,
    src: Option<&Source>,
    check: bool,
) -> Result<Outcome<LoadCurveResult>> {
    if let Some(p) = a.p {
        PModel::new(p.0).map_err(|e| Error::invalid(src, "p", format!("{e}")))?;
    }
    if a.points < 2 {
        return Err(Error::invalid(
            src,
            "points",
            format!("points = {} is not allowed: at least 2 forces", a.points),
        ));
    }
    needs(a, src)?.check()?;
    let (mut history, recorded) = history(a, src)?;
    let n = history.segments();
    if a.segments.is_none() {
        // the gait's file set N: the estimate again, now with it
        needs(
            &LoadCurveArgs {
                segments: Some(n),
                ..a.clone()
            },
            src,
        )?
        .check()?;
    }
    // the body of the options for the gait's N (the scalar crawler's options for equal values)
    let sim = simulate_args(a, history.period());
    let (resolved, body) = crate::simulate::resolve(&sim, n, src)?;
    if let Some(v) = &recorded {
        body::check_recorded(a, v, &resolved, body.as_ref(), src)?;
    }
    let crawler = match &body {
        None => {
            let friction = PModel::new(resolved.p().0)
                .map_err(|e| Error::invalid(src, "p", format!("{e}")))?;
            Crawler::new(n, resolved.length(), friction, resolved.mu)
                .map_err(|e| crate::wave::explain(e, src))?
        }
        Some(b) => {
            if let Some(h) = crate::simulate::passive_history(&sim, b, src)? {
                history = Box::new(h);
            }
            Crawler::with_body(b.clone())
        }
    };
    let line = load_line(&crawler, history.as_ref(), 1e-12).map_err(|e| explain(e, a, src))?;
    let stall = line.stall_force().ok_or_else(|| {
        Error::invalid(src, p_key(a), "p = ∞ with a contracted, perfectly gripping segment at all times: ∫ q dt = 0, no finite force stops this gait")
    })?;
    let reach = 1.25 * stall;
    let (lo, hi) = if reach != 0.0 {
        (reach.min(0.0), reach.max(0.0))
    } else {
        (-1.0, 1.0)
    };
    let lo = a.force_min.unwrap_or(lo);
    let hi = a.force_max.unwrap_or(hi);
    for (key, v) in [("force-min", lo), ("force-max", hi)] {
        if !v.is_finite() {
            return Err(Error::invalid(
                src,
                key,
                format!("{key} = {v} is not a finite number"),
            ));
        }
    }
    if !(lo < hi) {
        return Err(Error::invalid(
            src,
            "force-min",
            format!("force-min = {lo} must be below force-max = {hi}"),
        ));
    }
    let forces: Vec<f64> = (0..a.points)
        .map(|j| {
            let s = j as f64 / (a.points - 1) as f64;
            // both ends exact
            if j + 1 == a.points {
                hi
            } else {
                lo + (hi - lo) * s
            }
        })
        .collect();
    let displacements: Vec<f64> = forces.iter().map(|&f| line.displacement(f)).collect();
    // an independent quadrature of eq. (12) at both ends: the curve is a line
    let scale = displacements
        .iter()
        .fold(line.free_displacement.abs(), |m, d| m.max(d.abs()))
        .max(f64::MIN_POSITIVE);
    let mut linearity = if check { 0.0f64 } else { f64::NAN };
    #[cfg(test)]
    if check {
        counters::LINEARITY_CHECKS.with(|c| c.set(c.get() + 1));
    }
    let ends = [
        (&lo, &displacements[0]),
        (&hi, &displacements[a.points - 1]),
    ];
    for (&f, &d) in ends.into_iter().filter(|_| check) {
        let q = period_displacement(&crawler, history.as_ref(), f, 1e-12)
            .map_err(|e| explain(e, a, src))?;
        linearity = linearity.max((q - d).abs() / scale);
    }
    let table = Table {
        header: columns(&["force", "displacement_per_period"]),
        rows: forces
            .iter()
            .zip(&displacements)
            .map(|(f, d)| vec![*f, *d])
            .collect(),
    };
    let (lengths, mus, ps, passive) = match &body {
        Some(b) => {
            let (l, m, p, s) = crate::body::arrays(b);
            (Some(l), Some(m), Some(p), Some(s))
        }
        None => (None, None, None, None),
    };
    let coefficients = a.coefficients_json.is_some();
    let result = LoadCurveResult {
        command: "load-curve",
        segments: n,
        length: resolved.length(),
        p: resolved.p(),
        lengths,
        mus,
        ps,
        passive,
        mu: resolved.mu,
        amplitude: a.amplitude,
        phase_step: a.phase_step,
        gait_csv: a.gait_csv.as_ref().map(|p| p.display().to_string()),
        interpolation: a
            .gait_csv
            .as_ref()
            .map(|_| a.interpolation.unwrap_or(InterpolationArg::Cubic)),
        coefficients_json: a
            .coefficients_json
            .as_ref()
            .map(|p| p.display().to_string()),
        eigen_gait: coefficients.then_some(a.eigen_gait),
        period: history.period(),
        free_displacement: line.free_displacement,
        // the key every computation shares: here without load
        displacement_per_period: line.free_displacement,
        compliance: line.compliance,
        stall_force: stall,
        force_min: lo,
        force_max: hi,
        points: a.points,
        linearity_check: linearity,
        forces,
        displacements_per_period: displacements,
    };
    Ok(Outcome {
        result,
        tables: vec![("load_curve.csv", table)],
        files: vec![],
        warnings: vec![],
    })
}

/// How often the parts a selection of outputs may skip ran on this thread (tests only).
#[cfg(test)]
pub(crate) mod counters {
    use std::cell::Cell;
    thread_local! {
        pub(crate) static LINEARITY_CHECKS: Cell<usize> = const { Cell::new(0) };
    }
}
