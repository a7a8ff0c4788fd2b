//! Figures with plotters: SVG and PNG from the same drawing code, text in the bundled DejaVu
//! Sans (registered with plotters' `ab_glyph` backend), so no system font library is needed
//! and a PNG looks the same on every machine. Files are written atomically.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the bundled font as `sans-serif` (once per process).
pub fn fonts() {
    REGISTER.call_once(|| {
        // the bytes are a valid TrueType font (checked by the tests: every PNG has text)
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A heatmap's data (the sweep engine fills it).
pub use peristalsis::sweep::Heatmap;

/// Blue (−1) through white (0) to red (+1); `t` is clamped to [−1, 1].
pub fn diverging(t: f64) -> RGBColor {
    let t = t.clamp(-1.0, 1.0);
    let (end, a) = if t < 0.0 {
        ((33.0, 102.0, 172.0), -t)
    } else {
        ((178.0, 24.0, 43.0), t)
    };
    let mix = |e: f64| (255.0 + (e - 255.0) * a).round() as u8;
    RGBColor(mix(end.0), mix(end.1), mix(end.2))
}

/// A tick label: integers as they are, other numbers with three significant digits.
pub fn short(text: &str) -> String {
    match text.parse::<f64>() {
        Ok(x) if x == x.trunc() && x.abs() < 1e6 => format!("{}", x as i64),
        Ok(x) if (1e-3..1e4).contains(&x.abs()) => {
            let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
            let s = format!("{x:.digits$}");
            if s.contains('.') {
                s.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                s
            }
        }
        Ok(x) => format!("{x:.1e}"),
        Err(_) => text.to_string(),
    }
}

/// A round step (1, 2 or 5 times a power of ten) near `raw`.
fn nice_step(raw: f64) -> f64 {
    let e = 10f64.powf(raw.log10().floor());
    let f = raw / e;
    e * if f <= 1.0 {
        1.0
    } else if f <= 2.0 {
        2.0
    } else if f <= 5.0 {
        5.0
    } else {
        10.0
    }
}

/// Tick positions (fractional cell indices) and labels for an axis whose cells hold `values`.
/// For increasing values the ticks sit at round numbers (decades on a log axis, and 0 if it is a
/// value), placed by interpolating between the neighbouring cells (in log on a log axis);
/// otherwise at evenly spaced cells, labelled with their values.
pub fn ticks(values: &[f64], log: bool, max: usize) -> Vec<(f64, String)> {
    let n = values.len();
    let increasing = values.windows(2).all(|w| w[0] < w[1]);
    if n == 0 {
        return vec![];
    }
    if !increasing || n == 1 {
        let step = n.div_ceil(max.max(1)).max(1);
        return (0..n)
            .step_by(step)
            .map(|i| (i as f64, short(&format!("{}", values[i]))))
            .collect();
    }
    // fractional index of a value inside [values[0], values[n-1]]
    let locate = |v: f64| -> f64 {
        let j = values.partition_point(|&x| x < v).clamp(1, n - 1);
        let (a, b) = (values[j - 1], values[j]);
        let t = if log && a > 0.0 {
            (v.ln() - a.ln()) / (b.ln() - a.ln())
        } else {
            (v - a) / (b - a)
        };
        (j - 1) as f64 + t.clamp(0.0, 1.0)
    };
    let (lo, hi) = (values[0], values[n - 1]);
    let mut out = Vec::new();
    if log {
        let pos_lo = values.iter().copied().find(|&x| x > 0.0).unwrap_or(hi);
        if lo <= 0.0 {
            out.push((0.0, short(&format!("{lo}"))));
        }
        let (e0, e1) = (pos_lo.log10().ceil() as i32, hi.log10().floor() as i32);
        let every = ((e1 - e0 + 1) as usize).div_ceil(max.max(1)).max(1);
        for e in (e0..=e1).step_by(every) {
            let v = 10f64.powi(e);
            out.push((locate(v), short(&format!("{v}"))));
        }
    } else {
        let step = nice_step((hi - lo) / max.max(2) as f64);
        let mut k = (lo / step).ceil();
        while k * step <= hi * (1.0 + 1e-12) {
            let v = k * step;
            out.push((locate(v), short(&format!("{v}"))));
            k += 1.0;
        }
    }
    // labels closer than half the nominal spacing would overlap (e.g. 0 beside 0.001)
    let gap = n as f64 / (2.0 * max.max(1) as f64);
    let mut kept: Vec<(f64, String)> = Vec::new();
    for t in out {
        if kept.last().is_none_or(|last| t.0 - last.0 >= gap) {
            kept.push(t);
        }
    }
    kept
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, m: &Heatmap) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("drawing the heatmap: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (width, _) = root.dim_in_pixel();
    let (top, body) = root.split_vertically(64);
    top.draw(&Text::new(
        m.title.clone(),
        (20, 8),
        ("sans-serif", 24).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    top.draw(&Text::new(
        m.caption.clone(),
        (20, 40),
        ("sans-serif", 15).into_font().color(&BLACK.mix(0.75)),
    ))
    .map_err(err)?;
    let (left, right) = body.split_horizontally(width.saturating_sub(150));
    let (lo, hi) = m
        .values
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    };
    let (lo, hi) = if m.diverging {
        let r = lo.abs().max(hi.abs());
        (-r, r)
    } else {
        (lo, hi)
    };
    let paint = |v: f64| -> RGBColor {
        if m.diverging {
            diverging(v / hi)
        } else {
            ViridisRGB.get_color_normalized(v, lo, hi)
        }
    };
    let mut chart = ChartBuilder::on(&left)
        .margin(12)
        .x_label_area_size(64)
        .y_label_area_size(84)
        .build_cartesian_2d(-0.5..m.nx as f64 - 0.5, -0.5..m.ny as f64 - 0.5)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_axes()
        .draw()
        .map_err(err)?;
    let grey = RGBColor(200, 200, 200);
    // runs of equal values along a row are one rectangle (a piecewise-constant map such as a
    // wavenumber gives a small SVG)
    let mut runs = Vec::new();
    for j in 0..m.ny {
        let row = &m.values[j * m.nx..(j + 1) * m.nx];
        let mut i0 = 0;
        for i in 1..=m.nx {
            if i == m.nx || row[i] != row[i0] {
                runs.push((i0, i, j, row[i0]));
                i0 = i;
            }
        }
    }
    chart
        .draw_series(runs.into_iter().map(|(i0, i1, j, v)| {
            let colour = match v {
                Some(v) => paint(v),
                None => grey,
            };
            Rectangle::new(
                [
                    (i0 as f64 - 0.5, j as f64 - 0.5),
                    (i1 as f64 - 0.5, j as f64 + 0.5),
                ],
                colour.filled(),
            )
        }))
        .map_err(err)?;
    // frame, ticks at round values of the axes (placed by interpolation between cells), labels
    let (px, py) = chart.plotting_area().get_pixel_range();
    let (x0, x1, y0, y1) = (px.start, px.end, py.start, py.end);
    let tick_font = ("sans-serif", 15).into_font().color(&BLACK);
    let desc_font = ("sans-serif", 18).into_font().color(&BLACK);
    root.draw(&Rectangle::new([(x0, y0), (x1, y1)], BLACK.stroke_width(1)))
        .map_err(err)?;
    for (pos, label) in ticks(&m.x_values, m.x_log, 8) {
        let x = chart.backend_coord(&(pos, 0.0)).0;
        root.draw(&PathElement::new(vec![(x, y1), (x, y1 + 6)], BLACK))
            .map_err(err)?;
        root.draw(&Text::new(
            label,
            (x, y1 + 9),
            tick_font.clone().pos(Pos::new(HPos::Center, VPos::Top)),
        ))
        .map_err(err)?;
    }
    for (pos, label) in ticks(&m.y_values, m.y_log, 10) {
        let y = chart.backend_coord(&(0.0, pos)).1;
        root.draw(&PathElement::new(vec![(x0 - 6, y), (x0, y)], BLACK))
            .map_err(err)?;
        root.draw(&Text::new(
            label,
            (x0 - 9, y),
            tick_font.clone().pos(Pos::new(HPos::Right, VPos::Center)),
        ))
        .map_err(err)?;
    }
    let axis_name = |name: &str, log: bool| {
        if log {
            format!("{name} (log scale)")
        } else {
            name.to_string()
        }
    };
    root.draw(&Text::new(
        axis_name(&m.x_label, m.x_log),
        ((x0 + x1) / 2, y1 + 34),
        desc_font.clone().pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(err)?;
    root.draw(&Text::new(
        axis_name(&m.y_label, m.y_log),
        (x0 - 70, (y0 + y1) / 2),
        desc_font
            .clone()
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Top)),
    ))
    .map_err(err)?;
    // colour bar
    let mut bar = ChartBuilder::on(&right)
        .margin_top(12)
        .margin_bottom(68)
        .margin_right(12)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(err)?;
    bar.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(8)
        .y_label_formatter(&|v| short(&format!("{v}")))
        .y_desc(m.value_label.clone())
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 18))
        .draw()
        .map_err(err)?;
    let steps = 256;
    bar.draw_series((0..steps).map(|s| {
        let a = lo + (hi - lo) * s as f64 / steps as f64;
        let b = lo + (hi - lo) * (s + 1) as f64 / steps as f64;
        Rectangle::new([(0.0, a), (1.0, b)], paint(0.5 * (a + b)).filled())
    }))
    .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

const SIZE: (u32, u32) = (1000, 720);

/// Writes `dir/stem.svg` and `dir/stem.png` (each through a temporary file and a rename).
pub fn write_heatmap(m: &Heatmap, dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
    write_both(dir, stem, SIZE, |root| draw(root, m), |root| draw(root, m))
}

/// Draws the same picture into `dir/stem.svg` and `dir/stem.png` (`svg` and `png` are the one
/// drawing function instantiated for the two backends), each written atomically.
pub fn write_both<S, P>(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    svg: S,
    png: P,
) -> Result<Vec<PathBuf>>
where
    S: FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> Result<()>,
    P: FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
{
    fonts();
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        svg(root)?;
    }
    let svg_name = format!("{stem}.svg");
    peristalsis::output::write_atomic(dir, &svg_name, &text)?;
    let png_name = format!("{stem}.png");
    // the encoder picks the format from the extension: keep `.png` at the end of the temporary
    let tmp = dir.join(format!(".{stem}.tmp-{}.png", std::process::id()));
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        if let Err(e) = png(root) {
            let _ = std::fs::remove_file(&tmp);
            return Err(e);
        }
    }
    std::fs::rename(&tmp, dir.join(&png_name))
        .map_err(|e| anyhow!("cannot create {}: {e}", dir.join(&png_name).display()))?;
    Ok(vec![dir.join(svg_name), dir.join(png_name)])
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn tick_labels() {
        assert_eq!(short("3"), "3");
        assert_eq!(short("100.0"), "100");
        assert_eq!(short("0.001"), "0.001");
        assert_eq!(short("0.0031622776601683794"), "0.00316");
        assert_eq!(short("31.622776601683793"), "31.6");
        assert_eq!(short("1.5e-7"), "1.5e-7");
    }

    #[test]
    fn ticks_sit_on_round_values() {
        let n: Vec<f64> = (3..=250).map(f64::from).collect();
        let t = super::ticks(&n, false, 10);
        assert_eq!(t[0], (47.0, "50".to_string()));
        assert_eq!(t.last().unwrap(), &(247.0, "250".to_string()));
        let mut w = vec![0.0];
        w.extend((0..5).map(|i| 10f64.powi(i - 2)));
        let t = super::ticks(&w, true, 8);
        let labels: Vec<&str> = t.iter().map(|x| x.1.as_str()).collect();
        assert_eq!(labels, ["0", "0.01", "0.1", "1", "10", "100"]);
        assert!((t[3].0 - 3.0).abs() < 1e-12);
    }
}
