//! `gait` for a heterogeneous body (issue 20): `peristalsis_optim::BodyGaitProblem` (the
//! problem of eqs. 20–25 restricted to the actuated segments) in the result shape of the scalar
//! crawler, with the body's values added (`lengths`, `mus`, `ps`, `passive`).
//!
//! What differs from the scalar path: the solver is dense (auto chooses it; `structured` is
//! refused, its Fourier diagonal needs shift invariance), `--periodic` is refused (the periodic
//! crawler is homogeneous), the phase steps and the IPD fit run over consecutive actuated
//! segments, gait.csv lists the actuated segments, field.csv places the segments at their
//! cumulative reference lengths, and the nonlinear check runs `Crawler::with_body`.

use super::{Chain, NEAR_DEGENERATE, NONLINEAR_CHECK_MAX, cost, solver_of};
use crate::args::{DirectionArg, GaitArgs, SolverArg};
use crate::output::{Outcome, Table, columns};
use crate::results::{Band, GaitResult, IpdSummary, SolverUsed};
use crate::scenario::{Source, describe};
use crate::want::Want;
use crate::{Error, Result};
use peristalsis_dynamics::{Body, Crawler};
use peristalsis_kinematics::Harmonics;
use peristalsis_optim::{BodyGaitProblem, OptimError, Solver, wrap_angle};
use std::f64::consts::TAU;

/// The option a body's exponents came from.
fn p_key(a: &GaitArgs) -> &'static str {
    if a.ps.is_empty() { "p" } else { "ps" }
}

/// The first body option given (what `--periodic` conflicts with).
fn body_key(a: &GaitArgs) -> &'static str {
    if !a.lengths.is_empty() {
        "lengths"
    } else if !a.mus.is_empty() {
        "mus"
    } else if !a.ps.is_empty() {
        "ps"
    } else {
        "passive"
    }
}

/// The checks of `check_options` for a body: `--periodic` and `--solver structured` do not
/// apply, and the dense solver's cap holds.
pub(super) fn check_options(a: &GaitArgs, body: &Body, src: Option<&Source>) -> Result<()> {
    use crate::limits::DENSE_MAX_SEGMENTS;
    if a.periodic {
        return Err(Error::invalid_at(
            format!(
                "{} and {}",
                describe(src, "periodic"),
                describe(src, body_key(a))
            ),
            "periodic",
            "--periodic is the infinite homogeneous crawler (circulant matrices), a heterogeneous body (lengths, mus, ps, passive) is finite: drop periodic or the body options",
        ));
    }
    if a.solver == SolverArg::Structured && !body.is_uniform() {
        return Err(Error::invalid(
            src,
            "solver",
            "solver = structured needs a homogeneous body (its Fourier diagonal needs equal segments), but this body is heterogeneous (lengths, mus, ps or passive); use solver = dense or auto",
        ));
    }
    let n = a.segments;
    if n > DENSE_MAX_SEGMENTS {
        return Err(Error::invalid(
            src,
            "segments",
            format!(
                "segments = {n} is above the dense solver's limit of {DENSE_MAX_SEGMENTS}, and a heterogeneous body is solved densely (O(N³); the structured solver needs a homogeneous body)"
            ),
        ));
    }
    Ok(())
}

/// A library error of the body problem, blamed on the option it comes from.
fn explain(e: OptimError, a: &GaitArgs, src: Option<&Source>) -> Error {
    let key = match &e {
        OptimError::InvalidParameter { name, .. } => *name,
        OptimError::NoMotion
        | OptimError::InfiniteSegmentExponent { .. }
        | OptimError::Overflow { .. } => p_key(a),
        OptimError::TooFewActuated { .. } => "passive",
        OptimError::StructuredNeedsHomogeneousBody { .. } => "solver",
        OptimError::NoCost | OptimError::HarmonicSearch { .. } => "b",
        OptimError::NotPositiveDefinite { .. } => "w",
        _ => return Error::from(e),
    };
    let what = match &e {
        OptimError::NoMotion => {
            "every actuated segment has p = 1: V = 0, so no gait moves the body at leading order in the strain (the friction is neutral); choose p ≠ 1 on some actuated segment".to_string()
        }
        _ => e.to_string(),
    };
    Error::invalid(src, key, what)
}

