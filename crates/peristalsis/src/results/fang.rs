//! The result of `peristalsis fang`.

use super::{CommandResult, Direction};
use crate::args::PValue;
use schemars::JsonSchema;
use serde::Serialize;

/// Fang et al.'s harmonic gaits `a sin(2πt/T + η_n)` with optimised phases against the eigen gait at the same cost (section 4.1, eqs. 43–49).
///
/// Both gaits move the body to the right; speeds are the average velocities u_s of eq. (44).
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct FangResult {
    /// The command, `fang`.
    #[schemars(extend("const" = "fang"))]
    pub command: &'static str,
    /// Number of segments N (input `segments`).
    #[schemars(extend("x-unit" = "1"))]
    pub segments: usize,
    /// Reference length L of one segment (input `length`).
    #[schemars(extend("x-unit" = "length"))]
    pub length: f64,
    /// Friction exponent p (input `p`).
    #[schemars(extend("x-unit" = "1"))]
    pub p: PValue,
    /// Strain amplitude a of every segment (input `amplitude`).
    #[schemars(extend("x-unit" = "1"))]
    pub amplitude: f64,
    /// Period T (input `period`).
    #[schemars(extend("x-unit" = "time"))]
    pub period: f64,
    /// The cost both gaits have, `c* = (2N/T)(aπ)²` (∫ ε̇·ε̇ dt over a period).
    #[schemars(extend("x-unit" = "1/time"))]
    pub cost: f64,
    /// Speed u_s of the best Fang gait.
    #[schemars(extend("x-unit" = "length/time"))]
    pub fang_speed: f64,
    /// Speed u_s of the eigen gait at the same cost.
    #[schemars(extend("x-unit" = "length/time"))]
    pub eigen_speed: f64,
    /// eigen_speed / fang_speed: how much faster the eigen gait is.
    #[schemars(extend("x-unit" = "1"))]
    pub gain: f64,
    /// Linearised speed of the best Fang gait (eq. 46).
    #[schemars(extend("x-unit" = "length/time"))]
    pub fang_linear_speed: f64,
    /// Linearised speed of the eigen gait (eq. 46).
    #[schemars(extend("x-unit" = "length/time"))]
    pub eigen_linear_speed: f64,
    /// Largest eigenvalue λ of `iV e = λ e` (the identity cost).
    #[schemars(extend("x-unit" = "length"))]
    pub eigenvalue: f64,
    /// Whether the best Fang gait's wave travels with the body (`prograde`) or against it (`retrograde`).
    pub fang_direction: Direction,
    /// The same for the eigen gait.
    pub eigen_direction: Direction,
    /// The direction both gaits move the body: always `right`.
    #[schemars(extend("const" = "right"))]
    pub motion: &'static str,
    /// Phase differences η_{n+1} − η_n of the best Fang gait in (−π, π], N − 1 of them.
    #[schemars(extend("x-unit" = "rad"))]
    pub phase_differences: Vec<f64>,
    /// max_n |p_n − p_{N−n}| over the phase differences p_n (eq. 47): 0 for the symmetric optimum.
    #[schemars(extend("x-unit" = "rad"))]
    pub symmetry_error: f64,
    /// Number of random starts of the optimiser (input `starts`).
    #[schemars(extend("x-unit" = "1"))]
    pub starts: usize,
    /// Starts whose final speed is within 1e-9 (relative) of the best.
    #[schemars(extend("x-unit" = "1"))]
    pub starts_at_best: usize,
    /// ‖∇u_s‖ / u_s at the best start: the optimiser's convergence.
    #[schemars(extend("x-unit" = "1"))]
    pub relative_gradient: f64,
    /// |u_s(M) − u_s(2M)| / |u_s(2M)| for the best Fang gait: the time quadrature's accuracy.
    #[schemars(extend("x-unit" = "1"))]
    pub quadrature_check: f64,
    /// Moduli of the eigen gait, n = 1..N.
    #[schemars(extend("x-unit" = "1"))]
    pub eigen_moduli: Vec<f64>,
    /// Phases of the eigen gait, n = 1..N.
    #[schemars(extend("x-unit" = "rad"))]
    pub eigen_phases: Vec<f64>,
    /// Phases η_n of the best Fang gait, n = 1..N.
    #[schemars(extend("x-unit" = "rad"))]
    pub fang_phases: Vec<f64>,
}

impl CommandResult for FangResult {
    const COMMAND: &'static str = "fang";
    const INPUTS: &'static [&'static str] =
        &["segments", "length", "p", "amplitude", "period", "starts"];
    const KEY: &'static [&'static str] = &[
        "cost",
        "fang_speed",
        "eigen_speed",
        "gain",
        "fang_linear_speed",
        "eigen_linear_speed",
        "fang_direction",
        "eigen_direction",
        "starts_at_best",
        "relative_gradient",
        "symmetry_error",
        "quadrature_check",
        "phase_differences",
    ];
}
