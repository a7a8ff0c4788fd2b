//! Problem (29) for a heterogeneous body (issue 20): per-segment lengths `L_n`, friction
//! coefficients `μ_n`, exponents `p_n`, passive segments.
//!
//! # The problem
//!
//! Eq. (11) for the body (derived in `peristalsis_dynamics::body`) is
//! `ẋ0 = v(ε)·ε̇ + q(ε) F`, `v_k = −L_k (c_k/2 + Σ_{n>k} c_n)/C`, `q = 1/C`,
//! `c_n = μ_n L_n (1+ε_n)^{1−p_n}`, `C = Σ_n c_n`. The unknowns are the `2MK` coefficients of
//! the `M` actuated segments only (in segment order; a passive segment has `ε_n ≡ 0` and no
//! coefficients). Maximise `Δx0[ε] = ∫_0^T [v(ε)·ε̇ + F q(ε)] dt` (eq. 12 for the body) subject to
//! `D[ε] = ∫_0^T ε̇·(D(ε) + wI)ε̇ dt = c` (eq. 28 for the body, `ε̇·D(ε)ε̇` the friction power with
//! the coefficients `μ_n` as given, as [`crate::body_dissipation_matrix`]; `I` over the actuated
//! rates) and `1 + ε_n(t) ≥ m` on every actuated segment. Quadrature, optimiser, starts and
//! evidence are those of [`super`]; the start is the small-deformation body eigen gait of
//! [`crate::BodyGaitProblem`] (`A = 0`, `B = D(0) + wI`), whose `λ` gives
//! [`NonlinearOptimum::linear_prediction`].
//!
//! # Gradients for a body (eq. 11 and Appendix C re-derived)
//!
//! At one node write `e = ε(t)`, `r = ε̇(t)` over all `N` segments (0 on passive ones),
//! `c̃_n = c_n / max c` (log-domain weights of `Body::normalised_weights`, scale `s = ln max c`),
//! `C = Σ c̃_n`, `P_n = Σ_{m<n} L_m r_m`, `ρ_n = 2P_n + L_n r_n`, `R_n = Σ_{m>n} c̃_m`,
//! `a_n = 1 − p_n` (`0` on passive segments, whose weight is the constant `μ_n L_n`),
//! `c'_n = a_n c̃_n/(1+e_n)`, `c''_n = a_n(a_n − 1) c̃_n/(1+e_n)²`. Then
//! `u := v(e)·r = −ū/2`, `ū = Σ c̃_n ρ_n / C`, and
//!
//! - `∂u/∂r_m = v_m = −L_m (c̃_m/2 + R_m)/C`, `∂u/∂e_m = −½ c'_m (ρ_m − ū)/C`;
//! - `q = e^{−s}/C`, `∂q/∂e_m = −q c'_m/C`.
//!
//! The friction power (the integral of Appendix C segment by segment with `L_n`, `μ_n`,
//! `p_n`) is `d₁ = e^{s} Σ_n c̃_n φ_n`, `φ_n = κ_n² + L_n κ_n r_n + L_n² r_n²/3`, `κ_n = u + P_n`
//! (`μ_n (1+e_n)^{1−p_n} ∫_0^{L_n} (κ_n + ξ r_n)² dξ = e^{s} c̃_n φ_n`). As in [`super`], `u`
//! minimises `Φ(u) = Σ c̃_n φ_n` over rigid velocities (`∂Φ/∂u = Σ c̃_n (2κ_n + L_n r_n) = 0` is
//! eq. 11 for the body at `F = 0`), so `u` is held fixed (envelope theorem):
//!
//! - `∂d₁/∂e_m = e^{s} c'_m φ_m`,
//! - `∂d₁/∂r_m = e^{s} L_m [Σ_{n>m} c̃_n (2κ_n + L_n r_n) + c̃_m (κ_m + 2L_m r_m/3)]`,
//!
//! O(N) per node with suffix sums; `+ 2w r_m` for the control cost. Only the actuated entries
//! are pulled back through the basis (passive rates are identically 0).
//!
//! # Second derivatives for a body
//!
//! With the same notation, `∂ρ_n/∂r_m = L_m (2[m<n] + δ_nm)`:
//!
//! - `∂²ū/∂e_k∂e_m = δ_km c''_k (ρ_k − ū)/C − c'_k c'_m (ρ_k + ρ_m − 2ū)/C²`,
//!   `∂²ū/∂e_k∂r_m = (c'_k L_m / C)(δ_km + 2[k>m] − (c̃_m + 2R_m)/C)`, `∂²ū/∂r² = 0`;
//! - `∂²q/∂e_k∂e_m = q (2 c'_k c'_m/C² − δ_km c''_k/C)`;
//! - `d₁ = e^{s} min_u Φ`, Hessian `e^{s}(Φ_xx − Φ_xu Φ_uxᵀ/Φ_uu)` with `Φ_uu = 2C`,
//!   `Φ_{u e_m} = c'_m (2κ_m + L_m r_m)`, `Φ_{u r_m} = L_m (c̃_m + 2R_m)`,
//!   `Φ_{e_k e_m} = δ_km c''_k φ_k`,
//!   `Φ_{e_k r_m} = c'_k (L_m (2κ_k + L_k r_k)[m<k] + δ_km (L_k κ_k + 2L_k² r_k/3))`,
//!   `Φ_{r_k r_m} = L_k L_m (2R_{max(k,m)} + c̃_m[k<m] + c̃_k[m<k] + (2/3)δ_km c̃_k)`.
//!
//! With `L_n = L`, `μ_n = 1`, `p_n = p` every formula is the homogeneous one of [`super`]
//! (`c̃ = w̃`, `ρ_body = L ρ`, `e^{s_body} = L e^{s}`).
//!
//! # The homogeneous case
//!
//! A body for which `Body::is_uniform` holds with `μ = 1` runs the homogeneous arithmetic of
//! [`NonlinearProblem::new`] (same bits: it *is* that problem). Any other body — a uniform one
//! with `μ ≠ 1` included — runs the body arithmetic above. Its cost carries `μ`, so a uniform
//! body of coefficient `μ` at `(w, c)` is the homogeneous problem with coefficient `μ` at
//! `(w/μ, c/μ)`: the same `Δx0` and gait, the cost `μ` times (tested to rounding, and the body
//! arithmetic at `μ = 1` against the homogeneous one).
//!
//! # Small deformations
//!
//! The quadratic parts of `Δx0` and `D` at `ε → 0` are `∫ ε̇·V_A ε dt` and `∫ ε̇·G_A ε̇ dt` with the
//! body matrices of [`crate::body_v_matrix`], [`crate::body_g_matrix`], so the expansion of
//! [`super`] ("Small costs") holds with `R₂` their Rayleigh quotient: the eigen gait's exact
//! `Δx0` over the prediction `λ c T/2π` is `1 + O(c)` (the cubic terms average to zero on first
//! harmonics), and the optimum's gain over the eigen gait is `1 + O(c)` with `K ≥ 2` (tested).

