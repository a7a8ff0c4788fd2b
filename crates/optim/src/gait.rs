//! Optimal gaits in the small-deformation regime (section 2.2, eqs. 20–25; section 3.2).
//!
//! For `ε(t) = Re(a e^{2πikt/T})`, `a ∈ ℂᴺ`, averaging over a period gives
//! `∫_0^T ε̇·Vε dt = −πk a^H (iV) a` and
//! `∫_0^T (Aε·ε + Bε̇·ε̇) dt = (T/2) a^H M_k a`, `M_k = A + (2πk/T)² B`.
//! A general periodic gait is a sum of harmonics and both functionals are sums over `k` of
//! these terms (the cross terms average to zero), so the cost can be spent on any mix of
//! harmonics and the displacement is a weighted sum of the per-harmonic optima: the optimum
//! puts the whole cost `c` on the best single harmonic (the paper's "difficult" case A, B ≠ 0
//! is therefore a one-dimensional search over `k`). For harmonic `k`, with `e` the eigenvector
//! of the largest eigenvalue `λ_k` of `iV e = λ M_k e` (`e^H M_k e = 1`), the optimum is
//! `a = |α| ē` (moving right) or `a = |α| e` (moving left), `|α|² = 2c/T`, and
//!
//! **predicted displacement per period `Δx0 = 2π k λ_k c / T`.**
//!
//! Special cases: `A = 0` (the paper's main case, `B = G`): `k* = 1` and, with `λ_B` the
//! eigenvalue of `(iV, B)`, `Δx0 = λ_B c T / (2π)`; `B = 0` with the frequency prescribed
//! (`k = 1`, eq. 23): `Δx0 = 2π λ_A c / T`. When both are non-zero, `λ_k ≤ λ_B (T/2πk)²`
//! bounds `Δ_k ≤ λ_B c T/(2πk)`, which ends the search over `k`.
//!
//! The gait is reported as `ε_n(t) = ρ_n sin(2πkt/T + ϑ_n)` (eq. 25) with the phase of segment
//! 1 set to zero (a time shift, equally optimal).

use crate::OptimError;
use crate::eigen::{Eigenpair, largest_eigenpair};
use crate::matrices::{g_matrix, v_matrix};
use crate::structured::{Cost, StructuredPencil};
use faer::{Mat, c64};
use peristalsis_friction::PModel;
use std::f64::consts::{PI, TAU};

/// Which eigensolver runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// Cholesky reduction and a dense symmetric eigensolve, O(N³) ([`crate::eigen`]).
    Dense,
    /// Fourier modes plus the rank-2 edge correction, O(N log N) ([`crate::structured`]).
    Structured,
    /// `Structured` from [`AUTO_THRESHOLD`] segments on, `Dense` below.
    #[default]
    Auto,
}

/// The segment count from which `Solver::Auto` uses the structured solver: measured with
/// `cargo bench --bench structured` (`crossover/*`, `benches/README.md`), the two cost the
/// same near N ≈ 26–27 on the reference machine (three series, after the branch-free count
/// kernel and the LDLᴴ inertia; it was 43–44 before).
pub const AUTO_THRESHOLD: usize = 27;

impl Solver {
    /// `Dense` or `Structured` for `n` segments.
    pub fn resolve(self, n: usize) -> Solver {
        match self {
            Solver::Auto if n >= AUTO_THRESHOLD => Solver::Structured,
            Solver::Auto => Solver::Dense,
            s => s,
        }
    }
}

/// A quadratic cost term of eq. (17).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostMatrix {
    Zero,
    Identity,
    /// `G = D(0) + w I` (section 3.2).
    Dissipation,
}

/// The optimal-control problem.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitProblem {
    pub segments: usize,
    pub length: f64,
    pub friction: PModel,
    /// Weight `w` of the control cost in `G = D(0) + w I`.
    pub w: f64,
    pub period: f64,
    /// The cost `c` of eq. (17) per period.
    pub cost: f64,
    pub a: CostMatrix,
    pub b: CostMatrix,
}

