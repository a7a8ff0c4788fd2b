//! Heterogeneous N-segment bodies (issue 20): per-segment reference lengths `L_n`, friction
//! coefficients `μ_n` and exponents `p_n`, and passive segments whose strain is identically
//! zero.
//!
//! Segments are numbered `n = 1..N` as in the paper (and in every error message and in the
//! `passive_segments` argument); they are stored at index `n − 1` of every slice.
//!
//! # Eq. (11)–(12) for a heterogeneous body
//!
//! Segment `n` occupies `[x_{n−1}, x_n]` with `x_n = x_0 + Σ_{m≤n} L_m (1+ε_m)` (piecewise-constant
//! strains, eq. 9). The material point at reference coordinate `ξ ∈ [0, L_n]` of segment `n` is at
//! `x_{n−1} + (1+ε_n) ξ`, so its velocity is `ẋ_{n−1} + ε̇_n ξ`, with (eq. 10 with per-segment
//! lengths)
//!
//! `ẋ_{n−1} = ẋ_0 + P_n`, `P_n = Σ_{m<n} L_m ε̇_m`.
//!
//! The p-model (eq. 4) exerts the force `−μ_n (1+ε_n)^{−p_n} v` per unit *current* length, i.e.
//! `−μ_n (1+ε_n)^{1−p_n} v` per unit *reference* length (`dx = (1+ε_n) dξ`). Integrated over the
//! segment, the force on segment `n` is
//!
//! `F_n = −μ_n (1+ε_n)^{1−p_n} ∫_0^{L_n} (ẋ_{n−1} + ε̇_n ξ) dξ = −c_n (ẋ_{n−1} + ε̇_n L_n/2)`,
//! `c_n = μ_n L_n (1+ε_n)^{1−p_n}`.
//!
//! Without inertia the friction balances the external force, `Σ_n F_n + F_e = 0`:
//! `ẋ_0 Σ_n c_n = F_e − Σ_n c_n (P_n + L_n ε̇_n/2)`. The rate `ε̇_k` appears in term `n = k`
//! with the factor `c_k L_k/2` and in `P_n` for every `n > k` with the factor `c_n L_k`, so
//! **eq. (11) for the body** reads
//!
//! `ẋ_0 = v(ε)·ε̇ + q(ε) F_e`,  `v_k(ε) = −L_k (c_k/2 + Σ_{n>k} c_n) / Σ_n c_n`,
//! `q(ε) = 1 / Σ_n c_n`,
//!
//! and eq. (12) is unchanged, `Δx_0 = ∫_0^T ẋ_0 dt`. With `L_n = L`, `μ_n = μ`, `p_n = p` the
//! weights are `c_n = μL (1+ε_n)^{1−p}` and this is the paper's eq. (11):
//! `v_k = −(L/2)(w_k + 2 Σ_{n>k} w_n)/Σ w`, `q = 1/(μL Σ w)` ([`crate::discrete`]).
//!
//! Numerics as in the homogeneous crawler: the weights are normalised in the log domain,
//! `c̃_n = exp(ℓ_n − max ℓ)` with `ℓ_n = ln(μ_n L_n) + (1−p_n) ln_1p(ε_n)`, so `v` (a ratio) is
//! finite for every `p_n` and `q = e^{−max ℓ} / Σ c̃`.
//!
//! # Passive segments
//!
//! A passive segment has `ε_n ≡ 0`, hence `c_n = μ_n L_n` for every `p_n`: its exponent never
//! enters (a declared `p = ∞` included) and is ignored. It still carries friction (it is dragged
//! along) and still counts in `P_n` (with `ε̇_n = 0` it contributes nothing). The dynamics
//! functions check every strain they evaluate and report [`DynamicsError::PassiveStrain`] if a
//! history gives a passive segment a strain or a rate other than 0.
//!
//! # p = ∞
//!
//! When every actuated segment has `p_n = ∞`, the limit is that of one common `p → ∞`: the
//! weights concentrate on the lowest group `S(t) = argmin_n ε_n(t)` (passive segments included,
//! at `ε = 0`), and segments tied in `S` (identical strains) keep the weight ratio
//! `μ_a L_a / μ_b L_b` they have at every finite `p`. So, with `a_n = μ_n L_n`,
//!
//! `ẋ_0 = −Σ_{n∈S} a_n (P_n + L_n ε̇_n/2) / Σ_{n∈S} a_n + q F_e = −dΦ_S/dt + q F_e`,
//! `Φ_S = Σ_{n∈S} a_n (Σ_{m<n} L_m ε_m + L_n ε_n/2) / Σ_{n∈S} a_n`,
//!
//! the weighted middle of the gripping segments stays put (the homogeneous grip of
//! [`crate::grip`] with weights), and `q = 0`, `1/Σ_S a_n` or `∞` (free slip) for a lowest strain
//! `< 0`, `= 0`, `> 0`.
//!
//! **Mixed exponents are refused.** If some actuated `p_n = ∞` and others are finite, the limit
//! `p_n → ∞` with the others fixed is a different one: the infinite-p segments with `ε < 0`
//! dominate every finite weight (grip on the most contracted of them), those with `ε > 0` drop
//! out, and the finite-p segments carry the velocity only while no infinite-p segment is
//! contracted — a regime that switches at the *zeros* of the infinite-p strains as well as at
//! their crossings. That needs its own schedule and has no closed-form check here, so
//! [`Body::new`] returns [`DynamicsError::MixedGripLimit`] (use a large finite `p` instead).
//!
//! # Symmetry
//!
//! Reflecting `x ↦ −x` reverses the segment order, so the mirrored body ([`Body::mirrored`])
//! driven by the mirrored gait moves by `−Δx_0` (the right end moves by `Δx_0` too, the strains
//! being periodic). A mirror-symmetric body ([`Body::is_mirror_symmetric`]: `L`, `μ`, `p` and the
//! passive set invariant under `n ↦ N + 1 − n`) is its own mirror image and inherits the
//! paper's reflection symmetry; time reversal `ε(−t)` flips `Δx_0` for every body (at `F_e = 0`
//! eq. 11 is odd in `ε̇`). The suite checks both and that the mirror fails for a heavy head.

