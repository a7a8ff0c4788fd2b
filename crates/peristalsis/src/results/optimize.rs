//! The result of `peristalsis optimize`.

use super::{CommandResult, IpdSummary};
use crate::args::PValue;
use schemars::JsonSchema;
use serde::Serialize;

/// Fourier coefficients of a gait, `ε_n(t) = Σ_k cos[n][k] cos(2πkt/T) + sin[n][k] sin(2πkt/T)`, k = 1..K.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct Coefficients {
    /// Cosine coefficients, N rows of K.
    #[schemars(extend("x-unit" = "1"))]
    pub cos: Vec<Vec<f64>>,
    /// Sine coefficients, N rows of K.
    #[schemars(extend("x-unit" = "1"))]
    pub sin: Vec<Vec<f64>>,
}

impl Coefficients {
    /// The coefficients of a gait.
    pub fn of(g: &peristalsis_optim::HarmonicGait) -> Self {
        Self {
            cos: g.cos.clone(),
            sin: g.sin.clone(),
        }
    }
}

/// One start of the optimiser.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct StartResult {
    /// The start's name (how its initial gait was made).
    pub name: String,
    /// Whether it converged.
    pub converged: bool,
    /// Displacement per period it converged to.
    ///
    /// Converged starts only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "length"))]
    pub displacement: Option<f64>,
    /// Newton iterations it took.
    ///
    /// Converged starts only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub iterations: Option<usize>,
    /// Why it failed.
    ///
    /// Failed starts only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failure: Option<String>,
}