/// The identical-phase-difference fit of section 3.2 (eqs. 32–33, Figure 6).
#[derive(Debug, Clone, PartialEq)]
pub struct IpdFit {
    /// `ρ̄`: mean modulus.
    pub rho: f64,
    /// `ϑ*`: fitted phase step (least squares on the unwrapped phases).
    pub step: f64,
    /// `ϑ₀` with `ϑ_n ≈ nϑ* + ϑ₀`, `n = 1..N`.
    pub theta0: f64,
    /// `|ρ_n e^{iϑ_n} − ρ̄ e^{i(nϑ*+ϑ₀)}| / ρ_n` per segment.
    pub relative_errors: Vec<f64>,
    pub max_relative_error: f64,
}

/// The optimal gait and its diagnostics.
#[derive(Debug, Clone)]
pub struct OptimalGait {
    /// Top eigenpair of `(iV, M)` for the cost matrix `M` used (`B` if `A = 0`, `A` if `B = 0`,
    /// `A + (2πk*/T)² B` otherwise).
    pub eigen: Eigenpair,
    /// The optimal harmonic `k*`.
    pub harmonic: usize,
    /// Complex amplitudes of the right-moving gait, `ε_n(t) = Re(a_n e^{2πik*t/T})`.
    pub amplitudes: Vec<c64>,
    /// `ρ_n`, `ϑ_n` of `ε_n(t) = ρ_n sin(2πk*t/T + ϑ_n)`, `ϑ_1 = 0`.
    pub moduli: Vec<f64>,
    pub phases: Vec<f64>,
    /// `ϑ_{n+1} − ϑ_n` wrapped to `(−π, π]`.
    pub phase_steps: Vec<f64>,
    pub ipd: IpdFit,
    /// `2πk*λc/T`, the small-deformation displacement per period (to the right).
    pub predicted_displacement: f64,
    /// `(k, Δ_k)` for every harmonic examined.
    pub harmonics_examined: Vec<(usize, f64)>,
}

/// Wraps an angle to `(−π, π]`.
pub fn wrap_angle(x: f64) -> f64 {
    let mut y = x.rem_euclid(TAU);
    if y > PI {
        y -= TAU;
    }
    y
}

/// [`wrap_angle`] for a difference of two angles in `(−π, π]`, i.e. `x ∈ (−2π, 2π)`: one
/// comparison instead of a floating-point remainder.
#[inline]
fn wrap_difference(x: f64) -> f64 {
    if x > PI {
        x - TAU
    } else if x <= -PI {
        x + TAU
    } else {
        x
    }
}

fn cost_matrix(kind: CostMatrix, g: &Mat<f64>) -> Option<Mat<f64>> {
    let n = g.nrows();
    match kind {
        CostMatrix::Zero => None,
        CostMatrix::Identity => Some(Mat::identity(n, n)),
        CostMatrix::Dissipation => Some(g.clone()),
    }
}

