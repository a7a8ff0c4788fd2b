//! Fourier-series strain histories: evaluation, minima by bracketing and golden section,
//! certified grip switches.

use super::{SegmentMinimum, StrainHistory, wrap};
use crate::envelope::{Crossings, certified_sign_changes, time_resolution};
use crate::{KinematicsError, check_finite, check_positive};
use std::f64::consts::TAU;

/// Fourier series `ε_n(t) = m_n + Σ_{k=1..K} (a_{nk} cos(2πkt/T) + b_{nk} sin(2πkt/T))`.
#[derive(Debug, Clone, PartialEq)]
pub struct Fourier {
    mean: Vec<f64>,
    cos: Vec<Vec<f64>>,
    sin: Vec<Vec<f64>>,
    period: f64,
}

impl Fourier {
    /// `cos[n][k−1] = a_{nk}`, `sin[n][k−1] = b_{nk}`; every segment has the same number of
    /// harmonics `K` (pad with zeros).
    pub fn new(
        mean: Vec<f64>,
        cos: Vec<Vec<f64>>,
        sin: Vec<Vec<f64>>,
        period: f64,
    ) -> Result<Self, KinematicsError> {
        check_positive("period", period)?;
        let n = mean.len();
        if n == 0 {
            return Err(KinematicsError::InvalidParameter {
                name: "segments",
                value: 0.0,
                allowed: "at least one segment",
            });
        }
        for (what, v) in [("cos", &cos), ("sin", &sin)] {
            if v.len() != n {
                return Err(KinematicsError::LengthMismatch {
                    what,
                    got: v.len(),
                    expected: n,
                });
            }
        }
        let k = cos[0].len();
        for row in cos.iter().chain(sin.iter()) {
            if row.len() != k {
                return Err(KinematicsError::LengthMismatch {
                    what: "harmonic coefficients",
                    got: row.len(),
                    expected: k,
                });
            }
            for &x in row {
                check_finite("Fourier coefficient", x)?;
            }
        }
        for &x in &mean {
            check_finite("mean", x)?;
        }
        Ok(Self {
            mean,
            cos,
            sin,
            period,
        })
    }

    pub fn harmonics(&self) -> usize {
        self.cos[0].len()
    }

    fn eval_segment(&self, i: usize, t: f64) -> (f64, f64) {
        let omega = TAU / self.period;
        let (s1, c1) = (omega * wrap(t, self.period)).sin_cos();
        let (mut s, mut c) = (s1, c1);
        let (mut e, mut de) = (self.mean[i], 0.0);
        for k in 0..self.cos[i].len() {
            let (a, b) = (self.cos[i][k], self.sin[i][k]);
            let wk = omega * (k + 1) as f64;
            e += a * c + b * s;
            de += wk * (b * c - a * s);
            // rotate to the next multiple of the angle
            let (sn, cn) = (s * c1 + c * s1, c * c1 - s * s1);
            s = sn;
            c = cn;
        }
        (e, de)
    }
}

