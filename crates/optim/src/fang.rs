//! The harmonic gaits of Fang et al. (2015) and their comparison with the eigen gait
//! (paper section 4.1, eqs. 43–49, Figure 11).
//!
//! Gaits `ε_n(t) = a sin(ωt + η_n)`, `ω = 2π/T` (eq. 43), all of cost
//! `∫ ε̇·ε̇ dt = (2N/T)(aπ)² = c*` whatever the phases. Objectives:
//!
//! - **nonlinear** (eqs. 44–45): `u_s(η) = (1/T) ∫_0^T v(ε)·ε̇ dt`, the exact average velocity
//!   of eq. (11), by the periodic trapezoid rule on `M` nodes (spectrally accurate for this
//!   smooth periodic integrand; the result is checked at `2M`);
//! - **linearised** (eq. 46): `(1/T) ∫ ε̇·Vε dt = (2π a²/T) Σ_{i<j} V_ij sin(η_j − η_i)`
//!   (from `∫_0^T cos(ωt+η_i) sin(ωt+η_j) dt = (T/2) sin(η_j − η_i)` and `Vᵀ = −V`).
//!
//! **Exact gradients.** Linear: `∂/∂η_k = (2π a²/T) Σ_i V_ik cos(η_k − η_i)`. Nonlinear: with
//! `w_n = (1+ε_n)^{1−p}`, `W = Σ w_n`, `r_n = ε̇_n + 2 Σ_{k<n} ε̇_k`, the body velocity is
//! `f = −(L/2) Σ w_n r_n / W` (eq. 11), so `∂f/∂ε̇_m = v_m(ε)` and
//! `∂f/∂ε_m = −(L/2)(1 − p) w_m (r_m − f̄) / (W (1 + ε_m))`, `f̄ = Σ w_n r_n / W`; with
//! `∂ε_m/∂η_m = a cos(ωt + η_m)` and `∂ε̇_m/∂η_m = −aω sin(ωt + η_m)` the gradient is a
//! quadrature of the same nodes. Both are checked against central differences (tests).
//!
//! **Optimisation.** Each start draws `η ∈ [0, 2π)^N` from a seeded SplitMix64 stream (written
//! here: a few lines, and its stream does not change with a crate version), maximises the
//! linearised objective by gradient ascent (Barzilai–Borwein steps, Armijo backtracking, every
//! loop bounded) — argmin's L-BFGS was tried first, and both its Moré–Thuente and Hager–Zhang
//! line searches failed to terminate on some starts of these flat, shift-invariant objectives —, then the nonlinear one
//! from there, each stage finished by Newton steps (exact gradient, Hessian by its central
//! differences) so that the gradient ends at rounding level. Starts run in parallel (rayon); the result does not depend on the thread count.
//!
//! **Eigen gait** (eqs. 48–49): the same cost on any periodic strain is best spent on the top
//! eigenvector `e` of `(iV, I)`: `ε*_n = a√N |e_n| sin(ωt − arg e_n)` (the right-moving one), of
//! linearised speed `λ c*/(2π)`.

use crate::OptimError;
use crate::eigen::largest_eigenpair;
use crate::matrices::v_matrix;
use faer::Mat;
use faer::prelude::Solve;
use peristalsis_dynamics::{Crawler, Workspace};
use peristalsis_friction::PModel;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// The Fang et al. problem for one crawler.
#[derive(Debug, Clone)]
pub struct FangProblem {
    pub segments: usize,
    pub length: f64,
    pub friction: PModel,
    /// Strain amplitude `a`, `0 < a < 1` (so `1 + ε > 0`).
    pub amplitude: f64,
    pub period: f64,
    /// Quadrature nodes `M` per period for the nonlinear objective.
    pub nodes: usize,
    v: Mat<f64>,
    p: f64,
}

/// Which objective a start maximises last.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Objective {
    Linear,
    Nonlinear,
}

/// One start of the optimiser.
#[derive(Debug, Clone)]
pub struct FangStart {
    pub phases: Vec<f64>,
    /// Linearised speed at the end of the linear stage.
    pub linear_speed: f64,
    /// Nonlinear speed at the end.
    pub speed: f64,
    /// `‖∇u_s‖ / u_s` at the end (nonlinear stage).
    pub relative_gradient: f64,
    pub iterations: u64,
    pub termination: String,
}

/// The parts of [`FangProblem::compare_parts`] that may be left out (all in by default).
#[derive(Debug, Clone, Copy)]
pub struct FangParts {
    /// `quadrature_check`: the best gait's speed again at twice the quadrature nodes.
    pub quadrature_check: bool,
    /// `eigen_speed`: the eigen gait's exact speed.
    pub eigen_speed: bool,
}