use super::*;
use peristalsis_dynamics::Body;

/// The body data of a [`NonlinearProblem`] on a heterogeneous body.
#[derive(Debug, Clone)]
pub(super) struct BodyTerms {
    pub(super) body: Body,
    /// The actuated segments' indices `0..N`, ascending (row `j` of a gait is segment
    /// `actuated[j] + 1`).
    pub(super) actuated: Vec<usize>,
    /// `1 − p_n` on actuated segments, `0` on passive ones.
    pub(super) slope: Vec<f64>,
}

impl NonlinearProblem {
    /// [`NonlinearProblem::cost_bound`] for a body: with `|ε̇| ≤ ρ̇ := Kω(K+1)(1−m)/2` on the
    /// actuated segments and `u = 0` in the friction power,
    /// `d₁ ≤ ρ̇² Σ_n μ_n w_n^max L_n (Σ_{j≤n} L_j)²`, `w_n^max = m^{1−p_n}` (`p_n > 1`),
    /// `(1 + K(1−m))^{1−p_n}` (`p_n < 1`), `1` (`p_n = 1` or passive); plus `w M ρ̇²`.
    pub(super) fn body_cost_bound(&self, b: &BodyTerms) -> f64 {
        let (kf, m1) = (self.harmonics as f64, 1.0 - self.margin);
        let omega = TAU / self.period;
        let rate = kf * omega * (kf + 1.0) * m1 / 2.0;
        let (len, mus) = (b.body.lengths(), b.body.mus());
        let mut reach = 0.0;
        let mut sum = 0.0;
        for i in 0..b.body.segments() {
            reach += len[i];
            let p = 1.0 - b.slope[i];
            let wmax = if b.slope[i] == 0.0 {
                1.0
            } else if p > 1.0 {
                self.margin.powf(1.0 - p)
            } else {
                (1.0 + kf * m1).powf(1.0 - p)
            };
            sum += mus[i] * wmax * len[i] * reach * reach;
        }
        self.period * rate * rate * (sum + self.w * self.segments as f64)
    }

