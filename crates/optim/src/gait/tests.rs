//! Unit tests of the small-deformation gait: the kernels' bits and the IPD regression.

use super::arrays::{atan2_branchless, wrap_difference};
use super::ipd::{lane_max, regression_sums, relative_errors};
use super::*;

/// The distance in units in the last place between two finite doubles of one sign.
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    assert_eq!(
        a.is_sign_negative(),
        b.is_sign_negative(),
        "{a:e} against {b:e}"
    );
    (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
}

/// `atan2_branchless` against the correctly rounded `f64::atan2` (glibc's is within one
/// ulp): pseudo-random points of every quadrant and scale, and the hard places (the axes,
/// the diagonals, the reduction point `tan(π/8)`, tiny and huge ratios, signed zeros).
#[test]
fn branchless_atan2_is_within_two_ulps() {
    let mut next = crate::uniform(0x9e37_79b9_7f4a_7c15);
    let mut points = vec![
        (0.0, 1.0),
        (-0.0, 1.0),
        (0.0, -1.0),
        (-0.0, -1.0),
        (1.0, 0.0),
        (-1.0, 0.0),
        (1.0, 1.0),
        (-1.0, -1.0),
        (1e-300, 1.0),
        (1.0, 1e-300),
        (0.414_213_562_373_095_03, 1.0),
        (0.414_213_562_373_095_1, 1.0),
        (1.0, 0.414_213_562_373_095_03),
    ];
    for _ in 0..200_000 {
        let scale = 10f64.powf(40.0 * next() - 20.0);
        let (y, x) = (2.0 * next() - 1.0, 2.0 * next() - 1.0);
        points.push((y * scale, x * scale));
        // near the diagonals and the reduction point
        let t = 0.414_213_562_373_095 * (1.0 + 1e-6 * (next() - 0.5));
        points.push((t * x, x));
        points.push((x, x * (1.0 + 1e-9 * (next() - 0.5))));
    }
    let mut worst = 0;
    for (y, x) in points {
        let (got, want) = (atan2_branchless(y, x), y.atan2(x));
        let d = ulps(got, want);
        worst = worst.max(d);
        assert!(
            d <= 2,
            "atan2({y:e}, {x:e}) = {got:e}, want {want:e} ({d} ulps)"
        );
    }
    eprintln!("branchless atan2: worst {worst} ulps");
}

/// Auto and every kernel the CPU runs ([`crate::kernel`]).
fn dispatches() -> Vec<Dispatch> {
    let mut d = vec![Dispatch::auto()];
    d.extend(
        crate::Kernel::supported()
            .into_iter()
            .map(|k| Dispatch::forced(k, "test").unwrap()),
    );
    d
}

/// The dispatched, blocked phase loop gives the bits of the baseline formulas, the steps
/// and the regression's sums included, at lengths around its block size (512) and the
/// lanes (8): one segment, within a block, on a block boundary and past it; with auto and
/// every kernel the CPU runs.
#[test]
fn phases_are_the_same_bits_on_every_path() {
    let alpha = 0.73;
    for (n, d) in [1usize, 2, 7, 8, 9, 511, 512, 513, 1037, 1536, 1537, 1545]
        .into_iter()
        .flat_map(|n| dispatches().into_iter().map(move |d| (n, d)))
    {
        let e: Vec<c64> = (0..n)
            .map(|j| c64::from_polar(1.0 + 0.1 * (j as f64).sin(), 0.37 * j as f64))
            .collect();
        let GaitArrays {
            amplitudes: amp,
            moduli: modulus,
            phases: phase,
            steps,
            sums,
        } = amplitudes_moduli_phases(&e, alpha, d);
        // the pass's regression sums are those of the separate function, to the bit
        let want = regression_sums(&modulus, &steps);
        assert_eq!(
            [sums.0, sums.1, sums.2].map(f64::to_bits),
            [want.0, want.1, want.2].map(f64::to_bits),
            "N = {n}"
        );
        assert_eq!((amp.len(), modulus.len(), phase.len()), (n, n, n));
        assert_eq!(steps.len(), n - 1);
        let r = (e[0].conj() * alpha).conj();
        for (j, z) in e.iter().enumerate() {
            let a = z.conj() * alpha;
            let v = a * r;
            assert_eq!(
                (amp[j].re.to_bits(), amp[j].im.to_bits()),
                (a.re.to_bits(), a.im.to_bits())
            );
            assert_eq!(
                modulus[j].to_bits(),
                (a.re * a.re + a.im * a.im).sqrt().to_bits()
            );
            assert_eq!(
                phase[j].to_bits(),
                atan2_branchless(v.im, v.re).to_bits(),
                "{j}"
            );
        }
        for (j, w) in phase.windows(2).enumerate() {
            assert_eq!(
                steps[j].to_bits(),
                wrap_difference(w[1] - w[0]).to_bits(),
                "N = {n}, step {j}"
            );
        }
    }
    for d in dispatches() {
        assert_eq!(amplitudes_moduli_phases(&[], alpha, d).amplitudes.len(), 0);
    }
}

