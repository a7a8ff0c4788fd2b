//! Kinematics of 1D crawlers: prescribed strain histories and strain fields (paper sections
//! 2.1 and 2.2), and the maps between strain, current length `s`, relative displacement `u`
//! and the matrix `J` (eqs. 6–10, 13–15).
//!
//! This crate owns *what the body does*, never *how it moves*: it knows nothing of friction or
//! of the position `x0`/`x1`, and nothing of files, TOML or the terminal (a CSV strain log is
//! handed in as numbers, see [`Tabulated`]).
//!
//! Conventions. Segments are numbered `n = 1..N` in the paper and stored at index `n − 1` in
//! every slice. Time histories are periodic with period `T`; a travelling field
//! `ε(X,t) = h(X − c t)` moves to the right for `c > 0`.

pub mod envelope;
mod field;
mod history;
mod segments;

pub use envelope::{Crossing, Crossings, LowestInterval, lowest_segments};
pub use field::{Extremum, Profile, TravellingWave};
pub use history::{
    Fourier, Harmonics, Interpolation, SegmentMinimum, StrainHistory, Tabulated, check_admissible,
};
pub use segments::{j_matrix, relative_displacements, strains_from_displacements};

/// Errors of the kinematics crate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// A parameter is out of its allowed range.
    #[error("{name} = {value:?} is not allowed: {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    /// Per-segment data of inconsistent length.
    #[error("{what} has {got} entries, expected {expected}")]
    LengthMismatch {
        what: &'static str,
        got: usize,
        expected: usize,
    },
    /// The strain reaches −1 or below: the body folds onto itself (eq. 2).
    #[error(
        "inadmissible strain history: segment {segment} (1-based) reaches ε = {strain} at t = {time}; every segment needs 1 + ε > 0 at all times (eq. 2)"
    )]
    Inadmissible {
        /// 1-based segment index (paper convention).
        segment: usize,
        time: f64,
        strain: f64,
    },
    /// A strain field reaches −1 or below somewhere on the body.
    #[error(
        "inadmissible strain field: ε = {strain} at X = {position}, t = {time}; the body needs 1 + ε > 0 everywhere at all times (eq. 2)"
    )]
    InadmissibleField {
        position: f64,
        time: f64,
        strain: f64,
    },
    /// A tabulated history is malformed at a given row (0-based data row).
    #[error("strain table row {row}: {reason}")]
    BadTable { row: usize, reason: String },
}

pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), KinematicsError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(KinematicsError::InvalidParameter {
            name,
            value,
            allowed: "a finite number > 0",
        })
    }
}

pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<(), KinematicsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::InvalidParameter {
            name,
            value,
            allowed: "a finite number",
        })
    }
}
