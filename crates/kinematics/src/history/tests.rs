//! Unit tests of the strain histories.

use super::tabulated::{power_of_two, quadratic_roots};
use super::*;
use std::f64::consts::TAU;

fn fd_rate(h: &dyn StrainHistory, t: f64) -> Vec<f64> {
    let n = h.segments();
    let d = 1e-6 * h.period();
    let (mut a, mut b, mut r) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    h.eval(t + d, &mut a, &mut r);
    h.eval(t - d, &mut b, &mut r);
    a.iter().zip(&b).map(|(x, y)| (x - y) / (2.0 * d)).collect()
}

#[test]
fn harmonic_rates_match_finite_differences() {
    let h = Harmonics::with_mean(vec![0.1, -0.2], vec![0.3, -0.25], vec![0.4, 2.0], 1.7).unwrap();
    let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
    for t in [0.0, 0.3, 1.1, 5.9] {
        h.eval(t, &mut e, &mut r);
        let fd = fd_rate(&h, t);
        for i in 0..2 {
            assert!((r[i] - fd[i]).abs() < 1e-7, "t={t}");
            let direct = h.means()[i] + h.amplitudes()[i] * (TAU * t / 1.7 + h.phases()[i]).sin();
            assert!((e[i] - direct).abs() < 1e-14);
        }
    }
}

/// Fuzz finding (strain_csv): samples 3.3·10⁴⁴ and 0.1 one interval apart; the linear piece
/// formed `ya + s (τ − ta)` and gave 0 near the second sample, below both samples and below
/// the reported minimum. The linear interpolant (the cubic one needs three samples) stays
/// at or above the minimum it reports and hits the samples.
#[test]
fn interpolants_stay_above_their_minimum_next_to_a_huge_sample() {
    let times = vec![12e-3, 33333335.0];
    // the fuzzer's value, 46 digits (3.33e44 itself happens to round the other way)
    let huge: f64 = "0333333333333333333333333333333333333333333333"
        .parse()
        .unwrap();
    let rows = vec![vec![-0.5, huge], vec![0.3, 0.1]];
    // the period of a log: one spacing past the last row (the closing piece runs from
    // 0.1 back to 3.33e44)
    let period = 2.0 * (times[1] - times[0]);
    {
        let interp = Interpolation::Linear;
        let tab = Tabulated::new(times.clone(), rows.clone(), period, interp).unwrap();
        let minima = tab.minima();
        let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
        // approach both samples of both pieces, where the cancellation was: the times
        // the fuzz harness asked (t0 − (i + ½)·T wraps to a hair below the second sample)
        // and times one to 64 units in the last place from each sample
        let ulp = 2f64.powi(-27);
        let ts = (0..8)
            .map(|i| times[0] - period * (i as f64 + 0.5))
            .chain((1..=64).flat_map(|k| {
                let d = k as f64 * ulp;
                [
                    times[0] + d,
                    times[1] - d,
                    times[1] + d,
                    times[0] + period - d,
                ]
            }));
        for t in ts {
            tab.eval(t, &mut e, &mut r);
            for (i, m) in minima.iter().enumerate() {
                assert!(
                    e[i] >= m.value - 1e-9 * (1.0 + e[i].abs()),
                    "{interp:?}, t = {t}: segment {i}: {} below the minimum {}",
                    e[i],
                    m.value
                );
            }
        }
        tab.eval(times[0], &mut e, &mut r);
        assert_eq!(e, vec![-0.5, huge]);
        tab.eval(times[1], &mut e, &mut r);
        assert_eq!(e, vec![0.3, 0.1]);
    }
}

#[test]
fn harmonic_minimum_is_exact() {
    let h = Harmonics::with_mean(vec![0.1, -0.2], vec![0.3, -0.25], vec![0.4, 2.0], 1.7).unwrap();
    let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
    for (i, m) in h.minima().iter().enumerate() {
        h.eval(m.time, &mut e, &mut r);
        assert!((e[i] - m.value).abs() < 1e-14);
        assert!((m.value - (h.means()[i] - h.amplitudes()[i].abs())).abs() < 1e-15);
    }
}