fn name(kind: CostMatrix, role: &'static str) -> &'static str {
    match (kind, role) {
        (CostMatrix::Dissipation, "a") => "A = G = D(0) + w·I",
        (CostMatrix::Dissipation, _) => "B = G = D(0) + w·I",
        (_, "a") => "A",
        _ => "B",
    }
}

impl GaitProblem {
    fn validate(&self) -> Result<(), OptimError> {
        for (name, v) in [("period", self.period), ("cost", self.cost)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(OptimError::InvalidParameter {
                    name,
                    value: v,
                    allowed: "a finite number > 0",
                });
            }
        }
        if self.friction.is_neutral() {
            return Err(OptimError::NoMotion);
        }
        if self.a == CostMatrix::Zero && self.b == CostMatrix::Zero {
            return Err(OptimError::NoCost);
        }
        Ok(())
    }

    /// Solves the problem (see the module docs) with the dense solver.
    pub fn solve(&self) -> Result<OptimalGait, OptimError> {
        self.solve_with(Solver::Dense)
    }

    /// `sa·A + sb·B` as `scale·G(w')` or `scale·I` (`G(w') = D(0) + w' I`).
    fn combine(&self, sa: f64, sb: f64) -> Option<(Cost, f64)> {
        let coeff = |kind: CostMatrix, want: CostMatrix| if kind == want { 1.0 } else { 0.0 };
        let ci =
            sa * coeff(self.a, CostMatrix::Identity) + sb * coeff(self.b, CostMatrix::Identity);
        let cg = sa * coeff(self.a, CostMatrix::Dissipation)
            + sb * coeff(self.b, CostMatrix::Dissipation);
        if cg > 0.0 {
            Some((
                Cost::Dissipation {
                    w: self.w + ci / cg,
                },
                cg,
            ))
        } else if ci > 0.0 {
            Some((Cost::Identity, ci))
        } else {
            None
        }
    }

    /// The top eigenpair of `(iV, scale·M)` by the chosen solver, normalised `e^H (scale·M) e = 1`.
    fn eigenpair(
        &self,
        v: &Mat<f64>,
        dense: &Mat<f64>,
        cost: Cost,
        scale: f64,
        solver: Solver,
        b_name: &'static str,
    ) -> Result<Eigenpair, OptimError> {
        match solver.resolve(self.segments) {
            Solver::Structured => {
                let e = StructuredPencil::new(self.segments, self.length, self.friction, cost)?
                    .largest_eigenpair()?;
                let r = scale.sqrt();
                Ok(Eigenpair {
                    lambda: e.lambda / scale,
                    vector: e.vector.iter().map(|z| z / r).collect(),
                    second: e.second / scale,
                    relative_gap: e.relative_gap,
                    residual: e.residual,
                })
            }
            _ => largest_eigenpair(v, dense, b_name),
        }
    }

    /// Solves the problem with the dense (O(N³)) or the structured (O(N log N), module
    /// [`crate::structured`]) eigensolver; `Auto` picks by [`AUTO_THRESHOLD`].
    pub fn solve_with(&self, solver: Solver) -> Result<OptimalGait, OptimError> {
        self.validate()?;
        let structured = solver.resolve(self.segments) == Solver::Structured;
        // the dense matrices only when the dense solver runs
        let (v, g) = if structured {
            crate::matrices::check(self.segments, self.length)?;
            crate::matrices::check_w(self.w)?;
            (Mat::zeros(0, 0), Mat::zeros(0, 0))
        } else {
            (
                v_matrix(self.segments, self.length, self.friction)?,
                g_matrix(self.segments, self.length, self.w)?,
            )
        };
        let empty = Mat::<f64>::zeros(0, 0);
        let a = if structured {
            None
        } else {
            cost_matrix(self.a, &g)
        };
        let b = if structured {
            None
        } else {
            cost_matrix(self.b, &g)
        };
        let (t, c) = (self.period, self.cost);
        let (has_a, has_b) = (self.a != CostMatrix::Zero, self.b != CostMatrix::Zero);
        let (eigen, harmonic, examined, lambda_m) = match (has_a, has_b) {
            (false, true) => {
                let (cost, sc) = self.combine(0.0, 1.0).ok_or(OptimError::NoCost)?;
                let e = self.eigenpair(
                    &v,
                    b.as_ref().unwrap_or(&empty),
                    cost,
                    sc,
                    solver,
                    name(self.b, "b"),
                )?;
                // M_1 = (2π/T)² B: λ_M = λ_B (T/2π)², e_M = e_B (T/2π)... normalised below
                let lm = e.lambda * (t / TAU).powi(2);
                let d = TAU * lm * c / t;
                (e, 1, vec![(1, d)], lm)
            }
            (true, false) => {
                let (cost, sc) = self.combine(1.0, 0.0).ok_or(OptimError::NoCost)?;
                let e = self.eigenpair(
                    &v,
                    a.as_ref().unwrap_or(&empty),
                    cost,
                    sc,
                    solver,
                    name(self.a, "a"),
                )?;
                let d = TAU * e.lambda * c / t;
                let lm = e.lambda;
                (e, 1, vec![(1, d)], lm)
            }
            (true, true) => {
                // bound from B alone
                let (cost_b, sb) = self.combine(0.0, 1.0).ok_or(OptimError::NoCost)?;
                let eb = self.eigenpair(
                    &v,
                    b.as_ref().unwrap_or(&empty),
                    cost_b,
                    sb,
                    solver,
                    name(self.b, "b"),
                )?;
                let mut best: Option<(Eigenpair, usize, f64)> = None;
                let mut examined = Vec::new();
                let mut k = 1usize;
                loop {
                    let bound = eb.lambda * c * t / (TAU * k as f64);
                    if let Some((_, _, d)) = &best
                        && bound < *d
                    {
                        break;
                    }
                    let s = (TAU * k as f64 / t).powi(2);
                    let m = match (&a, &b) {
                        (Some(am), Some(bm)) => {
                            Mat::from_fn(am.nrows(), am.ncols(), |i, j| am[(i, j)] + s * bm[(i, j)])
                        }
                        _ => Mat::zeros(0, 0),
                    };
                    let (cost_k, sk) = self.combine(1.0, s).ok_or(OptimError::NoCost)?;
                    let e = self.eigenpair(&v, &m, cost_k, sk, solver, "A + (2πk/T)²·B")?;
                    let d = TAU * k as f64 * e.lambda * c / t;
                    examined.push((k, d));
                    if best.as_ref().is_none_or(|(_, _, bd)| d > *bd) {
                        best = Some((e, k, d));
                    }
                    k += 1;
                    if k > 100_000 {
                        break;
                    }
                }
                let (e, k, _) = best.expect("at least one harmonic");
                let lm = e.lambda;
                (e, k, examined, lm)
            }
            (false, false) => return Err(OptimError::NoCost),
        };
        Ok(self.gait_from(eigen, harmonic, lambda_m, has_a, examined))
    }

    /// The gait of an eigenpair of the k-th cost matrix (see the module docs).
    fn gait_from(
        &self,
        eigen: Eigenpair,
        harmonic: usize,
        lambda_m: f64,
        has_a: bool,
        examined: Vec<(usize, f64)>,
    ) -> OptimalGait {
        let (t, c) = (self.period, self.cost);
        // e normalised with e^H M e = 1 where M is the k-th cost matrix: for A = 0 the
        // eigenvector of (iV, B) has e^H B e = 1, so e^H M e = (2π/T)²: rescale by T/2π.
        let norm = if has_a { 1.0 } else { t / TAU };
        let alpha = (2.0 * c / t).sqrt() * norm;
        let predicted = TAU * harmonic as f64 * lambda_m * c / t;
        // one pass: amplitudes, moduli (|z| without hypot's overflow guard: the amplitudes are
        // O(√c), far from overflow), phases relative to segment 1 and their steps
        let n = eigen.vector.len();
        let mut amplitudes = Vec::with_capacity(n);
        let mut moduli = Vec::with_capacity(n);
        let mut phases = Vec::with_capacity(n);
        let mut phase_steps = Vec::with_capacity(n.saturating_sub(1));
        let arg0 = (eigen.vector[0].conj() * alpha).arg();
        for (i, z) in eigen.vector.iter().enumerate() {
            let a = z.conj() * alpha;
            amplitudes.push(a);
            moduli.push((a.re * a.re + a.im * a.im).sqrt());
            let phase = wrap_difference(a.arg() - arg0);
            if i > 0 {
                phase_steps.push(wrap_difference(phase - phases[i - 1]));
            }
            phases.push(phase);
        }
        let ipd = ipd_fit(&moduli, &phase_steps);
        OptimalGait {
            eigen,
            harmonic,
            amplitudes,
            moduli,
            phases,
            phase_steps,
            ipd,
            predicted_displacement: predicted,
            harmonics_examined: examined,
        }
    }

    /// The `k` best gaits (the near-optimal band, section "band" of issue 7) for `A = 0`: the
    /// eigenvectors of the `k` largest eigenvalues of `(iV, B)`, each as a gait of cost `c`, and
    /// the eigenvalue after them (`band_next`), so `(λ_k − λ_{k+1})/λ_1` is the gap after the band.
    pub fn band(&self, k: usize, solver: Solver) -> Result<Band, OptimError> {
        self.validate()?;
        if self.a != CostMatrix::Zero {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "a band of gaits only for a = zero (one harmonic, one pencil (iV, B))",
            });
        }
        let n = self.segments;
        if k == 0 || k > n / 2 {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "1 ≤ K ≤ ⌊N/2⌋ (the positive eigenvalues of (iV, B))",
            });
        }
        let (cost, scale) = self.combine(0.0, 1.0).ok_or(OptimError::NoCost)?;
        let (pairs, next) = match solver.resolve(n) {
            Solver::Structured => {
                let sp = StructuredPencil::new(n, self.length, self.friction, cost)?;
                let positive = sp.count_above(0.0)?;
                let lams = sp.largest_eigenvalues(k.min(positive))?;
                let next = if positive > k {
                    sp.largest_eigenvalues(k + 1)?[k]
                } else {
                    0.0
                };
                let mut pairs = Vec::with_capacity(k);
                for l in lams {
                    let (lambda, e, residual) = sp.refine(l)?;
                    pairs.push((lambda, e, residual));
                }
                (pairs, next)
            }
            _ => {
                let v = v_matrix(n, self.length, self.friction)?;
                let m = match cost {
                    Cost::Dissipation { w } => g_matrix(n, self.length, w)?,
                    Cost::Identity => Mat::identity(n, n),
                };
                crate::eigen::top_eigenpairs(&v, &m, k, name(self.b, "b"))?
            }
        };
        let r = scale.sqrt();
        let top = pairs.first().map(|p| p.0 / scale).unwrap_or(0.0);
        let gaits = pairs
            .into_iter()
            .map(|(lambda, e, residual)| {
                let lambda = lambda / scale;
                let eigen = Eigenpair {
                    lambda,
                    vector: e.iter().map(|z| z / r).collect(),
                    second: f64::NAN,
                    relative_gap: (top - lambda) / top,
                    residual,
                };
                let lm = lambda * (self.period / TAU).powi(2);
                let d = TAU * lm * self.cost / self.period;
                self.gait_from(eigen, 1, lm, false, vec![(1, d)])
            })
            .collect();
        Ok(Band {
            gaits,
            next: next / scale,
        })
    }
}

