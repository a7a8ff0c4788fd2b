//! Shared helpers of the workspace-level integration tests and benches: reference
//! computations written independently of the library code under test.

use peristalsis_friction::PModel;

/// `p` as a friction law, panicking on bad input (tests only).
pub fn pmodel(p: f64) -> PModel {
    PModel::new(p).expect("valid p")
}

/// Relative difference `|a − b| / max(|b|, floor)`.
pub fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor)
}

/// The body velocity of the N-segment crawler straight from the force balance of section 2.2,
/// without the rearranged sums of eq. (11): the friction density `−μ (1+ε_n)^{−p} v` is pulled
/// back to the reference segment (`× (1+ε_n)`) and integrated by a midpoint rule with `sub`
/// points per segment, `ṡ(X)` being the integral of the piecewise-constant `ε̇` (eq. 10), and
/// the total friction plus `F` is solved for `ẋ0`. Plain powers: only for moderate `p`.
pub fn velocity_by_force_balance(
    strain: &[f64],
    rate: &[f64],
    length: f64,
    p: f64,
    mu: f64,
    force: f64,
    sub: usize,
) -> f64 {
    // friction = −μ Σ_n w_n ∫_seg (ẋ0 + ṡ) dX = −μ ẋ0 Σ w_n L − μ Σ w_n ∫ ṡ
    let (mut drag, mut thrust) = (0.0, 0.0);
    let mut s_left = 0.0; // ṡ at the left end of the segment
    for (e, r) in strain.iter().zip(rate) {
        let w = (1.0 + e).powf(1.0 - p);
        let h = length / sub as f64;
        let mut integral = 0.0;
        for k in 0..sub {
            let x = (k as f64 + 0.5) * h;
            integral += (s_left + x * r) * h;
        }
        drag += w * length;
        thrust += w * integral;
        s_left += length * r;
    }
    (force / mu - thrust) / drag
}
