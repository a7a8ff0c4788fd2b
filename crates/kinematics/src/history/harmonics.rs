//! Per-segment harmonics `ε_n(t) = m_n + a_n sin(2πt/T + φ_n)` and the IPD peristalsis of
//! section 3.2: evaluation, closed-form minima and grip switches.

use super::{SegmentMinimum, StrainHistory, wrap};
use crate::envelope::{Crossing, Crossings};
use crate::{KinematicsError, check_finite, check_positive};
use std::f64::consts::{PI, TAU};

/// Per-segment harmonics `ε_n(t) = m_n + a_n sin(2πt/T + φ_n)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Harmonics {
    mean: Vec<f64>,
    amplitude: Vec<f64>,
    phase: Vec<f64>,
    cos_phase: Vec<f64>,
    sin_phase: Vec<f64>,
    period: f64,
}

impl Harmonics {
    /// Harmonics with zero mean. `amplitude` and `phase` have one entry per segment.
    pub fn new(amplitude: Vec<f64>, phase: Vec<f64>, period: f64) -> Result<Self, KinematicsError> {
        let n = amplitude.len();
        Self::with_mean(vec![0.0; n], amplitude, phase, period)
    }

    /// Harmonics about a mean strain `m_n`.
    pub fn with_mean(
        mean: Vec<f64>,
        amplitude: Vec<f64>,
        phase: Vec<f64>,
        period: f64,
    ) -> Result<Self, KinematicsError> {
        check_positive("period", period)?;
        let n = amplitude.len();
        if n == 0 {
            return Err(KinematicsError::InvalidParameter {
                name: "segments",
                value: 0.0,
                allowed: "at least one segment",
            });
        }
        for (what, v) in [("phase", &phase), ("mean", &mean)] {
            if v.len() != n {
                return Err(KinematicsError::LengthMismatch {
                    what,
                    got: v.len(),
                    expected: n,
                });
            }
        }
        for &x in amplitude.iter() {
            check_finite("amplitude", x)?;
        }
        for &x in phase.iter() {
            check_finite("phase", x)?;
        }
        for &x in mean.iter() {
            check_finite("mean", x)?;
        }
        Ok(Self {
            cos_phase: phase.iter().map(|p| p.cos()).collect(),
            sin_phase: phase.iter().map(|p| p.sin()).collect(),
            mean,
            amplitude,
            phase,
            period,
        })
    }

    /// Identical-phase-difference peristalsis `ε_n(t) = ρ sin(2πt/T + n Δφ)`, `n = 1..N`
    /// (section 3.2).
    pub fn peristalsis(
        segments: usize,
        amplitude: f64,
        phase_step: f64,
        period: f64,
    ) -> Result<Self, KinematicsError> {
        check_finite("phase-step", phase_step)?;
        let phase = (1..=segments).map(|n| n as f64 * phase_step).collect();
        Self::new(vec![amplitude; segments], phase, period)
    }

    pub fn amplitudes(&self) -> &[f64] {
        &self.amplitude
    }
    pub fn phases(&self) -> &[f64] {
        &self.phase
    }
    pub fn means(&self) -> &[f64] {
        &self.mean
    }
}

impl StrainHistory for Harmonics {
    fn segments(&self) -> usize {
        self.amplitude.len()
    }
    fn period(&self) -> f64 {
        self.period
    }
    fn eval(&self, t: f64, strain: &mut [f64], rate: &mut [f64]) {
        let omega = TAU / self.period;
        let (s, c) = (omega * wrap(t, self.period)).sin_cos();
        for i in 0..self.amplitude.len() {
            let (cp, sp, a) = (self.cos_phase[i], self.sin_phase[i], self.amplitude[i]);
            // sin(ωt + φ) = sin ωt cos φ + cos ωt sin φ
            strain[i] = self.mean[i] + a * (s * cp + c * sp);
            rate[i] = a * omega * (c * cp - s * sp);
        }
    }
    fn minima(&self) -> Vec<SegmentMinimum> {
        (0..self.amplitude.len())
            .map(|i| {
                let a = self.amplitude[i];
                // sin(ωt + φ) = −sign(a) at ωt + φ = ∓π/2
                let target = if a >= 0.0 { 0.75 * TAU } else { 0.25 * TAU };
                let time = wrap((target - self.phase[i]) / TAU * self.period, self.period);
                SegmentMinimum {
                    value: self.mean[i] - a.abs(),
                    time,
                }
            })
            .collect()
    }
    /// `max_n |a_n| ω`.
    fn rate_bound(&self) -> f64 {
        TAU / self.period * self.amplitude.iter().fold(0.0f64, |a, x| a.max(x.abs()))
    }
    /// `ε_i − ε_j = Δm + P sin ωt + Q cos ωt = Δm + C sin(ωt + ψ)` with
    /// `P = a_i cos φ_i − a_j cos φ_j`, `Q = a_i sin φ_i − a_j sin φ_j`, `C = |(P, Q)|`,
    /// `ψ = atan2(Q, P)`: for `|Δm| < C` it rises through 0 at `ωt + ψ = asin(−Δm/C)` and
    /// falls at `π − asin(−Δm/C)`. Identical when `|Δm|` and `C` are within the rounding of
    /// the parameters (`8 ε_mach (|m_i| + |m_j| + (|a_i| + |a_j|)(1 + |φ_i| + |φ_j|))`: a phase
    /// computed as `nΔφ` carries an error of order `|nΔφ| ε_mach`).
    fn crossings(&self, i: usize, j: usize) -> Crossings {
        let (ai, aj) = (self.amplitude[i], self.amplitude[j]);
        let dm = self.mean[i] - self.mean[j];
        let p = ai * self.cos_phase[i] - aj * self.cos_phase[j];
        let q = ai * self.sin_phase[i] - aj * self.sin_phase[j];
        let c = p.hypot(q);
        let tol = 8.0
            * f64::EPSILON
            * (self.mean[i].abs()
                + self.mean[j].abs()
                + (ai.abs() + aj.abs()) * (1.0 + self.phase[i].abs() + self.phase[j].abs()));
        if c <= tol && dm.abs() <= tol {
            return Crossings::Identical;
        }
        if dm.abs() >= c {
            return Crossings::Never {
                positive: dm > 0.0 || (dm == 0.0 && c == 0.0),
            };
        }
        let psi = q.atan2(p);
        let r = (-dm / c).asin();
        let to_time = |theta: f64| wrap((theta - psi) / TAU * self.period, self.period);
        let changes = vec![
            Crossing {
                time: to_time(r),
                falling: false,
            },
            Crossing {
                time: to_time(PI - r),
                falling: true,
            },
        ];
        Crossings::from_changes(changes, false)
    }
}
