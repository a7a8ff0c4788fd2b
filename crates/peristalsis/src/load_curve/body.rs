//! `load-curve` on a heterogeneous body (issue 20): a coefficients file must have been computed
//! for the body given.
//!
//! A gait is optimal for the body it was computed for. For the scalar crawler the file's `p` and
//! `length` are compared with the options (`from_json`); when a body is given, or the file is a
//! body's (it has `lengths`, `mus`, `ps` or `passive`, as `gait --out` and `optimize` write
//! them), every segment's values are compared instead: the lengths, the exponents and the
//! passive segments exactly, and the coefficients exactly when the file records them (a file of
//! the scalar crawler records one coefficient, which scales the load only: the body given must
//! then have equal coefficients). A difference is an error naming the option.

use crate::args::{LoadCurveArgs, SimulateArgs};
use crate::output::fmt_num;
use crate::scenario::Source;
use crate::{Error, Result};
use peristalsis_dynamics::Body;
use serde_json::Value;

/// A number of the file (`"inf"` for p = ∞).
fn number(x: &Value) -> Option<f64> {
    match x {
        Value::String(t) if t == "inf" => Some(f64::INFINITY),
        x => x.as_f64(),
    }
}

/// `[1, 2.5, inf]`.
fn shown(v: &[f64]) -> String {
    let items: Vec<String> = v
        .iter()
        .map(|x| {
            if x.is_infinite() {
                "inf".to_string()
            } else {
                fmt_num(*x)
            }
        })
        .collect();
    format!("[{}]", items.join(", "))
}

/// Checks the body a coefficients file `v` was computed for against the one given (module
/// docs): `resolved` holds the scalar options (no `body`) or the body's mean length and
/// representative exponent.
pub(super) fn check_recorded(
    a: &LoadCurveArgs,
    v: &Value,
    resolved: &SimulateArgs,
    body: Option<&Body>,
    src: Option<&Source>,
) -> Result<()> {
    let body_file = ["lengths", "mus", "ps", "passive"]
        .iter()
        .any(|k| v.get(*k).is_some());
    if !a.has_body_options() && !body_file {
        // the scalar crawler and a file of the scalar crawler: `from_json` compared them
        return Ok(());
    }
    let path = a
        .coefficients_json
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    let (lengths, mus, ps, passive): (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) = match body {
        Some(b) => (
            b.lengths().to_vec(),
            b.mus().to_vec(),
            b.exponents().iter().map(|e| e.p()).collect(),
            b.passive_segments().iter().map(|s| *s as f64).collect(),
        ),
        None => {
            let n = v
                .get("coefficients")
                .and_then(|c| c.get("cos"))
                .and_then(Value::as_array)
                .map_or(0, Vec::len);
            (
                vec![resolved.length(); n],
                vec![resolved.mu; n],
                vec![resolved.p().0; n],
                Vec::new(),
            )
        }
    };
    let n = lengths.len();
    let list =
        |key: &str| -> Option<Vec<f64>> { v.get(key)?.as_array()?.iter().map(number).collect() };
    let filled = |list_key: &str, scalar_key: &str| -> Option<Vec<f64>> {
        list(list_key).or_else(|| v.get(scalar_key).and_then(number).map(|x| vec![x; n]))
    };
    let key = |list_key: &'static str, scalar_key: &'static str, given: &[f64]| {
        if given.is_empty() {
            scalar_key
        } else {
            list_key
        }
    };
    let checks = [
        (
            key("lengths", "length", &a.lengths),
            "lengths",
            filled("lengths", "length"),
            lengths,
        ),
        (
            key("ps", "p", &a.ps.iter().map(|p| p.0).collect::<Vec<_>>()),
            "ps",
            filled("ps", "p"),
            ps,
        ),
        (
            "passive",
            "passive",
            Some(list("passive").unwrap_or_default()),
            passive,
        ),
        (key("mus", "mu", &a.mus), "mus", list("mus"), mus.clone()),
    ];
    for (option, what, recorded, given) in checks {
        if let Some(r) = recorded
            && r != given
        {
            return Err(Error::invalid(
                src,
                option,
                format!(
                    "{path} was computed for {what} = {}, but the body given has {what} = {}; give the file's body (or recompute the gait for this one: `gait` or `optimize` with the same body options)",
                    shown(&r),
                    shown(&given)
                ),
            ));
        }
    }
    if list("mus").is_none() && mus.iter().any(|m| *m != mus[0]) {
        return Err(Error::invalid(
            src,
            "mus",
            format!(
                "{path} is a gait of the homogeneous crawler (one friction coefficient), but the body given has mus = {}; give equal coefficients (or recompute the gait for this body: `gait` or `optimize` with the same body options)",
                shown(&mus)
            ),
        ));
    }
    Ok(())
}
