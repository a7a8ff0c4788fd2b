//! `peristalsis simulate`: the N-segment crawler of section 2.2.
//!
//! ```
//! use peristalsis::results::{Direction, WaveDirection};
//! use peristalsis::scenario::{Scenario, Source};
//!
//! // IPD peristalsis ε_n = ρ sin(2πt/T + nΔφ), N = 10, Δφ = 2π/10, p = 100, three periods
//! let src = Source::inline(
//!     "command = \"simulate\"\nsegments = 10\nlength = 1.0\np = 100\namplitude = 0.1\nphase-step = 0.6283185307179586\nperiod = 1.0\nperiods = 3\n",
//! );
//! let Scenario::Simulate(args) = Scenario::parse(&src)? else { unreachable!() };
//! let r = peristalsis::simulate::run(&args, Some(&src), false)?.result;
//! // the ODE integrator against the independent quadrature of eq. (12)
//! let (ode, quad) = (r.displacement_per_period, r.quadrature_displacement_per_period);
//! assert!((ode - quad).abs() <= 1e-6 * quad.abs());
//! assert_eq!(r.displacement, 3.0 * ode);
//! // the wave runs toward segment 1 and, at p > 1, the body the other way (retrograde)
//! assert_eq!(r.wave_direction, Some(WaveDirection::Left));
//! assert_eq!(r.direction, Some(Direction::Retrograde));
//! assert!(ode > 0.0);
//! # Ok::<(), peristalsis::Error>(())
//! ```

use crate::args::{InterpolationArg, SimulateArgs};
use crate::limits::Need;
use crate::output::{Computed, Outcome, Table, columns};
use crate::results::{Direction, SimulateResult, WaveDirection};
use crate::scenario::{Source, describe};
use crate::want::Want;
use crate::wave::explain;
use crate::{Error, Result};
use peristalsis_dynamics::{
    Body, Crawler, DynamicsError, SimulationOptions, Trajectory, period_displacement, simulate,
};
use peristalsis_friction::PModel;
use peristalsis_kinematics::{Harmonics, Interpolation, KinematicsError, StrainHistory, Tabulated};
use std::borrow::Cow;
use std::f64::consts::TAU;

