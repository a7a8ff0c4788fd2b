//! Long crawlers (issue 7, beyond the paper): `λ_max·N` of the finite crawler for
//! N = 2⁶ … 2²⁰ (the structured solver, from the embedded sweep) against the periodic limit
//! `Λ = (p − 1) sin θ*/(L ĝ(θ*))` (`peristalsis_optim::continuum_limit`; section 3.2, "The
//! Edge-Effect"): convergence from below, the relative gap falling like N⁻², and the IPD phase
//! step approaching θ*.

use super::{LONG, Section, cell, claim, sci, source, write_csv};
use crate::chart::{Figure, Mark, Panel, Series};
use anyhow::Result;
use anyhow::anyhow;
use peristalsis_friction::PModel;
use plotters::prelude::SeriesLabelPosition;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

pub(super) fn long_crawler(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "long",
        "Long crawlers: λ_max·N against the periodic limit (beyond the paper)",
        "Section 3.2 (edge effect) suggests that a long finite crawler behaves like the periodic \
         one away from its ends: as N grows at fixed segment length, λ_max·N should converge to \
         the periodic supremum (p − 1) sin θ*/(L ĝ(θ*)) with θ* = arccos(½(6w − L³)/(3w + L³)), \
         and the optimal phase step to θ*. The structured O(N log N) solver reaches N = 2²⁰.",
    );
    sec.scenarios.push(LONG.0.into());
    let run = peristalsis::sweep::evaluate(source(LONG))?;
    write_csv(dir, &mut sec, "long_crawler.csv", &run.csv)?;
    let get = |r: &BTreeMap<String, String>, k: &str| cell(r, k, "long-crawler");
    let (theta, limit) = peristalsis_optim::continuum_limit(1.0, PModel::new(100.0)?, 1.0)?;
    let mut ln = Vec::new();
    let mut err = Vec::new();
    let mut gap = Vec::new();
    let mut step_err = Vec::new();
    for r in &run.rows {
        let n = get(r, "segments")?;
        let lam = get(r, "eigenvalue")? * n;
        ln.push((n, lam));
        err.push((n, ((limit - lam) / limit).abs()));
        gap.push((n, get(r, "relative_gap")?));
        step_err.push((n, (get(r, "ipd.step")? - theta).abs()));
    }
    let slope = |pts: &[(f64, f64)]| -> f64 {
        let xs: Vec<(f64, f64)> = pts
            .iter()
            .filter(|q| q.1 > 0.0)
            .map(|q| (q.0.ln(), q.1.ln()))
            .collect();
        let m = xs.len() as f64;
        let (mx, my) = (
            xs.iter().map(|q| q.0).sum::<f64>() / m,
            xs.iter().map(|q| q.1).sum::<f64>() / m,
        );
        xs.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum::<f64>()
            / xs.iter().map(|q| (q.0 - mx).powi(2)).sum::<f64>()
    };
    let (rate, gap_rate) = (slope(&err), slope(&gap));
    let (n_max, lam_max) = *ln.last().ok_or_else(|| anyhow!("internal: empty sweep"))?;
    let err_last = err.last().map(|q| q.1).unwrap_or(f64::NAN);
    let figure = Figure {
        title: sec.title.clone(),
        caption: vec![format!(
            "p = 100, w = 1, L = 1, T = 1, N = 2⁶ … 2²⁰ (structured solver); limit Λ = {limit:.12}, θ* = {theta:.10}."
        )],
        panels: vec![
            Panel {
                title: "(A) λ_max·N and its limit Λ".into(),
                x_label: "number of segments N".into(),
                y_label: "λ_max · N".into(),
                x_log: true,
                series: vec![
                    Series::new("finite crawler", ln.clone(), Mark::LinePoints, 0),
                    Series::new(
                        "periodic limit Λ",
                        vec![(ln[0].0, limit), (n_max, limit)],
                        Mark::Line,
                        3,
                    ),
                ],
                legend: Some(SeriesLabelPosition::LowerRight),
                ..Default::default()
            },
            Panel {
                title: "(B) convergence and the near-optimal band".into(),
                x_label: "number of segments N".into(),
                y_label: "relative value".into(),
                x_log: true,
                y_log: true,
                series: vec![
                    Series::new("|Λ − λ_max·N| / Λ", err.clone(), Mark::LinePoints, 0),
                    Series::new("gap (λ₁ − λ₂)/λ₁", gap.clone(), Mark::LinePoints, 1),
                    Series::new(
                        "|IPD step − θ*| (rad)",
                        step_err.clone(),
                        Mark::LinePoints,
                        2,
                    ),
                ],
                legend: Some(SeriesLabelPosition::LowerLeft),
                ..Default::default()
            },
        ],
        columns: 2,
        size: (1300, 600),
    };
    let files = crate::chart::write_figure(&figure, dir, "long_crawler")?;
    sec.wrote(dir, files);
    sec.number("limit Λ = (p−1) sin θ*/(L ĝ(θ*))", limit);
    sec.number("θ*", theta);
    sec.number(format!("λ_max·N at N = {n_max}"), lam_max);
    sec.number("relative distance to Λ at the largest N", err_last);
    sec.number("fitted rate of |Λ − λN| (exponent of N)", rate);
    sec.number("fitted rate of the relative gap (exponent of N)", gap_rate);
    let below = ln.iter().all(|q| q.1 <= limit * (1.0 + 1e-12));
    sec.claims.push(claim(
        "λ_max·N converges to the periodic limit Λ from below (to 1e-9 at N = 2²⁰)",
        below && err_last <= 1e-9,
        format!(
            "relative distance {} at N = {n_max}; all values ≤ Λ: {below}; fitted rate N^{rate:.2}",
            sci(err_last)
        ),
    ));
    sec.claims.push(claim(
        "the near-optimal band narrows: the relative gap λ₁ − λ₂ falls like N⁻² (fitted exponent within 0.3 of −2)",
        (gap_rate + 2.0).abs() <= 0.3,
        format!("fitted exponent {gap_rate:.3}"),
    ));
    let late: f64 = step_err
        .iter()
        .filter(|q| q.0 >= 4096.0)
        .map(|q| q.1)
        .fold(0.0, f64::max);
    sec.claims.push(claim(
        "the phase step per segment approaches the periodic θ* (within 1e-3 rad for N ≥ 4096)",
        late <= 1e-3,
        format!("max |IPD step − θ*| = {} rad for N ≥ 4096", sci(late)),
    ));
    let _ = PI;
    Ok(sec)
}
