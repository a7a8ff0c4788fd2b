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
use faer::{Mat, c64};
use peristalsis_friction::PModel;
use std::f64::consts::{PI, TAU};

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

    /// Solves the problem (see the module docs).
    pub fn solve(&self) -> Result<OptimalGait, OptimError> {
        self.validate()?;
        let v = v_matrix(self.segments, self.length, self.friction)?;
        let g = g_matrix(self.segments, self.length, self.w)?;
        let a = cost_matrix(self.a, &g);
        let b = cost_matrix(self.b, &g);
        let (t, c) = (self.period, self.cost);
        let (eigen, harmonic, examined, lambda_m) = match (&a, &b) {
            (None, Some(bm)) => {
                let e = largest_eigenpair(&v, bm, name(self.b, "b"))?;
                // M_1 = (2π/T)² B: λ_M = λ_B (T/2π)², e_M = e_B (T/2π)... normalised below
                let lm = e.lambda * (t / TAU).powi(2);
                let d = TAU * lm * c / t;
                (e, 1, vec![(1, d)], lm)
            }
            (Some(am), None) => {
                let e = largest_eigenpair(&v, am, name(self.a, "a"))?;
                let d = TAU * e.lambda * c / t;
                let lm = e.lambda;
                (e, 1, vec![(1, d)], lm)
            }
            (Some(am), Some(bm)) => {
                // bound from B alone
                let eb = largest_eigenpair(&v, bm, name(self.b, "b"))?;
                let mut best: Option<(Eigenpair, usize, f64)> = None;
                let mut examined = Vec::new();
                let mut k = 1usize;
                loop {
                    let bound = eb.lambda * c * t / (TAU * k as f64);
                    if let Some((_, _, d)) = &best {
                        if bound < *d {
                            break;
                        }
                    }
                    let s = (TAU * k as f64 / t).powi(2);
                    let m =
                        Mat::from_fn(am.nrows(), am.ncols(), |i, j| am[(i, j)] + s * bm[(i, j)]);
                    let e = largest_eigenpair(&v, &m, "A + (2πk/T)²·B")?;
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
            (None, None) => return Err(OptimError::NoCost),
        };
        // e normalised with e^H M e = 1 where M is the k-th cost matrix: for A = 0 the
        // eigenvector of (iV, B) has e^H B e = 1, so e^H M e = (2π/T)²: rescale by T/2π.
        let norm = if a.is_none() { t / TAU } else { 1.0 };
        let alpha = (2.0 * c / t).sqrt() * norm;
        let amplitudes: Vec<c64> = eigen.vector.iter().map(|z| z.conj() * alpha).collect();
        let predicted = TAU * harmonic as f64 * lambda_m * c / t;
        let moduli: Vec<f64> = amplitudes.iter().map(|z| z.norm()).collect();
        let arg0 = amplitudes[0].arg();
        let phases: Vec<f64> = amplitudes
            .iter()
            .map(|z| wrap_angle(z.arg() - arg0))
            .collect();
        let phase_steps: Vec<f64> = phases.windows(2).map(|w| wrap_angle(w[1] - w[0])).collect();
        let ipd = ipd_fit(&moduli, &phase_steps);
        Ok(OptimalGait {
            eigen,
            harmonic,
            amplitudes,
            moduli,
            phases,
            phase_steps,
            ipd,
            predicted_displacement: predicted,
            harmonics_examined: examined,
        })
    }
}

/// Least-squares IPD fit `ρ_n ≈ ρ̄`, `ϑ_n ≈ nϑ* + ϑ₀` of a gait given by its moduli and phase
/// steps (phases unwrapped by accumulating the steps from `ϑ_1 = 0`).
pub fn ipd_fit(moduli: &[f64], phase_steps: &[f64]) -> IpdFit {
    let n = moduli.len();
    let rho = moduli.iter().sum::<f64>() / n as f64;
    let mut theta = vec![0.0; n];
    for i in 1..n {
        theta[i] = theta[i - 1] + phase_steps[i - 1];
    }
    // regression of θ on the index j = 1..N
    let js: Vec<f64> = (1..=n).map(|j| j as f64).collect();
    let jm = js.iter().sum::<f64>() / n as f64;
    let tm = theta.iter().sum::<f64>() / n as f64;
    let sxy: f64 = js
        .iter()
        .zip(&theta)
        .map(|(j, t)| (j - jm) * (t - tm))
        .sum();
    let sxx: f64 = js.iter().map(|j| (j - jm) * (j - jm)).sum();
    let step = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let theta0 = tm - step * jm;
    let relative_errors: Vec<f64> = (0..n)
        .map(|i| {
            let e = c64::from_polar(moduli[i], theta[i]);
            let f = c64::from_polar(rho, js[i] * step + theta0);
            (e - f).norm() / moduli[i].max(f64::MIN_POSITIVE)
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
