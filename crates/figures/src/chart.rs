//! Line, point and bar charts for `reproduce`: a [`Figure`] is a title, caption lines and a grid
//! of [`Panel`]s, each with linear or logarithmic axes, several [`Series`] and a legend. Drawn
//! by plotters into SVG and PNG from the same code, with the bundled font ([`crate::plot`]).

use crate::plot::short;
use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::coord::ranged1d::{AsRangedCoord, Ranged, ValueFormatter};
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    Line,
    Points,
    LinePoints,
    /// Vertical bars of this width (in x units) from the bottom of the axis (or 0).
    Bars(f64),
}

/// One data series; `colour` indexes the palette.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub mark: Mark,
    pub colour: usize,
    /// Optional text drawn beside each point (same length as `points`, or empty).
    pub labels: Vec<String>,
}

impl Series {
    pub fn new(
        name: impl Into<String>,
        points: Vec<(f64, f64)>,
        mark: Mark,
        colour: usize,
    ) -> Self {
        Self {
            name: name.into(),
            points,
            mark,
            colour,
            labels: vec![],
        }
    }
}

/// One chart of a figure.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_log: bool,
    pub y_log: bool,
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Fixed x tick labels (categorical axes, e.g. N under grouped bars).
    pub x_ticks: Option<Vec<(f64, String)>>,
    pub series: Vec<Series>,
    /// Where the legend goes: `None` for no legend.
    pub legend: Option<SeriesLabelPosition>,
}

/// A titled grid of panels.
pub struct Figure {
    pub title: String,
    /// Caption lines (parameters of the paper's figure), each short enough for the width.
    pub caption: Vec<String>,
    pub panels: Vec<Panel>,
    pub columns: usize,
    pub size: (u32, u32),
}

/// A colour-blind-safe palette (Okabe & Ito), then greys.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(0, 0, 0),
];

fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The data range of one axis over all series (positive values only on a log axis), padded.
fn auto_range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return if log { (0.1, 10.0) } else { (0.0, 1.0) };
    }
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let pad = ((b - a) * 0.05).max(0.05);
        (10f64.powf(a - pad), 10f64.powf(b + pad))
    } else if hi > lo {
        let pad = (hi - lo) * 0.05;
        (lo - pad, hi + pad)
    } else {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - d, hi + d)
    }
}

/// Tick labels for an axis over `[lo, hi]`: on a linear axis, as many decimals as the tick
/// spacing (about a tenth of the range) needs, one format for the whole axis (scientific when
/// the magnitudes are very small or large); on a log axis powers of ten as `1e-4` (plain for
/// 0.01 … 1000) and other values with three significant digits.
fn axis_format(lo: f64, hi: f64, log: bool) -> impl Fn(f64) -> String {
    let top = lo.abs().max(hi.abs());
    let step = (hi - lo).abs() / 10.0;
    move |v: f64| -> String {
        if log {
            let e = v.log10().round();
            if (v / 10f64.powf(e) - 1.0).abs() < 1e-9 {
                return if (-2.0..=3.0).contains(&e) {
                    short(&format!("{v}"))
                } else {
                    format!("1e{}", e as i32)
                };
            }
            return short(&format!("{v}"));
        }
        if v.abs() < step * 1e-6 {
            return "0".into();
        }
        if !(1e-3..1e6).contains(&top) {
            // mantissa digits from the spacing relative to the magnitude
            let e = top.log10().floor();
            let d = ((e - step.log10().floor()).max(0.0) as usize).min(8);
            return format!("{v:.d$e}");
        }
        let d = ((-step.log10().floor()).max(0.0) as usize).min(12);
        format!("{v:.d$}")
    }
}

