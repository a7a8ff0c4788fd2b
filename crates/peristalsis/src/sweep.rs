//! `peristalsis sweep` and `peristalsis merge`: batch runs of one computation over a grid of
//! its numeric options.
//!
//! A sweep file is a scenario (`command = "gait"` and fixed options as top-level keys) plus a
//! `[grid]` table of axes and an optional `[sweep]` table of settings:
//!
//! ```toml
//! command = "gait"
//! periodic = true
//! length = 1.0
//! p = 100
//!
//! [grid]
//! segments = { range = [3, 250] }              # integers, inclusive (optional 3rd entry: step)
//! w = [0.0, { logspace = [1e-3, 100.0, 199] }] # literal values and generators, concatenated
//!
//! [sweep]
//! heatmap = "wavenumber"                       # the column drawn for a 2D grid
//! title = "Figure 10"                          # the heatmap's title
//! checkpoint-every = 256                       # points per checkpoint
//! ```
//!
//! An axis is a generator table or an array of numbers and generator tables. Generators:
//! `range = [from, to]` or `[from, to, step]` (integers, `from ≤ to`), `linspace = [from, to,
//! points]`, `logspace = [from, to, points]` (`0 < from < to`, geometric, the endpoints exact),
//! `list = [..]`. The grid is the Cartesian product of the axes in the order they are written,
//! the first axis outermost (rows of the CSV in that order).
//!
//! **Determinism.** Each point is computed independently (dense linear algebra single-threaded)
//! and its outputs are stored as text in `checkpoint.jsonl`; the CSV is always assembled from
//! that file in grid order, so the thread count, the chunking, an interruption and a resume
//! cannot change a byte of it. **Crash safety.** Completed chunks are appended to the
//! checkpoint; `--resume` drops a torn last line, checks the fingerprint of the sweep in
//! `manifest.json` and computes only the missing points. **Shards.** `--shard K/M` (0 ≤ K < M)
//! takes the points with index ≡ K (mod M); `merge` joins the checkpoints of the M shard
//! directories and writes exactly the CSV of a single run.

use crate::args::{FangArgs, GaitArgs, LoadCurveArgs, OptimizeArgs, SimulateArgs, WaveArgs};
use crate::output::{fmt_num, write_atomic};
use crate::scenario::Source;
use anyhow::{Context, Result, anyhow, bail};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// `K/M`: this is shard K of M.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: usize,
    pub m: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not K/M with integers 0 ≤ K < M (e.g. 0/4 … 3/4)");
        let (k, m) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let m: usize = m.trim().parse().map_err(|_| bad())?;
        if m == 0 || k >= m {
            return Err(format!(
                "shard {k}/{m} does not exist: K counts from 0 and must be < M (shards of {m}: 0/{m} … {}/{m})",
                m.saturating_sub(1)
            ));
        }
        Ok(Shard { k, m })
    }
}

/// The computations a sweep can run, with their numeric options (kebab-case, as in the CLI)
/// and which of those are integers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Command {
    Gait,
    Simulate,
    Wave,
    Fang,
    Optimize,
    LoadCurve,
}

