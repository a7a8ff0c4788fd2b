//! The discrete N-segment crawler (section 2.2, eqs. 8–12).
//!
//! With piecewise-constant strains the force balance gives (eq. 11)
//!
//! `ẋ0 = v(ε)·ε̇ + q(ε) F_e`, with
//! `v_n(ε) = −(L/2) [w_n + 2 Σ_{m>n} w_m] / Σ_j w_j`,  `q(ε) = [μ L Σ_j w_j]^{−1}`,
//! `w_n = (1+ε_n)^{1−p}`.
//!
//! Both are evaluated with the normalised weights of [`PModel::normalised_weights`], so they are
//! finite for every `p ∈ [0, ∞]`. Because `ẋ0` does not depend on `x0`, the displacement over a
//! period (eq. 12) is a pure time integral; [`simulate`] integrates it with diffsol's
//! error-controlled Tsitouras 5(4) pair (dense output), and [`period_displacement`] computes it
//! independently by adaptive Gauss–Legendre quadrature, which the tests compare.
//!
//! A heterogeneous body ([`Body`], eq. 11 re-derived in [`crate::body`]) enters through
//! [`Crawler::with_body`]; every function here takes either kind of crawler. A body whose
//! lengths, coefficients and actuated exponents are all equal runs the homogeneous arithmetic
//! below (the same bits as [`Crawler::new`]); otherwise the body's weights
//! `c_n = μ_n L_n (1+ε_n)^{1−p_n}`. Passive segments are checked on every evaluation of the
//! history ([`DynamicsError::PassiveStrain`]).

use crate::DynamicsError;
use crate::body::{Body, PassiveChecked, check_passive_history};
use crate::grip::{GripSchedule, exact_compliance, exact_samples};
use crate::quadrature::Adaptive;
use diffsol::error::{DiffsolError, OdeSolverError};
use diffsol::{NalgebraMat, OdeBuilder, OdeSolverMethod, OdeSolverStopReason};
use peristalsis_friction::PModel;
use peristalsis_kinematics::{StrainHistory, check_admissible};
use std::borrow::Cow;
use std::cell::RefCell;
use std::sync::Arc;

/// An N-segment crawler: `N` segments of reference length `L`, friction law and coefficient μ
/// ([`Crawler::new`]), or any [`Body`] ([`Crawler::with_body`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Crawler {
    segments: usize,
    length: f64,
    friction: PModel,
    mu: f64,
    /// The body of [`Crawler::with_body`] (`None` for [`Crawler::new`]).
    body: Option<Arc<Body>>,
    /// The body's own weights are needed (it is not homogeneous): eq. (11) of [`crate::body`].
    general: bool,
}

/// Per-call scratch space for [`Crawler::body_velocity`].
#[derive(Debug, Clone)]
pub struct Workspace {
    w: Vec<f64>,
}

impl Workspace {
    pub fn new(segments: usize) -> Self {
        Self {
            w: vec![0.0; segments],
        }
    }
}

impl Crawler {
    /// Fails for `N = 0`, `L ≤ 0` or `μ ≤ 0` (non-finite values included).
    pub fn new(
        segments: usize,
        length: f64,
        friction: PModel,
        mu: f64,
    ) -> Result<Self, DynamicsError> {
        if segments == 0 {
            return Err(DynamicsError::InvalidParameter {
                name: "segments",
                value: 0.0,
                allowed: "an integer N ≥ 1",
            });
        }
        crate::check_positive("length", length)?;
        crate::check_positive("mu", mu)?;
        Ok(Self {
            segments,
            length,
            friction,
            mu,
            body: None,
            general: false,
        })
    }

    /// The crawler of a heterogeneous body ([`crate::body`]). When [`Body::homogeneous`] holds
    /// (equal lengths, coefficients and actuated exponents, passive segments or not) it runs the
    /// arithmetic of [`Crawler::new`] with those values, so the results are the same bits;
    /// passive segments are checked either way.
    pub fn with_body(body: Body) -> Crawler {
        let segments = body.segments();
        let (length, friction, mu, general) = match body.homogeneous() {
            Some((l, f, m)) => (l, f, m, false),
            None => (
                body.total_length() / segments as f64,
                body.representative_law(),
                body.lengths()
                    .iter()
                    .zip(body.mus())
                    .map(|(l, m)| l * m)
                    .sum::<f64>()
                    / body.total_length(),
                true,
            ),
        };
        Crawler {
            segments,
            length,
            friction,
            mu,
            body: Some(Arc::new(body)),
            general,
        }
    }

