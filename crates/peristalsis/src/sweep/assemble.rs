//! `sweep.csv` from the points' outcomes, in grid order: the axis columns, the output columns
//! (the fixed options and the axes' echoes left out), and an `error` column when a point failed.
//! The CSV depends only on the outcomes, never on how or when they were computed.

use super::checkpoint::Outcome;
use super::grid::text_of;
use super::plan::Sweep;
use anyhow::{Result, anyhow};
use std::collections::BTreeMap;

/// The CSV of a sweep from the outcomes of its points (all of them, or one shard's), in grid
/// order: the axes, then every output column any point produced (sorted), then `error` when a
/// point failed.
pub(super) fn assemble(sweep: &Sweep, done: &BTreeMap<usize, Outcome>) -> Result<String> {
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
