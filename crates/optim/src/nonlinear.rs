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

    fn eval_flat(&self, x: &[f64], g: &Grid) -> Result<Evaluation, OptimError> {
        let n = self.segments;
        let kk = self.harmonics;
        let l = self.length;
        let a = 1.0 - self.p;
        let (mut e, mut r, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut de_f, mut dr_f, mut de_d, mut dr_d) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut rho, mut c, mut phi) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut gd = vec![0.0; x.len()];
        let mut gc = vec![0.0; x.len()];
        let (mut delta, mut cost) = (0.0, 0.0);
        for j in 0..g.nodes {
            let cs = &g.cos[j * kk..(j + 1) * kk];
            let sn = &g.sin[j * kk..(j + 1) * kk];
            for i in 0..n {
                let (mut ei, mut ri) = (0.0, 0.0);
                for k in 0..kk {
                    let (ac, bs) = (x[(i * kk + k) * 2], x[(i * kk + k) * 2 + 1]);
                    let wk = g.omega * (k + 1) as f64;
                    ei += ac * cs[k] + bs * sn[k];
                    ri += wk * (bs * cs[k] - ac * sn[k]);
                }
                e[i] = ei;
                r[i] = ri;
            }
            let scale = self.friction.normalised_weights(&e, &mut w)?.0;
            let big_w: f64 = w.iter().sum();
            let mut prefix = 0.0;
            let mut wr = 0.0;
            for i in 0..n {
                rho[i] = r[i] + 2.0 * prefix;
                prefix += r[i];
                wr += w[i] * rho[i];
            }
            let ubar = wr / big_w;
            let u = -0.5 * l * ubar;
            // displacement integrand u + F q and its partial derivatives
            let mut f = u;
            let q = if self.force != 0.0 {
                let q = (-scale).exp() / (self.mu * l * big_w);
                if !q.is_finite() {
                    return Err(OptimError::Overflow {
                        what: "load term q(ε) = 1/(μLΣ(1+ε)^(1−p))",
                    });
                }
                f += self.force * q;
                q
            } else {
                0.0
            };
            let mut suffix = 0.0;
            for i in (0..n).rev() {
                dr_f[i] = -0.5 * l * (w[i] + 2.0 * suffix) / big_w;
                suffix += w[i];
                let share = w[i] / (big_w * (1.0 + e[i]));
                de_f[i] = -0.5 * l * a * share * (rho[i] - ubar) - self.force * q * a * share;
            }
            // dissipation d1 = L Σ w_n φ_n, φ_n = c_n² + L c_n r_n + L² r_n²/3
            let factor = scale.exp();
            if !factor.is_finite() {
                return Err(OptimError::Overflow {
                    what: "dissipation weights (1+ε)^(1−p)",
                });
            }
            let lf = l * factor;
            let mut p_sum = 0.0;
            let mut d1 = 0.0;
            for i in 0..n {
                c[i] = u + l * p_sum;
                p_sum += r[i];
                phi[i] = c[i] * c[i] + l * c[i] * r[i] + l * l * r[i] * r[i] / 3.0;
                d1 += w[i] * phi[i];
            }
            let mut tail = 0.0; // Σ_{n>m} w_n (2c_n + L r_n)
            let mut rr = 0.0;
            for i in (0..n).rev() {
                de_d[i] = lf * a * w[i] * phi[i] / (1.0 + e[i]);
                dr_d[i] = lf * (l * tail + w[i] * (l * c[i] + 2.0 * l * l * r[i] / 3.0))
                    + 2.0 * self.w * r[i];
                tail += w[i] * (2.0 * c[i] + l * r[i]);
                rr += r[i] * r[i];
            }
            let d = lf * d1 + self.w * rr;
            if !d.is_finite() {
                return Err(OptimError::Overflow {
                    what: "dissipation ε̇·D(ε)ε̇",
                });
            }
            delta += f;
            cost += d;
            for i in 0..n {
                for k in 0..kk {
                    let wk = g.omega * (k + 1) as f64;
                    let (ck, sk) = (cs[k], sn[k]);
                    let ia = (i * kk + k) * 2;
                    gd[ia] += de_f[i] * ck - dr_f[i] * wk * sk;
                    gd[ia + 1] += de_f[i] * sk + dr_f[i] * wk * ck;
                    gc[ia] += de_d[i] * ck - dr_d[i] * wk * sk;
                    gc[ia + 1] += de_d[i] * sk + dr_d[i] * wk * ck;
                }
            }
        }
        let h = self.period / g.nodes as f64;
        for v in gd.iter_mut().chain(gc.iter_mut()) {
            *v *= h;
        }
        Ok(Evaluation {
            displacement: delta * h,
            cost: cost * h,
            displacement_gradient: gd,
            cost_gradient: gc,
        })
    }

    /// The exact Hessian of the quadrature of `v·ε̇ + Fq − λ ε̇·(D(ε) + wI)ε̇` with respect to
    /// the flat coefficients. At each node the `2N × 2N` Hessian in `(e, r)` is formed in
    /// closed form (module docs: second derivatives of `ū = Σ w_n ρ_n / W`, of `q`, and of
    /// `d₁ = min_u Φ` as the Schur complement `Φ_xx − Φ_xu Φ_uxᵀ/Φ_uu`), then pulled back
    /// through the trigonometric basis.
    fn lagrangian_hessian(&self, x: &[f64], g: &Grid, lambda: f64) -> Result<Mat<f64>, OptimError> {
        let n = self.segments;
        let kk = self.harmonics;
        let l = self.length;
        let a = 1.0 - self.p;
        let nd = self.dim();
        let two_k = 2 * kk;
        let (mut e, mut r, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut w1, mut w2, mut rho, mut c, mut phi, mut big_r) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        // node Hessian blocks ee, er (row e, column r), rr
        let mut hee = vec![0.0; n * n];
        let mut her = vec![0.0; n * n];
        let mut hrr = vec![0.0; n * n];
        let block = 32.min(g.nodes);
        let mut stack = vec![0.0; n * n * 4 * block];
        let mut basis = Mat::<f64>::zeros(4 * block, two_k * two_k);
        let mut acc = Mat::<f64>::zeros(n * n, two_k * two_k);
        let mut jb = 0;
        let (mut be, mut br) = (vec![0.0; two_k], vec![0.0; two_k]);
        let mut pu = vec![0.0; 2 * n]; // Φ_ux
        for j in 0..g.nodes {
            let cs = &g.cos[j * kk..(j + 1) * kk];
            let sn = &g.sin[j * kk..(j + 1) * kk];
            for k in 0..kk {
                let wk = g.omega * (k + 1) as f64;
                be[2 * k] = cs[k];
                be[2 * k + 1] = sn[k];
                br[2 * k] = -wk * sn[k];
                br[2 * k + 1] = wk * cs[k];
            }
            for i in 0..n {
                let row = &x[i * two_k..(i + 1) * two_k];
                e[i] = dot(row, &be);
                r[i] = dot(row, &br);
            }
            let scale = self.friction.normalised_weights(&e, &mut w)?.0;
            let big_w: f64 = w.iter().sum();
            let mut prefix = 0.0;
            let mut wr = 0.0;
            for i in 0..n {
                w1[i] = a * w[i] / (1.0 + e[i]);
                w2[i] = a * (a - 1.0) * w[i] / ((1.0 + e[i]) * (1.0 + e[i]));
                rho[i] = r[i] + 2.0 * prefix;
                prefix += r[i];
                wr += w[i] * rho[i];
            }
            let mut suffix = 0.0;
            for i in (0..n).rev() {
                big_r[i] = suffix;
                suffix += w[i];
            }
            let ubar = wr / big_w;
            let u = -0.5 * l * ubar;
            let cq = if self.force != 0.0 {
                self.force * (-scale).exp() / (self.mu * l)
            } else {
                0.0
            };
            // f = −(L/2) ū + F q
            let fl = -0.5 * l;
            for k in 0..n {
                for m in 0..n {
                    let mut ee = -w1[k] * w1[m] * (rho[k] + rho[m] - 2.0 * ubar) / (big_w * big_w);
                    if k == m {
                        ee += w2[k] * (rho[k] - ubar) / big_w;
                    }
                    let mut hq = 2.0 * w1[k] * w1[m] / (big_w * big_w * big_w);
                    if k == m {
                        hq -= w2[k] / (big_w * big_w);
                    }
                    hee[k * n + m] = fl * ee + cq * hq;
                    // ∂²ū/∂e_k∂r_m = (w'_k/W)(δ_km + 2[k>m] − (w_m + 2R_m)/W)
                    let ind = if k == m {
                        1.0
                    } else if k > m {
                        2.0
                    } else {
                        0.0
                    };
                    her[k * n + m] = fl * w1[k] / big_w * (ind - (w[m] + 2.0 * big_r[m]) / big_w);
                    hrr[k * n + m] = 0.0;
                }
            }
            if lambda != 0.0 {
                let factor = scale.exp();
                if !factor.is_finite() {
                    return Err(OptimError::Overflow {
                        what: "dissipation weights (1+ε)^(1−p)",
                    });
                }
                let lf = lambda * l * factor;
                let mut p_sum = 0.0;
                for i in 0..n {
                    c[i] = u + l * p_sum;
                    p_sum += r[i];
                    phi[i] = c[i] * c[i] + l * c[i] * r[i] + l * l * r[i] * r[i] / 3.0;
                    pu[i] = w1[i] * (2.0 * c[i] + l * r[i]);
                    pu[n + i] = l * (w[i] + 2.0 * big_r[i]);
                }
                let puu = 2.0 * big_w;
                for k in 0..n {
                    for m in 0..n {
                        // Φ_ee diagonal; Φ_er[k][m] = w'_k ∂φ_k/∂r_m; Φ_rr
                        let mut pee = if k == m { w2[k] * phi[k] } else { 0.0 };
                        let dphi = if m < k {
                            l * (2.0 * c[k] + l * r[k])
                        } else if m == k {
                            l * c[k] + 2.0 * l * l * r[k] / 3.0
                        } else {
                            0.0
                        };
                        let mut per = w1[k] * dphi;
                        let hi = k.max(m);
                        let mut prr = 2.0 * big_r[hi];
                        if k < m {
                            prr += w[m];
                        } else if m < k {
                            prr += w[k];
                        } else {
                            prr += 2.0 * w[k] / 3.0;
                        }
                        let mut prr = l * l * prr;
                        pee -= pu[k] * pu[m] / puu;
                        per -= pu[k] * pu[n + m] / puu;
                        prr -= pu[n + k] * pu[n + m] / puu;
                        hee[k * n + m] -= lf * pee;
                        her[k * n + m] -= lf * per;
                        prr *= lf;
                        hrr[k * n + m] -= prr;
                    }
                    hrr[k * n + k] -= 2.0 * lambda * self.w;
                }
            }
            // pull back: block (k,m)(α,β) += Σ_uv H_uv[k,m] β_u(α) β_v(β), gathered for a
            // block of nodes and applied as one product (node blocks)·(basis products)
            let col = |q: usize| (q * block + jb) * n * n;
            for km in 0..n * n {
                let (k, m) = (km / n, km % n);
                stack[col(0) + km] = hee[km];
                stack[col(1) + km] = her[km];
                stack[col(2) + km] = her[m * n + k];
                stack[col(3) + km] = hrr[km];
            }
            for (q, (bu, bv)) in [(&be, &be), (&be, &br), (&br, &be), (&br, &br)]
                .into_iter()
                .enumerate()
            {
                for al in 0..two_k {
                    for bt in 0..two_k {
                        basis[(q * block + jb, al * two_k + bt)] = bu[al] * bv[bt];
                    }
                }
            }
            jb += 1;
            if jb == block || j + 1 == g.nodes {
                if jb < block {
                    // a last, partial block: the unused rows must not count
                    for q in 0..4 {
                        for rest in jb..block {
                            for c in 0..4 * kk * kk {
                                basis[(q * block + rest, c)] = 0.0;
                            }
                        }
                    }
                }
                let lhs = faer::MatRef::from_column_major_slice(&stack, n * n, 4 * block);
                faer::linalg::matmul::matmul(
                    acc.as_mut(),
                    faer::Accum::Add,
                    lhs,
                    basis.as_ref(),
                    1.0,
                    faer::Par::Seq,
                );
                jb = 0;
            }
        }
        let h = self.period / g.nodes as f64;
        let at = |i: usize, j: usize| {
            let (k, al, m, bt) = (i / two_k, i % two_k, j / two_k, j % two_k);
            acc[(k * n + m, al * two_k + bt)]
        };
        Ok(Mat::from_fn(nd, nd, |i, j| h * 0.5 * (at(i, j) + at(j, i))))
    }

    /// `ε_n(t)`, `ε̇_n(t)`, `ε̈_n(t)` of segment `n` (0-based) of the flat gait `x`.
    fn segment_at(&self, x: &[f64], n: usize, t: f64) -> (f64, f64, f64) {
        let omega = TAU / self.period;
        let (mut e, mut de, mut dde) = (0.0, 0.0, 0.0);
        for k in 0..self.harmonics {
            let wk = omega * (k + 1) as f64;
            let (s, c) = (wk * t).sin_cos();
            let (a, b) = (
                x[(n * self.harmonics + k) * 2],
                x[(n * self.harmonics + k) * 2 + 1],
            );
            e += a * c + b * s;
            de += wk * (b * c - a * s);
            dde -= wk * wk * (a * c + b * s);
        }
        (e, de, dde)
    }

    /// The minimum over a period of `1 + ε_n(t)` for every segment: every local minimum of a
    /// fine sample is refined by safeguarded Newton steps on `ε̇_n = 0`.
    fn minima_flat(&self, x: &[f64]) -> Vec<SegmentMinimum> {
        let samples = (32 * self.harmonics).max(64);
        let h = self.period / samples as f64;
        (0..self.segments)
            .map(|n| {
                let vals: Vec<f64> = (0..samples)
                    .map(|j| self.segment_at(x, n, j as f64 * h).0)
                    .collect();
                let mut best = SegmentMinimum {
                    stretch: f64::INFINITY,
                    time: 0.0,
                    curvature: 0.0,
                };
                for j in 0..samples {
                    let (lft, rgt) = (vals[(j + samples - 1) % samples], vals[(j + 1) % samples]);
                    if !(vals[j] <= lft && vals[j] <= rgt) {
                        continue;
                    }
                    let t0 = j as f64 * h;
                    let (lo, hi) = (t0 - h, t0 + h);
                    let mut t = t0;
                    for _ in 0..60 {
                        let (_, d1, d2) = self.segment_at(x, n, t);
                        let next = if d2 > 0.0 { t - d1 / d2 } else { f64::NAN };
                        let next = if next.is_finite() && next > lo && next < hi {
                            next
                        } else {
                            break;
                        };
                        let done = (next - t).abs() <= 1e-15 * self.period;
                        t = next;
                        if done {
                            break;
                        }
                    }
                    let (v, _, d2) = self.segment_at(x, n, t);
                    let (t, v, d2) = if v <= vals[j] {
                        (t, v, d2)
                    } else {
                        (t0, vals[j], self.segment_at(x, n, t0).2)
                    };
                    if 1.0 + v < best.stretch {
                        best = SegmentMinimum {
                            stretch: 1.0 + v,
                            time: t.rem_euclid(self.period),
                            curvature: d2,
                        };
                    }
                }
                best
            })
            .collect()
    }

    /// `min_t (1 + ε_n(t))` per segment.
    pub fn minima(&self, gait: &HarmonicGait) -> Result<Vec<SegmentMinimum>, OptimError> {
        self.check_gait(gait)?;
        Ok(self.minima_flat(&gait.flat()))
    }

    /// The time-shift generator `τ(x)`: `d/dt₀` of the coefficients of `ε(t + t₀)`.
    fn shift_generator(&self, x: &[f64]) -> Vec<f64> {
        let omega = TAU / self.period;
        let mut tau = vec![0.0; x.len()];
        for n in 0..self.segments {
            for k in 0..self.harmonics {
                let i = (n * self.harmonics + k) * 2;
                let wk = omega * (k + 1) as f64;
                tau[i] = wk * x[i + 1];
                tau[i + 1] = -wk * x[i];
            }
        }
        tau
    }

    /// Gradient and the vector `ψ = ∂ε̇_n(t*)/∂x` of the margin of segment `n` at its minimum.
    fn margin_vectors(&self, n: usize, m: &SegmentMinimum) -> (Vec<f64>, Vec<f64>) {
        let omega = TAU / self.period;
        let (mut g, mut psi) = (vec![0.0; self.dim()], vec![0.0; self.dim()]);
        for k in 0..self.harmonics {
            let wk = omega * (k + 1) as f64;
            let (s, c) = (wk * m.time).sin_cos();
            let i = (n * self.harmonics + k) * 2;
            g[i] = c;
            g[i + 1] = s;
            psi[i] = -wk * s;
            psi[i + 1] = wk * c;
        }
        (g, psi)
    }

    /// An a priori bound on the cost of every admissible gait of `K` harmonics: the strain of a
    /// zero-mean trigonometric polynomial of degree `K` with `ε ≥ m − 1` stays below
    /// `K(1 − m)` (Fejér: a non-negative one is at most `K + 1` times its mean), so its range is at
    /// most `(K+1)(1−m)` and `|ε̇| ≤ Kω(K+1)(1−m)/2` (Bernstein); with `u = 0` in the
    /// dissipation (which `u = v·ε̇` minimises), `d₁ ≤ w_max L³ |ε̇|²_∞ N(N+1)(2N+1)/6`.
    pub fn cost_bound(&self) -> f64 {
        let (n, kf, m1) = (
            self.segments as f64,
            self.harmonics as f64,
            1.0 - self.margin,
        );
        let omega = TAU / self.period;
        let rate = kf * omega * (kf + 1.0) * m1 / 2.0;
        let wmax = if self.p > 1.0 {
            self.margin.powf(1.0 - self.p)
        } else {
            (1.0 + kf * m1).powf(1.0 - self.p)
        };
        self.period
            * rate
            * rate
            * (wmax * self.length.powi(3) * n * (n + 1.0) * (2.0 * n + 1.0) / 6.0 + self.w * n)
    }

    /// The small-deformation optimum (section 3.2: `A = 0`, `B = G`, harmonic 1, moving right)
    /// as a gait of `K` harmonics, at the linearised cost `c_lin`.
    pub fn eigen_gait(&self, c_lin: f64) -> Result<HarmonicGait, OptimError> {
        Ok(self.eigen_gait_and_prediction(c_lin)?.0)
    }

    /// The eigen gait at linearised cost `c_lin` and its predicted displacement `λ c T/2π`.
    fn eigen_gait_and_prediction(&self, c_lin: f64) -> Result<(HarmonicGait, f64), OptimError> {
        let g = GaitProblem {
            segments: self.segments,
            length: self.length,
            friction: self.friction,
            w: self.w,
            period: self.period,
            cost: c_lin,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        }
        .solve_with(Solver::Auto)?;
        // ρ sin(ωt + ϑ) = ρ sin ϑ cos ωt + ρ cos ϑ sin ωt
        let mut cos = vec![vec![0.0; self.harmonics]; self.segments];
        let mut sin = vec![vec![0.0; self.harmonics]; self.segments];
        for n in 0..self.segments {
            let (s, c) = g.phases[n].sin_cos();
            cos[n][0] = g.moduli[n] * s;
            sin[n][0] = g.moduli[n] * c;
        }
        Ok((HarmonicGait { cos, sin }, g.predicted_displacement))
    }

    /// The gait scaled by `s > 0` so that its exact cost is `cost`, and `s`.
    pub fn rescale(
        &self,
        gait: &HarmonicGait,
        cost: f64,
        nodes: usize,
    ) -> Result<(HarmonicGait, f64), OptimError> {
        self.check_gait(gait)?;
        self.check_cost(cost)?;
        let x = gait.flat();
        let (s, _) = self.scale_to(&x, cost, &self.grid(nodes), 1.0)?;
        let y: Vec<f64> = x.iter().map(|v| v * s).collect();
        Ok((
            HarmonicGait::from_flat(self.segments, self.harmonics, &y),
            s,
        ))
    }

    fn check_cost(&self, cost: f64) -> Result<(), OptimError> {
        if !(cost.is_finite() && cost > 0.0) {
            return Err(invalid("cost", cost, "a finite number > 0"));
        }
        let bound = self.cost_bound();
        if cost > bound {
            return Err(OptimError::CostUnreachable {
                cost,
                reached: bound,
                detail: "an upper bound on the cost of every admissible gait with these harmonics and margin (Fejér and Bernstein bounds)",
            });
        }
        Ok(())
    }

    /// `s` with `D[s x] = cost` by safeguarded Newton–bisection on `[0, s_adm]`, `guess` the
    /// first Newton point; also the evaluation at `s x`.
    fn scale_to(
        &self,
        x: &[f64],
        cost: f64,
        g: &Grid,
        guess: f64,
    ) -> Result<(f64, Evaluation), OptimError> {
        let lowest = self
            .minima_flat(x)
            .iter()
            .map(|m| m.stretch - 1.0)
            .fold(f64::INFINITY, f64::min);
        if !(lowest < 0.0) {
            return Err(invalid(
                "coefficients",
                lowest,
                "a gait that contracts somewhere (a zero-mean strain)",
            ));
        }
        let s_adm = (1.0 - self.margin) / -lowest;
        let at = |s: f64| -> Result<Evaluation, OptimError> {
            let y: Vec<f64> = x.iter().map(|v| v * s).collect();
            self.eval_flat(&y, g)
        };
        let top = at(s_adm)?;
        if top.cost < cost {
            return Err(OptimError::CostUnreachable {
                cost,
                reached: top.cost,
                detail: "the largest cost of this gait shape before its most contracted point reaches the margin",
            });
        }
        let (mut lo, mut hi) = (0.0, s_adm);
        let mut s = if guess > 0.0 && guess < s_adm {
            guess
        } else {
            0.5 * s_adm
        };
        for _ in 0..200 {
            let ev = at(s)?;
            let f = ev.cost - cost;
            if f.abs() <= 1e-15 * cost {
                return Ok((s, ev));
            }
            if f < 0.0 {
                lo = s;
            } else {
                hi = s;
            }
            // dD/ds = ∇D(sx)·x
            let slope = dot(&ev.cost_gradient, x);
            let newton = s - f / slope;
            let next = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - s).abs() <= 4.0 * f64::EPSILON * s || hi - lo <= 4.0 * f64::EPSILON * hi {
                let ev = at(next)?;
                return Ok((next, ev));
            }
            s = next;
        }
        let ev = at(s)?;
        Ok((s, ev))
    }
}

