//! Reading a measured strain log: CSV with columns `t, eps_1, .., eps_N`, one row per sample,
//! an optional header row, `#` comments. Errors name the file and line.

use anyhow::{Result, anyhow};
use std::path::Path;

/// Sample times and strain rows, with the CSV line number of each row (for messages).
pub struct StrainLog {
    pub times: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
    pub lines: Vec<u64>,
}

pub fn read(path: &Path) -> Result<StrainLog> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_path(path)
        .map_err(|e| anyhow!("cannot read gait CSV {}: {e}", path.display()))?;
    let mut log = StrainLog {
        times: Vec::new(),
        rows: Vec::new(),
        lines: Vec::new(),
    };
    let mut width: Option<usize> = None;
    for (i, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| anyhow!("{}: malformed CSV: {e}", path.display()))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(i as u64 + 1);
        let fields: Vec<&str> = rec.iter().collect();
        if fields.iter().all(|f| f.is_empty()) {
            continue;
        }
        let parsed: Vec<Result<f64, _>> = fields.iter().map(|f| f.parse::<f64>()).collect();
        if log.rows.is_empty() && width.is_none() && parsed.iter().any(|p| p.is_err()) {
            // a header row: t, eps_1, ..
            if fields.len() < 2 {
                return Err(anyhow!(
                    "{}:{line}: the header names {} column(s); expected t, eps_1, .., eps_N",
                    path.display(),
                    fields.len()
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
                    return Err(anyhow!(
                        "{}:{line}: column {} ({col}) holds `{f}`, which is not a finite number",
                        path.display(),
                        k + 1
                    ));
                }
            }
        }
        let w = *width.get_or_insert(values.len());
        if values.len() != w {
            return Err(anyhow!(
                "{}:{line}: {} columns, expected {w} (t, eps_1, .., eps_{})",
                path.display(),
                values.len(),
                w - 1
            ));
        }
        if w < 2 {
            return Err(anyhow!(
                "{}:{line}: only one column; expected t, eps_1, .., eps_N",
                path.display()
            ));
        }
        log.times.push(values[0]);
        log.rows.push(values[1..].to_vec());
        log.lines.push(line);
    }
    if log.rows.is_empty() {
        return Err(anyhow!("{}: no data rows", path.display()));
    }
    Ok(log)
}
