//! Beyond the paper (issue 20): optimal gaits of heterogeneous bodies, from the library physics
//! (`peristalsis_dynamics::Body`, `peristalsis_optim::BodyGaitProblem`: the small-deformation
//! problem of section 2.2, eqs. 20–25, restricted to the actuated segments).
//!
//! A 20-segment robot whose head (segment 1) is passive and three times heavier, against the
//! homogeneous 20-segment robot, both at Figure 6's p, w, T, L and cost c (`configs/
//! fig6_gait_n15.toml`; cost case A = 0, B = G = D(0) + wI). "Heavier" is a friction statement:
//! under the p-law (eq. 4) the friction force of a segment scales with its coefficient μ_n
//! (normal load), so a head three times heavier is μ_1 = 3μ. Then the head's friction grows
//! from 1× to 100× (13 log-spaced factors), with the head passive and with it actuated.
//!
//! IPD error (eqs. 32–33) on a body: the fit runs over the actuated segments only (a passive
//! segment has no phase), and the error reported is `max_n |a_n − ρ̄ e^{i(nϑ* + ϑ₀)}| / max_m ρ_m`
//! over the actuated segments: relative to the largest modulus, not to each `ρ_n` (Figure 6's
//! metric, which divides by moduli that become small next to a heavy or passive segment). The
//! per-`ρ_n` maximum is reported as a number too.
//!
//! The wave speed along the actuated part is `−2π/ϑ*` segments per period, `ϑ*` the IPD phase
//! step between consecutive actuated segments (the sign: a positive step is a crest moving
//! toward segment 1, backward for a body moving right).
//!
//! Cross-checks independent of the eigensolver: the displacement per period of the optimal
//! heterogeneous gait by time integration of eq. (11) (`Crawler::with_body`, `simulate`) and by
//! quadrature of eq. (12) (`period_displacement`), at amplitudes scaled toward 0, where the
//! nonlinear displacement divided by the amplitude squared tends to the small-deformation
//! prediction `2πλc/T`; a Richardson step removes the O(amplitude²) term.

use super::{FIG6, Section, claim, csv, sci, short_num, source, write_csv};
use crate::chart::{Figure, Mark, Panel, Series};
use anyhow::{Result, anyhow};
use faer::c64;
use peristalsis::args::GaitArgs;
use peristalsis::scenario::parse;
use peristalsis_dynamics::{Body, Crawler, SimulationOptions, period_displacement, simulate};
use peristalsis_kinematics::Harmonics;
use peristalsis_optim::{
    BodyGait, BodyGaitProblem, CostMatrix, GaitProblem, body_g_matrix, body_v_matrix,
    largest_eigenpair, wrap_angle,
};
use plotters::prelude::SeriesLabelPosition;
use std::f64::consts::TAU;
use std::path::Path;

/// Segments of the robot.
const N: usize = 20;
/// The heavy head's friction factor of part (a).
const HEAVY: f64 = 3.0;
/// Head friction factors of part (b): 10^(2k/12), k = 0..12.
const FACTORS: usize = 13;

/// The parameters shared with Figure 6.
struct Params {
    p: f64,
    w: f64,
    period: f64,
    length: f64,
    cost: f64,
}

impl Params {
    fn body(&self, head_mu: f64, head_passive: bool) -> Result<Body> {
        let mut mus = vec![1.0; N];
        mus[0] = head_mu;
        let passive: &[usize] = if head_passive { &[1] } else { &[] };
        Ok(Body::new(N, self.length, mus, self.p, passive)?)
    }

    fn solve(&self, body: Body) -> Result<BodyGait> {
        Ok(BodyGaitProblem {
            body,
            w: self.w,
            period: self.period,
            cost: self.cost,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        }
        .solve()?)
    }
}

