//! Optimal gaits at large deformations: the nonlinear problem (29), optionally under a constant
//! external load (eq. 12).
//!
//! # The problem
//!
//! Gaits with `K` harmonics per segment,
//! `ε_n(t) = Σ_{k=1..K} (a_{nk} cos kωt + b_{nk} sin kωt)`, `ω = 2π/T` (segments `n = 1..N` are
//! indices `n − 1`; the `2NK` coefficients are the unknowns `x`). Maximise the exact
//! displacement per period (eq. 12 with a constant force `F`)
//!
//! `Δx0[ε] = ∫_0^T [v(ε)·ε̇ + F q(ε)] dt`
//!
//! subject to the exact cost (eq. 28) `D[ε] = ∫_0^T ε̇·(D(ε) + wI) ε̇ dt = c` and admissibility
//! `1 + ε_n(t) ≥ m` for all `n, t` (`0 < m < 1`, the margin). The cost is the gait's own
//! (eq. 28, with the force-free body velocity inside `D(ε)`), so a load changes what is
//! maximised, not what a gait costs.
//!
//! # Quadrature
//!
//! Both integrands are smooth and `T`-periodic, so the trapezoid rule on `M` equispaced nodes
//! converges geometrically (it integrates trigonometric polynomials of degree `< M` exactly).
//! `M` starts at `max(64, 16(K+1))` (a power of two) and is doubled until `Δx0` and `D` on `M`
//! and `2M` nodes agree to [`QUADRATURE_TOLERANCE`] at the start and again at the optimum
//! (large `|1 − p|` and large strains make the weights `(1+ε)^{1−p}` sharp in time, which the
//! doubling detects); the last doubling difference is reported.
//!
//! # Gradients (hand-derived, eq. 11 and Appendix C re-derived)
//!
//! At one node write `e = ε(t)`, `r = ε̇(t)`, `w_n = (1+e_n)^{1−p}`, `W = Σ w_n`,
//! `P_n = Σ_{k<n} r_k`, `ρ_n = r_n + 2P_n`. Eq. (11) rearranged is
//! `u := v(e)·r = −(L/2) Σ_n w_n ρ_n / W`, so
//!
//! - `∂u/∂r_m = v_m(e)` (eq. 11), and with `∂w_m/∂e_m = (1−p) w_m/(1+e_m)`,
//!   `∂u/∂e_m = −(L/2)(1−p) w_m (ρ_m − ū)/(W(1+e_m))`, `ū = Σ w_n ρ_n / W`;
//! - the load term `q = 1/(μ L W)` of eq. (11): `∂q/∂e_m = −q (1−p) w_m /(W(1+e_m))`.
//!
//! The dissipation (Appendix C, re-derived in [`crate::matrices`]) is
//! `d₁ = L Σ_n w_n (c_n² + L c_n r_n + L² r_n²/3)` with `c_n = u + L P_n` and `u = v(e)·r`,
//! and `d₁ = r·D(e) r`. The force-free balance says `u` minimises `d₁` over all rigid
//! velocities (`∂d₁/∂u = 2L Σ w_n (c_n + L r_n/2) = 0` is exactly eq. 11 at `F = 0`), so by the
//! envelope theorem `u` may be held fixed when differentiating:
//!
//! - `∂d₁/∂e_m = L (1−p) w_m (c_m² + L c_m r_m + L² r_m²/3)/(1+e_m)`,
//! - `∂d₁/∂r_m = L [L Σ_{n>m} w_n (2c_n + L r_n) + w_m (L c_m + 2L² r_m/3)]`,
//!
//! each O(N) per node with suffix sums (so is `d = d₁ + w r·r`). The chain rule through
//! `∂e_n/∂a_{nk} = cos kωt`, `∂e_n/∂b_{nk} = sin kωt`, `∂r_n/∂a_{nk} = −kω sin kωt`,
//! `∂r_n/∂b_{nk} = kω cos kωt` gives the gradients of the quadratures, exact for the discrete
//! objective; the tests compare them with central differences. Weights are normalised in the
//! log domain ([`PModel::normalised_weights`]); `d₁` carries the scale `e^{max ℓ}` back and is
//! refused if it overflows.
//!
//! # Second derivatives (for the Newton steps)
//!
//! With `w'_m = (1−p) w_m/(1+e_m)`, `w''_m = (1−p)(−p) w_m/(1+e_m)²`, `R_m = Σ_{n>m} w_n`:
//!
//! - `∂²ū/∂e_k∂e_m = δ_km w''_k (ρ_k − ū)/W − w'_k w'_m (ρ_k + ρ_m − 2ū)/W²`,
//!   `∂²ū/∂e_k∂r_m = (w'_k/W)(δ_km + 2[k>m] − (w_m + 2R_m)/W)`, `∂²ū/∂r² = 0`;
//! - `∂²q/∂e_k∂e_m = q (2 w'_k w'_m/W² − δ_km w''_k/W)`;
//! - `d₁ = L min_u Φ(u; e, r)`, `Φ = Σ_n w_n φ_n`, so its Hessian is the Schur complement
//!   `L (Φ_xx − Φ_xu Φ_uxᵀ/Φ_uu)` with `Φ_uu = 2W`, `Φ_{u e_m} = w'_m (2c_m + L r_m)`,
//!   `Φ_{u r_m} = L(w_m + 2R_m)`, `Φ_{e_k e_m} = δ_km w''_k φ_k`,
//!   `Φ_{e_k r_m} = w'_k (L(2c_k + L r_k)[m<k] + δ_km (L c_k + 2L² r_k/3))`,
//!   `Φ_{r_k r_l} = L² (2R_{max(k,l)} + w_l[k<l] + w_k[l<k] + (2/3)δ_kl w_k)`
//!   (its `r r` block is `2D(e)`, a check).
//!
//! The `2N × 2N` node Hessians are pulled back through the basis `(cos kωt_j, sin kωt_j)` and
//! `(−kω sin kωt_j, kω cos kωt_j)` as one matrix product per block of 32 nodes; the tests
//! compare the result with central differences of the exact gradient.
//!
//! # Optimiser
//!
//! The equality is kept by radial scaling, as the issue suggests: for a gait `x` the factor
//! `s > 0` with `D[sx] = c` comes from a safeguarded Newton–bisection on `[0, s_adm]` (`s_adm`
//! puts the most contracted point on the margin; `D[0] = 0`), after every step. The step is a
//! Newton step on the KKT conditions in the null space `Z` of the active constraints — `∇D`,
//! the time-shift generator `τ(x) = (kω b_{nk}, −kω a_{nk})` (the problem is invariant under
//! `t ↦ t + t₀`, so that direction is fixed, not optimised) and the margins
//! `h_n = min_t (1+ε_n(t)) − m` of the segments on it (gradient `∂ε_n(t*)/∂x`, Hessian
//! `−ψψᵀ/ε̈_n(t*)` with `ψ = ∂ε̇_n(t*)/∂x`, by the envelope theorem) — with the least-squares
//! multipliers and the exact Hessian of the Lagrangian above. The trust-region subproblem is
//! solved exactly in the eigenbasis of `ZᵀHZ` (`d = (σ − H)⁻¹g` with the smallest admissible
//! `σ ≥ 0`, so saddles and flat directions are handled), the radius follows the ratio of actual
//! to predicted gain; near the optimum, where the gain is below the rounding of `Δx0`, a step is
//! accepted when the projected gradient decreases. Every loop is bounded. Margins join the
//! active set when a step would cross them (restoration with them is Gauss–Newton on all
//! active constraints) and leave it when their multiplier has the wrong sign. Convergence:
//! relative projected gradient `‖Zᵀ∇Δx0‖·‖x‖/|Δx0|` below the tolerance and
//! `|D − c|/c ≤ 1e-12`.
//!
//! Why hand-written: the problem has one equality that scaling removes exactly, a continuous
//! symmetry (time shifts) and a nearly flat band of directions (the near-degenerate top of the
//! small-deformation pencil: reduced-Hessian eigenvalues from −0.1 to −2000 at N = 50), where a
//! trust region on the exact Hessian converges in tens of steps with quadratic convergence at the
//! end; an augmented-Lagrangian first-order method (optimization_engine) would need far more
//! iterations to reach a 1e-10 gradient, and argmin's line searches were already seen to loop.
//!
//! Starts: (1) continuation in `c` from the small-deformation eigen gait
//! ([`crate::GaitProblem`], harmonic 1) at a cost where its largest strain is 0.01, the cost
//! multiplied by up to 16 per stage (halved in log on failure), each stage started from the
//! last optimum rescaled; (2) the eigen gait rescaled to `c`; (3) the eigen gait plus a
//! deterministic perturbation in every coefficient (10 % in norm), rescaled to `c`. The best
//! converged start is returned with the number of starts that agree with it (`Δx0` to 1e-9).
//!
//! # Small costs
//!
//! Let `J(θ) = Δx0[s(θ)θ]` for a direction `θ` (no load), `s(θ)` from `D = c`. Expanding
//! `Δx0` and `D` in powers of the amplitude (`s ∝ √c`),
//! `J/c = R₂(θ) + √c R₃(θ) + c R₄(θ) + …` with `R₂` the Rayleigh quotient of the linearised
//! problem (`∫ε̇·Vε` over `∫ε̇·Gε̇`, maximal at the eigen gait `θ_e`) and `R₃` collecting the
//! cubic terms of `Δx0` and of `D`. A product of three first harmonics averages to zero over a
//! period, so `R₃(θ_e) = 0` and `∇R₃(θ_e)` vanishes in the first-harmonic directions, but not
//! in the second-harmonic ones (`cos²·cos 2` averages to `1/4`). Hence the optimum is
//! `θ* = θ_e + O(√c)` (second-harmonic energy `O(c)`) and
//! `gain − 1 = Δx0(θ*)/Δx0(θ_e) − 1 = ½ c ∇R₃ᵀ(−∇²R₂)⁻¹∇R₃ / R₂ + o(c) = O(c)`. With `K = 1`
//! the cubic term has no gradient in the allowed directions, the first correction comes from
//! `R₄` and `gain − 1 = O(c²)`. Both rates are tested.
//!
//! # Heterogeneous bodies (issue 20)
//!
//! [`BodyNonlinearProblem`] poses the same problem for a `peristalsis_dynamics::Body`
//! (per-segment `L_n`, `μ_n`, `p_n`, passive segments without unknowns): eq. (12) and eq. (28)
//! for the body, the gradients and the Hessian above re-derived with per-segment weights
//! `c_n = μ_n L_n (1+ε_n)^{1−p_n}` in the docs of [`BodyNonlinearProblem`] (module `body`),
//! evaluated in `body_eval`; quadrature, optimiser and starts are shared (the start is the
//! body's small-deformation eigen gait of [`crate::BodyGaitProblem`]). A uniform body with
//! `μ = 1` runs the homogeneous arithmetic of this module (same bits).
//!
//! # Symmetry
//!
//! The reflection `ε_n(t) ↦ ε_{N+1−n}(−t)` (`a_{nk} ↦ a_{N+1−n,k}`, `b_{nk} ↦ −b_{N+1−n,k}`)
//! leaves `Δx0` (no load) and `D` unchanged: mirroring the body reverses the motion and time
//! reversal reverses it back. The optimum found is its own reflection up to a time shift —
//! the moduli of every harmonic are symmetric about the centre and the phase steps reflection
//! symmetric, the nonlinear counterpart of §3.2 (tested).