impl StrainHistory for Fourier {
    fn segments(&self) -> usize {
        self.mean.len()
    }
    fn period(&self) -> f64 {
        self.period
    }
    fn eval(&self, t: f64, strain: &mut [f64], rate: &mut [f64]) {
        for i in 0..self.mean.len() {
            let (e, de) = self.eval_segment(i, t);
            strain[i] = e;
            rate[i] = de;
        }
    }
    fn minima(&self) -> Vec<SegmentMinimum> {
        let samples = 64 * self.harmonics().max(1) + 64;
        let h = self.period / samples as f64;
        (0..self.mean.len())
            .map(|i| {
                let f = |t: f64| self.eval_segment(i, t).0;
                let vals: Vec<f64> = (0..samples).map(|j| f(j as f64 * h)).collect();
                let mut best = SegmentMinimum {
                    value: f64::INFINITY,
                    time: 0.0,
                };
                for j in 0..samples {
                    let (l, r) = (vals[(j + samples - 1) % samples], vals[(j + 1) % samples]);
                    if vals[j] <= l && vals[j] <= r {
                        let (t, v) = golden_min(&f, (j as f64 - 1.0) * h, (j as f64 + 1.0) * h);
                        let (t, v) = if v <= vals[j] {
                            (t, v)
                        } else {
                            (j as f64 * h, vals[j])
                        };
                        if v < best.value {
                            best = SegmentMinimum {
                                value: v,
                                time: wrap(t, self.period),
                            };
                        }
                    }
                }
                best
            })
            .collect()
    }
    /// `max_n Σ_k kω (|a_nk| + |b_nk|)`.
    fn rate_bound(&self) -> f64 {
        let omega = TAU / self.period;
        (0..self.mean.len())
            .map(|n| {
                (0..self.harmonics())
                    .map(|k| (k + 1) as f64 * omega * (self.cos[n][k].abs() + self.sin[n][k].abs()))
                    .sum::<f64>()
            })
            .fold(0.0, f64::max)
    }
    /// Certified bracketing of `d = ε_i − ε_j = Δm + Σ_k Δa_k cos kωt + Δb_k sin kωt`:
    /// `|d'| ≤ ω Σ_k k (|Δa_k| + |Δb_k|)`, `|d''| ≤ ω² Σ_k k² (|Δa_k| + |Δb_k|)`; `d` is
    /// evaluated as the difference of the two segments' sums, to within
    /// `8 K ε_mach Σ (|coefficients of i| + |coefficients of j|)`.
    fn crossings(&self, i: usize, j: usize) -> Crossings {
        let omega = TAU / self.period;
        let k_max = self.harmonics();
        let (mut m1, mut m2, mut size) = (0.0, 0.0, self.mean[i].abs() + self.mean[j].abs());
        let mut spread = (self.mean[i] - self.mean[j]).abs();
        for k in 0..k_max {
            let kw = (k + 1) as f64 * omega;
            let d =
                (self.cos[i][k] - self.cos[j][k]).abs() + (self.sin[i][k] - self.sin[j][k]).abs();
            m1 += kw * d;
            m2 += kw * kw * d;
            spread += d;
            size += self.cos[i][k].abs()
                + self.sin[i][k].abs()
                + self.cos[j][k].abs()
                + self.sin[j][k].abs();
        }
        let noise = 8.0 * (k_max as f64 + 1.0) * f64::EPSILON * size;
        if spread <= noise {
            return Crossings::Identical;
        }
        let f = |t: f64| {
            let (a, da) = self.eval_segment(i, t);
            let (b, db) = self.eval_segment(j, t);
            (a - b, da - db)
        };
        let pieces = 8 * (k_max + 1);
        let h = self.period / pieces as f64;
        let mut changes = Vec::new();
        let positive = f(0.0).0 >= 0.0;
        let mut knots: Vec<(f64, f64)> = (0..pieces)
            .map(|p| {
                let t = p as f64 * h;
                (t, f(t).0)
            })
            .collect();
        // the period closes on the first knot's value: an even number of sign changes
        knots.push((self.period, knots[0].1));
        for w in knots.windows(2) {
            certified_sign_changes(
                &f,
                w[0],
                w[1],
                (m1, m2),
                (noise, noise * omega * k_max as f64),
                time_resolution(self.period),
                &mut changes,
            );
        }
        for c in &mut changes {
            c.time = wrap(c.time, self.period);
        }
        Crossings::from_changes(changes, positive)
    }
}

/// Golden-section search for a minimum of `f` on `[a, b]`, to machine precision in `t`.
fn golden_min(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if (b - a).abs() <= 4.0 * f64::EPSILON * (a.abs() + b.abs() + 1e-300) {
            break;
        }
        if f1 <= f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(x2);
        }
    }
    if f1 <= f2 { (x1, f1) } else { (x2, f2) }
}
