//! Closed forms of section 3.1 for the two contraction waves, implemented independently of the
//! numerical path of [`crate::continuous`] (no quadrature, no field evaluation) so that each
//! checks the other. All assume wavelength `λ = L` and `c > 0`, as in the paper.
//!
//! **Smooth wave** (eq. 26), `ε = ε₀ cos(2π(X − ct)/L)`. From eq. (5) and (7),
//! `ẋ1 = −c ε₀ cos(2πct/L) + c ⟨ε⟩_w` where `⟨ε⟩_w = ∫ ε w / ∫ w` over one wavelength does not
//! depend on `t`. Writing `ε w = ((1+ε)^{2−p} − (1+ε)^{1−p})`, `⟨ε⟩_w = I_{2−p}/I_{1−p} − 1`
//! with `I_ν(ε₀) = (1/2π)∫_0^{2π} (1 + ε₀ cos θ)^ν dθ = ₂F₁(−ν/2, (1−ν)/2; 1; ε₀²)`, so
//!
//! `x1(t) = −(ε₀ L/2π) sin(2πct/L) + v̄ t`,  `v̄ = c (I_{2−p}(ε₀)/I_{1−p}(ε₀) − 1)`.
//!
//! For `p → ∞` Laplace's method about the most contracted point `θ = π` gives
//! `⟨ε⟩_w = −ε₀ + (1−ε₀)/(2(p−1)) + O(((1−ε₀)/p)²)` (the weight is a Gaussian in `θ − π` of
//! variance `(1−ε₀)/((p−1)ε₀)`); the tests use it where the series is too long.
//!
//! `p = 0` gives the paper's Newtonian `v̄ = c ε₀²/2`; `p = 1` gives `v̄ = 0`; `p = 2` gives
//! `v̄ = c(√(1−ε₀²) − 1)`; `p → ∞` gives `v̄ = −c ε₀` (only the most contracted point grips).
//!
//! **Square wave** (eq. 27), `δ` on a part of length `ξ`, `−δ` on the rest. With
//! `w± = (1±δ)^{1−p}` and `D = ξ w₊ + (L−ξ) w₋` (the extraction's `(1+δ)^{1−pξ}` is a typo for
//! `(1+δ)^{1−p} ξ`, see READING-NOTES.md),
//!
//! `A(p) = 2δc ξ w₊ / D` while `(ct mod L) ≤ L − ξ`, `B(p) = −2δc (L−ξ) w₋ / D` otherwise,
//!
//! re-derived from `ṡ = c(h(−ct) − h(X−ct))`. With `α = (L−ξ)/c`, `β = L/c`:
//! `x1(t) = ⌊t/β⌋ (αA + (β−α)B) + {τA if τ ≤ α; αA + (τ−α)B otherwise}`, `τ = t − ⌊t/β⌋β`.
//! `p = ∞`: `A = 0`, `B = −2δc` for `δ > 0` (the contracted part grips, the extended one slips).

use crate::DynamicsError;
use peristalsis_friction::{Exponent, PModel};
use std::f64::consts::TAU;

/// `ln ₂F₁(a, b; 1; z)` for `0 ≤ z < 1` by its power series, summed in scaled form so that
/// terms of size `e^{10⁶}` (huge `p`) neither overflow nor lose the sum.
fn ln_hyp2f1_c1(a: f64, b: f64, z: f64) -> f64 {
    debug_assert!((0.0..1.0).contains(&z));
    let (mut ln_t, mut sign) = (0.0f64, 1.0f64);
    let (mut ln_scale, mut sum) = (0.0f64, 1.0f64);
    let mut k = 0usize;
    loop {
        let kf = k as f64;
        let fa = a + kf;
        let fb = b + kf;
        if fa == 0.0 || fb == 0.0 || z == 0.0 {
            break;
        }
        let r = fa * fb * z / ((kf + 1.0) * (kf + 1.0));
        ln_t += r.abs().ln();
        sign *= r.signum();
        if ln_t > ln_scale + 600.0 {
            sum *= (ln_scale - ln_t).exp();
            ln_scale = ln_t;
        }
        let term = sign * (ln_t - ln_scale).exp();
        sum += term;
        k += 1;
        // tail bound once the term ratios are below one
        let kn = k as f64;
        let rn = ((a + kn) * (b + kn) * z / ((kn + 1.0) * (kn + 1.0))).abs();
        let rho = rn.max(z);
        if rho < 1.0 && term.abs() * rho / (1.0 - rho) <= 1e-17 * sum.abs() {
            break;
        }
        if k > 20_000_000 {
            // ε₀² close to 1 with |p| huge: the series needs ~p/(1−ε₀²) terms; refuse rather
            // than return a truncated sum
            return f64::NAN;
        }
    }
    sum.ln() + ln_scale
}

/// `ln I_ν(ε₀)` with `I_ν = (1/2π)∫(1+ε₀ cos θ)^ν dθ`.
fn ln_mean_power(nu: f64, eps0: f64) -> f64 {
    ln_hyp2f1_c1(-0.5 * nu, 0.5 * (1.0 - nu), eps0 * eps0)
}

