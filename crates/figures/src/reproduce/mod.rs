//! `peristalsis reproduce`: every figure of the paper from the scenarios shipped in `configs/`
//! (embedded in the binary, so the command needs no files), each as CSV + SVG + PNG, two
//! animations, and `report.html` / `report.json`: each figure beside the paper's claim it
//! illustrates, the key numbers and a pass/fail check of each claim.
//!
//! The figures are computed by the same code paths as the subcommands (`wave::compute`,
//! `gait::compute`, the sweep engine, …), so a number in the report is what
//! `peristalsis run configs/…` prints. A failed claim is reported as failed and makes the
//! command exit non-zero after every file has been written.

mod large_deformation;

use crate::chart::{Figure, Mark, Panel, Series};
use anyhow::{Context, Result, anyhow, bail};
use peristalsis::args::{GaitArgs, WaveArgs};
use peristalsis::output::{Computed, fmt_num, write_atomic};
use peristalsis::scenario::{Source, parse};
use peristalsis_friction::PModel;
use plotters::prelude::SeriesLabelPosition;
use rayon::prelude::*;
use serde_json::{Map, Value, json};
use std::collections::BTreeMap;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

#[derive(Debug)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct ReproduceArgs {
    /// Output directory (created if missing; files of other names in it are left alone)
    #[cfg_attr(feature = "clap", arg(long, default_value = "out"))]
    pub out: PathBuf,
    /// Worker threads (default: all cores); the files are the same bytes for any count
    #[cfg_attr(feature = "clap", arg(long))]
    pub threads: Option<usize>,
    /// Only these figures (comma-separated ids: fig2, fig4, fig5, fig6, fig7, fig9, fig10,
    /// fig11, long, optimize, animations); the report then covers just them
    #[cfg_attr(feature = "clap", arg(long, value_delimiter = ','))]
    pub only: Vec<String>,
}

/// The scenarios the figures are made from: the files of `configs/`, embedded at build time.
macro_rules! embedded {
    ($path:literal) => {
        ($path, include_str!(concat!("../../../../", $path)))
    };
}

const FIG4: [(&str, &str); 5] = [
    embedded!("configs/fig4/smooth_p0.toml"),
    embedded!("configs/fig4/smooth_p0.5.toml"),
    embedded!("configs/fig4/smooth_p2.toml"),
    embedded!("configs/fig4/smooth_p10.toml"),
    embedded!("configs/fig4/smooth_pinf.toml"),
];
const FIG5: [(&str, &str); 5] = [
    embedded!("configs/fig5/square_p0.toml"),
    embedded!("configs/fig5/square_p0.5.toml"),
    embedded!("configs/fig5/square_p2.toml"),
    embedded!("configs/fig5/square_p10.toml"),
    embedded!("configs/fig5/square_pinf.toml"),
];
const FIG6: (&str, &str) = embedded!("configs/fig6_gait_n15.toml");
const FIG7: (&str, &str) = embedded!("configs/fig7_gait_n25.toml");
const FIG9_FINITE: (&str, &str) = embedded!("configs/fig9_finite.toml");
const FIG9_PERIODIC: (&str, &str) = embedded!("configs/fig9_periodic.toml");
const FIG10: (&str, &str) = embedded!("configs/fig10_wavenumber_map.toml");
const FIG11: (&str, &str) = embedded!("configs/fig11_fang.toml");
const LONG: (&str, &str) = embedded!("configs/long_crawler.toml");
const FANG_GAIT: (&str, &str) = embedded!("configs/fang_n25.toml");

fn source((path, text): (&str, &str)) -> Source {
    Source {
        path: PathBuf::from(path),
        text: text.to_string(),
    }
}

/// One checked statement of the paper.
pub struct Claim {
    pub text: String,
    pub passed: bool,
    /// The numbers the verdict rests on.
    pub detail: String,
}

pub(crate) fn claim(text: impl Into<String>, passed: bool, detail: impl Into<String>) -> Claim {
    Claim {
        text: text.into(),
        passed,
        detail: detail.into(),
    }
}

/// One figure of the report.
pub struct Section {
    pub id: &'static str,
    pub title: String,
    /// What the paper says the figure shows (paraphrased, with equation numbers).
    pub paper: &'static str,
    pub scenarios: Vec<String>,
    /// File names inside the output directory; the first `.svg` is shown.
    pub files: Vec<String>,
    pub numbers: Vec<(String, Value)>,
    pub claims: Vec<Claim>,
}

impl Section {
    pub(crate) fn new(id: &'static str, title: &str, paper: &'static str) -> Self {
        Self {
            id,
            title: title.to_string(),
            paper,
            scenarios: vec![],
            files: vec![],
            numbers: vec![],
            claims: vec![],
        }
    }
    pub(crate) fn number(&mut self, name: impl Into<String>, v: impl Into<Value>) {
        self.numbers.push((name.into(), v.into()));
    }
    pub(crate) fn wrote(&mut self, dir: &Path, paths: Vec<PathBuf>) {
        for p in paths {
            let name = p
                .strip_prefix(dir)
                .map(|q| q.display().to_string())
                .unwrap_or_else(|_| p.display().to_string());
            self.files.push(name);
        }
    }
}

