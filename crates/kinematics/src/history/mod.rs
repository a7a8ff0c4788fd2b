//! Strain histories `ε(t) ∈ ℝ^N` of an N-segment crawler (eq. 9): per-segment harmonics, the
//! identical-phase-difference (IPD) peristalsis of section 3.2, Fourier series, and tabulated
//! (measured) histories interpolated periodically.

use crate::KinematicsError;
use crate::envelope::Crossings;

mod fourier;
mod harmonics;
mod tabulated;

pub use fourier::Fourier;
pub use harmonics::Harmonics;
pub use tabulated::{Interpolation, Tabulated};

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

/// `t` wrapped into `[0, period)`.
fn wrap(t: f64, period: f64) -> f64 {
    let r = t.rem_euclid(period);
    if r >= period { 0.0 } else { r }
}

#[cfg(test)]
mod tests;