/// The strain history of a simulate scenario: IPD peristalsis from `amplitude` and
/// `phase-step`, or the strain log of `gait-csv` (resolved against the scenario's directory),
/// interpolated periodically with `period`. Errors name the option or key.
pub fn history(a: &SimulateArgs, src: Option<&Source>) -> Result<Box<dyn StrainHistory>> {
    if !(a.period.is_finite() && a.period > 0.0) {
        return Err(Error::invalid(
            src,
            "period",
            format!("period = {} is not allowed: a finite number > 0", a.period),
        ));
    }
    if a.period < crate::limits::SIMULATE_MIN_PERIOD {
        return Err(Error::invalid(
            src,
            "period",
            format!(
                "period = {:e} is too small for the ODE integrator, whose smallest step is 2.2e-16 in the period's time unit; the limit is period ≥ {:e} (without a force the motion per period does not depend on the period: give it in a larger unit)",
                a.period,
                crate::limits::SIMULATE_MIN_PERIOD
            ),
        ));
    }
    if a.period > crate::limits::SIMULATE_MAX_PERIOD {
        return Err(Error::invalid(
            src,
            "period",
            format!(
                "period = {:e} is too large: the times of the trajectory (up to periods · period) and the integrator's steps must stay inside f64; the limit is period ≤ {:e} (without a force the motion per period does not depend on the period: give it in a smaller unit)",
                a.period,
                crate::limits::SIMULATE_MAX_PERIOD
            ),
        ));
    }
    if a.gait_csv.is_none() && a.interpolation.is_some() {
        return Err(Error::invalid(
            src,
            "interpolation",
            "interpolation applies to a strain log only; give gait-csv or drop interpolation",
        ));
    }
    let history: Box<dyn StrainHistory> = match &a.gait_csv {
        Some(path) => {
            if a.amplitude.is_some() || a.phase_step.is_some() {
                return Err(Error::invalid(
                    src,
                    "gait-csv",
                    "gait-csv replaces amplitude and phase-step; give one or the other",
                ));
            }
            let path = match src {
                Some(s) if path.is_relative() => s.base_dir().join(path),
                _ => path.clone(),
            };
            let log = crate::gait_csv::read(&path)?;
            let n = log.rows[0].len();
            if let Some(seg) = a.segments
                && seg != n
            {
                return Err(Error::invalid(
                    src,
                    "segments",
                    format!(
                        "segments = {seg}, but {} has {n} strain columns",
                        path.display()
                    ),
                ));
            }
            let interp = match a.interpolation.unwrap_or(InterpolationArg::Cubic) {
                InterpolationArg::Linear => Interpolation::Linear,
                InterpolationArg::Cubic => Interpolation::CubicSpline,
            };
            let lines = log.lines.clone();
            Box::new(
                Tabulated::new(log.times, log.rows, a.period, interp).map_err(|e| match e {
                    KinematicsError::BadTable { row, reason } => Error::input(
                        format!(
                            "{}:{}",
                            path.display(),
                            lines.get(row).copied().unwrap_or(0)
                        ),
                        reason,
                    ),
                    other => Error::input(path.display(), other),
                })?,
            )
        }
        None if !a.amplitudes.is_empty() || !a.phases.is_empty() || !a.means.is_empty() => {
            Box::new(per_segment_harmonics(a, src)?)
        }
        None => {
            let n = a.segments.ok_or_else(|| {
                Error::invalid(
                    src,
                    "segments",
                    "the number of segments is required (an integer N ≥ 1)",
                )
            })?;
            if n == 0 {
                return Err(Error::invalid(
                    src,
                    "segments",
                    "segments = 0 is not allowed: an integer N ≥ 1",
                ));
            }
            let amp = a
                .amplitude
                .ok_or_else(|| Error::invalid(src, "amplitude", "amplitude is required"))?;
            let dphi = a
                .phase_step
                .ok_or_else(|| Error::invalid(src, "phase-step", "phase-step is required"))?;
            if !amp.is_finite() {
                return Err(Error::invalid(
                    src,
                    "amplitude",
                    format!("amplitude = {amp} is not a finite number"),
                ));
            }
            Box::new(
                Harmonics::peristalsis(n, amp, dphi, a.period)
                    .map_err(|e| explain(e.into(), src))?,
            )
        }
    };
    let n = history.segments();
    if a.p().0.is_infinite() || a.ps.iter().any(|p| p.0.is_infinite()) {
        let key = if a.gait_csv.is_some() {
            "gait-csv"
        } else if !a.amplitudes.is_empty() {
            "amplitudes"
        } else {
            "segments"
        };
        crate::limits::cap(
            &describe(src, key),
            "segments",
            n,
            crate::limits::GRIP_MAX_SEGMENTS,
            "at p = inf the exact envelope of the gripping segments costs O(N²) (about 15 s at N = 10⁴ for IPD peristalsis, whose lowest segment changes N times a period)",
        )?;
    }
    Ok(history)
}

/// `ε_n = m_n + A_n sin(2πt/T + φ_n)` from `amplitudes`, `phases` and `means` (N from the
/// lists); every list has N finite entries, and `segments`, if given, agrees.
fn per_segment_harmonics(a: &SimulateArgs, src: Option<&Source>) -> Result<Harmonics> {
    if a.amplitude.is_some() || a.phase_step.is_some() {
        let key = if a.amplitude.is_some() {
            "amplitude"
        } else {
            "phase-step"
        };
        return Err(Error::invalid(
            src,
            key,
            "amplitudes/phases give per-segment harmonics and replace amplitude and phase-step; give one or the other",
        ));
    }
    let n = a.amplitudes.len();
    if n == 0 {
        return Err(Error::invalid(
            src,
            "amplitudes",
            "phases/means need the amplitudes A_1..A_N of the same segments",
        ));
    }
    if let Some(seg) = a.segments
        && seg != n
    {
        return Err(Error::invalid(
            src,
            "segments",
            format!("segments = {seg}, but amplitudes has {n} entries"),
        ));
    }
    let means = if a.means.is_empty() {
        vec![0.0; n]
    } else {
        a.means.clone()
    };
    for (key, list) in [
        ("amplitudes", &a.amplitudes),
        ("phases", &a.phases),
        ("means", &means),
    ] {
        if list.len() != n {
            return Err(Error::invalid(
                src,
                key,
                format!(
                    "{key} has {} entries, amplitudes has {n}: one per segment",
                    list.len()
                ),
            ));
        }
        if let Some(k) = list.iter().position(|x| !x.is_finite()) {
            return Err(Error::invalid(
                src,
                key,
                format!(
                    "{key}[{}] (segment {}) = {} is not a finite number",
                    k + 1,
                    k + 1,
                    list[k]
                ),
            ));
        }
    }
    Harmonics::with_mean(means, a.amplitudes.clone(), a.phases.clone(), a.period)
        .map_err(|e| explain(e.into(), src))
}