impl Default for FangParts {
    fn default() -> Self {
        FangParts {
            quadrature_check: true,
            eigen_speed: true,
        }
    }
}

/// The eigen gait at Fang's cost ([`FangProblem::eigen_side`]).
#[derive(Debug, Clone)]
pub struct EigenSide {
    pub moduli: Vec<f64>,
    pub phases: Vec<f64>,
    /// `λ` of `(iV, I)`.
    pub eigenvalue: f64,
    /// `c* = (2N/T)(aπ)²`.
    pub cost: f64,
    /// `λc/2π`.
    pub linear_speed: f64,
    /// The exact speed (NaN when not asked for).
    pub speed: f64,
}

/// The optimum over all starts and the eigen gait at the same cost.
#[derive(Debug, Clone)]
pub struct FangComparison {
    pub best: FangStart,
    pub starts: Vec<FangStart>,
    /// Starts whose final speed is within 1e-9 (relative) of the best.
    pub starts_at_best: usize,
    /// `η_{n+1} − η_n` of the best start, wrapped to `(−π, π]`.
    pub phase_differences: Vec<f64>,
    /// `max_n |p_n − p_{N−n}|` (eq. 47).
    pub symmetry_error: f64,
    /// `c* = (2N/T)(aπ)²`.
    pub cost: f64,
    pub eigen_moduli: Vec<f64>,
    pub eigen_phases: Vec<f64>,
    pub eigen_speed: f64,
    pub eigen_linear_speed: f64,
    /// `λ` of `(iV, I)`.
    pub eigenvalue: f64,
    /// `|u_s(M) − u_s(2M)| / |u_s(2M)|` for the best Fang gait.
    pub quadrature_check: f64,
}

fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e3779b97f4a7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    z ^ (z >> 31)
}

/// `x` wrapped to `(−π, π]`.
fn wrap(x: f64) -> f64 {
    crate::gait::wrap_angle(x)
}

impl FangProblem {
    pub fn new(
        segments: usize,
        length: f64,
        friction: PModel,
        amplitude: f64,
        period: f64,
    ) -> Result<FangProblem, OptimError> {
        if !(amplitude > 0.0 && amplitude < 1.0) {
            return Err(OptimError::InvalidParameter {
                name: "amplitude",
                value: amplitude,
                allowed: "0 < a < 1: the strains a sin(ωt + η) must keep 1 + ε > 0",
            });
        }
        if !(period.is_finite() && period > 0.0) {
            return Err(OptimError::InvalidParameter {
                name: "period",
                value: period,
                allowed: "a finite number > 0",
            });
        }
        if friction.is_neutral() {
            return Err(OptimError::NoMotion);
        }
        let p = crate::matrices::finite_p(friction)?;
        let v = v_matrix(segments, length, friction)?;
        Ok(FangProblem {
            segments,
            length,
            friction,
            amplitude,
            period,
            nodes: 64,
            v,
            p,
        })
    }

    /// `c* = (2N/T)(aπ)²`.
    pub fn cost(&self) -> f64 {
        2.0 * self.segments as f64 / self.period * (self.amplitude * PI).powi(2)
    }

    /// The linearised speed (eq. 46 divided by T).
    pub fn linear_speed(&self, eta: &[f64]) -> f64 {
        let n = self.segments;
        let mut s = 0.0;
        for i in 0..n {
            for j in i + 1..n {
                s += self.v[(i, j)] * (eta[j] - eta[i]).sin();
            }
        }
        TAU * self.amplitude.powi(2) / self.period * s
    }

    /// Its exact gradient.
    pub fn linear_gradient(&self, eta: &[f64]) -> Vec<f64> {
        let n = self.segments;
        let c = TAU * self.amplitude.powi(2) / self.period;
        (0..n)
            .map(|k| {
                let mut s = 0.0;
                for i in 0..n {
                    s += self.v[(i, k)] * (eta[k] - eta[i]).cos();
                }
                c * s
            })
            .collect()
    }

    /// The nonlinear average velocity (eq. 44) of `ε_n = ρ_n sin(ωt + φ_n)` on `m` nodes, through
    /// the dynamics crate's body velocity.
    pub fn speed_of(&self, moduli: &[f64], phases: &[f64], m: usize) -> Result<f64, OptimError> {
        let n = self.segments;
        let crawler = Crawler::new(n, self.length, self.friction, 1.0)?;
        let mut ws = Workspace::new(n);
        let omega = TAU / self.period;
        let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
        let mut sum = 0.0;
        for j in 0..m {
            let t = self.period * j as f64 / m as f64;
            for i in 0..n {
                let (s, c) = (omega * t + phases[i]).sin_cos();
                e[i] = moduli[i] * s;
                r[i] = moduli[i] * omega * c;
            }
            sum += crawler.body_velocity(&e, &r, 0.0, &mut ws)?;
        }
        Ok(sum / m as f64)
    }

