//! Optimal gaits of the N-segment crawler in the small-deformation regime (paper sections 2.2
//! "Optimal Control Problems" and 3.2).
//!
//! This crate owns the matrices of the linearised problem — `V = skw(∂v/∂ε|₀)`, the exact
//! dissipation `D(ε)` and `G = D(0) + w I` ([`matrices`]) — the generalized Hermitian
//! eigenproblem `iV e = λ B e` solved with faer through a Cholesky reduction ([`eigen`]), and
//! the optimal gaits built from its top eigenvector, with their predicted displacement and the
//! identical-phase-difference fit of Figure 6 ([`gait`]), the periodic crawler by Fourier modes
//! ([`periodic`]) and the O(N log N) structured solver of the finite crawler — circulant part
//! plus rank-2 edge correction, eigenvalues counted by inertia ([`structured`]), and the nonlinear
//! problem (29) at large deformations and under load, over gaits of K harmonics per segment
//! ([`nonlinear`]). The vectorised loops and FFTs run one of several kernels (portable, AVX2,
//! AVX-512), the best the CPU has unless one is forced ([`kernel`], `PERISTALSIS_KERNEL`). It
//! uses the dynamics crate for `v(ε)` and the weights, and knows nothing of files or the
//! terminal (the environment variable is read once, like a build setting). Heterogeneous bodies
//! (per-segment lengths, friction, exponents, passive segments) have their own matrices
//! ([`body_v_matrix`], [`body_g_matrix`], [`body_dissipation_matrix`]) and gaits restricted to
//! the actuated segments, solved densely ([`body`]).

pub mod body;
mod cases;
pub mod eigen;
pub mod fang;
pub mod gait;
pub mod kernel;
pub mod matrices;
pub mod nonlinear;
pub mod periodic;
pub mod structured;

pub use body::{BodyBand, BodyGait, BodyGaitProblem};
pub use eigen::{Eigenpair, largest_eigenpair};
pub use fang::{EigenSide, FangComparison, FangParts, FangProblem, FangStart};
pub use gait::{
    AUTO_THRESHOLD, CostMatrix, GaitProblem, IpdFit, OptimalGait, Solver, ipd_fit,
    ipd_fit_amplitudes, wrap_angle,
};
pub use kernel::{KERNEL_ENV, Kernel, with_kernel};
pub use matrices::{
    body_dissipation_matrix, body_g_matrix, body_v_matrix, dissipation_matrix, g_matrix, reflect,
    restrict, v_matrix,
};
pub use nonlinear::{
    BodyNonlinearOptimum, BodyNonlinearProblem, Evaluation, HarmonicGait, NonlinearOptimum,
    NonlinearProblem, SolveOptions, StartReport,
};
pub use periodic::{
    PeriodicOptimum, continuum_limit, optimal_wavenumber, periodic_optimum, periodic_optimum_with,
    u_matrices, wavenumber_formula,
};
pub use structured::{Cost, StructuredPencil};

use peristalsis_dynamics::DynamicsError;
use peristalsis_friction::FrictionError;

/// Errors of the optim crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimError {
    #[error("{name} = {value:?} is not allowed: {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// `p = 1`: `V = 0`.
    #[error(
        "p = 1: V = 0, so no gait moves the crawler at leading order in the strain (the friction is neutral); choose p ≠ 1"
    )]
    NoMotion,
    #[error("the cost has no term: a and b cannot both be zero")]
    NoCost,
    /// The Cholesky factorisation of a cost matrix failed.
    #[error(
        "the cost matrix {matrix} is not positive definite (Cholesky failed at pivot {pivot}); with b = dissipation keep w ≥ 0, and do not combine a = zero with b = zero"
    )]
    NotPositiveDefinite { matrix: &'static str, pivot: usize },
    /// The largest eigenvalue is (numerically) repeated beyond the ± pair.
    #[error(
        "the largest-modulus eigenspace of (iV, B) is more than one-dimensional (λ₁ = {lambda}, λ₂ = {second}): the optimal gait is not unique and the single-harmonic theorem's hypothesis fails"
    )]
    DegenerateEigenspace { lambda: f64, second: f64 },
    /// The search over harmonics of the case A, B ≠ 0 did not end by
    /// [`gait::MAX_HARMONIC`]: its stopping bound (module docs of [`gait`]) stays above the
    /// best displacement found up to harmonic `bound`.
    #[error(
        "the optimal harmonic may lie beyond k = {max}: the bound λ_B·c·T/(2πk) on the displacement of harmonic k stays above the best one found up to k ≈ {bound:.3e}, so the search did not end (the rate cost B is small against the amplitude cost A; harmonic k costs A + (2πk/T)²·B: raise w, lower the period, or weigh b more)"
    )]
    HarmonicSearch { bound: f64, max: usize },
    #[error("{0}")]
    EigenSolver(String),
    #[error("{what} overflow")]
    Overflow { what: &'static str },
    /// The nonlinear optimiser (module [`nonlinear`]) stopped before its tolerance.
    #[error(
        "the optimizer did not converge: {what}, {iterations} iterations, relative projected gradient {gradient:.3e}, constraint violation |D − c|/c = {constraint:.3e}"
    )]
    NotConverged {
        what: String,
        iterations: usize,
        gradient: f64,
        constraint: f64,
    },
    /// No admissible gait reached the requested cost.
    #[error("cost c = {cost} is not reached by an admissible gait: {detail} is {reached:.6e}")]
    CostUnreachable {
        cost: f64,
        reached: f64,
        detail: &'static str,
    },
    /// A kernel was forced ([`kernel`]) that this CPU cannot run.
    #[error(
        "{by} forces the {kernel} kernel, which this CPU cannot run (it needs {needs}); kernels this CPU runs: auto, {available}"
    )]
    UnsupportedKernel {
        kernel: Kernel,
        by: &'static str,
        needs: &'static str,
        available: String,
    },
    /// [`KERNEL_ENV`] names no kernel.
    #[error(
        "PERISTALSIS_KERNEL = {given:?} is not a kernel: allowed are auto, portable, avx2, avx512"
    )]
    UnknownKernel { given: String },
    /// A body gait needs at least two actuated segments (`V` on one segment is 0).
    #[error(
        "the body has {actuated} actuated segment(s) of {segments}: an optimal gait needs at least two actuated (non-passive) segments, as V = 0 on a single one"
    )]
    TooFewActuated { actuated: usize, segments: usize },
    /// An actuated segment at `p = ∞` in the small-deformation theory.
    #[error(
        "ps: actuated segment {segment} has p = inf, but the small-deformation theory needs a finite p on every actuated segment (V grows like p − 1); use a large finite p, or make the segment passive"
    )]
    InfiniteSegmentExponent { segment: usize },
    /// The structured solver was requested for a heterogeneous body.
    #[error(
        "the structured solver needs a homogeneous body (equal lengths, friction coefficients and exponents, no passive segment), but {reason}; use the dense solver (or auto, which chooses it for such bodies)"
    )]
    StructuredNeedsHomogeneousBody { reason: String },
    /// A function of homogeneous crawlers was given a heterogeneous one.
    #[error("{what} does not apply to a heterogeneous body: use {instead}")]
    HeterogeneousBody {
        what: &'static str,
        instead: &'static str,
    },
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    #[error(transparent)]
    Friction(#[from] FrictionError),
}

/// Pseudo-random numbers in `[0, 1)` for the unit tests (xorshift64, 53-bit mantissas): the
/// same sequence for a seed on every machine.
#[cfg(test)]
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