/// The computation behind the subcommand: its JSON summary and (when `tables`) its CSV tables.
pub fn compute(a: &SimulateArgs, src: Option<&Source>, tables: bool) -> Result<Computed> {
    run(a, src, tables)?.into_computed()
}

/// The outputs only the ODE integration gives.
const INTEGRATED: [&str; 5] = [
    "displacement",
    "displacement_per_period",
    "mean_velocity",
    "steps_per_period",
    "direction",
];
/// The outputs that need the independent quadrature of eq. (12) (`direction` compares the
/// integrator's value with the quadrature's to call a displacement zero).
const QUADRATURE: [&str; 2] = ["quadrature_displacement_per_period", "direction"];

/// [`compute`] of the outputs `want` names (a sweep's `[sweep] outputs`): the ODE integration
/// runs only for one of its outputs (`displacement`, `displacement_per_period`,
/// `mean_velocity`, `steps_per_period`, `direction`), the quadrature of eq. (12) only for
/// `quadrature_displacement_per_period` or `direction`; the outputs skipped are absent from the
/// summary, and every output computed has the bits of [`compute`]'s.
pub fn compute_for(
    a: &SimulateArgs,
    src: Option<&Source>,
    tables: bool,
    want: &Want,
) -> Result<Computed> {
    let integrate = tables || want.any(&INTEGRATED);
    let quadrature = tables || want.any(&QUADRATURE);
    let mut c = run_for(a, src, tables, integrate, quadrature)?.into_computed()?;
    let skipped = (!integrate)
        .then_some(&INTEGRATED[..])
        .into_iter()
        .chain((!quadrature).then_some(&QUADRATURE[..]))
        .flatten();
    for key in skipped {
        c.summary.remove(*key);
    }
    Ok(c)
}

/// The computation behind the subcommand: its typed result and (when `tables`) the
/// trajectory of every period.
pub fn run(
    a: &SimulateArgs,
    src: Option<&Source>,
    tables: bool,
) -> Result<Outcome<SimulateResult>> {
    run_for(a, src, tables, true, true)
}