/// A CSV with named columns (shortest round-trip numbers).
pub(crate) fn csv(header: &[String], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|x| fmt_num(*x)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

pub(crate) fn write_csv(dir: &Path, sec: &mut Section, name: &str, text: &str) -> Result<()> {
    write_atomic(dir, name, text)?;
    sec.files.push(name.to_string());
    Ok(())
}

fn num(summary: &Map<String, Value>, key: &str) -> Result<f64> {
    summary
        .get(key)
        .and_then(Value::as_f64)
        .ok_or_else(|| anyhow!("internal: summary has no number `{key}`"))
}

fn array(summary: &Map<String, Value>, key: &str) -> Result<Vec<f64>> {
    summary
        .get(key)
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .ok_or_else(|| anyhow!("internal: summary has no array `{key}`"))
}

fn p_label(p: f64) -> String {
    if p.is_infinite() {
        "p = ∞".into()
    } else {
        format!("p = {}", short_num(p))
    }
}

fn short_num(x: f64) -> String {
    crate::plot::short(&format!("{x}"))
}

/// `max_n |x_n − x_{N−1−n}|` (reflection about the centre).
fn reflection_error(x: &[f64]) -> f64 {
    let n = x.len();
    (0..n)
        .map(|i| (x[i] - x[n - 1 - i]).abs())
        .fold(0.0, f64::max)
}

fn sci(x: f64) -> String {
    format!("{x:.3e}")
}

// ---------------------------------------------------------------------------------------------
// Figure 2: g_p(ε)

fn fig2(dir: &Path) -> Result<Section> {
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

// ---------------------------------------------------------------------------------------------
// Figures 4 and 5: x1(t) under travelling waves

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

// ---------------------------------------------------------------------------------------------
// Figures 6, 7, 9: optimal gaits

fn gait_of(f: (&str, &str)) -> Result<(GaitArgs, Computed)> {
    let src = source(f);
    let a: GaitArgs = parse(&src)?;
    let c = peristalsis::gait::compute(&a, Some(&src), true)?;
    Ok((a, c))
}

/// Phases unwrapped along the body (ϑ_1 as given, then the phase steps added).
fn unwrapped(phases: &[f64], steps: &[f64]) -> Vec<f64> {
    let mut out = vec![phases[0]];
    for s in steps {
        out.push(out.last().copied().unwrap_or(0.0) + s);
    }
    out
}

fn fig6(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "fig6",
        "Figure 6: moduli and phases of the optimal gait, their IPD approximation and its errors",
        "Section 3.2: the optimal gait (25) is ε*_n(t) = ρ_n sin(2πt/T + ϑ_n) with e the top \
         eigenvector of (iV, G). By the centrosymmetry of G and skew-centrosymmetry of V the \
         moduli are symmetric, ρ_{N+1−n} = ρ_n, and so are the phase differences; numerically \
         ρ_n ≈ ρ̄ (32) and ϑ_n ≈ nϑ* + ϑ₀ (33): an identical-phase-difference (IPD) travelling \
         wave. p = 100 > 1: the wave runs against the motion (retrograde).",
    );
    sec.scenarios.push(FIG6.0.into());
    let (a, c) = gait_of(FIG6)?;
    let s = &c.summary;
    let moduli = array(s, "moduli")?;
    let phases = array(s, "phases")?;
    let steps = array(s, "phase_steps")?;
    let ipd = s
        .get("ipd")
        .and_then(Value::as_object)
        .ok_or_else(|| anyhow!("internal: no ipd"))?;
    let (rho, step, theta0) = (num(ipd, "rho")?, num(ipd, "step")?, num(ipd, "theta0")?);
    let errors = array(ipd, "relative_errors")?;
    let max_err = num(ipd, "max_relative_error")?;
    let n = moduli.len();
    let un = unwrapped(&phases, &steps);
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let j = (i + 1) as f64;
            vec![j, moduli[i], un[i], rho, j * step + theta0, errors[i]]
        })
        .collect();
    let header: Vec<String> = [
        "segment",
        "modulus",
        "phase_unwrapped",
        "ipd_modulus",
        "ipd_phase",
        "relative_error",
    ]
    .map(String::from)
    .to_vec();
    write_csv(dir, &mut sec, "fig6_gait_n15.csv", &csv(&header, &rows))?;
    let idx = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(i, y)| ((i + 1) as f64, *y))
            .collect()
    };
    let xr = Some((0.5, n as f64 + 0.5));
    let figure = Figure {
        title: sec.title.clone(),
        caption: vec![format!(
            "N = {n}, p = {}, w = {}, T = {}, L = {} (A = 0, B = G), cost c = {}; phases unwrapped along the body.",
            short_num(a.p.0),
            short_num(a.w),
            short_num(a.period),
            short_num(a.length),
            short_num(a.cost)
        )],
        panels: vec![
            Panel {
                title: "(A) moduli ρ_n".into(),
                x_label: "segment n".into(),
                y_label: "ρ_n".into(),
                x_range: xr,
                series: vec![
                    Series::new("optimal gait", idx(&moduli), Mark::LinePoints, 0),
                    Series::new(
                        "IPD mean of ρ_n",
                        vec![(0.5, rho), (n as f64 + 0.5, rho)],
                        Mark::Line,
                        1,
                    ),
                ],
                legend: Some(SeriesLabelPosition::LowerMiddle),
                ..Default::default()
            },
            Panel {
                title: "(B) phases ϑ_n and the IPD model nϑ* + ϑ₀".into(),
                x_label: "segment n".into(),
                y_label: "ϑ_n (rad)".into(),
                x_range: xr,
                series: vec![
                    Series::new("optimal gait", idx(&un), Mark::Points, 0),
                    Series::new(
                        "IPD fit",
                        (0..n)
                            .map(|i| ((i + 1) as f64, (i + 1) as f64 * step + theta0))
                            .collect(),
                        Mark::Line,
                        1,
                    ),
                ],
                legend: Some(SeriesLabelPosition::UpperLeft),
                ..Default::default()
            },
            Panel {
                title: "(C) relative error of the IPD model".into(),
                x_label: "segment n".into(),
                y_label: "|ε_n − ε_n^IPD| / ρ_n".into(),
                x_range: xr,
                y_range: Some((0.0, max_err * 1.15)),
                series: vec![Series::new("", idx(&errors), Mark::LinePoints, 3)],
                ..Default::default()
            },
        ],
        columns: 3,
        size: (1500, 560),
    };
    let files = crate::chart::write_figure(&figure, dir, "fig6_gait_n15")?;
    sec.wrote(dir, files);
    let top = moduli.iter().copied().fold(0.0, f64::max);
    let sym_mod = reflection_error(&moduli) / top;
    let sym_steps = reflection_error(&steps);
    sec.number("eigenvalue λ", num(s, "eigenvalue")?);
    sec.number("eigenvector residual", num(s, "residual")?);
    sec.number("relative gap to λ₂", num(s, "relative_gap")?);
    sec.number(
        "predicted displacement per period",
        num(s, "displacement_per_period")?,
    );
    sec.number("IPD ρ̄", rho);
    sec.number("IPD ϑ*", step);
    sec.number("IPD max relative error", max_err);
    sec.claims.push(claim(
        "moduli are symmetric about the centre: ρ_{N+1−n} = ρ_n",
        sym_mod <= 1e-10,
        format!("max |ρ_n − ρ_(N+1−n)| / max ρ = {}", sci(sym_mod)),
    ));
    sec.claims.push(claim(
        "phase differences are symmetric about the centre: ϑ_{n+1} − ϑ_n = ϑ_{N+1−n} − ϑ_{N−n}",
        sym_steps <= 1e-10,
        format!("max difference {} rad", sci(sym_steps)),
    ));
    sec.claims.push(claim(
        "the IPD travelling wave (32)–(33) approximates the optimum: max relative error below 5 %",
        max_err < 0.05,
        format!("max relative error {:.2} %", 100.0 * max_err),
    ));
    let dirn = peristalsis::fang::direction(&steps);
    sec.claims.push(claim(
        "p = 100 > 1: the optimal wave is retrograde (the body moves right, the wave left)",
        dirn == peristalsis::results::Direction::Retrograde && num(s, "displacement_per_period")? > 0.0,
        format!(
            "phase steps ≈ {:.4} rad > 0 (crests move toward segment 1), displacement per period {:.6}",
            step,
            num(s, "displacement_per_period")?
        ),
    ));
    Ok(sec)
}