use crate::OptimError;
use crate::gait::{CostMatrix, GaitProblem, IpdFit, Solver, ipd_fit, wrap_angle};
use faer::{Mat, Side};
use peristalsis_friction::{Exponent, PModel};
use rayon::prelude::*;
use std::f64::consts::TAU;

pub use body::{BodyNonlinearOptimum, BodyNonlinearProblem};

mod admissibility;
mod body;
mod body_eval;
mod evaluate;
mod newton;
mod scaling;
mod solve;

/// Relative doubling difference the quadrature must reach.
pub const QUADRATURE_TOLERANCE: f64 = 1e-12;
/// The largest node count tried.
pub const MAX_NODES: usize = 1 << 15;

/// A gait of `K` harmonics per segment: `cos[n][k−1] = a_{nk}`, `sin[n][k−1] = b_{nk}`.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicGait {
    pub cos: Vec<Vec<f64>>,
    pub sin: Vec<Vec<f64>>,
}

impl HarmonicGait {
    /// From the flat coefficient vector `x[(n·K + k)·2 + {0: cos, 1: sin}]`.
    pub fn from_flat(segments: usize, harmonics: usize, x: &[f64]) -> Self {
        let row = |n: usize, c: usize| {
            (0..harmonics)
                .map(|k| x[(n * harmonics + k) * 2 + c])
                .collect()
        };
        Self {
            cos: (0..segments).map(|n| row(n, 0)).collect(),
            sin: (0..segments).map(|n| row(n, 1)).collect(),
        }
    }

