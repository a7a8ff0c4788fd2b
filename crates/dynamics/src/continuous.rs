//! The continuous crawler (section 2.1, eqs. 5–7) driven by a travelling strain field.
//!
//! Leading-edge velocity, eq. (5):
//!
//! `ẋ1(t) = −∫_0^L w(ε) ṡ dX / ∫_0^L w(ε) dX + F_e(t) / (μ ∫_0^L w(ε) dX)`,  `w = (1+ε)^{1−p}`,
//!
//! with `ṡ` from eq. (7). Both integrals are computed by adaptive Gauss–Legendre quadrature on a
//! partition that contains the jumps of the field and its stationary points, with normalised
//! log-domain weights; for large `|1−p|` the panels are graded toward the points where the
//! weight peaks. `x1(t) = ∫_0^t ẋ1` is a time quadrature (the right-hand side does not depend
//! on `x1`), split at the times where a jump or a stationary point of the field crosses an end
//! of the body.
//!
//! `p = ∞` is the exact limit of the normalised weight, a measure on the set where the strain
//! is minimal: uniform on a flat minimum (the contracted part of the square wave), and
//! Laplace-weighted `∝ h''^{−1/2}` on isolated smooth minima (half weight at an end of the
//! body); ends where the strain is minimal but not stationary count only if nothing else does
//! (weight `∝ |h'|^{−1}`, they are `O(p^{−1/2})` lighter).

use crate::DynamicsError;
use crate::quadrature::Adaptive;
use peristalsis_friction::{Exponent, PModel};
use peristalsis_kinematics::TravellingWave;

/// The continuous crawler: a travelling strain field on `[0, L]`, a friction law and μ.
#[derive(Debug, Clone)]
pub struct ContinuousCrawler {
    wave: TravellingWave,
    friction: PModel,
    mu: f64,
    quad: Adaptive,
}

/// Samples of `x1(t)`.
#[derive(Debug, Clone, PartialEq)]
pub struct WaveTrajectory {
    pub times: Vec<f64>,
    pub x1: Vec<f64>,
    /// `ẋ1` at the sample times.
    pub velocity: Vec<f64>,
    /// Current length `s(L, t)` (so `x2 = x1 + length`).
    pub body_length: Vec<f64>,
    /// Displacement over one period `λ/|c|` and the mean velocity over whole periods.
    pub displacement_per_period: f64,
    pub mean_velocity: f64,
    pub period: f64,
}

impl ContinuousCrawler {
    pub fn new(wave: TravellingWave, friction: PModel, mu: f64) -> Result<Self, DynamicsError> {
        crate::check_positive("mu", mu)?;
        Ok(Self {
            wave,
            friction,
            mu,
            quad: Adaptive::new(1e-13),
        })
    }

    pub fn wave(&self) -> &TravellingWave {
        &self.wave
    }

    /// Points of `[0, L]` where the field jumps or is stationary at time `t`, with the ends.
    fn partition(&self, t: f64) -> Vec<f64> {
        let l = self.wave.length();
        let mut pts = vec![0.0, l];
        for &(y, _) in self.wave.profile_extrema() {
            pts.extend(self.wave.positions_of(y, t, 0.0, l));
        }
        for &y in self.wave.profile_jumps() {
            pts.extend(self.wave.positions_of(y, t, 0.0, l));
        }
        pts.sort_by(f64::total_cmp);
        pts.dedup();
        pts
    }

    /// Strain values that bound the field on the body at time `t`: at the ends, the stationary
    /// points inside, and both sides of the jumps inside.
    fn candidate_strains(&self, t: f64) -> Vec<(f64, f64)> {
        let l = self.wave.length();
        let ct = self.wave.speed() * t;
        let mut out = vec![(0.0, self.wave.strain(0.0, t)), (l, self.wave.strain(l, t))];
        for &(y, _) in self.wave.profile_extrema() {
            for x in self.wave.positions_of(y, t, 0.0, l) {
                out.push((x, self.wave.h(y)));
            }
        }
        for &y in self.wave.profile_jumps() {
            for x in self.wave.positions_of(y, t, 0.0, l) {
                let (a, b) = self.wave.jump_limits(x - ct);
                out.push((x, a));
                out.push((x, b));
            }
        }
        out
    }

    /// `ẋ1(t)` of eq. (5) under the external force `force` at time `t`.
    pub fn velocity(&self, t: f64, force: f64) -> Result<f64, DynamicsError> {
        match self.friction.exponent() {
            Exponent::Finite(p) => self.velocity_finite(p, t, force),
            Exponent::Infinite => self.velocity_infinite(t, force),
        }
    }