fn fig7(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "fig7",
        "Figure 7: the optimal strain ε*_n(X, t) over one period",
        "Eq. (34): the optimal gait is a discrete travelling wave ε*(X, t) ≈ H(X − vt) with \
         H(y) = ρ̄ sin(ϑ* y + ϑ₀) and wave speed v = −(2π/T)/ϑ* (per segment length): \
         peristalsis, running backward (retrograde) for p > 1.",
    );
    sec.scenarios.push(FIG7.0.into());
    let (a, c) = gait_of(FIG7)?;
    let s = &c.summary;
    let field = &c
        .tables
        .iter()
        .find(|t| t.0 == "field.csv")
        .ok_or_else(|| anyhow!("internal: no field table"))?
        .1;
    let header: Vec<String> = field.header.iter().map(|h| h.to_string()).collect();
    write_csv(
        dir,
        &mut sec,
        "fig7_field_n25.csv",
        &csv(&header, &field.rows),
    )?;
    let n = a.segments;
    let m = a.field_samples;
    let values: Vec<Option<f64>> = field.rows.iter().map(|r| Some(r[4])).collect();
    let map = crate::plot::Heatmap {
        title: "Figure 7: optimal strain ε*_n(t) (colour) over segments and time".into(),
        caption: format!(
            "N = {n}, p = {}, w = {}, T = {}, L = {}, cost c = {}; one period, {} time samples",
            short_num(a.p.0),
            short_num(a.w),
            short_num(a.period),
            short_num(a.length),
            short_num(a.cost),
            m + 1
        ),
        x_label: "segment n".into(),
        y_label: "time t".into(),
        x_values: (1..=n).map(|i| i as f64).collect(),
        y_values: (0..=m).map(|j| a.period * j as f64 / m as f64).collect(),
        x_log: false,
        y_log: false,
        value_label: "strain ε".into(),
        values,
        nx: n,
        ny: m + 1,
        diverging: true,
    };
    let files = crate::plot::write_heatmap(&map, dir, "fig7_field_n25")?;
    sec.wrote(dir, files);
    let steps = array(s, "phase_steps")?;
    let mean = steps.iter().sum::<f64>() / steps.len() as f64;
    let spread = steps.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max) / mean.abs();
    let ipd = s
        .get("ipd")
        .and_then(Value::as_object)
        .ok_or_else(|| anyhow!("internal: no ipd"))?;
    let step = num(ipd, "step")?;
    let speed = -TAU / (a.period * step) * a.length;
    sec.number("mean phase step ϑ* (rad)", mean);
    sec.number("IPD phase step (rad)", step);
    sec.number("wave speed v = −(2π/T)/ϑ* · L", speed);
    sec.number("IPD max relative error", num(ipd, "max_relative_error")?);
    sec.number(
        "displacement per period",
        num(s, "displacement_per_period")?,
    );
    sec.claims.push(claim(
        "the optimum is a discrete travelling wave: the phase steps ϑ_{n+1} − ϑ_n agree to within 5 %",
        spread < 0.05,
        format!("max |Δϑ_n − mean| / mean = {:.2} %", 100.0 * spread),
    ));
    sec.claims.push(claim(
        "the wave runs backward (v < 0) while the body moves forward: retrograde peristalsis for p > 1",
        speed < 0.0 && num(s, "displacement_per_period")? > 0.0,
        format!(
            "v = {speed:.4} segment lengths per unit time, displacement per period {:.6}",
            num(s, "displacement_per_period")?
        ),
    ));
    let sym = reflection_error(&steps);
    sec.claims.push(claim(
        "phase differences symmetric about the centre (reflection symmetry, section 3.2)",
        sym <= 1e-10,
        format!("max difference {} rad", sci(sym)),
    ));
    Ok(sec)
}