/// The optimal gait at large deformations (problem 29): K harmonics per segment, the exact cost of eq. (28), admissibility `1 + ε ≥ margin`, optionally under a constant load; against the small-deformation eigen gait rescaled to the same cost.
///
/// For a heterogeneous body (`lengths`, `mus`, `ps`, `passive`) the problem is the body's
/// (eqs. 11, 12, 28 with per-segment L_n, μ_n, p_n) on the actuated segments' coefficients; the
/// starts and `gain` use the body's small-deformation eigen gait (that of `gait` with the same
/// body options, A = 0, B = D(0)/μ + wI), and `check_displacement` re-evaluates the optimum with
/// the body's crawler.
#[derive(Debug, Clone, Serialize, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct OptimizeResult {
    /// The command, `optimize`.
    #[schemars(extend("const" = "optimize"))]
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
    /// Heterogeneous bodies only (equal lengths and exponents, coefficients equal to `mu` and no
    /// passive segment are the scalar crawler, reported by `length`, `p` and `mu` alone).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "length"))]
    pub lengths: Option<Vec<f64>>,
    /// Friction coefficients μ_n, n = 1..N (input `mus`; `mu` on every segment when not given).
    /// They enter the cost relative to `mu`: D(ε) is the body's friction power divided by `mu`.
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub mus: Option<Vec<f64>>,
    /// Friction exponents p_n, n = 1..N (input `ps`, or `p` for every segment); finite on the
    /// actuated segments.
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub ps: Option<Vec<PValue>>,
    /// The passive segments' numbers (input `passive`; empty if none): their strain is
    /// identically 0, so their rows of `coefficients` and `eigen_gait_coefficients` are 0, their
    /// moduli and phases are 0, and `phase_steps` and the IPD fit run over consecutive actuated
    /// segments (n counts actuated segments).
    ///
    /// Heterogeneous bodies only.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "1"))]
    pub passive: Option<Vec<usize>>,
    /// Weight w of the control cost (input `w`).
    #[schemars(extend("x-unit" = "cost·time"))]
    pub w: f64,
    /// Period T (input `period`).
    #[schemars(extend("x-unit" = "time"))]
    pub period: f64,
    /// Harmonics K per segment (input `harmonics`).
    #[schemars(extend("x-unit" = "1"))]
    pub harmonics: usize,
    /// Constant external force F on the body (input `force`).
    #[schemars(extend("x-unit" = "force"))]
    pub force: f64,
    /// Friction coefficient μ (input `mu`): the unit of the friction power in the cost.
    #[schemars(extend("x-unit" = "force·time/length²"))]
    pub mu: f64,
    /// Admissibility margin m: 1 + ε ≥ m (input `margin`).
    #[schemars(extend("x-unit" = "1"))]
    pub margin: f64,
    /// The cost asked for (input `cost`).
    #[schemars(extend("x-unit" = "cost"))]
    pub target_cost: f64,
    /// The optimum's cost D[ε] (eq. 28; the friction power in units of `mu`).
    #[schemars(extend("x-unit" = "cost"))]
    pub cost: f64,
    /// Displacement per period Δx0 of the optimum.
    #[schemars(extend("x-unit" = "length"))]
    pub displacement: f64,
    /// The same: the key every command shares.
    #[schemars(extend("x-unit" = "length"))]
    pub displacement_per_period: f64,
    /// Mean velocity, displacement / period.
    #[schemars(extend("x-unit" = "length/time"))]
    pub mean_velocity: f64,
    /// Displacement per period of the eigen gait rescaled to the same cost.
    #[schemars(extend("x-unit" = "length"))]
    pub eigen_gait_displacement: f64,
    /// displacement / eigen_gait_displacement.
    #[schemars(extend("x-unit" = "1"))]
    pub gain: f64,
    /// The small-deformation prediction λcT/2π of the eigen gait's displacement (no load).
    #[schemars(extend("x-unit" = "length"))]
    pub linear_prediction: f64,
    /// λ with ∇Δx0 ≈ λ∇D: the marginal displacement per unit cost.
    #[schemars(extend("x-unit" = "length/cost"))]
    pub multiplier: f64,
    /// Relative projected gradient ‖Zᵀ∇Δx0‖·‖x‖/|Δx0| at the optimum.
    #[schemars(extend("x-unit" = "1"))]
    pub gradient_norm: f64,
    /// |D − c|/c: how well the optimum meets the cost.
    #[schemars(extend("x-unit" = "1"))]
    pub constraint_residual: f64,
    /// Newton iterations of the returned start (all continuation stages).
    #[schemars(extend("x-unit" = "1"))]
    pub iterations: usize,
    /// Continuation stages of the returned start.
    #[schemars(extend("x-unit" = "1"))]
    pub continuation_stages: usize,
    /// Number of starts tried.
    #[schemars(extend("x-unit" = "1"))]
    pub starts: usize,
    /// Converged starts whose Δx0 is within 1e-9 (relative) of the best.
    #[schemars(extend("x-unit" = "1"))]
    pub starts_agreeing: usize,
    /// Time nodes M of the optimiser's quadrature.
    #[schemars(extend("x-unit" = "1"))]
    pub quadrature_nodes: usize,
    /// max(|Δx0(M) − Δx0(2M)|/|Δx0|, |D(M) − D(2M)|/D) at the optimum.
    #[schemars(extend("x-unit" = "1"))]
    pub quadrature_check: f64,
    /// Δx0 of the optimum re-evaluated by the dynamics' adaptive quadrature at the force.
    #[schemars(extend("x-unit" = "length"))]
    pub check_displacement: f64,
    /// |check_displacement − displacement| / |displacement|.
    #[schemars(extend("x-unit" = "1"))]
    pub check_difference: f64,
    /// The optimum's displacement per period without load.
    #[schemars(extend("x-unit" = "length"))]
    pub free_displacement: f64,
    /// The optimum's displacement per period per unit force.
    #[schemars(extend("x-unit" = "length/force"))]
    pub compliance: f64,
    /// The force at which the optimum stops.
    ///
    /// Absent when no finite force stops it (p = ∞ with a gripping segment at all times).
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "force"))]
    pub stall_force: Option<f64>,
    /// The force at which the eigen gait stops.
    ///
    /// Present with stall_force.
    #[serde(skip_serializing_if = "Option::is_none")]
    #[schemars(extend("x-unit" = "force"))]
    pub eigen_gait_stall_force: Option<f64>,
    /// min over n and t of 1 + ε_n(t).
    #[schemars(extend("x-unit" = "1"))]
    pub min_stretch: f64,
    /// Segments (1-based) whose admissibility margin is active at the optimum.
    #[schemars(extend("x-unit" = "1"))]
    pub active_margins: Vec<usize>,
    /// Share of ∫ ε̇·ε̇ dt in each harmonic k = 1..K.
    #[schemars(extend("x-unit" = "1"))]
    pub harmonic_content: Vec<f64>,
    /// The dominant harmonic k (largest share of ∫ ε̇·ε̇ dt), which moduli and phases describe.
    #[schemars(extend("x-unit" = "1"))]
    pub ipd_harmonic: usize,
    /// The IPD travelling wave fitted to the dominant harmonic (eqs. 32–33).
    pub ipd: IpdSummary,
    /// Moduli ρ_n of the dominant harmonic `ρ_n sin(kωt + ϑ_n)`, n = 1..N.
    #[schemars(extend("x-unit" = "1"))]
    pub moduli: Vec<f64>,
    /// Phases ϑ_n of the dominant harmonic, ϑ_1 = 0.
    #[schemars(extend("x-unit" = "rad"))]
    pub phases: Vec<f64>,
    /// Phase steps ϑ_{n+1} − ϑ_n, n = 1..N−1.
    #[schemars(extend("x-unit" = "rad"))]
    pub phase_steps: Vec<f64>,
    /// Every start of the optimiser.
    pub start_results: Vec<StartResult>,
    /// The optimum's Fourier coefficients (what `load-curve --coefficients-json` reads).
    pub coefficients: Coefficients,
    /// The rescaled eigen gait's Fourier coefficients (`load-curve --eigen-gait`).
    pub eigen_gait_coefficients: Coefficients,
}

impl CommandResult for OptimizeResult {
    const COMMAND: &'static str = "optimize";
    const INPUTS: &'static [&'static str] = &[
        "segments",
        "length",
        "p",
        "lengths",
        "mus",
        "ps",
        "passive",
        "w",
        "period",
        "harmonics",
        "force",
        "mu",
        "margin",
        "target_cost",
    ];
    const KEY: &'static [&'static str] = &[
        "displacement",
        "eigen_gait_displacement",
        "gain",
        "linear_prediction",
        "cost",
        "mean_velocity",
        "stall_force",
        "eigen_gait_stall_force",
        "min_stretch",
        "active_margins",
        "ipd_harmonic",
        "harmonic_content",
        "ipd.rho",
        "ipd.step",
        "constraint_residual",
        "gradient_norm",
        "check_difference",
        "starts_agreeing",
        "starts",
    ];
}
