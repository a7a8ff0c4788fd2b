//! End-to-end tests of `peristalsis optimize` and `peristalsis load-curve`: the JSON contract,
//! the returned coefficients re-evaluated independently (eq. 11 and the friction power written
//! out here, and through `load-curve --coefficients-json`), scenarios and sweeps, bad input.

mod common;
use common::{fails_with, json, num, root, run};

use serde_json::Value;
use std::f64::consts::TAU;

const BASE: [&str; 12] = [
    "optimize",
    "--segments",
    "6",
    "--length",
    "0.9",
    "--p",
    "20",
    "--w",
    "0.5",
    "--period",
    "1.5",
    "--format",
];

fn optimize(extra: &[&str]) -> Value {
    let mut args: Vec<&str> = BASE.to_vec();
    args.push("json");
    args.extend_from_slice(extra);
    json(&args)
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("a row")
                .iter()
                .map(|x| x.as_f64().expect("a number"))
                .collect()
        })
        .collect()
}

/// Δx0 and D of a Fourier gait from eq. (11) and the friction power, written out with plain
/// powers (moderate p only) and a fine trapezoid rule: shares no code with the library.
fn reevaluate(
    cos: &[Vec<f64>],
    sin: &[Vec<f64>],
    l: f64,
    p: f64,
    w: f64,
    t: f64,
    force: f64,
    mu: f64,
) -> (f64, f64) {
    let n = cos.len();
    let m = 8192;
    let om = TAU / t;
    let (mut dx, mut cost) = (0.0, 0.0);
    for j in 0..m {
        let time = t * j as f64 / m as f64;
        let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
        for i in 0..n {
            for (k, (a, b)) in cos[i].iter().zip(&sin[i]).enumerate() {
                let wk = om * (k + 1) as f64;
                e[i] += a * (wk * time).cos() + b * (wk * time).sin();
                r[i] += wk * (b * (wk * time).cos() - a * (wk * time).sin());
            }
        }
        let wts: Vec<f64> = e.iter().map(|x| (1.0 + x).powf(1.0 - p)).collect();
        // force balance: Σ_n w_n ∫_seg (ẋ0 + ṡ) dX = F/μ with ṡ = L Σ_{k<n} ε̇_k + ξ ε̇_n
        let (mut drag, mut thrust, mut left) = (0.0, 0.0, 0.0);
        for i in 0..n {
            drag += wts[i] * l;
            thrust += wts[i] * (l * l * left + 0.5 * l * l * r[i]);
            left += r[i];
        }
        let v = (force / mu - thrust) / drag;
        let v0 = -thrust / drag;
        dx += v;
        // friction power at the force-free velocity, by Simpson on each segment
        let mut left = 0.0;
        for i in 0..n {
            let sub = 16;
            let h = l / sub as f64;
            let mut s = 0.0;
            for q in 0..=sub {
                let xi = q as f64 * h;
                let u = v0 + l * left + xi * r[i];
                let c = if q == 0 || q == sub {
                    1.0
                } else if q % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                s += c * u * u;
            }
            cost += wts[i] * s * h / 3.0 + w * r[i] * r[i];
            left += r[i];
        }
    }
    (dx * t / m as f64, cost * t / m as f64)
}