#[test]
fn inadmissible_history_names_segment_and_time() {
    let h = Harmonics::new(vec![0.5, 1.2, 0.1], vec![0.0, 1.0, 2.0], 2.0).unwrap();
    match check_admissible(&h) {
        Err(KinematicsError::Inadmissible {
            segment,
            time,
            strain,
        }) => {
            assert_eq!(segment, 2);
            assert!((strain + 1.2).abs() < 1e-15);
            let (mut e, mut r) = (vec![0.0; 3], vec![0.0; 3]);
            h.eval(time, &mut e, &mut r);
            assert!((e[1] + 1.2).abs() < 1e-12);
        }
        other => panic!("expected inadmissible, got {other:?}"),
    }
}

#[test]
fn fourier_matches_direct_sum_and_finds_minimum() {
    let f = Fourier::new(
        vec![0.05],
        vec![vec![0.2, 0.0, 0.1]],
        vec![vec![0.1, -0.15, 0.0]],
        0.8,
    )
    .unwrap();
    let (mut e, mut r) = ([0.0], [0.0]);
    let direct = |t: f64| {
        let w = TAU / 0.8;
        0.05 + 0.2 * (w * t).cos() + 0.1 * (w * t).sin() - 0.15 * (2.0 * w * t).sin()
            + 0.1 * (3.0 * w * t).cos()
    };
    for t in [0.0, 0.11, 0.5, 3.3] {
        f.eval(t, &mut e, &mut r);
        assert!((e[0] - direct(t)).abs() < 1e-14);
        assert!((r[0] - fd_rate(&f, t)[0]).abs() < 1e-7);
    }
    let m = f.minima()[0];
    let brute = (0..200_000)
        .map(|j| direct(j as f64 * 0.8 / 200_000.0))
        .fold(f64::INFINITY, f64::min);
    assert!(m.value <= brute + 1e-15 && m.value > brute - 1e-9);
}

#[test]
fn spline_reproduces_a_sampled_harmonic() {
    let period = 2.0;
    let m = 400;
    let times: Vec<f64> = (0..m).map(|j| j as f64 * period / m as f64).collect();
    let rows: Vec<Vec<f64>> = times
        .iter()
        .map(|t| vec![0.3 * (TAU * t / period).sin()])
        .collect();
    let tab = Tabulated::new(times, rows, period, Interpolation::CubicSpline).unwrap();
    let (mut e, mut r) = ([0.0], [0.0]);
    for t in [0.0123, 0.77, 1.999, 2.5] {
        tab.eval(t, &mut e, &mut r);
        assert!((e[0] - 0.3 * (TAU * t / period).sin()).abs() < 1e-9);
        assert!((r[0] - 0.3 * TAU / period * (TAU * t / period).cos()).abs() < 1e-6);
    }
    let min = tab.minima()[0];
    assert!((min.value + 0.3).abs() < 1e-9 && (min.time - 1.5).abs() < 1e-4);
}

/// Every reported crossing is a zero of `ε_i − ε_j` with the stated direction, and the
/// count matches a fine sampling of the sign.
fn check_crossings(h: &dyn StrainHistory, i: usize, j: usize, expect: usize) {
    let n = h.segments();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut d = |t: f64| {
        h.eval(t, &mut e, &mut r);
        e[i] - e[j]
    };
    let list = match h.crossings(i, j) {
        Crossings::At(list) => list,
        other => panic!("expected crossings, got {other:?}"),
    };
    assert_eq!(list.len(), expect, "{list:?}");
    let eps = 1e-7 * h.period();
    for c in &list {
        assert!(d(c.time).abs() < 1e-13, "{c:?}: d = {}", d(c.time));
        assert_eq!(d(c.time - eps) > 0.0, c.falling, "{c:?}");
        assert_eq!(d(c.time + eps) < 0.0, c.falling, "{c:?}");
    }
    let m = 100_000;
    let changes = (0..m)
        .filter(|&k| {
            let t = k as f64 * h.period() / m as f64;
            (d(t) >= 0.0) != (d(t + h.period() / m as f64) >= 0.0)
        })
        .count();
    assert_eq!(changes, expect);
}

