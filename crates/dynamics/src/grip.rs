//! The N-segment crawler at `p = ∞` (free slip / perfect grip), exactly.
//!
//! As `p → ∞` the normalised weights `w̃_n = (1+ε_n)^{1−p} / max_m (1+ε_m)^{1−p}` of eq. (11)
//! tend to the indicator of the lowest group `S(t) = argmin_n ε_n(t)`, shared equally between
//! segments whose strains are identical (equal weights stay equal for every finite `p`). So,
//! with `k = |S|`,
//!
//! `ẋ0 = −(L/k) Σ_{n∈S} (ε̇_n/2 + Σ_{m<n} ε̇_m) + q F`,
//!
//! and the drift is an exact time derivative: `ẋ0 = −(1/k) d/dt Σ_{n∈S} Φ_n(ε(t))` with
//! `Φ_n(ε) = L (Σ_{m<n} ε_m + ε_n/2)`, the position of the middle of segment n relative to x0,
//! less its reference position `L(n − 1/2)`. The gripping segments' middles stay put. Over an
//! interval `[a, b]` on which `S` does not change,
//!
//! `x0(b) − x0(a) = −(1/k) Σ_{n∈S} [Φ_n(ε(b)) − Φ_n(ε(a))]`,
//!
//! and the displacement per period (eq. 12) is the sum of these over the lower envelope of the
//! strains ([`peristalsis_kinematics::lowest_segments`], switch times from each history's own
//! form). The force term: `q = e^{−ℓ}/(μ L k)` with the log scale `ℓ = +∞` when the lowest
//! strain is negative (perfect grip: `q = 0`, a force does not move the body), `ℓ = 0` when it
//! is exactly 0 (`q = 1/(μLk)`), `ℓ = −∞` when it is positive (free slip: `q = ∞`, an error
//! with a force).
//!
//! [`GripSchedule`] holds the envelope; the exact sum, the ODE of [`crate::integrate`] (which
//! stops at every switch) and the quadrature of [`crate::period_displacement`] all use it, and
//! the tests check them against each other and against an envelope found independently.

use crate::DynamicsError;
use crate::discrete::Crawler;
use peristalsis_kinematics::envelope::time_resolution;
use peristalsis_kinematics::{LowestInterval, StrainHistory, lowest_segments};

/// The lower envelope of a history over one period: who grips when at `p = ∞`.
#[derive(Debug, Clone, PartialEq)]
pub struct GripSchedule {
    intervals: Vec<LowestInterval>,
    period: f64,
}

impl GripSchedule {
    pub fn new(history: &dyn StrainHistory) -> Result<Self, DynamicsError> {
        Ok(Self {
            intervals: lowest_segments(history)?,
            period: history.period(),
        })
    }

    /// The intervals of constant lowest group, covering `[0, T)`.
    pub fn intervals(&self) -> &[LowestInterval] {
        &self.intervals
    }

    /// The switch times in `(0, T)`.
    pub fn switches(&self) -> Vec<f64> {
        self.intervals[1..].iter().map(|i| i.start).collect()
    }

    /// The index of the interval containing `t` (taken modulo `T`; a switch time belongs to
    /// the interval it starts).
    pub fn locate(&self, t: f64) -> usize {
        let tau = t.rem_euclid(self.period);
        self.intervals
            .partition_point(|i| i.start <= tau)
            .saturating_sub(1)
    }

    /// The group gripping at `t`.
    pub fn group_at(&self, t: f64) -> &[usize] {
        &self.intervals[self.locate(t)].group
    }
}

/// `(1/k) Σ_{n∈S} Φ_n(ε)`, `Φ_n = L (Σ_{m<n} ε_m + ε_n/2)`, for a sorted group `S`.
pub fn grip_potential(length: f64, strain: &[f64], group: &[usize]) -> f64 {
    let mut prefix = 0.0;
    let mut next = 0;
    let mut sum = 0.0;
    for &n in group {
        while next < n {
            prefix += strain[next];
            next += 1;
        }
        sum += prefix + 0.5 * strain[n];
    }
    length * sum / group.len() as f64
}

