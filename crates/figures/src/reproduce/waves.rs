//! Figures 4 and 5: the rear end `x₁(t)` of the continuous crawler (eq. 5) under the smooth
//! (eq. 26) and the square (eq. 27) contraction wave for p = 0, 0.5, 2, 10, ∞, from the
//! embedded `configs/fig4`, `configs/fig5` scenarios through `peristalsis::wave::compute`;
//! claims: prograde for p < 1, retrograde for p > 1, and the mean velocity equal to the closed
//! form of section 3.1.

use super::{FIG4, FIG5, Section, claim, csv, num, p_label, sci, source, write_csv};
use crate::chart::{Figure, Mark, Panel, Series};
use anyhow::Result;
use anyhow::bail;
use peristalsis::args::WaveArgs;
use peristalsis::output::Computed;
use peristalsis::scenario::parse;
use plotters::prelude::SeriesLabelPosition;
use rayon::prelude::*;
use serde_json::Value;
use std::path::Path;

fn waves(
    dir: &Path,
    id: &'static str,
    stem: &str,
    title: &str,
    paper: &'static str,
    caption: Vec<String>,
    files: &[(&str, &str)],
) -> Result<Section> {
    let mut sec = Section::new(id, title, paper);
    let runs: Vec<Result<(f64, Computed)>> = files
        .par_iter()
        .map(|&f| {
            let src = source(f);
            let a: WaveArgs = parse(&src)?;
            let c = peristalsis::wave::compute(&a, Some(&src), true)?;
            Ok((a.p.0, c))
        })
        .collect();
    let mut runs = runs.into_iter().collect::<Result<Vec<_>>>()?;
    runs.sort_by(|a, b| a.0.total_cmp(&b.0));
    sec.scenarios = files.iter().map(|f| f.0.to_string()).collect();
    let times: Vec<f64> = runs[0].1.tables[0].1.rows.iter().map(|r| r[0]).collect();
    for (_, c) in &runs {
        let t: Vec<f64> = c.tables[0].1.rows.iter().map(|r| r[0]).collect();
        if t != times {
            bail!("internal: the {id} scenarios sample different times");
        }
    }
    let mut header = vec!["t".to_string()];
    header.extend(
        runs.iter()
            .map(|(p, _)| format!("x1_{}", p_label(*p).replace(' ', ""))),
    );
    let rows: Vec<Vec<f64>> = (0..times.len())
        .map(|i| {
            let mut r = vec![times[i]];
            r.extend(runs.iter().map(|(_, c)| c.tables[0].1.rows[i][1]));
            r
        })
        .collect();
    write_csv(dir, &mut sec, &format!("{stem}.csv"), &csv(&header, &rows))?;
    let series = runs
        .iter()
        .enumerate()
        .map(|(j, (p, c))| {
            let pts = c.tables[0].1.rows.iter().map(|r| (r[0], r[1])).collect();
            Series::new(p_label(*p), pts, Mark::Line, j)
        })
        .collect();
    let figure = Figure {
        title: title.to_string(),
        caption,
        panels: vec![Panel {
            x_label: "time t".into(),
            y_label: "rear end position x₁(t)".into(),
            series,
            legend: Some(SeriesLabelPosition::UpperLeft),
            ..Default::default()
        }],
        columns: 1,
        size: (900, 640),
    };
    let files = crate::chart::write_figure(&figure, dir, stem)?;
    sec.wrote(dir, files);
    let mut worst: f64 = 0.0;
    let mut directions_ok = true;
    let mut detail = Vec::new();
    for (p, c) in &runs {
        let s = &c.summary;
        let v = num(s, "mean_velocity")?;
        let dirn = s.get("direction").and_then(Value::as_str).unwrap_or("");
        let expected = if *p < 1.0 { "prograde" } else { "retrograde" };
        directions_ok &= dirn == expected;
        detail.push(format!("{}: {dirn}", p_label(*p)));
        sec.number(format!("mean velocity, {}", p_label(*p)), v);
        if let Some(cf) = s.get("closed_form").and_then(Value::as_object) {
            let vc = num(cf, "mean_velocity")?;
            worst = worst.max((v - vc).abs() / vc.abs());
            sec.number(format!("closed-form mean velocity, {}", p_label(*p)), vc);
        } else {
            worst = f64::INFINITY;
        }
    }
    sec.claims.push(claim(
        "prograde motion (with the wave) for p < 1, retrograde (against it) for p > 1",
        directions_ok,
        detail.join("; "),
    ));
    sec.claims.push(claim(
        "the numerical mean velocity (quadrature of eq. 5) equals the closed form of section 3.1",
        worst <= 1e-9,
        format!("max relative difference {}", sci(worst)),
    ));
    Ok(sec)
}

pub(super) fn fig4(dir: &Path) -> Result<Section> {
    waves(
        dir,
        "fig4",
        "fig4_smooth_wave",
        "Figure 4: x₁(t) under the smooth contraction wave (26)",
        "Section 3.1: for p < 1 (p = 0: Newtonian) the motion is prograde, in the direction of the \
         wave, as in snails; for p > 1 (p = ∞: free slip / perfect grip, setae) it is retrograde, \
         as in earthworms.",
        vec!["ε₀ = 0.6, L = 1, c = 1.5 (wavelength L, period L/c); p = 0, 0.5, 2, 10, ∞. Dynamics: eq. (5).".into()],
        &FIG4,
    )
}

pub(super) fn fig5(dir: &Path) -> Result<Section> {
    waves(
        dir,
        "fig5",
        "fig5_square_wave",
        "Figure 5: x₁(t) under the square contraction wave (27)",
        "Section 3.1: as for the smooth wave, the motion is prograde for p < 1 and retrograde for \
         p > 1; x₁ is piecewise linear in t (closed form with A(p), B(p)).",
        vec!["δ = 0.6, ξ = 0.5 (the caption's \"T = 0.5\"), L = 1, c = 1.5; p = 0, 0.5, 2, 10, ∞ (p = 10 lies under p = ∞).".into()],
        &FIG5,
    )
}
