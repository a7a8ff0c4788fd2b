//! `peristalsis fang`: Fang et al.'s optimal harmonic phases against the eigen gait (§4.1).
//!
//! ```
//! use peristalsis::scenario::{Scenario, Source};
//!
//! let src = Source::inline(
//!     "command = \"fang\"\nsegments = 8\nlength = 1.0\np = 100\namplitude = 0.0009765625\nperiod = 6.283185307179586\nstarts = 2\n",
//! );
//! let Scenario::Fang(args) = Scenario::parse(&src)? else { unreachable!() };
//! let r = peristalsis::fang::run(&args, Some(&src), false)?.result;
//! // at the same cost the eigen gait is at least as fast as the best harmonic gait (§4.1)
//! assert!(r.gain >= 1.0 - 1e-9, "gain {}", r.gain);
//! assert_eq!(r.phase_differences.len(), 7);
//! // the optimiser converged: its relative gradient is small
//! assert!(r.relative_gradient < 1e-6, "{}", r.relative_gradient);
//! # Ok::<(), peristalsis::Error>(())
//! ```

use crate::args::FangArgs;
use crate::limits::Need;
use crate::output::{Computed, Outcome, Table, columns};
use crate::results::{Direction, FangResult};
use crate::scenario::{Source, describe};
use crate::want::Want;
use crate::{Error, Result};
use peristalsis_friction::PModel;
use peristalsis_optim::{EigenSide, FangParts, FangProblem, OptimError};

/// [`direction`] of the wrapped steps between consecutive `phases` (the eigen gait's).
fn phases_direction(phases: &[f64]) -> Direction {
    let steps: Vec<f64> = phases
        .windows(2)
        .map(|w| peristalsis_optim::wrap_angle(w[1] - w[0]))
        .collect();
    direction(&steps)
}

/// The result of the eigen gait alone: the multi-start's fields NaN, empty or a placeholder
/// (removed by [`compute_for`]).
fn eigen_only(a: &FangArgs, e: EigenSide) -> Outcome<FangResult> {
    let result = FangResult {
        command: "fang",
        segments: a.segments,
        length: a.length,
        p: a.p,
        amplitude: a.amplitude,
        period: a.period,
        cost: e.cost,
        fang_speed: f64::NAN,
        eigen_speed: e.speed.abs(),
        gain: f64::NAN,
        fang_linear_speed: f64::NAN,
        eigen_linear_speed: e.linear_speed,
        eigenvalue: e.eigenvalue,
        fang_direction: Direction::Prograde,
        eigen_direction: phases_direction(&e.phases),
        motion: "right",
        phase_differences: vec![],
        symmetry_error: f64::NAN,
        starts: a.starts,
        starts_at_best: 0,
        relative_gradient: f64::NAN,
        quadrature_check: f64::NAN,
        eigen_moduli: e.moduli,
        eigen_phases: e.phases,
        fang_phases: vec![],
    };
    Outcome {
        result,
        tables: vec![],
        files: vec![],
        warnings: vec![],
    }
}

fn explain(e: OptimError, src: Option<&Source>) -> Error {
    match &e {
        OptimError::InvalidParameter { name, .. } => Error::invalid(src, name, e),
        OptimError::NoMotion => Error::invalid(src, "p", e),
        _ => Error::from(e),
    }
}

/// `prograde` if the body (moving right) moves with the wave, `retrograde` against it: the
/// crests of `sin(ωt + η_n)` move toward lower n when the phase steps are positive.
pub fn direction(steps: &[f64]) -> Direction {
    let s: f64 = steps.iter().map(|x| x.sin()).sum();
    if s > 0.0 {
        Direction::Retrograde
    } else {
        Direction::Prograde
    }
}

/// The caps on the work (segments, starts; stated in `--help`) and the memory: the dense eigen
/// gait and the optimiser's matrices, O(N²), and the starts' phases.
pub fn needs(a: &FangArgs, src: Option<&Source>) -> Result<Need> {
    use crate::limits::{FANG_MAX_SEGMENTS, FANG_MAX_STARTS, FANG_PER_ENTRY, PER_ROW, cap};
    cap(
        &describe(src, "segments"),
        "segments",
        a.segments,
        FANG_MAX_SEGMENTS,
        "each start optimises N − 1 phases at O(N³) (12 s per start at N = 400)",
    )?;
    cap(
        &describe(src, "starts"),
        "starts",
        a.starts,
        FANG_MAX_STARTS,
        "every start is a full optimisation (about 25 ms at N = 25, 12 s at N = 400)",
    )?;
    let n = a.segments as f64;
    Ok(Need::new()
        .add(
            describe(src, "segments"),
            format!("segments = {}", a.segments),
            "the eigen gait and the optimiser's O(N²) matrices",
            n * n * FANG_PER_ENTRY,
        )
        .add(
            describe(src, "starts"),
            format!("starts = {}", a.starts),
            "the phases of every start",
            a.starts as f64 * n * PER_ROW,
        ))
}

/// The computation behind the subcommand: its JSON summary and its CSV table.
pub fn compute(a: &FangArgs, src: Option<&Source>, tables: bool) -> Result<Computed> {
    run(a, src, tables)?.into_computed()
}

/// The outputs of the eigen gait alone (and the inputs): a selection within them skips the
/// multi-start optimisation.
const EIGEN_SIDE: [&str; 15] = [
    "command",
    "segments",
    "length",
    "p",
    "amplitude",
    "period",
    "starts",
    "motion",
    "cost",
    "eigenvalue",
    "eigen_linear_speed",
    "eigen_speed",
    "eigen_direction",
    "eigen_moduli",
    "eigen_phases",
];
/// The outputs of the multi-start optimisation, absent from a summary that skipped it.
const MULTISTART: [&str; 10] = [
    "fang_speed",
    "gain",
    "fang_linear_speed",
    "fang_direction",
    "phase_differences",
    "symmetry_error",
    "starts_at_best",
    "relative_gradient",
    "quadrature_check",
    "fang_phases",
];