    /// The nonlinear speed of the Fang gait with phases `eta` and its exact gradient.
    pub fn speed_and_gradient(&self, eta: &[f64]) -> Result<(f64, Vec<f64>), OptimError> {
        let n = self.segments;
        let (a, l, p) = (self.amplitude, self.length, self.p);
        let omega = TAU / self.period;
        let m = self.nodes;
        let (mut e, mut rate) = (vec![0.0; n], vec![0.0; n]);
        let (mut sn, mut cs) = (vec![0.0; n], vec![0.0; n]);
        let mut w = vec![0.0; n];
        let mut grad = vec![0.0; n];
        let mut total = 0.0;
        for j in 0..m {
            let t = self.period * j as f64 / m as f64;
            for i in 0..n {
                let (s, c) = (omega * t + eta[i]).sin_cos();
                sn[i] = s;
                cs[i] = c;
                e[i] = a * s;
                rate[i] = a * omega * c;
            }
            self.friction.normalised_weights(&e, &mut w)?;
            let big_w: f64 = w.iter().sum();
            // r_n = ε̇_n + 2 Σ_{k<n} ε̇_k, weighted mean f̄
            let mut prefix = 0.0;
            let mut wr = 0.0;
            let mut r = vec![0.0; n];
            for i in 0..n {
                r[i] = rate[i] + 2.0 * prefix;
                prefix += rate[i];
                wr += w[i] * r[i];
            }
            let fbar = wr / big_w;
            total += -0.5 * l * fbar;
            // v_m = −(L/2)(w_m + 2 Σ_{n>m} w_n)/W
            let mut suffix = 0.0;
            for i in (0..n).rev() {
                let v_i = -0.5 * l * (w[i] + 2.0 * suffix) / big_w;
                suffix += w[i];
                let df_de = -0.5 * l * (1.0 - p) * w[i] * (r[i] - fbar) / (big_w * (1.0 + e[i]));
                grad[i] += df_de * a * cs[i] - v_i * a * omega * sn[i];
            }
        }
        let mf = m as f64;
        Ok((total / mf, grad.into_iter().map(|g| g / mf).collect()))
    }

    /// The eigen gait (eq. 49): moduli `a√N|e_n|`, phases `φ_n` (right-moving), and `λ`.
    pub fn eigen_gait(&self) -> Result<(Vec<f64>, Vec<f64>, f64), OptimError> {
        let n = self.segments;
        let eig = largest_eigenpair(&self.v, &Mat::identity(n, n), "I")?;
        let norm: f64 = eig.vector.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let scale = self.amplitude * (n as f64).sqrt() / norm;
        let moduli: Vec<f64> = eig.vector.iter().map(|z| z.norm() * scale).collect();
        let mut phases: Vec<f64> = eig.vector.iter().map(|z| -z.arg()).collect();
        // of the two time directions, the one moving right (positive linearised speed)
        let speed = |ph: &[f64]| {
            let mut s = 0.0;
            for i in 0..n {
                for j in i + 1..n {
                    s += self.v[(i, j)] * moduli[i] * moduli[j] * (ph[j] - ph[i]).sin();
                }
            }
            s
        };
        if speed(&phases) < 0.0 {
            for x in &mut phases {
                *x = -*x;
            }
        }
        let p0 = phases[0];
        let phases = phases.iter().map(|x| wrap(x - p0)).collect();
        Ok((moduli, phases, eig.lambda))
    }