    pub fn segments(&self) -> usize {
        self.segments
    }
    /// `L`; for a body with unequal lengths the mean `Σ L_n / N` (a scale only: the dynamics
    /// uses the body's lengths).
    pub fn length(&self) -> f64 {
        self.length
    }
    /// The friction law; for a body whose actuated exponents differ the one with the largest
    /// `p` (a scale only: the dynamics uses the body's exponents).
    pub fn friction(&self) -> PModel {
        self.friction
    }
    /// `μ`; for a heterogeneous body the length-weighted mean `Σ μ_n L_n / Σ L_n` (a scale only:
    /// the dynamics uses the body's coefficients).
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The body: the one given to [`Crawler::with_body`], or the uniform body of
    /// [`Crawler::new`].
    pub fn body(&self) -> Cow<'_, Body> {
        match &self.body {
            Some(b) => Cow::Borrowed(b),
            None => Cow::Owned(
                Body::uniform(self.segments, self.length, self.friction, self.mu)
                    .expect("a valid crawler is a valid body"),
            ),
        }
    }

    /// Whether the crawler runs the body's own weights (a heterogeneous body).
    pub fn is_heterogeneous(&self) -> bool {
        self.general
    }

    /// The body when it is heterogeneous.
    pub(crate) fn general_body(&self) -> Option<&Body> {
        if self.general {
            self.body.as_deref()
        } else {
            None
        }
    }

    /// The body when it has passive segments.
    fn passive_body(&self) -> Option<&Body> {
        self.body.as_deref().filter(|b| b.has_passive())
    }

    /// `Σ_n L_n (1 + ε_n)`.
    pub fn current_length(&self, strain: &[f64]) -> f64 {
        match self.general_body() {
            Some(b) => b.current_length(strain),
            None => self.length * strain.iter().map(|x| 1.0 + x).sum::<f64>(),
        }
    }

    /// `q(ε)` of eq. (11) straight from the weights (no cancellation), with the scratch.
    fn compliance_at(&self, strain: &[f64], ws: &mut Workspace) -> Result<f64, DynamicsError> {
        if let Some(b) = self.general_body() {
            return b.compliance(strain, &mut ws.w);
        }
        let scale = self.friction.normalised_weights(strain, &mut ws.w)?;
        let sum: f64 = ws.w.iter().sum();
        Ok((-scale.0).exp() / (self.mu * self.length * sum))
    }

    /// The coefficients `v(ε)` of eq. (11) written into `v`, and `q(ε)` returned.
    pub fn velocity_coefficients(
        &self,
        strain: &[f64],
        v: &mut [f64],
    ) -> Result<f64, DynamicsError> {
        let n = self.segments;
        self.check_len(strain.len())?;
        self.check_len(v.len())?;
        if let Some(b) = self.general_body() {
            return b.velocity_coefficients(strain, v);
        }
        if let Some(b) = self.passive_body() {
            b.check_passive(strain, None)?;
        }
        let mut w = vec![0.0; n];
        let scale = self.friction.normalised_weights(strain, &mut w)?;
        let sum: f64 = w.iter().sum();
        let mut suffix = 0.0;
        for i in (0..n).rev() {
            v[i] = -0.5 * self.length * (w[i] + 2.0 * suffix) / sum;
            suffix += w[i];
        }
        Ok((-scale.0).exp() / (self.mu * self.length * sum))
    }

    fn check_len(&self, got: usize) -> Result<(), DynamicsError> {
        if got != self.segments {
            Err(DynamicsError::LengthMismatch {
                got,
                expected: self.segments,
            })
        } else {
            Ok(())
        }
    }

    /// `ẋ0 = v(ε)·ε̇ + q(ε) F` (eq. 11), allocation-free with a [`Workspace`].
    ///
    /// Evaluated in one pass as `−(L/2) Σ_n w̃_n (ε̇_n + 2 Σ_{k<n} ε̇_k) / Σ_n w̃_n`.
    pub fn body_velocity(
        &self,
        strain: &[f64],
        rate: &[f64],
        force: f64,
        ws: &mut Workspace,
    ) -> Result<f64, DynamicsError> {
        if let Some(b) = self.general_body() {
            return b.velocity(strain, rate, force, &mut ws.w);
        }
        if let Some(b) = self.passive_body() {
            b.check_passive(strain, Some(rate))?;
        }
        let scale = self.friction.normalised_weights(strain, &mut ws.w)?;
        let (mut num, mut den, mut prefix) = (0.0, 0.0, 0.0);
        for (w, r) in ws.w.iter().zip(rate) {
            num += w * (r + 2.0 * prefix);
            den += w;
            prefix += r;
        }
        let mut v = -0.5 * self.length * num / den;
        if force != 0.0 {
            let q = (-scale.0).exp() / (self.mu * self.length * den);
            if !q.is_finite() {
                return Err(DynamicsError::FreeSlip { force });
            }
            v += q * force;
        }
        Ok(v)
    }
}