#[test]
fn harmonic_crossings_are_closed_form_zeros() {
    let h = Harmonics::with_mean(
        vec![0.1, -0.05, 0.1],
        vec![0.3, -0.25, 0.3],
        vec![0.4, 2.0, 0.4 + 6.0 * TAU],
        1.7,
    )
    .unwrap();
    check_crossings(&h, 0, 1, 2);
    check_crossings(&h, 1, 2, 2);
    // the same harmonic with its phase 6 turns on: identical to rounding
    assert_eq!(h.crossings(0, 2), Crossings::Identical);
    // |Δm| ≥ C: never crossing
    let far = Harmonics::with_mean(vec![0.0, 0.5], vec![0.1, 0.1], vec![0.0, 1.0], 1.0).unwrap();
    assert_eq!(far.crossings(0, 1), Crossings::Never { positive: false });
}

#[test]
fn fourier_and_table_crossings_are_zeros_found_by_sampling() {
    let f = Fourier::new(
        vec![0.0, 0.02],
        vec![vec![0.2, 0.0, 0.1], vec![0.1, 0.05, 0.0]],
        vec![vec![0.1, -0.15, 0.0], vec![0.0, 0.1, -0.1]],
        0.8,
    )
    .unwrap();
    let n = match f.crossings(0, 1) {
        Crossings::At(l) => l.len(),
        other => panic!("{other:?}"),
    };
    assert!(n >= 2);
    check_crossings(&f, 0, 1, n);
    let times: Vec<f64> = (0..40).map(|j| 0.1 + j as f64 * 0.02).collect();
    let (mut e, mut r) = (vec![0.0; 2], vec![0.0; 2]);
    let rows: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| {
            f.eval(t, &mut e, &mut r);
            e.clone()
        })
        .collect();
    for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
        let tab = Tabulated::new(times.clone(), rows.clone(), 0.8, interp).unwrap();
        let n = match tab.crossings(0, 1) {
            Crossings::At(l) => l.len(),
            other => panic!("{other:?}"),
        };
        check_crossings(&tab, 0, 1, n);
    }
}

#[test]
fn table_errors_name_rows() {
    let t = vec![0.0, 0.5, 0.4];
    let rows = vec![vec![0.0], vec![0.1], vec![0.2]];
    assert!(matches!(
        Tabulated::new(t, rows, 1.0, Interpolation::Linear),
        Err(KinematicsError::BadTable { row: 2, .. })
    ));
    let t = vec![0.0, 0.5, 1.0];
    let rows = vec![vec![0.0], vec![0.1], vec![0.2]];
    assert!(matches!(
        Tabulated::new(t, rows, 1.0, Interpolation::Linear),
        Err(KinematicsError::BadTable { row: 2, .. })
    ));
}

/// Fuzz finding (`strain_csv`, FUZZING.md): strains near 1e307 sampled 0.05 apart made the
/// slopes and the spline's second derivatives infinite, and `eval` returned NaN.
#[test]
fn tables_whose_interpolant_overflows_are_refused() {
    let times: Vec<f64> = (0..6).map(|j| j as f64 * 0.05).collect();
    let mut rows = vec![vec![0.1, -0.2]; 6];
    rows[3][1] = 2.1e307;
    for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
        match Tabulated::new(times.clone(), rows.clone(), 0.3, interp) {
            Err(KinematicsError::BadTable { row, reason }) => {
                assert_eq!(row, 2, "{interp:?}: {reason}");
                assert!(
                    reason.contains("eps_2") && reason.contains("overflows"),
                    "{reason}"
                );
            }
            other => panic!("{interp:?}: expected BadTable, got {other:?}"),
        }
    }
    // samples a subnormal time apart: y/h overflows
    let r = Tabulated::new(
        vec![0.0, 1e-310, 0.5],
        vec![vec![0.5], vec![0.4], vec![0.1]],
        1.0,
        Interpolation::Linear,
    );
    assert!(
        matches!(r, Err(KinematicsError::BadTable { row: 0, .. })),
        "{r:?}"
    );
}