    /// The flat coefficient vector (see [`HarmonicGait::from_flat`]).
    pub fn flat(&self) -> Vec<f64> {
        let mut x = Vec::with_capacity(2 * self.cos.len() * self.harmonics());
        for (c, s) in self.cos.iter().zip(&self.sin) {
            for (a, b) in c.iter().zip(s) {
                x.push(*a);
                x.push(*b);
            }
        }
        x
    }

    pub fn segments(&self) -> usize {
        self.cos.len()
    }

    pub fn harmonics(&self) -> usize {
        self.cos.first().map_or(0, Vec::len)
    }
}

/// `Δx0`, `D` and their gradients with respect to the flat coefficients.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub displacement: f64,
    pub cost: f64,
    pub displacement_gradient: Vec<f64>,
    pub cost_gradient: Vec<f64>,
}

/// The lowest point of one segment's strain over a period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentMinimum {
    /// `min_t (1 + ε_n(t))`.
    pub stretch: f64,
    pub time: f64,
    /// `ε̈_n` there (≥ 0 at an interior minimum).
    pub curvature: f64,
}

/// Options of [`NonlinearProblem::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOptions {
    /// Relative projected gradient at which a start has converged.
    pub tolerance: f64,
    /// Newton iterations per solve (per continuation stage).
    pub max_iterations: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-10,
            max_iterations: 100,
        }
    }
}

