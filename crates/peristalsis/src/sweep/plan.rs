//! A sweep file read and checked whole before any point runs: the command, the `[grid]` axes
//! and the `[sweep]` settings, every grid value against the command's options and checks (each
//! value once), the memory of the heaviest point, and the fingerprint that identifies the sweep
//! in `manifest.json`. Errors name the file, line and key. The plan holds the typed options of
//! point 0 and the outputs wanted; a point's options are those with its axis values set.

use super::checkpoint::Outcome;
use super::command::Command;
use super::grid::{Axis, MAX_POINTS, axis, number, text_of};
use super::point::Options;
use crate::output::fmt_num;
use crate::scenario::Source;
use crate::want::Want;
use crate::{Error, Result};
use serde_json::{Value, json};
use std::path::Path;
use std::sync::Arc;

/// A parsed sweep file.
pub(super) struct Sweep {
    pub(super) src: Source,
    pub(super) command: Command,
    pub(super) fixed: toml::Table,
    pub(super) axes: Vec<Axis>,
    pub(super) heatmap: String,
    pub(super) title: Option<String>,
    pub(super) checkpoint_every: usize,
    pub(super) fingerprint: String,
    /// The memory estimate of the heaviest point checked (see `from_source`).
    pub(super) heaviest: crate::limits::Need,
    /// `[sweep] outputs`: the output columns, in their order; `None`: every output.
    pub(super) outputs: Option<Vec<String>>,
    /// What a point computes: the outputs, with the memory checked here once.
    pub(super) want: Want,
    /// The names of `outputs`, sorted, shared by the points' cells (empty without `outputs`).
    pub(super) columns: Vec<Arc<str>>,
    /// The typed options of point 0 (`None` until they are checked, see `from_source`).
    pub(super) base: Option<Options>,
}

