//! `optimize` for a heterogeneous body (issue 20): problem (29) of
//! `peristalsis_optim::BodyNonlinearProblem` (eqs. 11, 12 and 28 for per-segment `L_n`, `μ_n`,
//! `p_n`, on the actuated segments' coefficients) in the result shape of the scalar crawler,
//! with the body's values added (`lengths`, `mus`, `ps`, `passive`).
//!
//! # The cost's unit
//!
//! Without body options the cost is the friction power at `μ = 1` plus the control term
//! (`mu` only scales the load: eq. 11's `q = 1/(μ L W)`). A body's coefficients enter the
//! friction power `ε̇·D(ε)ε̇` segment by segment, so the cost is measured in units of `mu`:
//! `c = ∫ ε̇·(D_μ(ε)/μ + wI) ε̇ dt` with `D_μ` the body's friction power at the coefficients
//! `μ_n` (`mus`, default `mu` on every segment) and `μ` the option `mu`. The problem is solved for
//! the coefficients `μ_n/μ` and the force `F/μ`: eq. (11) depends on the coefficients through
//! their ratios only, and `q` scales as `1/μ`, so `Δx0` and the gait are the body's, and
//! `D_{μ/μ}` is the cost above. With `μ_n = μ` on every segment this is the scalar crawler's
//! cost (continuously: such a body without a passive segment *is* the scalar crawler, resolved
//! to its options); equal coefficients `μ_n = m ≠ μ` make a uniform body whose cost carries
//! `m/μ` (at `(w, c)` it is the scalar crawler at `(wμ/m, cμ/m)`, its cost `m/μ` times).
//!
//! # What differs from the scalar crawler
//!
//! The unknowns are the actuated segments' coefficients; a passive segment's rows of
//! `coefficients` and `eigen_gait_coefficients` are 0 (so `load-curve --coefficients-json`,
//! `simulate` and `animate` read them as any other gait), as are its moduli and phases. The
//! phase steps and the IPD fit run over consecutive actuated segments (as `gait`'s for a body).
//! The starts are the scalar crawler's, begun from the body's small-deformation eigen gait
//! (`optim::BodyGaitProblem`, `A = 0`, `B = D(0)/μ + wI`), which, rescaled to the same cost, is
//! also the comparison of `gain`. `check_displacement` re-evaluates the optimum with the body's
//! crawler (`Crawler::with_body`, the true `μ_n` and `F`), an independent check of the scaling.

use super::{Found, assemble, check_work, solve_options};
use crate::args::OptimizeArgs;
use crate::results::OptimizeResult;
use crate::scenario::{Source, describe};
use crate::{Error, Result};
use peristalsis_dynamics::{Body, Crawler};
use peristalsis_optim::{BodyNonlinearProblem, OptimError};

/// The option a body's exponents came from.
fn p_key(a: &OptimizeArgs) -> &'static str {
    if a.ps.is_empty() { "p" } else { "ps" }
}

/// A library error of the body problem, blamed on the option it comes from.
fn explain(e: OptimError, a: &OptimizeArgs, body: &Body, src: Option<&Source>) -> Error {
    match &e {
        OptimError::NoMotion => Error::invalid(
            src,
            p_key(a),
            "every actuated segment has p = 1: the friction is neutral and no gait moves the body (V = 0); choose p ≠ 1 on some actuated segment",
        ),
        OptimError::InfiniteSegmentExponent { .. } | OptimError::Overflow { .. } => {
            Error::invalid(src, p_key(a), format!("{e}"))
        }
        OptimError::TooFewActuated { .. } => {
            let key = if body.has_passive() {
                "passive"
            } else {
                "segments"
            };
            Error::invalid(src, key, format!("{e}"))
        }
        _ => super::explain(e, src),
    }
}

/// `optimize` for a heterogeneous body (module docs); `a` holds its mean length and
/// representative exponent as `length` and `p`.
pub(super) fn run(a: &OptimizeArgs, body: Body, src: Option<&Source>) -> Result<OptimizeResult> {
    if !(a.mu.is_finite() && a.mu > 0.0) {
        return Err(Error::invalid(
            src,
            "mu",
            format!(
                "mu = {} is not allowed: a finite number > 0 (for a body, the unit of the friction power in the cost)",
                a.mu
            ),
        ));
    }
    check_work(a, src)?;
    let n = body.segments();
    // the coefficients relative to mu (module docs: the cost in units of mu), the force too
    let scaled = if a.mu == 1.0 {
        body.clone()
    } else {
        let mus: Vec<f64> = body.mus().iter().map(|m| m / a.mu).collect();
        // mu is the cost's unit: coefficients far from it scale the friction power out of f64
        let (lo, hi) = mus
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(l, h), &m| (l.min(m), h.max(m)));
        let max = crate::body::MAX_RATIO;
        if !(lo >= 1.0 / max && hi <= max) {
            return Err(Error::invalid(
                src,
                "mu",
                format!(
                    "mu = {:?} is not allowed with these coefficients: for a body mu is the unit of the friction power in the cost, and μ_n/mu ranges from {lo:.3e} to {hi:.3e}; at most {max:e} either way is allowed",
                    a.mu
                ),
            ));
        }
        let ps: Vec<f64> = body.exponents().iter().map(|e| e.p()).collect();
        Body::new(
            n,
            body.lengths().to_vec(),
            mus,
            ps,
            &body.passive_segments(),
        )
        .map_err(|e| {
            Error::invalid_at(
                format!("{} (the coefficients relative to mu)", describe(src, "mu")),
                "mu",
                e,
            )
        })?
    };
    let problem =
        BodyNonlinearProblem::new(scaled, a.w, a.period, a.harmonics, a.force / a.mu, a.margin)
            .map_err(|e| explain(e, a, &body, src))?;
    let o = problem
        .solve(a.cost, &solve_options(a))
        .map_err(|e| explain(e, a, &body, src))?;
    let crawler = Crawler::with_body(body.clone());
    let found = Found {
        optimum: &o.optimum,
        gait: &o.gait,
        eigen_gait: &o.eigen_gait,
        moduli: &o.moduli,
        phases: &o.phases,
    };
    let mut result = assemble(a, &found, &crawler)?;
    let (lengths, mus, ps, passive) = crate::body::arrays(&body);
    result.lengths = Some(lengths);
    result.mus = Some(mus);
    result.ps = Some(ps);
    result.passive = Some(passive);
    Ok(result)
}