    /// The small-deformation optimum of the body ([`crate::BodyGaitProblem`], `A = 0`,
    /// `B = G`, harmonic 1) on the actuated segments, and its predicted displacement.
    pub(super) fn body_eigen_gait(
        &self,
        b: &BodyTerms,
        c_lin: f64,
    ) -> Result<(HarmonicGait, f64), OptimError> {
        let g = crate::BodyGaitProblem {
            body: b.body.clone(),
            w: self.w,
            period: self.period,
            cost: c_lin,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        }
        .solve_with(Solver::Auto)?
        .gait;
        let mut cos = vec![vec![0.0; self.harmonics]; self.segments];
        let mut sin = vec![vec![0.0; self.harmonics]; self.segments];
        for n in 0..self.segments {
            let (s, c) = g.phases[n].sin_cos();
            cos[n][0] = g.moduli[n] * s;
            sin[n][0] = g.moduli[n] * c;
        }
        Ok((HarmonicGait { cos, sin }, g.predicted_displacement))
    }
}

/// Problem (29) on a heterogeneous body (module docs).
#[derive(Debug, Clone)]
pub struct BodyNonlinearProblem {
    body: Body,
    problem: NonlinearProblem,
}

/// The optimum of a body: [`NonlinearOptimum`] on the actuated segments and its embedding.
#[derive(Debug, Clone)]
pub struct BodyNonlinearOptimum {
    /// The optimum with rows for the actuated segments, in order (`optimum.gait.cos[j]` is
    /// segment `actuated[j] + 1`'s; moduli, phases relative to the first actuated segment, phase
    /// steps between consecutive actuated segments and the IPD fit likewise), except
    /// `optimum.active_margins`, which are segment numbers `1..=N`.
    pub optimum: NonlinearOptimum,
    /// The actuated segments' indices `0..N`.
    pub actuated: Vec<usize>,
    /// The optimum and the rescaled eigen gait over all `N` segments (zero rows on passive ones).
    pub gait: HarmonicGait,
    pub eigen_gait: HarmonicGait,
    /// `ρ_n`, `ϑ_n` of the dominant harmonic for all `N` segments (0 on passive ones).
    pub moduli: Vec<f64>,
    pub phases: Vec<f64>,
}

