//! Strain histories `ε(t) ∈ ℝ^N` of an N-segment crawler (eq. 9): per-segment harmonics, the
//! identical-phase-difference (IPD) peristalsis of section 3.2, Fourier series, and tabulated
//! (measured) histories interpolated periodically.

use crate::envelope::{Crossing, Crossings, certified_sign_changes, time_resolution};
use crate::{KinematicsError, check_finite, check_positive};
use std::f64::consts::{PI, TAU};

/// Where and how low one segment's strain goes over a period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentMinimum {
    /// `min_t ε_n(t)`.
    pub value: f64,
    /// A time in `[0, T)` at which the minimum is attained.
    pub time: f64,
}

/// A `T`-periodic strain history of `N` segments with its time derivative.
pub trait StrainHistory: Send + Sync {
    /// Number of segments `N`.
    fn segments(&self) -> usize;
    /// The period `T > 0`.
    fn period(&self) -> f64;
    /// Writes `ε(t)` into `strain` and `ε̇(t)` into `rate` (both of length `N`).
    fn eval(&self, t: f64, strain: &mut [f64], rate: &mut [f64]);
    /// The minimum over one period of each segment's strain (exact where a closed form exists,
    /// otherwise sampled and refined to machine precision).
    fn minima(&self) -> Vec<SegmentMinimum>;
    /// Times in `[0, T)` at which the history is not smooth (the samples of a table); empty for
    /// analytic histories. Integrators stop there.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Where `ε_i − ε_j` changes sign over one period, from the history's own form (closed
    /// form or certified bracketing, see [`crate::envelope`]); [`Crossings::Identical`] when
    /// the two strains are the same function to the rounding of the history's parameters.
    fn crossings(&self, i: usize, j: usize) -> Crossings;
    /// An upper bound of `|ε̇_n(t)|` over all segments and times (`∞` if none is known; it
    /// only lets [`crate::lowest_segments`] skip segments far above the lowest one).
    fn rate_bound(&self) -> f64 {
        f64::INFINITY
    }
}

/// Checks the admissibility condition `ε_n(t) > −1` for all `n` and all `t` (eq. 2 in its
/// discrete form). On failure the error names the segment (1-based), the time and the strain.
pub fn check_admissible(h: &dyn StrainHistory) -> Result<(), KinematicsError> {
    let worst = h
        .minima()
        .into_iter()
        .enumerate()
        .min_by(|a, b| a.1.value.total_cmp(&b.1.value));
    match worst {
        Some((n, m)) if !(m.value > -1.0) => Err(KinematicsError::Inadmissible {
            segment: n + 1,
            time: m.time,
            strain: m.value,
        }),
        _ => Ok(()),
    }
}

fn wrap(t: f64, period: f64) -> f64 {
    let r = t.rem_euclid(period);
    if r >= period { 0.0 } else { r }
}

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

/// How a tabulated history is interpolated between samples (periodically in both cases).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Piecewise linear: `ε̇` is piecewise constant and jumps at the samples.
    Linear,
    /// Periodic cubic spline (C²): smooth `ε̇`; may overshoot noisy data slightly, and the
    /// admissibility check sees the overshoot.
    CubicSpline,
}

/// A tabulated strain history (a robot's measured strain log, columns `t, ε_1..ε_N`),
/// interpolated periodically with period `T`: the sample at `t_0 + T` is the one at `t_0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Tabulated {
    t0: f64,
    /// sample times relative to t0, with the closing time T appended.
    times: Vec<f64>,
    /// values[n][j]: segment n at sample j (with the closing sample appended).
    values: Vec<Vec<f64>>,
    /// second derivatives of the spline, same layout (empty for linear).
    second: Vec<Vec<f64>>,
    period: f64,
    interpolation: Interpolation,
}