/// Subtracts from `v` its components along the (Gram–Schmidt orthonormalised) `rows`.
fn project_out(v: &[f64], basis: &[Vec<f64>]) -> Vec<f64> {
    let mut out = v.to_vec();
    for _ in 0..2 {
        for b in basis {
            let c = dot(&out, b);
            for (o, bi) in out.iter_mut().zip(b) {
                *o -= c * bi;
            }
        }
    }
    out
}

/// An orthonormal basis of the span of `rows` (modified Gram–Schmidt, twice).
fn orthonormal(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for r in rows {
        let v = project_out(r, &basis);
        let nv = norm(&v);
        if nv > 1e-13 * norm(r) {
            basis.push(v.iter().map(|x| x / nv).collect());
        }
    }
    basis
}

/// Solves the small dense system `m y = b` (partial pivoting); `None` if singular.
fn solve_small(mut m: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if !(m[piv][col].abs() > 0.0) {
            return None;
        }
        m.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = m[row][col] / m[col][col];
            for k in col..n {
                m[row][k] -= f * m[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut y = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| m[i][k] * y[k]).sum();
        y[i] = (b[i] - s) / m[i][i];
    }
    Some(y)
}

/// The minimum-norm `d` with `J d = −r` for the rows `J`, and whether `J Jᵀ` was regular.
fn min_norm_step(rows: &[Vec<f64>], r: &[f64]) -> Option<Vec<f64>> {
    let m = rows.len();
    let gram: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| dot(&rows[i], &rows[j])).collect())
        .collect();
    let y = solve_small(gram, r.to_vec())?;
    let mut d = vec![0.0; rows[0].len()];
    for (yi, row) in y.iter().zip(rows) {
        for (di, ri) in d.iter_mut().zip(row) {
            *di -= yi * ri;
        }
    }
    Some(d)
}

