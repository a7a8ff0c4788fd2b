//! `peristalsis optimize`: the optimal gait at large deformations (problem 29 with K harmonics
//! per segment, the exact cost of eq. 28, admissibility with a margin), optionally under a
//! constant load, against the small-deformation eigen gait rescaled to the same cost.
//!
//! ```
//! use peristalsis::scenario::{Scenario, Source};
//!
//! // a small problem: N = 4 segments, K = 1 harmonic, cost 0.5
//! let src = Source::inline(
//!     "command = \"optimize\"\nsegments = 4\nlength = 1.0\np = 100\nw = 1.0\ncost = 0.5\nharmonics = 1\nperiod = 1.0\nmargin = 0.1\n",
//! );
//! let Scenario::Optimize(args) = Scenario::parse(&src)? else { unreachable!() };
//! let r = peristalsis::optimize::run(&args, Some(&src), false)?.result;
//! // the nonlinear optimum meets the cost and is at least as good as the eigen gait at that cost
//! assert!(r.constraint_residual < 1e-8, "{}", r.constraint_residual);
//! assert!(r.gain >= 1.0 - 1e-9, "gain {}", r.gain);
//! // re-evaluated by the dynamics' own quadrature, the displacement is the same
//! assert!(r.check_difference < 1e-6, "{}", r.check_difference);
//! # Ok::<(), peristalsis::Error>(())
//! ```

use crate::args::OptimizeArgs;
use crate::limits::Need;
use crate::output::{Computed, Outcome, Table, columns};
use crate::results::{Coefficients, IpdSummary, OptimizeResult, StartResult};
use crate::scenario::{Source, describe};
use crate::{Error, Result};
use peristalsis_dynamics::{Crawler, DynamicsError, LoadLine, load_line};
use peristalsis_friction::PModel;
use peristalsis_kinematics::Fourier;
use peristalsis_optim::{
    HarmonicGait, NonlinearOptimum, NonlinearProblem, OptimError, SolveOptions,
};

/// Library errors as messages naming the option (or the scenario key).
pub fn explain(e: OptimError, src: Option<&Source>) -> Error {
    match &e {
        OptimError::InvalidParameter { name, .. } => Error::invalid(src, name, e),
        OptimError::NoMotion => Error::invalid(src, "p", e),
        OptimError::CostUnreachable { .. } => Error::invalid(
            src,
            "cost",
            format!("{e}; lower the cost, lower the margin or allow more harmonics"),
        ),
        OptimError::NotConverged { .. } => Error::numerical(format!(
            "{e}; try a larger max-iterations, a looser tolerance or a smaller cost ({})",
            describe(src, "max-iterations")
        )),
        _ => Error::from(e),
    }
}

/// The load line of a gait through the dynamics crate (adaptive Gauss–Legendre, independent
/// of the optimiser's trapezoid rule).
fn line_of(
    g: &HarmonicGait,
    crawler: &Crawler,
    period: f64,
) -> std::result::Result<LoadLine, DynamicsError> {
    let history = Fourier::new(
        vec![0.0; g.segments()],
        g.cos.clone(),
        g.sin.clone(),
        period,
    )?;
    load_line(crawler, &history, 1e-12)
}

/// The caps on the optimizer's work (N·K, max-iterations; stated in `--help`) and its memory:
/// dense Hessians and KKT matrices of the 2NK unknowns.
pub fn needs(a: &OptimizeArgs, src: Option<&Source>) -> Result<Need> {
    crate::body::refuse(
        "optimize",
        "large-deformation optimize for bodies is not supported yet",
        &a.lengths,
        &a.mus,
        &a.ps,
        &a.passive,
        src,
    )?;
    use crate::limits::{OPTIMIZE_MAX_ITERATIONS, OPTIMIZE_MAX_UNKNOWNS, OPTIMIZE_PER_UNKNOWN2};
    let nk = (a.segments as f64) * (a.harmonics as f64);
    if nk > OPTIMIZE_MAX_UNKNOWNS as f64 {
        // name the larger factor: that is the one to lower
        let key = if a.segments >= a.harmonics {
            "segments"
        } else {
            "harmonics"
        };
        return Err(Error::invalid(
            src,
            key,
            format!(
                "segments × harmonics = {} × {} = {nk:e} is above the limit of {OPTIMIZE_MAX_UNKNOWNS}: the optimizer's Newton steps are O((NK)³) (15 s at N·K = 320, about 8× per doubling; see --help)",
                a.segments, a.harmonics
            ),
        ));
    }
    crate::limits::cap(
        &describe(src, "max-iterations"),
        "max-iterations",
        a.max_iterations,
        OPTIMIZE_MAX_ITERATIONS,
        "Newton converges in tens of steps; more only delays a failure",
    )?;
    Ok(Need::new().add(
        describe(src, "segments"),
        format!("segments = {}, harmonics = {}", a.segments, a.harmonics),
        "the optimizer's dense matrices of 2NK unknowns",
        nk * nk * OPTIMIZE_PER_UNKNOWN2,
    ))
}