/// [`run`], integrating the ODE only when `integrate` and evaluating the quadrature of eq. (12)
/// only when `quadrature` (the result's fields of a part skipped are NaN: [`compute_for`]
/// removes them).
fn run_for(
    a: &SimulateArgs,
    src: Option<&Source>,
    tables: bool,
    integrate: bool,
    quadrature: bool,
) -> Result<Outcome<SimulateResult>> {
    needs(a, src, tables)?.check()?;
    if a.nodes && !tables {
        return Err(Error::invalid(
            src,
            "nodes",
            "nodes applies to the written trajectory only (nodes.csv beside trajectory.csv): give out, the directory to write it to",
        ));
    }
    let mut history = history(a, src)?;
    let n = history.segments();
    let (resolved, body) = resolve(a, n, src)?;
    let a = resolved.as_ref();
    let crawler = match &body {
        None => {
            let friction = PModel::new(a.p().0).map_err(|e| Error::invalid(src, "p", e))?;
            Crawler::new(n, a.length(), friction, a.mu).map_err(|e| explain(e, src))?
        }
        Some(b) => {
            if let Some(h) = passive_history(a, b, src)? {
                history = Box::new(h);
            }
            Crawler::with_body(b.clone())
        }
    };
    let opts = SimulationOptions {
        rtol: a.rtol,
        samples_per_period: a.samples_per_period,
        ..Default::default()
    };
    let on_history = |e: DynamicsError| match e {
        DynamicsError::Kinematics(KinematicsError::Inadmissible { .. }) => {
            let key = if a.gait_csv.is_some() {
                "gait-csv"
            } else if !a.amplitudes.is_empty() {
                "amplitudes"
            } else {
                "amplitude"
            };
            Error::invalid(src, key, e)
        }
        DynamicsError::PassiveStrain { .. } => {
            let key = if a.gait_csv.is_some() {
                "gait-csv"
            } else {
                "passive"
            };
            Error::invalid(src, key, e)
        }
        DynamicsError::Integrator(_) => Error::numerical(format!(
            "{e}; the integrator could not follow this history at rtol = {} ({}) and period = {} ({})",
            a.rtol,
            describe(src, "rtol"),
            a.period,
            describe(src, "period")
        )),
        other => explain(other, src),
    };
    // x0(t + kT) = x0(t) + kΔx0: without tables one period gives every number of the summary
    // (the library's `displacement` is `periods · Δx0`, formed the same way below)
    let simulated = if tables { a.periods } else { a.periods.min(1) };
    let mut traj = if integrate {
        #[cfg(test)]
        counters::INTEGRATIONS.with(|c| c.set(c.get() + 1));
        simulate(&crawler, history.as_ref(), a.force, simulated, &opts).map_err(on_history)?
    } else {
        // the integration's numbers are not wanted: NaN, removed by `compute_for`
        Trajectory {
            times: vec![],
            x0: vec![],
            velocity: vec![],
            body_length: vec![],
            displacement: f64::NAN,
            displacement_per_period: f64::NAN,
            periods: 0,
            period: a.period,
            steps: 0,
        }
    };
    traj.displacement = a.periods as f64 * traj.displacement_per_period;
    let check = if quadrature {
        #[cfg(test)]
        counters::QUADRATURES.with(|c| c.set(c.get() + 1));
        period_displacement(&crawler, history.as_ref(), a.force, 1e-13).map_err(on_history)?
    } else {
        f64::NAN
    };
    // the integrator's attainable accuracy: its absolute tolerance rtol · L · N · max|ε| (the
    // library's default atol); below it the two values agree and a displacement is zero
    let floor = a.rtol * natural_scale(history.as_ref(), a.length());
    let diff = (traj.displacement_per_period - check).abs();
    let rel_diff = diff / check.abs().max(1e-300);
    let mut warnings = Vec::new();
    if integrate && quadrature && rel_diff > 1e4 * a.rtol && diff > floor {
        warnings.push(format!(
            "the integrator's displacement per period {} and the quadrature's {check} differ by {rel_diff:.1e} (relative); tighten --rtol",
            traj.displacement_per_period
        ));
    }

    let mut result = SimulateResult {
        command: "simulate",
        segments: n,
        length: a.length(),
        p: a.p(),
        lengths: None,
        mus: None,
        ps: None,
        passive: None,
        gait_csv: None,
        interpolation: None,
        amplitude: None,
        phase_step: None,
        wave_direction: None,
        direction: None,
        amplitudes: None,
        phases: None,
        means: None,
        period: a.period,
        periods: a.periods,
        force: a.force,
        mu: a.mu,
        rtol: a.rtol,
        displacement: traj.displacement,
        displacement_per_period: traj.displacement_per_period,
        mean_velocity: traj.displacement_per_period / a.period,
        steps_per_period: traj.steps,
        quadrature_displacement_per_period: check,
    };
    match (&a.gait_csv, a.amplitude, a.phase_step) {
        (Some(path), _, _) => {
            result.gait_csv = Some(path.display().to_string());
            result.interpolation = Some(a.interpolation.unwrap_or(InterpolationArg::Cubic));
        }
        (None, Some(amp), Some(dphi)) => {
            result.amplitude = Some(amp);
            result.phase_step = Some(dphi);
            // ε_n = ρ sin(ωt + nΔφ): crests move toward lower n when sin Δφ > 0
            let sd = dphi.rem_euclid(TAU).sin();
            let wave = if sd.abs() < 1e-12 || amp == 0.0 {
                0.0
            } else {
                -sd
            };
            result.wave_direction = Some(if wave > 0.0 {
                WaveDirection::Right
            } else if wave < 0.0 {
                WaveDirection::Left
            } else {
                WaveDirection::Standing
            });
            if wave != 0.0 && integrate {
                let scale = amp.abs() * a.length() * n as f64;
                // zero to attainable accuracy: within the integrator's tolerance of 0, or no
                // farther from 0 than from the quadrature's value (e.g. on either side of 0)
                let dpp = traj.displacement_per_period;
                result.direction = Some(if dpp.abs() <= floor.max(diff) {
                    Direction::Still
                } else {
                    crate::wave::direction(dpp, wave, scale)
                });
            }
        }
        _ if !a.amplitudes.is_empty() => {
            result.amplitudes = Some(a.amplitudes.clone());
            result.phases = Some(a.phases.clone());
            if !a.means.is_empty() {
                result.means = Some(a.means.clone());
            }
        }
        _ => {}
    }
    if let Some(b) = &body {
        let (lengths, mus, ps, passive) = crate::body::arrays(b);
        result.lengths = Some(lengths);
        result.mus = Some(mus);
        result.ps = Some(ps);
        result.passive = Some(passive);
    }
    if !tables {
        return Ok(Outcome {
            result,
            tables: vec![],
            files: vec![],
            warnings,
        });
    }
    let table = Table {
        header: columns(&["t", "x0", "xN", "velocity"]),
        rows: (0..traj.times.len())
            .map(|i| {
                vec![
                    traj.times[i],
                    traj.x0[i],
                    traj.x0[i] + traj.body_length[i],
                    traj.velocity[i],
                ]
            })
            .collect(),
    };
    let mut tables = vec![("trajectory.csv", table)];
    if a.nodes {
        let lengths = body.as_ref().map(|b| b.lengths());
        tables.push((
            "nodes.csv",
            nodes(a, lengths, src, history.as_ref(), &traj)?,
        ));
    }
    Ok(Outcome {
        result,
        tables,
        files: vec![],
        warnings,
    })
}

