//! Figure 11: Fang et al.'s optimal harmonic gait (`ε_n = a sin(2πt/T + η_n)`, section 4.1,
//! eq. 46) against the eigen gait (eqs. 48–49) at the same cost, from the embedded sweep
//! (`peristalsis::sweep::evaluate`) over N for p = 0 and 100: the eigen gait's larger average
//! velocity `u_s` (eq. 44), the reflection symmetry of the optimal phase differences (eq. 47),
//! the convergence of the Fang optimum, and the direction of both waves.

use super::{FIG11, Section, cell, claim, sci, short_num, source, write_csv};
use crate::chart::{Figure, Mark, Panel, Series};
use anyhow::Result;
use plotters::prelude::SeriesLabelPosition;
use std::collections::BTreeMap;
use std::path::Path;

pub(super) fn fig11(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "fig11",
        "Figure 11: Fang et al.'s optimal harmonic gait against the eigen gait",
        "Section 4.1: with ε_n = a sin(2πt/T + η_n) (Fang et al. 2015) the optimal phases (46) \
         have reflection-symmetric differences (47); the eigen gait (48–49) at the same \
         ∫ε̇·ε̇ = c* gives a slightly larger average velocity u_s (44).",
    );
    sec.scenarios.push(FIG11.0.into());
    let run = peristalsis::sweep::evaluate(source(FIG11))?;
    write_csv(dir, &mut sec, "fig11_fang.csv", &run.csv)?;
    let get = |r: &BTreeMap<String, String>, k: &str| cell(r, k, "fig11");
    let text = |r: &BTreeMap<String, String>, k: &str| r.get(k).cloned().unwrap_or_default();
    let mut panels = Vec::new();
    let (mut gains_ok, mut sym_ok, mut conv_ok, mut dir_ok) = (true, true, true, true);
    let (mut min_gain, mut max_gain, mut max_sym, mut max_grad) =
        (f64::INFINITY, 0.0f64, 0.0f64, 0.0f64);
    let mut min_at_best = usize::MAX;
    let mut dirs = Vec::new();
    for (pi, p) in [0.0, 100.0].iter().enumerate() {
        let rows: Vec<&BTreeMap<String, String>> = run
            .rows
            .iter()
            .filter(|r| get(r, "p").ok() == Some(*p))
            .collect();
        let mut fang = Vec::new();
        let mut eigen = Vec::new();
        let mut ticks = Vec::new();
        for (j, r) in rows.iter().enumerate() {
            let n = get(r, "segments")?;
            let (f, e) = (get(r, "fang_speed")?, get(r, "eigen_speed")?);
            let gain = get(r, "gain")?;
            fang.push((j as f64 - 0.18, f));
            eigen.push((j as f64 + 0.18, e));
            ticks.push((j as f64, format!("{n}")));
            gains_ok &= gain > 1.0 && e > f;
            min_gain = min_gain.min(gain);
            max_gain = max_gain.max(gain);
            let sym = get(r, "symmetry_error")?;
            max_sym = max_sym.max(sym);
            sym_ok &= sym <= 1e-8;
            let grad = get(r, "relative_gradient")?;
            max_grad = max_grad.max(grad);
            let at_best = get(r, "starts_at_best")? as usize;
            min_at_best = min_at_best.min(at_best);
            conv_ok &= grad <= 1e-8 && at_best >= 2;
            let (fd, ed) = (text(r, "fang_direction"), text(r, "eigen_direction"));
            let expected = if *p < 1.0 { "prograde" } else { "retrograde" };
            dir_ok &= fd == expected && ed == expected;
            dirs.push(format!("p = {p}, N = {n}: {fd}/{ed}"));
            sec.number(format!("gain u_s(eigen)/u_s(Fang), p = {p}, N = {n}"), gain);
        }
        panels.push(Panel {
            title: format!("({}) p = {}", ["A", "B"][pi], short_num(*p)),
            x_label: "number of segments N".into(),
            y_label: "average velocity u_s".into(),
            x_range: Some((-0.6, rows.len() as f64 - 0.4)),
            x_ticks: Some(ticks),
            series: vec![
                Series::new("Fang et al. optimum (46)", fang, Mark::Bars(0.34), 0),
                Series::new("eigen gait (48)", eigen, Mark::Bars(0.34), 1),
            ],
            legend: Some(SeriesLabelPosition::UpperLeft),
            ..Default::default()
        });
    }
    let figure = Figure {
        title: sec.title.clone(),
        caption: vec![
            "u_s (44) of the optimal Fang gait (blue) and of the eigen gait at the same cost c* (yellow);".into(),
            "T = 2π, a = 2⁻¹⁰, L = 1; 4 random starts per point; nonlinear u_s by trapezoidal quadrature.".into(),
        ],
        panels,
        columns: 2,
        size: (1300, 620),
    };
    let files = crate::chart::write_figure(&figure, dir, "fig11_fang")?;
    sec.wrote(dir, files);
    sec.number("max symmetry error (47)", max_sym);
    sec.number("max relative gradient at the Fang optimum", max_grad);
    sec.claims.push(claim(
        "the eigen gait beats Fang et al.'s optimum at every N and p",
        gains_ok,
        format!("gain {min_gain:.5} … {max_gain:.5}"),
    ));
    sec.claims.push(claim(
        "the optimal phase differences are reflection symmetric, p_n = p_{N−n} (47)",
        sym_ok,
        format!("max |p_n − p_(N−n)| = {}", sci(max_sym)),
    ));
    sec.claims.push(claim(
        "the Fang optimum is converged: relative gradient ≤ 1e-8 and at least 2 independent starts reach it",
        conv_ok,
        format!(
            "max relative gradient {}, fewest starts at the best {min_at_best} of 4",
            sci(max_grad)
        ),
    ));
    sec.claims.push(claim(
        "both gaits are prograde for p = 0 and retrograde for p = 100",
        dir_ok,
        dirs.join("; "),
    ));
    Ok(sec)
}