/// The optimum of problem (29) for the options of `a`.
pub fn optimum(a: &OptimizeArgs, src: Option<&Source>) -> Result<NonlinearOptimum> {
    let friction = PModel::new(a.p.0).map_err(|e| Error::invalid(src, "p", e))?;
    if a.max_iterations == 0 {
        return Err(Error::invalid(
            src,
            "max-iterations",
            "max-iterations = 0 is not allowed: at least 1",
        ));
    }
    needs(a, src)?.check()?;
    let problem = NonlinearProblem::new(
        a.segments,
        a.length,
        friction,
        a.w,
        a.period,
        a.harmonics,
        a.force,
        a.mu,
        a.margin,
    )
    .map_err(|e| explain(e, src))?;
    let opts = SolveOptions {
        tolerance: a.tolerance,
        max_iterations: a.max_iterations,
    };
    problem.solve(a.cost, &opts).map_err(|e| explain(e, src))
}

/// The computation behind the subcommand: its JSON summary and its CSV table.
pub fn compute(a: &OptimizeArgs, src: Option<&Source>, tables: bool) -> Result<Computed> {
    run(a, src, tables)?.into_computed()
}

/// The computation behind the subcommand: its typed result and the coefficients' table.
pub fn run(
    a: &OptimizeArgs,
    src: Option<&Source>,
    _tables: bool,
) -> Result<Outcome<OptimizeResult>> {
    let o = optimum(a, src)?;
    let friction = PModel::new(a.p.0).map_err(|e| Error::invalid(src, "p", e))?;
    let crawler = Crawler::new(a.segments, a.length, friction, a.mu)
        .map_err(|e| crate::wave::explain(e, src))?;
    let line = line_of(&o.gait, &crawler, a.period)?;
    let eigen_line = line_of(&o.eigen_gait, &crawler, a.period)?;
    let check = line.displacement(a.force);
    let (stall_force, eigen_gait_stall_force) = match (line.stall_force(), eigen_line.stall_force())
    {
        (Some(fs), Some(fe)) => (Some(fs), Some(fe)),
        _ => (None, None),
    };
    let start_results = o
        .starts
        .iter()
        .map(|r| StartResult {
            name: r.name.to_string(),
            converged: r.displacement.is_some(),
            displacement: r.displacement,
            iterations: r.displacement.map(|_| r.iterations),
            failure: match r.displacement {
                Some(_) => None,
                None => Some(r.failure.clone().unwrap_or_default()),
            },
        })
        .collect();
    let result = OptimizeResult {
        command: "optimize",
        segments: a.segments,
        length: a.length,
        p: a.p,
        w: a.w,
        period: a.period,
        harmonics: a.harmonics,
        force: a.force,
        mu: a.mu,
        margin: a.margin,
        target_cost: a.cost,
        cost: o.cost,
        displacement: o.displacement,
        // the key every computation shares (`displacement` is per period too)
        displacement_per_period: o.displacement,
        mean_velocity: o.displacement / a.period,
        eigen_gait_displacement: o.eigen_displacement,
        gain: o.gain,
        linear_prediction: o.linear_prediction,
        multiplier: o.multiplier,
        gradient_norm: o.gradient_norm,
        constraint_residual: o.constraint_residual,
        iterations: o.iterations,
        continuation_stages: o.continuation_stages,
        starts: o.starts.len(),
        starts_agreeing: o.starts_agreeing,
        quadrature_nodes: o.quadrature_nodes,
        quadrature_check: o.quadrature_check,
        check_displacement: check,
        check_difference: (check - o.displacement).abs()
            / o.displacement.abs().max(f64::MIN_POSITIVE),
        free_displacement: line.free_displacement,
        compliance: line.compliance,
        stall_force,
        eigen_gait_stall_force,
        min_stretch: o.min_stretch,
        active_margins: o.active_margins.clone(),
        harmonic_content: o.harmonic_content.clone(),
        ipd_harmonic: o.ipd_harmonic,
        ipd: IpdSummary::of(&o.ipd, true),
        moduli: o.moduli.clone(),
        phases: o.phases.clone(),
        phase_steps: o.phase_steps.clone(),
        start_results,
        coefficients: Coefficients::of(&o.gait),
        eigen_gait_coefficients: Coefficients::of(&o.eigen_gait),
    };
    let mut rows = Vec::new();
    for n in 0..a.segments {
        for k in 0..a.harmonics {
            rows.push(vec![
                (n + 1) as f64,
                (k + 1) as f64,
                o.gait.cos[n][k],
                o.gait.sin[n][k],
                o.eigen_gait.cos[n][k],
                o.eigen_gait.sin[n][k],
            ]);
        }
    }
    let table = Table {
        header: columns(&[
            "segment",
            "harmonic",
            "cos",
            "sin",
            "eigen_cos",
            "eigen_sin",
        ]),
        rows,
    };
    Ok(Outcome {
        result,
        tables: vec![("coefficients.csv", table)],
        files: vec![],
        warnings: vec![],
    })
}
