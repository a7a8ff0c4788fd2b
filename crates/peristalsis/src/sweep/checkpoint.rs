//! What a run leaves in its directory to be resumed or merged: `manifest.json` (the sweep's
//! fingerprint, its points, the shard, whether it is complete) and `checkpoint.jsonl` (one line
//! per point: its cells as text, or its error), read back with a torn last line cut off.

use super::merge::Shard;
use super::plan::Sweep;
use crate::{Error, Result};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

pub(super) const MANIFEST: &str = "manifest.json";
pub(super) const CHECKPOINT: &str = "checkpoint.jsonl";
pub(super) const CSV: &str = "sweep.csv";
/// A copy of the sweep file, so that `merge` needs nothing but the shard directories.
pub(super) const COPY: &str = "sweep.toml";

/// What a run records about itself, to refuse resuming or merging foreign results.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Manifest {
    pub(super) fingerprint: String,
    pub(super) points: usize,
    pub(super) shard: Option<Shard>,
    pub(super) complete: bool,
}

impl Manifest {
    pub(super) fn to_json(&self, sweep: &Sweep) -> String {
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

    pub(super) fn read(dir: &Path) -> Result<Option<Manifest>> {
        let path = dir.join(MANIFEST);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(Error::io("cannot read", path, e)),
        };
        let v: Value = serde_json::from_str(&text).map_err(|e| {
            Error::sweep(format!("{} is not a sweep manifest: {e}", path.display()))
        })?;
        let bad = || Error::sweep(format!("{} is not a sweep manifest", path.display()));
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

/// A point's output cells: (column, text), sorted by column — the order of its checkpoint
/// line. The column names are shared between points, not copied for each.
#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct Cells(Vec<(Arc<str>, String)>);

impl Cells {
    /// The cells `v`, in any order.
    pub(super) fn new(mut v: Vec<(Arc<str>, String)>) -> Cells {
        v.sort_unstable_by(|a, b| a.0.cmp(&b.0));
        Cells(v)
    }

    /// The text of the column `name`, if the point has it.
    pub(super) fn get(&self, name: &str) -> Option<&str> {
        self.0
            .binary_search_by(|(k, _)| (**k).cmp(name))
            .ok()
            .map(|i| self.0[i].1.as_str())
    }

    /// (column, text), sorted by column.
    pub(super) fn iter(&self) -> impl Iterator<Item = (&str, &str)> {
        self.0.iter().map(|(k, v)| (&**k, v.as_str()))
    }

    /// The cells as a map from column to text.
    pub(super) fn to_map(&self) -> BTreeMap<String, String> {
        self.iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect()
    }
}

/// A point's stored result: its scalar outputs, or the error that stopped it.
pub(super) type Outcome = Result<Cells, String>;

/// The outcomes of a run's points, in grid order (ascending index).
pub(super) type Done = Vec<(usize, Outcome)>;

/// The checkpoint line of point `i`.
#[cfg(test)]
fn record(i: usize, o: &Outcome) -> String {
    let mut line = String::new();
    record_into(&mut line, i, o);
    line
}

/// Appends the checkpoint line of point `i` to `out`: the text serde_json gives
/// `{"i": i, "ok": cells}` or `{"i": i, "error": e}` (keys sorted, no spaces), written
/// without building the JSON value.
pub(super) fn record_into(out: &mut String, i: usize, o: &Outcome) {
    use std::fmt::Write as _;
    match o {
        Ok(cells) => {
            let _ = write!(out, "{{\"i\":{i},\"ok\":{{");
            for (n, (k, v)) in cells.iter().enumerate() {
                if n > 0 {
                    out.push(',');
                }
                json_string(out, k);
                out.push(':');
                json_string(out, v);
            }
            out.push_str("}}\n");
        }
        Err(e) => {
            out.push_str("{\"error\":");
            json_string(out, e);
            let _ = writeln!(out, ",\"i\":{i}}}");
        }
    }
}

/// `s` as a JSON string, escaped as serde_json escapes it (only `"`, `\\` and control
/// characters need it).
fn json_string(out: &mut String, s: &str) {
    if s.bytes().all(|b| b >= 0x20 && b != b'"' && b != b'\\') {
        out.push('"');
        out.push_str(s);
        out.push('"');
    } else {
        out.push_str(&serde_json::to_string(s).expect("a string serialises"));
    }
}

/// Reads a checkpoint; a torn last line (a crash mid-write) is dropped and cut off the file.
pub(super) fn read_checkpoint(dir: &Path, points: usize) -> Result<BTreeMap<usize, Outcome>> {
    let path = dir.join(CHECKPOINT);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => return Err(Error::io("cannot read", path, e)),
    };
    let complete_len = text.rfind('\n').map(|i| i + 1).unwrap_or(0);
    if complete_len < text.len() {
        std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .and_then(|f| f.set_len(complete_len as u64))
            .map_err(|e| Error::io("cannot repair", &path, e))?;
    }
    let mut done = BTreeMap::new();
    for (n, line) in text[..complete_len].lines().enumerate() {
        let v: Value = serde_json::from_str(line).map_err(|e| {
            Error::sweep(format!(
                "{}:{}: corrupt checkpoint line: {e}",
                path.display(),
                n + 1
            ))
        })?;
        let i = v["i"]
            .as_u64()
            .map(|i| i as usize)
            .filter(|&i| i < points)
            .ok_or_else(|| {
                Error::sweep(format!("{}:{}: bad point index", path.display(), n + 1))
            })?;
        let outcome = if let Some(e) = v["error"].as_str() {
            Err(e.to_string())
        } else if let Value::Object(m) = &v["ok"] {
            Ok(Cells::new(
                m.iter()
                    .map(|(k, x)| {
                        (
                            Arc::from(k.as_str()),
                            x.as_str().unwrap_or_default().to_string(),
                        )
                    })
                    .collect(),
            ))
        } else {
            return Err(Error::sweep(format!(
                "{}:{}: corrupt checkpoint line",
                path.display(),
                n + 1
            )));
        };
        done.entry(i).or_insert(outcome);
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The checkpoint lines are the text of the JSON values they stand for, escapes included.
    #[test]
    fn records_are_the_json_values_text() {
        let cells = |kv: &[(&str, &str)]| -> Cells {
            Cells::new(
                kv.iter()
                    .map(|(k, v)| (Arc::from(*k), v.to_string()))
                    .collect(),
            )
        };
        let cases: Vec<(usize, Outcome)> = vec![
            (0, Ok(cells(&[]))),
            (7, Ok(cells(&[("wavenumber", "3")]))),
            (
                123456,
                Ok(cells(&[
                    ("eigenvalue", "0.25"),
                    ("ipd.rho", "-1e-300"),
                    ("a", "zero"),
                ])),
            ),
            (
                9,
                Ok(cells(&[(
                    "note",
                    "not \"evaluated\": N > 5000\\ \u{1}\t\nε",
                )])),
            ),
            (
                3,
                Err("segments = 2: N ≥ 3 for the periodic crawler, \"x\"\n".into()),
            ),
            (4, Err(String::new())),
        ];
        for (i, o) in &cases {
            let v = match o {
                Ok(c) => json!({"i": i, "ok": c.to_map()}),
                Err(e) => json!({"i": i, "error": e}),
            };
            assert_eq!(record(*i, o), v.to_string() + "\n");
        }
    }
}