/// Options of the time integration.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationOptions {
    /// Relative tolerance of the integrator (default 1e-10).
    pub rtol: f64,
    /// Absolute tolerance; default `rtol · L · N · max_{n,t} |ε_n(t)|`, the natural scale of x0.
    pub atol: Option<f64>,
    /// Output samples per period (default 200).
    pub samples_per_period: usize,
    /// Step limit of the integrator (default 10⁷).
    pub max_steps: usize,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: None,
            samples_per_period: 200,
            max_steps: 10_000_000,
        }
    }
}

/// A simulated trajectory of the left end `x0(t)`, `x0(0) = 0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    pub times: Vec<f64>,
    pub x0: Vec<f64>,
    /// `ẋ0(t)` at the sample times.
    pub velocity: Vec<f64>,
    /// Current body length `Σ_n L(1+ε_n(t))` at the sample times (so `x_N = x0 + length`).
    pub body_length: Vec<f64>,
    /// `x0(K·T) − x0(0)`.
    pub displacement: f64,
    /// `displacement / K` (eq. 12).
    pub displacement_per_period: f64,
    pub periods: usize,
    pub period: f64,
    /// Accepted integrator steps.
    pub steps: usize,
}

fn default_atol(crawler: &Crawler, history: &dyn StrainHistory, rtol: f64) -> f64 {
    let n = history.segments();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut amp: f64 = 0.0;
    for j in 0..64 {
        history.eval(j as f64 * history.period() / 64.0, &mut e, &mut r);
        amp = e.iter().fold(amp, |a, x| a.max(x.abs()));
    }
    match crawler.general_body() {
        Some(b) => rtol * b.total_length() * amp.max(1e-6),
        None => rtol * crawler.length * n as f64 * amp.max(1e-6),
    }
}

/// Runs `f` on the history, checked on every evaluation when the crawler has passive segments
/// (their strains and rates must be exactly 0; first at sample times, [`check_passive_history`],
/// then at every evaluation, [`PassiveChecked`]); a violation is the error, whatever `f` gave.
pub(crate) fn checked<R>(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    f: impl FnOnce(&dyn StrainHistory) -> Result<R, DynamicsError>,
) -> Result<R, DynamicsError> {
    let Some(body) = crawler.passive_body() else {
        return f(history);
    };
    if history.segments() != crawler.segments {
        return Err(DynamicsError::LengthMismatch {
            got: history.segments(),
            expected: crawler.segments,
        });
    }
    check_passive_history(body, history)?;
    let watched = PassiveChecked::new(history, body);
    let out = f(&watched);
    match watched.violation() {
        Some(e) => Err(e),
        None => out,
    }
}

fn validate(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    opts: &SimulationOptions,
) -> Result<(), DynamicsError> {
    if history.segments() != crawler.segments {
        return Err(DynamicsError::LengthMismatch {
            got: history.segments(),
            expected: crawler.segments,
        });
    }
    if !(opts.rtol > 0.0 && opts.rtol < 1.0) {
        return Err(DynamicsError::InvalidParameter {
            name: "rtol",
            value: opts.rtol,
            allowed: "0 < rtol < 1",
        });
    }
    check_admissible(history)?;
    Ok(())
}