    fn velocity_finite(&self, p: f64, t: f64, force: f64) -> Result<f64, DynamicsError> {
        let a = 1.0 - p;
        let wave = &self.wave;
        let ct = wave.speed() * t;
        let cand = self.candidate_strains(t);
        let lw = |e: f64| if a == 0.0 { 0.0 } else { a * e.ln_1p() };
        let max = cand
            .iter()
            .map(|&(_, e)| lw(e))
            .fold(f64::NEG_INFINITY, f64::max);
        let pts = self.partition(t);
        let h_back = wave.h(-ct);
        let c = wave.speed();
        let mut f = |x: f64| {
            let e = wave.h(x - ct);
            let w = (lw(e) - max).exp();
            let sdot = c * (h_back - e);
            [w, w * sdot]
        };
        let grade = if wave.is_piecewise_constant() || a.abs() <= 50.0 {
            None
        } else {
            Some(((0.5 * a.abs().log2()).ceil() as usize + 6).min(40))
        };
        // the strain carries a rounding error ~ε_mach, amplified by |1−p|/(1+ε) in the weight
        let lo = cand.iter().map(|&(_, e)| e).fold(f64::INFINITY, f64::min);
        let mut quad = self.quad.clone();
        quad.noise = f64::EPSILON * (1.0 + a.abs() * (1.0 + lo.abs()) / (1.0 + lo));
        quad.rel_tol = quad.rel_tol.max(10.0 * quad.noise);
        let [drag, thrust] = quad.integrate(&mut f, &pts, grade)?;
        let mut v = -thrust / drag;
        if force != 0.0 {
            let q = (-max).exp() / (self.mu * drag);
            if !q.is_finite() {
                return Err(DynamicsError::FreeSlip { force });
            }
            v += q * force;
        }
        Ok(v)
    }

    fn velocity_infinite(&self, t: f64, force: f64) -> Result<f64, DynamicsError> {
        let wave = &self.wave;
        let l = wave.length();
        let ct = wave.speed() * t;
        let cand = self.candidate_strains(t);
        let m = cand.iter().map(|&(_, e)| e).fold(f64::INFINITY, f64::min);
        if force != 0.0 && m >= 0.0 {
            return Err(DynamicsError::FreeSlip { force });
        }
        let sdot = |x: f64| wave.s_dot(x, t);
        let v = if wave.is_piecewise_constant() {
            // uniform measure on the pieces at the minimum level
            let pts = self.partition(t);
            let (mut len, mut acc) = (0.0, 0.0);
            for w in pts.windows(2) {
                let mid = 0.5 * (w[0] + w[1]);
                if w[1] > w[0] && wave.h(mid - ct) == m {
                    len += w[1] - w[0];
                    let [s] = self
                        .quad
                        .integrate(&mut |x| [sdot(x)], &[w[0], w[1]], None)?;
                    acc += s;
                }
            }
            -acc / len
        } else {
            let tol = 1e-10 * (1.0 + m.abs());
            let slope_scale = wave.speed().abs().max(1.0)
                * (wave.strain_range().1 - m).abs().max(1e-300)
                / wave.wavelength();
            let (mut crit_w, mut crit_acc, mut edge_w, mut edge_acc) = (0.0, 0.0, 0.0, 0.0);
            let mut seen: Vec<f64> = Vec::new();
            for &(x, e) in &cand {
                if e > m + tol || seen.iter().any(|s| (s - x).abs() <= 1e-14 * l) {
                    continue;
                }
                seen.push(x);
                let y = x - ct;
                let at_end = x <= 1e-14 * l || x >= l * (1.0 - 1e-14);
                let d1 = wave.dh(y);
                if d1.abs() <= 1e-9 * slope_scale {
                    let d2 = wave.d2h(y);
                    if !(d2 > 0.0) {
                        return Err(DynamicsError::DegenerateMinimum {
                            position: x,
                            time: t,
                        });
                    }
                    let wt = if at_end { 0.5 } else { 1.0 } / d2.sqrt();
                    crit_w += wt;
                    crit_acc += wt * sdot(x);
                } else {
                    let wt = 1.0 / d1.abs();
                    edge_w += wt;
                    edge_acc += wt * sdot(x);
                }
            }
            if crit_w > 0.0 {
                -crit_acc / crit_w
            } else {
                -edge_acc / edge_w
            }
        };
        Ok(v)
    }

    /// Relative accuracy of [`Self::velocity`] (the inner quadrature's tolerance).
    fn velocity_noise(&self) -> f64 {
        let (lo, hi) = self.wave.strain_range();
        let a = (1.0 - self.friction.p()).abs();
        if !a.is_finite() {
            return self.quad.rel_tol;
        }
        let noise = f64::EPSILON * (1.0 + a * (1.0 + lo.abs().max(hi.abs())) / (1.0 + lo));
        self.quad.rel_tol.max(10.0 * noise)
    }