/// How one start ended.
#[derive(Debug, Clone)]
pub struct StartReport {
    pub name: &'static str,
    /// `Some(Δx0)` if it converged.
    pub displacement: Option<f64>,
    pub iterations: usize,
    /// Why it failed, if it did.
    pub failure: Option<String>,
}

/// The optimum and its evidence.
#[derive(Debug, Clone)]
pub struct NonlinearOptimum {
    pub gait: HarmonicGait,
    /// `Δx0` of the optimum (on `2M` nodes).
    pub displacement: f64,
    /// `D[ε]` of the optimum (on `2M` nodes).
    pub cost: f64,
    /// The small-deformation eigen gait rescaled to the same nonlinear cost, and its `Δx0`.
    pub eigen_gait: HarmonicGait,
    pub eigen_displacement: f64,
    /// `displacement / eigen_displacement`.
    pub gain: f64,
    /// The small-deformation prediction `λ c T/2π` of the eigen gait's displacement (no load).
    pub linear_prediction: f64,
    /// Relative projected gradient `‖Zᵀ∇Δx0‖·‖x‖/|Δx0|` at the optimum.
    pub gradient_norm: f64,
    /// `|D − c|/c`.
    pub constraint_residual: f64,
    /// Newton iterations of the returned start (all continuation stages).
    pub iterations: usize,
    pub continuation_stages: usize,
    pub starts: Vec<StartReport>,
    /// Converged starts whose `Δx0` is within 1e-9 (relative) of the best.
    pub starts_agreeing: usize,
    pub quadrature_nodes: usize,
    /// `max(|Δx0(M) − Δx0(2M)|/|Δx0|, |D(M) − D(2M)|/D)` at the optimum.
    pub quadrature_check: f64,
    /// Share of `∫ ε̇·ε̇ dt` in each harmonic `k = 1..K`.
    pub harmonic_content: Vec<f64>,
    /// The dominant harmonic `k` (largest share of `∫ ε̇·ε̇ dt`; the first one except at large
    /// costs), as `ρ_n sin(kωt + ϑ_n)`, `ϑ_1 = 0` (the time origin of `gait`), and its IPD fit
    /// (eqs. 32–33).
    pub ipd_harmonic: usize,
    pub moduli: Vec<f64>,
    pub phases: Vec<f64>,
    pub phase_steps: Vec<f64>,
    pub ipd: IpdFit,
    /// `min_{n,t} (1 + ε_n(t))`.
    pub min_stretch: f64,
    /// Segments (1-based) whose margin is active at the optimum.
    pub active_margins: Vec<usize>,
    /// `λ` with `∇Δx0 ≈ λ∇D` (the marginal displacement per unit cost).
    pub multiplier: f64,
}

/// The nonlinear optimal-control problem for one crawler.
#[derive(Debug, Clone)]
pub struct NonlinearProblem {
    pub segments: usize,
    pub length: f64,
    pub friction: PModel,
    pub w: f64,
    pub period: f64,
    pub harmonics: usize,
    /// Constant external force `F` and friction coefficient `μ` (eq. 11).
    pub force: f64,
    pub mu: f64,
    /// Admissibility margin `m`: `1 + ε ≥ m`.
    pub margin: f64,
    p: f64,
    /// A heterogeneous body ([`BodyNonlinearProblem`]): the unknowns are its actuated
    /// segments' coefficients (`segments` counts those) and the integrands are the body's.
    /// `None` runs the homogeneous arithmetic.
    body: Option<body::BodyTerms>,
}

/// Trigonometric tables of one node set.
#[derive(Debug, Clone)]
struct Grid {
    nodes: usize,
    omega: f64,
    /// `cos(kω t_j)`, `sin(kω t_j)` at `[j·K + k − 1]`.
    cos: Vec<f64>,
    sin: Vec<f64>,
}