/// Times in `[0, T)` where `ẋ0(t)` is not smooth: the breakpoints of the history and, for
/// `p = ∞`, the times at which the lowest (gripping) group changes, from the history's own
/// form ([`GripSchedule`]).
pub fn kinks(crawler: &Crawler, history: &dyn StrainHistory) -> Result<Vec<f64>, DynamicsError> {
    let mut out = history.breakpoints();
    if is_grip_limit(crawler) {
        out.extend(GripSchedule::new(history)?.switches());
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    Ok(out)
}

fn is_grip_limit(crawler: &Crawler) -> bool {
    crawler.friction().exponent() == peristalsis_friction::Exponent::Infinite
}

/// Integrates `ẋ0(t)` of eq. (11) with diffsol's Tsitouras 5(4) method (error control on
/// `x0`, dense output) from `0` to the last sample time, stopping exactly at every `stops`
/// time (the kinks of a piecewise-linear history). `force(t)` is the external force.
/// Returns `x0` at `samples` (sorted, ≥ 0) and the number of steps.
pub fn integrate(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: &dyn Fn(f64) -> f64,
    samples: &[f64],
    opts: &SimulationOptions,
) -> Result<(Vec<f64>, usize), DynamicsError> {
    checked(crawler, history, |h| {
        integrate_unchecked(crawler, h, force, samples, opts)
    })
}

fn integrate_unchecked(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: &dyn Fn(f64) -> f64,
    samples: &[f64],
    opts: &SimulationOptions,
) -> Result<(Vec<f64>, usize), DynamicsError> {
    validate(crawler, history, opts)?;
    let n = crawler.segments;
    let t_end = *samples.last().unwrap_or(&0.0);
    let mut out = vec![0.0; samples.len()];
    if t_end <= 0.0 {
        return Ok((out, 0));
    }
    if is_grip_limit(crawler) {
        return integrate_grip(crawler, history, force, samples, opts);
    }
    // The force-balance error (free slip) cannot be returned from inside the solver's
    // callback: it is recorded and reported after the solve.
    let failure: RefCell<Option<DynamicsError>> = RefCell::new(None);
    let scratch = RefCell::new((vec![0.0; n], vec![0.0; n], Workspace::new(n)));
    let rhs = |_x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
        let mut s = scratch.borrow_mut();
        let (e, r, ws) = &mut *s;
        history.eval(t, e, r);
        y[0] = match crawler.body_velocity(e, r, force(t), ws) {
            Ok(v) => v,
            Err(err) => {
                failure.borrow_mut().get_or_insert(err);
                0.0
            }
        };
    };
    let atol = opts
        .atol
        .unwrap_or_else(|| default_atol(crawler, history, opts.rtol));
    let problem = OdeBuilder::<NalgebraMat<f64>>::new()
        .rtol(opts.rtol)
        .atol([atol])
        .rhs(rhs)
        .init(|_p, _t, y| y[0] = 0.0, 1)
        .build()
        .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
    let mut solver = problem
        .tsit45()
        .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
    solver.config_mut().maximum_number_timesteps = opts.max_steps;
    let period = history.period();
    let mut stops: Vec<f64> = Vec::new();
    let bps = kinks(crawler, history)?;
    if !bps.is_empty() {
        let mut k = 0.0;
        while k * period < t_end {
            for b in &bps {
                let t = k * period + b;
                if t > 0.0 && t < t_end {
                    stops.push(t);
                }
            }
            k += 1.0;
        }
        stops.sort_by(f64::total_cmp);
    }
    stops.push(t_end);
    let mut col = 0;
    while col < samples.len() && samples[col] <= 0.0 {
        col += 1;
    }
    let mut steps = 0usize;
    for stop in stops {
        solver
            .set_stop_time(stop)
            .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
        loop {
            let reason = solver
                .step()
                .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
            steps += 1;
            if steps > opts.max_steps {
                return Err(DynamicsError::Integrator(format!(
                    "more than {} steps before t = {stop}",
                    opts.max_steps
                )));
            }
            let t_now = solver.state().t;
            while col < samples.len() && samples[col] <= t_now {
                let y = solver
                    .interpolate(samples[col])
                    .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
                out[col] = y[0];
                col += 1;
            }
            if let Some(err) = failure.borrow_mut().take() {
                return Err(err);
            }
            if matches!(reason, OdeSolverStopReason::TstopReached) {
                break;
            }
        }
    }
    if let Some(i) = out.iter().position(|x| !x.is_finite()) {
        return Err(DynamicsError::NonFinite {
            what: "x0",
            at: samples[i],
        });
    }
    Ok((out, steps))
}

