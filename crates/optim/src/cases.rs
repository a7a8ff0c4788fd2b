//! The cost cases of [`crate::gait`] over any source of eigenpairs: `A = 0`, `B = 0`, and both
//! with the search over the harmonic `k` ([`solve_cases`], bounded by [`MAX_HARMONIC`]), the
//! combination `sa·A + sb·B` as one scaled cost matrix ([`combine`]), the unit-length scaling
//! ([`unit_scaling`]) and the gait of an eigenpair ([`gait_from`]). [`GaitProblem`](crate::GaitProblem) (homogeneous
//! crawler, dense or structured solver) and `BodyGaitProblem` ([`crate::body`], the compressed
//! pencil of a heterogeneous body) share them, so both follow the module docs of
//! [`crate::gait`] with the same arithmetic.

use crate::OptimError;
use crate::eigen::Eigenpair;
use crate::gait::{
    CostMatrix, GaitArrays, MAX_HARMONIC, OptimalGait, amplitudes_moduli_phases,
    ipd_fit_amplitudes_with, regression_from_sums,
};
use crate::kernel::Dispatch;
use crate::structured::Cost;
use std::f64::consts::TAU;

/// `sa·A + sb·B` as `scale·G(w')` or `scale·I`, `G(w') = D(0) + w' I` with `D(0)` at unit
/// friction coefficient, when the problem's dissipation is that of coefficient `mu`:
/// `cg·(μ D(0) + w I) + ci·I = (cg μ)·G((w + ci/cg)/μ)` (at `μ = 1` the same operations as
/// without it, as division and multiplication by 1 are exact).
pub(crate) fn combine(
    a: CostMatrix,
    b: CostMatrix,
    w: f64,
    sa: f64,
    sb: f64,
    mu: f64,
) -> Option<(Cost, f64)> {
    let coeff = |kind: CostMatrix, want: CostMatrix| if kind == want { 1.0 } else { 0.0 };
    let ci = sa * coeff(a, CostMatrix::Identity) + sb * coeff(b, CostMatrix::Identity);
    let cg = sa * coeff(a, CostMatrix::Dissipation) + sb * coeff(b, CostMatrix::Dissipation);
    if cg > 0.0 {
        Some((
            Cost::Dissipation {
                w: (w + ci / cg) / mu,
            },
            cg * mu,
        ))
    } else if ci > 0.0 {
        Some((Cost::Identity, ci))
    } else {
        None
    }
}

/// The cost at unit length and the eigenvalue and eigenvector factors of
/// `GaitProblem::unit_pencil` for the length `l`; `None` at `l = 1` or where the scaling leaves
/// the range of normal numbers.
pub(crate) fn unit_scaling(l: f64, cost: Cost) -> Option<(Cost, f64, f64)> {
    let (l2, l3) = (l * l, l * l * l);
    let scaled = match cost {
        Cost::Dissipation { w } => {
            let w1 = w / l3;
            (w1.is_finite() && l3.is_normal() && l2.is_normal())
                .then(|| (Cost::Dissipation { w: w1 }, 1.0 / l2, 1.0 / (l * l.sqrt())))
        }
        Cost::Identity => Some((Cost::Identity, l, 1.0)),
    };
    scaled.filter(|&(_, lf, vf)| l != 1.0 && lf.is_normal() && vf.is_normal())
}

/// Which cost matrix an eigenpair of [`solve_cases`] is asked for: `B` alone, `A` alone, or
/// `A + s·B` (`s = (2πk/T)²`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Term {
    B,
    A,
    Both(f64),
}

impl Term {
    /// `(sa, sb)` of `sa·A + sb·B`.
    pub(crate) fn weights(self) -> (f64, f64) {
        match self {
            Term::B => (0.0, 1.0),
            Term::A => (1.0, 0.0),
            Term::Both(s) => (1.0, s),
        }
    }
}

/// The top eigenpair, the harmonic `k*`, the harmonics examined `(k, Δ_k)` and `λ` of the k-th
/// cost matrix: the three cost cases of the module docs over any eigenpair of `(iV, M)`.
pub(crate) type Cases = (Eigenpair, usize, Vec<(usize, f64)>, f64);