/// What the section reports of one gait.
struct Summary {
    displacement: f64,
    /// IPD phase step ϑ* between consecutive actuated segments.
    step: f64,
    /// `max |a_n − IPD_n| / max ρ` over the actuated segments (module docs).
    ipd_scaled: f64,
    /// `max |a_n − IPD_n| / ρ_n` (Figure 6's metric) over the actuated segments.
    ipd_relative: f64,
    /// Mean of the phase steps over the middle of the actuated part (segments 6..15).
    bulk_step: f64,
    /// `max |ϑ_n − (nϑ* + ϑ₀)|` (wrapped) over the actuated segments: the phases' own IPD error.
    phase_residual: f64,
    /// Smallest over largest modulus of the actuated segments.
    moduli_ratio: f64,
}

fn summary(g: &BodyGait) -> Summary {
    let ipd = &g.gait.ipd;
    let top = g.gait.moduli.iter().copied().fold(0.0, f64::max);
    let ipd_scaled = ipd
        .relative_errors
        .iter()
        .zip(&g.gait.moduli)
        .map(|(e, r)| e * r / top)
        .fold(0.0, f64::max);
    // steps between actuated neighbours whose left segment is in 6..=14 (paper numbering)
    let bulk: Vec<f64> = g
        .actuated
        .windows(2)
        .zip(&g.gait.phase_steps)
        .filter(|(w, _)| w[0] + 1 >= 6 && w[1] < 15)
        .map(|(_, s)| *s)
        .collect();
    let mut phase = 0.0;
    let mut phase_residual: f64 = 0.0;
    for j in 0..g.gait.moduli.len() {
        if j > 0 {
            phase += g.gait.phase_steps[j - 1];
        }
        let fit = (j + 1) as f64 * ipd.step + ipd.theta0;
        phase_residual = phase_residual.max(wrap_angle(phase - fit).abs());
    }
    let low = g.gait.moduli.iter().copied().fold(f64::INFINITY, f64::min);
    Summary {
        displacement: g.gait.predicted_displacement,
        step: ipd.step,
        ipd_scaled,
        ipd_relative: ipd.max_relative_error,
        bulk_step: bulk.iter().sum::<f64>() / bulk.len().max(1) as f64,
        phase_residual,
        moduli_ratio: low / top,
    }
}

/// Phases unwrapped along the actuated segments (all N entries; passive ones `None`).
fn unwrapped(g: &BodyGait) -> Vec<Option<f64>> {
    let mut out = vec![None; N];
    let mut acc = 0.0;
    for (j, &i) in g.actuated.iter().enumerate() {
        if j > 0 {
            acc += g.gait.phase_steps[j - 1];
        }
        out[i] = Some(acc);
    }
    out
}

/// Δx₀ per period of `ε_n = s·ρ_n sin(2πt/T + ϑ_n)` on the body: (ODE, quadrature).
fn nonlinear(pr: &Params, body: &Body, g: &BodyGait, s: f64) -> Result<(f64, f64)> {
    let crawler = Crawler::with_body(body.clone());
    let amp: Vec<f64> = g.moduli.iter().map(|r| s * r).collect();
    let h = Harmonics::new(amp, g.phases.clone(), pr.period)?;
    let opts = SimulationOptions {
        rtol: RTOL,
        ..Default::default()
    };
    let ode = simulate(&crawler, &h, 0.0, 1, &opts)?.displacement_per_period;
    let quad = period_displacement(&crawler, &h, 0.0, 1e-13)?;
    Ok((ode, quad))
}

/// Relative tolerance of the time integration in the cross-check.
const RTOL: f64 = 1e-12;