impl Command {
    fn parse(s: &str) -> Option<Self> {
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
    fn name(self) -> &'static str {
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
    fn numeric(self) -> &'static [&'static str] {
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
    fn integer(self, key: &str) -> bool {
        matches!(
            key,
            "segments" | "periods" | "starts" | "seed" | "harmonics" | "max-iterations" | "points"
        )
    }
    /// The column a 2D heatmap shows unless `[sweep] heatmap` says otherwise.
    fn default_heatmap(self, fixed: &toml::Table) -> &'static str {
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
    fn outputs(self, fixed: &toml::Table) -> Vec<&'static str> {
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
    fn needs(self, t: &toml::Table, src: &Source) -> Result<crate::limits::Need> {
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
    fn evaluate(self, t: &toml::Table, src: &Source) -> Result<BTreeMap<String, String>> {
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
    fn check(self, t: &toml::Table) -> Result<(), (String, Option<String>)> {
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

/// One axis of the grid: its option name and values.
#[derive(Debug, Clone)]
struct Axis {
    name: String,
    values: Vec<toml::Value>,
    /// Built from a logspace only: drawn on a log scale.
    log: bool,
}

fn text_of(v: &toml::Value) -> String {
    match v {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(x) => fmt_num(*x),
        other => other.to_string(),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(x) => Some(*x),
        _ => None,
    }
}

/// A parsed sweep file.
struct Sweep {
    src: Source,
    command: Command,
    fixed: toml::Table,
    axes: Vec<Axis>,
    heatmap: String,
    title: Option<String>,
    checkpoint_every: usize,
    fingerprint: String,
    /// The memory estimate of the heaviest point checked (see `from_source`).
    heaviest: crate::limits::Need,
}

impl Sweep {
    fn points(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// The axis values of point `i` (first axis outermost).
    fn coordinates(&self, mut i: usize) -> Vec<&toml::Value> {
        let mut c = vec![&self.axes[0].values[0]; self.axes.len()];
        for (slot, axis) in c.iter_mut().zip(&self.axes).rev() {
            let n = axis.values.len();
            *slot = &axis.values[i % n];
            i /= n;
        }
        c
    }

    /// The index of the point with axis `j` at value `m` and every other axis at `at[..]`.
    fn index_of(&self, at: &[usize]) -> usize {
        self.axes
            .iter()
            .zip(at)
            .fold(0, |i, (axis, &m)| i * axis.values.len() + m)
    }

    fn table_at(&self, i: usize) -> toml::Table {
        let mut t = self.fixed.clone();
        for (axis, v) in self.axes.iter().zip(self.coordinates(i)) {
            t.insert(axis.name.clone(), v.clone());
        }
        t
    }

    fn describe_point(&self, i: usize) -> String {
        let parts: Vec<String> = self
            .axes
            .iter()
            .zip(self.coordinates(i))
            .map(|(a, v)| format!("{} = {}", a.name, text_of(v)))
            .collect();
        format!("point {i} ({})", parts.join(", "))
    }
}

/// `FILE:LINE` of `key` inside the table `[section]` (or at the top level when `section` is
/// empty).
fn key_in(src: &Source, section: &str, key: &str) -> String {
    let mut current = String::new();
    let mut offset = 0;
    for line in src.text.split_inclusive('\n') {
        let t = line.trim_start();
        if let Some(h) = t.strip_prefix('[') {
            current = h.split(']').next().unwrap_or("").trim().to_string();
        } else if current == section
            && let Some(rest) = t.strip_prefix(key)
        {
            let rest = rest.trim_start();
            if rest.starts_with('=') {
                return src.position(offset + (line.len() - t.len()));
            }
        }
        offset += line.len();
    }
    if section.is_empty() {
        format!("{}", src.path.display())
    } else {
        format!("{} [{section}]", src.path.display())
    }
}

fn int_of(v: &toml::Value, what: &str) -> Result<i64, String> {
    match v {
        toml::Value::Integer(i) => Ok(*i),
        other => Err(format!("{what} must be an integer, found {other}")),
    }
}

fn float_of(v: &toml::Value, what: &str) -> Result<f64, String> {
    match number(v) {
        Some(x) if x.is_finite() => Ok(x),
        _ => Err(format!("{what} must be a finite number, found {v}")),
    }
}

/// The most points a sweep may have (and so the most values of one axis).
pub const MAX_POINTS: usize = 100_000_000;

/// The values of one generator table; more than `room` of them is an error (checked before
/// they are made).
fn generator(t: &toml::Table, room: usize) -> Result<(Vec<toml::Value>, bool), String> {
    const KINDS: &str = "`range = [from, to]` or `[from, to, step]`, `linspace = [from, to, points]`, `logspace = [from, to, points]`, `list = [..]`";
    if t.len() != 1 {
        let keys: Vec<&String> = t.keys().collect();
        return Err(format!(
            "a generator has exactly one of {KINDS}; found keys {keys:?}"
        ));
    }
    let (kind, v) = t.iter().next().expect("one key");
    let arr = match v {
        toml::Value::Array(a) => a,
        other => return Err(format!("`{kind}` must be an array, found {other}")),
    };
    match kind.as_str() {
        "range" => {
            if !(arr.len() == 2 || arr.len() == 3) {
                return Err(format!(
                    "range = [from, to] or [from, to, step]; found {} entries",
                    arr.len()
                ));
            }
            let from = int_of(&arr[0], "range: from")?;
            let to = int_of(&arr[1], "range: to")?;
            let step = if arr.len() == 3 {
                int_of(&arr[2], "range: step")?
            } else {
                1
            };
            if step <= 0 {
                return Err(format!("range: step = {step} must be ≥ 1"));
            }
            if from > to {
                return Err(format!(
                    "range [{from}, {to}] is reversed (empty): from must be ≤ to"
                ));
            }
            // in i128: `to − from` overflows i64 for bounds of opposite signs
            let count = (to as i128 - from as i128) / step as i128 + 1;
            if count > room as i128 {
                return Err(format!(
                    "range [{from}, {to}] has {count} values: too many (the grid has a limit of {MAX_POINTS} points; {room} values of this axis fit beside the axes before it)"
                ));
            }
            // from + i·step lies in [from, to], but i·step alone may not fit an i64
            Ok((
                (0..count)
                    .map(|i| toml::Value::Integer((from as i128 + i * step as i128) as i64))
                    .collect(),
                false,
            ))
        }
        "linspace" | "logspace" => {
            if arr.len() != 3 {
                return Err(format!(
                    "{kind} = [from, to, points]; found {} entries",
                    arr.len()
                ));
            }
            let from = float_of(&arr[0], &format!("{kind}: from"))?;
            let to = float_of(&arr[1], &format!("{kind}: to"))?;
            let n = int_of(&arr[2], &format!("{kind}: points"))?;
            if n < 2 {
                return Err(format!(
                    "{kind}: points = {n} must be ≥ 2 (use a list for one value)"
                ));
            }
            if n as u64 > room as u64 {
                return Err(format!(
                    "{kind}: points = {n}: too many (the grid has a limit of {MAX_POINTS} points; {room} values of this axis fit beside the axes before it)"
                ));
            }
            if !(from < to) {
                return Err(format!(
                    "{kind} [{from}, {to}] is reversed or empty: from must be < to"
                ));
            }
            let log = kind == "logspace";
            if log && !(from > 0.0) {
                return Err(format!(
                    "logspace needs positive bounds; from = {from} (put 0 in a literal list beside it: [0.0, {{ logspace = [...] }}])"
                ));
            }
            let last = (n - 1) as f64;
            let vals = (0..n)
                .map(|i| {
                    let x = if i == 0 {
                        from
                    } else if i == n - 1 {
                        to
                    } else if log {
                        10f64.powf(from.log10() + (to.log10() - from.log10()) * i as f64 / last)
                    } else {
                        from + (to - from) * i as f64 / last
                    };
                    toml::Value::Float(x)
                })
                .collect();
            Ok((vals, log))
        }
        "list" => {
            if arr.is_empty() {
                return Err("list = [] is empty".into());
            }
            let vals = arr
                .iter()
                .map(|v| match v {
                    toml::Value::Integer(_) | toml::Value::Float(_) => Ok(v.clone()),
                    other => Err(format!("list entries must be numbers, found {other}")),
                })
                .collect::<Result<Vec<_>, _>>()?;
            Ok((vals, false))
        }
        other => Err(format!("unknown generator `{other}`; allowed: {KINDS}")),
    }
}

/// One axis of at most `max` values.
fn axis(name: &str, v: &toml::Value, max: usize) -> Result<Axis, String> {
    let (values, log) = match v {
        toml::Value::Table(t) => generator(t, max)?,
        toml::Value::Array(items) => {
            let mut values = Vec::new();
            let mut log = false;
            for item in items {
                match item {
                    toml::Value::Integer(_) | toml::Value::Float(_) => values.push(item.clone()),
                    toml::Value::Table(t) => {
                        let (v, l) = generator(t, max.saturating_sub(values.len()))?;
                        log |= l;
                        values.extend(v);
                    }
                    other => {
                        return Err(format!(
                            "axis entries are numbers or generator tables, found {other}"
                        ));
                    }
                }
            }
            (values, log)
        }
        other => {
            return Err(format!(
                "an axis is an array of values and generators or a generator table \
                 (e.g. {{ range = [3, 250] }}); found {other}"
            ));
        }
    };
    if values.is_empty() {
        return Err("the axis is empty".into());
    }
    if values.len() > max {
        return Err(format!(
            "{} values: too many (at most {max} fit here)",
            values.len()
        ));
    }
    // the first entry that is NaN or repeats an earlier one (numerically: 3 = 3.0, 0.0 = -0.0),
    // found in O(n log n): entries sorted by value then position, the second of each run of
    // equal values is a repeat of the first
    let nan = values
        .iter()
        .position(|x| number(x).is_some_and(f64::is_nan));
    let mut order: Vec<(f64, usize)> = values
        .iter()
        .enumerate()
        .filter_map(|(i, x)| number(x).filter(|f| !f.is_nan()).map(|f| (f + 0.0, i)))
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let repeat = order
        .windows(2)
        .enumerate()
        .filter(|(r, w)| w[0].0 == w[1].0 && (*r == 0 || order[r - 1].0 != w[0].0))
        .map(|(_, w)| (w[1].1, w[0].1))
        .min();
    match (nan, repeat) {
        (Some(n), r) if r.is_none_or(|(i, _)| n < i) => {
            return Err("NaN is not a grid value".into());
        }
        (_, Some((i, j))) => {
            return Err(format!(
                "value {} appears twice (entries {} and {}); each grid point must be distinct",
                text_of(&values[i]),
                j + 1,
                i + 1
            ));
        }
        _ => {}
    }
    Ok(Axis {
        name: name.to_string(),
        values,
        log,
    })
}

/// FNV-1a, 64 bits: a stable fingerprint (std's hasher is not stable across releases).
fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

fn toml_to_json(v: &toml::Value) -> Value {
    match v {
        toml::Value::String(s) => json!(s),
        toml::Value::Integer(i) => json!(i),
        toml::Value::Float(x) => json!(fmt_num(*x)),
        toml::Value::Boolean(b) => json!(b),
        toml::Value::Datetime(d) => json!(d.to_string()),
        toml::Value::Array(a) => Value::Array(a.iter().map(toml_to_json).collect()),
        toml::Value::Table(t) => Value::Object(
            t.iter()
                .map(|(k, x)| (k.clone(), toml_to_json(x)))
                .collect(),
        ),
    }
}

fn load(path: &Path) -> Result<Sweep> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow!("cannot read sweep file {}: {e}", path.display()))?;
    from_source(Source {
        path: path.to_path_buf(),
        text,
    })
}

fn from_source(src: Source) -> Result<Sweep> {
    from_source_with(src, MAX_POINTS)
}

/// `from_source` with at most `max_points` grid points.
fn from_source_with(src: Source, max_points: usize) -> Result<Sweep> {
    let sweep = build(src, max_points)?;
    // every point must at least parse as the command's options: fail before any file is written
    if let Some((i, (message, key))) = first_bad_point(&sweep) {
        let at = match &key {
            Some(k) if sweep.axes.iter().any(|a| &a.name == k) => {
                format!("{}: grid axis `{k}`", key_in(&sweep.src, "grid", k))
            }
            Some(k) => format!("{}: key `{k}`", key_in(&sweep.src, "", k)),
            None => sweep.src.path.display().to_string(),
        };
        bail!(
            "{at}: at {} of the grid: {message}",
            sweep.describe_point(i)
        );
    }
    let heaviest = heaviest_point(&sweep)?;
    Ok(Sweep { heaviest, ..sweep })
}

/// The memory of the heaviest point, after [`first_bad_point`] found every value valid.
/// Every grid value must also pass the command's checks that need no computation (options
/// that do not apply, caps on the work) before any file is written.
fn heaviest_point(sweep: &Sweep) -> Result<crate::limits::Need> {
    // Every grid value must parse as the command's option and pass the command's checks that
    // need no computation (options that do not apply, caps on the work) before any file is
    // written. The options are independent keys, so each value is checked once, with the
    // other axes at their first value (Σ of the axis sizes, not their product), and the memory
    // at the corner where every axis takes its largest value (each estimate grows with the
    // sizes it is made of).
    let mut points = Vec::new();
    for (j, axis) in sweep.axes.iter().enumerate() {
        for m in 0..axis.values.len() {
            let mut at = vec![0; sweep.axes.len()];
            at[j] = m;
            points.push(sweep.index_of(&at));
        }
    }
    let corner: Vec<usize> = sweep
        .axes
        .iter()
        .map(|a| {
            (0..a.values.len())
                .max_by(|&x, &y| {
                    let v = |i: usize| number(&a.values[i]).unwrap_or(f64::NEG_INFINITY);
                    v(x).total_cmp(&v(y))
                })
                .unwrap_or(0)
        })
        .collect();
    points.push(sweep.index_of(&corner));
    points.dedup();
    let mut heaviest = crate::limits::Need::new();
    for i in points {
        let t = sweep.table_at(i);
        if let Err((message, key)) = sweep.command.check(&t) {
            let at = match &key {
                Some(k) if sweep.axes.iter().any(|a| &a.name == k) => {
                    format!("{}: grid axis `{k}`", key_in(&sweep.src, "grid", k))
                }
                Some(k) => format!("{}: key `{k}`", key_in(&sweep.src, "", k)),
                None => sweep.src.path.display().to_string(),
            };
            bail!(
                "{at}: at {} of the grid: {message}",
                sweep.describe_point(i)
            );
        }
        match sweep.command.needs(&t, &sweep.src) {
            Ok(need) if need.total() > heaviest.total() => heaviest = need,
            Ok(_) => {}
            Err(e) => bail!("at {} of the grid: {e:#}", sweep.describe_point(i)),
        }
    }
    Ok(heaviest)
}

/// The first point, in grid order, whose options do not parse, with the message and the key
/// at fault. The options parse key by key, so whether a point parses depends on each of its
/// coordinates alone: point 0, then each axis's values with the other coordinates at their
/// first value, decide every point in Σ (axis lengths) checks instead of Π. The first failing
/// point is then point 0 if it fails, else the first bad value of the innermost axis that has
/// one (with every other coordinate at 0).
#[allow(clippy::type_complexity)]
fn first_bad_point(sweep: &Sweep) -> Option<(usize, (String, Option<String>))> {
    let fail = |i: usize| {
        sweep
            .command
            .check(&sweep.table_at(i))
            .err()
            .map(|e| (i, e))
    };
    fail(0).or_else(|| {
        let mut stride = 1; // points between consecutive values of an axis (row-major)
        sweep.axes.iter().rev().find_map(|axis| {
            let bad = (1..axis.values.len()).find_map(|j| fail(j * stride));
            stride *= axis.values.len();
            bad
        })
    })
}

/// A sweep file parsed, its axes expanded; the points are not checked yet.
fn build(src: Source, max_points: usize) -> Result<Sweep> {
    let mut table: toml::Table = crate::scenario::parse(&src)?;
    let command = match table.remove("command") {
        Some(toml::Value::String(s)) => Command::parse(&s).ok_or_else(|| {
            anyhow!(
                "{}: unknown command `{s}`; a sweep runs \"gait\", \"simulate\", \"wave\", \"fang\", \"optimize\" or \"load-curve\"",
                key_in(&src, "", "command")
            )
        })?,
        Some(other) => bail!(
            "{}: `command` must be a string (\"gait\", \"simulate\" or \"wave\"), found {other}",
            key_in(&src, "", "command")
        ),
        None => bail!(
            "{}: missing key `command`: the computation run at each point (\"gait\", \"simulate\" or \"wave\")",
            src.path.display()
        ),
    };
    let grid = match table.remove("grid") {
        Some(toml::Value::Table(t)) => t,
        Some(_) => bail!(
            "{}: `grid` must be a table ([grid])",
            key_in(&src, "", "grid")
        ),
        None => bail!(
            "{}: missing table [grid]: the axes of the sweep, e.g. segments = {{ range = [3, 250] }}",
            src.path.display()
        ),
    };
    if grid.is_empty() {
        bail!("{}: [grid] has no axes", key_in(&src, "", "grid"));
    }
    let settings = match table.remove("sweep") {
        Some(toml::Value::Table(t)) => t,
        Some(_) => bail!(
            "{}: `sweep` must be a table ([sweep])",
            key_in(&src, "", "sweep")
        ),
        None => toml::Table::new(),
    };
    let mut heatmap = None;
    let mut title = None;
    let mut checkpoint_every = 256usize;
    for (k, v) in &settings {
        match (k.as_str(), v) {
            ("heatmap", toml::Value::String(s)) => heatmap = Some(s.clone()),
            ("title", toml::Value::String(s)) => title = Some(s.clone()),
            ("checkpoint-every", toml::Value::Integer(i)) if *i >= 1 => {
                checkpoint_every = *i as usize
            }
            ("heatmap" | "title" | "checkpoint-every", other) => bail!(
                "{}: [sweep] {k} = {other} is not allowed: heatmap is a column name and title a string, checkpoint-every an integer ≥ 1",
                key_in(&src, "sweep", k)
            ),
            _ => bail!(
                "{}: unknown key `{k}` in [sweep]; allowed: heatmap, title, checkpoint-every",
                key_in(&src, "sweep", k)
            ),
        }
    }
    for k in ["out", "format"] {
        if table.contains_key(k) {
            bail!(
                "{}: `{k}` is not a sweep option: the sweep writes one CSV into `sweep --out DIR`",
                key_in(&src, "", k)
            );
        }
    }
    let mut axes: Vec<Axis> = Vec::new();
    // the product of the axis lengths may not exceed max_points: each axis gets the room the
    // axes before it leave, so that no axis is expanded beyond what the grid can hold
    let mut product = 1usize;
    for (name, v) in &grid {
        let at = || key_in(&src, "grid", name);
        if !command.numeric().contains(&name.as_str()) {
            bail!(
                "{}: grid key `{name}` is not a numeric option of `{}`; allowed: {}",
                at(),
                command.name(),
                command.numeric().join(", ")
            );
        }
        if table.contains_key(name) {
            bail!(
                "{}: `{name}` is both a fixed option ({}) and a grid axis; keep one",
                at(),
                key_in(&src, "", name)
            );
        }
        let a = axis(name, v, max_points / product)
            .map_err(|e| anyhow!("{}: grid axis `{name}`: {e}", at()))?;
        product *= a.values.len();
        if command.integer(name)
            && let Some(x) = a
                .values
                .iter()
                .find(|x| !matches!(x, toml::Value::Integer(_)))
        {
            bail!(
                "{}: grid axis `{name}` takes integers; {} is not one (use range or a list of integers)",
                at(),
                text_of(x)
            );
        }
        axes.push(a);
    }
    let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
    let count = axes
        .iter()
        .try_fold(1usize, |acc, a| acc.checked_mul(a.values.len()));
    match count {
        Some(c) if c <= max_points => {}
        Some(c) => bail!(
            "{}: the grid has {c} points ({}), more than the limit of {max_points}; split it into several sweeps",
            grid_at(&src),
            sizes.join(" × ")
        ),
        None => bail!(
            "{}: the grid has more than 2⁶⁴ points ({}), more than the limit of {max_points}",
            grid_at(&src),
            sizes.join(" × ")
        ),
    }
    let columns = command.outputs(&table);
    if let Some(h) = &heatmap {
        if axes.len() != 2 {
            bail!(
                "{}: [sweep] heatmap applies to a 2D grid; this grid has {} axis(es); drop heatmap",
                key_in(&src, "sweep", "heatmap"),
                axes.len()
            );
        }
        if !columns.contains(&h.as_str()) {
            bail!(
                "{}: [sweep] heatmap = \"{h}\" is not a numeric output of `{}`; allowed: {}",
                key_in(&src, "sweep", "heatmap"),
                command.name(),
                columns.join(", ")
            );
        }
    }
    let heatmap = heatmap.unwrap_or_else(|| command.default_heatmap(&table).to_string());
    let canonical = json!({
        "version": env!("CARGO_PKG_VERSION"),
        "command": command.name(),
        "fixed": toml_to_json(&toml::Value::Table(table.clone())),
        "axes": axes.iter().map(|a| json!({
            "name": a.name,
            "values": a.values.iter().map(text_of).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    let fingerprint = fnv1a(canonical.to_string().as_bytes());
    let sweep = Sweep {
        src,
        command,
        fixed: table,
        axes,
        heatmap,
        title,
        checkpoint_every,
        fingerprint,
        heaviest: crate::limits::Need::new(),
    };
    Ok(sweep)
}

/// `FILE:LINE:COL` of the `[grid]` header.
fn grid_at(src: &Source) -> String {
    let mut offset = 0;
    for line in src.text.split_inclusive('\n') {
        if line.trim_start().starts_with("[grid]") {
            return format!("{}: [grid]", src.position(offset));
        }
        offset += line.len();
    }
    format!("{}: [grid]", src.path.display())
}

/// The memory of a run: the heaviest point once per thread that computes at the same time,
/// and every point's outputs, held as text until the CSV is written.
fn check_memory(sweep: &Sweep, threads: usize, todo: usize) -> Result<()> {
    let at_once = threads.min(todo).max(1);
    let cells = sweep.command.outputs(&sweep.fixed).len() + sweep.axes.len();
    let points = sweep.points();
    sweep
        .heaviest
        .clone()
        .scaled(
            at_once as f64,
            &format!("× {at_once} points at once (--threads)"),
        )
        .add(
            grid_at(&sweep.src),
            format!("the grid's {points} points"),
            format!("their {cells} outputs each, in memory and in sweep.csv"),
            points as f64 * cells as f64 * crate::limits::SWEEP_PER_CELL,
        )
        .check()
}

const MANIFEST: &str = "manifest.json";
const CHECKPOINT: &str = "checkpoint.jsonl";
const CSV: &str = "sweep.csv";
/// A copy of the sweep file, so that `merge` needs nothing but the shard directories.
const COPY: &str = "sweep.toml";

/// What a run records about itself, to refuse resuming or merging foreign results.
#[derive(Debug, Clone, PartialEq)]
struct Manifest {
    fingerprint: String,
    points: usize,
    shard: Option<Shard>,
    complete: bool,
}

impl Manifest {
    fn to_json(&self, sweep: &Sweep) -> String {
        let v = json!({
            "fingerprint": self.fingerprint,
            "file": sweep.src.path.display().to_string(),
            "command": sweep.command.name(),
            "points": self.points,
            "axes": sweep.axes.iter().map(|a| json!({"name": a.name, "values": a.values.len()})).collect::<Vec<_>>(),
            "shard": self.shard.map(|s| json!([s.k, s.m])),
            "complete": self.complete,
        });
        serde_json::to_string_pretty(&v).expect("serialisable") + "\n"
    }

    fn read(dir: &Path) -> Result<Option<Manifest>> {
        let path = dir.join(MANIFEST);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(anyhow!("cannot read {}: {e}", path.display())),
        };
        let v: Value = serde_json::from_str(&text)
            .map_err(|e| anyhow!("{} is not a sweep manifest: {e}", path.display()))?;
        let bad = || anyhow!("{} is not a sweep manifest", path.display());
        let shard = match &v["shard"] {
            Value::Null => None,
            Value::Array(a) if a.len() == 2 => Some(Shard {
                k: a[0].as_u64().ok_or_else(bad)? as usize,
                m: a[1].as_u64().ok_or_else(bad)? as usize,
            }),
            _ => return Err(bad()),
        };
        Ok(Some(Manifest {
            fingerprint: v["fingerprint"].as_str().ok_or_else(bad)?.to_string(),
            points: v["points"].as_u64().ok_or_else(bad)? as usize,
            shard,
            complete: v["complete"].as_bool().ok_or_else(bad)?,
        }))
    }
}

/// A point's stored result: its scalar outputs, or the error that stopped it.
type Outcome = Result<BTreeMap<String, String>, String>;

fn record(i: usize, o: &Outcome) -> String {
    let v = match o {
        Ok(cells) => json!({"i": i, "ok": cells}),
        Err(e) => json!({"i": i, "error": e}),
    };
    v.to_string() + "\n"
}

/// Reads a checkpoint; a torn last line (a crash mid-write) is dropped and cut off the file.
fn read_checkpoint(dir: &Path, points: usize) -> Result<BTreeMap<usize, Outcome>> {
    let path = dir.join(CHECKPOINT);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => return Err(anyhow!("cannot read {}: {e}", path.display())),
    };
    let complete_len = text.rfind('\n').map(|i| i + 1).unwrap_or(0);
    if complete_len < text.len() {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .with_context(|| format!("cannot repair {}", path.display()))?;
        f.set_len(complete_len as u64)?;
    }
    let mut done = BTreeMap::new();
    for (n, line) in text[..complete_len].lines().enumerate() {
        let v: Value = serde_json::from_str(line)
            .map_err(|e| anyhow!("{}:{}: corrupt checkpoint line: {e}", path.display(), n + 1))?;
        let i = v["i"]
            .as_u64()
            .map(|i| i as usize)
            .filter(|&i| i < points)
            .ok_or_else(|| anyhow!("{}:{}: bad point index", path.display(), n + 1))?;
        let outcome = if let Some(e) = v["error"].as_str() {
            Err(e.to_string())
        } else if let Value::Object(m) = &v["ok"] {
            Ok(m.iter()
                .map(|(k, x)| (k.clone(), x.as_str().unwrap_or_default().to_string()))
                .collect())
        } else {
            bail!("{}:{}: corrupt checkpoint line", path.display(), n + 1);
        };
        done.entry(i).or_insert(outcome);
    }
    Ok(done)
}

/// The CSV of a sweep from the outcomes of its points (all of them, or one shard's), in grid
/// order: the axes, then every output column any point produced (sorted), then `error` when a
/// point failed.
fn assemble(sweep: &Sweep, done: &BTreeMap<usize, Outcome>) -> Result<String> {
    let snake: Vec<String> = sweep
        .axes
        .iter()
        .map(|a| a.name.replace('-', "_"))
        .collect();
    let mut columns: std::collections::BTreeSet<&str> = Default::default();
    let mut failed = false;
    for o in done.values() {
        match o {
            Ok(cells) => columns.extend(cells.keys().map(String::as_str)),
            Err(_) => failed = true,
        }
    }
    // the summaries echo their inputs: the axis columns come first, once, and the fixed
    // options (constant, recorded in sweep.toml) are left out
    let fixed: Vec<String> = sweep.fixed.keys().map(|k| k.replace('-', "_")).collect();
    let outputs: Vec<&str> = columns
        .into_iter()
        .filter(|c| *c != "command" && !snake.iter().chain(&fixed).any(|s| s == c))
        .collect();
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let mut header: Vec<&str> = sweep.axes.iter().map(|a| a.name.as_str()).collect();
    header.extend(outputs.iter());
    if failed {
        header.push("error");
    }
    w.write_record(&header)?;
    for (&i, o) in done {
        let mut row: Vec<String> = sweep.coordinates(i).into_iter().map(text_of).collect();
        match o {
            Ok(cells) => {
                row.extend(
                    outputs
                        .iter()
                        .map(|c| cells.get(*c).cloned().unwrap_or_default()),
                );
                if failed {
                    row.push(String::new());
                }
            }
            Err(e) => {
                row.extend(outputs.iter().map(|_| String::new()));
                row.push(e.clone());
            }
        }
        w.write_record(&row)?;
    }
    let bytes = w.into_inner().map_err(|e| anyhow!("{e}"))?;
    Ok(String::from_utf8(bytes)?)
}

/// A sweep run in memory (no checkpoint, no files), for `reproduce`.
pub struct Evaluated {
    /// `sweep.csv` as a file run would write it.
    pub csv: String,
    /// Per point, in grid order: the axis values and then the outputs, by column name.
    pub rows: Vec<BTreeMap<String, String>>,
    /// The heatmap of a 2D grid.
    pub heatmap: Option<Heatmap>,
}

/// Runs the sweep text `src` in the current rayon pool. A failed point is an error here: the
/// embedded sweeps of `reproduce` must succeed everywhere.
pub fn evaluate(src: Source) -> Result<Evaluated> {
    let sweep = from_source(src)?;
    let results: Vec<(usize, Outcome)> = (0..sweep.points())
        .into_par_iter()
        .map(|i| {
            let o = sweep
                .command
                .evaluate(&sweep.table_at(i), &sweep.src)
                .map_err(|e| format!("{e:#}"));
            (i, o)
        })
        .collect();
    let mut rows = Vec::with_capacity(results.len());
    for (i, o) in &results {
        match o {
            Ok(cells) => {
                let mut row = cells.clone();
                for (axis, v) in sweep.axes.iter().zip(sweep.coordinates(*i)) {
                    row.insert(axis.name.clone(), text_of(v));
                }
                rows.push(row);
            }
            Err(e) => bail!(
                "{}: {}: {e}",
                sweep.src.path.display(),
                sweep.describe_point(*i)
            ),
        }
    }
    let done: BTreeMap<usize, Outcome> = results.into_iter().collect();
    Ok(Evaluated {
        csv: assemble(&sweep, &done)?,
        rows,
        heatmap: heatmap_of(&sweep, &done),
    })
}

/// A sweep file parsed and checked as `peristalsis sweep` checks it before it writes anything
/// (the file, the `[grid]` and `[sweep]` tables, and every point against the command's
/// options), with no point run: for fuzzing and tests.
pub struct Plan(Sweep);

impl Plan {
    /// The number of grid points.
    pub fn points(&self) -> usize {
        self.0.points()
    }
    /// The options of point `i` (`i < points()`, grid order): fixed keys and axis values.
    pub fn point(&self, i: usize) -> toml::Table {
        self.0.table_at(i)
    }
    /// The axes in declaration order: name and number of values.
    pub fn axes(&self) -> Vec<(&str, usize)> {
        self.0
            .axes
            .iter()
            .map(|a| (a.name.as_str(), a.values.len()))
            .collect()
    }
    /// The column a 2D heatmap draws.
    pub fn heatmap(&self) -> &str {
        &self.0.heatmap
    }
    /// The fingerprint `manifest.json` records.
    pub fn fingerprint(&self) -> &str {
        &self.0.fingerprint
    }
}

/// Parses and checks the sweep text `src` (see [`Plan`]) as `peristalsis sweep` does, but
/// with at most `max_points` points instead of [`MAX_POINTS`] (a fuzzer's size cap).
pub fn plan(src: Source, max_points: usize) -> Result<Plan> {
    from_source_with(src, max_points.min(MAX_POINTS)).map(Plan)
}

/// The data of a 2D sweep's heatmap: `None` for another grid, or when no point has a number
/// in the heatmap's column (every point failed).
fn heatmap_of(sweep: &Sweep, done: &BTreeMap<usize, Outcome>) -> Option<Heatmap> {
    if sweep.axes.len() != 2 {
        return None;
    }
    let column = &sweep.heatmap;
    let (ny, nx) = (sweep.axes[0].values.len(), sweep.axes[1].values.len());
    let mut cells = vec![None; nx * ny];
    let mut seen = false;
    for (&i, o) in done {
        if let Ok(c) = o
            && let Some(text) = c.get(column)
        {
            seen = true;
            cells[i] = text.parse::<f64>().ok().filter(|x| x.is_finite());
        }
    }
    if !seen {
        return None;
    }
    let nums = |a: &Axis| a.values.iter().map(|v| number(v).unwrap_or(0.0)).collect();
    let fixed: Vec<String> = sweep
        .fixed
        .iter()
        .map(|(k, v)| format!("{k} = {}", toml_to_json(v).to_string().trim_matches('"')))
        .collect();
    let map = Heatmap {
        title: sweep.title.clone().unwrap_or_else(|| {
            format!(
                "{column} over {} and {}",
                sweep.axes[0].name, sweep.axes[1].name
            )
        }),
        caption: format!("{}: {}", sweep.command.name(), fixed.join(", ")),
        x_label: sweep.axes[1].name.clone(),
        y_label: sweep.axes[0].name.clone(),
        x_values: nums(&sweep.axes[1]),
        y_values: nums(&sweep.axes[0]),
        x_log: sweep.axes[1].log,
        y_log: sweep.axes[0].log,
        value_label: column.clone(),
        values: cells,
        nx,
        ny,
        diverging: false,
    };
    Some(map)
}

/// The data of a heatmap (a 2D sweep's column over its two axes); the figures crate draws it.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    pub title: String,
    pub caption: String,
    pub x_label: String,
    pub y_label: String,
    /// The axis values, one per column / row.
    pub x_values: Vec<f64>,
    pub y_values: Vec<f64>,
    /// The axis holds log-spaced values (cells by index are then a log scale).
    pub x_log: bool,
    pub y_log: bool,
    pub value_label: String,
    /// Row-major, `ny` rows (y index outer) of `nx` columns; `None` for a failed point.
    pub values: Vec<Option<f64>>,
    pub nx: usize,
    pub ny: usize,
    /// A diverging blue–white–red map symmetric about 0 (signed data such as a strain) instead
    /// of viridis over the data range.
    pub diverging: bool,
}

/// Progress of a sweep, reported from the worker threads as points complete.
pub trait Progress: Sync {
    /// `total` points are about to be computed (after a resume, only the missing ones).
    fn start(&self, _total: usize) {}
    /// One more point is done.
    fn point_done(&self) {}
    /// Every point is done (the CSV is then written).
    fn finish(&self) {}
    /// Whether to stop: asked before each point, and the run then ends with [`Interrupted`]
    /// after writing the points already done to the checkpoint (`resume` finishes it). The
    /// points in flight complete first, so a stop takes at most the time of one point.
    fn cancelled(&self) -> bool {
        false
    }
}

/// A run stopped by [`Progress::cancelled`]: the points done are in the checkpoint.
#[derive(Debug)]
pub struct Interrupted {
    /// Points of this run in the checkpoint (done before and now).
    pub done: usize,
    /// Points this run computes in all.
    pub points: usize,
    pub dir: PathBuf,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "interrupted: {} of {} points are done in {}; resume to finish",
            self.done,
            self.points,
            self.dir.display()
        )
    }
}

impl std::error::Error for Interrupted {}

/// No progress reports.
pub struct Silent;
impl Progress for Silent {}

/// How a sweep file is run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output directory [default: `out/<file stem>`, see [`default_out`]].
    pub out: Option<PathBuf>,
    /// Finish an interrupted sweep in `out`.
    pub resume: bool,
    /// Run only the points whose index is K modulo M.
    pub shard: Option<Shard>,
    /// Worker threads [default: one per core].
    pub threads: Option<usize>,
}

/// What a finished sweep wrote.
#[derive(Debug, Clone)]
pub struct Finished {
    /// The output directory.
    pub dir: PathBuf,
    /// `dir/sweep.csv`.
    pub csv: PathBuf,
    /// Points in the CSV.
    pub points: usize,
    /// The heatmap of a 2D grid (unsharded runs only; the front end draws it into `dir`).
    pub heatmap: Option<Heatmap>,
    /// The heatmap's column, when the grid is 2D but no point has a number there.
    pub heatmap_missing: Option<String>,
    /// Points that failed, in grid order, with the point described and the message; the CSV
    /// holds them with the message in its `error` column.
    pub failed: Vec<String>,
}

impl Finished {
    /// `Err(PointsFailed)` when points failed (the CSV is written either way).
    pub fn into_result(self) -> Result<Self> {
        match self.failed.first() {
            Some(first) => Err(PointsFailed {
                failed: self.failed.len(),
                total: self.points,
                csv: self.csv.clone(),
                first: first.clone(),
            }
            .into()),
            None => Ok(self),
        }
    }
}

/// The default output directory of the sweep file `file`: `out/<file stem>`.
pub fn default_out(file: &Path) -> PathBuf {
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "sweep".into());
    PathBuf::from("out").join(stem)
}

/// Runs the sweep file `file` as `peristalsis sweep` does: checks it whole, then computes the
/// points (in parallel, checkpointed after every chunk), writes `sweep.csv` in grid order and
/// marks the manifest complete. Points that fail are recorded in [`Finished::failed`].
pub fn run(file: &Path, o: &RunOptions, progress: &dyn Progress) -> Result<Finished> {
    run_sweep(load(file)?, o, progress)
}

/// [`run`] for a sweep given as text (e.g. built by a front end; its messages name
/// `src.path`, its relative paths resolve against `src.base_dir()`). Without `o.out` the
/// directory is [`default_out`] of `src.path`.
pub fn run_source(src: Source, o: &RunOptions, progress: &dyn Progress) -> Result<Finished> {
    run_sweep(from_source(src)?, o, progress)
}

fn run_sweep(sweep: Sweep, o: &RunOptions, progress: &dyn Progress) -> Result<Finished> {
    let file = sweep.src.path.clone();
    let file = file.as_path();
    let dir = o.out.clone().unwrap_or_else(|| default_out(file));
    let threads = match o.threads {
        Some(0) => bail!("option --threads: 0 is not allowed: at least 1 thread"),
        Some(t) => t,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let points = sweep.points();
    // before any file is written: the points this run computes, `threads` of them at once
    let mine_count = match o.shard {
        Some(sh) => points.saturating_sub(sh.k).div_ceil(sh.m),
        None => points,
    };
    check_memory(&sweep, threads, mine_count)?;
    let manifest = Manifest {
        fingerprint: sweep.fingerprint.clone(),
        points,
        shard: o.shard,
        complete: false,
    };
    std::fs::create_dir_all(&dir).with_context(|| {
        format!(
            "option --out: cannot create output directory {}",
            dir.display()
        )
    })?;
    let existing = Manifest::read(&dir)?;
    match (&existing, o.resume) {
        (Some(m), true) => {
            if m.fingerprint != manifest.fingerprint || m.points != points {
                bail!(
                    "{} holds results of a different sweep (fingerprint {} vs {} of {}); refusing to mix them: use another --out",
                    dir.display(),
                    m.fingerprint,
                    manifest.fingerprint,
                    file.display()
                );
            }
            if m.shard != o.shard {
                let show = |s: Option<Shard>| {
                    s.map(|s| format!("--shard {}/{}", s.k, s.m))
                        .unwrap_or_else(|| "no --shard".into())
                };
                bail!(
                    "{} was written with {}, not {}; resume it with the same shard",
                    dir.display(),
                    show(m.shard),
                    show(o.shard)
                );
            }
        }
        (Some(_), false) => bail!(
            "{} already holds a sweep ({MANIFEST}); pass --resume to finish it, or choose another --out (nothing was overwritten)",
            dir.display()
        ),
        (None, _) => {
            if dir.join(CHECKPOINT).exists() {
                bail!(
                    "{} has a {CHECKPOINT} but no {MANIFEST}; refusing to guess whose it is",
                    dir.display()
                );
            }
            write_atomic(&dir, COPY, &sweep.src.text)?;
            write_atomic(&dir, MANIFEST, &manifest.to_json(&sweep))?;
        }
    }
    let mine = |i: &usize| o.shard.is_none_or(|s| i % s.m == s.k);
    let mut done = read_checkpoint(&dir, points)?;
    done.retain(|i, _| mine(i));
    let todo: Vec<usize> = (0..points)
        .filter(|i| mine(i) && !done.contains_key(i))
        .collect();

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow!("cannot start {threads} threads: {e}"))?;
    if !todo.is_empty() {
        progress.start(todo.len());
    }
    let mut log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(dir.join(CHECKPOINT))
        .with_context(|| format!("cannot write {}", dir.join(CHECKPOINT).display()))?;
    let mut last_sync = std::time::Instant::now();
    for chunk in todo.chunks(sweep.checkpoint_every.max(1)) {
        // a cancelled run skips the points not started; those done are written as usual
        let results: Vec<(usize, Outcome)> = pool.install(|| {
            chunk
                .par_iter()
                .filter_map(|&i| {
                    if progress.cancelled() {
                        return None;
                    }
                    let o = sweep
                        .command
                        .evaluate(&sweep.table_at(i), &sweep.src)
                        .map_err(|e| format!("{e:#}"));
                    progress.point_done();
                    Some((i, o))
                })
                .collect()
        });
        let mut text = String::new();
        for (i, o) in &results {
            text.push_str(&record(*i, o));
        }
        log.write_all(text.as_bytes())
            .with_context(|| format!("cannot write {}", dir.join(CHECKPOINT).display()))?;
        if last_sync.elapsed().as_secs_f64() > 2.0 {
            log.sync_data()?;
            last_sync = std::time::Instant::now();
        }
        done.extend(results);
        if progress.cancelled() {
            log.sync_data()?;
            return Err(Interrupted {
                done: done.len(),
                points: done.len() + todo.iter().filter(|i| !done.contains_key(i)).count(),
                dir,
            }
            .into());
        }
    }
    log.sync_data()?;
    progress.finish();
    finish(&sweep, &done, &dir, o.shard, &manifest)
}

/// Writes the CSV, marks the manifest complete and says what was written.
fn finish(
    sweep: &Sweep,
    done: &BTreeMap<usize, Outcome>,
    dir: &Path,
    shard: Option<Shard>,
    manifest: &Manifest,
) -> Result<Finished> {
    let csv = assemble(sweep, done)?;
    write_atomic(dir, CSV, &csv)?;
    let heatmap = if shard.is_none() {
        heatmap_of(sweep, done)
    } else {
        None
    };
    let heatmap_missing = (shard.is_none() && sweep.axes.len() == 2 && heatmap.is_none())
        .then(|| sweep.heatmap.clone());
    let complete = Manifest {
        complete: true,
        ..manifest.clone()
    };
    write_atomic(dir, MANIFEST, &complete.to_json(sweep))?;
    let failed = done
        .iter()
        .filter_map(|(i, o)| {
            o.as_ref()
                .err()
                .map(|e| format!("{}: {e}", sweep.describe_point(*i)))
        })
        .collect();
    Ok(Finished {
        dir: dir.to_path_buf(),
        csv: dir.join(CSV),
        points: done.len(),
        heatmap,
        heatmap_missing,
        failed,
    })
}

/// A sweep that ran to the end with points that failed: its CSV is written (the failed points'
/// messages in the `error` column); the command line exits with status 3.
#[derive(Debug)]
pub struct PointsFailed {
    pub failed: usize,
    pub total: usize,
    pub csv: PathBuf,
    /// The first failed point and its message.
    pub first: String,
}

impl std::fmt::Display for PointsFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of {} points failed; {} is written, with their messages in the `error` column; the first, {}",
            self.failed,
            self.total,
            self.csv.display(),
            self.first
        )
    }
}