impl BodyNonlinearProblem {
    /// Validates as [`NonlinearProblem::new`] (`w`, `period`, `harmonics`, `force`, `margin`
    /// named in the errors) and the body: at least two actuated segments
    /// ([`OptimError::TooFewActuated`]), finite actuated exponents
    /// ([`OptimError::InfiniteSegmentExponent`]), not all actuated `p_n = 1`
    /// ([`OptimError::NoMotion`]).
    pub fn new(
        body: Body,
        w: f64,
        period: f64,
        harmonics: usize,
        force: f64,
        margin: f64,
    ) -> Result<Self, OptimError> {
        let actuated = crate::matrices::actuated_for_matrices(&body)?;
        let exps = body.exponents();
        let law = actuated
            .iter()
            .map(|&i| exps[i])
            .find(|e| !e.is_neutral())
            .ok_or(OptimError::NoMotion)?;
        if body.is_uniform()
            && let Some((length, friction, mu)) = body.homogeneous()
            && mu == 1.0
        {
            let problem = NonlinearProblem::new(
                body.segments(),
                length,
                friction,
                w,
                period,
                harmonics,
                force,
                1.0,
                margin,
            )?;
            return Ok(Self { body, problem });
        }
        let mean = body.total_length() / body.segments() as f64;
        let mut problem = NonlinearProblem::new(
            actuated.len(),
            mean,
            law,
            w,
            period,
            harmonics,
            force,
            1.0,
            margin,
        )?;
        let slope = (0..body.segments())
            .map(|i| {
                if body.is_passive(i) {
                    0.0
                } else {
                    1.0 - exps[i].p()
                }
            })
            .collect();
        problem.body = Some(BodyTerms {
            body: body.clone(),
            actuated,
            slope,
        });
        Ok(Self { body, problem })
    }

    pub fn body(&self) -> &Body {
        &self.body
    }

    /// Whether the homogeneous arithmetic runs (a uniform body with `μ = 1`; module docs).
    pub fn is_homogeneous(&self) -> bool {
        self.problem.body.is_none()
    }

    /// The actuated segments' indices `0..N` (the rows of a restricted gait).
    pub fn actuated(&self) -> Vec<usize> {
        self.body.actuated_indices()
    }

    /// The problem on the actuated coefficients: its `segments` is the number `M` of actuated
    /// segments, and its gaits have `M` rows ([`NonlinearProblem::evaluate`],
    /// [`NonlinearProblem::minima`], [`NonlinearProblem::eigen_gait`],
    /// [`NonlinearProblem::lagrangian_hessian_of`], [`NonlinearProblem::cost_bound`] are the
    /// body's).
    pub fn problem(&self) -> &NonlinearProblem {
        &self.problem
    }

    /// A gait of `M` rows (actuated segments) extended to all `N` segments with zero rows.
    pub fn embed(&self, gait: &HarmonicGait) -> HarmonicGait {
        let (n, kk) = (self.body.segments(), gait.harmonics());
        let mut cos = vec![vec![0.0; kk]; n];
        let mut sin = vec![vec![0.0; kk]; n];
        for (j, &i) in self.actuated().iter().enumerate() {
            cos[i] = gait.cos[j].clone();
            sin[i] = gait.sin[j].clone();
        }
        HarmonicGait { cos, sin }
    }

    /// The actuated rows of a gait of `N` rows, refusing a passive segment with a non-zero
    /// coefficient (parameter `coefficients`, the value given); a gait of `M` rows as it is.
    pub fn restrict(&self, gait: &HarmonicGait) -> Result<HarmonicGait, OptimError> {
        let act = self.actuated();
        if gait.segments() == act.len() || gait.segments() != self.body.segments() {
            return Ok(gait.clone());
        }
        for i in (0..self.body.segments()).filter(|&i| self.body.is_passive(i)) {
            if let Some(v) = gait.cos[i]
                .iter()
                .chain(gait.sin.get(i).into_iter().flatten())
                .find(|v| **v != 0.0)
            {
                return Err(invalid(
                    "coefficients",
                    *v,
                    "zero coefficients on every passive segment (its strain is identically 0)",
                ));
            }
        }
        Ok(HarmonicGait {
            cos: act.iter().map(|&i| gait.cos[i].clone()).collect(),
            sin: act.iter().map(|&i| gait.sin[i].clone()).collect(),
        })
    }

