//! Continuous strain fields `ε(X, t)` on `[0, L]` (section 2.1) described as travelling
//! profiles `ε(X, t) = h(X − c t)` with `h` periodic of wavelength `λ`: the smooth wave
//! (eq. 26), the square wave (eq. 27) and any smooth profile given by its Fourier series.
//!
//! For such a field the kinematic quantities of eqs. (6)–(7) are exact:
//! `s(X,t) = X + ∫_{−ct}^{X−ct} h(y) dy` and `ṡ(X,t) = ∫_0^X ε̇ dY = c (h(−ct) − h(X−ct))`
//! (the fundamental theorem of calculus applied to `ε̇ = −c h'(X−ct)`; it also holds across
//! the jumps of the square wave, where `ṡ` jumps).

use crate::{KinematicsError, check_finite, check_positive};
use std::f64::consts::TAU;

/// A periodic strain profile `h(y)` of wavelength `λ` (set on the [`TravellingWave`]).
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// `h(y) = ε₀ cos(2πy/λ)` — the smooth contraction wave (eq. 26).
    Cosine { amplitude: f64 },
    /// `h(y) = δ` if `y mod λ ≤ ξ`, `−δ` otherwise — the square wave (eq. 27).
    Square { delta: f64, xi: f64 },
    /// `h(y) = m + Σ_k (a_k cos(2πky/λ) + b_k sin(2πky/λ))`, `k = 1..K`.
    Fourier {
        mean: f64,
        cos: Vec<f64>,
        sin: Vec<f64>,
    },
}

/// Kind of a stationary point of a smooth profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extremum {
    Min,
    Max,
}

/// A travelling strain field `ε(X,t) = h(X − c t)` on a body of reference length `L`.
#[derive(Debug, Clone, PartialEq)]
pub struct TravellingWave {
    profile: Profile,
    wavelength: f64,
    speed: f64,
    length: f64,
    /// stationary points of h in [0, λ)
    extrema: Vec<(f64, Extremum)>,
    /// jump points of h in [0, λ)
    jumps: Vec<f64>,
    min: f64,
    max: f64,
}

impl TravellingWave {
    /// Builds the field and checks admissibility: `1 + h(y) > 0` for every `y` (eq. 2), which is
    /// the condition for all `X` and `t` as soon as `c ≠ 0`.
    pub fn new(
        profile: Profile,
        wavelength: f64,
        speed: f64,
        length: f64,
    ) -> Result<Self, KinematicsError> {
        check_positive("length", length)?;
        check_positive("wavelength", wavelength)?;
        check_finite("speed", speed)?;
        let (extrema, jumps) = match &profile {
            Profile::Cosine { amplitude } => {
                check_finite("amplitude", *amplitude)?;
                if *amplitude == 0.0 {
                    (vec![], vec![])
                } else {
                    let (a, b) = if *amplitude > 0.0 {
                        (Extremum::Max, Extremum::Min)
                    } else {
                        (Extremum::Min, Extremum::Max)
                    };
                    (vec![(0.0, a), (0.5 * wavelength, b)], vec![])
                }
            }
            Profile::Square { delta, xi } => {
                check_finite("amplitude", *delta)?;
                if !(*xi > 0.0 && *xi < wavelength) {
                    return Err(KinematicsError::InvalidParameter {
                        name: "xi",
                        value: *xi,
                        allowed: "0 < xi < wavelength (the length of the extended part)",
                    });
                }
                (vec![], vec![0.0, *xi])
            }
            Profile::Fourier { mean, cos, sin } => {
                check_finite("mean", *mean)?;
                if cos.len() != sin.len() {
                    return Err(KinematicsError::LengthMismatch {
                        what: "profile sine coefficients",
                        got: sin.len(),
                        expected: cos.len(),
                    });
                }
                for &x in cos.iter().chain(sin) {
                    check_finite("profile coefficient", x)?;
                }
                (fourier_extrema(&profile, wavelength), vec![])
            }
        };
        let mut wave = Self {
            profile,
            wavelength,
            speed,
            length,
            extrema,
            jumps,
            min: 0.0,
            max: 0.0,
        };
        let (min, max) = wave.global_range();
        wave.min = min;
        wave.max = max;
        if !(min > -1.0) {
            // the most contracted profile point y*: at t = 0 it sits at X = y* mod λ; if that is
            // beyond the body, report when it reaches X = 0
            let y = wave.argmin_profile().rem_euclid(wavelength);
            let (position, time) = if y < length || speed == 0.0 {
                (y, 0.0)
            } else {
                (
                    0.0,
                    ((0.0 - y) / speed).rem_euclid(wavelength / speed.abs()),
                )
            };
            return Err(KinematicsError::InadmissibleField {
                position,
                time,
                strain: min,
            });
        }
        Ok(wave)
    }