/// [`integrate`] at `p = ∞`: one integration per interval of constant grip (a fresh solver
/// at every switch, so no step and no first-same-as-last stage spans the jump of `ẋ0`), the
/// right-hand side [`Crawler::grip_velocity`] with that interval's group.
fn integrate_grip(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: &dyn Fn(f64) -> f64,
    samples: &[f64],
    opts: &SimulationOptions,
) -> Result<(Vec<f64>, usize), DynamicsError> {
    let n = crawler.segments;
    let schedule = GripSchedule::new(history)?;
    let period = history.period();
    let t_end = *samples.last().unwrap_or(&0.0);
    let mut stops = Vec::new();
    let mut k = 0.0;
    while k * period < t_end {
        for iv in schedule.intervals() {
            let t = k * period + iv.end;
            if t > 0.0 && t < t_end {
                stops.push(t);
            }
        }
        k += 1.0;
    }
    stops.push(t_end);
    stops.dedup();
    let atol = opts
        .atol
        .unwrap_or_else(|| default_atol(crawler, history, opts.rtol));
    let mut out = vec![0.0; samples.len()];
    let mut col = 0;
    while col < samples.len() && samples[col] <= 0.0 {
        col += 1;
    }
    let (mut t_a, mut x_a, mut steps) = (0.0, 0.0, 0usize);
    for t_b in stops {
        if !(t_b > t_a) {
            continue;
        }
        let group = schedule.group_at(0.5 * (t_a + t_b));
        let failure: RefCell<Option<DynamicsError>> = RefCell::new(None);
        let scratch = RefCell::new((vec![0.0; n], vec![0.0; n]));
        let rhs = |_x: &[f64], _p: &[f64], t: f64, y: &mut [f64]| {
            let mut s = scratch.borrow_mut();
            let (e, r) = &mut *s;
            history.eval(t, e, r);
            y[0] = match crawler.grip_velocity(e, r, group, force(t)) {
                Ok(v) => v,
                Err(err) => {
                    failure.borrow_mut().get_or_insert(err);
                    0.0
                }
            };
        };
        let start = x_a;
        let problem = OdeBuilder::<NalgebraMat<f64>>::new()
            .rtol(opts.rtol)
            .atol([atol])
            .t0(t_a)
            .rhs(rhs)
            .init(move |_p, _t, y| y[0] = start, 1)
            .build()
            .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
        let mut solver = problem
            .tsit45()
            .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
        solver.config_mut().maximum_number_timesteps = opts.max_steps;
        match solver.set_stop_time(t_b) {
            Ok(()) => {}
            // a sliver of grip (two switches within the solver's time round-off
            // `100 ε (|t| + |h|)`, e.g. switches of identical segments whose phases `nΔφ`
            // are rounded differently): too short to step, so it gets the exact interval sum
            Err(DiffsolError::OdeSolverError(OdeSolverError::StopTimeAtCurrentTime)) => {
                let (e, r) = &mut *scratch.borrow_mut();
                history.eval(t_a, e, r);
                let phi_a = crawler.group_potential(e, group);
                let mut x_at = |t: f64| -> Result<f64, DynamicsError> {
                    history.eval(t, e, r);
                    let phi = crawler.group_potential(e, group);
                    let f = force(t);
                    let q = if f == 0.0 {
                        0.0
                    } else {
                        crawler.grip_compliance(e[group[0]], group, f)?
                    };
                    Ok(start - (phi - phi_a) + f * q * (t - t_a))
                };
                while col < samples.len() && samples[col] <= t_b {
                    out[col] = x_at(samples[col])?;
                    col += 1;
                }
                x_a = x_at(t_b)?;
                t_a = t_b;
                continue;
            }
            Err(e) => return Err(DynamicsError::Integrator(e.to_string())),
        }
        loop {
            let reason = solver
                .step()
                .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
            steps += 1;
            if steps > opts.max_steps {
                return Err(DynamicsError::Integrator(format!(
                    "more than {} steps before t = {t_b}",
                    opts.max_steps
                )));
            }
            let t_now = solver.state().t;
            while col < samples.len() && samples[col] <= t_now {
                let y = solver
                    .interpolate(samples[col])
                    .map_err(|e| DynamicsError::Integrator(e.to_string()))?;
                out[col] = y[0];
                col += 1;
            }
            if let Some(err) = failure.borrow_mut().take() {
                return Err(err);
            }
            if matches!(reason, OdeSolverStopReason::TstopReached) {
                break;
            }
        }
        x_a = solver.state().y[0];
        t_a = t_b;
    }
    if let Some(i) = out.iter().position(|x| !x.is_finite()) {
        return Err(DynamicsError::NonFinite {
            what: "x0",
            at: samples[i],
        });
    }
    Ok((out, steps))
}

