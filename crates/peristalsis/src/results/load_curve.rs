//! The result of `peristalsis load-curve`.

use super::CommandResult;
use crate::args::{InterpolationArg, PValue};
use schemars::JsonSchema;
use serde::Serialize;

/// The displacement per period of a gait against a constant external force, a line `Δx0(F) = free_displacement + compliance·F` (eq. 12), and its stall force.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct LoadCurveResult {
    /// The command, `load-curve`.
    #[schemars(extend("const" = "load-curve"))]
    pub command: &'static str,
    /// Number of segments N of the gait.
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
    /// identically 0 (`amplitude` drives the actuated segments only; a strain log or a
    /// coefficients file that strains a passive segment is refused).
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub passive: Option<Vec<usize>>,
    /// Friction coefficient μ (input `mu`).
    #[schemars(extend("x-unit" = "force·time/length²"))]
    pub mu: f64,
    /// Peristalsis amplitude ρ of the IPD gait ε_n = ρ sin(2πt/T + nΔφ) (input `amplitude`).
    ///
    /// With an IPD gait only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub amplitude: Option<f64>,
    /// Phase step Δφ of the IPD gait (input `phase-step`).
    ///
    /// With an IPD gait only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "rad"))]
    pub phase_step: Option<f64>,
    /// The strain log of the gait, as given (input `gait-csv`).
    ///
    /// With a strain log only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gait_csv: Option<String>,
    /// Interpolation of the strain log (input `interpolation`, default `cubic`).
    ///
    /// With a strain log only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interpolation: Option<InterpolationArg>,
    /// The coefficients file of the gait, as given (input `coefficients-json`).
    ///
    /// With a coefficients file only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coefficients_json: Option<String>,
    /// Whether the gait is the file's rescaled eigen gait (`eigen_gait_coefficients`, input
    /// `eigen-gait`) rather than its optimum (`coefficients`).
    ///
    /// With a coefficients file only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eigen_gait: Option<bool>,
    /// Period T of the gait (input `period`, or the coefficients file's).
    #[schemars(extend("x-unit" = "time"))]
    pub period: f64,
    /// Displacement per period without load, ∫ v·ε̇ dt.
    #[schemars(extend("x-unit" = "length"))]
    pub free_displacement: f64,
    /// The same: the key every command shares, here without load.
    #[schemars(extend("x-unit" = "length"))]
    pub displacement_per_period: f64,
    /// Displacement per period per unit force, ∫ q dt.
    #[schemars(extend("x-unit" = "length/force"))]
    pub compliance: f64,
    /// The force at which the gait stops, −free_displacement/compliance.
    #[schemars(extend("x-unit" = "force"))]
    pub stall_force: f64,
    /// Smallest force of the curve (input `force-min`, default min(0, 1.25·stall_force)).
    #[schemars(extend("x-unit" = "force"))]
    pub force_min: f64,
    /// Largest force of the curve (input `force-max`, default max(0, 1.25·stall_force)).
    #[schemars(extend("x-unit" = "force"))]
    pub force_max: f64,
    /// Number of forces on the curve (input `points`).
    #[schemars(extend("x-unit" = "1"))]
    pub points: usize,
    /// Largest difference between the line and an independent quadrature of eq. (12) at force_min and force_max, relative to the largest |displacement|.
    #[schemars(extend("x-unit" = "1"))]
    pub linearity_check: f64,
    /// The forces, evenly spaced from force_min to force_max.
    #[schemars(extend("x-unit" = "force"))]
    pub forces: Vec<f64>,
    /// Displacement per period at each force.
    #[schemars(extend("x-unit" = "length"))]
    pub displacements_per_period: Vec<f64>,
}

impl CommandResult for LoadCurveResult {
    const COMMAND: &'static str = "load-curve";
    const INPUTS: &'static [&'static str] = &[
        "segments",
        "length",
        "p",
        "lengths",
        "mus",
        "ps",
        "passive",
        "mu",
        "amplitude",
        "phase_step",
        "gait_csv",
        "interpolation",
        "coefficients_json",
        "eigen_gait",
        "period",
    ];
    const KEY: &'static [&'static str] = &[
        "free_displacement",
        "compliance",
        "stall_force",
        "linearity_check",
        "forces",
        "displacements_per_period",
    ];
}
