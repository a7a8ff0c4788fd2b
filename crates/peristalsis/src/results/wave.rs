//! The result of `peristalsis wave`.

use super::{CommandResult, Direction};
use crate::args::{PValue, Shape};
use schemars::JsonSchema;
use serde::Serialize;

/// The continuous crawler under a travelling strain wave (section 2.1, eq. 5): where its left end x1 goes.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct WaveResult {
    /// The command, `wave`.
    #[schemars(extend("const" = "wave"))]
    pub command: &'static str,
    /// The profile's shape (input `shape`).
    pub shape: Shape,
    /// Strain amplitude ε₀ of the smooth wave, δ of the square wave; 0 for `fourier` (input `amplitude`).
    #[schemars(extend("x-unit" = "1"))]
    pub amplitude: f64,
    /// Wave speed c, positive to the right (input `speed`).
    #[schemars(extend("x-unit" = "length/time"))]
    pub speed: f64,
    /// Reference length L of the body (input `length`).
    #[schemars(extend("x-unit" = "length"))]
    pub length: f64,
    /// Wavelength λ of the profile (input `wavelength`, default L).
    #[schemars(extend("x-unit" = "length"))]
    pub wavelength: f64,
    /// Friction exponent p of `f = −μ (1+ε)^{−p} v` (input `p`; `"inf"` for p = ∞).
    #[schemars(extend("x-unit" = "1"))]
    pub p: PValue,
    /// Length ξ of the extended part of each wavelength (input `xi`).
    ///
    /// Square wave only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "length"))]
    pub xi: Option<f64>,
    /// Mean strain of the Fourier profile (input `mean`).
    ///
    /// `fourier` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub mean: Option<f64>,
    /// Cosine coefficients of the Fourier profile, k = 1, 2, … (input `cos`).
    ///
    /// `fourier` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub cos: Option<Vec<f64>>,
    /// Sine coefficients of the Fourier profile, k = 1, 2, … (input `sin`).
    ///
    /// `fourier` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub sin: Option<Vec<f64>>,
    /// Friction coefficient μ (input `mu`).
    #[schemars(extend("x-unit" = "force·time/length²"))]
    pub mu: f64,
    /// Constant external force F_e on the body (input `force`).
    #[schemars(extend("x-unit" = "force"))]
    pub force: f64,
    /// Final time of the run (input `t-end`).
    #[schemars(extend("x-unit" = "time"))]
    pub t_end: f64,
    /// Wave period λ/|c|.
    #[schemars(extend("x-unit" = "time"))]
    pub period: f64,
    /// Position x1(t_end) of the left end, which starts at 0.
    #[schemars(extend("x-unit" = "length"))]
    pub x_final: f64,
    /// Mean velocity of the body over whole wave periods.
    #[schemars(extend("x-unit" = "length/time"))]
    pub mean_velocity: f64,
    /// Displacement of x1 over one wave period.
    #[schemars(extend("x-unit" = "length"))]
    pub displacement_per_period: f64,
    /// Whether the body moves with the wave (`prograde`), against it (`retrograde`) or not at all (`none`, |mean_velocity| ≤ 1e-12 |amplitude·speed|).
    pub direction: Direction,
    /// The closed forms of section 3.1 for the same wave.
    ///
    /// Where the paper has one: smooth or square wave, λ = L, c > 0, no force.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_form: Option<ClosedForm>,
}

/// The closed-form values of section 3.1, an independent check of the numerical path.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ClosedForm {
    /// x1(t_end) by the closed form.
    #[schemars(extend("x-unit" = "length"))]
    pub x_final: f64,
    /// The mean velocity by the closed form.
    #[schemars(extend("x-unit" = "length/time"))]
    pub mean_velocity: f64,
}

impl CommandResult for WaveResult {
    const COMMAND: &'static str = "wave";
    const INPUTS: &'static [&'static str] = &[
        "shape",
        "amplitude",
        "speed",
        "length",
        "wavelength",
        "p",
        "xi",
        "mu",
        "force",
        "t_end",
    ];
    const KEY: &'static [&'static str] = &[
        "x_final",
        "mean_velocity",
        "displacement_per_period",
        "period",
        "direction",
        "closed_form.x_final",
        "closed_form.mean_velocity",
        "cos",
        "sin",
    ];
}
