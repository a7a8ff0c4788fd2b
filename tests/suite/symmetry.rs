//! Symmetries of the N-segment crawler as property tests (section 3.2 and 4.1): reflecting the
//! body (segment order reversed) or reversing time flips the displacement per period, doing
//! both leaves it unchanged; p = 1 never moves; the direction of motion relative to the wave
//! changes sign at p = 1.

use peristalsis_dynamics::{Crawler, exact_period_displacement, period_displacement};
use peristalsis_kinematics::Harmonics;
use peristalsis_suite::pmodel;
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

fn delta(n: usize, p: f64, amp: &[f64], phase: &[f64]) -> f64 {
    let h = Harmonics::new(amp.to_vec(), phase.to_vec(), 1.0).unwrap();
    let c = Crawler::new(n, 0.8, pmodel(p), 1.0).unwrap();
    period_displacement(&c, &h, 0.0, 1e-13).unwrap()
}

fn gait() -> impl Strategy<Value = (usize, f64, Vec<f64>, Vec<f64>)> {
    (
        2usize..9,
        prop_oneof![0.0..10.0f64, Just(f64::INFINITY), Just(100.0)],
    )
        .prop_flat_map(|(n, p)| {
            (
                Just(n),
                Just(p),
                prop::collection::vec(-0.6..0.6f64, n),
                prop::collection::vec(0.0..TAU, n),
            )
        })
}

/// The exact `p = ∞` displacement per period (interval sums over the lower envelope).
fn delta_grip(length: f64, mean: &[f64], amp: &[f64], phase: &[f64]) -> f64 {
    let h = Harmonics::with_mean(mean.to_vec(), amp.to_vec(), phase.to_vec(), 1.0).unwrap();
    let c = Crawler::new(amp.len(), length, pmodel(f64::INFINITY), 1.0).unwrap();
    exact_period_displacement(&c, &h, 0.0).unwrap()
}

/// Cases of the `p = ∞` symmetry property: `PERISTALSIS_GRIP_CASES` (default 256; it was run
/// once with 10⁵, recorded in `docs/correctness.md`).
fn grip_cases() -> u32 {
    std::env::var("PERISTALSIS_GRIP_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256)
}

/// Gaits with ties: some segments copy another one's parameters exactly (identical strains
/// share the grip), some have zero amplitude or a mean strain.
fn grip_gait() -> impl Strategy<Value = (f64, Vec<f64>, Vec<f64>, Vec<f64>)> {
    (2usize..12, 0.1..2.0f64)
        .prop_flat_map(|(n, length)| {
            (
                Just(length),
                prop::collection::vec(prop_oneof![Just(0.0), -0.1..0.1f64], n),
                prop::collection::vec(prop_oneof![Just(0.0), -0.5..0.5f64], n),
                prop::collection::vec(0.0..TAU, n),
                prop::collection::vec(0..n, n),
            )
        })
        .prop_map(|(length, mut mean, mut amp, mut phase, copies)| {
            // segment k copies segment copies[k] when copies[k] < k/2 (about a quarter of them)
            for k in 0..amp.len() {
                let j = copies[k];
                if 2 * j < k {
                    mean[k] = mean[j];
                    amp[k] = amp[j];
                    phase[k] = phase[j];
                }
            }
            (length, mean, amp, phase)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: grip_cases(), ..ProptestConfig::default() })]

    /// Mirror and time reversal at `p = ∞`, to 1e-12 of `L Σ_n (|m_n| + |a_n|)`: the exact
    /// interval sums of three different envelopes must agree to rounding.
    #[test]
    fn mirror_and_time_reversal_at_perfect_grip((length, mean, amp, phase) in grip_gait()) {
        let d = delta_grip(length, &mean, &amp, &phase);
        let scale = length * mean.iter().zip(&amp).map(|(m, a)| m.abs() + a.abs()).sum::<f64>();
        let tol = 1e-12 * scale.max(1e-300);
        let rev = |v: &[f64]| v.iter().rev().copied().collect::<Vec<f64>>();
        let mirrored = delta_grip(length, &rev(&mean), &rev(&amp), &rev(&phase));
        prop_assert!((mirrored + d).abs() <= tol, "mirror: {} vs {}", mirrored, -d);
        let phase_r: Vec<f64> = phase.iter().map(|f| PI - f).collect();
        let reversed = delta_grip(length, &mean, &amp, &phase_r);
        prop_assert!((reversed + d).abs() <= tol, "time reversal: {} vs {}", reversed, -d);
        let both = delta_grip(length, &rev(&mean), &rev(&amp), &rev(&phase_r));
        prop_assert!((both - d).abs() <= tol, "mirror + reversal: {} vs {}", both, d);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn mirror_and_time_reversal((n, p, amp, phase) in gait()) {
        let d = delta(n, p, &amp, &phase);
        let scale = amp.iter().map(|a| a.abs()).sum::<f64>() * 0.8;
        let tol = 1e-9 * scale.max(1e-12);
        let amp_m: Vec<f64> = amp.iter().rev().copied().collect();
        let phase_m: Vec<f64> = phase.iter().rev().copied().collect();
        let mirrored = delta(n, p, &amp_m, &phase_m);
        prop_assert!((mirrored + d).abs() <= tol, "mirror: {} vs {}", mirrored, -d);
        // ε(−t): a sin(−ωt + φ) = a sin(ωt + π − φ)
        let phase_r: Vec<f64> = phase.iter().map(|f| PI - f).collect();
        let reversed = delta(n, p, &amp, &phase_r);
        prop_assert!((reversed + d).abs() <= tol, "time reversal: {} vs {}", reversed, -d);
        let phase_mr: Vec<f64> = phase_m.iter().map(|f| PI - f).collect();
        let both = delta(n, p, &amp_m, &phase_mr);
        prop_assert!((both - d).abs() <= tol, "mirror + reversal: {} vs {}", both, d);
    }

    #[test]
    fn neutral_friction_never_moves((n, _p, amp, phase) in gait()) {
        let d = delta(n, 1.0, &amp, &phase);
        prop_assert!(d.abs() <= 1e-13 * amp.iter().map(|a| a.abs()).sum::<f64>().max(1e-12));
    }

    /// IPD peristalsis `ρ sin(2πt/T + nΔφ)` with `0 < Δφ < π` is a wave travelling toward the
    /// left end (segment n reaches its crest earlier than segment n − 1). Prograde motion
    /// (p < 1) is to the left, retrograde (p > 1) to the right.
    #[test]
    fn direction_changes_at_p_equal_one(
        n in 3usize..12, rho in 0.02..0.3f64, dphi in 0.3..(PI - 0.3), p in prop_oneof![0.0..0.9f64, 1.1..50.0f64]
    ) {
        let h = Harmonics::peristalsis(n, rho, dphi, 1.0).unwrap();
        let d = period_displacement(&Crawler::new(n, 1.0, pmodel(p), 1.0).unwrap(), &h, 0.0, 1e-13).unwrap();
        if p < 1.0 {
            prop_assert!(d < 0.0, "p={} prograde expected, got {}", p, d);
        } else {
            prop_assert!(d > 0.0, "p={} retrograde expected, got {}", p, d);
        }
    }
}