impl Grid {
    fn new(nodes: usize, harmonics: usize, period: f64) -> Self {
        let omega = TAU / period;
        let mut cos = Vec::with_capacity(nodes * harmonics);
        let mut sin = Vec::with_capacity(nodes * harmonics);
        for j in 0..nodes {
            for k in 1..=harmonics {
                // the angle reduced exactly: (j·k mod M)/M of a turn
                let frac = ((j * k) % nodes) as f64 / nodes as f64;
                let (s, c) = (TAU * frac).sin_cos();
                cos.push(c);
                sin.push(s);
            }
        }
        Self {
            nodes,
            omega,
            cos,
            sin,
        }
    }
}

fn invalid(name: &'static str, value: f64, allowed: &'static str) -> OptimError {
    OptimError::InvalidParameter {
        name,
        value,
        allowed,
    }
}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e3779b97f4a7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// The state of one Newton solve.
struct Run {
    x: Vec<f64>,
    eval: Evaluation,
    active: Vec<usize>,
    iterations: usize,
}

impl NonlinearProblem {
    /// Validates the parameters: `N ≥ 2`, `L > 0`, finite `p ≠ 1`, finite `w ≥ 0`, `T > 0`,
    /// `K ≥ 1`, finite `F`, `μ > 0`, `0 < m < 1`.
    pub fn new(
        segments: usize,
        length: f64,
        friction: PModel,
        w: f64,
        period: f64,
        harmonics: usize,
        force: f64,
        mu: f64,
        margin: f64,
    ) -> Result<Self, OptimError> {
        crate::matrices::check(segments, length)?;
        let p = match friction.exponent() {
            Exponent::Finite(p) => p,
            Exponent::Infinite => {
                return Err(invalid(
                    "p",
                    f64::INFINITY,
                    "a finite p: at p = ∞ the weights are indicators and Δx0, D are not differentiable in the gait",
                ));
            }
        };
        if friction.is_neutral() {
            return Err(OptimError::NoMotion);
        }
        if !(w.is_finite() && w >= 0.0) {
            return Err(invalid("w", w, "a finite number ≥ 0"));
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(invalid("period", period, "a finite number > 0"));
        }
        if harmonics == 0 {
            return Err(invalid(
                "harmonics",
                0.0,
                "an integer K ≥ 1 (harmonics per segment)",
            ));
        }
        if !force.is_finite() {
            return Err(invalid("force", force, "a finite number"));
        }
        if !(mu.is_finite() && mu > 0.0) {
            return Err(invalid("mu", mu, "a finite number > 0"));
        }
        if !(margin > 0.0 && margin < 1.0) {
            return Err(invalid(
                "margin",
                margin,
                "0 < margin < 1 (the gait keeps 1 + ε ≥ margin)",
            ));
        }
        Ok(Self {
            segments,
            length,
            friction,
            w,
            period,
            harmonics,
            force,
            mu,
            margin,
            p,
            body: None,
        })
    }

    fn dim(&self) -> usize {
        2 * self.segments * self.harmonics
    }

    /// The first node count tried: `max(64, 16(K+1))` rounded up to a power of two.
    pub fn initial_nodes(&self) -> usize {
        (16 * (self.harmonics + 1)).max(64).next_power_of_two()
    }

    fn grid(&self, nodes: usize) -> Grid {
        Grid::new(nodes, self.harmonics, self.period)
    }

    /// `Δx0`, `D` and their gradients on `nodes` trapezoid nodes.
    pub fn evaluate(&self, gait: &HarmonicGait, nodes: usize) -> Result<Evaluation, OptimError> {
        self.check_gait(gait)?;
        if nodes == 0 {
            return Err(invalid("nodes", 0.0, "at least one quadrature node"));
        }
        self.eval_flat(&gait.flat(), &self.grid(nodes))
    }

    fn check_gait(&self, gait: &HarmonicGait) -> Result<(), OptimError> {
        let ok = gait.segments() == self.segments
            && gait.sin.len() == self.segments
            && gait
                .cos
                .iter()
                .chain(&gait.sin)
                .all(|r| r.len() == self.harmonics);
        if !ok {
            return Err(invalid(
                "coefficients",
                gait.segments() as f64,
                "N rows of K cosine and K sine coefficients each",
            ));
        }
        if let Some(x) = gait.flat().into_iter().find(|x| !x.is_finite()) {
            return Err(invalid("coefficients", x, "finite numbers"));
        }
        Ok(())
    }
}