fn check_smooth(eps0: f64, c: f64, l: f64) -> Result<(), DynamicsError> {
    if !(eps0.abs() < 1.0) {
        return Err(DynamicsError::InvalidParameter {
            name: "amplitude",
            value: eps0,
            allowed: "|ε₀| < 1 (1 + ε > 0 everywhere)",
        });
    }
    crate::check_positive("speed", c)?;
    crate::check_positive("length", l)
}

/// Mean velocity `v̄` of the smooth wave (eq. 26), any `p ∈ [0, ∞]`.
pub fn smooth_wave_mean_velocity(
    eps0: f64,
    c: f64,
    friction: PModel,
) -> Result<f64, DynamicsError> {
    check_smooth(eps0, c, 1.0)?;
    Ok(match friction.exponent() {
        Exponent::Infinite => -c * eps0.abs(),
        Exponent::Finite(p) => {
            let d = ln_mean_power(2.0 - p, eps0) - ln_mean_power(1.0 - p, eps0);
            if !d.is_finite() {
                return Err(DynamicsError::InvalidParameter {
                    name: "p",
                    value: p,
                    allowed: "a p for which the hypergeometric series converges in 2·10⁷ terms (roughly p < 10⁷·(1 − ε₀²))",
                });
            }
            c * d.exp_m1()
        }
    })
}

/// `x1(t)` of the smooth wave, `x1(0) = 0`.
pub fn smooth_wave_x1(
    eps0: f64,
    c: f64,
    l: f64,
    friction: PModel,
    t: f64,
) -> Result<f64, DynamicsError> {
    check_smooth(eps0, c, l)?;
    let vbar = smooth_wave_mean_velocity(eps0, c, friction)?;
    Ok(-eps0 * l / TAU * (TAU * c * t / l).sin() + vbar * t)
}

/// The paper's Newtonian (`p = 0`) formula `x1(t) = −(ε₀L/2π) sin(2πct/L) + ε₀² c t / 2`.
pub fn newtonian_smooth_wave_x1(eps0: f64, c: f64, l: f64, t: f64) -> f64 {
    -eps0 * l / TAU * (TAU * c * t / l).sin() + 0.5 * eps0 * eps0 * c * t
}

fn check_square(delta: f64, xi: f64, c: f64, l: f64) -> Result<(), DynamicsError> {
    if !(delta.abs() < 1.0) {
        return Err(DynamicsError::InvalidParameter {
            name: "amplitude",
            value: delta,
            allowed: "|δ| < 1 (1 + ε > 0 everywhere)",
        });
    }
    crate::check_positive("speed", c)?;
    crate::check_positive("length", l)?;
    if !(xi > 0.0 && xi < l) {
        return Err(DynamicsError::InvalidParameter {
            name: "xi",
            value: xi,
            allowed: "0 < ξ < L",
        });
    }
    Ok(())
}

/// The velocities `(A(p), B(p))` of the square wave (eq. 27).
pub fn square_wave_rates(
    delta: f64,
    xi: f64,
    c: f64,
    l: f64,
    friction: PModel,
) -> Result<(f64, f64), DynamicsError> {
    check_square(delta, xi, c, l)?;
    // ln(w₊/w₋) = (1 − p)(ln(1+δ) − ln(1−δ))
    let gap = delta.ln_1p() - (-delta).ln_1p();
    let ln_r = match friction.exponent() {
        Exponent::Finite(p) => {
            if p == 1.0 || gap == 0.0 {
                0.0
            } else {
                (1.0 - p) * gap
            }
        }
        Exponent::Infinite => {
            if gap > 0.0 {
                f64::NEG_INFINITY
            } else if gap < 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        }
    };
    // normalise by the larger of w₊, w₋
    let (wp, wm) = if ln_r <= 0.0 {
        (ln_r.exp(), 1.0)
    } else {
        (1.0, (-ln_r).exp())
    };
    let den = xi * wp + (l - xi) * wm;
    Ok((
        2.0 * delta * c * xi * wp / den,
        -2.0 * delta * c * (l - xi) * wm / den,
    ))
}

/// `x1(t)` of the square wave, `x1(0) = 0`, `t ≥ 0`.
pub fn square_wave_x1(
    delta: f64,
    xi: f64,
    c: f64,
    l: f64,
    friction: PModel,
    t: f64,
) -> Result<f64, DynamicsError> {
    let (a, b) = square_wave_rates(delta, xi, c, l, friction)?;
    let alpha = (l - xi) / c;
    let beta = l / c;
    let k = (t / beta).floor();
    let tau = t - k * beta;
    let per = alpha * a + (beta - alpha) * b;
    Ok(k * per
        + if tau <= alpha {
            tau * a
        } else {
            alpha * a + (tau - alpha) * b
        })
}