/// Simulates `K` periods under a constant external force `F`.
///
/// The right-hand side of eq. (11) is `T`-periodic in `t` and independent of `x0`, so
/// `x0(t + kT) = x0(t) + k Δx0`: one period is integrated (dense output at the samples) and
/// continued exactly, without the error growth of integrating `K` periods.
pub fn simulate(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: f64,
    periods: usize,
    opts: &SimulationOptions,
) -> Result<Trajectory, DynamicsError> {
    checked(crawler, history, |h| {
        simulate_unchecked(crawler, h, force, periods, opts)
    })
}

fn simulate_unchecked(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: f64,
    periods: usize,
    opts: &SimulationOptions,
) -> Result<Trajectory, DynamicsError> {
    if periods == 0 {
        return Err(DynamicsError::InvalidParameter {
            name: "periods",
            value: 0.0,
            allowed: "an integer K ≥ 1",
        });
    }
    if !force.is_finite() {
        return Err(DynamicsError::InvalidParameter {
            name: "force",
            value: force,
            allowed: "a finite number",
        });
    }
    if opts.samples_per_period == 0 {
        return Err(DynamicsError::InvalidParameter {
            name: "samples-per-period",
            value: 0.0,
            allowed: "an integer ≥ 1",
        });
    }
    let period = history.period();
    let m = opts.samples_per_period;
    let one: Vec<f64> = (0..=m).map(|j| j as f64 * period / m as f64).collect();
    validate(crawler, history, opts)?;
    let schedule = grip_schedule(crawler, history)?;
    let (x_one, steps) = match &schedule {
        // exact: the interval sums of the grip module (the ODE path is `integrate`)
        Some(s) => (exact_samples(crawler, history, s, force, &one)?.0, 0),
        None => integrate_unchecked(crawler, history, &|_| force, &one, opts)?,
    };
    let delta = x_one[m];
    let n = crawler.segments;
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut ws = Workspace::new(n);
    let mut vel_one = Vec::with_capacity(m);
    let mut len_one = Vec::with_capacity(m);
    for &t in &one[..m] {
        let scratch = (&mut e[..], &mut r[..], &mut ws);
        vel_one.push(velocity_at(
            crawler,
            history,
            schedule.as_ref(),
            t,
            force,
            scratch,
        )?);
        len_one.push(crawler.current_length(&e));
    }
    let total = periods * m + 1;
    let mut times = Vec::with_capacity(total);
    let mut x0 = Vec::with_capacity(total);
    let mut velocity = Vec::with_capacity(total);
    let mut body_length = Vec::with_capacity(total);
    for k in 0..periods {
        for j in 0..m {
            times.push((k * m + j) as f64 * period / m as f64);
            x0.push(k as f64 * delta + x_one[j]);
            velocity.push(vel_one[j]);
            body_length.push(len_one[j]);
        }
    }
    times.push(periods as f64 * period);
    x0.push(periods as f64 * delta);
    velocity.push(vel_one[0]);
    body_length.push(len_one[0]);
    Ok(Trajectory {
        times,
        x0,
        velocity,
        body_length,
        displacement: periods as f64 * delta,
        displacement_per_period: delta,
        periods,
        period,
        steps,
    })
}