fn fig9(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "fig9",
        "Figure 9: complex components e_n of the optimal vector, finite and periodic crawler",
        "Section 3.2 (periodic crawler): in u-coordinates the periodic problem is circulant, its \
         eigenvectors are Fourier modes, so e_n = e_1 exp(2πi k (n−1)/N): all moduli equal and \
         all phase steps 2πk/N — exact peristalsis. The finite crawler's e is only \
         approximately so (edge effect), with the reflection symmetry.",
    );
    sec.scenarios.push(FIG9_FINITE.0.into());
    sec.scenarios.push(FIG9_PERIODIC.0.into());
    let (af, cf) = gait_of(FIG9_FINITE)?;
    let (ap, cp) = gait_of(FIG9_PERIODIC)?;
    let comp = |c: &Computed| -> Result<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        Ok((
            array(&c.summary, "moduli")?,
            array(&c.summary, "phases")?,
            array(&c.summary, "phase_steps")?,
        ))
    };
    let (mf, pf, sf) = comp(&cf)?;
    let (mp, pp, sp) = comp(&cp)?;
    let n = mf.len();
    let mut rows = Vec::new();
    for i in 0..n {
        rows.push(vec![
            (i + 1) as f64,
            mf[i] * pf[i].cos(),
            mf[i] * pf[i].sin(),
            mp[i] * pp[i].cos(),
            mp[i] * pp[i].sin(),
        ]);
    }
    let header: Vec<String> = [
        "segment",
        "finite_re",
        "finite_im",
        "periodic_re",
        "periodic_im",
    ]
    .map(String::from)
    .to_vec();
    write_csv(dir, &mut sec, "fig9_components.csv", &csv(&header, &rows))?;
    let r = 1.25 * mf.iter().chain(&mp).copied().fold(0.0, f64::max);
    let panel = |title: &str, re: usize, im: usize, colour: usize| {
        let mut s = Series::new(
            "e_n",
            rows.iter().map(|q| (q[re], q[im])).collect(),
            Mark::Points,
            colour,
        );
        s.labels = (1..=n).map(|i| format!(" {i}")).collect();
        let mut circle = Series::new(
            "",
            (0..=120)
                .map(|j| {
                    let t = TAU * j as f64 / 120.0;
                    let rr = rows.iter().map(|q| q[re].hypot(q[im])).sum::<f64>() / n as f64;
                    (rr * t.cos(), rr * t.sin())
                })
                .collect(),
            Mark::Line,
            6,
        );
        circle.name = "mean |e_n|".into();
        Panel {
            title: title.into(),
            x_label: "Re e_n".into(),
            y_label: "Im e_n".into(),
            x_range: Some((-r, r)),
            y_range: Some((-r, r)),
            series: vec![circle, s],
            legend: Some(SeriesLabelPosition::UpperRight),
            ..Default::default()
        }
    };
    let figure = Figure {
        title: sec.title.clone(),
        caption: vec![format!(
            "N = {n}, p = {}, w = {}, T = {}, L = {}; components scaled to the cost c = {}; labels are n.",
            short_num(af.p.0),
            short_num(af.w),
            short_num(af.period),
            short_num(af.length),
            short_num(af.cost)
        )],
        panels: vec![
            panel("(A) finite crawler", 1, 2, 0),
            panel("(B) periodic crawler", 3, 4, 3),
        ],
        columns: 2,
        size: (1200, 660),
    };
    let files = crate::chart::write_figure(&figure, dir, "fig9_components")?;
    sec.wrote(dir, files);
    let spread = |m: &[f64]| {
        let lo = m.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = m.iter().copied().fold(0.0, f64::max);
        (hi - lo) / hi
    };
    let k = cp
        .summary
        .get("wavenumber")
        .and_then(Value::as_u64)
        .ok_or_else(|| anyhow!("internal: no wavenumber"))? as f64;
    let theta = TAU * k / n as f64;
    // the claims are checked on an independent dense solve, not on the Fourier mode that
    // `gait --periodic` builds: the dense eigenvector's moduli and phase steps, and the
    // reported gait against it
    let (lambda, e) = dense_periodic(&ap)?;
    let dm: Vec<f64> = e.iter().map(|z| z.norm()).collect();
    let ds: Vec<f64> = e
        .windows(2)
        .map(|w| peristalsis_optim::wrap_angle((w[1] * w[0].conj()).arg()))
        .collect();
    let angle_off = |x: f64, y: f64| {
        let d = (x - y).rem_euclid(TAU);
        d.min(TAU - d)
    };
    let step_err = ds
        .iter()
        .map(|&x| angle_off(x.abs(), theta))
        .fold(0.0, f64::max);
    let reported = num(&cp.summary, "eigenvalue")?;
    let lambda_err = (reported - lambda).abs() / lambda;
    // the reported gait is the dense one up to a common factor: relative moduli and steps
    let mean = |m: &[f64]| m.iter().sum::<f64>() / m.len() as f64;
    let (mr, md) = (mean(&mp), mean(&dm));
    let moduli_err = mp
        .iter()
        .zip(&dm)
        .map(|(a, b)| (a / mr - b / md).abs())
        .fold(0.0, f64::max);
    // ±: the dense solve may return the mirror-image sign convention of the phase steps
    let steps_err = ["+", "-"]
        .iter()
        .map(|sgn| {
            let s = if *sgn == "+" { 1.0 } else { -1.0 };
            sp.iter()
                .zip(&ds)
                .map(|(a, b)| angle_off(*a, s * b))
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min);
    sec.number("periodic wavenumber k", k);
    sec.number(
        "periodic moduli spread (max − min)/max, dense solve",
        spread(&dm),
    );
    sec.number("periodic max |Δϑ_n| − 2πk/N (rad), dense solve", step_err);
    sec.number(
        "periodic eigenvalue, relative difference to the dense solve",
        lambda_err,
    );
    sec.number("finite moduli spread (max − min)/max", spread(&mf));
    sec.number("finite phase-step spread (rad)", {
        let lo = sf.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = sf.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        hi - lo
    });
    // a dense eigenvector of an N = 8 pencil is accurate to ~ε·‖S‖/gap (gap ~ 0.1 relative):
    // 1e-12 leaves two orders of margin over the ~1e-15 observed
    sec.claims.push(claim(
        "periodic crawler: exact peristalsis, all |e_n| equal (dense eigenvector of the pencil on Σε = 0)",
        spread(&dm) <= 1e-12,
        format!("(max − min)/max = {}", sci(spread(&dm))),
    ));
    sec.claims.push(claim(
        "periodic crawler: every phase step equals 2πk/N (a Fourier mode; dense eigenvector)",
        step_err <= 1e-12,
        format!("k = {k}, max deviation {} rad", sci(step_err)),
    ));
    sec.claims.push(claim(
        "the periodic gait reported (Fourier modes) is the dense solution: same eigenvalue, moduli and phase steps",
        lambda_err <= 1e-12 && moduli_err <= 1e-12 && steps_err <= 1e-12,
        format!(
            "eigenvalue {}, moduli {}, phase steps {} rad",
            sci(lambda_err),
            sci(moduli_err),
            sci(steps_err)
        ),
    ));
    let (fm, fs) = (
        reflection_error(&mf) / mf.iter().copied().fold(0.0, f64::max),
        reflection_error(&sf),
    );
    sec.claims.push(claim(
        "finite crawler: moduli and phase steps symmetric about the centre",
        fm <= 1e-10 && fs <= 1e-10,
        format!("moduli {}, phase steps {} rad", sci(fm), sci(fs)),
    ));
    sec.claims.push(claim(
        "finite crawler: only approximately peristaltic (edge effect): the moduli differ",
        spread(&mf) > 1e-6,
        format!("(max − min)/max = {}", sci(spread(&mf))),
    ));
    Ok(sec)
}