impl Sweep {
    pub(super) fn points(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// The axis values of point `i` (first axis outermost).
    pub(super) fn coordinates(&self, mut i: usize) -> Vec<&toml::Value> {
        let mut c = vec![&self.axes[0].values[0]; self.axes.len()];
        for (slot, axis) in c.iter_mut().zip(&self.axes).rev() {
            let n = axis.values.len();
            *slot = &axis.values[i % n];
            i /= n;
        }
        c
    }

    /// The value indices of point `i` on each axis, into `at` (one slot per axis).
    pub(super) fn indices(&self, mut i: usize, at: &mut [usize]) {
        for (slot, axis) in at.iter_mut().zip(&self.axes).rev() {
            let n = axis.values.len();
            *slot = i % n;
            i /= n;
        }
    }

    /// The index of the point with axis `j` at value `m` and every other axis at `at[..]`.
    fn index_of(&self, at: &[usize]) -> usize {
        self.axes
            .iter()
            .zip(at)
            .fold(0, |i, (axis, &m)| i * axis.values.len() + m)
    }

    pub(super) fn table_at(&self, i: usize) -> toml::Table {
        let mut t = self.fixed.clone();
        for (axis, v) in self.axes.iter().zip(self.coordinates(i)) {
            match super::indexed::parse(self.command, &axis.name) {
                // checked when the sweep was read (`build`)
                Some(Ok((list, k))) => {
                    let _ = super::indexed::set(&mut t, list, k, v);
                }
                _ => {
                    t.insert(axis.name.clone(), v.clone());
                }
            }
        }
        t
    }

    /// Sets the axis values of point `i` on `options` (the options of another point).
    pub(super) fn set_point(&self, options: &mut Options, mut i: usize) -> Result<(), String> {
        for axis in self.axes.iter().rev() {
            let n = axis.values.len();
            options
                .set(&axis.name, &axis.values[i % n])
                .map_err(|e| format!("grid axis `{}`: {e}", axis.name))?;
            i /= n;
        }
        Ok(())
    }

    /// The typed options of point 0, once checked.
    pub(super) fn base(&self) -> &Options {
        self.base
            .as_ref()
            .expect("the points are checked when a sweep is read")
    }

    /// Computes point `i` with `options` (any point's, from [`Sweep::base`]): its outputs as
    /// text, or the message that stopped it.
    pub(super) fn outcome(&self, options: &mut Options, i: usize) -> Outcome {
        self.set_point(options, i)?;
        options
            .cells(&self.src, &self.want, &self.columns)
            .map_err(|e| format!("{e:#}"))
    }

    pub(super) fn describe_point(&self, i: usize) -> String {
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

/// FNV-1a, 64 bits: a stable fingerprint (std's hasher is not stable across releases).
fn fnv1a(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in bytes {
        h ^= *b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

pub(super) fn toml_to_json(v: &toml::Value) -> Value {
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

pub(super) fn load(path: &Path) -> Result<Sweep> {
    let text =
        std::fs::read_to_string(path).map_err(|e| Error::io("cannot read sweep file", path, e))?;
    from_source(Source {
        path: path.to_path_buf(),
        text,
    })
}

pub(super) fn from_source(src: Source) -> Result<Sweep> {
    from_source_with(src, MAX_POINTS)
}

/// `from_source` with at most `max_points` grid points.
fn from_source_with(src: Source, max_points: usize) -> Result<Sweep> {
    let mut sweep = build(src, max_points)?;
    // every point must at least parse as the command's options: fail before any file is written
    if let Some((i, (message, key))) = first_bad_point(&sweep) {
        let at = match &key {
            Some(k) if sweep.axes.iter().any(|a| &a.name == k) => {
                format!("{}: grid axis `{k}`", key_in(&sweep.src, "grid", k))
            }
            Some(k) => format!("{}: key `{k}`", key_in(&sweep.src, "", k)),
            None => sweep.src.path.display().to_string(),
        };
        return Err(Error::scenario(
            at,
            format!("at {} of the grid: {message}", sweep.describe_point(i)),
        ));
    }
    sweep.base = Some(
        Options::parse(sweep.command, &sweep.table_at(0))
            .map_err(|e| Error::scenario(sweep.src.path.display(), e))?,
    );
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
    let mut options = sweep.base().clone();
    for i in points {
        if let Err(message) = sweep.set_point(&mut options, i) {
            return Err(Error::scenario(
                sweep.src.path.display(),
                format!("at {} of the grid: {message}", sweep.describe_point(i)),
            ));
        }
        match options.needs(&sweep.src) {
            Ok(need) if need.total() > heaviest.total() => heaviest = need,
            Ok(_) => {}
            Err(e) => return Err(e.context(format!("at {} of the grid", sweep.describe_point(i)))),
        }
    }
    Ok(heaviest)
}

/// The first point, in grid order, whose options do not parse, with the message and the key
/// at fault. The options parse key by key, so whether a point parses depends on each of its
/// coordinates alone: point 0, then each axis's values with the other coordinates at their
/// first value, decide every point in Σ (axis lengths) checks instead of Π. The first failing
/// point is then point 0 if it fails, else the first bad value of the innermost axis that has
/// one (with every other coordinate at 0). Point 0 is parsed whole; the other values are set on
/// its typed options, field by field, and the failing point parsed whole again for the message
/// and the key.
#[allow(clippy::type_complexity)]
fn first_bad_point(sweep: &Sweep) -> Option<(usize, (String, Option<String>))> {
    let fail = |i: usize| {
        sweep
            .command
            .check(&sweep.table_at(i))
            .err()
            .map(|e| (i, e))
    };
    if let Some(bad) = fail(0) {
        return Some(bad);
    }
    let base = match Options::parse(sweep.command, &sweep.table_at(0)) {
        Ok(o) => o,
        Err(e) => return Some((0, (format!("{e:#}"), None))),
    };
    let mut stride = 1; // points between consecutive values of an axis (row-major)
    sweep.axes.iter().rev().find_map(|axis| {
        let bad = (1..axis.values.len()).find_map(|j| {
            let e = base.clone().set(&axis.name, &axis.values[j]).err()?;
            let i = j * stride;
            Some(fail(i).unwrap_or((i, (e, Some(axis.name.clone())))))
        });
        stride *= axis.values.len();
        bad
    })
}

/// A sweep file parsed, its axes expanded; the points are not checked yet.
fn build(src: Source, max_points: usize) -> Result<Sweep> {
    let mut table: toml::Table = crate::scenario::parse(&src)?;
    let command = match table.remove("command") {
        Some(toml::Value::String(s)) => Command::parse(&s).ok_or_else(|| {
            Error::scenario(key_in(&src, "", "command"), format!("unknown command `{s}`; a sweep runs \"gait\", \"simulate\", \"wave\", \"fang\", \"optimize\" or \"load-curve\""))
        })?,
        Some(other) => return Err(Error::scenario(key_in(&src, "", "command"), format!("`command` must be a string (\"gait\", \"simulate\" or \"wave\"), found {other}"))),
        None => return Err(Error::scenario(src.path.display(), "missing key `command`: the computation run at each point (\"gait\", \"simulate\" or \"wave\")")),
    };
    let grid = match table.remove("grid") {
        Some(toml::Value::Table(t)) => t,
        Some(_) => {
            return Err(Error::scenario(
                key_in(&src, "", "grid"),
                "`grid` must be a table ([grid])",
            ));
        }
        None => {
            return Err(Error::scenario(
                src.path.display(),
                "missing table [grid]: the axes of the sweep, e.g. segments = { range = [3, 250] }",
            ));
        }
    };
    if grid.is_empty() {
        return Err(Error::scenario(
            key_in(&src, "", "grid"),
            "[grid] has no axes",
        ));
    }
    let settings = match table.remove("sweep") {
        Some(toml::Value::Table(t)) => t,
        Some(_) => {
            return Err(Error::scenario(
                key_in(&src, "", "sweep"),
                "`sweep` must be a table ([sweep])",
            ));
        }
        None => toml::Table::new(),
    };
    let mut heatmap = None;
    let mut title = None;
    let mut checkpoint_every = 256usize;
    let mut outputs = None;
    for (k, v) in &settings {
        match (k.as_str(), v) {
            ("outputs", toml::Value::Array(items)) => outputs = Some(items),
            ("outputs", other) => {
                return Err(Error::scenario(
                    key_in(&src, "sweep", k),
                    format!(
                        "[sweep] outputs = {other} is not allowed: a list of output columns, e.g. outputs = [\"wavenumber\"]"
                    ),
                ));
            }
            ("heatmap", toml::Value::String(s)) => heatmap = Some(s.clone()),
            ("title", toml::Value::String(s)) => title = Some(s.clone()),
            ("checkpoint-every", toml::Value::Integer(i)) if *i >= 1 => {
                checkpoint_every = *i as usize
            }
            ("heatmap" | "title" | "checkpoint-every", other) => {
                return Err(Error::scenario(
                    key_in(&src, "sweep", k),
                    format!(
                        "[sweep] {k} = {other} is not allowed: heatmap is a column name and title a string, checkpoint-every an integer ≥ 1"
                    ),
                ));
            }
            _ => {
                return Err(Error::scenario(
                    key_in(&src, "sweep", k),
                    format!(
                        "unknown key `{k}` in [sweep]; allowed: heatmap, title, checkpoint-every, outputs"
                    ),
                ));
            }
        }
    }
    for k in ["out", "format"] {
        if table.contains_key(k) {
            return Err(Error::scenario(
                key_in(&src, "", k),
                format!(
                    "`{k}` is not a sweep option: the sweep writes one CSV into `sweep --out DIR`"
                ),
            ));
        }
    }
    let mut axes: Vec<Axis> = Vec::new();
    // the product of the axis lengths may not exceed max_points: each axis gets the room the
    // axes before it leave, so that no axis is expanded beyond what the grid can hold
    let mut product = 1usize;
    for (name, v) in &grid {
        let at = || key_in(&src, "grid", name);
        if let Some(indexed) = super::indexed::parse(command, name) {
            let (list, k) = indexed.map_err(|e| Error::scenario(at(), format!("grid key {e}")))?;
            let mut t = table.clone();
            super::indexed::set(&mut t, list, k, &toml::Value::Float(1.0))
                .map_err(|e| Error::scenario(at(), format!("grid key {e}")))?;
        } else if !command.numeric().contains(&name.as_str()) {
            return Err(Error::scenario(
                at(),
                format!(
                    "grid key `{name}` is not a numeric option of `{}`; allowed: {}",
                    command.name(),
                    command.numeric().join(", ")
                ),
            ));
        }
        if table.contains_key(name) {
            return Err(Error::scenario(
                at(),
                format!(
                    "`{name}` is both a fixed option ({}) and a grid axis; keep one",
                    key_in(&src, "", name)
                ),
            ));
        }
        let a = axis(name, v, max_points / product)
            .map_err(|e| Error::scenario(at(), format!("grid axis `{name}`: {e}")))?;
        product *= a.values.len();
        if command.integer(name)
            && let Some(x) = a
                .values
                .iter()
                .find(|x| !matches!(x, toml::Value::Integer(_)))
        {
            return Err(Error::scenario(
                at(),
                format!(
                    "grid axis `{name}` takes integers; {} is not one (use range or a list of integers)",
                    text_of(x)
                ),
            ));
        }
        axes.push(a);
    }
    let sizes: Vec<String> = axes.iter().map(|a| a.values.len().to_string()).collect();
    let count = axes
        .iter()
        .try_fold(1usize, |acc, a| acc.checked_mul(a.values.len()));
    match count {
        Some(c) if c <= max_points => {}
        Some(c) => {
            return Err(Error::scenario(
                grid_at(&src),
                format!(
                    "the grid has {c} points ({}), more than the limit of {max_points}; split it into several sweeps",
                    sizes.join(" × ")
                ),
            ));
        }
        None => {
            return Err(Error::scenario(
                grid_at(&src),
                format!(
                    "the grid has more than 2⁶⁴ points ({}), more than the limit of {max_points}",
                    sizes.join(" × ")
                ),
            ));
        }
    }
    let columns = command.outputs(&table);
    let outputs = match outputs {
        Some(items) => Some(check_outputs(&src, command, &table, &axes, items)?),
        None => None,
    };
    if let Some(h) = &heatmap {
        if axes.len() != 2 {
            return Err(Error::scenario(
                key_in(&src, "sweep", "heatmap"),
                format!(
                    "[sweep] heatmap applies to a 2D grid; this grid has {} axis(es); drop heatmap",
                    axes.len()
                ),
            ));
        }
        if !columns.contains(&h.as_str()) {
            return Err(Error::scenario(
                key_in(&src, "sweep", "heatmap"),
                format!(
                    "[sweep] heatmap = \"{h}\" is not a numeric output of `{}`; allowed: {}",
                    command.name(),
                    columns.join(", ")
                ),
            ));
        }
        if let Some(o) = &outputs
            && !o.contains(h)
        {
            return Err(Error::scenario(
                key_in(&src, "sweep", "heatmap"),
                format!(
                    "[sweep] heatmap = \"{h}\" is not among [sweep] outputs ({}); add it there",
                    o.join(", ")
                ),
            ));
        }
    }
    // without a heatmap named: the command's default, or else the first numeric output listed
    let heatmap = heatmap.unwrap_or_else(|| {
        let default = command.default_heatmap(&table);
        match &outputs {
            Some(o) if !o.iter().any(|x| x == default) => o
                .iter()
                .find(|x| columns.contains(&x.as_str()))
                .cloned()
                .unwrap_or_else(|| default.to_string()),
            _ => default.to_string(),
        }
    });
    let mut canonical = json!({
        "version": env!("CARGO_PKG_VERSION"),
        "command": command.name(),
        "fixed": toml_to_json(&toml::Value::Table(table.clone())),
        "axes": axes.iter().map(|a| json!({
            "name": a.name,
            "values": a.values.iter().map(text_of).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
    });
    // a selection of outputs is another sweep (its checkpoint holds other cells); without one
    // the fingerprint is what it always was
    if let Some(o) = &outputs {
        canonical["outputs"] = json!(o);
    }
    let mut want = match &outputs {
        Some(o) => Want::only(o.clone()),
        None => Want::all(),
    };
    want.memory_checked = true;
    let mut columns: Vec<Arc<str>> = outputs
        .iter()
        .flatten()
        .map(|o| Arc::from(o.as_str()))
        .collect();
    columns.sort_unstable();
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
        columns,
        outputs,
        want,
        base: None,
    };
    Ok(sweep)
}

/// The names of `[sweep] outputs`, each a scalar output of the command that is neither a grid
/// axis nor a fixed option (their columns are the axes' and `sweep.toml`'s), once each.
fn check_outputs(
    src: &Source,
    command: Command,
    fixed: &toml::Table,
    axes: &[Axis],
    items: &[toml::Value],
) -> Result<Vec<String>> {
    let at = || key_in(src, "sweep", "outputs");
    let is_axis = |s: &str| {
        axes.iter()
            .any(|a| a.name == s || a.name.replace('-', "_") == s)
    };
    let is_fixed = |s: &str| fixed.keys().any(|k| k == s || k.replace('-', "_") == s);
    let allowed: Vec<&str> = command
        .scalars(fixed)
        .into_iter()
        .filter(|s| *s != "command" && !is_axis(s) && !is_fixed(s))
        .collect();
    if items.is_empty() {
        return Err(Error::scenario(
            at(),
            format!(
                "[sweep] outputs = [] selects no column; name some of: {} (or drop outputs for all)",
                allowed.join(", ")
            ),
        ));
    }
    let mut names: Vec<String> = Vec::with_capacity(items.len());
    for (n, item) in items.iter().enumerate() {
        let name = match item {
            toml::Value::String(s) => s.as_str(),
            other => {
                return Err(Error::scenario(
                    at(),
                    format!(
                        "[sweep] outputs: entry {} is {other}, not a column name; allowed: {}",
                        n + 1,
                        allowed.join(", ")
                    ),
                ));
            }
        };
        if is_axis(name) {
            return Err(Error::scenario(
                at(),
                format!(
                    "[sweep] outputs: `{name}` is a grid axis, whose column is always written first; drop it from outputs"
                ),
            ));
        }
        if is_fixed(name) {
            return Err(Error::scenario(
                at(),
                format!(
                    "[sweep] outputs: `{name}` is a fixed option (kept in sweep.toml), not a column; drop it from outputs"
                ),
            ));
        }
        if !allowed.contains(&name) {
            return Err(Error::scenario(
                at(),
                format!(
                    "[sweep] outputs: `{name}` is not an output of `{}` with these options; allowed: {}",
                    command.name(),
                    allowed.join(", ")
                ),
            ));
        }
        if names.iter().any(|x| x == name) {
            return Err(Error::scenario(
                at(),
                format!("[sweep] outputs: `{name}` is listed twice"),
            ));
        }
        names.push(name.to_string());
    }
    Ok(names)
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
pub(super) fn check_memory(sweep: &Sweep, threads: usize, todo: usize) -> Result<()> {
    let at_once = threads.min(todo).max(1);
    let cells = match &sweep.outputs {
        Some(o) => o.len(),
        None => sweep.command.outputs(&sweep.fixed).len(),
    } + sweep.axes.len();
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::src;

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

    /// `[sweep] outputs` is checked whole before anything runs: each name against the
    /// command's outputs with these options, with the file, line, the name given and the names
    /// allowed; the heatmap against the names; and the selection is part of the fingerprint.
    #[test]
    fn outputs_are_checked_with_file_line_given_and_allowed() {
        let head = "command = \"gait\"\nperiodic = true\nlength = 1.0\np = 100\n[grid]\nsegments = [4, 5]\nw = [0.0, 1.0]\n[sweep]\n";
        let cases: &[(&str, &[&str])] = &[
            (
                "outputs = [\"wavenumbr\"]",
                &[
                    "t.toml:9:1",
                    "`wavenumbr` is not an output of `gait`",
                    "allowed: ",
                    "wavenumber, wavenumber_formula",
                    "eigenvalue",
                ],
            ),
            ("outputs = [\"w\"]", &["t.toml:9:1", "`w` is a grid axis"]),
            (
                "outputs = [\"length\"]",
                &["t.toml:9:1", "`length` is a fixed option"],
            ),
            ("outputs = [\"command\"]", &["`command` is not an output"]),
            (
                "outputs = [\"wavenumber\", \"wavenumber\"]",
                &["t.toml:9:1", "`wavenumber` is listed twice"],
            ),
            (
                "outputs = []",
                &["t.toml:9:1", "selects no column", "wavenumber"],
            ),
            (
                "outputs = [3]",
                &["t.toml:9:1", "entry 1 is 3", "allowed: "],
            ),
            (
                "outputs = \"wavenumber\"",
                &["t.toml:9:1", "a list of output columns"],
            ),
            // the periodic crawler has no nonlinear check to write
            (
                "outputs = [\"nonlinear_displacement_per_period\"]",
                &["`nonlinear_displacement_per_period` is not an output"],
            ),
            (
                "outputs = [\"eigenvalue\"]\nheatmap = \"wavenumber\"",
                &[
                    "t.toml:10:1",
                    "heatmap = \"wavenumber\" is not among [sweep] outputs",
                ],
            ),
        ];
        for (line, needles) in cases {
            let e = match from_source(src(&format!("{head}{line}\n"))) {
                Err(e) => format!("{e:#}"),
                Ok(_) => panic!("{line}: accepted"),
            };
            for n in *needles {
                assert!(e.contains(n), "{line}: lacks `{n}`: {e}");
            }
        }
        // names of either spelling of an axis are refused, nested names and text outputs taken
        let s = from_source(src(&format!(
            "{head}outputs = [\"solver\", \"ipd.rho\", \"eigenvalue\"]\n"
        )))
        .unwrap();
        assert_eq!(
            s.outputs.as_deref(),
            Some(&["solver".to_string(), "ipd.rho".into(), "eigenvalue".into()][..])
        );
        // without a heatmap named: the command's default if listed, else the first numeric
        assert_eq!(s.heatmap, "ipd.rho");
        let s = from_source(src(&format!(
            "{head}outputs = [\"eigenvalue\", \"wavenumber\"]\n"
        )))
        .unwrap();
        assert_eq!(s.heatmap, "wavenumber");
        // the fingerprint: another sweep with a selection, the same without one
        let plain = from_source(src(head)).unwrap();
        let again = from_source(src(&head.replace("[sweep]\n", ""))).unwrap();
        assert_eq!(plain.fingerprint, again.fingerprint);
        assert_ne!(s.fingerprint, plain.fingerprint);
        let e = match from_source(src(
            "command = \"simulate\"\nlength = 1.0\np = 3\namplitude = 0.1\nperiod = 1.0\nperiods = 1\n[grid]\nphase-step = [0.5, 1.0]\nsegments = [3]\n[sweep]\noutputs = [\"phase_step\"]\n",
        )) {
            Err(e) => format!("{e:#}"),
            Ok(_) => panic!("an axis accepted as an output"),
        };
        assert!(e.contains("`phase_step` is a grid axis"), "{e}");
    }
}
