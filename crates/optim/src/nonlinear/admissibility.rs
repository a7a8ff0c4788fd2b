//! Admissibility: each segment's strain and its minima over a period (the margin
//! constraint `1 + ε_n(t) ≥ m`), the time-shift generator, and the margin's vectors.

use super::*;

impl NonlinearProblem {
    /// `ε_n(t)`, `ε̇_n(t)`, `ε̈_n(t)` of segment `n` (0-based) of the flat gait `x`.
    pub(super) fn segment_at(&self, x: &[f64], n: usize, t: f64) -> (f64, f64, f64) {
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
    pub(super) fn minima_flat(&self, x: &[f64]) -> Vec<SegmentMinimum> {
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
    pub(super) fn shift_generator(&self, x: &[f64]) -> Vec<f64> {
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
    pub(super) fn margin_vectors(&self, n: usize, m: &SegmentMinimum) -> (Vec<f64>, Vec<f64>) {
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
}
