//! Figure 2: the friction weight `g_p(ε) = (1 + ε)^(−p)` of the force law (eq. 4) for
//! p = 0 … 10 on `−0.5 ≤ ε ≤ 0.5`, checked against the power computed directly, `g_p(0) = 1`,
//! its monotonicity for p > 0, and the p = ∞ limit (free slip / perfect grip) of the log weight.

use super::{Section, claim, csv, p_label, sci, short_num, write_csv};
use crate::chart::{Figure, Mark, Panel, Series};
use anyhow::Result;
use peristalsis_friction::PModel;
use plotters::prelude::SeriesLabelPosition;
use std::path::Path;

pub(super) fn fig2(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "fig2",
        "Figure 2: the friction weight g_p(ε) = (1 + ε)^(−p) of the force law (4)",
        "Eq. (4): f = −μ g_p(ε) v with g_p(ε) = (1+ε)^(−p). p = 0 is Newtonian friction (3); for \
         p > 0 the resistance is higher when the segment is contracted (ε < 0) and lower when it \
         is extended; p → ∞ is the free-slip / perfect-grip limit.",
    );
    let ps = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0];
    let m = 200;
    let eps: Vec<f64> = (0..=m).map(|i| -0.5 + i as f64 / m as f64).collect();
    let mut rows = vec![vec![0.0; ps.len() + 1]; eps.len()];
    let mut worst_formula: f64 = 0.0;
    let mut at_zero: f64 = 0.0;
    let mut monotone = true;
    let mut series = Vec::new();
    for (j, &p) in ps.iter().enumerate() {
        let model = PModel::new(p)?;
        let mut pts = Vec::with_capacity(eps.len());
        for (i, &e) in eps.iter().enumerate() {
            let g = model.g(e)?;
            // independent reference: the power computed directly
            let reference = (1.0 + e).powf(-p);
            worst_formula = worst_formula.max((g - reference).abs() / reference);
            rows[i][0] = e;
            rows[i][j + 1] = g;
            if i > 0 && p > 0.0 && !(g < rows[i - 1][j + 1]) {
                monotone = false;
            }
            pts.push((e, g));
        }
        at_zero = at_zero.max((model.g(0.0)? - 1.0).abs());
        series.push(Series::new(p_label(p), pts, Mark::Line, j));
    }
    let mut header = vec!["strain".to_string()];
    header.extend(ps.iter().map(|p| format!("g_p{}", short_num(*p))));
    write_csv(dir, &mut sec, "fig2_friction.csv", &csv(&header, &rows))?;
    let inf = PModel::free_slip_perfect_grip();
    let (w_minus, w_zero, w_plus) = (
        inf.ln_weight(-0.1)?,
        inf.ln_weight(0.0)?,
        inf.ln_weight(0.1)?,
    );
    let figure = Figure {
        title: sec.title.clone(),
        caption: vec![
            "g_p(ε) for p = 0 (Newtonian), 0.5, 1, 2, 5, 10 on −0.5 ≤ ε ≤ 0.5; log scale. As p → ∞ the weight".into(),
            "tends to ∞ for ε < 0 (perfect grip) and to 0 for ε > 0 (free slip).".into(),
        ],
        panels: vec![Panel {
            x_label: "strain ε".into(),
            y_label: "g_p(ε)".into(),
            y_log: true,
            y_range: Some((1e-2, 2e3)),
            x_range: Some((-0.5, 0.5)),
            series,
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        }],
        columns: 1,
        size: (900, 640),
    };
    let files = crate::chart::write_figure(&figure, dir, "fig2_friction")?;
    sec.wrote(dir, files);
    sec.number("max |g_p(0) − 1|", at_zero);
    sec.number(
        "max relative difference of g_p from (1+ε)^(−p) computed directly",
        worst_formula,
    );
    sec.claims.push(claim(
        "g_p(0) = 1 for every p: all laws agree on an undeformed segment",
        at_zero <= 1e-15,
        format!("max |g_p(0) − 1| = {}", sci(at_zero)),
    ));
    sec.claims.push(claim(
        "the friction crate's g_p equals (1 + ε)^(−p) (log-domain evaluation vs a direct power)",
        worst_formula <= 1e-14,
        format!("max relative difference {}", sci(worst_formula)),
    ));
    sec.claims.push(claim(
        "for p > 0, g_p decreases with ε: contracted segments resist more than extended ones",
        monotone,
        format!(
            "strictly decreasing on all {} grid steps for p = 0.5 … 10",
            m
        ),
    ));
    sec.claims.push(claim(
        "p = ∞ is free slip / perfect grip: log weight (1−p) ln(1+ε) is +∞ for ε < 0, 0 at ε = 0, −∞ for ε > 0",
        w_minus == f64::INFINITY && w_zero == 0.0 && w_plus == f64::NEG_INFINITY,
        format!("ln weight at ε = −0.1, 0, 0.1: {w_minus}, {w_zero}, {w_plus}"),
    ));
    Ok(sec)
}