    /// Times in `(t0, t1)` at which `ẋ1` may be non-smooth: a jump or a stationary point of the
    /// profile crosses `X = 0` or `X = L`.
    fn time_breaks(&self, t0: f64, t1: f64) -> Vec<f64> {
        let c = self.wave.speed();
        if c == 0.0 {
            return vec![];
        }
        let lam = self.wave.wavelength();
        let mut ys: Vec<f64> = self.wave.profile_jumps().to_vec();
        ys.extend(self.wave.profile_extrema().iter().map(|e| e.0));
        let mut out = Vec::new();
        for x_end in [0.0, self.wave.length()] {
            for &y in &ys {
                // x_end − c t = y + kλ  →  t = (x_end − y − kλ)/c
                let ka = ((x_end - y - c * t0) / lam).floor() as i64;
                let kb = ((x_end - y - c * t1) / lam).floor() as i64;
                let (lo, hi) = (ka.min(kb) - 1, ka.max(kb) + 1);
                for k in lo..=hi {
                    let t = (x_end - y - k as f64 * lam) / c;
                    if t > t0 && t < t1 {
                        out.push(t);
                    }
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    /// `∫_{t0}^{t1} ẋ1 dt` for a constant force.
    pub fn displacement(&self, t0: f64, t1: f64, force: f64) -> Result<f64, DynamicsError> {
        self.displacement_under(t0, t1, &|_| force)
    }

    /// `∫_{t0}^{t1} ẋ1 dt` under a time-dependent external force `F_e(t)` (eq. 5). The force
    /// is assumed smooth on `(t0, t1)`; split the interval at its jumps.
    pub fn displacement_under(
        &self,
        t0: f64,
        t1: f64,
        force: &dyn Fn(f64) -> f64,
    ) -> Result<f64, DynamicsError> {
        if !(t1 > t0) {
            return Ok(0.0);
        }
        let mut pts = vec![t0];
        pts.extend(self.time_breaks(t0, t1));
        pts.push(t1);
        let mut failure = None;
        let mut f = |t: f64| match self.velocity(t, force(t)) {
            Ok(v) => [v],
            Err(e) => {
                failure.get_or_insert(e);
                [0.0]
            }
        };
        let mut quad = Adaptive::new(1e-12);
        // ẋ1 is itself a quadrature: its noise is that of the inner rule
        quad.noise = self.velocity_noise();
        // ẋ1 = −⟨ṡ⟩ is a weighted mean of ṡ = c (h(−ct) − h(X − ct)), so its rounding error
        // is absolute, ~noise · |c| (max ε − min ε), not relative to ẋ1: where the thrust
        // cancels (ẋ1 ≈ 0) a relative floor would bisect rounding noise until the panel limit
        // (`wave --shape square --p inf` sampled at whole periods hung on such a sliver)
        let (lo, hi) = self.wave.strain_range();
        let v_scale = self.wave.speed().abs() * (hi - lo);
        quad.abs_tol = quad
            .abs_tol
            .max(50.0 * quad.noise.max(f64::EPSILON) * v_scale * (t1 - t0));
        let v = quad.integrate(&mut f, &pts, None)?;
        if let Some(e) = failure {
            return Err(e);
        }
        Ok(v[0])
    }

    /// `x1(t)` (with `x1(0) = 0`) at `samples` in `[0, t_end]` under a constant force.
    ///
    /// The field is periodic in time with period `λ/|c|`, so `ẋ1` is too: one period is
    /// integrated and continued exactly. A standing field (`c = 0`) does not deform and only
    /// the force moves the body.
    pub fn trajectory(
        &self,
        t_end: f64,
        samples: usize,
        force: f64,
    ) -> Result<WaveTrajectory, DynamicsError> {
        crate::check_positive("t-end", t_end)?;
        if !force.is_finite() {
            return Err(DynamicsError::InvalidParameter {
                name: "force",
                value: force,
                allowed: "a finite number",
            });
        }
        if samples < 2 {
            return Err(DynamicsError::InvalidParameter {
                name: "samples",
                value: samples as f64,
                allowed: "an integer ≥ 2",
            });
        }
        let times: Vec<f64> = (0..samples)
            .map(|j| t_end * j as f64 / (samples - 1) as f64)
            .collect();
        let period = self.wave.period();
        if !period.is_finite() {
            return Err(DynamicsError::InvalidParameter {
                name: "speed",
                value: self.wave.speed(),
                allowed: "a non-zero wave speed (a standing field does not propel the body)",
            });
        }
        let per_period = self.displacement(0.0, period, force)?;
        let reduced: Vec<(f64, f64)> = times
            .iter()
            .map(|&t| {
                let k = (t / period).floor();
                (k, (t - k * period).max(0.0))
            })
            .collect();
        // cumulative integral at the reduced times (sorted)
        let mut order: Vec<usize> = (0..samples).collect();
        order.sort_by(|&i, &j| reduced[i].1.total_cmp(&reduced[j].1));
        let mut within = vec![0.0; samples];
        let (mut t_prev, mut acc) = (0.0, 0.0);
        for &i in &order {
            let r = reduced[i].1;
            acc += self.displacement(t_prev, r, force)?;
            t_prev = r;
            within[i] = acc;
        }
        let x1: Vec<f64> = (0..samples)
            .map(|i| reduced[i].0 * per_period + within[i])
            .collect();
        let velocity = times
            .iter()
            .map(|&t| self.velocity(t, force))
            .collect::<Result<Vec<_>, _>>()?;
        let body_length = times
            .iter()
            .map(|&t| self.wave.s(self.wave.length(), t))
            .collect();
        Ok(WaveTrajectory {
            times,
            x1,
            velocity,
            body_length,
            displacement_per_period: per_period,
            mean_velocity: per_period / period,
            period,
        })
    }
}