/// The quadrature partition of one period: 16 equal pieces, the breakpoints of the history
/// and the times at which the lowest segment changes ([`switch_points`]).
fn partition(history: &dyn StrainHistory, switches: Vec<f64>) -> Vec<f64> {
    let period = history.period();
    let mut pts: Vec<f64> = (0..=16).map(|j| j as f64 * period / 16.0).collect();
    pts.extend(history.breakpoints());
    pts.extend(switches);
    pts.sort_by(f64::total_cmp);
    pts.dedup();
    pts
}

/// From this `p` on, the weights of eq. (11) switch between segments within a time of order
/// `1/p` around each change of the lowest segment; the quadrature partition then contains
/// those changes, or Gauss–Legendre on a piece that straddles one misses it (a 9-segment gait
/// at p = 10⁵ was 9.5e-5 off its p = ∞ limit, at p = 10⁴ 2.8e-9).
const SHARP_P: f64 = 1e3;

/// Up to this many segments the switches are added at `p ≥ SHARP_P` (the envelope costs
/// `O(N)` per switch; beyond, the adaptive rule alone resolves the layers it sees).
const SHARP_MAX_SEGMENTS: usize = 2000;

/// Graded panels toward every partition point for `p ≥ SHARP_P` (`log₂ p + 6` levels: the
/// switch layers are `O(1/p)` wide, as in the continuous crawler).
fn grading(crawler: &Crawler) -> Option<usize> {
    match crawler.friction().exponent() {
        peristalsis_friction::Exponent::Finite(p) if p >= SHARP_P => {
            Some(((p.log2()).ceil() as usize + 6).min(40))
        }
        _ => None,
    }
}

/// The changes of the lowest group: the grip schedule's at `p = ∞`, the lower envelope's for
/// `p ≥ SHARP_P`, none below.
fn switch_points(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    schedule: Option<&GripSchedule>,
) -> Result<Vec<f64>, DynamicsError> {
    Ok(match (schedule, crawler.friction().exponent()) {
        (Some(s), _) => s.switches(),
        (None, peristalsis_friction::Exponent::Finite(p))
            if p >= SHARP_P && history.segments() <= SHARP_MAX_SEGMENTS =>
        {
            GripSchedule::new(history)?.switches()
        }
        _ => Vec::new(),
    })
}

/// The grip schedule when the crawler is at `p = ∞`.
fn grip_schedule(
    crawler: &Crawler,
    history: &dyn StrainHistory,
) -> Result<Option<GripSchedule>, DynamicsError> {
    Ok(if is_grip_limit(crawler) {
        Some(GripSchedule::new(history)?)
    } else {
        None
    })
}

/// `ẋ0` at `t` (eq. 11): the p-model's weights, or at `p = ∞` the grip of the schedule.
fn velocity_at(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    schedule: Option<&GripSchedule>,
    t: f64,
    force: f64,
    (e, r, ws): (&mut [f64], &mut [f64], &mut Workspace),
) -> Result<f64, DynamicsError> {
    history.eval(t, e, r);
    match schedule {
        Some(s) => crawler.grip_velocity(e, r, s.group_at(t), force),
        None => crawler.body_velocity(e, r, force, ws),
    }
}

/// `Δx0 = ∫_0^T v(ε)·ε̇ dt + ∫_0^T q(ε) F dt` (eq. 12) by adaptive Gauss–Legendre quadrature,
/// independent of the ODE integrator.
pub fn period_displacement(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: f64,
    rel_tol: f64,
) -> Result<f64, DynamicsError> {
    checked(crawler, history, |h| {
        period_displacement_unchecked(crawler, h, force, rel_tol)
    })
}

fn period_displacement_unchecked(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    force: f64,
    rel_tol: f64,
) -> Result<f64, DynamicsError> {
    validate(crawler, history, &SimulationOptions::default())?;
    let n = crawler.segments;
    let schedule = grip_schedule(crawler, history)?;
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut ws = Workspace::new(n);
    let mut failure = None;
    let mut f = |t: f64| {
        let scratch = (&mut e[..], &mut r[..], &mut ws);
        match velocity_at(crawler, history, schedule.as_ref(), t, force, scratch) {
            Ok(v) => [v],
            Err(err) => {
                failure.get_or_insert(err);
                [0.0]
            }
        }
    };
    let pts = partition(history, switch_points(crawler, history, schedule.as_ref())?);
    let v = Adaptive::new(rel_tol).integrate(&mut f, &pts, grading(crawler))?;
    if let Some(err) = failure {
        return Err(err);
    }
    Ok(v[0])
}