/// The body options of `a` for `n` segments resolved ([`crate::body::resolve`]): the scalar
/// crawler's options (`length`, `p`, `mu` set, no list: the bits of the scalar options), or a
/// heterogeneous body with `length` its mean length and `p` its largest actuated exponent.
pub(crate) fn resolve<'a>(
    a: &'a SimulateArgs,
    n: usize,
    src: Option<&Source>,
) -> Result<(Cow<'a, SimulateArgs>, Option<Body>)> {
    if !a.has_body_options() && a.length.is_some() && a.p.is_some() {
        return Ok((Cow::Borrowed(a), None));
    }
    let options = crate::body::BodyOptions {
        segments: n,
        length: a.length,
        lengths: &a.lengths,
        mu: Some(a.mu),
        mus: &a.mus,
        p: a.p,
        ps: &a.ps,
        passive: &a.passive,
    };
    let mut s = a.clone();
    match crate::body::resolve(&options, src)? {
        crate::body::Resolved::Scalar { length, p, mu } => {
            s.length = Some(length);
            s.p = Some(p);
            s.mu = mu;
            s.lengths.clear();
            s.mus.clear();
            s.ps.clear();
            s.passive.clear();
            Ok((Cow::Owned(s), None))
        }
        crate::body::Resolved::Body(b) => {
            s.length = Some(crate::body::mean_length(&b));
            s.p = Some(crate::body::representative_p(&b));
            Ok((Cow::Owned(s), Some(b)))
        }
    }
}

/// The history of a body with passive segments: per-segment harmonics must give a passive
/// segment amplitude and mean 0 (refused otherwise, naming the segment); IPD peristalsis
/// (`amplitude`, `phase-step`) drives the actuated segments only (`ε_n = 0` on passive ones,
/// the others' phases `nΔφ` unchanged). `None`: the history stands (a strain log is checked
/// by the dynamics, which names the passive segment it strains).
pub(crate) fn passive_history(
    a: &SimulateArgs,
    b: &Body,
    src: Option<&Source>,
) -> Result<Option<Harmonics>> {
    if !b.has_passive() {
        return Ok(None);
    }
    if !a.amplitudes.is_empty() {
        for s in b.passive_segments() {
            for (key, list) in [("amplitudes", &a.amplitudes), ("means", &a.means)] {
                if let Some(&v) = list.get(s - 1)
                    && v != 0.0
                {
                    return Err(Error::invalid(
                        src,
                        key,
                        format!(
                            "segment {s} is passive ({}) but has {key} entry {v}: a passive segment's strain is identically 0; give 0",
                            describe(src, "passive")
                        ),
                    ));
                }
            }
        }
        return Ok(None);
    }
    match (a.gait_csv.is_none(), a.amplitude, a.phase_step) {
        (true, Some(amp), Some(dphi)) => {
            let n = b.segments();
            let moduli = (0..n)
                .map(|i| if b.is_passive(i) { 0.0 } else { amp })
                .collect();
            let phases = (1..=n).map(|k| k as f64 * dphi).collect();
            Harmonics::new(moduli, phases, a.period)
                .map(Some)
                .map_err(|e| explain(e.into(), src))
        }
        _ => Ok(None),
    }
}