#[test]
fn json_contract_and_independent_reevaluation() {
    for (k, force) in [("3", "0"), ("2", "-0.4")] {
        let v = optimize(&[
            "--cost",
            "0.3",
            "--harmonics",
            k,
            "--force",
            force,
            "--mu",
            "1.3",
        ]);
        for key in [
            "displacement",
            "cost",
            "eigen_gait_displacement",
            "gain",
            "period",
            "gradient_norm",
            "constraint_residual",
            "quadrature_check",
            "check_displacement",
            "stall_force",
        ] {
            assert!(num(&v, key).is_finite(), "{key}");
        }
        for key in [
            "iterations",
            "starts_agreeing",
            "quadrature_nodes",
            "ipd_harmonic",
        ] {
            assert!(v[key].as_u64().is_some(), "{key} in {v}");
        }
        let kk: usize = k.parse().unwrap();
        let (cos, sin) = (
            matrix(&v["coefficients"]["cos"]),
            matrix(&v["coefficients"]["sin"]),
        );
        assert_eq!(cos.len(), 6);
        assert!(cos.iter().chain(&sin).all(|r| r.len() == kk));
        assert!((num(&v, "cost") - 0.3).abs() <= 1e-12 * 0.3);
        assert!(num(&v, "gain") > 1.0);
        assert!(
            (num(&v, "gain") - num(&v, "displacement") / num(&v, "eigen_gait_displacement")).abs()
                < 1e-14
        );
        assert!(num(&v, "gradient_norm") <= 1e-9 && num(&v, "constraint_residual") <= 1e-12);
        assert!(v["starts_agreeing"].as_u64().unwrap() >= 2);
        let f: f64 = force.parse().unwrap();
        let (dx, cost) = reevaluate(&cos, &sin, 0.9, 20.0, 0.5, 1.5, f, 1.3);
        assert!(
            (dx - num(&v, "displacement")).abs() <= 1e-9 * dx.abs(),
            "Δx0: {dx} vs {}",
            num(&v, "displacement")
        );
        assert!((cost - 0.3).abs() <= 1e-9 * 0.3, "D: {cost}");
        // the eigen gait at the same cost too
        let (ec, es) = (
            matrix(&v["eigen_gait_coefficients"]["cos"]),
            matrix(&v["eigen_gait_coefficients"]["sin"]),
        );
        let (edx, ecost) = reevaluate(&ec, &es, 0.9, 20.0, 0.5, 1.5, f, 1.3);
        assert!((edx - num(&v, "eigen_gait_displacement")).abs() <= 1e-9 * edx.abs());
        assert!((ecost - 0.3).abs() <= 1e-9 * 0.3);
    }
}

#[test]
fn load_curve_of_the_optimum_from_its_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("opt");
    let mut args: Vec<&str> = BASE.to_vec();
    args.extend(["json", "--cost", "0.3", "--harmonics", "2", "--out"]);
    args.push(out.to_str().unwrap());
    let v = json(&args);
    let summary = out.join("summary.json");
    assert!(out.join("coefficients.csv").exists());
    let lc = json(&[
        "load-curve",
        "--coefficients-json",
        summary.to_str().unwrap(),
        "--length",
        "0.9",
        "--p",
        "20",
        "--format",
        "json",
    ]);
    assert!(
        (num(&lc, "free_displacement") - num(&v, "displacement")).abs()
            <= 1e-11 * num(&v, "displacement")
    );
    assert!(
        (num(&lc, "stall_force") - num(&v, "stall_force")).abs()
            <= 1e-9 * num(&v, "stall_force").abs()
    );
    assert!(num(&lc, "linearity_check") <= 1e-12);
    assert_eq!(num(&lc, "period"), 1.5);
    // CSV: force,displacement_per_period, passing through zero at the stall force
    let csv = run(&[
        "load-curve",
        "--coefficients-json",
        summary.to_str().unwrap(),
        "--length",
        "0.9",
        "--p",
        "20",
        "--force-min",
        "-1",
        "--force-max",
        "1",
        "--points",
        "5",
        "--format",
        "csv",
    ]);
    let text = String::from_utf8(csv.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "force,displacement_per_period");
    assert_eq!(lines.len(), 6);
    assert!(lines[1].starts_with("-1.0,") && lines[5].starts_with("1.0,"));
    // the eigen gait of the same file stalls at its own force
    let eig = json(&[
        "load-curve",
        "--coefficients-json",
        summary.to_str().unwrap(),
        "--eigen-gait",
        "--length",
        "0.9",
        "--p",
        "20",
        "--format",
        "json",
    ]);
    assert!(
        (num(&eig, "stall_force") - num(&v, "eigen_gait_stall_force")).abs()
            <= 1e-9 * num(&eig, "stall_force").abs()
    );
}