use crate::DynamicsError;
use peristalsis_friction::{Exponent, FrictionError, PModel};
use peristalsis_kinematics::{Crossings, SegmentMinimum, StrainHistory};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};

/// One per-segment parameter: one value for every segment, or one value per segment.
#[derive(Debug, Clone, PartialEq)]
pub enum PerSegment {
    /// The same value for all `N` segments.
    Uniform(f64),
    /// One value per segment, segment `n` at index `n − 1`; must have `N` entries.
    Each(Vec<f64>),
}

impl PerSegment {
    /// A list as given on a command line: one value is [`PerSegment::Uniform`], more are
    /// [`PerSegment::Each`] (an empty list stays `Each` and is refused by [`Body::new`]).
    pub fn from_list(values: Vec<f64>) -> Self {
        if values.len() == 1 {
            PerSegment::Uniform(values[0])
        } else {
            PerSegment::Each(values)
        }
    }

    fn expand(&self, name: &'static str, n: usize) -> Result<Vec<f64>, DynamicsError> {
        match self {
            PerSegment::Uniform(x) => Ok(vec![*x; n]),
            PerSegment::Each(v) if v.len() == n => Ok(v.clone()),
            PerSegment::Each(v) => Err(DynamicsError::SegmentCount {
                name,
                got: v.len(),
                expected: n,
            }),
        }
    }
}

impl From<f64> for PerSegment {
    fn from(x: f64) -> Self {
        PerSegment::Uniform(x)
    }
}

impl From<Vec<f64>> for PerSegment {
    fn from(v: Vec<f64>) -> Self {
        PerSegment::Each(v)
    }
}

impl From<&[f64]> for PerSegment {
    fn from(v: &[f64]) -> Self {
        PerSegment::Each(v.to_vec())
    }
}

/// An N-segment body: per-segment reference lengths, friction coefficients and exponents, and
/// the passive segments (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    lengths: Vec<f64>,
    mus: Vec<f64>,
    exponents: Vec<PModel>,
    passive: Vec<bool>,
    /// `ln(μ_n L_n)`.
    log_a: Vec<f64>,
    /// `1 − p_n` for actuated finite `p_n`, `0` for passive segments (and unused at `p = ∞`).
    slope: Vec<f64>,
    /// Every actuated segment has `p = ∞` (and there is one).
    grip: bool,
}