/// Bytes per cell of `nodes.csv` (the f64 and its text).
const PER_NODE_CELL: f64 = 40.0;

/// `nodes.csv`: `t, x0, x1, …, xN` at the trajectory's times, `x_k = x_0 + L·Σ_{n≤k}(1 + ε_n(t))`
/// (eq. 9, the body's nodes from its left end; the sum in the order of the trajectory's
/// `xN = x_0 + L·Σ_n(1 + ε_n)`, so the last column is its `xN` to the bit).
fn nodes(
    a: &SimulateArgs,
    lengths: Option<&[f64]>,
    src: Option<&Source>,
    history: &dyn StrainHistory,
    traj: &peristalsis_dynamics::Trajectory,
) -> Result<Table> {
    let n = history.segments();
    let cells = traj.times.len() as f64 * (n + 2) as f64;
    Need::new()
        .add(
            describe(src, "nodes"),
            format!("nodes = true with {n} segments"),
            format!("{} rows of {} node positions", traj.times.len(), n + 1),
            cells * PER_NODE_CELL,
        )
        .check()?;
    let mut header = vec!["t".to_owned()];
    header.extend((0..=n).map(|k| format!("x{k}")));
    let (mut strain, mut rate) = (vec![0.0; n], vec![0.0; n]);
    let rows = traj
        .times
        .iter()
        .zip(&traj.x0)
        .map(|(&t, &x0)| {
            history.eval(t, &mut strain, &mut rate);
            let mut row = Vec::with_capacity(n + 2);
            row.push(t);
            row.push(x0);
            let mut sum = 0.0;
            match lengths {
                None => {
                    for e in &strain {
                        sum += 1.0 + e;
                        row.push(x0 + a.length() * sum);
                    }
                }
                // a heterogeneous body: x_k = x_0 + Σ_{n≤k} L_n (1 + ε_n)
                Some(l) => {
                    for (e, l) in strain.iter().zip(l) {
                        sum += l * (1.0 + e);
                        row.push(x0 + sum);
                    }
                }
            }
            row
        })
        .collect();
    Ok(Table { header, rows })
}

/// `L · N · max |ε|` over 64 times of a period (at least `L · N · 10⁻⁶`): the natural scale of
/// `x0`, by which the library sets the integrator's absolute tolerance (`rtol` times this).
fn natural_scale(history: &dyn StrainHistory, length: f64) -> f64 {
    let n = history.segments();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut amp: f64 = 0.0;
    for j in 0..64 {
        history.eval(j as f64 * history.period() / 64.0, &mut e, &mut r);
        amp = e.iter().fold(amp, |m, x| m.max(x.abs()));
    }
    length * n as f64 * amp.max(1e-6)
}

/// The memory a simulation needs (checked before anything is allocated): O(N) per evaluation
/// of eq. (11), one period of samples, and with `tables` the trajectory of every period.
pub fn needs(a: &SimulateArgs, src: Option<&Source>, tables: bool) -> Result<Need> {
    use crate::limits::{PER_SAMPLE, SIMULATE_PER_SEGMENT};
    let spp = a.samples_per_period as f64;
    let mut need = Need::new().add(
        describe(src, "samples-per-period"),
        format!("samples-per-period = {}", a.samples_per_period),
        "the samples of one period",
        (spp + 1.0) * PER_SAMPLE,
    );
    if let Some(n) = a.segments {
        need = need.add(
            describe(src, "segments"),
            format!("segments = {n}"),
            "the strains and the integrator's vectors",
            n as f64 * SIMULATE_PER_SEGMENT,
        );
    }
    if tables {
        let samples = a.periods as f64 * spp + 1.0;
        let (key, value) = if a.periods as f64 >= spp {
            ("periods", a.periods)
        } else {
            ("samples-per-period", a.samples_per_period)
        };
        need = need.add(
            describe(src, key),
            format!("{key} = {value}"),
            format!(
                "a trajectory of {samples:e} samples for --format csv or --out; the JSON and table summaries need none"
            ),
            samples * PER_SAMPLE,
        );
    }
    Ok(need)
}

/// How often the parts a selection of outputs may skip ran on this thread (tests only).
#[cfg(test)]
pub(crate) mod counters {
    use std::cell::Cell;
    thread_local! {
        pub(crate) static INTEGRATIONS: Cell<usize> = const { Cell::new(0) };
        pub(crate) static QUADRATURES: Cell<usize> = const { Cell::new(0) };
    }
}
