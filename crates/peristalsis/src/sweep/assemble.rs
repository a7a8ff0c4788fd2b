//! `sweep.csv` from the points' outcomes, in grid order: the axis columns, the output columns
//! (the fixed options and the axes' echoes left out), and an `error` column when a point failed.
//! The CSV depends only on the outcomes, never on how or when they were computed.

use super::checkpoint::Outcome;
use super::grid::text_of;
use super::plan::Sweep;
use crate::{Error, Result};
use rayon::prelude::*;

/// The CSV of a sweep from the outcomes of its points (all of them, or one shard's), in grid
/// order: the axes, then the output columns — those of `[sweep] outputs` in their order, or
/// else every one any point produced (sorted) — then `error` when a point failed.
pub(super) fn assemble(sweep: &Sweep, done: &[(usize, Outcome)]) -> Result<String> {
    let failed = done.iter().any(|(_, o)| o.is_err());
    let outputs: Vec<&str> = match &sweep.outputs {
        Some(o) => o.iter().map(String::as_str).collect(),
        None => {
            let snake: Vec<String> = sweep
                .axes
                .iter()
                .map(|a| a.name.replace('-', "_"))
                .collect();
            let mut columns: std::collections::BTreeSet<&str> = Default::default();
            for (_, o) in done {
                if let Ok(cells) = o {
                    columns.extend(cells.iter().map(|(k, _)| k));
                }
            }
            // the summaries echo their inputs: the axis columns come first, once, and the
            // fixed options (constant, recorded in sweep.toml) are left out
            let fixed: Vec<String> = sweep.fixed.keys().map(|k| k.replace('-', "_")).collect();
            columns
                .into_iter()
                .filter(|c| *c != "command" && !snake.iter().chain(&fixed).any(|s| s == c))
                .collect()
        }
    };
    // each axis value as text once, not once per row
    let values: Vec<Vec<String>> = sweep
        .axes
        .iter()
        .map(|a| a.values.iter().map(text_of).collect())
        .collect();
    let writer = |capacity: usize| {
        csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::with_capacity(capacity))
    };
    let mut header: Vec<&str> = sweep.axes.iter().map(|a| a.name.as_str()).collect();
    header.extend(outputs.iter());
    if failed {
        header.push("error");
    }
    let mut w = writer(64 * done.len());
    w.write_record(&header).map_err(Error::internal)?;
    let mut bytes = w.into_inner().map_err(Error::internal)?;
    // the rows in blocks on the current rayon pool, joined in order: each block's text is
    // what one writer would write for its rows (a row's bytes depend on the row alone)
    let blocks: Vec<Vec<u8>> = done
        .par_chunks(4096)
        .map(|block| -> Result<Vec<u8>> {
            let mut out = Vec::with_capacity(64 * block.len());
            let mut at = vec![0; sweep.axes.len()];
            let mut row: Vec<&str> = Vec::with_capacity(header.len());
            for (i, o) in block {
                sweep.indices(*i, &mut at);
                row.clear();
                row.extend(at.iter().zip(&values).map(|(&m, v)| v[m].as_str()));
                match o {
                    Ok(cells) => {
                        row.extend(outputs.iter().map(|c| cells.get(c).unwrap_or_default()));
                        if failed {
                            row.push("");
                        }
                    }
                    Err(e) => {
                        row.extend(outputs.iter().map(|_| ""));
                        row.push(e);
                    }
                }
                push_row(&mut out, &row, writer)?;
            }
            Ok(out)
        })
        .collect::<Result<_>>()?;
    for b in blocks {
        bytes.extend_from_slice(&b);
    }
    String::from_utf8(bytes).map_err(Error::internal)
}

/// Appends the row `fields` to `out` as `writer`'s CSV writer writes it (quotes where
/// necessary, `\n` at the end): a row none of whose fields holds `,`, `"`, `\r` or `\n` (the
/// bytes that make that writer quote a field) and that is not empty (which it writes as `""`)
/// is joined directly, any other goes through the writer.
fn push_row(
    out: &mut Vec<u8>,
    fields: &[&str],
    writer: impl Fn(usize) -> csv::Writer<Vec<u8>>,
) -> Result<()> {
    let plain = |f: &&str| !f.bytes().any(|b| matches!(b, b',' | b'"' | b'\r' | b'\n'));
    let empty = fields.len() < 2 && fields.iter().all(|f| f.is_empty());
    if !empty && fields.iter().all(plain) {
        for (n, f) in fields.iter().enumerate() {
            if n > 0 {
                out.push(b',');
            }
            out.extend_from_slice(f.as_bytes());
        }
        out.push(b'\n');
    } else {
        let mut w = writer(64);
        w.write_record(fields).map_err(Error::internal)?;
        out.extend(w.into_inner().map_err(Error::internal)?);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows joined directly are the bytes the CSV writer writes, quoting included.
    #[test]
    fn rows_are_the_csv_writers() {
        let writer = |capacity: usize| {
            csv::WriterBuilder::new()
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(Vec::with_capacity(capacity))
        };
        let rows: &[&[&str]] = &[
            &["3", "0.001", "1"],
            &["3", "", ""],
            &["", ""],
            &[""],
            &["x"],
            &["4", "a, b", ""],
            &["4", "say \"x\"", "line\nbreak", "cr\r"],
            &["1e-300", "-inf", "ε = 0.5; N ≥ 3"],
        ];
        for row in rows {
            let mut mine = Vec::new();
            push_row(&mut mine, row, writer).unwrap();
            let mut w = writer(0);
            w.write_record(*row).unwrap();
            assert_eq!(mine, w.into_inner().unwrap(), "{row:?}");
        }
    }
}
