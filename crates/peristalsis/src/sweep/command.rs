//! The commands a sweep runs and what it knows of each: the numeric options that may be grid
//! axes (and which are integers), the outputs it can write and the heatmap it draws by default,
//! its checks without computing, and the evaluation of one point — the command's computation,
//! its summary flattened into text cells (`ipd.rho` for nested keys).

use crate::args::{FangArgs, GaitArgs, LoadCurveArgs, OptimizeArgs, SimulateArgs, WaveArgs};
use crate::output::fmt_num;
use crate::scenario::Source;
use anyhow::Result;
use serde_json::Value;
use std::collections::BTreeMap;

/// The computations a sweep can run, with their numeric options (kebab-case, as in the CLI)
/// and which of those are integers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Command {
    Gait,
    Simulate,
    Wave,
    Fang,
    Optimize,
    LoadCurve,
}

impl Command {
    pub(super) fn parse(s: &str) -> Option<Self> {
        match s {
            "gait" => Some(Self::Gait),
            "simulate" => Some(Self::Simulate),
            "wave" => Some(Self::Wave),
            "fang" => Some(Self::Fang),
            "optimize" => Some(Self::Optimize),
            "load-curve" => Some(Self::LoadCurve),
            _ => None,
        }
    }
    pub(super) fn name(self) -> &'static str {
        match self {
            Self::Gait => "gait",
            Self::Simulate => "simulate",
            Self::Wave => "wave",
            Self::Fang => "fang",
            Self::Optimize => "optimize",
            Self::LoadCurve => "load-curve",
        }
    }
    /// Numeric options that may be grid axes.
    pub(super) fn numeric(self) -> &'static [&'static str] {
        match self {
            Self::Gait => &["segments", "length", "p", "w", "period", "cost"],
            Self::Simulate => &[
                "segments",
                "length",
                "p",
                "amplitude",
                "phase-step",
                "period",
                "periods",
                "force",
                "mu",
                "rtol",
            ],
            Self::Wave => &[
                "amplitude",
                "speed",
                "length",
                "wavelength",
                "p",
                "xi",
                "mean",
                "mu",
                "force",
                "t-end",
            ],
            Self::Fang => &[
                "segments",
                "length",
                "p",
                "amplitude",
                "period",
                "starts",
                "seed",
            ],
            Self::Optimize => &[
                "segments",
                "length",
                "p",
                "w",
                "cost",
                "harmonics",
                "period",
                "force",
                "mu",
                "margin",
                "tolerance",
                "max-iterations",
            ],
            Self::LoadCurve => &[
                "segments",
                "length",
                "p",
                "amplitude",
                "phase-step",
                "period",
                "mu",
                "force-min",
                "force-max",
                "points",
            ],
        }
    }
    pub(super) fn integer(self, key: &str) -> bool {
        matches!(
            key,
            "segments" | "periods" | "starts" | "seed" | "harmonics" | "max-iterations" | "points"
        )
    }
    /// The column a 2D heatmap shows unless `[sweep] heatmap` says otherwise.
    pub(super) fn default_heatmap(self, fixed: &toml::Table) -> &'static str {
        match self {
            Self::Gait if fixed.get("periodic") == Some(&toml::Value::Boolean(true)) => {
                "wavenumber"
            }
            Self::Gait => "eigenvalue",
            Self::Simulate => "displacement_per_period",
            Self::Wave => "mean_velocity",
            Self::Fang => "gain",
            Self::Optimize => "gain",
            Self::LoadCurve => "stall_force",
        }
    }
    /// The numeric output columns the command's summary can hold (flattened JSON keys), for
    /// checking `[sweep] heatmap` before anything runs (a test checks that each command's
    /// numeric outputs are listed).
    pub(super) fn outputs(self, fixed: &toml::Table) -> Vec<&'static str> {
        let mut v: Vec<&'static str> = match self {
            Self::Gait => vec![
                "segments",
                "length",
                "p",
                "w",
                "period",
                "cost",
                "eigenvalue",
                "second_eigenvalue",
                "relative_gap",
                "residual",
                "harmonic",
                "ipd.rho",
                "ipd.step",
                "ipd.theta0",
                "ipd.max_relative_error",
                "displacement_per_period",
            ],
            Self::Simulate => vec![
                "segments",
                "length",
                "p",
                "amplitude",
                "phase_step",
                "period",
                "periods",
                "force",
                "mu",
                "rtol",
                "displacement",
                "displacement_per_period",
                "mean_velocity",
                "steps_per_period",
                "quadrature_displacement_per_period",
            ],
            Self::Wave => vec![
                "amplitude",
                "speed",
                "length",
                "wavelength",
                "p",
                "xi",
                "mean",
                "mu",
                "force",
                "t_end",
                "period",
                "x_final",
                "mean_velocity",
                "displacement_per_period",
                "closed_form.x_final",
                "closed_form.mean_velocity",
            ],
            Self::Fang => vec![
                "segments",
                "length",
                "p",
                "amplitude",
                "period",
                "cost",
                "fang_speed",
                "eigen_speed",
                "gain",
                "fang_linear_speed",
                "eigen_linear_speed",
                "eigenvalue",
                "symmetry_error",
                "starts",
                "starts_at_best",
                "relative_gradient",
                "quadrature_check",
            ],
            Self::Optimize => vec![
                "segments",
                "length",
                "p",
                "w",
                "period",
                "harmonics",
                "force",
                "mu",
                "margin",
                "target_cost",
                "cost",
                "displacement",
                "displacement_per_period",
                "mean_velocity",
                "eigen_gait_displacement",
                "gain",
                "linear_prediction",
                "multiplier",
                "gradient_norm",
                "constraint_residual",
                "iterations",
                "continuation_stages",
                "starts",
                "starts_agreeing",
                "quadrature_nodes",
                "quadrature_check",
                "check_displacement",
                "check_difference",
                "free_displacement",
                "compliance",
                "stall_force",
                "eigen_gait_stall_force",
                "min_stretch",
                "ipd_harmonic",
                "ipd.rho",
                "ipd.step",
                "ipd.theta0",
                "ipd.max_relative_error",
            ],
            Self::LoadCurve => vec![
                "segments",
                "length",
                "p",
                "mu",
                "period",
                "free_displacement",
                "displacement_per_period",
                "compliance",
                "stall_force",
                "force_min",
                "force_max",
                "points",
                "linearity_check",
            ],
        };
        if self == Self::Gait {
            if fixed.get("periodic") == Some(&toml::Value::Boolean(true)) {
                v.extend(["wavenumber", "wavenumber_formula"]);
            } else {
                v.push("nonlinear_displacement_per_period");
            }
            if fixed.contains_key("band") {
                v.extend(["band.next_eigenvalue", "band.gap_after"]);
            }
        }
        v
    }
    /// The command's checks that need no computation (options that do not apply, caps on
    /// the work) and its memory estimate at one point, without computing.
    pub(super) fn needs(self, t: &toml::Table, src: &Source) -> Result<crate::limits::Need> {
        let value = toml::Value::Table(t.clone());
        let src = Some(src);
        match self {
            Self::Gait => crate::gait::needs(&value.try_into()?, src, false),
            Self::Simulate => crate::simulate::needs(&value.try_into()?, src, false),
            Self::Wave => crate::wave::needs(&value.try_into()?, src),
            Self::Fang => crate::fang::needs(&value.try_into()?, src),
            Self::Optimize => crate::optimize::needs(&value.try_into()?, src),
            Self::LoadCurve => crate::load_curve::needs(&value.try_into()?, src),
        }
    }
    /// Runs the computation at one point: its scalar outputs as text.
    pub(super) fn evaluate(
        self,
        t: &toml::Table,
        src: &Source,
    ) -> Result<BTreeMap<String, String>> {
        let value = toml::Value::Table(t.clone());
        let summary = match self {
            Self::Gait => {
                let a: GaitArgs = value.try_into()?;
                crate::gait::compute(&a, Some(src), false)?.summary
            }
            Self::Simulate => {
                let a: SimulateArgs = value.try_into()?;
                crate::simulate::compute(&a, Some(src), false)?.summary
            }
            Self::Wave => {
                let a: WaveArgs = value.try_into()?;
                crate::wave::compute(&a, Some(src), false)?.summary
            }
            Self::Fang => {
                let a: FangArgs = value.try_into()?;
                crate::fang::compute(&a, Some(src), false)?.summary
            }
            Self::Optimize => {
                let a: OptimizeArgs = value.try_into()?;
                crate::optimize::compute(&a, Some(src), false)?.summary
            }
            Self::LoadCurve => {
                let a: LoadCurveArgs = value.try_into()?;
                crate::load_curve::compute(&a, Some(src), false)?.summary
            }
        };
        let summary = Value::Object(summary);
        crate::output::check_finite(&summary, "summary")?;
        let mut cells = BTreeMap::new();
        flatten("", &summary, &mut cells);
        Ok(cells)
    }
    /// Checks that the options at a point parse (types, unknown keys) without computing; on
    /// failure, the message and the key at fault (found by re-parsing the point as TOML text,
    /// whose errors carry a span).
    pub(super) fn check(self, t: &toml::Table) -> Result<(), (String, Option<String>)> {
        fn parse<T: serde::de::DeserializeOwned>(
            t: &toml::Table,
        ) -> Result<(), (String, Option<String>)> {
            let text = toml::to_string(t).map_err(|e| (e.to_string(), None))?;
            toml::from_str::<T>(&text).map(drop).map_err(|e| {
                let key = e.span().and_then(|sp| {
                    let line_start = text[..sp.start].rfind('\n').map(|i| i + 1).unwrap_or(0);
                    let line = &text[line_start..];
                    line.split_once('=')
                        .map(|(k, _)| k.trim().trim_matches('"').to_string())
                });
                (e.message().trim().to_string(), key)
            })
        }
        match self {
            Self::Gait => parse::<GaitArgs>(t),
            Self::Simulate => parse::<SimulateArgs>(t),
            Self::Wave => parse::<WaveArgs>(t),
            Self::Fang => parse::<FangArgs>(t),
            Self::Optimize => parse::<OptimizeArgs>(t),
            Self::LoadCurve => parse::<LoadCurveArgs>(t),
        }
    }
}