#[test]
fn scenarios_and_a_sweep_over_the_cost() {
    let v = json(&[
        "run",
        root().join("configs/optimize_n10.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert_eq!(v["command"], "optimize");
    assert!(num(&v, "gain") > 1.5);
    let lc = json(&[
        "run",
        root().join("configs/load_curve.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(num(&lc, "stall_force") < 0.0 && num(&lc, "free_displacement") > 0.0);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    std::fs::write(
        &file,
        "command = \"optimize\"\nsegments = 5\nlength = 1.0\np = 10\nw = 1.0\nharmonics = 2\n\n[grid]\ncost = { logspace = [0.01, 1.0, 3] }\n",
    )
    .unwrap();
    let out = dir.path().join("o");
    let r = run(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header[0], "cost");
    for col in [
        "displacement",
        "eigen_gait_displacement",
        "gain",
        "gradient_norm",
    ] {
        assert!(header.contains(&col), "{col} in {header:?}");
    }
    assert_eq!(csv.lines().count(), 4);
    // an unknown key names the file and line
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "command = \"optimize\"\nsegments = 5\nlength = 1.0\np = 10\nw = 1.0\ncost = 1.0\nharmonic = 2\n",
    )
    .unwrap();
    fails_with(&["run", bad.to_str().unwrap()], &["bad.toml:7", "harmonic"]);
}

#[test]
fn bad_input_fails_clearly() {
    let opt = |extra: &[&str]| {
        let mut a: Vec<&str> = BASE.to_vec();
        a.push("json");
        a.extend_from_slice(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<String>>()
    };
    let check = |extra: &[&str], needles: &[&str]| {
        let a = opt(extra);
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        fails_with(&refs, needles);
    };
    check(
        &["--cost", "1", "--harmonics", "0"],
        &["--harmonics", "K ≥ 1"],
    );
    check(
        &["--cost", "1", "--harmonics", "2", "--margin", "1.5"],
        &["--margin", "0 < margin < 1"],
    );
    check(
        &["--cost", "1", "--harmonics", "2", "--margin", "0"],
        &["--margin"],
    );
    check(
        &["--cost", "1e300", "--harmonics", "2"],
        &["--cost", "not reached by an admissible gait"],
    );
    check(&["--cost", "nan", "--harmonics", "2"], &["--cost"]);
    check(&["--cost", "-1", "--harmonics", "2"], &["--cost"]);
    check(
        &["--cost", "1", "--harmonics", "2", "--max-iterations", "1"],
        &["did not converge", "iterations", "constraint violation"],
    );
    fails_with(
        &[
            "optimize",
            "--segments",
            "10",
            "--length",
            "1",
            "--p",
            "0.5",
            "--w",
            "0",
            "--cost",
            "100",
            "--harmonics",
            "3",
        ],
        &["--cost", "margin"],
    );
    fails_with(
        &[
            "optimize",
            "--segments",
            "6",
            "--length",
            "1",
            "--p",
            "inf",
            "--w",
            "1",
            "--cost",
            "1",
            "--harmonics",
            "2",
        ],
        &["--p", "finite"],
    );
    fails_with(
        &[
            "load-curve",
            "--segments",
            "6",
            "--length",
            "1",
            "--p",
            "3",
            "--amplitude",
            "0.1",
            "--phase-step",
            "0.5",
            "--period",
            "1",
            "--points",
            "1",
        ],
        &["--points"],
    );
    fails_with(
        &[
            "load-curve",
            "--segments",
            "6",
            "--length",
            "1",
            "--p",
            "3",
            "--amplitude",
            "0.1",
            "--phase-step",
            "0.5",
            "--period",
            "1",
            "--force-min",
            "2",
            "--force-max",
            "1",
        ],
        &["--force-min"],
    );
    fails_with(
        &[
            "load-curve",
            "--coefficients-json",
            "/nonexistent.json",
            "--length",
            "1",
            "--p",
            "3",
        ],
        &["--coefficients-json", "cannot read"],
    );
}