impl Body {
    /// A body of `segments` segments. `lengths` (`L_n`) and `mus` (`μ_n`) must be finite and
    /// `> 0`, `ps` (`p_n`) in `[0, ∞]` (`f64::INFINITY` is the free-slip/perfect-grip limit);
    /// `passive_segments` are segment numbers `1..=N` (paper numbering, as `passive = [1]`),
    /// each at most once. Errors name the parameter and the segment (1-based), what was given
    /// and what is allowed. Fails with [`DynamicsError::MixedGripLimit`] if some actuated
    /// segments have `p = ∞` and others a finite `p` (module docs).
    pub fn new(
        segments: usize,
        lengths: impl Into<PerSegment>,
        mus: impl Into<PerSegment>,
        ps: impl Into<PerSegment>,
        passive_segments: &[usize],
    ) -> Result<Self, DynamicsError> {
        if segments == 0 {
            return Err(DynamicsError::InvalidParameter {
                name: "segments",
                value: 0.0,
                allowed: "an integer N ≥ 1",
            });
        }
        let lengths = lengths.into().expand("lengths", segments)?;
        let mus = mus.into().expand("mus", segments)?;
        let ps = ps.into().expand("ps", segments)?;
        for (name, values) in [("lengths", &lengths), ("mus", &mus)] {
            if let Some(i) = values.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(DynamicsError::InvalidSegmentParameter {
                    name,
                    segment: i + 1,
                    value: values[i],
                    allowed: "a finite number > 0",
                });
            }
        }
        let mut exponents = Vec::with_capacity(segments);
        for (i, &p) in ps.iter().enumerate() {
            exponents.push(
                PModel::new(p).map_err(|_| DynamicsError::InvalidSegmentParameter {
                    name: "ps",
                    segment: i + 1,
                    value: p,
                    allowed: "a number in [0, ∞] (inf for the free-slip/perfect-grip limit)",
                })?,
            );
        }
        let mut passive = vec![false; segments];
        for &s in passive_segments {
            if s == 0 || s > segments {
                return Err(DynamicsError::PassiveOutOfRange {
                    segment: s,
                    segments,
                });
            }
            if passive[s - 1] {
                return Err(DynamicsError::PassiveRepeated { segment: s });
            }
            passive[s - 1] = true;
        }
        let actuated = || (0..segments).filter(|&i| !passive[i]);
        let infinite = actuated().find(|&i| exponents[i].exponent() == Exponent::Infinite);
        let finite = actuated().find(|&i| exponents[i].exponent() != Exponent::Infinite);
        if let (Some(a), Some(b)) = (infinite, finite) {
            return Err(DynamicsError::MixedGripLimit {
                infinite: a + 1,
                finite: b + 1,
                p: exponents[b].p(),
            });
        }
        let grip = infinite.is_some();
        let log_a = lengths
            .iter()
            .zip(&mus)
            .map(|(l, m)| (m * l).ln())
            .collect();
        let slope = (0..segments)
            .map(|i| match exponents[i].exponent() {
                Exponent::Finite(p) if !passive[i] => 1.0 - p,
                _ => 0.0,
            })
            .collect();
        Ok(Self {
            lengths,
            mus,
            exponents,
            passive,
            log_a,
            slope,
            grip,
        })
    }

    /// The homogeneous body of [`crate::Crawler::new`]: `N` segments of length `L`, one law,
    /// coefficient `μ`, none passive.
    pub fn uniform(
        segments: usize,
        length: f64,
        friction: PModel,
        mu: f64,
    ) -> Result<Self, DynamicsError> {
        Self::new(segments, length, mu, friction.p(), &[])
    }

    pub fn segments(&self) -> usize {
        self.lengths.len()
    }
    /// `L_n` at index `n − 1`.
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }
    /// `μ_n` at index `n − 1`.
    pub fn mus(&self) -> &[f64] {
        &self.mus
    }
    /// `p_n` at index `n − 1`, as given (a passive segment's is ignored by the dynamics).
    pub fn exponents(&self) -> &[PModel] {
        &self.exponents
    }
    /// Whether the segment at index `i` (segment `i + 1`) is passive.
    pub fn is_passive(&self, i: usize) -> bool {
        self.passive[i]
    }
    /// The passive segments' numbers `1..=N`, ascending.
    pub fn passive_segments(&self) -> Vec<usize> {
        (0..self.segments())
            .filter(|&i| self.passive[i])
            .map(|i| i + 1)
            .collect()
    }
    /// The actuated segments' indices `0..N` (segment `i + 1`), ascending.
    pub fn actuated_indices(&self) -> Vec<usize> {
        (0..self.segments()).filter(|&i| !self.passive[i]).collect()
    }
    /// The passive segments' indices `0..N`, ascending.
    pub(crate) fn passive_indices(&self) -> Vec<usize> {
        (0..self.segments()).filter(|&i| self.passive[i]).collect()
    }
    /// Whether the body has a passive segment.
    pub fn has_passive(&self) -> bool {
        self.passive.iter().any(|&b| b)
    }
    /// `Σ_n L_n`.
    pub fn total_length(&self) -> f64 {
        self.lengths.iter().sum()
    }
    /// Whether every actuated segment is at `p = ∞` (the grip limit of the module docs).
    pub fn is_grip_limit(&self) -> bool {
        self.grip
    }

    /// `(L, law, μ)` when all lengths are equal, all coefficients are equal and all actuated
    /// segments share one law (exact equality; passive segments' exponents do not count, as
    /// they never enter): the dynamics is then the homogeneous crawler's, passive segments or
    /// not. A body without actuated segments takes segment 1's law.
    pub fn homogeneous(&self) -> Option<(f64, PModel, f64)> {
        let all_equal = |v: &[f64]| v.iter().all(|x| *x == v[0]);
        if !(all_equal(&self.lengths) && all_equal(&self.mus)) {
            return None;
        }
        let mut actuated = self
            .actuated_indices()
            .into_iter()
            .map(|i| self.exponents[i]);
        let law = actuated.next().unwrap_or(self.exponents[0]);
        actuated
            .all(|e| e == law)
            .then_some((self.lengths[0], law, self.mus[0]))
    }

    /// [`Body::homogeneous`] and no passive segment: the paper's crawler exactly, for which the
    /// structured gait solver and the closed forms apply.
    pub fn is_uniform(&self) -> bool {
        !self.has_passive() && self.homogeneous().is_some()
    }

    /// The actuated segments' common law, or the one with the largest `p` (what the quadrature's
    /// grading follows); segment 1's law without actuated segments.
    pub fn representative_law(&self) -> PModel {
        self.actuated_indices()
            .into_iter()
            .map(|i| self.exponents[i])
            .max_by(|a, b| a.p().total_cmp(&b.p()))
            .unwrap_or(self.exponents[0])
    }

    /// The body with its segment order reversed (segment `n` becomes `N + 1 − n`).
    pub fn mirrored(&self) -> Body {
        let rev = |v: &[f64]| v.iter().rev().copied().collect::<Vec<f64>>();
        let n = self.segments();
        let passive: Vec<usize> = self.passive_segments().iter().map(|s| n + 1 - s).collect();
        let ps: Vec<f64> = self.exponents.iter().rev().map(|e| e.p()).collect();
        Body::new(n, rev(&self.lengths), rev(&self.mus), ps, &passive)
            .expect("the mirror image of a valid body is valid")
    }

    /// Whether the body equals its mirror image: `L_n`, `μ_n`, the actuated `p_n` and the
    /// passive set invariant under `n ↦ N + 1 − n` (exactly).
    pub fn is_mirror_symmetric(&self) -> bool {
        let n = self.segments();
        (0..n).all(|i| {
            let j = n - 1 - i;
            self.lengths[i] == self.lengths[j]
                && self.mus[i] == self.mus[j]
                && self.passive[i] == self.passive[j]
                && (self.passive[i] || self.exponents[i] == self.exponents[j])
        })
    }

    fn check_len(&self, got: usize) -> Result<(), DynamicsError> {
        if got != self.segments() {
            Err(DynamicsError::LengthMismatch {
                got,
                expected: self.segments(),
            })
        } else {
            Ok(())
        }
    }

    /// A passive segment with a strain (or rate) other than 0.
    pub(crate) fn check_passive(
        &self,
        strain: &[f64],
        rate: Option<&[f64]>,
    ) -> Result<(), DynamicsError> {
        for i in 0..self.segments() {
            if self.passive[i] {
                let r = rate.map(|r| r[i]);
                if strain[i] != 0.0 || r.is_some_and(|r| r != 0.0) {
                    return Err(DynamicsError::PassiveStrain {
                        segment: i + 1,
                        time: None,
                        strain: strain[i],
                        rate: r,
                    });
                }
            }
        }
        Ok(())
    }

    /// The normalised weights `c̃_n = c_n / max_m c_m` of the module docs into `out` and the log
    /// scale `ln max_m c_m` (`±∞` at `p = ∞` as in [`PModel::normalised_weights`]).
    pub fn normalised_weights(
        &self,
        strain: &[f64],
        out: &mut [f64],
    ) -> Result<f64, DynamicsError> {
        self.check_len(strain.len())?;
        self.check_len(out.len())?;
        for (i, &e) in strain.iter().enumerate() {
            if e.is_nan() || e <= -1.0 {
                return Err(FrictionError::Inadmissible {
                    index: i,
                    strain: e,
                }
                .into());
            }
        }
        self.check_passive(strain, None)?;
        if self.grip {
            let min = strain.iter().copied().fold(f64::INFINITY, f64::min);
            let top = (0..strain.len())
                .filter(|&i| strain[i] == min)
                .map(|i| self.log_a[i])
                .fold(f64::NEG_INFINITY, f64::max);
            for i in 0..strain.len() {
                out[i] = if strain[i] == min {
                    (self.log_a[i] - top).exp()
                } else {
                    0.0
                };
            }
            let sign = if min < 0.0 {
                f64::INFINITY
            } else if min > 0.0 {
                f64::NEG_INFINITY
            } else {
                0.0
            };
            return Ok(sign + top);
        }
        let mut max = f64::NEG_INFINITY;
        for i in 0..strain.len() {
            let l = if self.slope[i] == 0.0 {
                self.log_a[i]
            } else {
                self.log_a[i] + self.slope[i] * strain[i].ln_1p()
            };
            out[i] = l;
            max = max.max(l);
        }
        for o in out.iter_mut() {
            *o = (*o - max).exp();
        }
        Ok(max)
    }

    /// The coefficients `v(ε)` of eq. (11) for the body (module docs) written into `v`, and
    /// `q(ε)` returned.
    pub fn velocity_coefficients(
        &self,
        strain: &[f64],
        v: &mut [f64],
    ) -> Result<f64, DynamicsError> {
        self.check_len(v.len())?;
        let mut w = vec![0.0; self.segments()];
        let scale = self.normalised_weights(strain, &mut w)?;
        let sum: f64 = w.iter().sum();
        let mut suffix = 0.0;
        for i in (0..self.segments()).rev() {
            v[i] = -self.lengths[i] * (0.5 * w[i] + suffix) / sum;
            suffix += w[i];
        }
        Ok((-scale).exp() / sum)
    }

    /// `ẋ0 = v(ε)·ε̇ + q(ε) F` for the body, evaluated in one pass as
    /// `−Σ_n c̃_n (2P_n + L_n ε̇_n) / (2 Σ_n c̃_n) + e^{−max ℓ} F / Σ c̃` with the scratch `w`
    /// (length `N`).
    pub fn velocity(
        &self,
        strain: &[f64],
        rate: &[f64],
        force: f64,
        w: &mut [f64],
    ) -> Result<f64, DynamicsError> {
        self.check_len(rate.len())?;
        self.check_passive(strain, Some(rate))?;
        let scale = self.normalised_weights(strain, w)?;
        let (mut num, mut den, mut prefix) = (0.0, 0.0, 0.0);
        for i in 0..rate.len() {
            let lr = self.lengths[i] * rate[i];
            num += w[i] * (2.0 * prefix + lr);
            den += w[i];
            prefix += lr;
        }
        let mut v = -0.5 * num / den;
        if force != 0.0 {
            let q = (-scale).exp() / den;
            if !q.is_finite() {
                return Err(DynamicsError::FreeSlip { force });
            }
            v += q * force;
        }
        Ok(v)
    }

    /// `q(ε) = e^{−max ℓ} / Σ c̃` alone (no cancellation), with the scratch `w`.
    pub(crate) fn compliance(&self, strain: &[f64], w: &mut [f64]) -> Result<f64, DynamicsError> {
        let scale = self.normalised_weights(strain, w)?;
        let sum: f64 = w.iter().sum();
        Ok((-scale).exp() / sum)
    }

    /// `Φ_S = Σ_{n∈S} a_n (Σ_{m<n} L_m ε_m + L_n ε_n/2) / Σ_{n∈S} a_n` (module docs, `p = ∞`)
    /// for a sorted group `S`; with `strain` replaced by the rates it is `dΦ_S/dt`.
    pub fn grip_potential(&self, strain: &[f64], group: &[usize]) -> f64 {
        let top = group
            .iter()
            .map(|&n| self.log_a[n])
            .fold(f64::NEG_INFINITY, f64::max);
        let mut prefix = 0.0;
        let mut next = 0;
        let (mut sum, mut weight) = (0.0, 0.0);
        for &n in group {
            while next < n {
                prefix += self.lengths[next] * strain[next];
                next += 1;
            }
            let a = (self.log_a[n] - top).exp();
            sum += a * (prefix + 0.5 * self.lengths[n] * strain[n]);
            weight += a;
        }
        sum / weight
    }

    /// `Σ_{n∈S} μ_n L_n`: `1/q` at `p = ∞` when the lowest strain is 0.
    pub fn grip_share(&self, group: &[usize]) -> f64 {
        group.iter().map(|&n| self.mus[n] * self.lengths[n]).sum()
    }

    /// `Σ_n L_n (1 + ε_n)`, the current body length.
    pub fn current_length(&self, strain: &[f64]) -> f64 {
        self.lengths
            .iter()
            .zip(strain)
            .map(|(l, e)| l * (1.0 + e))
            .sum()
    }
}

