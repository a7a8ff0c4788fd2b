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
use crate::body::Resolved;
use crate::limits::Need;
use crate::output::{Computed, Outcome, Table, columns};
use crate::results::{Coefficients, IpdSummary, OptimizeResult, StartResult};
use crate::scenario::{Source, describe};
use crate::{Error, Result};
use peristalsis_dynamics::{Body, Crawler, DynamicsError, LoadLine, load_line};
use peristalsis_friction::PModel;
use peristalsis_kinematics::Fourier;
use peristalsis_optim::{
    HarmonicGait, NonlinearOptimum, NonlinearProblem, OptimError, SolveOptions,
};
use std::borrow::Cow;

mod body;

/// Library errors as messages naming the option (or the scenario key).
pub fn explain(e: OptimError, src: Option<&Source>) -> Error {
    match &e {
        OptimError::InvalidParameter { name, .. } => Error::invalid(src, name, format!("{e}")),
        OptimError::NoMotion => Error::invalid(src, "p", format!("{e}")),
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

/// The checks every optimize runs before its problem: `max-iterations ≥ 1` and the caps.
fn check_work(a: &OptimizeArgs, src: Option<&Source>) -> Result<()> {
    if a.max_iterations == 0 {
        return Err(Error::invalid(
            src,
            "max-iterations",
            "max-iterations = 0 is not allowed: at least 1",
        ));
    }
    needs(a, src)?.check()
}

/// The optimizer's options of `a`.
fn solve_options(a: &OptimizeArgs) -> SolveOptions {
    SolveOptions {
        tolerance: a.tolerance,
        max_iterations: a.max_iterations,
    }
}

/// The optimum of problem (29) for the options of `a` (the scalar crawler: `length`, `p`).
pub fn optimum(a: &OptimizeArgs, src: Option<&Source>) -> Result<NonlinearOptimum> {
    let friction = PModel::new(a.p().0).map_err(|e| Error::invalid(src, "p", format!("{e}")))?;
    check_work(a, src)?;
    let problem = NonlinearProblem::new(
        a.segments,
        a.length(),
        friction,
        a.w,
        a.period,
        a.harmonics,
        a.force,
        a.mu,
        a.margin,
    )
    .map_err(|e| explain(e, src))?;
    problem
        .solve(a.cost, &solve_options(a))
        .map_err(|e| explain(e, src))
}

/// The body options of `a` resolved ([`crate::body::resolve`]): the scalar crawler's options
/// (`length`, `p`, `mu` set, no list: the bits of the scalar options) when the lengths and the
/// exponents are equal, the coefficients equal `mu` and no segment is passive; otherwise a body,
/// with `length` its mean length and `p` its largest actuated exponent. Equal coefficients other
/// than `mu` make a uniform body: they enter the cost relative to `mu` (`body` module docs).
fn resolve<'a>(
    a: &'a OptimizeArgs,
    src: Option<&Source>,
) -> Result<(Cow<'a, OptimizeArgs>, Option<Body>)> {
    if !a.has_body_options() && a.length.is_some() && a.p.is_some() {
        return Ok((Cow::Borrowed(a), None));
    }
    let options = crate::body::BodyOptions {
        segments: a.segments,
        length: a.length,
        lengths: &a.lengths,
        mu: Some(a.mu),
        mus: &a.mus,
        p: a.p,
        ps: &a.ps,
        passive: &a.passive,
    };
    let mut s = a.clone();
    let body = match crate::body::resolve(&options, src)? {
        Resolved::Scalar { length, p, mu } if mu == a.mu => {
            s.length = Some(length);
            s.p = Some(p);
            s.lengths.clear();
            s.mus.clear();
            s.ps.clear();
            s.passive.clear();
            return Ok((Cow::Owned(s), None));
        }
        Resolved::Scalar { length, p, mu } => Body::new(a.segments, length, mu, p.0, &[])
            .map_err(|e| crate::body::explain(e, src, &options))?,
        Resolved::Body(b) => b,
    };
    s.length = Some(crate::body::mean_length(&body));
    s.p = Some(crate::body::representative_p(&body));
    Ok((Cow::Owned(s), Some(body)))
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
    let (resolved, body) = resolve(a, src)?;
    let a = resolved.as_ref();
    let result = match body {
        None => {
            let o = optimum(a, src)?;
            let friction =
                PModel::new(a.p().0).map_err(|e| Error::invalid(src, "p", format!("{e}")))?;
            let crawler = Crawler::new(a.segments, a.length(), friction, a.mu)
                .map_err(|e| crate::wave::explain(e, src))?;
            let found = Found {
                optimum: &o,
                gait: &o.gait,
                eigen_gait: &o.eigen_gait,
                moduli: &o.moduli,
                phases: &o.phases,
            };
            assemble(a, &found, &crawler)?
        }
        Some(b) => body::run(a, b, src)?,
    };
    let k = a.harmonics;
    let (gait, eigen) = (&result.coefficients, &result.eigen_gait_coefficients);
    let mut rows = Vec::new();
    for n in 0..a.segments {
        for j in 0..k {
            rows.push(vec![
                (n + 1) as f64,
                (j + 1) as f64,
                gait.cos[n][j],
                gait.sin[n][j],
                eigen.cos[n][j],
                eigen.sin[n][j],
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

/// What an optimizer found, over all `N` segments: the optimum's numbers, its gait and the
/// rescaled eigen gait, the dominant harmonic's moduli and phases.
pub(crate) struct Found<'a> {
    pub(crate) optimum: &'a NonlinearOptimum,
    pub(crate) gait: &'a HarmonicGait,
    pub(crate) eigen_gait: &'a HarmonicGait,
    pub(crate) moduli: &'a [f64],
    pub(crate) phases: &'a [f64],
}

/// The result of an optimum `f` of the options `a` (scalar `length` and `p`; for a body its
/// mean length and representative exponent), re-evaluated by `crawler`'s quadrature.
pub(crate) fn assemble(a: &OptimizeArgs, f: &Found, crawler: &Crawler) -> Result<OptimizeResult> {
    let o = f.optimum;
    let line = line_of(f.gait, crawler, a.period).map_err(Error::from)?;
    let eigen_line = line_of(f.eigen_gait, crawler, a.period).map_err(Error::from)?;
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
    Ok(OptimizeResult {
        command: "optimize",
        segments: a.segments,
        length: a.length(),
        p: a.p(),
        lengths: None,
        mus: None,
        ps: None,
        passive: None,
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
        moduli: f.moduli.to_vec(),
        phases: f.phases.to_vec(),
        phase_steps: o.phase_steps.clone(),
        start_results,
        coefficients: Coefficients::of(f.gait),
        eigen_gait_coefficients: Coefficients::of(f.eigen_gait),
    })
}
