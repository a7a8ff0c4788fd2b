//! Dynamics of 1D crawlers: the body velocity from prescribed strains under the p-friction law,
//! its integration in time, and the paper's closed forms (sections 2.1, 2.2 and 3.1).
//!
//! This crate owns *how the body moves*: eq. (5) for the continuous crawler
//! ([`continuous::ContinuousCrawler`]), eq. (11)–(12) for the N-segment crawler
//! ([`discrete::Crawler`], [`discrete::simulate`]) — for heterogeneous bodies too (per-segment
//! lengths, friction and exponents, passive segments: [`body::Body`], `Crawler::with_body`) —
//! and the closed forms of section 3.1
//! ([`closed_form`]) kept apart from the numerical path so that each checks the other. It
//! builds on `peristalsis-friction` (weights) and `peristalsis-kinematics` (strains) and knows
//! nothing of files, TOML or the terminal.

pub mod body;
pub mod closed_form;
pub mod continuous;
pub mod discrete;
pub mod grip;
pub mod quadrature;

pub use body::{Body, PerSegment};
pub use continuous::{ContinuousCrawler, WaveTrajectory};
pub use discrete::{
    Crawler, LoadLine, SimulationOptions, Trajectory, Workspace, integrate, load_line,
    period_displacement, simulate,
};
pub use grip::{GripSchedule, exact_period_displacement};

use peristalsis_friction::FrictionError;
use peristalsis_kinematics::KinematicsError;

/// Errors of the dynamics crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    #[error(transparent)]
    Friction(#[from] FrictionError),
    #[error(transparent)]
    Kinematics(#[from] KinematicsError),
    #[error("{name} = {value:?} is not allowed: {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error("strain vector has {got} entries, the crawler has {expected} segments")]
    LengthMismatch { got: usize, expected: usize },
    /// `p = ∞` and no part of the body is contracted: nothing resists the external force.
    #[error(
        "free slip: with p = ∞ no part of the body is contracted, so the external force F = {force} meets no friction and the velocity is unbounded"
    )]
    FreeSlip { force: f64 },
    /// `p = ∞` with a minimum of the strain that is not quadratic: the limit measure is not the
    /// Laplace one.
    #[error(
        "p = ∞: the strain minimum at X = {position} (t = {time}) is degenerate (h'' = 0); the free-slip/perfect-grip limit is not defined by this model there"
    )]
    DegenerateMinimum { position: f64, time: f64 },
    #[error("adaptive quadrature did not converge on [{a}, {b}] (maximum bisection depth reached)")]
    QuadratureNotConverged { a: f64, b: f64 },
    /// A per-segment parameter of a [`Body`] is out of range (`segment` is 1-based).
    #[error("{name}: segment {segment} has {value:?}, which is not allowed: {allowed}")]
    InvalidSegmentParameter {
        name: &'static str,
        segment: usize,
        value: f64,
        allowed: &'static str,
    },
    /// A per-segment list of a [`Body`] has the wrong number of values.
    #[error(
        "{name} has {got} values for a body of {expected} segments: give one value for all segments or exactly one per segment"
    )]
    SegmentCount {
        name: &'static str,
        got: usize,
        expected: usize,
    },
    #[error(
        "passive segment {segment} does not exist: segments are numbered 1 to {segments} (1 is the left end)"
    )]
    PassiveOutOfRange { segment: usize, segments: usize },
    #[error("passive segment {segment} is listed more than once")]
    PassiveRepeated { segment: usize },
    /// Some actuated segments at `p = ∞`, others at a finite `p` (see [`body`]).
    #[error(
        "ps: actuated segment {infinite} has p = inf and actuated segment {finite} has p = {p}; mixing the free-slip/perfect-grip limit with finite exponents is a different limit that this model does not implement: give every actuated segment p = inf, or use a large finite p (e.g. 1e4) instead of inf"
    )]
    MixedGripLimit {
        infinite: usize,
        finite: usize,
        p: f64,
    },
    /// A strain history deforms a passive segment.
    #[error(
        "passive segment {segment} must not deform, but the strain history gives it ε = {strain}{} {}; a passive segment needs ε ≡ 0 (give it zero amplitude and zero mean)",
        rate.map(|r| format!(", ε̇ = {r}")).unwrap_or_default(),
        time.map(|t| format!("at t = {t}")).unwrap_or_else(|| "in the strain vector given".into())
    )]
    PassiveStrain {
        segment: usize,
        time: Option<f64>,
        strain: f64,
        rate: Option<f64>,
    },
    #[error("non-finite {what} at {at}")]
    NonFinite { what: &'static str, at: f64 },
    #[error("ODE integrator failed: {0}")]
    Integrator(String),
}

pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), DynamicsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(DynamicsError::InvalidParameter {
            name,
            value,
            allowed: "a finite number > 0",
        })
    }
}