/// `gait` for a heterogeneous body (module docs).
pub(super) fn run(
    a: &GaitArgs,
    body: Body,
    src: Option<&Source>,
    tables: bool,
    want: &Want,
) -> Result<Outcome<GaitResult>> {
    if a.field_samples == 0 {
        return Err(Error::invalid(
            src,
            "field-samples",
            "field-samples must be ≥ 1",
        ));
    }
    if want.memory_checked {
        check_options(a, &body, src)?;
    } else {
        super::needs(a, src, tables)?.check()?;
    }
    let n = a.segments;
    let problem = BodyGaitProblem {
        body: body.clone(),
        w: a.w,
        period: a.period,
        cost: a.cost,
        a: cost(a.a),
        b: cost(a.b),
    };
    let solver = solver_of(a);
    let g = problem.solve_with(solver).map_err(|e| explain(e, a, src))?;
    let band = match a.band {
        Some(k) if want.under("band") => {
            Some(problem.band(k, solver).map_err(|e| explain(e, a, src))?)
        }
        _ => None,
    };
    let gait = &g.gait;
    let k = gait.harmonic;
    // the left-moving gait is the time reverse of the right-moving one: ϑ_n → −ϑ_n
    let sign = match a.direction {
        DirectionArg::Right => 1.0,
        DirectionArg::Left => -1.0,
    };
    let signed = |x: &[f64]| -> Vec<f64> { x.iter().map(|v| wrap_angle(sign * v)).collect() };
    let phases = signed(&g.phases);
    let steps = signed(&gait.phase_steps);
    let ipd = if sign > 0.0 {
        gait.ipd.clone()
    } else {
        gait.ipd
            .mirrored(&gait.phase_steps)
            .unwrap_or_else(|| peristalsis_optim::ipd_fit(&gait.moduli, &steps))
    };
    let (lengths, mus, ps, passive) = crate::body::arrays(&body);
    let mut result = GaitResult {
        command: "gait",
        segments: n,
        length: crate::body::mean_length(&body),
        p: crate::body::representative_p(&body),
        lengths: Some(lengths),
        mus: Some(mus),
        ps: Some(ps),
        passive: Some(passive),
        w: a.w,
        a: a.a,
        b: a.b,
        period: a.period,
        cost: a.cost,
        direction: a.direction,
        eigenvalue: gait.eigen.lambda,
        second_eigenvalue: gait.eigen.second,
        relative_gap: gait.eigen.relative_gap,
        warning: None,
        residual: gait.eigen.residual,
        harmonic: k,
        solver: if g.solver == Solver::Structured {
            SolverUsed::Structured
        } else {
            SolverUsed::Dense
        },
        periodic: false,
        wavenumber: None,
        wavenumber_formula: None,
        moduli: None,
        phases: None,
        phase_steps: None,
        ipd: IpdSummary::of(&ipd, !a.summary),
        band: None,
        displacement_per_period: sign * gait.predicted_displacement,
        nonlinear_note: None,
        nonlinear_displacement_per_period: None,
    };
    if gait.eigen.relative_gap < NEAR_DEGENERATE {
        result.warning = Some(format!(
            "near-degenerate optimum: the second-best gait's eigenvalue is only {:.1e} (relative) below the best, so gaits mixing the two are almost equally good (list them with --band K)",
            gait.eigen.relative_gap
        ));
    }
    if !a.summary {
        result.moduli = Some(g.moduli.clone());
        result.phases = Some(phases.clone());
        result.phase_steps = Some(steps);
    }
    let mut band_table = None;
    if let Some(b) = &band {
        let lam1 = b.gaits[0].gait.eigen.lambda;
        let last = b.gaits.last().map(|g| g.gait.eigen.lambda).unwrap_or(lam1);
        result.band = Some(Band {
            eigenvalues: b.gaits.iter().map(|g| g.gait.eigen.lambda).collect(),
            displacements_per_period: b
                .gaits
                .iter()
                .map(|g| sign * g.gait.predicted_displacement)
                .collect(),
            relative_gaps: b
                .gaits
                .iter()
                .map(|g| (lam1 - g.gait.eigen.lambda) / lam1)
                .collect(),
            residuals: b.gaits.iter().map(|g| g.gait.eigen.residual).collect(),
            next_eigenvalue: b.next,
            gap_after: (last - b.next) / lam1,
            moduli: (!a.summary).then(|| b.gaits.iter().map(|g| g.moduli.clone()).collect()),
            phases: (!a.summary).then(|| b.gaits.iter().map(|g| signed(&g.phases)).collect()),
        });
        let mut rows = Vec::new();
        for (r, g) in b.gaits.iter().enumerate() {
            let ph = signed(&g.phases);
            for i in 0..n {
                rows.push(vec![
                    (r + 1) as f64,
                    (i + 1) as f64,
                    g.gait.eigen.lambda,
                    g.moduli[i],
                    ph[i],
                ]);
            }
        }
        band_table = Some(Table {
            header: columns(&["rank", "segment", "eigenvalue", "modulus", "phase"]),
            rows,
        });
    }
    // the same gait through the body's nonlinear dynamics (eq. 11 with per-segment weights)
    if want.any(&["nonlinear_displacement_per_period", "nonlinear_note"]) {
        if n > NONLINEAR_CHECK_MAX {
            result.nonlinear_note = Some(format!(
                "not evaluated: N > {NONLINEAR_CHECK_MAX} (the time quadrature of eq. 11 costs O(N) per node; use `peristalsis simulate` on gait.csv)"
            ));
        } else {
            let history = Harmonics::new(g.moduli.clone(), phases.clone(), a.period / k as f64)?;
            let crawler = Crawler::with_body(body.clone());
            let (d, note) = super::nonlinear_check(
                &crawler,
                &history,
                &result,
                &g.moduli,
                body.total_length(),
                k,
            );
            (
                result.nonlinear_displacement_per_period,
                result.nonlinear_note,
            ) = (d, note);
        }
    }
    if !tables {
        return Ok(Outcome {
            result,
            tables: vec![],
            files: vec![],
            warnings: vec![],
        });
    }
    // gait.csv: the actuated segments; the IPD wave's n counts them (j = 1..M)
    let segs = Table {
        header: columns(&[
            "segment",
            "modulus",
            "phase",
            "ipd_modulus",
            "ipd_phase",
            "relative_error",
        ]),
        rows: g
            .actuated
            .iter()
            .enumerate()
            .map(|(j, &i)| {
                let c = (j + 1) as f64;
                vec![
                    (i + 1) as f64,
                    g.moduli[i],
                    phases[i],
                    ipd.rho,
                    wrap_angle(c * ipd.step + ipd.theta0),
                    ipd.relative_errors[j],
                ]
            })
            .collect(),
    };
    let mut tables = vec![("gait.csv", segs)];
    if let Some(t) = band_table {
        tables.push(("band.csv", t));
    }
    let chain = Chain {
        segments: n,
        length: result.length,
        p: result.p,
        period: a.period,
        harmonic: k,
        moduli: &g.moduli,
        phases: &phases,
        body: Some(&body),
    };
    let mut files = vec![
        ("harmonics.toml", chain.simulate_scenario()),
        ("coefficients.json", chain.coefficients_json()?),
    ];
    if n <= super::STRAIN_LOG_MAX_SEGMENTS {
        tables.push(("strain_log.csv", chain.strain_log()));
    }
    if a.summary {
        files.sort_by_key(|f| f.0);
        return Ok(Outcome {
            result,
            tables,
            files,
            warnings: vec![],
        });
    }
    // ε*(X, t) on segment n, over one period, the segments at their reference positions
    let mut left = Vec::with_capacity(n + 1);
    left.push(0.0);
    for l in body.lengths() {
        left.push(left.last().copied().unwrap_or(0.0) + l);
    }
    let m = a.field_samples;
    let mut field = Vec::with_capacity((m + 1) * n);
    for jt in 0..=m {
        let t = a.period * jt as f64 / m as f64;
        for i in 0..n {
            let e = g.moduli[i] * (TAU * k as f64 * t / a.period + phases[i]).sin();
            field.push(vec![t, (i + 1) as f64, left[i], left[i + 1], e]);
        }
    }
    tables.push((
        "field.csv",
        Table {
            header: columns(&["t", "segment", "x_left", "x_right", "strain"]),
            rows: field,
        },
    ));
    Ok(Outcome {
        result,
        tables,
        files,
        warnings: vec![],
    })
}