    /// The smooth travelling contraction wave of eq. (26), `λ = L`.
    pub fn smooth(amplitude: f64, speed: f64, length: f64) -> Result<Self, KinematicsError> {
        Self::new(Profile::Cosine { amplitude }, length, speed, length)
    }

    /// The square contraction wave of eq. (27), `λ = L`.
    pub fn square(delta: f64, xi: f64, speed: f64, length: f64) -> Result<Self, KinematicsError> {
        Self::new(Profile::Square { delta, xi }, length, speed, length)
    }

    pub fn profile(&self) -> &Profile {
        &self.profile
    }
    pub fn wavelength(&self) -> f64 {
        self.wavelength
    }
    pub fn speed(&self) -> f64 {
        self.speed
    }
    pub fn length(&self) -> f64 {
        self.length
    }
    /// Time period of the field, `λ / |c|` (`∞` for a standing field `c = 0`).
    pub fn period(&self) -> f64 {
        self.wavelength / self.speed.abs()
    }
    /// `min_y h(y)` and `max_y h(y)`.
    pub fn strain_range(&self) -> (f64, f64) {
        (self.min, self.max)
    }
    /// `h` is piecewise constant (the square wave).
    pub fn is_piecewise_constant(&self) -> bool {
        matches!(self.profile, Profile::Square { .. })
    }

    fn reduce(&self, y: f64) -> f64 {
        let r = y.rem_euclid(self.wavelength);
        if r >= self.wavelength { 0.0 } else { r }
    }

    /// `h(y)`.
    pub fn h(&self, y: f64) -> f64 {
        let k = TAU / self.wavelength;
        match &self.profile {
            Profile::Cosine { amplitude } => amplitude * (k * y).cos(),
            Profile::Square { delta, xi } => {
                if self.reduce(y) <= *xi {
                    *delta
                } else {
                    -*delta
                }
            }
            Profile::Fourier { mean, cos, sin } => {
                fourier_sum(*mean, cos, sin, k * self.reduce(y), 0)
            }
        }
    }

    /// `h'(y)` (zero on the flat parts of the square wave; its jumps are not included).
    pub fn dh(&self, y: f64) -> f64 {
        let k = TAU / self.wavelength;
        match &self.profile {
            Profile::Cosine { amplitude } => -amplitude * k * (k * y).sin(),
            Profile::Square { .. } => 0.0,
            Profile::Fourier { cos, sin, .. } => {
                k * fourier_sum(0.0, cos, sin, k * self.reduce(y), 1)
            }
        }
    }

    /// `h''(y)`.
    pub fn d2h(&self, y: f64) -> f64 {
        let k = TAU / self.wavelength;
        match &self.profile {
            Profile::Cosine { amplitude } => -amplitude * k * k * (k * y).cos(),
            Profile::Square { .. } => 0.0,
            Profile::Fourier { cos, sin, .. } => {
                k * k * fourier_sum(0.0, cos, sin, k * self.reduce(y), 2)
            }
        }
    }

    /// `∫_a^b h(y) dy`, exact.
    pub fn h_integral(&self, a: f64, b: f64) -> f64 {
        self.h_antiderivative(b) - self.h_antiderivative(a)
    }

    fn h_antiderivative(&self, y: f64) -> f64 {
        let lam = self.wavelength;
        let k = TAU / lam;
        match &self.profile {
            Profile::Cosine { amplitude } => amplitude / k * (k * y).sin(),
            Profile::Square { delta, xi } => {
                let periods = (y / lam).floor();
                let r = y - periods * lam;
                let per_period = delta * xi - delta * (lam - xi);
                let part = if r <= *xi {
                    delta * r
                } else {
                    delta * xi - delta * (r - xi)
                };
                periods * per_period + part
            }
            Profile::Fourier { mean, cos, sin } => {
                // sin/cos evaluated at the unreduced angle keep the antiderivative continuous
                let mut acc = mean * y;
                for (j, (a, b)) in cos.iter().zip(sin).enumerate() {
                    let kk = k * (j + 1) as f64;
                    acc += a / kk * (kk * y).sin() - b / kk * (kk * y).cos();
                }
                acc
            }
        }
    }

    /// The strain `ε(X, t) = h(X − ct)`.
    pub fn strain(&self, x: f64, t: f64) -> f64 {
        self.h(x - self.speed * t)
    }

    /// The strain rate `ε̇(X, t) = −c h'(X − ct)` (away from jumps).
    pub fn strain_rate(&self, x: f64, t: f64) -> f64 {
        -self.speed * self.dh(x - self.speed * t)
    }

    /// Current distance from the left end, `s(X,t) = X + ∫_0^X ε(Y,t) dY` (eq. 6).
    pub fn s(&self, x: f64, t: f64) -> f64 {
        let ct = self.speed * t;
        x + self.h_integral(-ct, x - ct)
    }

