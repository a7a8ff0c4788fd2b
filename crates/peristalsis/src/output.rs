//! Output: a command's typed result with its tables ([`Outcome`]), the JSON summary it
//! serialises to ([`Computed`]), CSV tables, the table for people ([`table_text`]) and atomic file
//! writes (a temporary file renamed into place, so no reader ever sees half a file).

use crate::{Error, Result};
use serde_json::{Map, Value};
use std::io::Write;
use std::path::Path;

/// What a command's `run` returns: its typed result (one of [`crate::results`]) and the files
/// it writes with `--out`.
#[derive(Debug, Clone)]
pub struct Outcome<R> {
    /// The result: what `--format json` prints, as a Rust value.
    pub result: R,
    /// The named CSV tables (the first one is what `--format csv` prints); empty unless asked for.
    pub tables: Vec<(&'static str, Table)>,
    /// Other files `--out` writes beside the tables (name, contents).
    pub files: Vec<(&'static str, String)>,
    /// Things the caller should tell the user that are not part of the result.
    pub warnings: Vec<String>,
}

impl<R: serde::Serialize> Outcome<R> {
    /// The result as its JSON summary (serde, so the keys and values are the result's fields),
    /// with the tables, files and warnings.
    pub fn into_computed(self) -> Result<Computed> {
        let summary = match serde_json::to_value(&self.result).map_err(Error::internal)? {
            Value::Object(m) => m,
            other => {
                return Err(Error::internal(format!(
                    "internal: a result serialised to {other}, not an object"
                )));
            }
        };
        Ok(Computed {
            summary,
            tables: self.tables,
            files: self.files,
            warnings: self.warnings,
        })
    }
}

/// What a computation returns as JSON: its summary (the serialised result) and its named CSV
/// tables (the first one is what `--format csv` prints).
#[derive(Debug, Clone)]
pub struct Computed {
    pub summary: Map<String, Value>,
    pub tables: Vec<(&'static str, Table)>,
    /// Other files `--out` writes beside the tables (name, contents): e.g. the forms of a gait
    /// that other commands read (a `simulate` scenario, Fourier coefficients).
    pub files: Vec<(&'static str, String)>,
    /// Things the caller should tell the user that are not part of the result (e.g. two
    /// independent computations that agree less than requested).
    pub warnings: Vec<String>,
}

/// A CSV table: header and rows of numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

/// Columns that count things (segment and harmonic numbers, ranks): printed as integers.
pub const INTEGER_COLUMNS: [&str; 3] = ["segment", "harmonic", "rank"];

/// A table header from its column names.
pub fn columns(names: &[&str]) -> Vec<String> {
    names.iter().map(|n| n.to_string()).collect()
}

impl Table {
    /// A table with a header built at run time (e.g. `eps_1 .. eps_N`).
    pub fn with_header(header: Vec<String>, rows: Vec<Vec<f64>>) -> Self {
        Self { header, rows }
    }

    /// The CSV text: the header, then one line per row; numbers in their shortest round-trip
    /// form, the columns of [`INTEGER_COLUMNS`] as integers.
    pub fn to_csv(&self) -> String {
        let integer: Vec<bool> = self
            .header
            .iter()
            .map(|h| INTEGER_COLUMNS.contains(&h.as_str()))
            .collect();
        let mut s = self.header.join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r
                .iter()
                .enumerate()
                .map(|(j, x)| {
                    if integer.get(j) == Some(&true) && x.fract() == 0.0 && x.abs() < 2f64.powi(53)
                    {
                        format!("{}", *x as i64)
                    } else {
                        fmt_num(*x)
                    }
                })
                .collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }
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
        Some(p) => Err(Error::numerical(format!(
            "numerical failure: {path}{p} is not a finite number"
        ))),
        None => Ok(()),
    }
}

/// Writes `contents` to `dir/name` atomically.
pub fn write_atomic(dir: &Path, name: &str, contents: &str) -> Result<()> {
    write_temp(dir, name, contents)?.commit()
}

/// `contents` written and synced to a temporary file beside `dir/name`, not yet in place: the
/// first half of [`write_atomic`], for a caller that syncs several files at once and renames
/// them in the order it needs.
pub fn write_temp(dir: &Path, name: &str, contents: &str) -> Result<Temp> {
    let target = dir.join(name);
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let mut f = std::fs::File::create(&tmp)
        .map_err(|e| Error::io("cannot write to output directory", dir, e))?;
    f.write_all(contents.as_bytes())
        .and_then(|_| f.sync_all())
        .map_err(|e| Error::io("cannot write", &tmp, e))?;
    Ok(Temp { tmp, target })
}

/// A file written by [`write_temp`], waiting to be renamed into place.
#[must_use = "a temporary file is in place only once committed"]
pub struct Temp {
    tmp: std::path::PathBuf,
    target: std::path::PathBuf,
}

impl Temp {
    /// Renames the file into place.
    pub fn commit(self) -> Result<()> {
        std::fs::rename(&self.tmp, &self.target)
            .map_err(|e| Error::io("cannot create", &self.target, e))
    }
}

/// The summary as the JSON a front end prints and `--out` writes (`summary.json`): pretty,
/// keys sorted, one trailing newline; a non-finite number anywhere is an error, never `null`.
pub fn summary_json(summary: &Map<String, Value>) -> Result<String> {
    let v = Value::Object(summary.clone());
    check_finite(&v, "summary")?;
    Ok(serde_json::to_string_pretty(&v).map_err(Error::internal)? + "\n")
}

/// `--format table`: the key numbers of a summary with their meaning and units, arrays
/// shortened, and where the full data is ([`crate::results::table`]).
pub fn table_text(summary: &Map<String, Value>) -> String {
    crate::results::table(summary)
}

/// Writes a result's files into `dir` (created if missing), each atomically: every named table,
/// the other files and `summary.json`.
pub fn write_out(dir: &Path, c: &Computed) -> Result<()> {
    let json = summary_json(&c.summary)?;
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::io("option --out: cannot create output directory", dir, e))?;
    for (name, t) in &c.tables {
        write_atomic(dir, name, &t.to_csv())?;
    }
    for (name, text) in &c.files {
        write_atomic(dir, name, text)?;
    }
    write_atomic(dir, "summary.json", &json)
}
