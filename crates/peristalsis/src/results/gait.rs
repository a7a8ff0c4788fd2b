//! The result of `peristalsis gait`.

use super::{CommandResult, IpdSummary};
use crate::args::{CostArg, DirectionArg, PValue};
use schemars::JsonSchema;
use serde::Serialize;

/// The eigensolver that ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum SolverUsed {
    /// The dense generalized eigensolver, O(N³).
    Dense,
    /// Fourier modes and a rank-2 edge correction, O(N log N).
    Structured,
    /// The periodic crawler's Fourier modes (`periodic = true`).
    Periodic,
}

/// The optimal gait of the small-deformation regime (sections 2.2 and 3.2, eqs. 20–25): `ε_n(t) = ρ_n sin(2πk t/T + ϑ_n)` at the given cost.
///
/// The gait is the top eigenvector of `iV e = λ B e` (for B = 0, `A`; for both non-zero,
/// `A + (2πk/T)² B` at the best harmonic k). Segment 1's phase is 0.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct GaitResult {
    /// The command, `gait`.
    #[schemars(extend("const" = "gait"))]
    pub command: &'static str,
    /// Number of segments N (input `segments`).
    #[schemars(extend("x-unit" = "1"))]
    pub segments: usize,
    /// Reference length L of one segment (input `length`).
    ///
    /// For a heterogeneous body (inputs `lengths`, `mus`, `ps`, `passive`): the mean length
    /// Σ L_n / N; the per-segment values are in `lengths`.
    #[schemars(extend("x-unit" = "length"))]
    pub length: f64,
    /// Friction exponent p (input `p`).
    ///
    /// For a heterogeneous body: the largest p_n of the actuated segments; the per-segment
    /// values are in `ps`.
    #[schemars(extend("x-unit" = "1"))]
    pub p: PValue,
    /// Reference lengths L_n, n = 1..N (input `lengths`).
    ///
    /// Heterogeneous bodies only (a body whose lengths, coefficients and exponents are all
    /// equal, with μ = 1 and no passive segment, is the scalar crawler and reports `length` and
    /// `p` alone).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "length"))]
    pub lengths: Option<Vec<f64>>,
    /// Friction coefficients μ_n, n = 1..N (input `mus`; 1 when not given).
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
    /// The passive segments' numbers (input `passive`; empty if none): their strain is 0, so
    /// their moduli and phases are 0, `phase_steps` and the IPD fit run over the actuated
    /// segments only (consecutive actuated segments; n counts actuated segments), and gait.csv
    /// lists the actuated segments.
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub passive: Option<Vec<usize>>,
    /// Weight w of the control cost in G = D(0) + w I (input `w`).
    #[schemars(extend("x-unit" = "cost·time"))]
    pub w: f64,
    /// Cost matrix A of the strain term ∫ Aε·ε (input `a`).
    pub a: CostArg,
    /// Cost matrix B of the rate term ∫ Bε̇·ε̇ (input `b`).
    pub b: CostArg,
    /// Period T of the gait (input `period`).
    #[schemars(extend("x-unit" = "time"))]
    pub period: f64,
    /// Cost c per period, eq. (17) (input `cost`).
    #[schemars(extend("x-unit" = "cost"))]
    pub cost: f64,
    /// Direction of motion of the reported gait (input `direction`).
    pub direction: DirectionArg,
    /// Largest eigenvalue λ of `iV e = λ B e` for the cost matrix used: the displacement per period per unit of cost·T/2π.
    #[schemars(extend("x-unit" = "length/(cost·time)"))]
    pub eigenvalue: f64,
    /// The next distinct eigenvalue below λ (the second-best gait).
    #[schemars(extend("x-unit" = "length/(cost·time)"))]
    pub second_eigenvalue: f64,
    /// Relative gap (λ − second_eigenvalue)/λ.
    #[schemars(extend("x-unit" = "1"))]
    pub relative_gap: f64,
    /// A sentence saying the optimum is nearly degenerate.
    ///
    /// Finite crawler with relative_gap < 1e-6 only: gaits mixing the best two are almost as good
    /// (`--band K` lists them).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub warning: Option<String>,
    /// Residual ‖iVe − λBe‖ / (‖V‖_F ‖e‖) of the eigenpair.
    ///
    /// For `periodic`, of the Fourier-mode gait under the finite crawler's V and G on Σε = 0.
    #[schemars(extend("x-unit" = "1"))]
    pub residual: f64,
    /// The gait's harmonic k: it repeats k times per period.
    #[schemars(extend("x-unit" = "1"))]
    pub harmonic: usize,
    /// The eigensolver that ran.
    pub solver: SolverUsed,
    /// Whether this is the periodic (infinite) crawler (input `periodic`).
    pub periodic: bool,
    /// Number of waves along the N segments: the phase step is 2π·wavenumber/N.
    ///
    /// `periodic` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub wavenumber: Option<usize>,
    /// The closed form `N arccos(½(6w − L³)/(3w + L³))/2π` of the optimal wavenumber.
    ///
    /// `periodic` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub wavenumber_formula: Option<f64>,
    /// Moduli ρ_n, n = 1..N.
    ///
    /// Left out by `--summary`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub moduli: Option<Vec<f64>>,
    /// Phases ϑ_n in (−π, π], ϑ_1 = 0.
    ///
    /// Left out by `--summary`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "rad"))]
    pub phases: Option<Vec<f64>>,
    /// Phase steps ϑ_{n+1} − ϑ_n in (−π, π], n = 1..N−1.
    ///
    /// Left out by `--summary`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "rad"))]
    pub phase_steps: Option<Vec<f64>>,
    /// The IPD travelling wave fitted to the gait (eqs. 32–33).
    pub ipd: IpdSummary,
    /// The K best gaits and the gap after them (input `band`).
    ///
    /// With `--band K` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band: Option<Band>,
    /// Predicted displacement per period, `λ c T/2π` per harmonic (negative for `direction = left`).
    #[schemars(extend("x-unit" = "length"))]
    pub displacement_per_period: f64,
    /// Why the nonlinear displacement was not evaluated.
    ///
    /// For `periodic`, for N > 5000, or when eq. (11) does not admit the gait; then
    /// nonlinear_displacement_per_period is absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub nonlinear_note: Option<String>,
    /// Displacement per period of the same gait through the nonlinear dynamics of eq. (11).
    ///
    /// Finite crawler with N ≤ 5000 only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "length"))]
    pub nonlinear_displacement_per_period: Option<f64>,
}