/// The optimal gait of the periodic crawler by a dense eigensolve, independent of the Fourier
/// modes `gait --periodic` starts from: the finite crawler's `V` and `G` (closed forms),
/// restricted to `Σε = 0` by the orthonormal Helmert basis `Q` of `1⊥`
/// (`q_k = (1, …, 1, −k, 0, …)/√(k(k+1))`), the pencil `(i QᵀVQ, QᵀGQ)` solved by the dense
/// Cholesky-reduced eigensolver, `e = Q y`. On `Σε = 0` this pencil is congruent to the periodic
/// u-pencil `(iV_u*, G_u*)` (ε = J_per u), so it has the same eigenvalues.
fn dense_periodic(a: &GaitArgs) -> Result<(f64, Vec<faer::c64>)> {
    use faer::{Mat, c64};
    let friction = PModel::new(a.p.0)?;
    let n = a.segments;
    let v = peristalsis_optim::v_matrix(n, a.length, friction)?;
    let g = peristalsis_optim::g_matrix(n, a.length, a.w)?;
    let q = Mat::from_fn(n, n - 1, |i, k| {
        let m = (k + 1) as f64;
        let norm = (m * (m + 1.0)).sqrt();
        if i <= k {
            1.0 / norm
        } else if i == k + 1 {
            -m / norm
        } else {
            0.0
        }
    });
    let vr = q.transpose() * &v * &q;
    let gr = q.transpose() * &g * &q;
    let pair = peristalsis_optim::largest_eigenpair(&vr, &gr, "QᵀGQ")?;
    let e = (0..n)
        .map(|i| {
            (0..n - 1)
                .map(|k| pair.vector[k] * q[(i, k)])
                .fold(c64::new(0.0, 0.0), |s, z| s + z)
        })
        .collect();
    Ok((pair.lambda, e))
}

