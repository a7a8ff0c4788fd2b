//! Figure 10: the wavenumber of the optimal periodic gait over N and w (section 3.2,
//! "Wavenumber"; p = 100), from the embedded sweep run in memory
//! (`peristalsis::sweep::evaluate`: the closed-form choice `⌊κ⌋`/`⌈κ⌉` of
//! `κ = N/(2π) arccos(½(6w − L³)/(3w + L³))`) and drawn as a heatmap; checked: about N/3 at
//! w = 0, equal at every point to the FFT of the circulant rows
//! (`peristalsis_optim::periodic_optimum`), and non-increasing in w.

use super::{FIG10, Section, cell, claim, source, write_csv};
use anyhow::{Result, anyhow};
use peristalsis_friction::PModel;
use std::collections::BTreeMap;
use std::path::Path;

pub(super) fn fig10(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "fig10",
        "Figure 10: wavenumber of the optimal periodic gait over N and w",
        "Section 3.2 (wavenumber): the optimal wavenumber is an integer close to \
         κ = N/(2π) arccos(½ (6w − L³)/(3w + L³)); it depends on the order of magnitude of w, and \
         for w = 0 it is about N/3.",
    );
    sec.scenarios.push(FIG10.0.into());
    let run = peristalsis::sweep::evaluate(source(FIG10))?;
    write_csv(dir, &mut sec, "fig10_wavenumber_map.csv", &run.csv)?;
    let mut map = run
        .heatmap
        .ok_or_else(|| anyhow!("internal: the Figure 10 sweep is not 2D"))?;
    map.caption = "periodic crawler, p = 100, L = 1, T = 1, c = 1; N = 3 … 250, w = 0 and 199 log-spaced values 1e-3 … 100".into();
    map.x_label = "control-cost weight w".into();
    map.y_label = "number of segments N".into();
    let files = crate::plot::write_heatmap(&map, dir, "fig10_wavenumber_map")?;
    sec.wrote(dir, files);
    let get = |r: &BTreeMap<String, String>, k: &str| cell(r, k, "fig10");
    let mut w0_worst: f64 = 0.0;
    let mut closed_form_mismatch = 0;
    let mut monotone = true;
    let mut last: Option<(f64, f64)> = None;
    for r in &run.rows {
        let (n, w, k) = (get(r, "segments")?, get(r, "w")?, get(r, "wavenumber")?);
        if w == 0.0 {
            w0_worst = w0_worst.max((k - n / 3.0).abs());
        }
        // the FFT of the circulant rows, independent of the closed form the sweep ran
        let kf = peristalsis_optim::periodic_optimum(n as usize, 1.0, PModel::new(100.0)?, w)?
            .wavenumber;
        if kf as f64 != k {
            closed_form_mismatch += 1;
        }
        if let Some((n0, k0)) = last
            && n0 == n
            && k > k0
        {
            monotone = false;
        }
        last = Some((n, k));
    }
    sec.number("grid points", run.rows.len() as f64);
    sec.number("max |k − N/3| at w = 0", w0_worst);
    sec.number(
        "points where the FFT path and the closed form differ",
        closed_form_mismatch as f64,
    );
    sec.claims.push(claim(
        "at w = 0 the wavenumber is about N/3 (κ = N/3 exactly; k is ⌊κ⌋ or ⌈κ⌉)",
        w0_worst < 1.0,
        format!("max |k − N/3| = {w0_worst:.3} over N = 3 … 250"),
    ));
    sec.claims.push(claim(
        "the map (the closed-form ⌊κ⌋/⌈κ⌉ choice) equals the FFT of the circulant rows at every point",
        closed_form_mismatch == 0,
        format!("{closed_form_mismatch} of {} points differ", run.rows.len()),
    ));
    sec.claims.push(claim(
        "for each N the wavenumber falls as w grows (it is set by the order of magnitude of w)",
        monotone,
        "non-increasing in w along every row of the grid",
    ));
    Ok(sec)
}
