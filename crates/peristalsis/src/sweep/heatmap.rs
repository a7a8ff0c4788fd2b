//! The heatmap of a 2D sweep as data (a column over the two axes, labels, scales): the
//! figures crate draws it; nothing here draws or prints.

use super::checkpoint::Outcome;
use super::grid::{Axis, number};
use super::plan::{Sweep, toml_to_json};

/// The data of a 2D sweep's heatmap: `None` for another grid, or when no point has a number
/// in the heatmap's column (every point failed).
pub(super) fn heatmap_of(sweep: &Sweep, done: &[(usize, Outcome)]) -> Option<Heatmap> {
    if sweep.axes.len() != 2 {
        return None;
    }
    let column = &sweep.heatmap;
    let (ny, nx) = (sweep.axes[0].values.len(), sweep.axes[1].values.len());
    let mut cells = vec![None; nx * ny];
    let mut seen = false;
    for (i, o) in done {
        if let Ok(c) = o
            && let Some(text) = c.get(column)
        {
            seen = true;
            cells[*i] = text.parse::<f64>().ok().filter(|x| x.is_finite());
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