impl Crawler {
    /// `ẋ0` of eq. (11) at `p = ∞` with the grip on `group` (sorted, the lowest segments):
    /// `−(L/k) Σ_{n∈S} (ε̇_n/2 + Σ_{m<n} ε̇_m) + q F`, `q` as in the module docs (for a
    /// heterogeneous body the weighted form of [`crate::body`]).
    pub fn grip_velocity(
        &self,
        strain: &[f64],
        rate: &[f64],
        group: &[usize],
        force: f64,
    ) -> Result<f64, DynamicsError> {
        let drift = -self.group_potential(rate, group);
        if force == 0.0 {
            return Ok(drift);
        }
        Ok(drift + force * self.grip_compliance(strain[group[0]], group, force)?)
    }

    /// [`grip_potential`], or [`Body::grip_potential`](crate::Body::grip_potential) for a
    /// heterogeneous body.
    pub(crate) fn group_potential(&self, strain: &[f64], group: &[usize]) -> f64 {
        match self.general_body() {
            Some(b) => b.grip_potential(strain, group),
            None => grip_potential(self.length(), strain, group),
        }
    }

    /// `1/q` at `p = ∞` when the lowest strain is 0 on `group`: `μLk`, or `Σ_{n∈S} μ_n L_n`.
    fn grip_share(&self, group: &[usize]) -> f64 {
        match self.general_body() {
            Some(b) => b.grip_share(group),
            None => self.mu() * self.length() * group.len() as f64,
        }
    }

    /// `q` at `p = ∞` when the lowest strain is `lowest`, shared by the segments of `group`.
    pub(crate) fn grip_compliance(
        &self,
        lowest: f64,
        group: &[usize],
        force: f64,
    ) -> Result<f64, DynamicsError> {
        if lowest < 0.0 {
            Ok(0.0)
        } else if lowest == 0.0 {
            Ok(1.0 / self.grip_share(group))
        } else {
            Err(DynamicsError::FreeSlip { force })
        }
    }
}

/// Samples per piece at which the lowest strain is tested for being identically 0.
const SIGN_SAMPLES: usize = 64;

/// The compliance `∫ q dt` over `[a, b]` with the grip on `group`, piece by piece between the
/// history's breakpoints (a table's lowest strain can be 0 on some pieces and negative on
/// others): `(piece length)/(μLk)` on a piece where the lowest strain is 0 at its ends and 64
/// interior points (identically 0 for a linear or analytic piece), 0 where it is negative,
/// [`DynamicsError::FreeSlip`] where it is positive. "Negative" is certified with the rate
/// bound `R ≥ |ε̇|`: on `[u, v]` with end values `ε(u), ε(v) ≤ 0` the strain stays below
/// `(ε(u) + ε(v) + R (v − u))/2`, and pieces where that is not negative are halved down to
/// the envelope's time resolution, so a positive window longer than that is not missed.
fn interval_compliance(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    iv: &LowestInterval,
    force: f64,
    e: &mut [f64],
    r: &mut [f64],
) -> Result<f64, DynamicsError> {
    let g = iv.group[0];
    let mut cuts = vec![iv.start];
    cuts.extend(
        history
            .breakpoints()
            .into_iter()
            .filter(|&t| t > iv.start && t < iv.end),
    );
    cuts.push(iv.end);
    let rate = history.rate_bound();
    let resolution = time_resolution(history.period());
    let mut zero_time = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        // the lowest strain, and the rounding of the strains (a value within it of 0 counts
        // as 0, as in the envelope)
        let mut lowest = |t: f64| {
            history.eval(t, e, r);
            let noise = 8.0 * f64::EPSILON * e.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            (e[g], noise)
        };
        let mut all_zero = true;
        let mut values = Vec::with_capacity(SIGN_SAMPLES + 1);
        let mut tol: f64 = 0.0;
        for j in 0..=SIGN_SAMPLES {
            let t = a + (b - a) * j as f64 / SIGN_SAMPLES as f64;
            let (v, noise) = lowest(t);
            tol = tol.max(noise);
            if v > noise {
                return Err(DynamicsError::FreeSlip { force });
            }
            all_zero &= v == 0.0;
            values.push((t, v));
        }
        if all_zero {
            zero_time += b - a;
            continue;
        }
        if rate.is_finite() {
            let mut f = |t: f64| lowest(t).0;
            for s in values.windows(2) {
                if !never_positive(&mut f, s[0], s[1], (rate, tol), resolution, 0) {
                    return Err(DynamicsError::FreeSlip { force });
                }
            }
        }
    }
    Ok(zero_time / crawler.grip_share(&iv.group))
}