impl Tabulated {
    /// `times[j]` strictly increasing, `rows[j]` the `N` strains at `times[j]`. A final row at
    /// `t_0 + T` is accepted if it repeats the first row (within 1e-12) and is then dropped.
    /// Errors name the 0-based data row.
    pub fn new(
        times: Vec<f64>,
        rows: Vec<Vec<f64>>,
        period: f64,
        interpolation: Interpolation,
    ) -> Result<Self, KinematicsError> {
        check_positive("period", period)?;
        let bad = |row: usize, reason: String| KinematicsError::BadTable { row, reason };
        if times.len() != rows.len() {
            return Err(KinematicsError::LengthMismatch {
                what: "table rows",
                got: rows.len(),
                expected: times.len(),
            });
        }
        if times.is_empty() {
            return Err(bad(0, "the table has no data rows".into()));
        }
        let n = rows[0].len();
        if n == 0 {
            return Err(bad(
                0,
                "no strain columns (expected t, eps_1, .., eps_N)".into(),
            ));
        }
        for (j, (t, r)) in times.iter().zip(&rows).enumerate() {
            if !t.is_finite() {
                return Err(bad(j, format!("time {t} is not a finite number")));
            }
            if r.len() != n {
                return Err(bad(j, format!("{} strain values, expected {n}", r.len())));
            }
            if let Some(k) = r.iter().position(|x| !x.is_finite()) {
                return Err(bad(
                    j,
                    format!("strain eps_{} = {} is not finite", k + 1, r[k]),
                ));
            }
            if j > 0 && !(times[j] > times[j - 1]) {
                return Err(bad(
                    j,
                    format!(
                        "time {} does not increase (previous row has {})",
                        times[j],
                        times[j - 1]
                    ),
                ));
            }
        }
        let t0 = times[0];
        let mut m = times.len();
        let span = times[m - 1] - t0;
        if span > period * (1.0 + 1e-12) {
            return Err(bad(
                m - 1,
                format!(
                    "time {} lies beyond one period T = {period} after the first row (t = {t0})",
                    times[m - 1]
                ),
            ));
        }
        if m > 1 && (span - period).abs() <= 1e-12 * period {
            let same = rows[m - 1]
                .iter()
                .zip(&rows[0])
                .all(|(a, b)| (a - b).abs() <= 1e-12 * (1.0 + b.abs()));
            if !same {
                return Err(bad(
                    m - 1,
                    "the row at t0 + T must repeat the first row of a periodic history".into(),
                ));
            }
            m -= 1;
        }
        let min_rows = match interpolation {
            Interpolation::Linear => 2,
            Interpolation::CubicSpline => 3,
        };
        if m < min_rows {
            return Err(bad(
                m.saturating_sub(1),
                format!(
                    "{m} distinct samples per period; this interpolation needs at least {min_rows}"
                ),
            ));
        }
        let mut rel: Vec<f64> = times[..m].iter().map(|t| t - t0).collect();
        rel.push(period);
        // distinct times can round to one relative time (t0 large and negative), and the last
        // sample can round onto t0 + T: every interval must keep a positive length
        if let Some(j) = (1..=m).find(|&j| !(rel[j] > rel[j - 1])) {
            return Err(bad(
                j.min(m - 1),
                format!(
                    "time {} is too close to the {} (t0 = {t0}, T = {period}): the interval between them rounds to zero",
                    if j < m { times[j] } else { times[m - 1] },
                    if j < m {
                        "previous row"
                    } else {
                        "end of the period t0 + T"
                    }
                ),
            ));
        }
        let values: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let mut v: Vec<f64> = rows[..m].iter().map(|r| r[k]).collect();
                v.push(v[0]);
                v
            })
            .collect();
        let second: Vec<Vec<f64>> = match interpolation {
            Interpolation::Linear => Vec::new(),
            Interpolation::CubicSpline => values.iter().map(|v| periodic_spline(&rel, v)).collect(),
        };
        if let Some((j, k)) = overflowing_piece(&rel, &values, &second) {
            return Err(bad(
                j,
                format!(
                    "eps_{} between t = {} and the next sample: the interpolated strain or its rate overflows (the strains are too large for samples this close in time)",
                    k + 1,
                    t0 + rel[j]
                ),
            ));
        }
        Ok(Self {
            t0,
            times: rel,
            values,
            second,
            period,
            interpolation,
        })
    }

    /// Locates `t` (absolute) in the table: interval index and position in it.
    fn locate(&self, t: f64) -> (usize, f64) {
        let tau = wrap(t - self.t0, self.period);
        let m = self.times.len() - 1;
        let j = match self.times.binary_search_by(|x| x.total_cmp(&tau)) {
            Ok(j) => j.min(m - 1),
            Err(j) => j.saturating_sub(1).min(m - 1),
        };
        (j, tau)
    }

    fn eval_piece(&self, k: usize, j: usize, tau: f64) -> (f64, f64) {
        let (ta, tb) = (self.times[j], self.times[j + 1]);
        let h = tb - ta;
        let (ya, yb) = (self.values[k][j], self.values[k][j + 1]);
        match self.interpolation {
            Interpolation::Linear => {
                // from the nearer sample: `ya + s (τ − ta)` alone cancels near `tb` when
                // |ya| ≫ |yb| (3e44 and 0.1 gave 0 at τ → tb, below both samples); from the
                // nearer end the value is exact at both samples and never leaves [ya, yb] by
                // more than one rounding of the larger sample
                let s = (yb - ya) / h;
                let v = if tau - ta <= tb - tau {
                    ya + s * (tau - ta)
                } else {
                    yb - s * (tb - tau)
                };
                (v, s)
            }
            Interpolation::CubicSpline => {
                let (ma, mb) = (self.second[k][j], self.second[k][j + 1]);
                let (a, b) = (tb - tau, tau - ta);
                let ca = ya / h - ma * h / 6.0;
                let cb = yb / h - mb * h / 6.0;
                let v = ma * a * a * a / (6.0 * h) + mb * b * b * b / (6.0 * h) + ca * a + cb * b;
                let d = -ma * a * a / (2.0 * h) + mb * b * b / (2.0 * h) - ca + cb;
                (v, d)
            }
        }
    }
}

