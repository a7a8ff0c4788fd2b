//! `peristalsis simulate`: the N-segment crawler of section 2.2.

use crate::args::{InterpolationArg, SimulateArgs};
use crate::output::{Computed, Table, emit};
use crate::scenario::{Source, describe};
use crate::wave::explain;
use anyhow::{Result, anyhow};
use peristalsis_dynamics::{
    Crawler, DynamicsError, SimulationOptions, period_displacement, simulate,
};
use peristalsis_friction::PModel;
use peristalsis_kinematics::{Harmonics, Interpolation, KinematicsError, StrainHistory, Tabulated};
use serde_json::{Map, json};
use std::f64::consts::TAU;

pub fn run(a: SimulateArgs, src: Option<&Source>) -> Result<()> {
    let c = compute(&a, src, true)?;
    emit(a.format, c.summary, &c.tables, a.out.as_deref())
}

/// The strain history of a simulate scenario: IPD peristalsis from `amplitude` and
/// `phase-step`, or the strain log of `gait-csv` (resolved against the scenario's directory),
/// interpolated periodically with `period`. Errors name the option or key.
pub fn history(a: &SimulateArgs, src: Option<&Source>) -> Result<Box<dyn StrainHistory>> {
    if !(a.period.is_finite() && a.period > 0.0) {
        return Err(anyhow!(
            "{}: period = {} is not allowed: a finite number > 0",
            describe(src, "period"),
            a.period
        ));
    }
    let history: Box<dyn StrainHistory> = match &a.gait_csv {
        Some(path) => {
            if a.amplitude.is_some() || a.phase_step.is_some() {
                return Err(anyhow!(
                    "{}: gait-csv replaces amplitude and phase-step; give one or the other",
                    describe(src, "gait-csv")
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
                return Err(anyhow!(
                    "{}: segments = {seg}, but {} has {n} strain columns",
                    describe(src, "segments"),
                    path.display()
                ));
            }
            let interp = match a.interpolation {
                InterpolationArg::Linear => Interpolation::Linear,
                InterpolationArg::Cubic => Interpolation::CubicSpline,
            };
            let lines = log.lines.clone();
            Box::new(
                Tabulated::new(log.times, log.rows, a.period, interp).map_err(|e| match e {
                    KinematicsError::BadTable { row, reason } => {
                        anyhow!(
                            "{}:{}: {reason}",
                            path.display(),
                            lines.get(row).copied().unwrap_or(0)
                        )
                    }
                    other => anyhow!("{}: {other}", path.display()),
                })?,
            )
        }
        None if !a.amplitudes.is_empty() || !a.phases.is_empty() || !a.means.is_empty() => {
            Box::new(per_segment_harmonics(a, src)?)
        }
        None => {
            let n = a.segments.ok_or_else(|| {
                anyhow!(
                    "{}: the number of segments is required (an integer N ≥ 1)",
                    describe(src, "segments")
                )
            })?;
            if n == 0 {
                return Err(anyhow!(
                    "{}: segments = 0 is not allowed: an integer N ≥ 1",
                    describe(src, "segments")
                ));
            }
            let amp = a
                .amplitude
                .ok_or_else(|| anyhow!("{}: amplitude is required", describe(src, "amplitude")))?;
            let dphi = a.phase_step.ok_or_else(|| {
                anyhow!("{}: phase-step is required", describe(src, "phase-step"))
            })?;
            if !amp.is_finite() {
                return Err(anyhow!(
                    "{}: amplitude = {amp} is not a finite number",
                    describe(src, "amplitude")
                ));
            }
            Box::new(
                Harmonics::peristalsis(n, amp, dphi, a.period)
                    .map_err(|e| explain(e.into(), src))?,
            )
        }
    };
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
        return Err(anyhow!(
            "{}: amplitudes/phases give per-segment harmonics and replace amplitude and phase-step; give one or the other",
            describe(src, key)
        ));
    }
    let n = a.amplitudes.len();
    if n == 0 {
        return Err(anyhow!(
            "{}: phases/means need the amplitudes A_1..A_N of the same segments",
            describe(src, "amplitudes")
        ));
    }
    if let Some(seg) = a.segments
        && seg != n
    {
        return Err(anyhow!(
            "{}: segments = {seg}, but amplitudes has {n} entries",
            describe(src, "segments")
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
            return Err(anyhow!(
                "{}: {key} has {} entries, amplitudes has {n}: one per segment",
                describe(src, key),
                list.len()
            ));
        }
        if let Some(k) = list.iter().position(|x| !x.is_finite()) {
            return Err(anyhow!(
                "{}: {key}[{}] (segment {}) = {} is not a finite number",
                describe(src, key),
                k + 1,
                k + 1,
                list[k]
            ));
        }
    }
    Harmonics::with_mean(means, a.amplitudes.clone(), a.phases.clone(), a.period)
        .map_err(|e| explain(e.into(), src))
}

/// The computation behind the subcommand: its JSON summary and (when `tables`) its CSV tables.
pub fn compute(a: &SimulateArgs, src: Option<&Source>, _tables: bool) -> Result<Computed> {
    let friction = PModel::new(a.p.0).map_err(|e| anyhow!("{}: {e}", describe(src, "p")))?;
    let history = history(a, src)?;
    let n = history.segments();
    let crawler = Crawler::new(n, a.length, friction, a.mu).map_err(|e| explain(e, src))?;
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
            anyhow!("{}: {e}", describe(src, key))
        }
        other => explain(other, src),
    };
    let traj =
        simulate(&crawler, history.as_ref(), a.force, a.periods, &opts).map_err(on_history)?;
    let check =
        period_displacement(&crawler, history.as_ref(), a.force, 1e-13).map_err(on_history)?;
    let rel_diff = (traj.displacement_per_period - check).abs() / check.abs().max(1e-300);
    if rel_diff > 1e4 * a.rtol
        && (traj.displacement_per_period - check).abs() > 1e-14 * a.length * n as f64
    {
        eprintln!(
            "warning: the integrator's displacement per period {} and the quadrature's {check} differ by {rel_diff:.1e} (relative); tighten --rtol",
            traj.displacement_per_period
        );
    }

    let mut s = Map::new();
    s.insert("command".into(), json!("simulate"));
    s.insert("segments".into(), json!(n));
    s.insert("length".into(), json!(a.length));
    s.insert("p".into(), a.p.to_json());
    match (&a.gait_csv, a.amplitude, a.phase_step) {
        (Some(path), _, _) => {
            s.insert("gait_csv".into(), json!(path.display().to_string()));
            s.insert(
                "interpolation".into(),
                json!(format!("{:?}", a.interpolation).to_lowercase()),
            );
        }
        (None, Some(amp), Some(dphi)) => {
            s.insert("amplitude".into(), json!(amp));
            s.insert("phase_step".into(), json!(dphi));
            // ε_n = ρ sin(ωt + nΔφ): crests move toward lower n when sin Δφ > 0
            let sd = dphi.rem_euclid(TAU).sin();
            let wave = if sd.abs() < 1e-12 || amp == 0.0 {
                0.0
            } else {
                -sd
            };
            s.insert(
                "wave_direction".into(),
                json!(if wave > 0.0 {
                    "right"
                } else if wave < 0.0 {
                    "left"
                } else {
                    "standing"
                }),
            );
            if wave != 0.0 {
                let scale = amp.abs() * a.length * n as f64;
                s.insert(
                    "direction".into(),
                    json!(crate::wave::direction(
                        traj.displacement_per_period,
                        wave,
                        scale
                    )),
                );
            }
        }
        _ if !a.amplitudes.is_empty() => {
            s.insert("amplitudes".into(), json!(a.amplitudes));
            s.insert("phases".into(), json!(a.phases));
            if !a.means.is_empty() {
                s.insert("means".into(), json!(a.means));
            }
        }
        _ => {}
    }
    s.insert("period".into(), json!(a.period));
    s.insert("periods".into(), json!(a.periods));
    s.insert("force".into(), json!(a.force));
    s.insert("mu".into(), json!(a.mu));
    s.insert("rtol".into(), json!(a.rtol));
    s.insert("displacement".into(), json!(traj.displacement));
    s.insert(
        "displacement_per_period".into(),
        json!(traj.displacement_per_period),
    );
    s.insert(
        "mean_velocity".into(),
        json!(traj.displacement_per_period / a.period),
    );
    s.insert("steps_per_period".into(), json!(traj.steps));
    s.insert("quadrature_displacement_per_period".into(), json!(check));
    let table = Table {
        header: vec!["t", "x0", "xN", "velocity"],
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
    Ok(Computed {
        summary: s,
        tables: vec![("trajectory.csv", table)],
    })
}