    /// Relative displacement `u(X,t) = s(X,t) − X` (eq. 13).
    pub fn u(&self, x: f64, t: f64) -> f64 {
        self.s(x, t) - x
    }

    /// `ṡ(X,t) = ∫_0^X ε̇(Y,t) dY = c (h(−ct) − h(X − ct))` (eq. 7).
    pub fn s_dot(&self, x: f64, t: f64) -> f64 {
        let ct = self.speed * t;
        self.speed * (self.h(-ct) - self.h(x - ct))
    }

    /// Stationary points of `h` in `[0, λ)` with their kind.
    pub fn profile_extrema(&self) -> &[(f64, Extremum)] {
        &self.extrema
    }

    /// Jump points of `h` in `[0, λ)`.
    pub fn profile_jumps(&self) -> &[f64] {
        &self.jumps
    }

    /// The body positions `X ∈ [a, b]` that sit at profile coordinate `y0 (mod λ)` at time `t`.
    pub fn positions_of(&self, y0: f64, t: f64, a: f64, b: f64) -> Vec<f64> {
        let ct = self.speed * t;
        // X = y0 + ct + kλ
        let base = y0 + ct;
        let kmin = ((a - base) / self.wavelength).ceil() as i64;
        let kmax = ((b - base) / self.wavelength).floor() as i64;
        (kmin..=kmax)
            .map(|k| base + k as f64 * self.wavelength)
            .filter(|x| *x >= a && *x <= b)
            .collect()
    }

    /// Left and right limits of `h` at a jump point `y` of the square wave.
    pub fn jump_limits(&self, y: f64) -> (f64, f64) {
        match &self.profile {
            Profile::Square { delta, xi } => {
                let r = self.reduce(y);
                if (r - xi).abs() < (r.min(self.wavelength - r)) {
                    (*delta, -*delta)
                } else {
                    (-*delta, *delta)
                }
            }
            _ => (self.h(y), self.h(y)),
        }
    }

