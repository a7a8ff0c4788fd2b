//! Fang et al. harmonic gaits (section 4.1): exact gradients against central differences, the
//! linearised objective against the nonlinear one at small amplitude, the reflection symmetry
//! of the optimal phase differences (eq. 47), and the eigen gait beating the Fang optimum.

use peristalsis_optim::FangProblem;
use peristalsis_suite::pmodel;
use proptest::prelude::*;

fn central(f: &dyn Fn(&[f64]) -> f64, x: &[f64], h: f64) -> Vec<f64> {
    (0..x.len())
        .map(|k| {
            let (mut a, mut b) = (x.to_vec(), x.to_vec());
            a[k] += h;
            b[k] -= h;
            (f(&a) - f(&b)) / (2.0 * h)
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    /// Both gradients agree with central differences of their objectives.
    #[test]
    fn gradients_match_central_differences(
        n in 2usize..=16,
        p in prop_oneof![0.0..0.9f64, 1.5..60.0f64],
        a in 0.01..0.4f64,
        l in 0.3..2.0f64,
        seed in 0u64..1000,
    ) {
        let fp = FangProblem::new(n, l, pmodel(p), a, 1.7).unwrap();
        let eta: Vec<f64> = (0..n).map(|i| ((seed as f64 + 1.3) * (i as f64 + 0.7)).sin() * 3.0).collect();
        let lin = fp.linear_gradient(&eta);
        let lin_fd = central(&|x| fp.linear_speed(x), &eta, 1e-5);
        let scale = lin.iter().map(|x| x.abs()).fold(1e-300, f64::max);
        for k in 0..n {
            prop_assert!((lin[k] - lin_fd[k]).abs() <= 1e-7 * scale, "linear k={}: {} vs {}", k, lin[k], lin_fd[k]);
        }
        let (_, g) = fp.speed_and_gradient(&eta).unwrap();
        let fd = central(&|x| fp.speed_and_gradient(x).unwrap().0, &eta, 1e-5);
        let scale = g.iter().map(|x| x.abs()).fold(1e-300, f64::max);
        for k in 0..n {
            prop_assert!((g[k] - fd[k]).abs() <= 1e-6 * scale, "nonlinear k={}: {} vs {}", k, g[k], fd[k]);
        }
    }
}

#[test]
fn nonlinear_speed_is_the_dynamics_crates_and_tends_to_the_linearised_one() {
    let eta: Vec<f64> = (0..12)
        .map(|i| 0.4 * i as f64 + 0.1 * (i as f64).sin())
        .collect();
    let mut prev = f64::INFINITY;
    for a in [0.04, 0.02, 0.01, 0.005] {
        let fp = FangProblem::new(12, 1.0, pmodel(30.0), a, 2.0).unwrap();
        let (s, _) = fp.speed_and_gradient(&eta).unwrap();
        // the hand-written objective is the dynamics crate's body velocity, quadrature for quadrature
        let via = fp.speed_of(&[a; 12], &eta, fp.nodes).unwrap();
        assert!((s - via).abs() <= 1e-12 * via.abs(), "{s} vs {via}");
        let rel = (s - fp.linear_speed(&eta)).abs() / s.abs();
        // the cubic term of the expansion: relative error O(a)
        assert!(rel < 0.6 * prev, "a = {a}: {rel:.3e} after {prev:.3e}");
        prev = rel;
    }
    assert!(prev < 1e-2);
}

#[test]
fn optimum_is_reflection_symmetric_and_the_eigen_gait_beats_it() {
    for (n, p) in [(10usize, 0.0), (25, 100.0)] {
        let fp =
            FangProblem::new(n, 1.0, pmodel(p), 2f64.powi(-10), std::f64::consts::TAU).unwrap();
        let c = fp.compare(6, 7).unwrap();
        assert!(c.best.speed > 0.0);
        assert!(
            c.starts_at_best == 6,
            "N={n}: only {} of 6 starts at the best",
            c.starts_at_best
        );
        assert!(
            c.symmetry_error <= 1e-9,
            "N={n}: |p_n − p_(N−n)| = {}",
            c.symmetry_error
        );
        assert!(
            c.best.relative_gradient <= 1e-7,
            "N={n}: gradient {}",
            c.best.relative_gradient
        );
        assert!(c.quadrature_check <= 1e-12, "N={n}: {}", c.quadrature_check);
        // same cost: Σ ρ_n² = N a²
        let s2: f64 = c.eigen_moduli.iter().map(|r| r * r).sum();
        assert!((s2 - n as f64 * 2f64.powi(-20)).abs() <= 1e-12 * s2);
        // eq. (48): the eigen gait is optimal among all gaits of that cost, Fang's included
        assert!(c.eigen_linear_speed >= c.best.linear_speed * (1.0 - 1e-12));
        assert!(
            c.eigen_speed > c.best.speed,
            "N={n}: {} vs {}",
            c.eigen_speed,
            c.best.speed
        );
        let (lin, _) = (fp.linear_speed(&c.best.phases), ());
        assert!((lin - c.best.linear_speed).abs() <= 1e-6 * lin.abs());
    }
}
