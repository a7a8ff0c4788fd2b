//! The commands a sweep runs and what it knows of each: the numeric options that may be grid
//! axes (and which are integers), the outputs it can write (the CSV's columns, nested keys
//! flattened as `ipd.rho`) and the heatmap it draws by default, and the parse of a point's
//! options with the key at fault.

use crate::args::{FangArgs, GaitArgs, LoadCurveArgs, OptimizeArgs, SimulateArgs, WaveArgs};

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
                "amplitude",
                "phase_step",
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
    /// The text and boolean outputs the command's summary can hold (echoed choices, notes,
    /// directions): CSV columns too, so `[sweep] outputs` may name them.
    pub(super) fn text_outputs(self) -> &'static [&'static str] {
        match self {
            Self::Gait => &[
                "a",
                "b",
                "direction",
                "solver",
                "periodic",
                "warning",
                "nonlinear_note",
            ],
            Self::Simulate => &["gait_csv", "interpolation", "wave_direction", "direction"],
            Self::Wave => &["shape", "direction"],
            Self::Fang => &["fang_direction", "eigen_direction", "motion"],
            Self::Optimize => &["warning"],
            Self::LoadCurve => &[
                "gait_csv",
                "interpolation",
                "coefficients_json",
                "eigen_gait",
            ],
        }
    }
    /// Every output column the command can write with the fixed options `fixed`: its numeric
    /// outputs, then its text outputs; `command` and the options echoed are among them.
    pub(super) fn scalars(self, fixed: &toml::Table) -> Vec<&'static str> {
        let mut v = self.outputs(fixed);
        v.extend(self.text_outputs());
        v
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