    /// Gradient ascent with Barzilai–Borwein steps and Armijo backtracking, every loop bounded
    /// (at most 4000 steps of at most 40 halvings; no step moves a phase by more than 1 rad),
    /// until the relative gradient is below 1e-7; Newton steps finish the job.
    fn ascent(&self, mut x: Vec<f64>, objective: Objective) -> Result<(Vec<f64>, u64), OptimError> {
        let value = |x: &[f64]| self.value_of(x, objective);
        let mut f = value(&x)?;
        let mut g = self.grad_of(&x, objective)?;
        let norm2 = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>();
        let gmax = |v: &[f64]| v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        let mut alpha = 0.1 / gmax(&g).max(f64::MIN_POSITIVE);
        let mut iters = 0;
        for _ in 0..4000 {
            let gn2 = norm2(&g);
            if gn2.sqrt() <= 1e-7 * f.abs().max(f64::MIN_POSITIVE) {
                break;
            }
            alpha = alpha.min(1.0 / gmax(&g).max(f64::MIN_POSITIVE));
            let mut accepted = None;
            for _ in 0..40 {
                let y: Vec<f64> = x.iter().zip(&g).map(|(a, b)| a + alpha * b).collect();
                let fy = value(&y)?;
                if fy >= f + 1e-4 * alpha * gn2 {
                    accepted = Some((y, fy));
                    break;
                }
                alpha *= 0.5;
            }
            let Some((y, fy)) = accepted else { break };
            let gy = self.grad_of(&y, objective)?;
            // BB step for ascent: |sᵀs / sᵀ(g_new − g)|
            let (mut ss, mut sy) = (0.0, 0.0);
            for k in 0..x.len() {
                let s = y[k] - x[k];
                ss += s * s;
                sy += s * (gy[k] - g[k]);
            }
            alpha = if sy < 0.0 { ss / -sy } else { 2.0 * alpha };
            x = y;
            f = fy;
            g = gy;
            iters += 1;
        }
        Ok((x, iters))
    }

    fn value_of(&self, x: &[f64], objective: Objective) -> Result<f64, OptimError> {
        Ok(match objective {
            Objective::Linear => self.linear_speed(x),
            Objective::Nonlinear => self.speed_and_gradient(x)?.0,
        })
    }

    fn grad_of(&self, x: &[f64], objective: Objective) -> Result<Vec<f64>, OptimError> {
        Ok(match objective {
            Objective::Linear => self.linear_gradient(x),
            Objective::Nonlinear => self.speed_and_gradient(x)?.1,
        })
    }