/// [`compute`] of the outputs `want` names (a sweep's `[sweep] outputs`): outputs of the eigen
/// gait alone (`eigenvalue`, `eigen_speed`, `eigen_linear_speed`, `eigen_moduli`,
/// `eigen_phases`, `cost`) skip the multi-start optimisation; the best gait's quadrature check
/// runs only for `quadrature_check`, the eigen gait's exact speed only for `eigen_speed` or
/// `gain`. The outputs skipped are absent from the summary; every output computed has the bits
/// of [`compute`]'s.
pub fn compute_for(
    a: &FangArgs,
    src: Option<&Source>,
    tables: bool,
    want: &Want,
) -> Result<Computed> {
    let parts = FangParts {
        quadrature_check: tables || want.wants("quadrature_check"),
        eigen_speed: tables || want.any(&["eigen_speed", "gain"]),
    };
    let multistart = tables || !want.within(&EIGEN_SIDE);
    let mut c = run_for(a, src, multistart, parts)?.into_computed()?;
    let mut skipped: Vec<&str> = Vec::new();
    if !multistart {
        skipped.extend(MULTISTART);
    }
    if !parts.quadrature_check {
        skipped.push("quadrature_check");
    }
    if !parts.eigen_speed {
        skipped.extend(["eigen_speed", "gain"]);
    }
    for key in skipped {
        c.summary.remove(key);
    }
    Ok(c)
}

/// The computation behind the subcommand: its typed result and the phases' table.
pub fn run(a: &FangArgs, src: Option<&Source>, _tables: bool) -> Result<Outcome<FangResult>> {
    run_for(a, src, true, FangParts::default())
}

/// [`run`] with the parts `parts` leaves out, and without the multi-start optimisation unless
/// `multistart` (the fields of a part skipped are NaN, empty or a placeholder: [`compute_for`]
/// removes them).
fn run_for(
    a: &FangArgs,
    src: Option<&Source>,
    multistart: bool,
    parts: FangParts,
) -> Result<Outcome<FangResult>> {
    let friction = PModel::new(a.p.0).map_err(|e| Error::invalid(src, "p", e))?;
    if a.starts == 0 {
        return Err(Error::invalid(
            src,
            "starts",
            "starts = 0 is not allowed: at least 1 start",
        ));
    }
    needs(a, src)?.check()?;
    let problem = FangProblem::new(a.segments, a.length, friction, a.amplitude, a.period)
        .map_err(|e| explain(e, src))?;
    #[cfg(test)]
    {
        let bump = |c: &'static std::thread::LocalKey<std::cell::Cell<usize>>, on: bool| {
            c.with(|c| c.set(c.get() + usize::from(on)))
        };
        bump(&counters::MULTISTARTS, multistart);
        bump(
            &counters::QUADRATURE_CHECKS,
            multistart && parts.quadrature_check,
        );
        bump(&counters::EIGEN_SPEEDS, parts.eigen_speed);
    }
    if !multistart {
        let e = problem
            .eigen_side(parts.eigen_speed)
            .map_err(|e| explain(e, src))?;
        return Ok(eigen_only(a, e));
    }
    let c = problem
        .compare_parts(a.starts, a.seed, parts)
        .map_err(|e| explain(e, src))?;
    let result = FangResult {
        command: "fang",
        segments: a.segments,
        length: a.length,
        p: a.p,
        amplitude: a.amplitude,
        period: a.period,
        cost: c.cost,
        fang_speed: c.best.speed.abs(),
        eigen_speed: c.eigen_speed.abs(),
        gain: c.eigen_speed / c.best.speed,
        fang_linear_speed: c.best.linear_speed,
        eigen_linear_speed: c.eigen_linear_speed,
        eigenvalue: c.eigenvalue,
        fang_direction: direction(&c.phase_differences),
        eigen_direction: phases_direction(&c.eigen_phases),
        motion: "right",
        phase_differences: c.phase_differences.clone(),
        symmetry_error: c.symmetry_error,
        starts: a.starts,
        starts_at_best: c.starts_at_best,
        relative_gradient: c.best.relative_gradient,
        quadrature_check: c.quadrature_check,
        eigen_moduli: c.eigen_moduli.clone(),
        eigen_phases: c.eigen_phases.clone(),
        fang_phases: c.best.phases.clone(),
    };
    let n = a.segments;
    let table = Table {
        header: columns(&["segment", "fang_phase", "eigen_modulus", "eigen_phase"]),
        rows: (0..n)
            .map(|i| {
                vec![
                    (i + 1) as f64,
                    c.best.phases[i],
                    c.eigen_moduli[i],
                    c.eigen_phases[i],
                ]
            })
            .collect(),
    };
    Ok(Outcome {
        result,
        tables: vec![("phases.csv", table)],
        files: vec![],
        warnings: vec![],
    })
}

/// How often the parts a selection of outputs may skip ran on this thread (tests only).
#[cfg(test)]
pub(crate) mod counters {
    use std::cell::Cell;
    thread_local! {
        pub(crate) static MULTISTARTS: Cell<usize> = const { Cell::new(0) };
        pub(crate) static QUADRATURE_CHECKS: Cell<usize> = const { Cell::new(0) };
        pub(crate) static EIGEN_SPEEDS: Cell<usize> = const { Cell::new(0) };
    }
}