/// A log sampled over [0, 0.75] with a period of 1e290: the last interval's cubic overflows
/// by the length of the interval, not by the strains; the message says so (it blamed samples
/// "this close in time"), and linear interpolation of the same log is accepted.
#[test]
fn a_long_interval_is_named_as_the_overflow_s_cause() {
    let times = vec![0.0, 0.25, 0.5, 0.75];
    let rows = vec![vec![0.0], vec![0.1], vec![0.0], vec![-0.1]];
    match Tabulated::new(
        times.clone(),
        rows.clone(),
        1e290,
        Interpolation::CubicSpline,
    ) {
        Err(KinematicsError::BadTable { reason, .. }) => {
            assert!(
                reason.contains("interval of length 1e290") && !reason.contains("this close"),
                "{reason}"
            );
        }
        other => panic!("expected BadTable, got {other:?}"),
    }
    assert!(Tabulated::new(times, rows, 1e290, Interpolation::Linear).is_ok());
}

/// Seen while fixing the overflow above (not a fuzzer input): distinct times can round to
/// one relative time when t0 is large and negative (here 0.5 and 0.75 both become 1e16 after `t − t0`), an interval of
/// length zero and a division by it.
#[test]
fn times_that_round_together_are_refused() {
    let r = Tabulated::new(
        vec![-1e16, 0.5, 0.75],
        vec![vec![0.1], vec![0.2], vec![0.3]],
        2e16,
        Interpolation::Linear,
    );
    match r {
        Err(KinematicsError::BadTable { row: 2, reason }) => {
            assert!(reason.contains("rounds to zero"), "{reason}")
        }
        other => panic!("expected BadTable at row 2, got {other:?}"),
    }
}

/// Large strains far from the overflow threshold are still accepted and evaluate finite.
#[test]
fn large_but_finite_tables_are_accepted() {
    let times = vec![0.0, 1.0, 2.0, 3.0];
    let rows = vec![vec![1e300], vec![-1e300], vec![5e299], vec![0.0]];
    for interp in [Interpolation::Linear, Interpolation::CubicSpline] {
        let tab = Tabulated::new(times.clone(), rows.clone(), 4.0, interp).unwrap();
        let (mut e, mut r) = ([0.0], [0.0]);
        for t in [0.0, 0.3, 1.5, 2.9, 3.7] {
            tab.eval(t, &mut e, &mut r);
            assert!(e[0].is_finite() && r[0].is_finite(), "{interp:?} t = {t}");
        }
        assert!(tab.minima()[0].value.is_finite());
    }
}

/// Fuzz finding (`strain_csv`, fuzz/regressions/strain_csv/): with a strain of 1e154 the
/// spline's stationary-point quadratic overflowed (`b² = ∞`), its roots were lost and the
/// reported minimum was a sample, −2, where the spline dips to about −2e153.
#[test]
fn spline_minima_of_large_strains_are_the_spline_minima() {
    let times = vec![1.1, 2.0, 3.0];
    let rows = vec![vec![0.0], vec![-2.0], vec![1e154]];
    for period in [2.85, 4.0] {
        let tab = Tabulated::new(
            times.clone(),
            rows.clone(),
            period,
            Interpolation::CubicSpline,
        )
        .unwrap();
        let m = tab.minima()[0];
        let (mut e, mut r) = ([0.0], [0.0]);
        let mut lowest = f64::INFINITY;
        for j in 0..20_000 {
            tab.eval(1.1 + period * j as f64 / 20_000.0, &mut e, &mut r);
            lowest = lowest.min(e[0]);
        }
        // the dense samples cannot go below the minimum (beyond rounding at this scale), and
        // they come within the curvature of one sampling step of it
        let scale = 1e154;
        assert!(
            m.value <= lowest + 1e-12 * scale,
            "T = {period}: {m:?} vs {lowest}"
        );
        assert!(
            m.value >= lowest - 1e-6 * scale,
            "T = {period}: {m:?} vs {lowest}"
        );
        tab.eval(m.time, &mut e, &mut r);
        assert!(
            (e[0] - m.value).abs() <= 1e-12 * scale,
            "{m:?}: ε = {}",
            e[0]
        );
    }
}