impl std::error::Error for PointsFailed {}

/// What [`merge`] produced.
#[derive(Debug)]
pub enum Merged {
    /// No output directory: the CSV a single run writes.
    Csv(String),
    /// Written into the output directory, as a single run writes it.
    Written(Box<Finished>),
}

/// Joins the shard directories `dirs` of one sweep (`peristalsis merge`): into `out` as a single
/// run would write it, or, without `out`, as the CSV text.
pub fn merge(dirs: &[PathBuf], out: Option<&Path>) -> Result<Merged> {
    let mut first: Option<(PathBuf, Manifest)> = None;
    let mut seen = BTreeMap::new();
    let mut done = BTreeMap::new();
    if dirs.is_empty() {
        bail!("merge needs at least one shard directory");
    }
    for dir in dirs {
        let m = Manifest::read(dir)?
            .ok_or_else(|| anyhow!("{} is not a sweep directory (no {MANIFEST})", dir.display()))?;
        let shard = m.shard.unwrap_or(Shard { k: 0, m: 1 });
        if let Some((d0, m0)) = &first {
            if m0.fingerprint != m.fingerprint || m0.points != m.points {
                bail!(
                    "{} and {} hold different sweeps (fingerprints {} and {}); refusing to merge them",
                    d0.display(),
                    dir.display(),
                    m0.fingerprint,
                    m.fingerprint
                );
            }
            let m0s = m0.shard.unwrap_or(Shard { k: 0, m: 1 });
            if m0s.m != shard.m {
                bail!(
                    "{} is shard {}/{} but {} is shard {}/{}: shards of one split only",
                    d0.display(),
                    m0s.k,
                    m0s.m,
                    dir.display(),
                    shard.k,
                    shard.m
                );
            }
        } else {
            first = Some((dir.clone(), m.clone()));
        }
        if !m.complete {
            bail!(
                "{} is incomplete (shard {}/{}): finish it with `peristalsis sweep FILE --out {} --shard {}/{} --resume`",
                dir.display(),
                shard.k,
                shard.m,
                dir.display(),
                shard.k,
                shard.m
            );
        }
        if let Some(other) = seen.insert(shard.k, dir.clone()) {
            bail!(
                "{} and {} are both shard {}/{}",
                other.display(),
                dir.display(),
                shard.k,
                shard.m
            );
        }
        let part = read_checkpoint(dir, m.points)?;
        done.extend(part.into_iter().filter(|(i, _)| i % shard.m == shard.k));
    }
    let (dir0, m0) = first.expect("at least one directory");
    let total = m0.shard.map(|s| s.m).unwrap_or(1);
    let missing: Vec<usize> = (0..total).filter(|k| !seen.contains_key(k)).collect();
    if !missing.is_empty() {
        bail!(
            "shards {missing:?} of {total} are missing; merge needs all of 0/{total} … {}/{total}",
            total - 1
        );
    }
    if done.len() != m0.points {
        bail!(
            "the shards hold {} of {} points; their checkpoints are incomplete",
            done.len(),
            m0.points
        );
    }
    // the copy of the sweep file in the first shard gives the axes and the columns
    let sweep = load(&dir0.join(COPY))?;
    if sweep.fingerprint != m0.fingerprint {
        bail!(
            "{} does not match the shards' fingerprint ({} vs {}); refusing to merge",
            dir0.join(COPY).display(),
            sweep.fingerprint,
            m0.fingerprint
        );
    }
    match out {
        None => Ok(Merged::Csv(assemble(&sweep, &done)?)),
        Some(out) => {
            std::fs::create_dir_all(out)
                .with_context(|| format!("cannot create output directory {}", out.display()))?;
            if Manifest::read(out)?.is_some() {
                bail!(
                    "{} already holds a sweep ({MANIFEST}); choose another --out (nothing was overwritten)",
                    out.display()
                );
            }
            let mut text = String::new();
            for (i, o) in &done {
                text.push_str(&record(*i, o));
            }
            write_atomic(out, CHECKPOINT, &text)?;
            write_atomic(out, COPY, &sweep.src.text)?;
            let manifest = Manifest {
                fingerprint: m0.fingerprint.clone(),
                points: m0.points,
                shard: None,
                complete: false,
            };
            finish(&sweep, &done, out, None, &manifest).map(|f| Merged::Written(Box::new(f)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn src(text: &str) -> Source {
        Source {
            path: "t.toml".into(),
            text: text.into(),
        }
    }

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

    #[test]
    fn generators() {
        let t: toml::Table = toml::from_str(
            "a = { range = [3, 9, 3] }\nb = [0.0, { logspace = [0.01, 100.0, 5] }]\nc = { linspace = [0.0, 1.0, 5] }",
        )
        .unwrap();
        let a = axis("a", &t["a"], MAX_POINTS).unwrap();
        assert_eq!(
            a.values.iter().map(text_of).collect::<Vec<_>>(),
            ["3", "6", "9"]
        );
        let b = axis("b", &t["b"], MAX_POINTS).unwrap();
        let bv: Vec<f64> = b.values.iter().map(|v| number(v).unwrap()).collect();
        assert_eq!(bv[0], 0.0);
        assert_eq!(bv[1], 0.01);
        assert_eq!(bv[5], 100.0);
        for (x, e) in bv[1..].iter().zip([1e-2, 1e-1, 1.0, 1e1, 1e2]) {
            assert!((x / e - 1.0).abs() < 1e-14, "{x} vs {e}");
        }
        assert!(b.log);
        let c = axis("c", &t["c"], MAX_POINTS).unwrap();
        let cv: Vec<f64> = c.values.iter().map(|v| number(v).unwrap()).collect();
        assert_eq!(cv, [0.0, 0.25, 0.5, 0.75, 1.0]);
    }

    #[test]
    fn bad_axes_are_refused_with_the_reason() {
        for (text, needle) in [
            ("a = { range = [9, 3] }", "reversed"),
            ("a = { range = [3, 9, 0] }", "step"),
            ("a = { logspace = [0.0, 1.0, 5] }", "positive"),
            ("a = { logspace = [-1.0, 1.0, 5] }", "positive"),
            ("a = { linspace = [1.0, 0.0, 5] }", "reversed"),
            ("a = { linspace = [0.0, 1.0, 1] }", "≥ 2"),
            ("a = []", "empty"),
            ("a = { list = [] }", "empty"),
            ("a = [1.0, 1.0]", "twice"),
            ("a = { ranges = [1, 2] }", "unknown generator"),
            ("a = \"x\"", "axis"),
        ] {
            let t: toml::Table = toml::from_str(text).unwrap();
            let e = axis("a", &t["a"], MAX_POINTS).unwrap_err();
            assert!(e.contains(needle), "{text}: {e}");
        }
    }

    #[test]
    fn grid_order_is_row_major_in_declaration_order() {
        let text = "command = \"gait\"\nlength = 1.0\np = 3\n[grid]\nw = [1.0, 2.0, 3.0]\nsegments = [4, 5]\n";
        let dir = std::env::temp_dir().join(format!("sweep-order-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("s.toml");
        std::fs::write(&f, text).unwrap();
        let s = load(&f).unwrap();
        let pts: Vec<(String, String)> = (0..s.points())
            .map(|i| {
                let c = s.coordinates(i);
                (text_of(c[0]), text_of(c[1]))
            })
            .collect();
        assert_eq!(pts[0], ("1.0".into(), "4".into()));
        assert_eq!(pts[1], ("1.0".into(), "5".into()));
        assert_eq!(pts[5], ("3.0".into(), "5".into()));
        assert_eq!(key_in(&src(text), "grid", "segments"), "t.toml:6:1");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Fuzz harness, by review (FUZZING.md): `to − from` overflowed i64 for bounds of
    /// opposite signs (a panic with overflow checks, a wrong "axis is empty" without), and so
    /// could `i · step`.
    #[test]
    fn ranges_with_bounds_of_opposite_signs() {
        let t: toml::Table = toml::from_str(
            "a = { range = [-9223372036854775808, 9223372036854775807] }\n\
             b = { range = [-9000000000000000000, 9000000000000000000, 9000000000000000000] }",
        )
        .unwrap();
        let e = axis("a", &t["a"], MAX_POINTS).unwrap_err();
        assert!(e.contains("18446744073709551616 values: too many"), "{e}");
        let b = axis("b", &t["b"], MAX_POINTS).unwrap();
        let bv: Vec<String> = b.values.iter().map(text_of).collect();
        assert_eq!(bv, ["-9000000000000000000", "0", "9000000000000000000"]);
    }

    /// The first NaN or repeated entry, by the pairwise scan the O(n log n) search replaced.
    fn pairwise(values: &[toml::Value]) -> Option<String> {
        for (i, x) in values.iter().enumerate() {
            if number(x).is_some_and(f64::is_nan) {
                return Some("NaN is not a grid value".into());
            }
            if let Some(j) = values[..i].iter().position(|y| number(y) == number(x)) {
                return Some(format!(
                    "value {} appears twice (entries {} and {}); each grid point must be distinct",
                    text_of(x),
                    j + 1,
                    i + 1
                ));
            }
        }
        None
    }

    /// Fuzz finding (`sweep`): the repeat check compared every pair of values (a range of
    /// 30000 took 80 s in the fuzz build); the sorted search must report what the scan did.
    #[test]
    fn repeats_and_nan_are_reported_as_the_pairwise_scan_did() {
        let pool = [
            toml::Value::Integer(3),
            toml::Value::Float(3.0),
            toml::Value::Float(0.0),
            toml::Value::Float(-0.0),
            toml::Value::Integer(0),
            toml::Value::Float(f64::NAN),
            toml::Value::Float(2.5),
            toml::Value::Integer(-7),
        ];
        // every sequence of up to 4 entries from the pool
        let mut seqs: Vec<Vec<usize>> = vec![vec![]];
        let mut checked = 0;
        for _ in 0..4 {
            seqs = seqs
                .iter()
                .flat_map(|s| (0..pool.len()).map(move |k| [s.clone(), vec![k]].concat()))
                .collect();
            for s in &seqs {
                let values: Vec<toml::Value> = s.iter().map(|&k| pool[k].clone()).collect();
                let got = axis("a", &toml::Value::Array(values.clone()), MAX_POINTS).err();
                assert_eq!(got, pairwise(&values), "{values:?}");
                checked += 1;
            }
        }
        assert_eq!(checked, 8 + 64 + 512 + 4096);
        // and a long axis, repeating its 3rd value at the end
        let t: toml::Table = toml::from_str("a = [{ range = [0, 999999] }, 2]").unwrap();
        let e = axis("a", &t["a"], MAX_POINTS).unwrap_err();
        assert!(
            e.contains("value 2 appears twice (entries 3 and 1000001)"),
            "{e}"
        );
    }

    /// Fuzz finding (`sweep`): the points were checked one by one, Π (axis lengths) parses of
    /// the options (the Figure 10 sweep, 49 600 points, took 13 s in the fuzz build). Now Σ:
    /// this grid of 464³ ≈ 10⁸ points is checked in 1 390 parses.
    #[test]
    fn a_grid_is_checked_axis_by_axis() {
        let text = "command = \"gait\"\nlength = 1.0\nw = 1.0\n[grid]\n\
                    segments = { range = [3, 466] }\np = { linspace = [2.0, 50.0, 464] }\n\
                    period = { logspace = [0.1, 10.0, 464] }\n";
        let s = from_source(src(text)).unwrap();
        assert_eq!(s.points(), 464 * 464 * 464);
    }

    /// The point the axis-by-axis check names is the first failing one in grid order, the one
    /// checking every point finds.
    #[test]
    fn the_first_failing_point_is_the_one_a_full_scan_finds() {
        // bad values: segments −1 (not a count), p −2 (p < 0) and a period that is a string
        // is not possible on an axis, so two kinds of failures on three axes
        let cases = [
            ("[4, 5, -1, 6]", "[2.0, 3.0]", "[1.0, 2.0, 3.0]"),
            ("[4, 5, -1, 6]", "[2.0, -2.0, 3.0]", "[1.0, 2.0]"),
            ("[-1, 5]", "[2.0, 3.0]", "[1.0, 2.0]"),
            ("[4, 5]", "[2.0, 3.0, -2.0]", "[1.0, 2.0]"),
            ("[4, 5]", "[2.0, 3.0]", "[1.0, 2.0]"),
        ];
        for (seg, p, period) in cases {
            let text = format!(
                "command = \"gait\"\nlength = 1.0\nw = 1.0\n[grid]\nsegments = {seg}\np = {p}\nperiod = {period}\n"
            );
            let sweep = build(src(&text), MAX_POINTS).unwrap();
            let full = (0..sweep.points()).find_map(|i| {
                sweep
                    .command
                    .check(&sweep.table_at(i))
                    .err()
                    .map(|e| (i, e))
            });
            assert_eq!(first_bad_point(&sweep), full, "{text}");
        }
    }

    /// A grid may not expand an axis beyond the points the axes before it leave.
    #[test]
    fn an_axis_gets_the_room_the_earlier_axes_leave() {
        let text = "command = \"gait\"\nlength = 1.0\np = 3\nw = 1.0\n[grid]\n\
                    segments = { range = [3, 102] }\nperiod = [0.5, { linspace = [1.0, 2.0, 10] }]\n";
        let e = match from_source_with(src(text), 1000) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("a grid of 1100 points passed a limit of 1000"),
        };
        assert!(
            e.contains("grid axis `period`") && e.contains("9 values of this axis fit"),
            "{e}"
        );
        assert!(from_source_with(src(text), 1100).is_ok());
    }

    #[test]
    fn shard_syntax() {
        assert_eq!("1/4".parse::<Shard>().unwrap(), Shard { k: 1, m: 4 });
        assert!("3/2".parse::<Shard>().is_err());
        assert!("2/2".parse::<Shard>().is_err());
        assert!("0/0".parse::<Shard>().is_err());
        assert!("a/b".parse::<Shard>().is_err());
    }

    /// A run stopped through `Progress::cancelled` keeps the points it finished in the
    /// checkpoint, writes no CSV, ends with `Interrupted`, and a resume completes it to the
    /// CSV of an uninterrupted run, byte for byte.
    #[test]
    fn a_cancelled_run_resumes_to_the_same_csv() {
        use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
        struct StopAfter(AtomicUsize, usize);
        impl Progress for StopAfter {
            fn point_done(&self) {
                self.0.fetch_add(1, Relaxed);
            }
            fn cancelled(&self) -> bool {
                self.0.load(Relaxed) >= self.1
            }
        }
        let text = "command = \"gait\"\nlength = 1.0\np = 100\nw = 1.0\n[grid]\n\
                    segments = { range = [3, 40] }\n[sweep]\ncheckpoint-every = 5\n";
        let dir = tempfile::tempdir().unwrap();
        let o = |sub: &str, resume| RunOptions {
            out: Some(dir.path().join(sub)),
            resume,
            shard: None,
            threads: Some(2),
        };
        let whole = run_source(src(text), &o("whole", false), &Silent).unwrap();
        let e = run_source(
            src(text),
            &o("cut", false),
            &StopAfter(AtomicUsize::new(0), 7),
        )
        .unwrap_err();
        let i = e
            .downcast_ref::<Interrupted>()
            .expect("an Interrupted error");
        assert!(i.done >= 7 && i.done < 38 && i.points == 38, "{i}");
        let cut = dir.path().join("cut");
        assert!(!cut.join(CSV).exists());
        let log = std::fs::read_to_string(cut.join(CHECKPOINT)).unwrap();
        assert_eq!(log.lines().count(), i.done);
        let resumed = run_source(src(text), &o("cut", true), &Silent).unwrap();
        assert_eq!(
            std::fs::read(&resumed.csv).unwrap(),
            std::fs::read(&whole.csv).unwrap()
        );
    }
}
