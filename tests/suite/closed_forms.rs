//! The numerical continuous crawler (quadrature in X and t, eq. 5) against the closed forms of
//! section 3.1, and the direction of motion on both sides of p = 1.

use peristalsis_dynamics::ContinuousCrawler;
use peristalsis_dynamics::closed_form::{
    smooth_wave_mean_velocity, smooth_wave_x1, square_wave_mean_velocity, square_wave_x1,
};
use peristalsis_friction::PModel;
use peristalsis_kinematics::TravellingWave;
use peristalsis_suite::{pmodel, rel};

const PS: [f64; 9] = [0.0, 0.5, 0.9, 2.0, 3.0, 10.0, 100.0, 1e4, f64::INFINITY];

fn smooth(p: f64) -> ContinuousCrawler {
    ContinuousCrawler::new(
        TravellingWave::smooth(0.6, 1.5, 1.0).unwrap(),
        pmodel(p),
        1.0,
    )
    .unwrap()
}

fn square(p: f64) -> ContinuousCrawler {
    ContinuousCrawler::new(
        TravellingWave::square(0.6, 0.5, 1.5, 1.0).unwrap(),
        pmodel(p),
        1.0,
    )
    .unwrap()
}

#[test]
fn smooth_wave_numerical_path_matches_closed_form() {
    for p in PS {
        let traj = smooth(p).trajectory(2.3, 47, 0.0).unwrap();
        let exact = smooth_wave_mean_velocity(0.6, 1.5, pmodel(p)).unwrap();
        assert!(
            rel(traj.mean_velocity, exact, 1e-300) <= 1e-8,
            "p={p}: {} vs {exact}",
            traj.mean_velocity
        );
        for (t, x) in traj.times.iter().zip(&traj.x1) {
            let xe = smooth_wave_x1(0.6, 1.5, 1.0, pmodel(p), *t).unwrap();
            assert!(rel(*x, xe, 0.1) <= 1e-8, "p={p} t={t}: {x} vs {xe}");
        }
    }
}

#[test]
fn square_wave_numerical_path_matches_closed_form() {
    for p in PS {
        let traj = square(p).trajectory(2.3, 53, 0.0).unwrap();
        let exact = square_wave_mean_velocity(0.6, 0.5, 1.5, 1.0, pmodel(p)).unwrap();
        assert!(
            rel(traj.mean_velocity, exact, 1e-300) <= 1e-8,
            "p={p}: {} vs {exact}",
            traj.mean_velocity
        );
        for (t, x) in traj.times.iter().zip(&traj.x1) {
            let xe = square_wave_x1(0.6, 0.5, 1.5, 1.0, pmodel(p), *t).unwrap();
            assert!(rel(*x, xe, 0.1) <= 1e-8, "p={p} t={t}: {x} vs {xe}");
        }
    }
}

#[test]
fn prograde_below_one_retrograde_above_one_still_at_one() {
    for make in [smooth as fn(f64) -> ContinuousCrawler, square] {
        for p in [0.0, 0.3, 0.99] {
            assert!(
                make(p).trajectory(1.0, 3, 0.0).unwrap().mean_velocity > 0.0,
                "p={p} prograde"
            );
        }
        for p in [1.01, 2.0, 50.0, f64::INFINITY] {
            assert!(
                make(p).trajectory(1.0, 3, 0.0).unwrap().mean_velocity < 0.0,
                "p={p} retrograde"
            );
        }
        let still = make(1.0).trajectory(1.0, 3, 0.0).unwrap().mean_velocity;
        assert!(still.abs() < 1e-14, "p=1 moves: {still}");
    }
}

#[test]
fn infinite_p_is_approached_as_p_grows() {
    for make in [smooth as fn(f64) -> ContinuousCrawler, square] {
        let vinf = make(f64::INFINITY)
            .trajectory(1.0, 3, 0.0)
            .unwrap()
            .mean_velocity;
        let mut prev = f64::INFINITY;
        for p in [1e1, 1e2, 1e3, 1e4, 1e6] {
            let v = make(p).trajectory(1.0, 3, 0.0).unwrap().mean_velocity;
            let err = (v - vinf).abs();
            // strictly decreasing until it reaches the rounding level
            assert!(
                err < prev || err <= 4.0 * f64::EPSILON * vinf.abs(),
                "p={p}: error {err} did not decrease"
            );
            prev = err;
        }
        assert!(prev < 1e-5 * vinf.abs(), "p = 1e6 still {prev} away");
    }
}