/// The near-optimal band: the `K` best gaits (best first) and the eigenvalue after them. In each
/// gait `eigen.relative_gap` is `(λ₁ − λ_j)/λ₁`, its distance below the optimum.
#[derive(Debug, Clone)]
pub struct Band {
    pub gaits: Vec<OptimalGait>,
    pub next: f64,
}

/// Least-squares IPD fit `ρ_n ≈ ρ̄`, `ϑ_n ≈ nϑ* + ϑ₀` of a gait given by its moduli and phase
/// steps (phases unwrapped by accumulating the steps from `ϑ_1 = 0`).
pub fn ipd_fit(moduli: &[f64], phase_steps: &[f64]) -> IpdFit {
    let n = moduli.len();
    let nf = n as f64;
    // one pass: Σρ, the unwrapped phases and Σϑ
    let (mut rho_sum, mut theta_sum) = (0.0, 0.0);
    let mut theta = Vec::with_capacity(n);
    let mut t = 0.0;
    for i in 0..n {
        if i > 0 {
            t += phase_steps[i - 1];
        }
        theta.push(t);
        rho_sum += moduli[i];
        theta_sum += t;
    }
    let rho = rho_sum / nf;
    // regression of ϑ on the index j = 1..N: mean (N + 1)/2 (exact), Σ(j − j̄)² = N(N² − 1)/12
    let jm = 0.5 * (nf + 1.0);
    let tm = theta_sum / nf;
    let sxy: f64 = theta
        .iter()
        .enumerate()
        .map(|(i, t)| (i as f64 + 1.0 - jm) * (t - tm))
        .sum();
    let sxx = nf * (nf * nf - 1.0) / 12.0;
    let step = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let theta0 = tm - step * jm;
    // |ρ_n e^{iϑ_n} − ρ̄ e^{iφ_n}| = |ρ_n − ρ̄ e^{i(φ_n − ϑ_n)}|: one sin_cos per segment
    let relative_errors: Vec<f64> = (0..n)
        .map(|i| {
            let (s, c) = ((i as f64 + 1.0) * step + theta0 - theta[i]).sin_cos();
            let (re, im) = (moduli[i] - rho * c, rho * s);
            (re * re + im * im).sqrt() / moduli[i].max(f64::MIN_POSITIVE)
        })
        .collect();
    let max_relative_error = relative_errors.iter().copied().fold(0.0, f64::max);
    IpdFit {
        rho,
        step,
        theta0,
        relative_errors,
        max_relative_error,
    }
}