/// The number in column `k` of a sweep row (`what` names the sweep in the error).
fn cell(r: &BTreeMap<String, String>, k: &str, what: &str) -> Result<f64> {
    r.get(k)
        .and_then(|v| v.parse::<f64>().ok())
        .ok_or_else(|| anyhow!("internal: {what} row without a number `{k}`"))
}

// ---------------------------------------------------------------------------------------------
// Figure 10: wavenumber map

fn fig10(dir: &Path) -> Result<Section> {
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

// ---------------------------------------------------------------------------------------------
// Figure 11: Fang et al.

fn fig11(dir: &Path) -> Result<Section> {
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

// ---------------------------------------------------------------------------------------------
// Long crawlers (issue 7)

fn long_crawler(dir: &Path) -> Result<Section> {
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

// ---------------------------------------------------------------------------------------------
// Animations

fn animations(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "animations",
        "Animations: the Figure 7 optimal gait and a Fang et al. gait",
        "The optimal gait as a crawler: segments coloured by strain (blue contracted, red \
         extended), the body moving by the nonlinear dynamics (11). The linear theory fixes the \
         gait's shape, not its size, so the strains are scaled to a visible amplitude.",
    );
    for (f, stem) in [(FIG7, "anim_fig7_gait"), (FANG_GAIT, "anim_fang_gait")] {
        sec.scenarios.push(f.0.into());
        let src = source(f);
        let (crawler, history, title, caption) = crate::animate::from_scenario(&src, None)?;
        let frames = crate::animate::frames(&crawler, history.as_ref(), 2, 48)?;
        for ext in ["svg", "gif"] {
            let name = format!("{stem}.{ext}");
            crate::animate::write(&frames, &title, &caption, 2.0, &dir.join(&name))?;
            sec.files.push(name);
        }
        let x0 = &frames.nodes;
        let shift = x0.last().map(|v| v[0]).unwrap_or(0.0) - x0[0][0];
        sec.number(format!("{stem}: tail displacement over 2 periods"), shift);
        sec.claims.push(claim(
            format!("{stem}: the animated body moves forward (to the right)"),
            shift > 0.0,
            format!("x₀ moves by {shift:.6} in two periods"),
        ));
    }
    Ok(sec)
}

// ---------------------------------------------------------------------------------------------
// Report

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A number for people: nine decimals at most for moderate magnitudes, else scientific (the
/// full precision is in report.json).
fn show(v: &Value) -> String {
    match v {
        Value::Number(n) => match n.as_f64() {
            Some(x) if n.is_f64() => {
                if x == 0.0 {
                    "0".into()
                } else if (1e-3..1e6).contains(&x.abs()) {
                    let s = format!("{x:.9}");
                    s.trim_end_matches('0').trim_end_matches('.').to_string()
                } else {
                    format!("{x:.6e}")
                }
            }
            _ => n.to_string(),
        },
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn report_html(sections: &[Section]) -> String {
    let total: usize = sections.iter().map(|s| s.claims.len()).sum();
    let passed: usize = sections
        .iter()
        .flat_map(|s| &s.claims)
        .filter(|c| c.passed)
        .count();
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str("<title>peristalsis: the paper's figures, reproduced</title>\n<style>\n");
    h.push_str(
        "body{font-family:sans-serif;max-width:1320px;margin:2em auto;padding:0 1em;color:#222}\n\
         img{max-width:100%;border:1px solid #ddd}\n\
         table{border-collapse:collapse;margin:.6em 0}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left;vertical-align:top}\n\
         .pass{color:#0a0;font-weight:bold}.fail{color:#c00;font-weight:bold}\n\
         blockquote{border-left:4px solid #ccc;margin:.5em 0;padding:.2em 1em;color:#444}\n\
         code{background:#f3f3f3;padding:0 3px}\n",
    );
    h.push_str("</style>\n</head>\n<body>\n");
    h.push_str("<h1>Peristaltic waves as optimal gaits: the figures, reproduced</h1>\n");
    h.push_str(&format!(
        "<p>Agostinelli, Alouges &amp; DeSimone (2018), regenerated by <code>peristalsis reproduce</code> \
         (version {}) from the scenarios in <code>configs/</code>. <b>{passed} of {total} claims \
         passed</b>{}.</p>\n",
        env!("CARGO_PKG_VERSION"),
        if passed == total {
            String::new()
        } else {
            format!(", <span class=\"fail\">{} failed</span>", total - passed)
        }
    ));
    h.push_str("<ul>\n");
    for s in sections {
        let ok = s.claims.iter().all(|c| c.passed);
        h.push_str(&format!(
            "<li><a href=\"#{}\">{}</a> <span class=\"{}\">{}</span></li>\n",
            s.id,
            html_escape(&s.title),
            if ok { "pass" } else { "fail" },
            if ok { "✓" } else { "✗" }
        ));
    }
    h.push_str("</ul>\n");
    for s in sections {
        h.push_str(&format!(
            "<h2 id=\"{}\">{}</h2>\n",
            s.id,
            html_escape(&s.title)
        ));
        for f in s.files.iter().filter(|f| f.ends_with(".svg")) {
            h.push_str(&format!(
                "<p><img src=\"{}\" alt=\"{}\"></p>\n",
                html_escape(f),
                html_escape(&s.title)
            ));
        }
        h.push_str(&format!(
            "<blockquote><b>The paper:</b> {}</blockquote>\n",
            html_escape(s.paper)
        ));
        h.push_str("<table><tr><th>claim</th><th>check</th><th>numbers</th></tr>\n");
        for c in &s.claims {
            h.push_str(&format!(
                "<tr><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>\n",
                html_escape(&c.text),
                if c.passed { "pass" } else { "fail" },
                if c.passed { "passed" } else { "FAILED" },
                html_escape(&c.detail)
            ));
        }
        h.push_str("</table>\n<table><tr><th>key number</th><th>value</th></tr>\n");
        for (k, v) in &s.numbers {
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td></tr>\n",
                html_escape(k),
                html_escape(&show(v))
            ));
        }
        h.push_str("</table>\n<p>Files: ");
        let links: Vec<String> = s
            .files
            .iter()
            .map(|f| format!("<a href=\"{0}\">{0}</a>", html_escape(f)))
            .collect();
        h.push_str(&links.join(", "));
        h.push_str("<br>Scenarios: ");
        let sc: Vec<String> = s
            .scenarios
            .iter()
            .map(|f| format!("<code>{}</code>", html_escape(f)))
            .collect();
        if sc.is_empty() {
            h.push_str("none (computed from the library directly)");
        } else {
            h.push_str(&sc.join(", "));
        }
        h.push_str("</p>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}

fn report_json(sections: &[Section]) -> Value {
    let figs: Vec<Value> = sections
        .iter()
        .map(|s| {
            let numbers: Map<String, Value> = s.numbers.iter().cloned().collect();
            json!({
                "id": s.id,
                "title": s.title,
                "scenarios": s.scenarios,
                "files": s.files,
                "numbers": numbers,
                "claims": s.claims.iter().map(|c| json!({
                    "claim": c.text, "passed": c.passed, "detail": c.detail,
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    let total: usize = sections.iter().map(|s| s.claims.len()).sum();
    let passed: usize = sections
        .iter()
        .flat_map(|s| &s.claims)
        .filter(|c| c.passed)
        .count();
    json!({"claims": total, "passed": passed, "figures": figs})
}

type Step = fn(&Path) -> Result<Section>;

fn fig4(dir: &Path) -> Result<Section> {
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

fn fig5(dir: &Path) -> Result<Section> {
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

/// `(id, progress text, step)`, in report order.
const STEPS: [(&str, &str, Step); 11] = [
    ("fig2", "Figure 2 (friction law)", fig2),
    ("fig4", "Figure 4 (smooth wave)", fig4),
    ("fig5", "Figure 5 (square wave)", fig5),
    ("fig6", "Figure 6 (optimal gait, N = 15)", fig6),
    ("fig7", "Figure 7 (strain field, N = 25)", fig7),
    ("fig9", "Figure 9 (finite vs periodic)", fig9),
    ("fig10", "Figure 10 (wavenumber map)", fig10),
    ("fig11", "Figure 11 (Fang et al.)", fig11),
    ("long", "long crawlers (N up to 2^20)", long_crawler),
    (
        "optimize",
        "large deformations and loads",
        large_deformation::section,
    ),
    ("animations", "animations", animations),
];

/// Progress of `reproduce`, one report per figure.
pub trait Progress {
    /// `total` figures are about to be made.
    fn start(&self, _total: usize) {}
    /// The figure `name` is being made.
    fn step(&self, _name: &str) {}
    /// The figure `name` is done: `passed` of `claims` claims passed in `seconds`.
    fn done(&self, _name: &str, _passed: usize, _claims: usize, _seconds: f64) {}
    /// Every figure is done.
    fn finish(&self) {}
}

/// No progress reports.
pub struct Silent;
impl Progress for Silent {}

/// What `reproduce` made: the sections (figures and their claims) and where the report is.
pub struct Report {
    pub sections: Vec<Section>,
    /// `report.html` in the output directory (`report.json` beside it).
    pub html: PathBuf,
    pub seconds: f64,
}

impl Report {
    /// The claims that failed, as `section: claim`.
    pub fn failed(&self) -> Vec<String> {
        self.sections
            .iter()
            .flat_map(|s| {
                s.claims
                    .iter()
                    .filter(|c| !c.passed)
                    .map(move |c| format!("{}: {}", s.id, c.text))
            })
            .collect()
    }
}

/// Regenerates the figures `a.only` (all when empty) into `a.out`, checks each claim, and
/// writes `report.html` and `report.json`. A failed claim is in the report, not an error.
pub fn run(a: &ReproduceArgs, progress: &dyn Progress) -> Result<Report> {
    let threads = match a.threads {
        Some(0) => bail!("option --threads: 0 is not allowed: at least 1 thread"),
        Some(t) => t,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let ids: Vec<&str> = STEPS.iter().map(|s| s.0).collect();
    for o in &a.only {
        if !ids.contains(&o.as_str()) {
            bail!(
                "option --only: unknown figure `{o}`; allowed: {}",
                ids.join(", ")
            );
        }
    }
    let steps: Vec<&(&str, &str, Step)> = STEPS
        .iter()
        .filter(|s| a.only.is_empty() || a.only.iter().any(|o| o == s.0))
        .collect();
    let dir = a.out.clone();
    std::fs::create_dir_all(&dir).with_context(|| {
        format!(
            "option --out: cannot create output directory {}",
            dir.display()
        )
    })?;
    // probe writability before minutes of work
    write_atomic(&dir, ".peristalsis-write-test", "")
        .with_context(|| format!("option --out: {} is not writable", dir.display()))?;
    let _ = std::fs::remove_file(dir.join(".peristalsis-write-test"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow!("cannot start {threads} threads: {e}"))?;
    progress.start(steps.len());
    let start = std::time::Instant::now();
    let mut sections = Vec::new();
    for &&(_, name, step) in &steps {
        progress.step(name);
        let t0 = std::time::Instant::now();
        let sec = pool
            .install(|| step(&dir))
            .with_context(|| format!("reproducing {name}"))?;
        progress.done(
            name,
            sec.claims.iter().filter(|c| c.passed).count(),
            sec.claims.len(),
            t0.elapsed().as_secs_f64(),
        );
        sections.push(sec);
    }
    progress.finish();
    write_atomic(&dir, "report.html", &report_html(&sections))?;
    let json = report_json(&sections);
    peristalsis::output::check_finite(&json, "report")?;
    write_atomic(
        &dir,
        "report.json",
        &(serde_json::to_string_pretty(&json)? + "\n"),
    )?;
    Ok(Report {
        sections,
        html: dir.join("report.html"),
        seconds: start.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::{reflection_error, show};
    use serde_json::json;

    #[test]
    fn numbers_for_people() {
        assert_eq!(show(&json!(0.0)), "0");
        assert_eq!(show(&json!(0.27)), "0.27");
        assert_eq!(show(&json!(-0.8587169064777731)), "-0.858716906");
        assert_eq!(show(&json!(1.5e-15)), "1.500000e-15");
        assert_eq!(show(&json!(49600)), "49600");
        assert_eq!(show(&json!("retrograde")), "retrograde");
    }

    #[test]
    fn reflection() {
        assert_eq!(reflection_error(&[1.0, 2.0, 1.0]), 0.0);
        assert_eq!(reflection_error(&[1.0, 2.0, 1.5]), 0.5);
    }
}