/// Mean velocity of the square wave over a period `β = L/c`.
pub fn square_wave_mean_velocity(
    delta: f64,
    xi: f64,
    c: f64,
    l: f64,
    friction: PModel,
) -> Result<f64, DynamicsError> {
    let (a, b) = square_wave_rates(delta, xi, c, l, friction)?;
    let alpha = (l - xi) / c;
    let beta = l / c;
    Ok((alpha * a + (beta - alpha) * b) / beta)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pm(p: f64) -> PModel {
        PModel::new(p).unwrap()
    }

    #[test]
    fn hypergeometric_matches_elementary_cases() {
        let e = 0.6f64;
        // I_1 = 1, I_2 = 1 + ε²/2, I_{-1} = (1−ε²)^{-1/2}, I_{-2} = (1−ε²)^{-3/2}
        assert!((ln_mean_power(1.0, e)).abs() < 1e-15);
        assert!((ln_mean_power(2.0, e) - (1.0 + e * e / 2.0).ln()).abs() < 1e-15);
        assert!((ln_mean_power(-1.0, e) + 0.5 * (1.0 - e * e).ln()).abs() < 1e-14);
        assert!((ln_mean_power(-2.0, e) + 1.5 * (1.0 - e * e).ln()).abs() < 1e-14);
    }

    #[test]
    fn hypergeometric_matches_trapezoid_quadrature() {
        // the periodic trapezoid rule is spectrally accurate for (1+ε cos θ)^ν
        for (nu, e) in [(-99.0, 0.6), (0.5, 0.6), (-3.7, 0.3), (-1000.0, 0.2)] {
            let m = 20000;
            let lq = (0..m)
                .map(|j| nu * (e * (TAU * j as f64 / m as f64).cos()).ln_1p())
                .fold((f64::NEG_INFINITY, 0.0), |(mx, s): (f64, f64), x| {
                    if x > mx {
                        (x, s * (mx - x).exp() + 1.0)
                    } else {
                        (mx, s + (x - mx).exp())
                    }
                });
            let ln_quad = lq.0 + (lq.1 / m as f64).ln();
            let ln_series = ln_mean_power(nu, e);
            assert!(
                (ln_quad - ln_series).abs() < 1e-12 * (1.0 + ln_series.abs()),
                "nu={nu}: {ln_quad} vs {ln_series}"
            );
        }
    }

    #[test]
    fn smooth_wave_special_values() {
        let (e, c) = (0.6, 1.5);
        assert!(
            (smooth_wave_mean_velocity(e, c, pm(0.0)).unwrap() - c * e * e / 2.0).abs() < 1e-15
        );
        assert!(smooth_wave_mean_velocity(e, c, pm(1.0)).unwrap().abs() < 1e-16);
        let p2 = c * ((1.0f64 - e * e).sqrt() - 1.0);
        assert!((smooth_wave_mean_velocity(e, c, pm(2.0)).unwrap() - p2).abs() < 1e-14);
        // p → ∞ approaches −cε₀ with an O(1/p) error
        let vinf = smooth_wave_mean_velocity(e, c, PModel::free_slip_perfect_grip()).unwrap();
        let mut prev = f64::INFINITY;
        for p in [1e2, 1e3, 1e4, 1e5] {
            let err = (smooth_wave_mean_velocity(e, c, pm(p)).unwrap() - vinf).abs();
            assert!(err < prev);
            assert!(err * p < 2.0, "err·p = {}", err * p);
            prev = err;
        }
        for t in [0.0, 0.3, 2.7] {
            let a = smooth_wave_x1(e, c, 1.0, pm(0.0), t).unwrap();
            assert!((a - newtonian_smooth_wave_x1(e, c, 1.0, t)).abs() < 1e-14);
        }
    }

    #[test]
    fn square_wave_rates_reduce_to_the_paper_and_limits() {
        let (d, xi, c, l) = (0.6, 0.5, 1.5, 1.0);
        for p in [0.0, 0.5, 2.0, 5.0] {
            let (a, b) = square_wave_rates(d, xi, c, l, pm(p)).unwrap();
            let wp = (1.0f64 + d).powf(1.0 - p);
            let wm = (1.0f64 - d).powf(1.0 - p);
            let den = wp * xi + wm * (l - xi);
            assert!((a - 2.0 * d * c * wp * xi / den).abs() < 1e-14);
            assert!((b - 2.0 * d * c * wm * (xi - l) / den).abs() < 1e-14);
        }
        let (a, b) = square_wave_rates(d, xi, c, l, PModel::free_slip_perfect_grip()).unwrap();
        assert_eq!((a, b), (0.0, -2.0 * d * c));
        assert!(
            square_wave_mean_velocity(d, xi, c, l, pm(1.0))
                .unwrap()
                .abs()
                < 1e-15
        );
        assert!(square_wave_mean_velocity(d, xi, c, l, pm(0.5)).unwrap() > 0.0);
        assert!(square_wave_mean_velocity(d, xi, c, l, pm(3.0)).unwrap() < 0.0);
    }
}
