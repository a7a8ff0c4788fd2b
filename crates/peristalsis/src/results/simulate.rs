//! The result of `peristalsis simulate`.

use super::{CommandResult, Direction};
use crate::args::{InterpolationArg, PValue};
use schemars::JsonSchema;
use serde::Serialize;

/// Which way the crests of an IPD wave `ε_n = ρ sin(2πt/T + nΔφ)` travel along the body.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum WaveDirection {
    /// Toward segment N (sin Δφ < 0).
    Right,
    /// Toward segment 1 (sin Δφ > 0).
    Left,
    /// Nowhere: sin Δφ = 0 or ρ = 0.
    Standing,
}

/// The N-segment crawler under a strain history (section 2.2, eqs. 11–12), integrated over the periods asked for.
///
/// The history is IPD peristalsis (`amplitude`, `phase_step`), per-segment harmonics
/// (`amplitudes`, `phases`, `means`) or a strain log (`gait_csv`); the result repeats the inputs
/// of the one given.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct SimulateResult {
    /// The command, `simulate`.
    #[schemars(extend("const" = "simulate"))]
    pub command: &'static str,
    /// Number of segments N.
    #[schemars(extend("x-unit" = "1"))]
    pub segments: usize,
    /// Reference length L of one segment (input `length`).
    ///
    /// For a heterogeneous body (inputs `lengths`, `mus`, `ps`, `passive`): the mean length
    /// Σ L_n / N; the per-segment values are in `lengths`.
    #[schemars(extend("x-unit" = "length"))]
    pub length: f64,
    /// Friction exponent p (input `p`; `"inf"` for p = ∞).
    ///
    /// For a heterogeneous body: the largest p_n of the actuated segments; the per-segment
    /// values are in `ps`.
    #[schemars(extend("x-unit" = "1"))]
    pub p: PValue,
    /// Reference lengths L_n, n = 1..N (input `lengths`).
    ///
    /// Heterogeneous bodies only (equal lengths, coefficients and exponents without a passive
    /// segment are the scalar crawler, reported by `length`, `p` and `mu` alone, `mu` then the
    /// common coefficient).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "length"))]
    pub lengths: Option<Vec<f64>>,
    /// Friction coefficients μ_n, n = 1..N (input `mus`, which replaces `mu`; `mu` on every
    /// segment when not given).
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub mus: Option<Vec<f64>>,
    /// Friction exponents p_n, n = 1..N (input `ps`, or `p` for every segment).
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub ps: Option<Vec<PValue>>,
    /// The passive segments' numbers (input `passive`; empty if none): their strain is
    /// identically 0 (`amplitude` drives the actuated segments only; an `amplitudes` or `means`
    /// entry other than 0 on a passive segment is refused).
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub passive: Option<Vec<usize>>,
    /// The strain log replayed, as given (input `gait-csv`).
    ///
    /// With a strain log only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gait_csv: Option<String>,
    /// Interpolation of the strain log (input `interpolation`, default `cubic`).
    ///
    /// With a strain log only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interpolation: Option<InterpolationArg>,
    /// Amplitude ρ of IPD peristalsis `ε_n = ρ sin(2πt/T + nΔφ)` (input `amplitude`).
    ///
    /// IPD peristalsis only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub amplitude: Option<f64>,
    /// Phase step Δφ between consecutive segments (input `phase-step`).
    ///
    /// IPD peristalsis only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "rad"))]
    pub phase_step: Option<f64>,
    /// Which way the strain wave's crests travel.
    ///
    /// IPD peristalsis only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub wave_direction: Option<WaveDirection>,
    /// Whether the body moves with the wave (`prograde`), against it (`retrograde`) or not at all (`none`).
    ///
    /// IPD peristalsis with a travelling wave only. `none` when the displacement per period is
    /// within the integrator's absolute tolerance `rtol·L·N·max|ε|` of zero, or no farther from
    /// zero than from the quadrature's value.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<Direction>,
    /// Per-segment amplitudes A_n of `ε_n = m_n + A_n sin(2πt/T + φ_n)` (input `amplitudes`).
    ///
    /// Per-segment harmonics only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub amplitudes: Option<Vec<f64>>,
    /// Per-segment phases φ_n (input `phases`).
    ///
    /// Per-segment harmonics only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "rad"))]
    pub phases: Option<Vec<f64>>,
    /// Per-segment mean strains m_n (input `means`).
    ///
    /// Per-segment harmonics with `means` given only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub means: Option<Vec<f64>>,
    /// Period T of the gait (input `period`).
    #[schemars(extend("x-unit" = "time"))]
    pub period: f64,
    /// Number of periods K simulated (input `periods`).
    #[schemars(extend("x-unit" = "1"))]
    pub periods: usize,
    /// Constant external force F_e on the body (input `force`).
    #[schemars(extend("x-unit" = "force"))]
    pub force: f64,
    /// Friction coefficient μ (input `mu`).
    #[schemars(extend("x-unit" = "force·time/length²"))]
    pub mu: f64,
    /// Relative tolerance of the ODE integrator (input `rtol`).
    #[schemars(extend("x-unit" = "1"))]
    pub rtol: f64,
    /// Displacement x0(K·T) − x0(0) of the left end over the K periods.
    #[schemars(extend("x-unit" = "length"))]
    pub displacement: f64,
    /// Displacement of the left end per period, by the ODE integrator (eq. 12).
    #[schemars(extend("x-unit" = "length"))]
    pub displacement_per_period: f64,
    /// Mean velocity, displacement_per_period / period.
    #[schemars(extend("x-unit" = "length/time"))]
    pub mean_velocity: f64,
    /// Accepted integrator steps over the periods simulated (one period when only the summary is asked for).
    #[schemars(extend("x-unit" = "1"))]
    pub steps_per_period: usize,
    /// Displacement per period by an independent adaptive quadrature of eq. (12): a check of the integrator.
    #[schemars(extend("x-unit" = "length"))]
    pub quadrature_displacement_per_period: f64,
}

impl CommandResult for SimulateResult {
    const COMMAND: &'static str = "simulate";
    const INPUTS: &'static [&'static str] = &[
        "segments",
        "length",
        "p",
        "lengths",
        "mus",
        "ps",
        "passive",
        "amplitude",
        "phase_step",
        "gait_csv",
        "interpolation",
        "period",
        "periods",
        "force",
        "mu",
        "rtol",
    ];
    const KEY: &'static [&'static str] = &[
        "displacement",
        "displacement_per_period",
        "mean_velocity",
        "quadrature_displacement_per_period",
        "wave_direction",
        "direction",
        "steps_per_period",
        "amplitudes",
        "phases",
        "means",
    ];
}