#[test]
fn weights_stay_finite_near_the_admissibility_limit() {
    // ε₀ = 0.999: 1 + ε reaches 1e−3; with p = 1e6 the weights span e^{6.9·10⁶}
    let c = ContinuousCrawler::new(
        TravellingWave::smooth(0.999, 1.0, 1.0).unwrap(),
        pmodel(1e6),
        1.0,
    )
    .unwrap();
    let v = c.trajectory(1.0, 3, 0.0).unwrap().mean_velocity;
    // The hypergeometric series would need ~10⁹ terms here and says so ...
    assert!(smooth_wave_mean_velocity(0.999, 1.0, pmodel(1e6)).is_err());
    // ... so the reference is Laplace's expansion about the most contracted point θ = π:
    // ⟨ε⟩_w = −ε₀ + (1−ε₀)/(2(p−1)) + O(((1−ε₀)/p)²)   (derived in closed_form's docs)
    let (e0, p) = (0.999, 1e6);
    let laplace = -e0 + (1.0 - e0) / (2.0 * (p - 1.0));
    assert!(
        v.is_finite() && (v - laplace).abs() <= 1e-12,
        "{v} vs {laplace}"
    );
    // and a moderate case is checked against the series itself
    let c = ContinuousCrawler::new(
        TravellingWave::smooth(0.99, 1.0, 1.0).unwrap(),
        pmodel(1e3),
        1.0,
    )
    .unwrap();
    let v = c.trajectory(1.0, 3, 0.0).unwrap().mean_velocity;
    let exact = smooth_wave_mean_velocity(0.99, 1.0, pmodel(1e3)).unwrap();
    assert!(rel(v, exact, 1e-300) <= 1e-8, "{v} vs {exact}");
}

#[test]
fn external_force_enters_through_the_drag() {
    // Newtonian, p = 0: ∫(1+ε) dX = L (the wave has zero mean), so a force F adds F/(μL)
    let (f, mu) = (0.3, 2.0);
    let c = ContinuousCrawler::new(
        TravellingWave::smooth(0.6, 1.5, 1.0).unwrap(),
        PModel::newtonian(),
        mu,
    )
    .unwrap();
    let v = c.trajectory(1.0, 3, f).unwrap().mean_velocity;
    let exact = 0.5 * 0.36 * 1.5 + f / mu;
    assert!(rel(v, exact, 1e-300) < 1e-10);
    let grip = ContinuousCrawler::new(
        TravellingWave::smooth(0.6, 1.5, 1.0).unwrap(),
        PModel::free_slip_perfect_grip(),
        mu,
    )
    .unwrap();
    let v = grip.trajectory(1.0, 3, f).unwrap().mean_velocity;
    assert!(
        rel(v, -0.9, 1e-300) < 1e-10,
        "perfect grip ignores the force: {v}"
    );
}

#[test]
fn time_dependent_force_adds_its_integral_over_the_drag() {
    // p = 0: the drag ∫(1+ε) dX = L is constant, so F(t) = F₀ cos(t) adds F₀ sin(t₁)/(μL)
    let c = ContinuousCrawler::new(
        TravellingWave::smooth(0.6, 1.5, 1.0).unwrap(),
        PModel::newtonian(),
        2.0,
    )
    .unwrap();
    let t1 = 1.3;
    let with = c
        .displacement_under(0.0, t1, &|t: f64| 0.5 * t.cos())
        .unwrap();
    let without = c.displacement(0.0, t1, 0.0).unwrap();
    assert!((with - without - 0.5 * t1.sin() / 2.0).abs() < 1e-12);
}

/// The fuzzer's hang (issue 16 §5): a square wave with ξ = 0.2 at p = inf, sampled at whole
/// wave periods, whose reduced times land a few ulps past 0. Every sample against the closed
/// form of eq. (27), at p = inf and at finite p, to the rounding of the sample times.
#[test]
fn square_wave_sampled_at_whole_periods() {
    for p in [2.0, 100.0, f64::INFINITY] {
        let crawler = ContinuousCrawler::new(
            TravellingWave::square(0.6, 0.2, 1.5, 1.0).unwrap(),
            pmodel(p),
            1.0,
        )
        .unwrap();
        let traj = crawler.trajectory(8.0, 13, 0.0).unwrap();
        for (t, x) in traj.times.iter().zip(&traj.x1) {
            let xe = square_wave_x1(0.6, 0.2, 1.5, 1.0, pmodel(p), *t).unwrap();
            // |ẋ1| ≤ 2δc = 1.8; t is known to an ulp; the sum over 12 periods to 1e-13
            let bound = 1.8 * 4.0 * f64::EPSILON * t + 1e-13 * (1.0 + xe.abs());
            assert!((x - xe).abs() <= bound, "p={p} t={t}: {x} vs {xe}");
        }
    }
}
