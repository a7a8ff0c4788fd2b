//! The typed result of each command: what `--format json` prints and `summary.json` holds.
//!
//! One struct per command ([`WaveResult`], [`SimulateResult`], [`GaitResult`],
//! [`FangResult`], [`OptimizeResult`], [`LoadCurveResult`]), built by the command's `run` and
//! serialised by serde into the JSON summary (keys sorted, as they always were). Every field's
//! doc comment says what it is; its `x-unit` its unit (`length`, `time`, `rad`, `1` for a
//! dimensionless number or a count, …; [`UNITS`]). The JSON Schema of each result
//! ([`schema`], committed as `docs/schema/COMMAND.json`), `docs/outputs.md` ([`outputs_markdown`])
//! and the `--format table` summary ([`table`]) are generated from those same doc comments.

mod docs;
mod fang;
mod gait;
mod load_curve;
mod optimize;
mod simulate;
mod table;
mod wave;

pub use docs::{Field, fields, outputs_markdown};
pub use fang::FangResult;
pub use gait::{Band, GaitResult, SolverUsed};
pub use load_curve::LoadCurveResult;
pub use optimize::{Coefficients, OptimizeResult, StartResult};
pub use simulate::{SimulateResult, WaveDirection};
pub use table::table;
pub use wave::{ClosedForm, WaveResult};

use schemars::JsonSchema;
use schemars::generate::{Contract, SchemaSettings};
use serde::Serialize;
use serde_json::Value;

/// What a result type tells the table and the schema about itself.
pub trait CommandResult: Serialize + JsonSchema {
    /// The subcommand, as `command = "…"` spells it.
    const COMMAND: &'static str;
    /// The scenario's inputs that the result repeats: the table's first line.
    const INPUTS: &'static [&'static str];
    /// The key results the table shows, in reading order (`ipd.rho` for a nested field).
    const KEY: &'static [&'static str];
    /// Fields holding a sentence for the reader (shown after the numbers, as `note:`).
    const NOTES: &'static [&'static str] = &[];
}

/// The units that `x-unit` names, with their meaning (the head of `docs/outputs.md`). Inputs
/// carry no units: a length is in the unit of the input `length`, a time in that of the period.
pub const UNITS: [(&str, &str); 14] = [
    (
        "length",
        "the unit of the input `length` (`wave`: the body's length; the other commands: one segment's)",
    ),
    (
        "time",
        "the unit of the input `period` (`wave`: of `t-end`)",
    ),
    ("length/time", "a velocity"),
    ("1/time", "a rate"),
    ("rad", "an angle, in radians"),
    (
        "force",
        "a force: the unit in which the input `force` is given, μ·length²/time",
    ),
    (
        "force·time/length²",
        "the friction coefficient μ of `f = −μ (1+ε)^{−p} v` (the input `mu`)",
    ),
    ("length/force", "a displacement per unit force"),
    (
        "cost",
        "the unit of the input `cost`: for `gait`, ∫ (Aε·ε + Bε̇·ε̇) dt over a period (eq. 17); for `optimize`, the energy D[ε] dissipated in a period (eq. 28)",
    ),
    (
        "cost·time",
        "the unit of a cost matrix entry (the weight `w`)",
    ),
    ("length/cost", "a displacement per unit cost"),
    (
        "length/(cost·time)",
        "an eigenvalue λ of `iV e = λ B e`: the displacement per period is λ·cost·period/2π",
    ),
    (
        "1",
        "a dimensionless number (a strain, a ratio, a relative error) or a count",
    ),
    ("", "no unit: a name, a flag or a sentence"),
];

/// The settings every schema is generated with: JSON Schema 2020-12 of what is serialised
/// (a key left out of the JSON is not required).
fn settings() -> SchemaSettings {
    let mut s = SchemaSettings::draft2020_12();
    s.contract = Contract::Serialize;
    s
}

/// Removes the `null` that schemars allows for an `Option`: a result never holds `null` (an
/// optional field is left out, and a non-finite number is an error, never `null`).
fn strip_null(v: &mut Value) {
    match v {
        Value::Object(m) => {
            if let Some(Value::Array(types)) = m.get_mut("type") {
                types.retain(|t| t != "null");
                if types.len() == 1 {
                    let t = types.remove(0);
                    m.insert("type".into(), t);
                }
            }
            if let Some(Value::Array(alts)) = m.get_mut("anyOf") {
                alts.retain(|a| a.get("type").and_then(Value::as_str) != Some("null"));
                if alts.len() == 1 {
                    let Some(Value::Object(only)) = alts.pop() else {
                        unreachable!("a subschema is an object")
                    };
                    m.remove("anyOf");
                    for (k, x) in only {
                        m.entry(k).or_insert(x);
                    }
                }
            }
            m.values_mut().for_each(strip_null);
        }
        Value::Array(a) => a.iter_mut().for_each(strip_null),
        _ => {}
    }
}

/// The JSON Schema of one result type.
pub fn schema_of<R: CommandResult>() -> Value {
    let mut v = settings()
        .into_generator()
        .into_root_schema_for::<R>()
        .to_value();
    strip_null(&mut v);
    v
}