/// The K best gaits of the finite crawler, best first (`--band K`).
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct Band {
    /// Eigenvalues λ_1 ≥ … ≥ λ_K.
    #[schemars(extend("x-unit" = "length/(cost·time)"))]
    pub eigenvalues: Vec<f64>,
    /// Predicted displacement per period of each gait at the given cost.
    #[schemars(extend("x-unit" = "length"))]
    pub displacements_per_period: Vec<f64>,
    /// (λ_1 − λ_r)/λ_1 of each gait.
    #[schemars(extend("x-unit" = "1"))]
    pub relative_gaps: Vec<f64>,
    /// Residual of each eigenpair.
    #[schemars(extend("x-unit" = "1"))]
    pub residuals: Vec<f64>,
    /// The eigenvalue after the band, λ_{K+1}.
    #[schemars(extend("x-unit" = "length/(cost·time)"))]
    pub next_eigenvalue: f64,
    /// (λ_K − λ_{K+1})/λ_1: the gap after the band.
    #[schemars(extend("x-unit" = "1"))]
    pub gap_after: f64,
    /// Moduli of each gait, K rows of N.
    ///
    /// Left out by `--summary`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub moduli: Option<Vec<Vec<f64>>>,
    /// Phases of each gait, K rows of N.
    ///
    /// Left out by `--summary`.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "rad"))]
    pub phases: Option<Vec<Vec<f64>>>,
}

impl CommandResult for GaitResult {
    const COMMAND: &'static str = "gait";
    const INPUTS: &'static [&'static str] = &[
        "segments",
        "length",
        "p",
        "lengths",
        "mus",
        "ps",
        "passive",
        "w",
        "a",
        "b",
        "period",
        "cost",
        "direction",
        "periodic",
    ];
    const KEY: &'static [&'static str] = &[
        "eigenvalue",
        "displacement_per_period",
        "nonlinear_displacement_per_period",
        "harmonic",
        "wavenumber",
        "wavenumber_formula",
        "relative_gap",
        "residual",
        "solver",
        "moduli",
        "phases",
        "phase_steps",
        "ipd.rho",
        "ipd.step",
        "ipd.max_relative_error",
        "band.eigenvalues",
        "band.gap_after",
    ];
    const NOTES: &'static [&'static str] = &["warning", "nonlinear_note"];
}