impl NonlinearProblem {
    /// Brings `x` onto `D = cost` and the active margins: radial scaling when no margin is
    /// active (exact to rounding), otherwise Gauss–Newton minimum-norm steps on all of them.
    /// Margins crossed on the way join `active`.
    fn restore(
        &self,
        x: &[f64],
        cost: f64,
        g: &Grid,
        active: &mut Vec<usize>,
    ) -> Result<(Vec<f64>, Evaluation), OptimError> {
        if active.is_empty() {
            match self.scale_to(x, cost, g, 1.0) {
                Ok((s, ev)) => return Ok((x.iter().map(|v| v * s).collect(), ev)),
                Err(OptimError::CostUnreachable { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        // put the most contracted point on the margin if the gait crosses it, then Newton
        let mut y = x.to_vec();
        let lowest = self
            .minima_flat(&y)
            .iter()
            .map(|m| m.stretch)
            .fold(f64::INFINITY, f64::min);
        if lowest < self.margin {
            let s = (1.0 - self.margin) / (1.0 - lowest);
            y.iter_mut().for_each(|v| *v *= s);
        }
        for _ in 0..40 {
            let mins = self.minima_flat(&y);
            for (n, m) in mins.iter().enumerate() {
                if m.stretch < self.margin * (1.0 + 1e-12) && !active.contains(&n) {
                    active.push(n);
                }
            }
            if active.is_empty() {
                // the margin is not the obstacle any more: scaling does it
                let (s, ev) = self.scale_to(&y, cost, g, 1.0)?;
                return Ok((y.iter().map(|v| v * s).collect(), ev));
            }
            let ev = self.eval_flat(&y, g)?;
            let mut rows = vec![ev.cost_gradient.clone()];
            let mut r = vec![ev.cost - cost];
            for &n in active.iter() {
                rows.push(self.margin_vectors(n, &mins[n]).0);
                r.push(mins[n].stretch - self.margin);
            }
            let done = (r[0] / cost).abs() <= 1e-14 && r[1..].iter().all(|v| v.abs() <= 1e-14);
            if done {
                return Ok((y, ev));
            }
            let d = min_norm_step(&rows, &r).ok_or(OptimError::CostUnreachable {
                cost,
                reached: ev.cost,
                detail: "the cost of the gait when the margins fix its most contracted points (the constraints became dependent)",
            })?;
            // damp a step that would leave the admissible set badly
            let mut t = 1.0;
            let mut next = y.clone();
            for _ in 0..30 {
                next = y.iter().zip(&d).map(|(a, b)| a + t * b).collect();
                let low = self
                    .minima_flat(&next)
                    .iter()
                    .map(|m| m.stretch)
                    .fold(f64::INFINITY, f64::min);
                if low > 0.5 * self.margin {
                    break;
                }
                t *= 0.5;
            }
            y = next;
        }
        let ev = self.eval_flat(&y, g)?;
        Err(OptimError::CostUnreachable {
            cost,
            reached: ev.cost,
            detail: "the cost reached with the active margins held (Gauss–Newton restoration stalled)",
        })
    }

    /// The exact Hessian of `Δx0 − λ D` with respect to the flat coefficients (row-major
    /// `2NK × 2NK`), on `nodes` trapezoid nodes; the optimiser's Newton steps use it.
    pub fn lagrangian_hessian_of(
        &self,
        gait: &HarmonicGait,
        nodes: usize,
        lambda: f64,
    ) -> Result<Vec<Vec<f64>>, OptimError> {
        self.check_gait(gait)?;
        if nodes == 0 {
            return Err(invalid("nodes", 0.0, "at least one quadrature node"));
        }
        let h = self.lagrangian_hessian(&gait.flat(), &self.grid(nodes), lambda)?;
        Ok((0..h.nrows())
            .map(|i| (0..h.ncols()).map(|j| h[(i, j)]).collect())
            .collect())
    }

    /// Constraint rows at `x`: `∇D`, `τ(x)`, and `∇h_n` of the active margins; the minima.
    fn constraint_rows(
        &self,
        x: &[f64],
        ev: &Evaluation,
        active: &[usize],
    ) -> (Vec<Vec<f64>>, Vec<SegmentMinimum>) {
        let mins = self.minima_flat(x);
        let mut rows = vec![ev.cost_gradient.clone(), self.shift_generator(x)];
        for &n in active {
            rows.push(self.margin_vectors(n, &mins[n]).0);
        }
        (rows, mins)
    }

    /// Least-squares multipliers `y` of `∇Δx0 ≈ Σ y_i row_i` and the projected gradient.
    fn multipliers(rows: &[Vec<f64>], grad: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let m = rows.len();
        let gram: Vec<Vec<f64>> = (0..m)
            .map(|i| (0..m).map(|j| dot(&rows[i], &rows[j])).collect())
            .collect();
        let rhs: Vec<f64> = rows.iter().map(|r| dot(r, grad)).collect();
        let y = solve_small(gram, rhs).unwrap_or_else(|| vec![0.0; m]);
        let mut pg = grad.to_vec();
        for (yi, row) in y.iter().zip(rows) {
            for (p, r) in pg.iter_mut().zip(row) {
                *p -= yi * r;
            }
        }
        (y, pg)
    }

    /// One Newton–KKT solve at `cost` from `x0` (see the module docs): a trust-region Newton
    /// method in the null space of the active constraints, each step restored onto them.
    fn newton(
        &self,
        x0: &[f64],
        cost: f64,
        g: &Grid,
        tol: f64,
        max_iter: usize,
        mut active: Vec<usize>,
    ) -> Result<Run, OptimError> {
        let nd = self.dim();
        let (mut x, mut ev) = self.restore(x0, cost, g, &mut active)?;
        let mut radius = 0.25 * norm(&x);
        let mut last = (f64::INFINITY, f64::INFINITY);
        let mut iter = 0;
        // (Hessian data) reused while steps are rejected
        while iter <= max_iter {
            let (rows, mins) = self.constraint_rows(&x, &ev, &active);
            let (y, pg) = Self::multipliers(&rows, &ev.displacement_gradient);
            let xn = norm(&x);
            let rel = norm(&pg) * xn / ev.displacement.abs().max(f64::MIN_POSITIVE);
            let residual = (ev.cost - cost).abs() / cost;
            last = (rel, residual);
            if rel <= tol && residual <= 1e-12 {
                // a margin whose multiplier says "the interior is better" leaves the set
                let wrong = (0..active.len())
                    .filter(|i| y[2 + i] > 0.0)
                    .max_by(|a, b| y[2 + a].total_cmp(&y[2 + b]));
                match wrong {
                    Some(i) if iter < max_iter => {
                        active.remove(i);
                        iter += 1;
                        continue;
                    }
                    _ => {
                        return Ok(Run {
                            x,
                            eval: ev,
                            active,
                            iterations: iter,
                        });
                    }
                }
            }
            if iter == max_iter {
                break;
            }
            iter += 1;
            // the Hessian of the Lagrangian and the margins' curvature
            let lambda = y[0];
            let mut hs = self.lagrangian_hessian(&x, g, lambda)?;
            for (i, &n) in active.iter().enumerate() {
                let m = &mins[n];
                if m.curvature > 0.0 {
                    let (_, psi) = self.margin_vectors(n, m);
                    let nu = y[2 + i];
                    for a in 0..nd {
                        for b in 0..nd {
                            hs[(a, b)] += nu * psi[a] * psi[b] / m.curvature;
                        }
                    }
                }
            }
            // null space of the constraint rows: the last columns of Q in rowsᵀ = QR
            let basis = orthonormal(&rows);
            let mcount = basis.len();
            let at = Mat::<f64>::from_fn(nd, mcount, |i, j| basis[j][i]);
            let q = at.qr().compute_Q();
            let z = q.subcols(mcount, nd - mcount).to_owned();
            // normal step onto the linearised constraints (zero after an exact restoration)
            let mut r = vec![ev.cost - cost, 0.0];
            for &n in &active {
                r.push(mins[n].stretch - self.margin);
            }
            let dn = min_norm_step(&rows, &r).unwrap_or_else(|| vec![0.0; nd]);
            let dn_m = Mat::<f64>::from_fn(nd, 1, |i, _| dn[i]);
            let g_m = Mat::<f64>::from_fn(nd, 1, |i, _| ev.displacement_gradient[i]);
            let hr = z.transpose() * &hs * &z;
            let gt = z.transpose() * (&g_m + &hs * &dn_m);
            let evd = hr.self_adjoint_eigen(Side::Lower).map_err(|_| {
                OptimError::EigenSolver("the reduced Hessian eigensolver did not converge".into())
            })?;
            let (u, sv) = (evd.U(), evd.S());
            let k = nd - mcount;
            let s: Vec<f64> = (0..k).map(|i| sv[i]).collect();
            let ug_m = u.transpose() * &gt;
            let ug: Vec<f64> = (0..k).map(|i| ug_m[(i, 0)]).collect();
            let pg_norm = norm(&pg);
            let mut accepted = false;
            for _ in 0..40 {
                let (coef, predicted) = trust_region_step(&s, &ug, radius);
                let coef_m = Mat::<f64>::from_fn(k, 1, |i, _| coef[i]);
                let dt = &z * (u * &coef_m);
                let dx: Vec<f64> = (0..nd).map(|i| dn[i] + dt[(i, 0)]).collect();
                let step = norm(&coef);
                let trial: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
                let mins_t = self.minima_flat(&trial);
                if mins_t.iter().all(|m| m.stretch > 0.0) {
                    let crossed: Vec<usize> = (0..self.segments)
                        .filter(|n| mins_t[*n].stretch < self.margin && !active.contains(n))
                        .collect();
                    if !crossed.is_empty() {
                        // the step reaches new margins: they join the set, the step is redone
                        active.extend(crossed);
                        break;
                    }
                    let mut act_t = active.clone();
                    if let Ok((xt, evt)) = self.restore(&trial, cost, g, &mut act_t) {
                        let actual = evt.displacement - ev.displacement;
                        let ratio = actual / predicted.max(f64::MIN_POSITIVE);
                        // below the rounding of Δx0 the gradient decides
                        let flat = actual.abs() <= 1e-13 * ev.displacement.abs();
                        let ok = if flat {
                            let (rows_t, _) = self.constraint_rows(&xt, &evt, &act_t);
                            let (_, pg_t) = Self::multipliers(&rows_t, &evt.displacement_gradient);
                            norm(&pg_t) < pg_norm
                        } else {
                            ratio > 1e-4
                        };
                        if ok {
                            if !flat && ratio > 0.75 && step >= 0.99 * radius {
                                radius = (2.0 * radius).min(xn);
                            } else if !flat && ratio < 0.25 {
                                radius = 0.5 * step;
                            }
                            x = xt;
                            ev = evt;
                            active = act_t;
                            accepted = true;
                            break;
                        }
                    }
                }
                radius = 0.25 * step.min(radius);
                if radius <= 1e-15 * xn {
                    break;
                }
            }
            if !accepted && radius <= 1e-15 * xn {
                break;
            }
        }
        Err(OptimError::NotConverged {
            what: format!("Newton–KKT at cost {cost}"),
            iterations: iter,
            gradient: last.0,
            constraint: last.1,
        })
    }
}

/// The trust-region step of the model `m(d) = gᵀd + ½ dᵀ diag(s) d` (maximised) in the
/// eigenbasis: `d = g/(σ − s)` with the smallest `σ ≥ max(0, max s)` (strictly above, if
/// any `s ≥ 0`) that keeps `‖d‖ ≤ radius`; returns `d` and the predicted increase `m(d)`.
fn trust_region_step(s: &[f64], g: &[f64], radius: f64) -> (Vec<f64>, f64) {
    let top = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let scale = s
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let step = |sigma: f64| -> Vec<f64> {
        s.iter()
            .zip(g)
            .map(|(si, gi)| gi / (sigma - si).max(1e-14 * scale))
            .collect()
    };
    let len = |sigma: f64| norm(&step(sigma));
    let mut sigma = if top < 0.0 { 0.0 } else { top + 1e-10 * scale };
    if len(sigma) > radius {
        // ‖d(σ)‖ decreases in σ: bracket and solve ‖d(σ)‖ = radius (1/‖d‖ is nearly linear)
        let mut lo = sigma;
        let mut hi = sigma + scale.max(norm(g) / radius);
        while len(hi) > radius {
            hi = lo + 2.0 * (hi - lo);
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if len(mid) > radius {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-12 * hi {
                break;
            }
        }
        sigma = hi;
    }
    let d = step(sigma);
    let predicted: f64 = d
        .iter()
        .zip(g)
        .zip(s)
        .map(|((di, gi), si)| gi * di + 0.5 * si * di * di)
        .sum();
    (d, predicted)
}

/// Rotates every harmonic of the flat gait `x` as `ε(t) ↦ ε(t + t₀)`.
fn time_shift(x: &[f64], segments: usize, harmonics: usize, omega: f64, t0: f64) -> Vec<f64> {
    let mut y = x.to_vec();
    for n in 0..segments {
        for k in 0..harmonics {
            let i = (n * harmonics + k) * 2;
            let (s, c) = (omega * (k + 1) as f64 * t0).sin_cos();
            let (a, b) = (x[i], x[i + 1]);
            y[i] = a * c + b * s;
            y[i + 1] = b * c - a * s;
        }
    }
    y
}

impl NonlinearProblem {
    /// The doubling difference `max(|Δ(M) − Δ(2M)|/|Δ(2M)|, |D(M) − D(2M)|/D(2M))` at `x`.
    fn doubling(&self, x: &[f64], nodes: usize) -> Result<f64, OptimError> {
        let a = self.eval_flat(x, &self.grid(nodes))?;
        let b = self.eval_flat(x, &self.grid(2 * nodes))?;
        let scale = b.displacement.abs().max(1e-300);
        Ok(((a.displacement - b.displacement).abs() / scale)
            .max((a.cost - b.cost).abs() / b.cost.max(1e-300)))
    }

    /// The smallest node count `≥ nodes` (doubling) whose doubling difference at `x` is within
    /// [`QUADRATURE_TOLERANCE`].
    fn nodes_for(&self, x: &[f64], mut nodes: usize) -> Result<usize, OptimError> {
        while nodes < MAX_NODES && self.doubling(x, nodes)? > QUADRATURE_TOLERANCE {
            nodes *= 2;
        }
        Ok(nodes)
    }

    /// Continuation in the cost from `c_start` to `cost`, each stage started from the last
    /// optimum; returns the final run and the number of stages.
    fn continuation(
        &self,
        x_start: &[f64],
        c_start: f64,
        cost: f64,
        g: &Grid,
        opts: &SolveOptions,
    ) -> Result<(Run, usize), OptimError> {
        let stage_tol = opts.tolerance.max(1e-7);
        let mut run = self.newton(
            x_start,
            c_start,
            g,
            if c_start >= cost {
                opts.tolerance
            } else {
                stage_tol
            },
            opts.max_iterations,
            vec![],
        )?;
        let mut c = c_start;
        let mut stages = 1;
        let mut factor: f64 = 16.0;
        let mut iterations = run.iterations;
        while c < cost {
            let next = (c * factor).min(cost);
            let tol = if next >= cost {
                opts.tolerance
            } else {
                stage_tol
            };
            let pred: Vec<f64> = run.x.iter().map(|v| v * (next / c).sqrt()).collect();
            match self.newton(&pred, next, g, tol, opts.max_iterations, run.active.clone()) {
                Ok(r) => {
                    iterations += r.iterations;
                    run = r;
                    c = next;
                    stages += 1;
                    factor = (factor * 2.0).min(16.0);
                }
                Err(e) => {
                    factor = factor.sqrt();
                    if factor < 1.01 {
                        return Err(e);
                    }
                }
            }
        }
        run.iterations = iterations;
        Ok((run, stages))
    }

    /// Solves problem (29) at cost `c` (see the module docs): three starts, the best returned
    /// with the evidence of its convergence. Fails with [`OptimError::NotConverged`] when no
    /// start converges and with [`OptimError::CostUnreachable`] when no admissible gait along
    /// the way reaches `c`.
    pub fn solve(&self, cost: f64, opts: &SolveOptions) -> Result<NonlinearOptimum, OptimError> {
        self.check_cost(cost)?;
        if !(opts.tolerance > 0.0 && opts.tolerance < 1.0) {
            return Err(invalid("tolerance", opts.tolerance, "0 < tolerance < 1"));
        }
        let (n, kk) = (self.segments, self.harmonics);
        let omega = TAU / self.period;
        let (unit, per_cost) = self.eigen_gait_and_prediction(1.0)?;
        let unit = unit.flat();
        let amp = self
            .minima_flat(&unit)
            .iter()
            .map(|m| 1.0 - m.stretch)
            .fold(0.0, f64::max);
        // the eigen gait at its largest strain 0.01, and at the target cost
        let small: Vec<f64> = unit.iter().map(|v| v * 0.01 / amp).collect();
        let mut nodes = self.nodes_for(&small, self.initial_nodes())?;
        let (eig_at_c, _) = self.scale_to(&unit, cost, &self.grid(nodes), 1.0).map_err(|e| match e {
            OptimError::CostUnreachable { cost, reached, .. } => OptimError::CostUnreachable {
                cost,
                reached,
                detail: "the largest cost of the eigen gait before its most contracted point reaches the margin (the gain over it is undefined beyond)",
            },
            other => other,
        })?;
        let eig_x: Vec<f64> = unit.iter().map(|v| v * eig_at_c).collect();
        nodes = self.nodes_for(&eig_x, nodes)?;
        let mut state = 0x5eed_0f6a_u64;
        let mut perturbed = eig_x.clone();
        let noise: Vec<f64> = (0..perturbed.len())
            .map(|_| (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
            .collect();
        let f = 0.1 * norm(&eig_x) / norm(&noise);
        perturbed
            .iter_mut()
            .zip(&noise)
            .for_each(|(p, z)| *p += f * z);
        let starts: [(&'static str, &[f64]); 3] = [
            ("continuation from the eigen gait", &small),
            ("eigen gait rescaled to the cost", &eig_x),
            ("perturbed eigen gait", &perturbed),
        ];
        // the starts are independent: in parallel, collected in order (same result on any
        // thread count)
        // per start: the run and its continuation stages, and the node count it ended on
        type Outcome = (Result<(Run, usize), OptimError>, usize);
        let runs: Vec<Outcome> = starts
            .par_iter()
            .enumerate()
            .map(|(which, (_, x0))| {
                // solve, then refine the nodes until the doubling check passes
                let mut m = nodes;
                let result = (|| -> Result<(Run, usize), OptimError> {
                    let g = self.grid(m);
                    let c0 = self.eval_flat(x0, &g)?.cost;
                    let (mut run, stages) = if which == 0 && c0 < cost {
                        self.continuation(x0, c0, cost, &g, opts)?
                    } else {
                        let start = if which == 0 { &eig_x } else { *x0 };
                        let run = self.newton(
                            start,
                            cost,
                            &g,
                            opts.tolerance,
                            opts.max_iterations,
                            vec![],
                        )?;
                        (run, 1)
                    };
                    while m < MAX_NODES && self.doubling(&run.x, m)? > QUADRATURE_TOLERANCE {
                        m *= 2;
                        let g = self.grid(m);
                        let it = run.iterations;
                        run = self.newton(
                            &run.x,
                            cost,
                            &g,
                            opts.tolerance,
                            opts.max_iterations,
                            run.active.clone(),
                        )?;
                        run.iterations += it;
                    }
                    Ok((run, stages))
                })();
                (result, m)
            })
            .collect();
        let mut reports = Vec::new();
        let mut best: Option<(Run, usize)> = None;
        let mut first_error = None;
        for ((name, _), (result, m)) in starts.iter().zip(runs) {
            match result {
                Ok((run, stages)) => {
                    reports.push(StartReport {
                        name,
                        displacement: Some(run.eval.displacement),
                        iterations: run.iterations,
                        failure: None,
                    });
                    // a later start replaces an earlier one only if it is better beyond rounding
                    if best.as_ref().is_none_or(|(b, _)| {
                        run.eval.displacement - b.eval.displacement
                            > 1e-12 * b.eval.displacement.abs()
                    }) {
                        nodes = m;
                        best = Some((run, stages));
                    }
                }
                Err(e) => {
                    reports.push(StartReport {
                        name,
                        displacement: None,
                        iterations: 0,
                        failure: Some(e.to_string()),
                    });
                    first_error.get_or_insert(e);
                }
            }
        }
        let Some((run, stages)) = best else {
            return Err(first_error.expect("a start failed"));
        };
        let top = run.eval.displacement;
        let starts_agreeing = reports
            .iter()
            .filter(|r| {
                r.displacement
                    .is_some_and(|d| (d - top).abs() <= 1e-9 * top.abs())
            })
            .count();
        // the share of ∫ε̇·ε̇ dt in each harmonic (invariant under time shifts)
        let mut energy = vec![0.0; kk];
        for i in 0..n {
            for k in 0..kk {
                let j = (i * kk + k) * 2;
                energy[k] += ((k + 1) as f64).powi(2) * (run.x[j].powi(2) + run.x[j + 1].powi(2));
            }
        }
        let total: f64 = energy.iter().sum();
        let harmonic_content: Vec<f64> = energy.iter().map(|e| e / total).collect();
        let dominant = (0..kk)
            .max_by(|a, b| harmonic_content[*a].total_cmp(&harmonic_content[*b]))
            .unwrap_or(0);
        // canonical time origin: segment 1's dominant harmonic is ρ sin(kωt + 0)
        let j1 = dominant * 2;
        let theta1 = run.x[j1].atan2(run.x[j1 + 1]);
        let kw = omega * (dominant + 1) as f64;
        let shifted = time_shift(&run.x, n, kk, omega, -theta1 / kw);
        let g = self.grid(nodes);
        let mut act = run.active.clone();
        let (x, ev) = self.restore(&shifted, cost, &g, &mut act)?;
        let (rows, mins) = self.constraint_rows(&x, &ev, &act);
        let (y, pg) = Self::multipliers(&rows, &ev.displacement_gradient);
        let gradient_norm = norm(&pg) * norm(&x) / ev.displacement.abs();
        let quadrature_check = self.doubling(&x, nodes)?;
        if quadrature_check > 1e-8 {
            return Err(OptimError::NotConverged {
                what: format!(
                    "the trapezoid rule on {nodes} nodes (doubling difference {quadrature_check:.1e}: the strains are too sharp for the quadrature)"
                ),
                iterations: run.iterations,
                gradient: gradient_norm,
                constraint: (ev.cost - cost).abs() / cost,
            });
        }
        let (sc, eig_ev) = self.scale_to(&eig_x, cost, &g, 1.0)?;
        let eig_x: Vec<f64> = eig_x.iter().map(|v| v * sc).collect();
        let moduli: Vec<f64> = (0..n)
            .map(|i| x[i * kk * 2 + j1].hypot(x[i * kk * 2 + j1 + 1]))
            .collect();
        let raw: Vec<f64> = (0..n)
            .map(|i| x[i * kk * 2 + j1].atan2(x[i * kk * 2 + j1 + 1]))
            .collect();
        let phases: Vec<f64> = raw.iter().map(|t| wrap_angle(t - raw[0])).collect();
        let phase_steps: Vec<f64> = phases.windows(2).map(|w| wrap_angle(w[1] - w[0])).collect();
        let ipd = ipd_fit(&moduli, &phase_steps);
        let min_stretch = mins.iter().map(|m| m.stretch).fold(f64::INFINITY, f64::min);
        let mut active_margins: Vec<usize> = act.iter().map(|i| i + 1).collect();
        active_margins.sort_unstable();
        Ok(NonlinearOptimum {
            gait: HarmonicGait::from_flat(n, kk, &x),
            displacement: ev.displacement,
            cost: ev.cost,
            eigen_gait: HarmonicGait::from_flat(n, kk, &eig_x),
            eigen_displacement: eig_ev.displacement,
            gain: ev.displacement / eig_ev.displacement,
            linear_prediction: per_cost * cost,
            gradient_norm,
            constraint_residual: (ev.cost - cost).abs() / cost,
            iterations: run.iterations,
            continuation_stages: stages,
            starts: reports,
            starts_agreeing,
            quadrature_nodes: nodes,
            quadrature_check,
            harmonic_content,
            ipd_harmonic: dominant + 1,
            moduli,
            phases,
            phase_steps,
            ipd,
            min_stretch,
            active_margins,
            multiplier: y[0],
        })
    }
}