/// A history whose every evaluation is checked for zero strain and rate on the passive segments;
/// the first violation is kept and reported by [`PassiveChecked::violation`]. Everything else is
/// the wrapped history's.
pub(crate) struct PassiveChecked<'a> {
    inner: &'a dyn StrainHistory,
    passive: Vec<usize>,
    seen: AtomicBool,
    first: Mutex<Option<DynamicsError>>,
}

impl<'a> PassiveChecked<'a> {
    pub(crate) fn new(inner: &'a dyn StrainHistory, body: &Body) -> Self {
        Self {
            inner,
            passive: body.passive_indices(),
            seen: AtomicBool::new(false),
            first: Mutex::new(None),
        }
    }

    pub(crate) fn violation(&self) -> Option<DynamicsError> {
        if self.seen.load(Ordering::Relaxed) {
            self.first.lock().map(|g| g.clone()).unwrap_or(None)
        } else {
            None
        }
    }
}

impl StrainHistory for PassiveChecked<'_> {
    fn segments(&self) -> usize {
        self.inner.segments()
    }
    fn period(&self) -> f64 {
        self.inner.period()
    }
    fn eval(&self, t: f64, strain: &mut [f64], rate: &mut [f64]) {
        self.inner.eval(t, strain, rate);
        if self.seen.load(Ordering::Relaxed) {
            return;
        }
        for &i in &self.passive {
            if strain[i] != 0.0 || rate[i] != 0.0 {
                if let Ok(mut g) = self.first.lock() {
                    g.get_or_insert(DynamicsError::PassiveStrain {
                        segment: i + 1,
                        time: Some(t),
                        strain: strain[i],
                        rate: Some(rate[i]),
                    });
                }
                self.seen.store(true, Ordering::Relaxed);
                return;
            }
        }
    }
    fn minima(&self) -> Vec<SegmentMinimum> {
        self.inner.minima()
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.inner.breakpoints()
    }
    fn crossings(&self, i: usize, j: usize) -> Crossings {
        self.inner.crossings(i, j)
    }
    fn rate_bound(&self) -> f64 {
        self.inner.rate_bound()
    }
}