/// Whether `f ≤ tol` on `[u, v]` (`f(u), f(v) ≤ tol` given), `|f'| ≤ rate`, to the
/// resolution: the bound `(f(u) + f(v) + rate (v − u))/2` proves it, a value `> tol` refutes
/// it, otherwise the interval is halved.
fn never_positive(
    f: &mut dyn FnMut(f64) -> f64,
    (u, fu): (f64, f64),
    (v, fv): (f64, f64),
    (rate, tol): (f64, f64),
    resolution: f64,
    depth: usize,
) -> bool {
    if fu + fv + rate * (v - u) <= 2.0 * tol || v - u <= resolution || depth >= 64 {
        return true;
    }
    let m = 0.5 * (u + v);
    if !(m > u && m < v) {
        return true;
    }
    let fm = f(m);
    fm <= tol
        && never_positive(f, (u, fu), (m, fm), (rate, tol), resolution, depth + 1)
        && never_positive(f, (m, fm), (v, fv), (rate, tol), resolution, depth + 1)
}

/// `x0(t) − x0(0)` at the sorted times `samples ⊂ [0, T]` and the displacement per period
/// `x0(T) − x0(0)`, exactly (the interval sums of the module docs), under a constant force.
pub fn exact_samples(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    schedule: &GripSchedule,
    force: f64,
    samples: &[f64],
) -> Result<(Vec<f64>, f64), DynamicsError> {
    let n = history.segments();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut out = Vec::with_capacity(samples.len());
    let mut col = 0;
    let mut x_start = 0.0; // x0 at the start of the current interval
    for iv in schedule.intervals() {
        let compliance = if force != 0.0 {
            interval_compliance(crawler, history, iv, force, &mut e, &mut r)? / (iv.end - iv.start)
        } else {
            0.0
        };
        history.eval(iv.start, &mut e, &mut r);
        let phi_start = crawler.group_potential(&e, &iv.group);
        let at = |t: f64, e: &mut [f64], r: &mut [f64]| {
            history.eval(t, e, r);
            x_start - (crawler.group_potential(e, &iv.group) - phi_start)
                + force * compliance * (t - iv.start)
        };
        while col < samples.len() && samples[col] < iv.end {
            out.push(at(samples[col], &mut e, &mut r));
            col += 1;
        }
        // the end of the interval, evaluated with this interval's group (at t = T the
        // history wraps to t = 0, the same strains)
        x_start = at(iv.end, &mut e, &mut r);
    }
    while col < samples.len() {
        out.push(x_start);
        col += 1;
    }
    Ok((out, x_start))
}

/// The displacement per period at `p = ∞`, exactly: `Σ_intervals −(1/k) ΔΣ_{n∈S} Φ_n`
/// (plus `F ∫ q dt` where the lowest strain is identically 0).
pub fn exact_period_displacement(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: f64,
) -> Result<f64, DynamicsError> {
    crate::discrete::checked(crawler, history, |h| {
        let schedule = GripSchedule::new(h)?;
        Ok(exact_samples(crawler, h, &schedule, force, &[])?.1)
    })
}

/// The compliance `∫_0^T q dt` at `p = ∞` (see [`interval_compliance`]).
pub fn exact_compliance(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    schedule: &GripSchedule,
) -> Result<f64, DynamicsError> {
    let n = history.segments();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    schedule.intervals().iter().try_fold(0.0, |acc, iv| {
        Ok(acc + interval_compliance(crawler, history, iv, 1.0, &mut e, &mut r)?)
    })
}