/// The dispatched relative errors give the bits of the formula `|a_n u − hi[m] lo[l]|/ρ_n`
/// (`n + 1 = m b + l`) evaluated here segment by segment with its own divisions, with auto
/// and every kernel the CPU runs.
#[test]
fn relative_errors_are_the_same_bits_on_every_path() {
    for (n, d) in [1usize, 2, 3, 15, 16, 17, 1000, 4097]
        .into_iter()
        .flat_map(|n| dispatches().into_iter().map(move |d| (n, d)))
    {
        let b = ((n + 1) as f64).sqrt().ceil() as usize;
        let a: Vec<c64> = (0..n)
            .map(|j| c64::from_polar(1.0 + 0.3 * (j as f64).cos(), 0.41 * j as f64))
            .collect();
        let rho: Vec<f64> = a.iter().map(|z| z.norm()).collect();
        let lo: Vec<c64> = (0..b)
            .map(|l| c64::from_polar(1.0, 0.4 * l as f64))
            .collect();
        let hi: Vec<c64> = (0..=n / b)
            .map(|m| c64::from_polar(1.1, 0.4 * (m * b) as f64 + 0.2))
            .collect();
        let u = c64::from_polar(1.0, -0.3);
        let got = relative_errors(&a, &rho, u, (&lo, &hi, b), d);
        assert_eq!(got.len(), n);
        assert_eq!(
            lane_max(&got).to_bits(),
            got.iter().copied().fold(0.0, f64::max).to_bits()
        );
        for i in 0..n {
            let j = i + 1;
            let d = a[i] * u - hi[j / b] * lo[j % b];
            let want = (d.re * d.re + d.im * d.im).sqrt() / rho[i].max(f64::MIN_POSITIVE);
            assert_eq!(got[i].to_bits(), want.to_bits(), "N = {n}, segment {j}");
        }
    }
}

/// The regression's step-weighted sums against the definition: the phases unwrapped one
/// step at a time, then `Σ ϑ_j` and `Σ (j − j̄) ϑ_j` in exact rational arithmetic (integer
/// steps, so every partial sum is an exact integer or half-integer in f64), at lengths
/// around the lane count.
#[test]
fn regression_sums_match_the_unwrapped_phases() {
    for n in [1usize, 2, 7, 8, 9, 16, 17, 1001] {
        let moduli: Vec<f64> = (0..n).map(|j| (j % 5) as f64 + 1.0).collect();
        let steps: Vec<f64> = (1..n).map(|m| ((m * 7) % 11) as f64 - 5.0).collect();
        let (r, t, x) = regression_sums(&moduli, &steps);
        let mut theta = vec![0.0f64; n];
        for j in 1..n {
            theta[j] = theta[j - 1] + steps[j - 1];
        }
        let jm = 0.5 * (n as f64 + 1.0);
        let want_t: f64 = theta.iter().sum();
        let want_x: f64 = (0..n).map(|j| (j as f64 + 1.0 - jm) * theta[j]).sum();
        assert_eq!(r, moduli.iter().sum::<f64>(), "N = {n}");
        assert_eq!(t, want_t, "N = {n}");
        assert_eq!(x, want_x, "N = {n}");
    }
}