/// Samples per period at which a history's passive strains are checked before a computation
/// (besides its breakpoints and minima); every later evaluation is checked too.
const PASSIVE_SAMPLES: usize = 64;

/// Refuses a history that gives a passive segment a non-zero strain or rate at one of
/// [`PASSIVE_SAMPLES`] times, at a breakpoint, or in its minimum.
pub(crate) fn check_passive_history(
    body: &Body,
    history: &dyn StrainHistory,
) -> Result<(), DynamicsError> {
    let passive = body.passive_indices();
    if passive.is_empty() {
        return Ok(());
    }
    let minima = history.minima();
    for &i in &passive {
        if let Some(m) = minima.get(i)
            && m.value != 0.0
        {
            return Err(DynamicsError::PassiveStrain {
                segment: i + 1,
                time: Some(m.time),
                strain: m.value,
                rate: None,
            });
        }
    }
    let n = history.segments();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let period = history.period();
    let times = (0..PASSIVE_SAMPLES)
        .map(|j| j as f64 * period / PASSIVE_SAMPLES as f64)
        .chain(history.breakpoints());
    for t in times {
        history.eval(t, &mut e, &mut r);
        for &i in &passive {
            if e[i] != 0.0 || r[i] != 0.0 {
                return Err(DynamicsError::PassiveStrain {
                    segment: i + 1,
                    time: Some(t),
                    strain: e[i],
                    rate: Some(r[i]),
                });
            }
        }
    }
    Ok(())
}