/// The cost cases of the module docs (`A = 0`, `B = 0`, both with the search over `k`), with
/// the eigenpairs of `(iV, M)` from `eig` (`M` named by [`Term`]).
pub(crate) fn solve_cases(
    a: CostMatrix,
    b: CostMatrix,
    period: f64,
    cost: f64,
    eig: &mut dyn FnMut(Term) -> Result<Eigenpair, OptimError>,
) -> Result<Cases, OptimError> {
    let (t, c) = (period, cost);
    let (has_a, has_b) = (a != CostMatrix::Zero, b != CostMatrix::Zero);
    Ok(match (has_a, has_b) {
        (false, true) => {
            let e = eig(Term::B)?;
            // M_1 = (2π/T)² B: λ_M = λ_B (T/2π)², e_M = e_B (T/2π)... normalised below
            let lm = e.lambda * (t / TAU).powi(2);
            let d = TAU * lm * c / t;
            (e, 1, vec![(1, d)], lm)
        }
        (true, false) => {
            let e = eig(Term::A)?;
            let d = TAU * e.lambda * c / t;
            let lm = e.lambda;
            (e, 1, vec![(1, d)], lm)
        }
        (true, true) => {
            // bound from B alone
            let eb = eig(Term::B)?;
            let mut best: Option<(Eigenpair, usize, f64)> = None;
            let mut examined = Vec::new();
            let mut k = 1usize;
            loop {
                let bound = eb.lambda * c * t / (TAU * k as f64);
                if let Some((_, _, d)) = &best
                    && bound < *d
                {
                    break;
                }
                let s = (TAU * k as f64 / t).powi(2);
                let e = eig(Term::Both(s))?;
                let d = TAU * k as f64 * e.lambda * c / t;
                examined.push((k, d));
                if best.as_ref().is_none_or(|(_, _, bd)| d > *bd) {
                    best = Some((e, k, d));
                }
                k += 1;
                if k > MAX_HARMONIC {
                    let best = best.as_ref().map_or(0.0, |b| b.2);
                    return Err(OptimError::HarmonicSearch {
                        bound: eb.lambda * c * t / (TAU * best),
                        max: MAX_HARMONIC,
                    });
                }
            }
            let (e, k, _) = best.expect("at least one harmonic");
            let lm = e.lambda;
            (e, k, examined, lm)
        }
        (false, false) => return Err(OptimError::NoCost),
    })
}

/// The gait of an eigenpair of the k-th cost matrix (see the module docs), for period `T` and
/// cost `c`.
pub(crate) fn gait_from(
    period: f64,
    cost: f64,
    eigen: Eigenpair,
    harmonic: usize,
    lambda_m: f64,
    has_a: bool,
    examined: Vec<(usize, f64)>,
    dispatch: Dispatch,
) -> OptimalGait {
    let (t, c) = (period, cost);
    // e normalised with e^H M e = 1 where M is the k-th cost matrix: for A = 0 the
    // eigenvector of (iV, B) has e^H B e = 1, so e^H M e = (2π/T)²: rescale by T/2π.
    let norm = if has_a { 1.0 } else { t / TAU };
    let alpha = (2.0 * c / t).sqrt() * norm;
    let predicted = TAU * harmonic as f64 * lambda_m * c / t;
    // amplitudes and moduli (|z| without hypot's overflow guard: the amplitudes are O(√c),
    // far from overflow); the phases relative to segment 1, ϑ_n = arg(a_n conj(a_1)), by
    // the vectorised `atan2`, in one pass (`amplitudes_moduli_phases`), and their steps
    let GaitArrays {
        amplitudes,
        moduli,
        phases,
        steps: phase_steps,
        sums,
    } = amplitudes_moduli_phases(&eigen.vector, alpha, dispatch);
    let ipd = ipd_fit_amplitudes_with(
        &amplitudes,
        &moduli,
        regression_from_sums(moduli.len(), sums),
        dispatch,
    );
    OptimalGait {
        eigen,
        harmonic,
        amplitudes,
        moduli,
        phases,
        phase_steps,
        ipd,
        predicted_displacement: predicted,
        harmonics_examined: examined,
    }
}
