//! What a run leaves in its directory to be resumed or merged: `manifest.json` (the sweep's
//! fingerprint, its points, the shard, whether it is complete) and `checkpoint.jsonl` (one line
//! per point: its cells as text, or its error), read back with a torn last line cut off.

use super::merge::Shard;
use super::plan::Sweep;
use anyhow::{Context, Result, anyhow, bail};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::Path;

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
pub(super) type Outcome = Result<BTreeMap<String, String>, String>;

pub(super) fn record(i: usize, o: &Outcome) -> String {
    let v = match o {
        Ok(cells) => json!({"i": i, "ok": cells}),
        Err(e) => json!({"i": i, "error": e}),
    };
    v.to_string() + "\n"
}

/// Reads a checkpoint; a torn last line (a crash mid-write) is dropped and cut off the file.
pub(super) fn read_checkpoint(dir: &Path, points: usize) -> Result<BTreeMap<usize, Outcome>> {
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
