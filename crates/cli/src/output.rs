//! Output: the JSON summary, CSV trajectories, a table for people, and atomic file writes
//! (a temporary file renamed into place, so no reader ever sees half a file).

use anyhow::{Context, Result};
use serde_json::{Map, Value};
use std::io::Write;
use std::path::Path;

/// What a computation returns: its summary and its named CSV tables (the first one is what
/// `--format csv` prints).
pub struct Computed {
    pub summary: Map<String, Value>,
    pub tables: Vec<(&'static str, Table)>,
}

/// A CSV table: header and rows of numbers.
pub struct Table {
    pub header: Vec<&'static str>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn to_csv(&self) -> String {
        let mut s = self.header.join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|x| fmt_num(*x)).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }
}

/// Whether `e` comes from writing to a closed pipe (`peristalsis … | head -1`): the command
/// then ends quietly with status 0, as `head` asked for no more.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Shortest round-trip representation (Rust's `Display` for f64 is exact and deterministic).
pub fn fmt_num(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x:?}")
    }
}

/// Refuses non-finite numbers anywhere in the summary (they would print as `null`). The path
/// of the offending entry is built only on failure.
pub fn check_finite(v: &Value, path: &str) -> Result<()> {
    fn bad(v: &Value) -> Option<String> {
        match v {
            Value::Number(n) if n.as_f64().is_some_and(|x| !x.is_finite()) => Some(String::new()),
            Value::Null => Some(String::new()),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, x)| bad(x).map(|p| format!("[{i}]{p}"))),
            Value::Object(o) => o
                .iter()
                .find_map(|(k, x)| bad(x).map(|p| format!(".{k}{p}"))),
            _ => None,
        }
    }
    match bad(v) {
        Some(p) => anyhow::bail!("numerical failure: {path}{p} is not a finite number"),
        None => Ok(()),
    }
}

/// Writes `contents` to `dir/name` atomically.
pub fn write_atomic(dir: &Path, name: &str, contents: &str) -> Result<()> {
    let target = dir.join(name);
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let mut f = std::fs::File::create(&tmp)
        .with_context(|| format!("cannot write to output directory {}", dir.display()))?;
    f.write_all(contents.as_bytes())
        .and_then(|_| f.sync_all())
        .with_context(|| format!("cannot write {}", tmp.display()))?;
    drop(f);
    std::fs::rename(&tmp, &target)
        .with_context(|| format!("cannot create {}", target.display()))?;
    Ok(())
}

/// Prints the result in the requested format and writes `--out` files: `summary.json` and
/// each named table (the first one is what `--format csv` prints).
pub fn emit(
    format: crate::args::Format,
    summary: Map<String, Value>,
    tables: &[(&'static str, Table)],
    out: Option<&Path>,
) -> Result<()> {
    let summary = Value::Object(summary);
    check_finite(&summary, "summary")?;
    let json = serde_json::to_string_pretty(&summary)? + "\n";
    let csv = tables.first().map(|t| t.1.to_csv()).unwrap_or_default();
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).with_context(|| {
            format!(
                "option --out: cannot create output directory {}",
                dir.display()
            )
        })?;
        for (name, t) in tables {
            write_atomic(dir, name, &t.to_csv())?;
        }
        write_atomic(dir, "summary.json", &json)?;
    }
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    match format {
        crate::args::Format::Json => lock.write_all(json.as_bytes())?,
        crate::args::Format::Csv => lock.write_all(csv.as_bytes())?,
        crate::args::Format::Table => {
            if let Value::Object(map) = &summary {
                let width = map.keys().map(|k| k.len()).max().unwrap_or(0);
                for (k, v) in map {
                    let shown = match v {
                        Value::Number(n) if n.is_f64() => {
                            n.as_f64().map(fmt_num).unwrap_or_default()
                        }
                        Value::Number(n) => n.to_string(),
                        Value::String(s) => s.clone(),
                        other => other.to_string(),
                    };
                    writeln!(lock, "{k:<width$}  {shown}")?;
                }
            }
        }
    }
    Ok(())
}