/// Fuzz finding (`strain_csv`, fuzz/regressions/strain_csv/): one interval of 1.8e7 s
/// among intervals of 0.05 s; the spline dips to −3.10e6 inside it, but its stationary
/// point was lost (the quadratic's `a` was below 1e-14 of its other coefficients and was
/// dropped, while `a x²` at x ~ 7e6 is a third of `c`) and the minimum reported −2.96e6.
#[test]
fn spline_minima_on_a_long_interval_are_the_spline_minima() {
    let times = vec![1.75, 1.8, 1.85, 1.9, 17950000.0];
    let rows: Vec<Vec<f64>> = [0.226777, 0.194499, 0.153948, 0.106644, 0.054559]
        .iter()
        .map(|&y| vec![y])
        .collect();
    let period = (times[4] - times[0]) * 5.0 / 4.0;
    let tab = Tabulated::new(times, rows, period, Interpolation::CubicSpline).unwrap();
    let m = tab.minima()[0];
    let (mut e, mut r) = ([0.0], [0.0]);
    let mut lowest = f64::INFINITY;
    for j in 0..200_000 {
        tab.eval(1.75 + period * j as f64 / 200_000.0, &mut e, &mut r);
        lowest = lowest.min(e[0]);
    }
    // dense samples cannot go below the minimum; within one sampling step (112 s) of it
    // the curvature (|M| ≤ 2e-7 on that interval) adds less than 1e-3
    assert!(m.value <= lowest + 1e-9 * lowest.abs(), "{m:?} vs {lowest}");
    assert!(m.value >= lowest - 1e-3, "{m:?} vs {lowest}");
    assert!(m.value < -3.0e6, "{m:?}");
}

#[test]
fn quadratic_roots_are_scale_free() {
    // roots 2 and −3 of (x − 2)(x + 3) = x² + x − 6, at every scale of the coefficients
    for e in [-1000, -300, -100, 0, 100, 300, 1000] {
        let k = 2f64.powi(e);
        let mut r = quadratic_roots(k, k, -6.0 * k);
        r.sort_by(f64::total_cmp);
        assert_eq!(r, vec![-3.0, 2.0], "scale 2^{e}");
    }
    assert_eq!(power_of_two(0), 1.0);
    assert_eq!(power_of_two(-1022), f64::MIN_POSITIVE);
    assert_eq!(power_of_two(1023), 2f64.powi(1023));
}

#[test]
fn linear_table_closing_row_and_breakpoints() {
    let t = vec![0.0, 0.25, 0.5, 1.0];
    let rows = vec![vec![0.0], vec![0.2], vec![-0.1], vec![0.0]];
    let tab = Tabulated::new(t, rows, 1.0, Interpolation::Linear).unwrap();
    assert_eq!(tab.breakpoints(), vec![0.0, 0.25, 0.5]);
    let (mut e, mut r) = ([0.0], [0.0]);
    tab.eval(0.75, &mut e, &mut r);
    assert!((e[0] + 0.05).abs() < 1e-15 && (r[0] - 0.2).abs() < 1e-14);
    tab.eval(1.125, &mut e, &mut r);
    assert!((e[0] - 0.1).abs() < 1e-15);
    assert_eq!(tab.minima()[0].value, -0.1);
}
