//! Figures 6, 7 and 9: optimal gaits of the small-deformation theory (eqs. 20–25, the top
//! eigenvector of `(iV, G)`) through `peristalsis::gait::compute`. Figure 6 (N = 15): moduli
//! and phases, their IPD fit (eqs. 32–33) and its errors, the reflection symmetry of moduli
//! and phase differences, retrograde for p > 1; Figure 7 (N = 25): the strain field as a
//! discrete travelling wave (eq. 34); Figure 9: the components `e_n` of the finite and the
//! periodic crawler (section 3.2, eqs. 35–41), the periodic gait checked against a dense solve
//! of the finite pencil restricted to `Σε = 0` ([`dense_periodic`]).

use super::{
    FIG6, FIG7, FIG9_FINITE, FIG9_PERIODIC, Section, array, claim, csv, num, sci, short_num,
    source, write_csv,
};
use crate::chart::{Figure, Mark, Panel, Series};
use anyhow::Result;
use anyhow::anyhow;
use peristalsis::args::GaitArgs;
use peristalsis::output::Computed;
use peristalsis::scenario::parse;
use peristalsis_friction::PModel;
use plotters::prelude::SeriesLabelPosition;
use serde_json::Value;
use std::f64::consts::TAU;
use std::path::Path;

/// `max_n |x_n − x_{N−1−n}|` (reflection about the centre).
fn reflection_error(x: &[f64]) -> f64 {
    let n = x.len();
    (0..n)
        .map(|i| (x[i] - x[n - 1 - i]).abs())
        .fold(0.0, f64::max)
}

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

pub(super) fn fig6(dir: &Path) -> Result<Section> {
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
            short_num(a.p().0),
            short_num(a.w),
            short_num(a.period),
            short_num(a.length()),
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

pub(super) fn fig7(dir: &Path) -> Result<Section> {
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
            short_num(a.p().0),
            short_num(a.w),
            short_num(a.period),
            short_num(a.length()),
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
    let speed = -TAU / (a.period * step) * a.length();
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

pub(super) fn fig9(dir: &Path) -> Result<Section> {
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
            short_num(af.p().0),
            short_num(af.w),
            short_num(af.period),
            short_num(af.length()),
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
    let friction = PModel::new(a.p().0)?;
    let n = a.segments;
    let v = peristalsis_optim::v_matrix(n, a.length(), friction)?;
    let g = peristalsis_optim::g_matrix(n, a.length(), a.w)?;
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

#[cfg(test)]
mod tests {
    use super::reflection_error;

    #[test]
    fn reflection() {
        assert_eq!(reflection_error(&[1.0, 2.0, 1.0]), 0.0);
        assert_eq!(reflection_error(&[1.0, 2.0, 1.5]), 0.5);
    }
}