/// The first piece `(interval j, segment k)` on which `eval_piece` could overflow: each term
/// it forms — `y/h`, the slope, `M h`, `M h²` and `M h³` — is bounded here, with a factor 16 of
/// headroom for the sums of a few of them. The data terms are checked on every piece before
/// the spline's (whose second derivatives spread an overflow over the whole period), so the
/// piece named is next to the offending sample. `None` when every piece is finite everywhere.
fn overflowing_piece(
    rel: &[f64],
    values: &[Vec<f64>],
    second: &[Vec<f64>],
) -> Option<(usize, usize)> {
    let pieces = rel.len() - 1;
    let h = |j: usize| rel[j + 1] - rel[j];
    let data = |j: usize, v: &[f64]| {
        let y = v[j].abs() + v[j + 1].abs();
        y + y / h(j)
    };
    let spline = |j: usize, m: &[f64]| {
        let mh = (m[j].abs() + m[j + 1].abs()) * h(j);
        mh + mh * h(j) + mh * h(j) * h(j)
    };
    let over = |b: f64| !(16.0 * b).is_finite();
    (0..pieces)
        .find_map(|j| {
            (0..values.len())
                .find(|&k| over(data(j, &values[k])))
                .map(|k| (j, k))
        })
        .or_else(|| {
            (0..pieces).find_map(|j| {
                (0..second.len())
                    .find(|&k| over(spline(j, &second[k])))
                    .map(|k| (j, k))
            })
        })
}

/// Second derivatives of the periodic cubic spline through `(x_j, y_j)`, `y_m = y_0`
/// (cyclic tridiagonal system, solved by the Sherman–Morrison form of the Thomas algorithm).
fn periodic_spline(x: &[f64], y: &[f64]) -> Vec<f64> {
    let m = x.len() - 1; // number of intervals = distinct samples
    let h: Vec<f64> = (0..m).map(|j| x[j + 1] - x[j]).collect();
    // equation i (i = 0..m-1): h_{i-1} M_{i-1} + 2(h_{i-1}+h_i) M_i + h_i M_{i+1} = rhs_i
    let hm = |i: usize| h[(i + m - 1) % m];
    let slope = |j: usize| (y[j + 1] - y[j]) / h[j];
    let sub: Vec<f64> = (0..m).map(hm).collect();
    let diag: Vec<f64> = (0..m).map(|i| 2.0 * (hm(i) + h[i])).collect();
    let sup: Vec<f64> = h.clone();
    let rhs: Vec<f64> = (0..m)
        .map(|i| 6.0 * (slope(i) - slope((i + m - 1) % m)))
        .collect();
    let mut sol = solve_cyclic(&sub, &diag, &sup, &rhs);
    sol.push(sol[0]);
    sol
}

/// Solves the cyclic tridiagonal system `sub_i x_{i−1} + diag_i x_i + sup_i x_{i+1} = r_i`
/// (indices mod m). Diagonally dominant here, so no pivoting is needed.
fn solve_cyclic(sub: &[f64], diag: &[f64], sup: &[f64], r: &[f64]) -> Vec<f64> {
    let m = diag.len();
    if m == 3 {
        // dense 3×3 (the corner entries coincide with the off-diagonals)
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            a[i][i] += diag[i];
            a[i][(i + 2) % 3] += sub[i];
            a[i][(i + 1) % 3] += sup[i];
        }
        return solve3(a, [r[0], r[1], r[2]]).to_vec();
    }
    let gamma = -diag[0];
    let (alpha, beta) = (sup[m - 1], sub[0]); // A[m-1][0], A[0][m-1]
    let mut d = diag.to_vec();
    d[0] -= gamma;
    d[m - 1] -= alpha * beta / gamma;
    let x = thomas(sub, &d, sup, r);
    let mut u = vec![0.0; m];
    u[0] = gamma;
    u[m - 1] = alpha;
    let z = thomas(sub, &d, sup, &u);
    let fact = (x[0] + beta * x[m - 1] / gamma) / (1.0 + z[0] + beta * z[m - 1] / gamma);
    x.iter().zip(&z).map(|(a, b)| a - fact * b).collect()
}

fn thomas(sub: &[f64], diag: &[f64], sup: &[f64], r: &[f64]) -> Vec<f64> {
    let m = diag.len();
    let mut c = vec![0.0; m];
    let mut d = vec![0.0; m];
    c[0] = sup[0] / diag[0];
    d[0] = r[0] / diag[0];
    for i in 1..m {
        let den = diag[i] - sub[i] * c[i - 1];
        c[i] = sup[i] / den;
        d[i] = (r[i] - sub[i] * d[i - 1]) / den;
    }
    let mut x = vec![0.0; m];
    x[m - 1] = d[m - 1];
    for i in (0..m - 1).rev() {
        x[i] = d[i] - c[i] * x[i + 1];
    }
    x
}

fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> [f64; 3] {
    for col in 0..3 {
        let piv = (col..3)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap();
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..3 {
            let f = a[row][col] / a[col][col];
            for k in col..3 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; 3];
    for i in (0..3).rev() {
        let s: f64 = (i + 1..3).map(|k| a[i][k] * x[k]).sum();
        x[i] = (b[i] - s) / a[i][i];
    }
    x
}

impl StrainHistory for Tabulated {
    fn segments(&self) -> usize {
        self.values.len()
    }
    fn period(&self) -> f64 {
        self.period
    }
    fn eval(&self, t: f64, strain: &mut [f64], rate: &mut [f64]) {
        let (j, tau) = self.locate(t);
        for k in 0..self.values.len() {
            let (v, d) = self.eval_piece(k, j, tau);
            strain[k] = v;
            rate[k] = d;
        }
    }
    fn minima(&self) -> Vec<SegmentMinimum> {
        let m = self.times.len() - 1;
        (0..self.values.len())
            .map(|k| {
                let mut best = SegmentMinimum {
                    value: f64::INFINITY,
                    time: 0.0,
                };
                let mut consider = |tau: f64, v: f64| {
                    if v < best.value {
                        best = SegmentMinimum {
                            value: v,
                            time: wrap(self.t0 + tau, self.period),
                        };
                    }
                };
                for j in 0..m {
                    consider(self.times[j], self.values[k][j]);
                    if self.interpolation == Interpolation::CubicSpline {
                        // stationary points of the cubic piece: S'(τ) = 0 is quadratic in b = τ − t_a
                        let (ta, tb) = (self.times[j], self.times[j + 1]);
                        let h = tb - ta;
                        let (ya, yb) = (self.values[k][j], self.values[k][j + 1]);
                        let (ma, mb) = (self.second[k][j], self.second[k][j + 1]);
                        // S'(b) = -ma (h-b)^2/(2h) + mb b^2/(2h) + (yb-ya)/h - (mb-ma) h/6
                        let qa = (mb - ma) / (2.0 * h);
                        let qb = ma;
                        let qc = -ma * h / 2.0 + (yb - ya) / h - (mb - ma) * h / 6.0;
                        for b in quadratic_roots(qa, qb, qc) {
                            if b > 0.0 && b < h {
                                let (v, _) = self.eval_piece(k, j, ta + b);
                                consider(ta + b, v);
                            }
                        }
                    }
                }
                best
            })
            .collect()
    }
    /// The sample times: `ε̇` jumps there (linear) or `ε⃛` does (cubic spline); integrators
    /// that stop there keep their full order.
    fn breakpoints(&self) -> Vec<f64> {
        let mut b: Vec<f64> = self.times[..self.times.len() - 1]
            .iter()
            .map(|t| wrap(self.t0 + t, self.period))
            .collect();
        b.sort_by(f64::total_cmp);
        b
    }
    /// The largest slope of the pieces (linear), or `|Δy/h| + (|M_a| + |M_b|) h/2` (cubic).
    fn rate_bound(&self) -> f64 {
        let m = self.times.len() - 1;
        let mut best: f64 = 0.0;
        for (k, v) in self.values.iter().enumerate() {
            for p in 0..m {
                let h = self.times[p + 1] - self.times[p];
                let mut b = ((v[p + 1] - v[p]) / h).abs();
                if self.interpolation == Interpolation::CubicSpline {
                    b += (self.second[k][p].abs() + self.second[k][p + 1].abs()) * h / 2.0;
                }
                best = best.max(b);
            }
        }
        // rounding of the evaluation
        best * (1.0 + 1e-12)
    }
    /// Piece by piece: a linear difference has its root in closed form; a cubic one is
    /// bracketed with the piece's own bounds (`|d''| ≤ max(|ΔM_a|, |ΔM_b|)`, since `d''` is
    /// linear between the knots' second derivatives, and
    /// `|d'| ≤ |Δslope| + (|ΔM_a| + |ΔM_b|) h/2`). Identical when every sample differs by
    /// no more than the rounding of the data.
    fn crossings(&self, i: usize, j: usize) -> Crossings {
        let m = self.times.len() - 1;
        let (vi, vj) = (&self.values[i], &self.values[j]);
        let size = vi
            .iter()
            .chain(vj.iter())
            .fold(0.0f64, |a, x| a.max(x.abs()));
        let noise = 16.0 * f64::EPSILON * size;
        if vi.iter().zip(vj).all(|(a, b)| (a - b).abs() <= noise) {
            return Crossings::Identical;
        }
        let mut changes = Vec::new();
        let positive = vi[0] - vj[0] >= 0.0;
        let resolution = time_resolution(self.period);
        for p in 0..m {
            let (ta, tb) = (self.times[p], self.times[p + 1]);
            let (da, db) = (vi[p] - vj[p], vi[p + 1] - vj[p + 1]);
            match self.interpolation {
                Interpolation::Linear => {
                    if (da >= 0.0) != (db >= 0.0) {
                        changes.push(Crossing {
                            time: ta + (tb - ta) * (da / (da - db)).clamp(0.0, 1.0),
                            falling: da >= 0.0,
                        });
                    }
                }
                Interpolation::CubicSpline => {
                    let h = tb - ta;
                    let (dma, dmb) = (
                        self.second[i][p] - self.second[j][p],
                        self.second[i][p + 1] - self.second[j][p + 1],
                    );
                    let m2 = dma.abs().max(dmb.abs());
                    let m1 = ((db - da) / h).abs() + (dma.abs() + dmb.abs()) * h / 2.0;
                    let f = |tau: f64| {
                        let (a, ra) = self.eval_piece(i, p, tau);
                        let (b, rb) = self.eval_piece(j, p, tau);
                        (a - b, ra - rb)
                    };
                    certified_sign_changes(
                        &f,
                        (ta, da),
                        (tb, db),
                        (m1, m2),
                        (noise, noise * (1.0 / h + m2 * h)),
                        resolution,
                        &mut changes,
                    );
                }
            }
        }
        for c in &mut changes {
            c.time = wrap(self.t0 + c.time, self.period);
        }
        Crossings::from_changes(changes, positive)
    }
}

/// Real roots of `a x² + b x + c` (numerically stable form); a = 0 handled. The
/// coefficients are first scaled by the power of two that brings the largest into [1, 2), so
/// `b²` and `4ac` cannot overflow (coefficients of 1e154 lost the roots: a fuzz finding); the
/// scaling is exact, so the roots are those of the unscaled formula bit for bit wherever that
/// one did not overflow or underflow.
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    let scale = a.abs().max(b.abs()).max(c.abs());
    if scale == 0.0 || !scale.is_finite() {
        return Vec::new();
    }
    let k = power_of_two(-(scale.log2().floor() as i32));
    let (a, b, c) = (a * k, b * k, c * k);
    // only an exactly vanishing `a` is linear: a small one still matters where the root is
    // large (`a x²` with |a| = 1e-14 |c| and x ~ 1e7 is 0.3 c; a fuzz finding), and the stable
    // form below gives both roots accurately for any a ≠ 0 (the far one ≈ −b/a, the near one
    // c/q ≈ −c/b)
    if a == 0.0 {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

/// `2^e`, exactly, for `e` clamped to the normal exponents [−1022, 1023].
fn power_of_two(e: i32) -> f64 {
    f64::from_bits(((e.clamp(-1022, 1023) + 1023) as u64) << 52)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fd_rate(h: &dyn StrainHistory, t: f64) -> Vec<f64> {
        let n = h.segments();
        let d = 1e-6 * h.period();
        let (mut a, mut b, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        h.eval(t + d, &mut a, &mut r);
        h.eval(t - d, &mut b, &mut r);
        a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * d)).collect()
    }

    #[test]
    fn harmonic_rates_match_finite_differences() {
        let h =
            Harmonics::with_mean(vec![0.1, -0.2], vec![0.3, -0.25], vec![0.4, 2.0], 1.7).unwrap();
        let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
        for t in [0.0, 0.3, 1.1, 5.9] {
            h.eval(t, &mut e, &mut r);
            let fd = fd_rate(&h, t);
            for i in 0..2 {
                assert!((r[i] - fd[i]).abs() < 1e-7, "t={t}");
                let direct =
                    h.means()[i] + h.amplitudes()[i] * (TAU * t / 1.7 + h.phases()[i]).sin();
                assert!((e[i] - direct).abs() < 1e-14);
            }
        }
    }

    /// Fuzz finding (strain_csv): samples 3.3·10⁴⁴ and 0.1 one interval apart; the linear piece
    /// formed `ya + s (τ − ta)` and gave 0 near the second sample, below both samples and below
    /// the reported minimum. The linear interpolant (the cubic one needs three samples) stays
    /// at or above the minimum it reports and hits the samples.
    #[test]
    fn interpolants_stay_above_their_minimum_next_to_a_huge_sample() {
        let times = vec![12e-3, 33333335.0];
        // the fuzzer's value, 46 digits (3.33e44 itself happens to round the other way)
        let huge: f64 = "0333333333333333333333333333333333333333333333"
            .parse()
            .unwrap();
        let rows = vec![vec![-0.5, huge], vec![0.3, 0.1]];
        // the period of a log: one spacing past the last row (the closing piece runs from
        // 0.1 back to 3.33e44)
        let period = 2.0 * (times[1] - times[0]);
        {
            let interp = Interpolation::Linear;
            let tab = Tabulated::new(times.clone(), rows.clone(), period, interp).unwrap();
            let minima = tab.minima();
            let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
            // approach both samples of both pieces, where the cancellation was: the times
            // the fuzz harness asked (t0 − (i + ½)·T wraps to a hair below the second sample)
            // and times one to 64 units in the last place from each sample
            let ulp = 2f64.powi(-27);
            let ts = (0..8)
                .map(|i| times[0] - period * (i as f64 + 0.5))
                .chain((1..=64).flat_map(|k| {
                    let d = k as f64 * ulp;
                    [
                        times[0] + d,
                        times[1] - d,
                        times[1] + d,
                        times[0] + period - d,
                    ]
                }));
            for t in ts {
                tab.eval(t, &mut e, &mut r);
                for (i, m) in minima.iter().enumerate() {
                    assert!(
                        e[i] >= m.value - 1e-9 * (1.0 + e[i].abs()),
                        "{interp:?}, t = {t}: segment {i}: {} below the minimum {}",
                        e[i],
                        m.value
                    );
                }
            }
            tab.eval(times[0], &mut e, &mut r);
            assert_eq!(e, vec![-0.5, huge]);
            tab.eval(times[1], &mut e, &mut r);
            assert_eq!(e, vec![0.3, 0.1]);
        }
    }

    #[test]
    fn harmonic_minimum_is_exact() {
        let h =
            Harmonics::with_mean(vec![0.1, -0.2], vec![0.3, -0.25], vec![0.4, 2.0], 1.7).unwrap();
        let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
        for (i, m) in h.minima().iter().enumerate() {
            h.eval(m.time, &mut e, &mut r);
            assert!((e[i] - m.value).abs() < 1e-14);
            assert!((m.value - (h.means()[i] - h.amplitudes()[i].abs())).abs() < 1e-15);
        }
    }

    #[test]
    fn inadmissible_history_names_segment_and_time() {
        let h = Harmonics::new(vec![0.5, 1.2, 0.1], vec![0.0, 1.0, 2.0], 2.0).unwrap();
        match check_admissible(&h) {
            Err(KinematicsError::Inadmissible {
                segment,
                time,
                strain,
            }) => {
                assert_eq!(segment, 2);
                assert!((strain + 1.2).abs() < 1e-15);
                let (mut e, mut r) = (vec![0.0; 3], vec![0.0; 3]);
                h.eval(time, &mut e, &mut r);
                assert!((e[1] + 1.2).abs() < 1e-12);
            }
            other => panic!("expected inadmissible, got {other:?}"),
        }
    }

    #[test]
    fn fourier_matches_direct_sum_and_finds_minimum() {
        let f = Fourier::new(
            vec![0.05],
            vec![vec![0.2, 0.0, 0.1]],
            vec![vec![0.1, -0.15, 0.0]],
            0.8,
        )
        .unwrap();
        let (mut e, mut r) = ([0.0], [0.0]);
        let direct = |t: f64| {
            let w = TAU / 0.8;
            0.05 + 0.2 * (w * t).cos() + 0.1 * (w * t).sin() - 0.15 * (2.0 * w * t).sin()
                + 0.1 * (3.0 * w * t).cos()
        };
        for t in [0.0, 0.11, 0.5, 3.3] {
            f.eval(t, &mut e, &mut r);
            assert!((e[0] - direct(t)).abs() < 1e-14);
            assert!((r[0] - fd_rate(&f, t)[0]).abs() < 1e-7);
        }
        let m = f.minima()[0];
        let brute = (0..200_000)
            .map(|j| direct(j as f64 * 0.8 / 200_000.0))
            .fold(f64::INFINITY, f64::min);
        assert!(m.value <= brute + 1e-15 && m.value > brute - 1e-9);
    }

    #[test]
    fn spline_reproduces_a_sampled_harmonic() {
        let period = 2.0;
        let m = 400;
        let times: Vec<f64> = (0..m).map(|j| j as f64 * period / m as f64).collect();
        let rows: Vec<Vec<f64>> = times
            .iter()
            .map(|t| vec![0.3 * (TAU * t / period).sin()])
            .collect();
        let tab = Tabulated::new(times, rows, period, Interpolation::CubicSpline).unwrap();
        let (mut e, mut r) = ([0.0], [0.0]);
        for t in [0.0123, 0.77, 1.999, 2.5] {
            tab.eval(t, &mut e, &mut r);
            assert!((e[0] - 0.3 * (TAU * t / period).sin()).abs() < 1e-9);
            assert!((r[0] - 0.3 * TAU / period * (TAU * t / period).cos()).abs() < 1e-6);
        }
        let min = tab.minima()[0];
        assert!((min.value + 0.3).abs() < 1e-9 && (min.time - 1.5).abs() < 1e-4);
    }

    /// Every reported crossing is a zero of `ε_i − ε_j` with the stated direction, and the
    /// count matches a fine sampling of the sign.
    fn check_crossings(h: &dyn StrainHistory, i: usize, j: usize, expect: usize) {
        let n = h.segments();
        let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
        let mut d = |t: f64| {
            h.eval(t, &mut e, &mut r);
            e[i] - e[j]
        };
        let list = match h.crossings(i, j) {
            Crossings::At(list) => list,
            other => panic!("expected crossings, got {other:?}"),
        };
        assert_eq!(list.len(), expect, "{list:?}");
        let eps = 1e-7 * h.period();
        for c in &list {
            assert!(d(c.time).abs() < 1e-13, "{c:?}: d = {}", d(c.time));
            assert_eq!(d(c.time - eps) > 0.0, c.falling, "{c:?}");
            assert_eq!(d(c.time + eps) < 0.0, c.falling, "{c:?}");
        }
        let m = 100_000;
        let changes = (0..m)
            .filter(|&k| {
                let t = k as f64 * h.period() / m as f64;
                (d(t) >= 0.0) != (d(t + h.period() / m as f64) >= 0.0)
            })
            .count();
        assert_eq!(changes, expect);
    }

    #[test]
    fn harmonic_crossings_are_closed_form_zeros() {
        let h = Harmonics::with_mean(
            vec![0.1, -0.05, 0.1],
            vec![0.3, -0.25, 0.3],
            vec![0.4, 2.0, 0.4 + 6.0 * TAU],
            1.7,
        )
        .unwrap();
        check_crossings(&h, 0, 1, 2);
        check_crossings(&h, 1, 2, 2);
        // the same harmonic with its phase 6 turns on: identical to rounding
        assert_eq!(h.crossings(0, 2), Crossings::Identical);
        // |Δm| ≥ C: never crossing
        let far =
            Harmonics::with_mean(vec![0.0, 0.5], vec![0.1, 0.1], vec![0.0, 1.0], 1.0).unwrap();
        assert_eq!(far.crossings(0, 1), Crossings::Never { positive: false });
    }

    #[test]
    fn fourier_and_table_crossings_are_zeros_found_by_sampling() {
        let f = Fourier::new(
            vec![0.0, 0.02],
            vec![vec![0.2, 0.0, 0.1], vec![0.1, 0.05, 0.0]],
            vec![vec![0.1, -0.15, 0.0], vec![0.0, 0.1, -0.1]],
            0.8,
        )
        .unwrap();
        let n = match f.crossings(0, 1) {
            Crossings::At(l) => l.len(),
            other => panic!("{other:?}"),
        };
        assert!(n >= 2);
        check_crossings(&f, 0, 1, n);
        let times: Vec<f64> = (0..40).map(|j| 0.1 + j as f64 * 0.02).collect();
        let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
        let rows: Vec<Vec<f64>> = times
            .iter()
            .map(|&t| {
                f.eval(t, &mut e, &mut r);
                e.clone()
            })
            .collect();
        for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
            let tab = Tabulated::new(times.clone(), rows.clone(), 0.8, interp).unwrap();
            let n = match tab.crossings(0, 1) {
                Crossings::At(l) => l.len(),
                other => panic!("{other:?}"),
            };
            check_crossings(&tab, 0, 1, n);
        }
    }

    #[test]
    fn table_errors_name_rows() {
        let t = vec![0.0, 0.5, 0.4];
        let rows = vec![vec![0.0], vec![0.1], vec![0.2]];
        assert!(matches!(
            Tabulated::new(t, rows, 1.0, Interpolation::Linear),
            Err(KinematicsError::BadTable { row: 2, .. })
        ));
        let t = vec![0.0, 0.5, 1.0];
        let rows = vec![vec![0.0], vec![0.1], vec![0.2]];
        assert!(matches!(
            Tabulated::new(t, rows, 1.0, Interpolation::Linear),
            Err(KinematicsError::BadTable { row: 2, .. })
        ));
    }

    /// Fuzz finding (`strain_csv`, FUZZING.md): strains near 1e307 sampled 0.05 apart made the
    /// slopes and the spline's second derivatives infinite, and `eval` returned NaN.
    #[test]
    fn tables_whose_interpolant_overflows_are_refused() {
        let times: Vec<f64> = (0..6).map(|j| j as f64 * 0.05).collect();
        let mut rows = vec![vec![0.1, -0.2]; 6];
        rows[3][1] = 2.1e307;
        for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
            match Tabulated::new(times.clone(), rows.clone(), 0.3, interp) {
                Err(KinematicsError::BadTable { row, reason }) => {
                    assert_eq!(row, 2, "{interp:?}: {reason}");
                    assert!(
                        reason.contains("eps_2") && reason.contains("overflows"),
                        "{reason}"
                    );
                }
                other => panic!("{interp:?}: expected BadTable, got {other:?}"),
            }
        }
        // samples a subnormal time apart: y/h overflows
        let r = Tabulated::new(
            vec![0.0, 1e-310, 0.5],
            vec![vec![0.5], vec![0.4], vec![0.1]],
            1.0,
            Interpolation::Linear,
        );
        assert!(
            matches!(r, Err(KinematicsError::BadTable { row: 0, .. })),
            "{r:?}"
        );
    }

    /// Seen while fixing the overflow above (not a fuzzer input): distinct times can round to
    /// one relative time when t0 is large and negative (here 0.5 and 0.75 both become 1e16 after `t − t0`), an interval of
    /// length zero and a division by it.
    #[test]
    fn times_that_round_together_are_refused() {
        let r = Tabulated::new(
            vec![-1e16, 0.5, 0.75],
            vec![vec![0.1], vec![0.2], vec![0.3]],
            2e16,
            Interpolation::Linear,
        );
        match r {
            Err(KinematicsError::BadTable { row: 2, reason }) => {
                assert!(reason.contains("rounds to zero"), "{reason}")
            }
            other => panic!("expected BadTable at row 2, got {other:?}"),
        }
    }

    /// Large strains far from the overflow threshold are still accepted and evaluate finite.
    #[test]
    fn large_but_finite_tables_are_accepted() {
        let times = vec![0.0, 1.0, 2.0, 3.0];
        let rows = vec![vec![1e300], vec![-1e300], vec![5e299], vec![0.0]];
        for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
            let tab = Tabulated::new(times.clone(), rows.clone(), 4.0, interp).unwrap();
            let (mut e, mut r) = ([0.0], [0.0]);
            for t in [0.0, 0.3, 1.5, 2.9, 3.7] {
                tab.eval(t, &mut e, &mut r);
                assert!(e[0].is_finite() && r[0].is_finite(), "{interp:?} t = {t}");
            }
            assert!(tab.minima()[0].value.is_finite());
        }
    }

    /// Fuzz finding (`strain_csv`, fuzz/regressions/strain_csv/): with a strain of 1e154 the
    /// spline's stationary-point quadratic overflowed (`b² = ∞`), its roots were lost and the
    /// reported minimum was a sample, −2, where the spline dips to about −2e153.
    #[test]
    fn spline_minima_of_large_strains_are_the_spline_minima() {
        let times = vec![1.1, 2.0, 3.0];
        let rows = vec![vec![0.0], vec![-2.0], vec![1e154]];
        for period in [2.85, 4.0] {
            let tab = Tabulated::new(
                times.clone(),
                rows.clone(),
                period,
                Interpolation::CubicSpline,
            )
            .unwrap();
            let m = tab.minima()[0];
            let (mut e, mut r) = ([0.0], [0.0]);
            let mut lowest = f64::INFINITY;
            for j in 0..20_000 {
                tab.eval(1.1 + period * j as f64 / 20_000.0, &mut e, &mut r);
                lowest = lowest.min(e[0]);
            }
            // the dense samples cannot go below the minimum (beyond rounding at this scale), and
            // they come within the curvature of one sampling step of it
            let scale = 1e154;
            assert!(
                m.value <= lowest + 1e-12 * scale,
                "T = {period}: {m:?} vs {lowest}"
            );
            assert!(
                m.value >= lowest - 1e-6 * scale,
                "T = {period}: {m:?} vs {lowest}"
            );
            tab.eval(m.time, &mut e, &mut r);
            assert!(
                (e[0] - m.value).abs() <= 1e-12 * scale,
                "{m:?}: ε = {}",
                e[0]
            );
        }
    }

    /// Fuzz finding (`strain_csv`, fuzz/regressions/strain_csv/): one interval of 1.8e7 s
    /// among intervals of 0.05 s; the spline dips to −3.10e6 inside it, but its stationary
    /// point was lost (the quadratic's `a` was below 1e-14 of its other coefficients and was
    /// dropped, while `a x²` at x ~ 7e6 is a third of `c`) and the minimum reported −2.96e6.
    #[test]
    fn spline_minima_on_a_long_interval_are_the_spline_minima() {
        let times = vec![1.75, 1.8, 1.85, 1.9, 17950000.0];
        let rows: Vec<Vec<f64>> = [0.226777, 0.194499, 0.153948, 0.106644, 0.054559]
            .iter()
            .map(|&y| vec![y])
            .collect();
        let period = (times[4] - times[0]) * 5.0 / 4.0;
        let tab = Tabulated::new(times, rows, period, Interpolation::CubicSpline).unwrap();
        let m = tab.minima()[0];
        let (mut e, mut r) = ([0.0], [0.0]);
        let mut lowest = f64::INFINITY;
        for j in 0..200_000 {
            tab.eval(1.75 + period * j as f64 / 200_000.0, &mut e, &mut r);
            lowest = lowest.min(e[0]);
        }
        // dense samples cannot go below the minimum; within one sampling step (112 s) of it
        // the curvature (|M| ≤ 2e-7 on that interval) adds less than 1e-3
        assert!(m.value <= lowest + 1e-9 * lowest.abs(), "{m:?} vs {lowest}");
        assert!(m.value >= lowest - 1e-3, "{m:?} vs {lowest}");
        assert!(m.value < -3.0e6, "{m:?}");
    }

    #[test]
    fn quadratic_roots_are_scale_free() {
        // roots 2 and −3 of (x − 2)(x + 3) = x² + x − 6, at every scale of the coefficients
        for e in [-1000, -300, -100, 0, 100, 300, 1000] {
            let k = 2f64.powi(e);
            let mut r = quadratic_roots(k, k, -6.0 * k);
            r.sort_by(f64::total_cmp);
            assert_eq!(r, vec![-3.0, 2.0], "scale 2^{e}");
        }
        assert_eq!(power_of_two(0), 1.0);
        assert_eq!(power_of_two(-1022), f64::MIN_POSITIVE);
        assert_eq!(power_of_two(1023), 2f64.powi(1023));
    }

    #[test]
    fn linear_table_closing_row_and_breakpoints() {
        let t = vec![0.0, 0.25, 0.5, 1.0];
        let rows = vec![vec![0.0], vec![0.2], vec![-0.1], vec![0.0]];
        let tab = Tabulated::new(t, rows, 1.0, Interpolation::Linear).unwrap();
        assert_eq!(tab.breakpoints(), vec![0.0, 0.25, 0.5]);
        let (mut e, mut r) = ([0.0], [0.0]);
        tab.eval(0.75, &mut e, &mut r);
        assert!((e[0] + 0.05).abs() < 1e-15 && (r[0] - 0.2).abs() < 1e-14);
        tab.eval(1.125, &mut e, &mut r);
        assert!((e[0] - 0.1).abs() < 1e-15);
        assert_eq!(tab.minima()[0].value, -0.1);
    }
}