    fn global_range(&self) -> (f64, f64) {
        match &self.profile {
            Profile::Square { delta, .. } => (-delta.abs(), delta.abs()),
            _ => {
                let mut lo = self.h(0.0);
                let mut hi = lo;
                for &(y, _) in &self.extrema {
                    let v = self.h(y);
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
                (lo, hi)
            }
        }
    }

    fn argmin_profile(&self) -> f64 {
        match &self.profile {
            Profile::Square { delta, xi } => {
                if *delta >= 0.0 {
                    0.5 * (xi + self.wavelength)
                } else {
                    0.5 * xi
                }
            }
            _ => self
                .extrema
                .iter()
                .map(|(y, _)| *y)
                .min_by(|a, b| self.h(*a).total_cmp(&self.h(*b)))
                .unwrap_or(0.0),
        }
    }

    /// Samples the field at the midpoints `Y_n = (n − ½)·L/N` of `N` equal segments:
    /// `ε_n(t) = h(Y_n − ct)`. For a smooth profile this is a discrete history that converges
    /// to the continuous field as `N → ∞`.
    pub fn midpoint_strain(&self, segments: usize, t: f64, strain: &mut [f64], rate: &mut [f64]) {
        let dx = self.length / segments as f64;
        for n in 0..segments {
            let y = (n as f64 + 0.5) * dx;
            strain[n] = self.strain(y, t);
            rate[n] = self.strain_rate(y, t);
        }
    }
}

/// `Σ_k c_k d^j/dθ^j [a_k cos(kθ) + b_k sin(kθ)] / k^{-j}` for derivative order `j ∈ {0,1,2}`
/// (the `k^j` factor from the chain rule is included, the `(2π/λ)^j` factor is not).
fn fourier_sum(mean: f64, cos: &[f64], sin: &[f64], theta: f64, order: u32) -> f64 {
    let mut acc = if order == 0 { mean } else { 0.0 };
    for (j, (a, b)) in cos.iter().zip(sin).enumerate() {
        let k = (j + 1) as f64;
        let (s, c) = (k * theta).sin_cos();
        acc += match order {
            0 => a * c + b * s,
            1 => k * (b * c - a * s),
            _ => -k * k * (a * c + b * s),
        };
    }
    acc
}

/// Stationary points of a Fourier profile in `[0, λ)`: sign changes of `h'` on a fine grid,
/// refined by bisection to machine precision.
fn fourier_extrema(profile: &Profile, lam: f64) -> Vec<(f64, Extremum)> {
    let Profile::Fourier { cos, sin, .. } = profile else {
        return vec![];
    };
    // a constant profile (no harmonics, or all zero) has no stationary points to partition
    // at; the grid would see h' = 0 at each of its points and report every one of them
    if cos.iter().chain(sin).all(|&x| x == 0.0) {
        return vec![];
    }
    let k = TAU / lam;
    let d = |y: f64| fourier_sum(0.0, cos, sin, k * y, 1);
    let samples = 64 * cos.len().max(1) + 64;
    let h = lam / samples as f64;
    let mut out = Vec::new();
    for j in 0..samples {
        let (a, b) = (j as f64 * h, (j + 1) as f64 * h);
        let (da, db) = (d(a), d(b));
        if da == 0.0 {
            let kind = if fourier_sum(0.0, cos, sin, k * a, 2) > 0.0 {
                Extremum::Min
            } else {
                Extremum::Max
            };
            out.push((a, kind));
            continue;
        }
        if da * db < 0.0 {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if d(mid) * da > 0.0 {
                    lo = mid
                } else {
                    hi = mid
                }
            }
            let y = 0.5 * (lo + hi);
            let kind = if da < 0.0 {
                Extremum::Min
            } else {
                Extremum::Max
            };
            out.push((if y >= lam { 0.0 } else { y }, kind));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fuzz finding: `wave --shape fourier` without coefficients took 1.2 s (10 s under the
    /// sanitizer) because every grid point of h' = 0 was taken for an extremum. A constant
    /// profile has none; a non-constant one keeps its 2 per harmonic.
    #[test]
    fn a_constant_fourier_profile_has_no_extrema() {
        for (cos, sin) in [(vec![], vec![]), (vec![0.0, 0.0], vec![0.0, 0.0])] {
            let p = Profile::Fourier {
                mean: 0.1,
                cos,
                sin,
            };
            assert!(fourier_extrema(&p, 1.0).is_empty());
        }
        let p = Profile::Fourier {
            mean: 0.0,
            cos: vec![0.0, 0.2],
            sin: vec![0.0, 0.0],
        };
        assert_eq!(fourier_extrema(&p, 1.0).len(), 4);
    }

    #[test]
    fn s_dot_is_time_derivative_of_s_and_integral_of_strain_rate() {
        let waves = [
            TravellingWave::smooth(0.6, 1.5, 1.0).unwrap(),
            TravellingWave::new(
                Profile::Fourier {
                    mean: 0.05,
                    cos: vec![0.2, 0.0, -0.1],
                    sin: vec![0.1, 0.15, 0.0],
                },
                0.7,
                -0.8,
                1.3,
            )
            .unwrap(),
        ];
        for w in &waves {
            for (x, t) in [(0.3, 0.1), (0.95, 0.77), (0.5, 2.3)] {
                let d = 1e-6;
                let fd = (w.s(x, t + d) - w.s(x, t - d)) / (2.0 * d);
                assert!((fd - w.s_dot(x, t)).abs() < 1e-7);
                // ∫_0^X ε̇ by composite Simpson
                let m = 2000;
                let hh = x / m as f64;
                let mut acc = w.strain_rate(0.0, t) + w.strain_rate(x, t);
                for i in 1..m {
                    acc += if i % 2 == 1 { 4.0 } else { 2.0 } * w.strain_rate(i as f64 * hh, t);
                }
                assert!((acc * hh / 3.0 - w.s_dot(x, t)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn square_wave_s_matches_piecewise_integral() {
        let w = TravellingWave::square(0.6, 0.5, 1.5, 1.0).unwrap();
        for (x, t) in [(0.3, 0.1), (0.95, 0.77), (0.5, 2.3)] {
            let m = 200_000;
            let hh = x / m as f64;
            let mid: f64 = (0..m)
                .map(|i| w.strain((i as f64 + 0.5) * hh, t))
                .sum::<f64>()
                * hh;
            assert!((w.s(x, t) - x - mid).abs() < 1e-5);
        }
    }

    #[test]
    fn fourier_extrema_are_stationary() {
        let w = TravellingWave::new(
            Profile::Fourier {
                mean: 0.0,
                cos: vec![0.2, 0.0, -0.1],
                sin: vec![0.1, 0.15, 0.0],
            },
            0.7,
            1.0,
            1.0,
        )
        .unwrap();
        assert!(w.profile_extrema().len() >= 2);
        for &(y, kind) in w.profile_extrema() {
            assert!(w.dh(y).abs() < 1e-12);
            assert_eq!(kind == Extremum::Min, w.d2h(y) > 0.0);
        }
    }

    #[test]
    fn inadmissible_profile_is_rejected() {
        match TravellingWave::smooth(1.2, 1.5, 1.0) {
            Err(KinematicsError::InadmissibleField {
                position,
                time,
                strain,
            }) => {
                assert!(
                    (strain + 1.2).abs() < 1e-15 && (position - 0.5).abs() < 1e-15 && time == 0.0
                );
            }
            other => panic!("{other:?}"),
        }
        assert!(TravellingWave::square(0.6, 1.2, 1.5, 1.0).is_err());
    }
}
