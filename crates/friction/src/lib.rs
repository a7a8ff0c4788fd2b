//! Friction laws of the crawler–substrate interface (paper section 2.1, eqs. 3–4).
//!
//! This crate owns the *p-model* `f = −μ g_p(ε) v` with `g_p(ε) = (1+ε)^{−p}` for every
//! `p ∈ [0, ∞]`, and the weights `w_p(ε) = (1+ε)^{1−p} = g_p(ε)·(1+ε)` that appear in every
//! force balance once the friction density is pulled back to the reference configuration
//! (`f_ref = f s'`, `s' = 1+ε`).
//!
//! Numerics: the weights are never formed directly. A set of weights is returned *normalised*
//! in the log domain, `w̃_n = exp(ℓ_n − max_m ℓ_m)` with `ℓ_n = (1−p)·ln(1+ε_n)` computed with
//! `ln_1p`, together with the log scale `max_m ℓ_m`. Every ratio of weighted sums (the body
//! velocity, eq. 5 and eq. 11) is invariant under this scaling, so it stays finite and accurate
//! for `p` up to 10⁶ and for `ε` close to −1.
//!
//! `p = ∞` ("free slip – perfect grip") is an exact limit, not a large number: the normalised
//! weights tend to the indicator of the most contracted segments (equal shares between exact
//! ties), and the log scale to `+∞` (some segment contracted: perfect grip), `0` (the most
//! contracted segment is exactly unstrained) or `−∞` (every segment extended: free slip).
//!
//! The crate knows nothing of segments, time or files; it only maps strains to weights.

use std::fmt;

/// Errors of the friction crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrictionError {
    /// The exponent `p` was negative or NaN.
    #[error(
        "friction exponent p = {0} is not allowed: p must be a number in [0, ∞] (use `inf` for the free-slip/perfect-grip limit)"
    )]
    InvalidExponent(f64),
    /// A strain with `1 + ε ≤ 0` (or NaN) was given: the body would fold onto itself (eq. 2).
    #[error(
        "strain ε = {strain} at index {index} is inadmissible: the p-model needs 1 + ε > 0 (eq. 2)"
    )]
    Inadmissible { index: usize, strain: f64 },
}

/// The exponent `p` of the p-model: a finite `p ≥ 0` or the limit `p = ∞`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exponent {
    /// `0 ≤ p < ∞`.
    Finite(f64),
    /// The free-slip / perfect-grip limit `p → ∞`.
    Infinite,
}

impl fmt::Display for Exponent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Exponent::Finite(p) => write!(f, "{p}"),
            Exponent::Infinite => write!(f, "inf"),
        }
    }
}

/// The p-model friction law (eq. 4); `p = 0` is the Newtonian law (eq. 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PModel {
    p: Exponent,
}

/// A set of normalised weights: `w_n = exp(log_scale) · normalised[n]`, with
/// `max_n normalised[n] = 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogScale(pub f64);

impl PModel {
    /// The p-model with exponent `p`; `f64::INFINITY` selects the exact limit `p = ∞`.
    ///
    /// Fails with [`FrictionError::InvalidExponent`] for a negative or NaN `p`.
    pub fn new(p: f64) -> Result<Self, FrictionError> {
        if p.is_nan() || p < 0.0 {
            return Err(FrictionError::InvalidExponent(p));
        }
        Ok(if p.is_infinite() {
            Self::free_slip_perfect_grip()
        } else {
            Self {
                p: Exponent::Finite(p),
            }
        })
    }

    /// The Newtonian law (eq. 3), `p = 0`.
    pub fn newtonian() -> Self {
        Self {
            p: Exponent::Finite(0.0),
        }
    }

    /// The free-slip / perfect-grip limit `p = ∞`.
    pub fn free_slip_perfect_grip() -> Self {
        Self {
            p: Exponent::Infinite,
        }
    }

    /// The exponent.
    pub fn exponent(&self) -> Exponent {
        self.p
    }

    /// The exponent as a number (`f64::INFINITY` for the limit).
    pub fn p(&self) -> f64 {
        match self.p {
            Exponent::Finite(p) => p,
            Exponent::Infinite => f64::INFINITY,
        }
    }

    /// `p = 1`: the weights are identically one and no gait produces net motion.
    pub fn is_neutral(&self) -> bool {
        self.p == Exponent::Finite(1.0)
    }

    fn check(index: usize, strain: f64) -> Result<(), FrictionError> {
        if strain.is_nan() || strain <= -1.0 {
            Err(FrictionError::Inadmissible { index, strain })
        } else {
            Ok(())
        }
    }

    /// `ln g_p(ε) = −p ln(1+ε)` (eq. 4). For `p = ∞`: `+∞` if `ε < 0`, `0` if `ε = 0`,
    /// `−∞` if `ε > 0`.
    pub fn ln_g(&self, strain: f64) -> Result<f64, FrictionError> {
        Self::check(0, strain)?;
        Ok(match self.p {
            Exponent::Finite(p) => {
                if p == 0.0 {
                    0.0
                } else {
                    -p * strain.ln_1p()
                }
            }
            Exponent::Infinite => limit_sign(strain),
        })
    }

    /// The friction modulation `g_p(ε) = (1+ε)^{−p}` (eq. 4). It may overflow to `+∞` for huge
    /// `p` and contracted strains, which is then the correct limit; use [`PModel::ln_g`] for
    /// plotting on a log axis.
    pub fn g(&self, strain: f64) -> Result<f64, FrictionError> {
        Ok(self.ln_g(strain)?.exp())
    }

