//! `reproduce`'s section on large deformations: the optimal displacement against the cost
//! (problem 29, the nonlinear optimum against the eigen gait rescaled to the same exact cost of
//! eq. 28) and the load–velocity lines of both gaits.

use anyhow::{Result, anyhow};
use peristalsis::args::OptimizeArgs;
use peristalsis::optimize::compute;
use peristalsis::scenario::Source;
use serde_json::{Map, Value};

const VS_COST: (&str, &str) = (
    "configs/optimize_vs_cost.toml",
    include_str!("../../../../configs/optimize_vs_cost.toml"),
);
const N10: (&str, &str) = (
    "configs/optimize_n10.toml",
    include_str!("../../../../configs/optimize_n10.toml"),
);

fn source((path, text): (&str, &str)) -> Source {
    Source {
        path: path.into(),
        text: text.to_string(),
    }
}

/// Least-squares slope of `ln y` against `ln x`.
fn log_slope(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// "Optimal displacement vs cost, nonlinear optimum vs eigen gait" and the load–velocity
/// curves: `configs/optimize_vs_cost.toml` through the sweep engine, `configs/optimize_n10.toml`
/// unloaded and optimised under a load, each gait's load line from its two integrals.
pub fn section(dir: &std::path::Path) -> Result<crate::reproduce::Section> {
    use crate::chart::{Figure, Mark, Panel, Series, write_figure};
    use crate::reproduce::{Section, claim, csv, write_csv};
    use plotters::prelude::SeriesLabelPosition;
    let mut sec = Section::new(
        "optimize",
        "Beyond the paper: optimal gaits at large deformations, and crawling under load",
        "Problem (29) — maximise the exact Δx0 of eq. (12) at the exact cost D[ε] = c of eq. (28) — \
         which the paper leaves open beyond small deformations, solved over gaits of K harmonics per \
         segment; as c → 0 its optimum is the eigen gait of section 3.2. Under a constant force the \
         displacement per period of any gait is affine in the force (eq. 12), so each gait has a load \
         line and a stall force.",
    );
    sec.scenarios = vec![VS_COST.0.into(), N10.0.into()];
    let run = peristalsis::sweep::evaluate(source(VS_COST))?;
    write_csv(dir, &mut sec, "optimize_vs_cost.csv", &run.csv)?;
    let get = |r: &std::collections::BTreeMap<String, String>, k: &str| -> Result<f64> {
        r.get(k)
            .and_then(|v| v.parse::<f64>().ok())
            .ok_or_else(|| anyhow!("internal: optimize_vs_cost row without {k}"))
    };
    let mut ks: Vec<usize> = Vec::new();
    for r in &run.rows {
        let k = get(r, "harmonics")? as usize;
        if !ks.contains(&k) {
            ks.push(k);
        }
    }
    let (mut disp, mut gains) = (Vec::new(), Vec::new());
    let (mut eigen, mut linear) = (Vec::new(), Vec::new());
    let (mut beats, mut monotone, mut converged) = (true, true, true);
    let (mut worst_grad, mut worst_res, mut worst_quad) = (0.0f64, 0.0f64, 0.0f64);
    let mut fewest_agreeing = usize::MAX;
    let mut rates = Vec::new();
    let mut rates_ok = true;
    let mut prev: Option<Vec<f64>> = None;
    for (j, &k) in ks.iter().enumerate() {
        let rows: Vec<_> = run
            .rows
            .iter()
            .filter(|r| get(r, "harmonics").ok() == Some(k as f64))
            .collect();
        let mut pts = Vec::new();
        let mut g1 = Vec::new();
        let mut ds = Vec::new();
        for r in &rows {
            let (c, d, e, g) = (
                get(r, "cost")?,
                get(r, "displacement")?,
                get(r, "eigen_gait_displacement")?,
                get(r, "gain")?,
            );
            pts.push((c, d));
            ds.push(d);
            g1.push((c, g - 1.0));
            if j == 0 {
                eigen.push((c, e));
                linear.push((c, get(r, "linear_prediction")?));
            }
            beats &= g > 1.0;
            worst_grad = worst_grad.max(get(r, "gradient_norm")?);
            worst_res = worst_res.max(get(r, "constraint_residual")?);
            worst_quad = worst_quad.max(get(r, "quadrature_check")?);
            let agreeing = get(r, "starts_agreeing")? as usize;
            fewest_agreeing = fewest_agreeing.min(agreeing);
        }
        if let Some(p) = &prev {
            monotone &= ds.iter().zip(p).all(|(a, b)| *a >= b * (1.0 - 1e-12));
        }
        prev = Some(ds);
        // the rate at the three smallest costs: gain − 1 = O(c) for K ≥ 2, O(c²) for K = 1
        let slope = log_slope(&g1[..3.min(g1.len())]);
        let expected = if k == 1 { 2.0 } else { 1.0 };
        rates_ok &= (slope - expected).abs() <= 0.1;
        rates.push(format!("K = {k}: {slope:.3} (expected {expected})"));
        sec.number(format!("rate of gain − 1 as c → 0, K = {k}"), slope);
        if let Some(last) = rows.last() {
            sec.number(
                format!("gain at c = {}, K = {k}", get(last, "cost")?),
                get(last, "gain")?,
            );
        }
        disp.push(Series::new(
            format!("optimum, K = {k}"),
            pts,
            Mark::LinePoints,
            j,
        ));
        gains.push(Series::new(format!("K = {k}"), g1, Mark::LinePoints, j));
    }
    converged = converged
        && worst_grad <= 1e-9
        && worst_res <= 1e-12
        && worst_quad <= 1e-11
        && fewest_agreeing >= 2;
    let nk = ks.len();
    disp.push(Series::new(
        "eigen gait at the same cost",
        eigen,
        Mark::LinePoints,
        nk,
    ));
    disp.push(Series::new(
        "small-deformation prediction λcT/2π",
        linear,
        Mark::Line,
        6,
    ));

    // load–velocity curves: the unloaded optimum, the eigen gait, the optimum under a load
    let src = source(N10);
    let a: OptimizeArgs = peristalsis::scenario::parse(&src)?;
    let free = compute(&a, Some(&src), false)?.summary;
    let n = |s: &Map<String, Value>, k: &str| -> Result<f64> {
        s.get(k)
            .and_then(Value::as_f64)
            .ok_or_else(|| anyhow!("internal: optimize summary without {k}"))
    };
    let (d0, c0, f0) = (
        n(&free, "free_displacement")?,
        n(&free, "compliance")?,
        n(&free, "stall_force")?,
    );
    let (de, fe) = (
        n(&free, "eigen_gait_displacement")?,
        n(&free, "eigen_gait_stall_force")?,
    );
    let ce = -de / fe;
    let load = (0.5 * fe).min(1.5 * f0);
    let mut la = a.clone();
    la.force = load;
    let loaded = compute(&la, Some(&src), false)?.summary;
    let (dl, cl, fl) = (
        n(&loaded, "free_displacement")?,
        n(&loaded, "compliance")?,
        n(&loaded, "stall_force")?,
    );
    let lo = 1.1 * f0.min(fe).min(fl);
    let m = 41;
    let forces: Vec<f64> = (0..m)
        .map(|j| lo * (1.0 - j as f64 / (m - 1) as f64))
        .collect();
    let line =
        |d: f64, c: f64| -> Vec<(f64, f64)> { forces.iter().map(|&f| (f, d + c * f)).collect() };
    let rows: Vec<Vec<f64>> = forces
        .iter()
        .map(|&f| vec![f, d0 + c0 * f, de + ce * f, dl + cl * f])
        .collect();
    let header: Vec<String> = ["force", "optimum", "eigen_gait", "optimum_under_load"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    write_csv(
        dir,
        &mut sec,
        "optimize_load_curves.csv",
        &csv(&header, &rows),
    )?;
    let at = |d: f64, c: f64| d + c * load;
    let loaded_best = n(&loaded, "displacement")?;
    let wins = loaded_best >= at(d0, c0) && loaded_best >= at(de, ce);
    let linear_ok =
        n(&free, "check_difference")? <= 1e-10 && n(&loaded, "check_difference")? <= 1e-10;
    let figure = Figure {
        title: sec.title.clone(),
        caption: vec![
            "(A), (B): sweep configs/optimize_vs_cost.toml, N = 10, p = 100, w = 1, T = 1, margin 0.1;".into(),
            format!(
                "(C): configs/optimize_n10.toml (c = 1, K = 3), and the same optimised under F = {};",
                crate::plot::short(&format!("{load:.3}"))
            ),
            "each line Δx0(F) = ∫v·ε̇ dt + F∫q dt (eq. 12), computed from its two integrals.".into(),
        ],
        panels: vec![
            Panel {
                title: "(A) displacement per period at cost c".into(),
                x_label: "cost c (eq. 28)".into(),
                y_label: "Δx0 per period".into(),
                x_log: true,
                y_log: true,
                series: disp,
                legend: Some(SeriesLabelPosition::UpperLeft),
                ..Default::default()
            },
            Panel {
                title: "(B) gain − 1 over the eigen gait".into(),
                x_label: "cost c".into(),
                y_label: "gain − 1".into(),
                x_log: true,
                y_log: true,
                series: gains,
                legend: Some(SeriesLabelPosition::UpperLeft),
                ..Default::default()
            },
            Panel {
                title: "(C) load–velocity lines and stall forces".into(),
                x_label: "external force F".into(),
                y_label: "Δx0 per period".into(),
                series: vec![
                    Series::new("optimum (F = 0)", line(d0, c0), Mark::Line, 0),
                    Series::new("eigen gait", line(de, ce), Mark::Line, 1),
                    Series::new("optimum under the load", line(dl, cl), Mark::Line, 2),
                    Series::new(
                        "the load",
                        vec![(load, at(dl, cl))],
                        Mark::Points,
                        3,
                    ),
                ],
                legend: Some(SeriesLabelPosition::UpperLeft),
                ..Default::default()
            },
        ],
        columns: 3,
        size: (1800, 640),
    };
    let files = write_figure(&figure, dir, "optimize_vs_cost")?;
    sec.wrote(dir, files);
    sec.number("stall force, optimum (c = 1)", f0);
    sec.number("stall force, eigen gait (c = 1)", fe);
    sec.number("stall force, optimum under the load", fl);
    sec.number("max relative projected gradient", worst_grad);
    sec.claims.push(claim(
        "the nonlinear optimum beats the eigen gait rescaled to the same nonlinear cost at every cost, and more harmonics never do worse",
        beats && monotone,
        format!("gain > 1 at every point: {beats}; Δx0 non-decreasing in K: {monotone}"),
    ));
    sec.claims.push(claim(
        "as c → 0 the optimum tends to the eigen gait: gain − 1 = O(c) with K ≥ 2 harmonics, O(c²) with K = 1",
        rates_ok,
        format!("fitted slopes of ln(gain − 1) against ln c at the smallest costs: {}", rates.join("; ")),
    ));
    sec.claims.push(claim(
        "the optimizer converged at every point: projected gradient ≤ 1e-9, |D − c|/c ≤ 1e-12, quadrature doubling ≤ 1e-11, at least 2 of 3 starts agree",
        converged,
        format!(
            "gradient ≤ {}, residual ≤ {}, doubling ≤ {}, fewest starts agreeing {fewest_agreeing} of 3",
            crate::plot::short(&format!("{worst_grad:.2e}")),
            crate::plot::short(&format!("{worst_res:.2e}")),
            crate::plot::short(&format!("{worst_quad:.2e}"))
        ),
    ));
    sec.claims.push(claim(
        "Δx0 is affine in a constant force (eq. 12), and the gait optimised under a load beats both unloaded gaits at that load",
        wins && linear_ok,
        format!(
            "at F = {load:.4}: optimised under load {loaded_best:.6}, unloaded optimum {:.6}, eigen gait {:.6}",
            at(d0, c0),
            at(de, ce)
        ),
    ));
    Ok(sec)
}

#[cfg(test)]
mod tests {
    /// The reproduce section writes its files and every claim passes.
    #[test]
    fn reproduce_section_claims_pass() {
        let dir = tempfile::tempdir().unwrap();
        let sec = super::section(dir.path()).unwrap();

        for c in &sec.claims {
            assert!(c.passed, "{}: {}", c.text, c.detail);
        }
        for f in &sec.files {
            assert!(dir.path().join(f).exists(), "{f}");
        }
        assert!(sec.files.iter().any(|f| f.ends_with(".svg")));
    }
}