/// The load line of a gait: under a constant external force `F` the displacement per period
/// of eq. (12) is `Δx0(F) = ∫_0^T v(ε)·ε̇ dt + F ∫_0^T q(ε) dt`, exactly affine in `F`
/// (for a prescribed strain history the force enters eq. 11 only through the term `q F`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoadLine {
    /// `∫_0^T v(ε)·ε̇ dt`, the displacement per period without load.
    pub free_displacement: f64,
    /// `∫_0^T q(ε) dt > 0`, the displacement per period per unit force.
    pub compliance: f64,
}

impl LoadLine {
    /// `Δx0(F)` per period.
    pub fn displacement(&self, force: f64) -> f64 {
        self.free_displacement + self.compliance * force
    }

    /// The force at which the gait stops making progress, `Δx0(F_s) = 0`:
    /// `F_s = −∫ v·ε̇ dt / ∫ q dt` (a push against the direction of motion, so it has the
    /// opposite sign of the free displacement). `None` when `∫ q dt = 0` (`p = ∞` with a
    /// contracted, perfectly gripping segment at all times: no finite force stops the body).
    pub fn stall_force(&self) -> Option<f64> {
        (self.compliance > 0.0).then(|| -self.free_displacement / self.compliance)
    }
}

/// The two integrals of the [`LoadLine`] by adaptive Gauss–Legendre quadrature (the same rule
/// and partition as [`period_displacement`]). Fails with [`DynamicsError::FreeSlip`] at
/// `p = ∞` when at some time no segment is contracted (then `∫ q dt = ∞`).
pub fn load_line(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    rel_tol: f64,
) -> Result<LoadLine, DynamicsError> {
    checked(crawler, history, |h| {
        load_line_unchecked(crawler, h, rel_tol)
    })
}

fn load_line_unchecked(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    rel_tol: f64,
) -> Result<LoadLine, DynamicsError> {
    validate(crawler, history, &SimulationOptions::default())?;
    let n = crawler.segments;
    if let Some(schedule) = grip_schedule(crawler, history)? {
        // p = ∞: the drift by quadrature over the grip intervals, the compliance exactly
        let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
        let mut ws = Workspace::new(n);
        let mut failure = None;
        let mut f = |t: f64| {
            let scratch = (&mut e[..], &mut r[..], &mut ws);
            match velocity_at(crawler, history, Some(&schedule), t, 0.0, scratch) {
                Ok(v) => [v],
                Err(err) => {
                    failure.get_or_insert(err);
                    [0.0]
                }
            }
        };
        let pts = partition(history, schedule.switches());
        let v = Adaptive::new(rel_tol).integrate(&mut f, &pts, None)?;
        if let Some(err) = failure {
            return Err(err);
        }
        return Ok(LoadLine {
            free_displacement: v[0],
            compliance: exact_compliance(crawler, history, &schedule)?,
        });
    }
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut ws = Workspace::new(n);
    let mut failure = None;
    let mut f = |t: f64| {
        history.eval(t, &mut e, &mut r);
        let drift = crawler.body_velocity(&e, &r, 0.0, &mut ws);
        // q(ε) = (v(ε; F = 1) − v(ε; F = 0)) would cancel digits: from the weights directly
        let q = crawler.compliance_at(&e, &mut ws);
        match (drift, q) {
            (Ok(v), Ok(q)) if q.is_finite() => [v, q],
            (Ok(_), Ok(_)) => {
                failure.get_or_insert(DynamicsError::FreeSlip { force: 1.0 });
                [0.0, 0.0]
            }
            (Err(err), _) | (_, Err(err)) => {
                failure.get_or_insert(err);
                [0.0, 0.0]
            }
        }
    };
    let v = Adaptive::new(rel_tol).integrate(
        &mut f,
        &partition(history, switch_points(crawler, history, None)?),
        grading(crawler),
    )?;
    if let Some(err) = failure {
        return Err(err);
    }
    Ok(LoadLine {
        free_displacement: v[0],
        compliance: v[1],
    })
}