    /// The log weight `ℓ(ε) = (1−p) ln(1+ε)` (finite `p`) — `(1+ε)^{1−p} = e^ℓ`. For `p = ∞`
    /// the log weight is `+∞, 0, −∞` for `ε <, =, > 0`.
    pub fn ln_weight(&self, strain: f64) -> Result<f64, FrictionError> {
        Self::check(0, strain)?;
        Ok(match self.p {
            Exponent::Finite(p) => {
                if p == 1.0 {
                    0.0
                } else {
                    (1.0 - p) * strain.ln_1p()
                }
            }
            Exponent::Infinite => limit_sign(strain),
        })
    }

    /// Normalised weights `out[n] = (1+ε_n)^{1−p} / max_m (1+ε_m)^{1−p}` and the log scale
    /// `ln max_m (1+ε_m)^{1−p}`.
    ///
    /// For `p = ∞` the normalised weights are the limit `p → ∞` of the finite ones: one on the
    /// segments whose strain equals the minimum, zero elsewhere.
    ///
    /// Fails with [`FrictionError::Inadmissible`] if some `1+ε_n ≤ 0`. Panics if the slices
    /// differ in length or are empty.
    pub fn normalised_weights(
        &self,
        strains: &[f64],
        out: &mut [f64],
    ) -> Result<LogScale, FrictionError> {
        assert_eq!(
            strains.len(),
            out.len(),
            "strain and weight slices differ in length"
        );
        assert!(!strains.is_empty(), "no strains given");
        for (i, &e) in strains.iter().enumerate() {
            Self::check(i, e)?;
        }
        match self.p {
            Exponent::Finite(1.0) => {
                out.fill(1.0);
                Ok(LogScale(0.0))
            }
            Exponent::Finite(p) => {
                let a = 1.0 - p;
                let mut max = f64::NEG_INFINITY;
                for (o, &e) in out.iter_mut().zip(strains) {
                    *o = a * e.ln_1p();
                    max = max.max(*o);
                }
                for o in out.iter_mut() {
                    *o = (*o - max).exp();
                }
                Ok(LogScale(max))
            }
            Exponent::Infinite => {
                let min = strains.iter().copied().fold(f64::INFINITY, f64::min);
                for (o, &e) in out.iter_mut().zip(strains) {
                    *o = if e == min { 1.0 } else { 0.0 };
                }
                Ok(LogScale(limit_sign(min)))
            }
        }
    }
}

/// The limit of `(1 − p) ln(1+ε)` as `p → ∞`.
fn limit_sign(strain: f64) -> f64 {
    if strain < 0.0 {
        f64::INFINITY
    } else if strain > 0.0 {
        f64::NEG_INFINITY
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_exponents() {
        assert!(matches!(
            PModel::new(-0.5),
            Err(FrictionError::InvalidExponent(_))
        ));
        assert!(matches!(
            PModel::new(f64::NAN),
            Err(FrictionError::InvalidExponent(_))
        ));
        assert_eq!(
            PModel::new(f64::INFINITY).unwrap(),
            PModel::free_slip_perfect_grip()
        );
    }

    #[test]
    fn newtonian_is_p_zero() {
        let m = PModel::newtonian();
        for e in [-0.9, -0.1, 0.0, 0.3, 4.0] {
            assert_eq!(m.g(e).unwrap(), 1.0);
            assert!((m.ln_weight(e).unwrap() - (1.0f64 + e).ln()).abs() < 1e-15);
        }
    }

    #[test]
    fn g_matches_direct_power() {
        for p in [0.5, 1.0, 2.0, 7.25] {
            let m = PModel::new(p).unwrap();
            for e in [-0.7, -0.2, 0.0, 0.4, 1.5] {
                let direct = (1.0f64 + e).powf(-p);
                assert!(
                    (m.g(e).unwrap() / direct - 1.0).abs() < 1e-14,
                    "p={p} e={e}"
                );
            }
        }
    }

    #[test]
    fn inadmissible_strain_is_reported_with_index() {
        let m = PModel::new(2.0).unwrap();
        let mut w = [0.0; 3];
        assert_eq!(
            m.normalised_weights(&[0.1, -1.0, 0.2], &mut w),
            Err(FrictionError::Inadmissible {
                index: 1,
                strain: -1.0
            })
        );
    }

    #[test]
    fn normalised_weights_stay_finite_for_huge_p_near_minus_one() {
        let m = PModel::new(1e6).unwrap();
        let eps = [-1.0 + 1e-12, -0.5, 0.3];
        let mut w = [0.0; 3];
        let s = m.normalised_weights(&eps, &mut w).unwrap();
        assert!(s.0.is_finite() && s.0 > 0.0);
        assert_eq!(w[0], 1.0);
        assert!(w.iter().all(|x| x.is_finite() && *x >= 0.0));
        // ratio (1+ε_1)/(1+ε_0) raised to 1−p underflows to zero, correctly
        assert_eq!(w[1], 0.0);
    }

    #[test]
    fn infinite_p_is_the_limit_of_large_p() {
        let eps = [0.2, -0.3, 0.1, -0.3 + 1e-3];
        let mut w_inf = [0.0; 4];
        PModel::free_slip_perfect_grip()
            .normalised_weights(&eps, &mut w_inf)
            .unwrap();
        assert_eq!(w_inf, [0.0, 1.0, 0.0, 0.0]);
        let mut w = [0.0; 4];
        let mut prev = f64::INFINITY;
        for p in [1e2, 1e3, 1e4, 1e5] {
            PModel::new(p)
                .unwrap()
                .normalised_weights(&eps, &mut w)
                .unwrap();
            let dist: f64 = w.iter().zip(&w_inf).map(|(a, b)| (a - b).abs()).sum();
            assert!(dist < prev, "weights must approach the p = ∞ limit");
            prev = dist;
        }
        assert!(prev < 1e-6);
    }
}
