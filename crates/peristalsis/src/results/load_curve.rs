//! The result of `peristalsis load-curve`.

use super::CommandResult;
use crate::args::PValue;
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
    #[schemars(extend("x-unit" = "length"))]
    pub length: f64,
    /// Friction exponent p (input `p`; `"inf"` for p = ∞).
    #[schemars(extend("x-unit" = "1"))]
    pub p: PValue,
    /// Friction coefficient μ (input `mu`).
    #[schemars(extend("x-unit" = "force·time/length²"))]
    pub mu: f64,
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
    const INPUTS: &'static [&'static str] = &["segments", "length", "p", "mu", "period"];
    const KEY: &'static [&'static str] = &[
        "free_displacement",
        "compliance",
        "stall_force",
        "linearity_check",
        "forces",
        "displacements_per_period",
    ];
}
