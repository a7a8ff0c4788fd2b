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
use crate::{Error, Result};
use peristalsis_friction::PModel;
use peristalsis_optim::{FangProblem, OptimError};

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

/// The computation behind the subcommand: its typed result and the phases' table.
pub fn run(a: &FangArgs, src: Option<&Source>, _tables: bool) -> Result<Outcome<FangResult>> {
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
    let c = problem
        .compare(a.starts, a.seed)
        .map_err(|e| explain(e, src))?;
    let eigen_steps: Vec<f64> = c
        .eigen_phases
        .windows(2)
        .map(|w| peristalsis_optim::wrap_angle(w[1] - w[0]))
        .collect();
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
        eigen_direction: direction(&eigen_steps),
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
