//! The symmetry theorems for heterogeneous bodies (issue 20) as property tests: time reversal
//! flips the displacement per period of every body; reflecting the gait flips it on the
//! mirrored body (`Body::mirrored`), hence on a mirror-symmetric body itself, whose matrices
//! satisfy `KᵀVK = −V`, `KGK = G` and whose optimal gait has mirror-symmetric moduli and phase
//! steps. A heavy head breaks the mirror relation on the body itself (checked by a margin).

use super::hetero_gait::{body, max_abs, problem};
use peristalsis_dynamics::{Body, Crawler, period_displacement};
use peristalsis_kinematics::Harmonics;
use peristalsis_optim::{CostMatrix, body_g_matrix, body_v_matrix, reflect, wrap_angle};
use proptest::prelude::*;
use std::f64::consts::{PI, TAU};

fn rev<T: Copy>(v: &[T]) -> Vec<T> {
    v.iter().rev().copied().collect()
}

/// `Δx₀` per period of the gait `ε_n = a_n sin(2πt + φ_n)` on the body.
fn delta(b: &Body, amp: &[f64], phase: &[f64]) -> f64 {
    let h = Harmonics::new(amp.to_vec(), phase.to_vec(), 1.0).unwrap();
    period_displacement(&Crawler::with_body(b.clone()), &h, 0.0, 1e-13).unwrap()
}

/// A body of `n` segments (lengths, μ, p, passive set) and a gait on it, zero on the passive
/// segments; `symmetric` makes the body its own mirror image (the passive set too).
fn body_and_gait(symmetric: bool) -> impl Strategy<Value = (Body, Vec<f64>, Vec<f64>)> {
    (3usize..9)
        .prop_flat_map(move |n| {
            (
                Just(n),
                prop::collection::vec(0.3..2.0f64, n),
                prop::collection::vec(0.2..4.0f64, n),
                prop::collection::vec(prop_oneof![0.0..0.9f64, 1.1..10.0f64], n),
                0usize..4,
                prop::collection::vec(-0.5..0.5f64, n),
                prop::collection::vec(0.0..TAU, n),
            )
        })
        .prop_map(move |(n, mut l, mut mu, mut p, which, mut amp, phase)| {
            if symmetric {
                for i in n / 2..n {
                    l[i] = l[n - 1 - i];
                    mu[i] = mu[n - 1 - i];
                    p[i] = p[n - 1 - i];
                }
            }
            // no passive segment, both ends, the middle (or segments 2 and N − 1), or the head
            let passive: Vec<usize> = match which {
                0 => vec![],
                1 => vec![1, n],
                2 if n % 2 == 1 => vec![n / 2 + 1],
                2 => vec![2, n - 1],
                _ if symmetric => vec![],
                _ => vec![1],
            };
            for &s in &passive {
                amp[s - 1] = 0.0;
            }
            let b = Body::new(n, l, mu, p, &passive).unwrap();
            (b, amp, phase)
        })
}