    /// Newton's method on the phases with `η_1` held fixed (the objectives are invariant under
    /// a common shift), the Hessian by central differences of the exact gradient: quadratic
    /// convergence from the L-BFGS point to a gradient at rounding level. A step that does not
    /// increase the objective is halved (at most 30 times); the iteration stops when the
    /// relative gradient is below 1e-13 or stops decreasing.
    fn newton(&self, mut x: Vec<f64>, objective: Objective) -> Result<(Vec<f64>, u64), OptimError> {
        let n = self.segments;
        let value = |x: &[f64]| self.value_of(x, objective);
        if n < 2 {
            return Ok((x, 0));
        }
        let mut f = value(&x)?;
        let mut iters = 0;
        for _ in 0..50 {
            let g = self.grad_of(&x, objective)?;
            let gn = g[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
            if gn <= 1e-13 * f.abs() {
                break;
            }
            let h = 1e-6;
            let m = n - 1;
            let mut hess = Mat::<f64>::zeros(m, m);
            for c in 0..m {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[c + 1] += h;
                xm[c + 1] -= h;
                let (gp, gm) = (self.grad_of(&xp, objective)?, self.grad_of(&xm, objective)?);
                for r in 0..m {
                    hess[(r, c)] = (gp[r + 1] - gm[r + 1]) / (2.0 * h);
                }
            }
            // symmetrise; solve −H d = g for the ascent step
            let neg = Mat::<f64>::from_fn(m, m, |i, j| -0.5 * (hess[(i, j)] + hess[(j, i)]));
            let rhs = Mat::<f64>::from_fn(m, 1, |i, _| g[i + 1]);
            let step = match neg.llt(faer::Side::Lower) {
                Ok(llt) => llt.solve(&rhs),
                Err(_) => break, // not at a maximum's basin: keep the L-BFGS point
            };
            let mut t = 1.0;
            let mut improved = false;
            for _ in 0..30 {
                let mut y = x.clone();
                for i in 0..m {
                    y[i + 1] += t * step[(i, 0)];
                }
                let fy = value(&y)?;
                // near the optimum the gain is below the objective's rounding: accept a step
                // that reduces the gradient without losing more than rounding
                if fy >= f - 1e-13 * f.abs() {
                    let gy = self.grad_of(&y, objective)?;
                    let gyn = gy[1..].iter().map(|v| v * v).sum::<f64>().sqrt();
                    if gyn < gn || (fy > f && gyn < 10.0 * gn) {
                        x = y;
                        f = fy;
                        improved = true;
                        break;
                    }
                }
                t *= 0.5;
            }
            iters += 1;
            if !improved {
                break;
            }
        }
        Ok((x, iters))
    }

    /// The eigen gait at Fang's cost alone (no optimisation of the phases): moduli, phases,
    /// `λ`, the linear speed `λc/2π` and, when `speed`, its exact speed at the quadrature of
    /// [`Self::compare`]'s check (NaN otherwise). The numbers are [`Self::compare`]'s bits.
    pub fn eigen_side(&self, speed: bool) -> Result<EigenSide, OptimError> {
        let (moduli, phases, lambda) = self.eigen_gait()?;
        let cost = self.cost();
        let speed = if speed {
            self.speed_of(&moduli, &phases, 2 * self.nodes)?
        } else {
            f64::NAN
        };
        Ok(EigenSide {
            linear_speed: lambda * cost / TAU,
            speed,
            cost,
            moduli,
            phases,
            eigenvalue: lambda,
        })
    }

    /// Multi-start optimisation of the phases (linear stage, then nonlinear) and the eigen
    /// gait at the same cost.
    pub fn compare(&self, starts: usize, seed: u64) -> Result<FangComparison, OptimError> {
        self.compare_parts(starts, seed, FangParts::default())
    }

    /// [`Self::compare`] without the parts `parts` leaves out (their fields NaN): the
    /// quadrature check of the best gait at twice the nodes, the eigen gait's exact speed.
    /// The other numbers are [`Self::compare`]'s bits.
    pub fn compare_parts(
        &self,
        starts: usize,
        seed: u64,
        parts: FangParts,
    ) -> Result<FangComparison, OptimError> {
        if starts == 0 {
            return Err(OptimError::InvalidParameter {
                name: "starts",
                value: 0.0,
                allowed: "at least 1 start",
            });
        }
        let n = self.segments;
        let (moduli, phases, lambda) = self.eigen_gait()?;
        let cost = self.cost();
        let eigen_linear_speed = lambda * cost / TAU;
        let runs: Vec<Result<FangStart, OptimError>> = (0..starts)
            .into_par_iter()
            .map(|s| {
                let mut state = seed ^ (s as u64).wrapping_mul(0xd1b54a32d192ed03);
                let x0: Vec<f64> = (0..n)
                    .map(|_| (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64 * TAU)
                    .collect();
                let (x1, it1) = self.ascent(x0, Objective::Linear)?;
                let (x1, nt1) = self.newton(x1, Objective::Linear)?;
                let linear_speed = self.linear_speed(&x1);
                let (x2, it2) = self.ascent(x1, Objective::Nonlinear)?;
                let (x2, nt2) = self.newton(x2, Objective::Nonlinear)?;
                let term = format!("{} ascent and {} Newton steps", it1 + it2, nt1 + nt2);
                let (speed, g) = self.speed_and_gradient(&x2)?;
                let gn = g.iter().map(|v| v * v).sum::<f64>().sqrt();
                let p0 = x2[0];
                Ok(FangStart {
                    phases: x2.iter().map(|x| wrap(x - p0)).collect(),
                    linear_speed,
                    speed,
                    relative_gradient: gn / speed.abs().max(f64::MIN_POSITIVE),
                    iterations: it1 + it2,
                    termination: term,
                })
            })
            .collect();
        let starts_v: Vec<FangStart> = runs.into_iter().collect::<Result<_, _>>()?;
        let best_i = (0..starts_v.len())
            .max_by(|&i, &j| starts_v[i].speed.total_cmp(&starts_v[j].speed))
            .expect("at least one start");
        let best = starts_v[best_i].clone();
        let starts_at_best = starts_v
            .iter()
            .filter(|s| s.speed >= best.speed - 1e-9 * best.speed.abs())
            .count();
        let pd: Vec<f64> = best.phases.windows(2).map(|w| wrap(w[1] - w[0])).collect();
        let symmetry_error = (0..pd.len())
            .map(|i| wrap(pd[i] - pd[pd.len() - 1 - i]).abs())
            .fold(0.0, f64::max);
        let quadrature_check = if parts.quadrature_check {
            let a = vec![self.amplitude; n];
            let check = self.speed_of(&a, &best.phases, 2 * self.nodes)?;
            (best.speed - check).abs() / check.abs().max(f64::MIN_POSITIVE)
        } else {
            f64::NAN
        };
        let eigen_speed = if parts.eigen_speed {
            self.speed_of(&moduli, &phases, 2 * self.nodes)?
        } else {
            f64::NAN
        };
        Ok(FangComparison {
            best,
            starts: starts_v,
            starts_at_best,
            phase_differences: pd,
            symmetry_error,
            cost,
            eigen_moduli: moduli,
            eigen_phases: phases,
            eigen_speed,
            eigen_linear_speed,
            eigenvalue: lambda,
            quadrature_check,
        })
    }
}