pub(super) fn section(dir: &Path) -> Result<Section> {
    let mut sec = Section::new(
        "hetero",
        "Beyond the paper: heterogeneous bodies (a passive, heavy head)",
        "Issue 20, beyond the paper: real robots are not homogeneous. The optimal gait of \
         section 2.2 (eqs. 20–25) on a body with per-segment friction coefficients μ_n and \
         passive segments (ε_n ≡ 0) is the top eigenvector of the pencil (iV_A, G_A) restricted \
         to the actuated segments. A head three times heavier is modelled as μ_1 = 3μ: under \
         the p-law (eq. 4) the friction force scales with μ (normal load). Parameters as in \
         Figure 6 (p, w, T, L, c; A = 0, B = G), N = 20. IPD error: fit (32)–(33) over the \
         actuated segments, max |a_n − IPD_n| relative to the largest modulus. Wave speed: \
         −2π/ϑ* segments per period.",
    );
    sec.scenarios.push(FIG6.0.into());
    let a: GaitArgs = parse(&source(FIG6))?;
    // Figure 6's scenario is homogeneous: its scalar `p` and `length`
    let (Some(p), Some(length)) = (a.p, a.length) else {
        anyhow::bail!(
            "{}: Figure 6's scenario needs the scalar p and length",
            FIG6.0
        );
    };
    let pr = Params {
        p: p.0,
        w: a.w,
        period: a.period,
        length,
        cost: a.cost,
    };
    // (a) the heavy passive head against the homogeneous robot
    let homo_body = pr.body(1.0, false)?;
    let heavy_body = pr.body(HEAVY, true)?;
    let homo = pr.solve(homo_body.clone())?;
    let heavy = pr.solve(heavy_body.clone())?;
    let (sh, sp) = (summary(&homo), summary(&heavy));
    let (uh, up) = (unwrapped(&homo), unwrapped(&heavy));
    let rows: Vec<Vec<f64>> = (0..N)
        .map(|i| {
            vec![
                (i + 1) as f64,
                homo.moduli[i],
                uh[i].unwrap_or(0.0),
                heavy.moduli[i],
                up[i].unwrap_or(0.0),
                if heavy_body.is_passive(i) { 0.0 } else { 1.0 },
            ]
        })
        .collect();
    let header: Vec<String> = [
        "segment",
        "homogeneous_modulus",
        "homogeneous_phase_unwrapped",
        "heavy_head_modulus",
        "heavy_head_phase_unwrapped",
        "heavy_head_actuated",
    ]
    .map(String::from)
    .to_vec();
    write_csv(dir, &mut sec, "hetero_gait_n20.csv", &csv(&header, &rows))?;

    // (b) head friction 1×..100×, head passive and head actuated
    let factors: Vec<f64> = (0..FACTORS)
        .map(|k| 10f64.powf(2.0 * k as f64 / (FACTORS - 1) as f64))
        .collect();
    let mut passive = Vec::new();
    let mut actuated = Vec::new();
    let mut per_factor = Vec::new();
    let mut gaits = Vec::new();
    for &f in &factors {
        for (head_passive, out) in [(true, &mut passive), (false, &mut actuated)] {
            let g = pr.solve(pr.body(f, head_passive)?)?;
            let u = unwrapped(&g);
            for i in 0..N {
                per_factor.push(vec![
                    f,
                    if head_passive { 1.0 } else { 0.0 },
                    (i + 1) as f64,
                    g.moduli[i],
                    u[i].unwrap_or(0.0),
                ]);
            }
            out.push(summary(&g));
            gaits.push((f, head_passive, g));
        }
    }
    let per_factor_header: Vec<String> = [
        "head_mu_factor",
        "head_passive",
        "segment",
        "modulus",
        "phase_unwrapped",
    ]
    .map(String::from)
    .to_vec();
    write_csv(
        dir,
        &mut sec,
        "hetero_head_friction_gaits.csv",
        &csv(&per_factor_header, &per_factor),
    )?;
    let sweep_rows: Vec<Vec<f64>> = factors
        .iter()
        .zip(passive.iter().zip(&actuated))
        .map(|(f, (p, q))| {
            vec![
                *f,
                p.displacement,
                p.displacement / sh.displacement,
                p.ipd_scaled,
                p.ipd_relative,
                p.step,
                p.bulk_step,
                p.phase_residual,
                q.displacement,
                q.displacement / sh.displacement,
                q.ipd_scaled,
                q.ipd_relative,
                q.step,
                q.bulk_step,
                q.phase_residual,
            ]
        })
        .collect();
    let sweep_header: Vec<String> = [
        "head_mu_factor",
        "passive_displacement",
        "passive_ratio",
        "passive_ipd_error_scaled",
        "passive_ipd_error_relative",
        "passive_phase_step",
        "passive_bulk_phase_step",
        "passive_phase_residual",
        "actuated_displacement",
        "actuated_ratio",
        "actuated_ipd_error_scaled",
        "actuated_ipd_error_relative",
        "actuated_phase_step",
        "actuated_bulk_phase_step",
        "actuated_phase_residual",
    ]
    .map(String::from)
    .to_vec();
    write_csv(
        dir,
        &mut sec,
        "hetero_head_friction.csv",
        &csv(&sweep_header, &sweep_rows),
    )?;

    // the figure
    let xr = Some((0.5, N as f64 + 0.5));
    let per_segment = |v: &[f64], skip: &Body| -> Vec<(f64, f64)> {
        (0..N)
            .filter(|&i| !skip.is_passive(i))
            .map(|i| ((i + 1) as f64, v[i]))
            .collect()
    };
    let steps_at = |g: &BodyGait| -> Vec<(f64, f64)> {
        g.actuated
            .windows(2)
            .zip(&g.gait.phase_steps)
            .map(|(w, s)| (0.5 * (w[0] + w[1]) as f64 + 1.0, *s))
            .collect()
    };
    let over = |f: &dyn Fn(&Summary) -> f64, xs: &[Summary]| -> Vec<(f64, f64)> {
        factors.iter().zip(xs).map(|(x, s)| (*x, f(s))).collect()
    };
    let figure = Figure {
        title: sec.title.clone(),
        caption: vec![
            format!(
                "N = {N}, p = {}, w = {}, T = {}, L = {}, cost c = {} (as Figure 6; A = 0, B = G). \
                 Heavy head: μ_1 = {}μ, segment 1 passive (ε_1 ≡ 0).",
                short_num(pr.p),
                short_num(pr.w),
                short_num(pr.period),
                short_num(pr.length),
                short_num(pr.cost),
                short_num(HEAVY)
            ),
            "IPD error: fit over the actuated segments, max |a_n − IPD_n| / max ρ. Phase steps \
             between consecutive actuated segments."
                .into(),
        ],
        panels: vec![
            Panel {
                title: "(A) moduli ρ_n".into(),
                x_label: "segment n".into(),
                y_label: "ρ_n".into(),
                x_range: xr,
                series: vec![
                    Series::new(
                        "homogeneous",
                        per_segment(&homo.moduli, &homo_body),
                        Mark::LinePoints,
                        0,
                    ),
                    Series::new(
                        "heavy passive head",
                        per_segment(&heavy.moduli, &heavy_body),
                        Mark::LinePoints,
                        3,
                    ),
                ],
                legend: Some(SeriesLabelPosition::LowerMiddle),
                ..Default::default()
            },
            Panel {
                title: "(B) phase steps ϑ_{n+1} − ϑ_n".into(),
                x_label: "between segments (n + ½)".into(),
                y_label: "phase step (rad)".into(),
                x_range: xr,
                series: vec![
                    Series::new("homogeneous", steps_at(&homo), Mark::LinePoints, 0),
                    Series::new("heavy passive head", steps_at(&heavy), Mark::LinePoints, 3),
                ],
                legend: Some(SeriesLabelPosition::UpperRight),
                ..Default::default()
            },
            Panel {
                title: "(C) displacement per period / homogeneous".into(),
                x_label: "head friction μ_1 / μ".into(),
                y_label: "Δx₀ / Δx₀(homogeneous)".into(),
                x_log: true,
                series: vec![
                    Series::new(
                        "head passive",
                        over(&|s| s.displacement / sh.displacement, &passive),
                        Mark::LinePoints,
                        3,
                    ),
                    Series::new(
                        "head actuated",
                        over(&|s| s.displacement / sh.displacement, &actuated),
                        Mark::LinePoints,
                        2,
                    ),
                ],
                legend: Some(SeriesLabelPosition::LowerLeft),
                ..Default::default()
            },
            Panel {
                title: "(D) IPD error / max ρ".into(),
                x_label: "head friction μ_1 / μ".into(),
                y_label: "max |a_n − IPD_n| / max ρ".into(),
                x_log: true,
                series: vec![
                    Series::new(
                        "head passive",
                        over(&|s| s.ipd_scaled, &passive),
                        Mark::LinePoints,
                        3,
                    ),
                    Series::new(
                        "head actuated",
                        over(&|s| s.ipd_scaled, &actuated),
                        Mark::LinePoints,
                        2,
                    ),
                ],
                legend: Some(SeriesLabelPosition::UpperLeft),
                ..Default::default()
            },
            Panel {
                title: "(E) wave speed −2π/ϑ* (IPD fit)".into(),
                x_label: "head friction μ_1 / μ".into(),
                y_label: "−2π/ϑ* (segments per period)".into(),
                x_log: true,
                series: vec![
                    Series::new(
                        "head passive",
                        over(&|s| -TAU / s.step, &passive),
                        Mark::LinePoints,
                        3,
                    ),
                    Series::new(
                        "head actuated",
                        over(&|s| -TAU / s.step, &actuated),
                        Mark::LinePoints,
                        2,
                    ),
                    Series::new(
                        "homogeneous",
                        vec![(1.0, -TAU / sh.step), (100.0, -TAU / sh.step)],
                        Mark::Line,
                        0,
                    ),
                ],
                legend: Some(SeriesLabelPosition::LowerLeft),
                ..Default::default()
            },
            Panel {
                title: "(F) IPD error / ρ_n (Figure 6's metric)".into(),
                x_label: "head friction μ_1 / μ".into(),
                y_label: "max |a_n − IPD_n| / ρ_n".into(),
                x_log: true,
                y_log: true,
                series: vec![
                    Series::new(
                        "head passive",
                        over(&|s| s.ipd_relative, &passive),
                        Mark::LinePoints,
                        3,
                    ),
                    Series::new(
                        "head actuated",
                        over(&|s| s.ipd_relative, &actuated),
                        Mark::LinePoints,
                        2,
                    ),
                ],
                legend: Some(SeriesLabelPosition::UpperLeft),
                ..Default::default()
            },
        ],
        columns: 3,
        size: (1500, 900),
    };
    let files = crate::chart::write_figure(&figure, dir, "hetero_bodies")?;
    sec.wrote(dir, files);

    // numbers
    let ratio = sp.displacement / sh.displacement;
    sec.number("homogeneous displacement per period", sh.displacement);
    sec.number(
        "heavy passive head displacement per period",
        sp.displacement,
    );
    sec.number("heavy passive head / homogeneous", ratio);
    sec.number("homogeneous IPD error / max ρ", sh.ipd_scaled);
    sec.number("heavy passive head IPD error / max ρ", sp.ipd_scaled);
    sec.number(
        "heavy passive head IPD error / ρ_n (Figure 6's metric)",
        sp.ipd_relative,
    );
    sec.number("homogeneous IPD phase step ϑ* (rad)", sh.step);
    sec.number("heavy passive head IPD phase step ϑ* (rad)", sp.step);
    sec.number("homogeneous mean phase step, segments 6–15", sh.bulk_step);
    sec.number(
        "heavy passive head mean phase step, segments 6–15",
        sp.bulk_step,
    );
    sec.number(
        "homogeneous wave speed −2π/ϑ* (segments per period)",
        -TAU / sh.step,
    );
    sec.number(
        "heavy passive head wave speed −2π/ϑ* (segments per period)",
        -TAU / sp.step,
    );
    let last = FACTORS - 1;
    sec.number(
        "head passive, 100×: displacement / homogeneous",
        passive[last].displacement / sh.displacement,
    );
    sec.number(
        "head actuated, 100×: displacement / homogeneous",
        actuated[last].displacement / sh.displacement,
    );

    // claims
    // 1. the body's own matrices at equal values against the paper's closed forms
    let dense = largest_eigenpair(
        &body_v_matrix(&homo_body)?,
        &body_g_matrix(&homo_body, pr.w)?,
        "G_A",
    )?;
    let closed = GaitProblem {
        segments: N,
        length: pr.length,
        friction: peristalsis_friction::PModel::new(pr.p)?,
        w: pr.w,
        period: pr.period,
        cost: pr.cost,
        a: CostMatrix::Zero,
        b: CostMatrix::Dissipation,
    }
    .solve()?;
    let lam_err = (dense.lambda - closed.eigen.lambda).abs() / closed.eigen.lambda;
    let moduli_err = {
        let norm = |v: &[c64]| v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let (nd, nc) = (norm(&dense.vector), norm(&closed.amplitudes));
        dense
            .vector
            .iter()
            .zip(&closed.amplitudes)
            .map(|(x, y)| (x.norm() / nd - y.norm() / nc).abs())
            .fold(0.0, f64::max)
    };
    let actuated1 = &actuated[0];
    let head1_err = (actuated1.displacement - sh.displacement).abs() / sh.displacement;
    sec.claims.push(claim(
        "head μ = 1× with the head actuated is the homogeneous robot: the body's matrices (V_A, G_A, \
         O(1) prefix sums) reproduce the paper's closed-form gait to 1e-12",
        lam_err <= 1e-12 && moduli_err <= 1e-12 && head1_err <= 1e-12,
        format!(
            "eigenvalue {}, normalised moduli {}, displacement at factor 1 {}",
            sci(lam_err),
            sci(moduli_err),
            sci(head1_err)
        ),
    ));
    // 2. the heavy passive head costs displacement; passivity alone costs little
    let passive1 = passive[0].displacement / sh.displacement;
    sec.claims.push(claim(
        format!(
            "with the heavy passive head (μ_1 = 3μ, ε_1 ≡ 0) the displacement per period is {:.1} % \
             of the homogeneous robot's (below 100 %); a passive head of normal weight costs less \
             than 2 % ({:.1} %)",
            100.0 * ratio,
            100.0 * passive1
        ),
        ratio > 0.0 && ratio < 1.0 && passive1 < 1.0 && passive1 > 0.98,
        format!(
            "Δx₀ = {:.6e} against {:.6e} (same cost c = {}); passive head at 1×: {:.6e}",
            sp.displacement,
            sh.displacement,
            short_num(pr.cost),
            passive[0].displacement
        ),
    ));
    // 3. passive head: monotone in head friction
    let decreasing = |xs: &[Summary]| xs.windows(2).all(|w| w[1].displacement < w[0].displacement);
    let mp = decreasing(&passive);
    sec.claims.push(claim(
        "head passive: the displacement per period decreases strictly as the head's friction grows \
         over 1×..100× (13 log-spaced factors)",
        mp,
        format!(
            "{:.4} → {:.4} of the homogeneous robot's; strictly decreasing: {mp}",
            passive[0].displacement / sh.displacement,
            passive[last].displacement / sh.displacement
        ),
    ));
    // 4. actuated head: a heavier head first helps, then hinders
    let (peak_k, peak) = actuated
        .iter()
        .enumerate()
        .map(|(k, s)| (k, s.displacement / sh.displacement))
        .fold((0, f64::NEG_INFINITY), |a, b| if b.1 > a.1 { b } else { a });
    let end = actuated[last].displacement / sh.displacement;
    let rising = actuated[..=peak_k]
        .windows(2)
        .all(|w| w[1].displacement > w[0].displacement);
    let falling = actuated[peak_k..]
        .windows(2)
        .all(|w| w[1].displacement < w[0].displacement);
    sec.claims.push(claim(
        format!(
            "head actuated: the displacement is not monotone in the head's friction: it rises to \
             {:.2}× the homogeneous robot's at μ_1 = {:.2}μ, then falls to {:.2}× at 100×",
            peak, factors[peak_k], end
        ),
        peak > 1.1 && peak_k > 0 && peak_k < last && end < 1.0 && rising && falling,
        format!(
            "strictly rising over 1×..{:.2}×: {rising}, strictly falling over {:.2}×..100×: \
             {falling}",
            factors[peak_k], factors[peak_k]
        ),
    ));
    // 5. the IPD wave with a heavy passive head
    sec.claims.push(claim(
        "the heavy passive head breaks the IPD approximation of Figure 6: the moduli ramp up from \
         the head (smallest below half the largest) and max |a_n − IPD_n| / max ρ exceeds 20 % \
         (homogeneous: below 5 %)",
        sp.moduli_ratio < 0.5 && sp.ipd_scaled > 0.2 && sh.ipd_scaled < 0.05,
        format!(
            "ρ_min/ρ_max = {:.3} (homogeneous {:.3}); IPD error / max ρ {:.1} % (homogeneous \
             {:.2} %); per-ρ_n metric {:.0} % (it divides by the small moduli near the head); \
             phases alone: max |ϑ_n − (nϑ* + ϑ₀)| = {:.3} rad (homogeneous {:.1e})",
            sp.moduli_ratio,
            sh.moduli_ratio,
            100.0 * sp.ipd_scaled,
            100.0 * sh.ipd_scaled,
            100.0 * sp.ipd_relative,
            sp.phase_residual,
            sh.phase_residual
        ),
    ));
    // 6. the wave speed along the actuated part, head passive
    let speed_diff = (sp.step - sh.step).abs() / sh.step.abs();
    let bulk_diff = (sp.bulk_step - sh.bulk_step).abs() / sh.bulk_step.abs();
    let worst = passive
        .iter()
        .map(|s| (s.step - sh.step).abs() / sh.step.abs())
        .fold(0.0, f64::max);
    let worst_bulk = passive
        .iter()
        .map(|s| (s.bulk_step - sh.bulk_step).abs() / sh.bulk_step.abs())
        .fold(0.0, f64::max);
    sec.claims.push(claim(
        "head passive: the wave still travels backward (ϑ* > 0) along the actuated part at the \
         homogeneous speed, within 3 % (IPD step) and 1 % (mean step over segments 6–15), for \
         every head friction 1×..100×",
        passive.iter().all(|s| s.step > 0.0) && worst < 0.03 && worst_bulk < 0.01,
        format!(
            "at 3×: ϑ* = {:.5} rad against {:.5} ({:.2} %), speed {:.3} against {:.3} segments \
             per period; segments 6–15: {:.5} against {:.5} ({:.2} %); over 1×..100×: at most \
             {:.2} % and {:.2} %",
            sp.step,
            sh.step,
            100.0 * speed_diff,
            -TAU / sp.step,
            -TAU / sh.step,
            sp.bulk_step,
            sh.bulk_step,
            100.0 * bulk_diff,
            100.0 * worst,
            100.0 * worst_bulk
        ),
    ));
    // 6b. actuated head from the peak on: the gait is an edge mode at the head
    let localised: Vec<(f64, f64, bool)> = gaits
        .iter()
        .filter(|(f, hp, _)| !*hp && *f >= factors[peak_k])
        .map(|(f, _, g)| {
            let top = g.moduli.iter().copied().fold(0.0, f64::max);
            let low = g.moduli.iter().copied().fold(f64::INFINITY, f64::min);
            (*f, low / g.moduli[0], g.moduli[0] == top)
        })
        .collect();
    let worst_local = localised.iter().map(|q| q.1).fold(0.0, f64::max);
    sec.claims.push(claim(
        "head actuated, from the peak of claim 4 on: the optimal gait concentrates at the heavy \
         head (an edge mode, no longer a travelling wave along the body): the head has the \
         largest modulus and the smallest is below 1 % of it",
        localised.iter().all(|q| q.2) && worst_local < 0.01,
        format!(
            "{} factors {:.2}×..100×: max ρ_min/ρ_1 = {}; head largest in all: {} (the IPD \
             step ϑ* of panel E loses its meaning where moduli nearly vanish)",
            localised.len(),
            factors[peak_k],
            sci(worst_local),
            localised.iter().all(|q| q.2)
        ),
    ));
    // 7. mirror: a heavy passive tail moves as far
    let mut tail_mus = vec![1.0; N];
    tail_mus[N - 1] = HEAVY;
    let tail = pr.solve(Body::new(N, pr.length, tail_mus, pr.p, &[N])?)?;
    let mirror_err = (tail.gait.predicted_displacement - sp.displacement).abs() / sp.displacement;
    sec.claims.push(claim(
        "a heavy passive tail moves exactly as far as a heavy passive head (mirror and \
         time-reversal symmetry), to 1e-12",
        mirror_err <= 1e-12,
        format!("relative difference {}", sci(mirror_err)),
    ));
    // 8, 9. the prediction against the nonlinear dynamics: the heavy passive head's gait and
    // the actuated head's at the peak of claim 4
    let scales = [0.02, 0.01, 0.005];
    let (_, _, peak_gait) = gaits
        .iter()
        .find(|(f, hp, _)| *f == factors[peak_k] && !*hp)
        .ok_or_else(|| anyhow!("internal: no actuated gait at the peak"))?;
    let peak_body = pr.body(factors[peak_k], false)?;
    let mut ode_quad = 0.0f64;
    let mut checks = Vec::new();
    for (body, g) in [(&heavy_body, &heavy), (&peak_body, peak_gait)] {
        let predicted = g.gait.predicted_displacement;
        let mut ratios = Vec::new();
        for &s in &scales {
            let (ode, quad) = nonlinear(&pr, body, g, s)?;
            ode_quad = ode_quad.max((ode - quad).abs() / quad.abs());
            ratios.push(ode / (s * s * predicted));
        }
        let errs: Vec<f64> = ratios.iter().map(|r| r - 1.0).collect();
        // r(s) = 1 + a s² + b s⁴ + O(s⁶) at s, s/2, s/4: eliminating a and b leaves O(s⁶)
        let rich = (64.0 * ratios[2] - 20.0 * ratios[1] + ratios[0]) / 45.0 - 1.0;
        checks.push((errs, rich));
    }
    sec.number(
        "cross-check: ODE/quadrature max relative difference",
        ode_quad,
    );
    for ((errs, rich), what) in checks
        .iter()
        .zip(["heavy passive head", "actuated head at the peak"])
    {
        sec.number(
            format!("cross-check ({what}): Δx₀(s)/(s²Δx₀ predicted) − 1 at s = 0.02, 0.01, 0.005"),
            serde_json::json!(errs),
        );
        sec.number(
            format!("cross-check ({what}): Richardson-extrapolated relative difference (s², s⁴ eliminated)"),
            *rich,
        );
    }
    sec.claims.push(claim(
        "time integration of eq. (11) (Crawler::with_body, Tsit45 at rtol 1e-12) agrees with \
         the quadrature of eq. (12) on the scaled gaits of claims 2 and 4 to 1e-9",
        ode_quad <= 1e-9,
        format!("max relative difference {} (6 runs)", sci(ode_quad)),
    ));
    let order_ok = |e: &[f64]| {
        let (a, b) = (e[0] / e[1], e[1] / e[2]);
        (a - 4.0).abs() < 0.4 && (b - 4.0).abs() < 0.4
    };
    // tolerance: after eliminating the s² and s⁴ terms the remainder is O(s⁶): with the s⁴
    // coefficient estimated from the three errors (|b| ≲ 12|a| here) it is ~1e-11, and the
    // ODE/quadrature agreement (≲ 1e-10, amplified 85/45 by the weights) bounds the
    // integrator's part; 1e-8 leaves a margin of 100 and still tests λ to 8 digits
    let detail = |(errs, rich): &(Vec<f64>, f64)| {
        format!(
            "errors {}, {}, {} at s = 0.02, 0.01, 0.005 (ratios {:.3}, {:.3}), extrapolated {}",
            sci(errs[0]),
            sci(errs[1]),
            sci(errs[2]),
            errs[0] / errs[1],
            errs[1] / errs[2],
            sci(*rich)
        )
    };
    sec.claims.push(claim(
        "the simulated displacement of the optimal gaits scaled by s tends to the eigenvalue \
         prediction 2πλc/T (eqs. 21–25): error O(s²) (ratio 4 ± 0.4 per halving of s), \
         Richardson extrapolation (s², s⁴ eliminated) within 1e-8; heavy passive head and \
         actuated head at the peak",
        checks.iter().all(|(e, r)| order_ok(e) && r.abs() <= 1e-8),
        format!(
            "passive head: {}; actuated head at {:.2}×: {}",
            detail(&checks[0]),
            factors[peak_k],
            detail(&checks[1])
        ),
    ));
    Ok(sec)
}