    /// `Δx0`, `D` and their gradients (in the actuated coefficients) of a gait of `N` rows
    /// (zero on passive segments) or `M` rows, on `nodes` trapezoid nodes.
    pub fn evaluate(&self, gait: &HarmonicGait, nodes: usize) -> Result<Evaluation, OptimError> {
        self.problem.evaluate(&self.restrict(gait)?, nodes)
    }

    /// Solves problem (29) for the body at cost `c` ([`NonlinearProblem::solve`] on the actuated
    /// coefficients).
    pub fn solve(
        &self,
        cost: f64,
        opts: &SolveOptions,
    ) -> Result<BodyNonlinearOptimum, OptimError> {
        let mut optimum = self.problem.solve(cost, opts)?;
        let actuated = self.actuated();
        let n = self.body.segments();
        optimum.active_margins = optimum
            .active_margins
            .iter()
            .map(|j| actuated[j - 1] + 1)
            .collect();
        let (mut moduli, mut phases) = (vec![0.0; n], vec![0.0; n]);
        for (j, &i) in actuated.iter().enumerate() {
            moduli[i] = optimum.moduli[j];
            phases[i] = optimum.phases[j];
        }
        Ok(BodyNonlinearOptimum {
            gait: self.embed(&optimum.gait),
            eigen_gait: self.embed(&optimum.eigen_gait),
            optimum,
            actuated,
            moduli,
            phases,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The body arithmetic on a uniform body with `μ = 1` agrees with the homogeneous one to
    /// rounding (values and gradients, relative 1e-13: a few ulps of the O(N) sums).
    #[test]
    fn body_arithmetic_on_a_uniform_body_is_the_homogeneous_one() {
        for (n, l, p, w, force) in [(5, 0.7, 4.0, 0.5, 0.3), (3, 1.3, 0.2, 0.0, -0.8)] {
            let friction = PModel::new(p).unwrap();
            let hom = NonlinearProblem::new(n, l, friction, w, 1.1, 2, force, 1.0, 0.1).unwrap();
            let body = Body::uniform(n, l, friction, 1.0).unwrap();
            let mut general = hom.clone();
            general.body = Some(BodyTerms {
                body,
                actuated: (0..n).collect(),
                slope: vec![1.0 - p; n],
            });
            let x: Vec<f64> = (0..4 * n)
                .map(|i| 0.1 * (1.3 * i as f64 + 0.2).sin())
                .collect();
            let g = hom.grid(64);
            let (a, b) = (
                hom.eval_flat(&x, &g).unwrap(),
                general.eval_flat(&x, &g).unwrap(),
            );
            let close = |u: f64, v: f64, s: f64| (u - v).abs() <= 1e-13 * s;
            assert!(close(a.displacement, b.displacement, a.displacement.abs()));
            assert!(close(a.cost, b.cost, a.cost));
            let sd = norm(&a.displacement_gradient);
            let sc = norm(&a.cost_gradient);
            for i in 0..x.len() {
                assert!(close(
                    a.displacement_gradient[i],
                    b.displacement_gradient[i],
                    sd
                ));
                assert!(close(a.cost_gradient[i], b.cost_gradient[i], sc));
            }
            let (ha, hb) = (
                hom.lagrangian_hessian(&x, &g, 0.7).unwrap(),
                general.lagrangian_hessian(&x, &g, 0.7).unwrap(),
            );
            let mut scale: f64 = 0.0;
            for i in 0..x.len() {
                for j in 0..x.len() {
                    scale = scale.max(ha[(i, j)].abs());
                }
            }
            for i in 0..x.len() {
                for j in 0..x.len() {
                    assert!(close(ha[(i, j)], hb[(i, j)], scale), "H[{i}][{j}]");
                }
            }
            assert!(close(
                hom.cost_bound(),
                general.cost_bound(),
                hom.cost_bound()
            ));
        }
    }
}