fn draw_panel<DB, X, Y>(area: &DrawingArea<DB, Shift>, p: &Panel, xs: X, ys: Y) -> Result<()>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
    Y::CoordDescType: Ranged<ValueType = f64> + ValueFormatter<f64>,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing a chart: {e:?}");
    let mut chart = ChartBuilder::on(area)
        .caption(p.title.clone(), ("sans-serif", 18))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(52)
        .y_label_area_size(84)
        .build_cartesian_2d(xs, ys)
        .map_err(err)?;
    let (xr, yr) = (chart.x_range(), chart.y_range());
    let y_fmt = axis_format(yr.start, yr.end, p.y_log);
    let x_fmt = axis_format(xr.start, xr.end, p.x_log);
    let ticks = p.x_ticks.clone();
    let fmt = |v: &f64| y_fmt(*v);
    let tick_fmt = move |v: &f64| -> String {
        match &ticks {
            Some(t) => t
                .iter()
                .find(|(x, _)| (x - v).abs() < 1e-9)
                .map(|(_, s)| s.clone())
                .unwrap_or_default(),
            None => x_fmt(*v),
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(p.x_label.clone())
        .y_desc(p.y_label.clone())
        .label_style(("sans-serif", 14))
        .axis_desc_style(("sans-serif", 16))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .y_label_formatter(&fmt)
        .x_label_formatter(&tick_fmt);
    if let Some(t) = &p.x_ticks {
        mesh.x_labels(t.len().max(2) * 8);
    }
    mesh.draw().map_err(err)?;
    let (y_lo, _) = {
        let r = chart.y_range();
        (r.start, r.end)
    };
    let base = if y_lo < 0.0 && !p.y_log { 0.0 } else { y_lo };
    for s in &p.series {
        let c = colour(s.colour);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|(x, y)| {
                x.is_finite() && y.is_finite() && (!p.x_log || *x > 0.0) && (!p.y_log || *y > 0.0)
            })
            .collect();
        let anno = match s.mark {
            Mark::Line | Mark::LinePoints => {
                if s.mark == Mark::LinePoints {
                    chart
                        .draw_series(pts.iter().map(|&q| Circle::new(q, 3, c.filled())))
                        .map_err(err)?;
                }
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        pts.clone(),
                        c.stroke_width(2),
                    )))
                    .map_err(err)?
            }
            Mark::Points => chart
                .draw_series(pts.iter().map(|&q| Circle::new(q, 4, c.filled())))
                .map_err(err)?,
            Mark::Bars(w) => chart
                .draw_series(pts.iter().map(|&(x, y)| {
                    Rectangle::new([(x - 0.5 * w, base), (x + 0.5 * w, y)], c.filled())
                }))
                .map_err(err)?,
        };
        if p.legend.is_some() && !s.name.is_empty() {
            let name = s.name.clone();
            match s.mark {
                Mark::Points | Mark::Bars(_) => anno.label(name).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled())
                }),
                _ => anno.label(name).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                }),
            };
        }
        for (q, text) in s.points.iter().zip(&s.labels) {
            chart
                .draw_series(std::iter::once(Text::new(
                    text.clone(),
                    *q,
                    ("sans-serif", 13).into_font().color(&BLACK),
                )))
                .map_err(err)?;
        }
    }
    if let Some(pos) = &p.legend {
        chart
            .configure_series_labels()
            .position(pos.clone())
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, f: &Figure) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing a figure: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let head = 44 + 20 * f.caption.len() as u32;
    let (top, body) = root.split_vertically(head);
    top.draw(&Text::new(
        f.title.clone(),
        (20, 10),
        ("sans-serif", 22).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    for (i, line) in f.caption.iter().enumerate() {
        top.draw(&Text::new(
            line.clone(),
            (20, 42 + 20 * i as i32),
            ("sans-serif", 15).into_font().color(&BLACK.mix(0.75)),
        ))
        .map_err(err)?;
    }
    let cols = f.columns.max(1);
    let rows = f.panels.len().div_ceil(cols).max(1);
    let areas = body.split_evenly((rows, cols));
    for (p, area) in f.panels.iter().zip(&areas) {
        let xr = p.x_range.unwrap_or_else(|| {
            auto_range(
                p.series.iter().flat_map(|s| s.points.iter().map(|q| q.0)),
                p.x_log,
            )
        });
        let yr = p.y_range.unwrap_or_else(|| {
            let bars = p.series.iter().any(|s| matches!(s.mark, Mark::Bars(_)));
            let (lo, hi) = auto_range(
                p.series.iter().flat_map(|s| s.points.iter().map(|q| q.1)),
                p.y_log,
            );
            // bars start at zero
            if bars && !p.y_log && lo > 0.0 {
                (0.0, hi)
            } else {
                (lo, hi)
            }
        });
        match (p.x_log, p.y_log) {
            (false, false) => draw_panel(area, p, xr.0..xr.1, yr.0..yr.1)?,
            (true, false) => draw_panel(area, p, (xr.0..xr.1).log_scale(), yr.0..yr.1)?,
            (false, true) => draw_panel(area, p, xr.0..xr.1, (yr.0..yr.1).log_scale())?,
            (true, true) => {
                draw_panel(area, p, (xr.0..xr.1).log_scale(), (yr.0..yr.1).log_scale())?
            }
        }
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Writes `dir/stem.svg` and `dir/stem.png`.
pub fn write_figure(f: &Figure, dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
    crate::plot::write_both(
        dir,
        stem,
        f.size,
        |root| draw(root, f),
        |root| draw(root, f),
    )
}