/// The JSON Schema of `command`'s result (`None` for a name that is not a command).
pub fn schema(command: &str) -> Option<Value> {
    Some(match command {
        WaveResult::COMMAND => schema_of::<WaveResult>(),
        SimulateResult::COMMAND => schema_of::<SimulateResult>(),
        GaitResult::COMMAND => schema_of::<GaitResult>(),
        FangResult::COMMAND => schema_of::<FangResult>(),
        OptimizeResult::COMMAND => schema_of::<OptimizeResult>(),
        LoadCurveResult::COMMAND => schema_of::<LoadCurveResult>(),
        _ => return None,
    })
}

/// The committed text of `docs/schema/COMMAND.json`: the schema, pretty, one trailing newline.
pub fn schema_text(command: &str) -> Option<String> {
    schema(command).map(|s| serde_json::to_string_pretty(&s).expect("a schema is JSON") + "\n")
}

/// The table layout of `command`: its inputs, key results and notes.
pub(crate) fn layout(command: &str) -> Option<Layout> {
    fn of<R: CommandResult>() -> Layout {
        Layout {
            inputs: R::INPUTS,
            key: R::KEY,
            notes: R::NOTES,
        }
    }
    Some(match command {
        WaveResult::COMMAND => of::<WaveResult>(),
        SimulateResult::COMMAND => of::<SimulateResult>(),
        GaitResult::COMMAND => of::<GaitResult>(),
        FangResult::COMMAND => of::<FangResult>(),
        OptimizeResult::COMMAND => of::<OptimizeResult>(),
        LoadCurveResult::COMMAND => of::<LoadCurveResult>(),
        _ => return None,
    })
}

/// Which fields of a result the table shows, and how.
pub(crate) struct Layout {
    pub inputs: &'static [&'static str],
    pub key: &'static [&'static str],
    pub notes: &'static [&'static str],
}

/// The direction of a body's motion relative to the wave that drives it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// The body moves with the wave.
    Prograde,
    /// The body moves against the wave.
    Retrograde,
    /// The body does not move (to rounding, or to the integrator's accuracy).
    #[serde(rename = "none")]
    Still,
}

impl Direction {
    /// The name the JSON gives it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Prograde => "prograde",
            Self::Retrograde => "retrograde",
            Self::Still => "none",
        }
    }
}

/// The IPD travelling wave fitted to a gait's moduli and phases (eqs. 32–33):
/// `ε_n(t) ≈ ρ̄ sin(2πk t/T + nϑ* + ϑ₀)`.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct IpdSummary {
    /// Mean modulus ρ̄ of the fitted wave.
    #[schemars(extend("x-unit" = "1"))]
    pub rho: f64,
    /// Fitted phase step ϑ* between consecutive segments.
    ///
    /// Least squares on the unwrapped phases.
    #[schemars(extend("x-unit" = "rad"))]
    pub step: f64,
    /// Phase offset ϑ₀ of the fit, `ϑ_n ≈ nϑ* + ϑ₀` for `n = 1..N`.
    #[schemars(extend("x-unit" = "rad"))]
    pub theta0: f64,
    /// Largest of `relative_errors`.
    #[schemars(extend("x-unit" = "1"))]
    pub max_relative_error: f64,
    /// Per segment, the fit's error relative to the gait: `|ρ_n e^{iϑ_n} − ρ̄ e^{i(nϑ*+ϑ₀)}| / ρ_n`.
    ///
    /// `gait --summary` leaves it out.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub relative_errors: Option<Vec<f64>>,
}

impl IpdSummary {
    /// The summary of a fit, with or without its per-segment errors.
    pub fn of(fit: &peristalsis_optim::IpdFit, per_segment: bool) -> Self {
        Self {
            rho: fit.rho,
            step: fit.step,
            theta0: fit.theta0,
            max_relative_error: fit.max_relative_error,
            relative_errors: per_segment.then(|| fit.relative_errors.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every property of every result (nested ones too) has a description and an `x-unit`
    /// from [`UNITS`]; every key the table shows is a property.
    #[test]
    fn every_field_is_documented_with_a_unit() {
        for command in crate::scenario::COMMANDS {
            let s = schema(command).unwrap();
            let fields = docs::fields(&s);
            assert!(fields.len() > 5, "{command}");
            for f in &fields {
                assert!(
                    !f.description.is_empty(),
                    "{command}: {} has no doc",
                    f.path
                );
                assert!(
                    UNITS.iter().any(|(u, _)| *u == f.unit),
                    "{command}: {} has unit {:?}, not one of UNITS",
                    f.path,
                    f.unit
                );
                // a number has a unit ("1" if dimensionless); a name, flag or sentence none
                assert_eq!(
                    f.numeric,
                    !f.unit.is_empty(),
                    "{command}: {} ({}) has unit {:?}",
                    f.path,
                    f.ty,
                    f.unit
                );
            }
            let l = layout(command).unwrap();
            for k in l.inputs.iter().chain(l.key).chain(l.notes) {
                assert!(
                    fields.iter().any(|f| f.path == *k),
                    "{command}: table key {k} is not a field"
                );
            }
        }
    }
}