fn scale(b: &Body, amp: &[f64]) -> f64 {
    b.lengths()
        .iter()
        .zip(amp)
        .map(|(l, a)| l * a.abs())
        .sum::<f64>()
        .max(1e-12)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Time reversal on every body, the mirror on the mirrored body, both together on the
    /// body; to 1e-9 of `Σ L_n |a_n|` (quadrature at 1e-13, as the homogeneous property test).
    #[test]
    fn time_reversal_and_the_mirrored_body((b, amp, phase) in body_and_gait(false)) {
        let d = delta(&b, &amp, &phase);
        let tol = 1e-9 * scale(&b, &amp);
        let phase_r: Vec<f64> = phase.iter().map(|f| PI - f).collect();
        let reversed = delta(&b, &amp, &phase_r);
        prop_assert!((reversed + d).abs() <= tol, "time reversal: {} vs {}", reversed, -d);
        let m = b.mirrored();
        let mirrored = delta(&m, &rev(&amp), &rev(&phase));
        prop_assert!((mirrored + d).abs() <= tol, "mirror: {} vs {}", mirrored, -d);
        let both = delta(&m, &rev(&amp), &rev(&phase_r));
        prop_assert!((both - d).abs() <= tol, "mirror + reversal: {} vs {}", both, d);
        prop_assert_eq!(m.mirrored(), b);
    }

    /// A mirror-symmetric body is its own mirror image: the reflected gait moves it backward.
    #[test]
    fn mirror_symmetric_bodies_reverse_under_the_reflected_gait((b, amp, phase) in body_and_gait(true)) {
        prop_assert!(b.is_mirror_symmetric());
        let d = delta(&b, &amp, &phase);
        let tol = 1e-9 * scale(&b, &amp);
        let mirrored = delta(&b, &rev(&amp), &rev(&phase));
        prop_assert!((mirrored + d).abs() <= tol, "mirror: {} vs {}", mirrored, -d);
    }

    /// `KᵀVK = −V`, `KGK = G` on the actuated block of a mirror-symmetric body, and the optimal
    /// gait's moduli and phase steps are mirror-symmetric (the eigenvalue is simple: the
    /// tolerance is the eigenvector's, `residual / gap`).
    #[test]
    fn optimal_gaits_of_mirror_symmetric_bodies_are_symmetric((b, _amp, _phase) in body_and_gait(true), w in 0.1..5.0f64) {
        prop_assume!(b.actuated_indices().len() >= 2);
        let v = body_v_matrix(&b).unwrap();
        prop_assume!(max_abs(&v) > 1e-6);
        let g = body_g_matrix(&b, w).unwrap();
        let (kvk, kgk) = (reflect(&v), reflect(&g));
        let (sv, sg) = (max_abs(&v), max_abs(&g));
        let m = v.nrows();
        for i in 0..m {
            for j in 0..m {
                prop_assert!((kvk[(i, j)] + v[(i, j)]).abs() <= 64.0 * f64::EPSILON * sv * m as f64, "KᵀVK = −V");
                prop_assert!((kgk[(i, j)] - g[(i, j)]).abs() <= 64.0 * f64::EPSILON * sg * m as f64, "KGK = G");
            }
        }
        let gait = problem(b.clone(), w, CostMatrix::Zero, CostMatrix::Dissipation, 1.0).solve().unwrap().gait;
        prop_assume!(gait.eigen.relative_gap > 1e-6);
        let tol = 1e-6 / gait.eigen.relative_gap.min(1.0);
        let rho = gait.moduli.iter().copied().fold(0.0, f64::max);
        for i in 0..m {
            prop_assert!((gait.moduli[i] - gait.moduli[m - 1 - i]).abs() <= tol * rho, "moduli: {:?}", gait.moduli);
        }
        for i in 0..m - 1 {
            let d = wrap_angle(gait.phase_steps[i] - gait.phase_steps[m - 2 - i]);
            prop_assert!(d.abs() <= tol, "phase steps: {:?}", gait.phase_steps);
        }
    }

    /// Any body: the mirrored body's optimal gait is the reflected gait (moduli reversed), with
    /// the same eigenvalue.
    #[test]
    fn the_mirrored_bodys_optimal_gait_is_the_reflected_one((b, _amp, _phase) in body_and_gait(false), w in 0.1..5.0f64) {
        prop_assume!(b.actuated_indices().len() >= 2 && max_abs(&body_v_matrix(&b).unwrap()) > 1e-6);
        let g = problem(b.clone(), w, CostMatrix::Zero, CostMatrix::Dissipation, 1.0).solve().unwrap();
        let gm = problem(b.mirrored(), w, CostMatrix::Zero, CostMatrix::Dissipation, 1.0).solve().unwrap();
        prop_assume!(g.gait.eigen.relative_gap > 1e-6);
        let l = g.gait.eigen.lambda;
        prop_assert!((gm.gait.eigen.lambda - l).abs() <= 1e-12 * l, "λ {} vs {}", gm.gait.eigen.lambda, l);
        let tol = 1e-6 / g.gait.eigen.relative_gap.min(1.0);
        let rho = g.moduli.iter().copied().fold(0.0, f64::max);
        let n = b.segments();
        for i in 0..n {
            prop_assert!((gm.moduli[i] - g.moduli[n - 1 - i]).abs() <= tol * rho, "{:?} vs {:?}", gm.moduli, g.moduli);
        }
    }
}

/// The robot: 20 segments with a passive head three times heavier than the others. The
/// mirror relation on the body itself fails by far more than the tolerance that the properties
/// above hold to, while the mirrored body still satisfies it; its optimal gait is not
/// mirror-symmetric on the actuated segments.
#[test]
fn a_heavy_head_breaks_the_mirror_symmetry() {
    let n = 20;
    let mus = [vec![3.0], vec![1.0; n - 1]].concat();
    for passive in [vec![], vec![1]] {
        let b = body(&vec![1.0; n], &mus, &vec![3.0; n], &passive);
        assert!(!b.is_mirror_symmetric());
        // not a wave of equal amplitudes and phase steps: its reflection is its time reversal
        // shifted in time, which flips `Δx₀` on every body
        let mut amp: Vec<f64> = (0..n).map(|k| 0.1 + 0.01 * k as f64).collect();
        for &s in &passive {
            amp[s - 1] = 0.0;
        }
        let phase: Vec<f64> = (0..n)
            .map(|k| 0.6 * k as f64 + 0.05 * (k * k) as f64)
            .collect();
        let d = delta(&b, &amp, &phase);
        let tol = 1e-9 * scale(&b, &amp);
        let on_mirror = delta(&b.mirrored(), &rev(&amp), &rev(&phase));
        assert!((on_mirror + d).abs() <= tol, "{on_mirror} vs {}", -d);
        // on the body itself (where the reflected gait is admissible: an actuated head)
        if passive.is_empty() {
            let on_body = delta(&b, &rev(&amp), &rev(&phase));
            assert!(
                (on_body + d).abs() > 1e-3 * d.abs() && (on_body + d).abs() > 1e3 * tol,
                "the heavy head should break the mirror: {on_body} vs {}",
                -d
            );
        }
        let g = problem(
            b.clone(),
            1.0,
            CostMatrix::Zero,
            CostMatrix::Dissipation,
            1.0,
        )
        .solve()
        .unwrap()
        .gait;
        let m = g.moduli.len();
        let rho = g.moduli.iter().copied().fold(0.0, f64::max);
        let asym = (0..m)
            .map(|i| (g.moduli[i] - g.moduli[m - 1 - i]).abs())
            .fold(0.0, f64::max);
        assert!(
            asym > 1e-3 * rho,
            "passive {passive:?}: moduli {:?}",
            g.moduli
        );
    }
}
