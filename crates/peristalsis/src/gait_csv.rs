//! Reading a measured strain log: CSV with columns `t, eps_1, .., eps_N`, one row per sample,
//! an optional header row (its first field is not a number), `#` comments. Errors name the
//! file and line.

use crate::{Error, Result};
use std::path::Path;

/// Sample times and strain rows, with the CSV line number of each row (for messages).
#[derive(Debug)]
pub struct StrainLog {
    pub times: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
    pub lines: Vec<u64>,
}

/// Reads and parses the strain log at `path`.
pub fn read(path: &Path) -> Result<StrainLog> {
    let bytes = std::fs::read(path).map_err(|e| Error::io("cannot read gait CSV", path, e))?;
    parse(&bytes, path)
}

/// Parses the bytes of a strain log; `path` only names it in messages.
pub fn parse(bytes: &[u8], path: &Path) -> Result<StrainLog> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(bytes);
    let mut log = StrainLog {
        times: Vec::new(),
        rows: Vec::new(),
        lines: Vec::new(),
    };
    let mut width: Option<usize> = None;
    for (i, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| Error::input(path.display(), format!("malformed CSV: {e}")))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(i as u64 + 1);
        let fields: Vec<&str> = rec.iter().collect();
        if fields.iter().all(|f| f.is_empty()) {
            continue;
        }
        let parsed: Vec<Result<f64, _>> = fields.iter().map(|f| f.parse::<f64>()).collect();
        // a header row (t, eps_1, ..) names its first column; a first row whose time is a
        // number is data, so a bad value in it is an error below, not a header
        if log.rows.is_empty() && width.is_none() && parsed[0].is_err() {
            if fields.len() < 2 {
                return Err(Error::input(
                    format!("{}:{line}", path.display()),
                    format!(
                        "the header names {} column(s); expected t, eps_1, .., eps_N",
                        fields.len()
                    ),
                ));
            }
            width = Some(fields.len());
            continue;
        }
        let mut values = Vec::with_capacity(fields.len());
        for (k, (p, f)) in parsed.into_iter().zip(&fields).enumerate() {
            match p {
                Ok(v) if v.is_finite() => values.push(v),
                _ => {
                    let col = if k == 0 {
                        "t".to_string()
                    } else {
                        format!("eps_{k}")
                    };
                    return Err(Error::input(
                        format!("{}:{line}", path.display()),
                        format!(
                            "column {} ({col}) holds `{f}`, which is not a finite number",
                            k + 1
                        ),
                    ));
                }
            }
        }
        let w = *width.get_or_insert(values.len());
        if values.len() != w {
            return Err(Error::input(
                format!("{}:{line}", path.display()),
                format!(
                    "{} columns, expected {w} (t, eps_1, .., eps_{})",
                    values.len(),
                    w - 1
                ),
            ));
        }
        if w < 2 {
            return Err(Error::input(
                format!("{}:{line}", path.display()),
                "only one column; expected t, eps_1, .., eps_N",
            ));
        }
        log.times.push(values[0]);
        log.rows.push(values[1..].to_vec());
        log.lines.push(line);
    }
    if log.rows.is_empty() {
        return Err(Error::input(path.display(), "no data rows"));
    }
    Ok(log)
}

#[cfg(test)]
mod tests {
    use super::*;
    use peristalsis_kinematics::{Interpolation, KinematicsError, Tabulated};

    fn log(text: &str) -> Result<StrainLog> {
        parse(text.as_bytes(), Path::new("log.csv"))
    }

    #[test]
    fn a_header_names_its_columns() {
        let l = log("t,eps_1,eps_2\n0,0.1,0.2\n0.5,0.3,0.4\n").unwrap();
        assert_eq!(l.times, [0.0, 0.5]);
        assert_eq!(l.rows, [vec![0.1, 0.2], vec![0.3, 0.4]]);
        assert_eq!(l.lines, [2, 3]);
    }

    /// Seen triaging a fuzz input (FUZZING.md): a first data row with one bad value was taken
    /// for a header and silently dropped.
    #[test]
    fn a_first_row_with_a_numeric_time_is_data() {
        let e = log("0.0,0.1,O.2\n0.5,0.3,0.4\n").unwrap_err().to_string();
        assert!(
            e.contains("log.csv:1") && e.contains("column 3 (eps_2)") && e.contains("`O.2`"),
            "{e}"
        );
    }

    /// Fuzz finding (`strain_csv`, fuzz/regressions/strain_csv/): a strain of 3.1e307
    /// gave NaN strains out of the tabulated history; now the table is refused at its row.
    #[test]
    fn the_overflowing_log_of_the_fuzzer_is_refused() {
        let bytes = b"# 0&1\n1.0, 0.31e308\n2.0, -0.2\n3.   , .1\n";
        let l = parse(bytes, Path::new("crash.csv")).unwrap();
        for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
            match Tabulated::new(l.times.clone(), l.rows.clone(), 3.0, interp) {
                Err(KinematicsError::BadTable { row: 0, reason }) => {
                    assert!(reason.contains("overflows"), "{reason}")
                }
                Err(other) => panic!("{interp:?}: {other}"),
                Ok(_) => panic!("{interp:?}: a table with a strain of 3.1e307 was accepted"),
            }
        }
    }
}