/// Scalars of a summary as CSV cells (`ipd.rho` for nested objects; arrays are left out: they
/// are per-segment data, which `peristalsis gait --out` writes for one point).
fn flatten(prefix: &str, v: &Value, out: &mut BTreeMap<String, String>) {
    match v {
        Value::Object(map) => {
            for (k, x) in map {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Number(n) => {
            let text = match (n.as_i64(), n.as_u64()) {
                (Some(i), _) => i.to_string(),
                (None, Some(u)) => u.to_string(),
                _ => fmt_num(n.as_f64().unwrap_or(f64::NAN)),
            };
            out.insert(prefix.to_string(), text);
        }
        Value::String(s) => {
            out.insert(prefix.to_string(), s.clone());
        }
        Value::Bool(b) => {
            out.insert(prefix.to_string(), b.to_string());
        }
        Value::Array(_) | Value::Null => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::src;

    #[test]
    fn every_numeric_option_is_an_option_of_its_command() {
        // a grid key that the command's options would not accept would fail at the first point
        for (cmd, base) in [
            (
                Command::Gait,
                "segments = 4\nlength = 1.0\np = 3\nw = 1.0\n",
            ),
            (
                Command::Simulate,
                "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nphase-step = 0.5\nperiod = 1.0\nperiods = 1\n",
            ),
            (
                Command::Wave,
                "shape = \"smooth\"\nspeed = 1.0\nlength = 1.0\np = 3\nt-end = 1.0\n",
            ),
            (
                Command::Fang,
                "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nperiod = 1.0\n",
            ),
            (
                Command::Optimize,
                "segments = 4\nlength = 1.0\np = 3\nw = 1.0\ncost = 0.1\nharmonics = 2\n",
            ),
            (
                Command::LoadCurve,
                "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nphase-step = 0.5\nperiod = 1.0\n",
            ),
        ] {
            for key in cmd.numeric() {
                let mut t: toml::Table = toml::from_str(base).unwrap();
                let v = if cmd.integer(key) {
                    toml::Value::Integer(3)
                } else {
                    toml::Value::Float(0.25)
                };
                t.insert(key.to_string(), v);
                cmd.check(&t)
                    .unwrap_or_else(|e| panic!("{}: {key}: {e:?}", cmd.name()));
            }
            let mut t: toml::Table = toml::from_str(base).unwrap();
            t.insert("no-such-option".into(), toml::Value::Float(1.0));
            let (_, key) = cmd.check(&t).unwrap_err();
            assert_eq!(key.as_deref(), Some("no-such-option"));
        }
    }

    /// `[sweep] heatmap` is checked against `Command::outputs` before a sweep runs: every
    /// numeric output of each command must be listed there.
    #[test]
    fn every_numeric_output_is_listed() {
        for (cmd, base) in [
            (
                Command::Gait,
                "segments = 6\nlength = 1.0\np = 3\nw = 1.0\n",
            ),
            (
                Command::Gait,
                "segments = 8\nlength = 1.0\np = 3\nw = 1.0\nperiodic = true\n",
            ),
            (
                Command::Gait,
                "segments = 8\nlength = 1.0\np = 3\nw = 1.0\nband = 2\n",
            ),
            (
                Command::Simulate,
                "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nphase-step = 0.5\nperiod = 1.0\nperiods = 1\n",
            ),
            (
                Command::Wave,
                "shape = \"square\"\namplitude = 0.5\nxi = 0.5\nspeed = 1.0\nlength = 1.0\np = 3\nt-end = 1.0\n",
            ),
            (
                Command::Fang,
                "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nperiod = 1.0\nstarts = 2\n",
            ),
            (
                Command::Optimize,
                "segments = 4\nlength = 1.0\np = 3\nw = 1.0\ncost = 0.1\nharmonics = 2\nforce = -0.001\n",
            ),
            (
                Command::LoadCurve,
                "segments = 4\nlength = 1.0\np = 3\namplitude = 0.1\nphase-step = 0.5\nperiod = 1.0\n",
            ),
        ] {
            let t: toml::Table = toml::from_str(base).unwrap();
            let cells = cmd.evaluate(&t, &src(base)).unwrap();
            let listed = cmd.outputs(&t);
            let numeric: Vec<&String> = cells
                .iter()
                .filter(|(_, v)| v.parse::<f64>().is_ok())
                .map(|(k, _)| k)
                .collect();
            assert!(numeric.len() >= 10, "{}: {numeric:?}", cmd.name());
            for k in numeric {
                assert!(
                    listed.contains(&k.as_str()),
                    "{}: `{k}` is not listed",
                    cmd.name()
                );
            }
            assert!(listed.contains(&cmd.default_heatmap(&t)), "{}", cmd.name());
        }
    }
}
