//! End-to-end tests of `optimize` and `load-curve` on heterogeneous bodies (issue 20): the
//! options `--lengths`, `--mus`, `--ps`, `--passive`, and the gait source `load-curve` records
//! (issue 17).
//!
//! References, independent of the code under test:
//! - equal-valued lists are the scalar options (the same bytes), and the uniform-μ relation of
//!   the cost: a uniform body of coefficients `m` (with `mu = 1`) at `(w, c)` is the scalar
//!   crawler with `mu = m` at `(w/m, c/m)` — the same gait and displacement, its cost `m`
//!   times (the friction power is linear in the coefficients, eq. 11 depends on their ratios);
//!   body and scalar crawler run different arithmetic, so they agree to the optimizer's
//!   tolerance (projected gradient 1e-10, the displacement stationary there: relative 1e-8);
//! - the ODE integrator of `simulate` (`rtol` 1e-10; its displacement per period agrees with the
//!   quadrature to about 1e-7 relative) replays an optimum of one harmonic
//!   (`a cos ωt + b sin ωt = ρ sin(ωt + ϑ)`, `ρ = √(a² + b²)`, `ϑ = atan2(a, b)`) and the gaits
//!   of `load-curve`, at zero force and at the stall force;
//! - the small-deformation body gait of `gait` (the eigen gait `optimize` compares with).

mod common;
use common::{fails_with, json, num};

use serde_json::Value;

/// A vector of numbers of `v[key]`.
fn nums(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no array {key} in {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `optimize` with `extra`, as JSON.
fn optimize(extra: &[&str]) -> Value {
    let mut args = vec!["optimize", "--format", "json"];
    args.extend(extra);
    json(&args)
}

/// `|x − y| ≤ tol · |y|`.
fn close(x: f64, y: f64, tol: f64) -> bool {
    (x - y).abs() <= tol * y.abs()
}

#[test]
fn equal_lists_are_the_scalar_options() {
    let base = [
        "--segments",
        "4",
        "--w",
        "0.5",
        "--cost",
        "0.3",
        "--harmonics",
        "2",
        "--force",
        "-0.02",
    ];
    let scalar = |extra: &[&str]| {
        let mut a = vec!["optimize", "--format", "json"];
        a.extend(base);
        a.extend(extra);
        common::ok(&a).stdout
    };
    let want = scalar(&["--length", "1.5", "--p", "3"]);
    for lists in [
        &["--lengths", "1.5,1.5,1.5,1.5", "--ps", "3"][..],
        &["--lengths", "1.5", "--p", "3", "--mus", "1,1,1,1"],
        &["--length", "1.5", "--ps", "3,3,3,3"],
    ] {
        assert_eq!(scalar(lists), want, "{lists:?}");
    }
    // coefficients equal to `mu` are the scalar crawler of that `mu`
    assert_eq!(
        scalar(&["--length", "1.5", "--p", "3", "--mu", "2", "--mus", "2"]),
        scalar(&["--length", "1.5", "--p", "3", "--mu", "2"])
    );
    // load-curve: the same bytes
    let lc = |extra: &[&str]| {
        let mut a = vec![
            "load-curve",
            "--segments",
            "5",
            "--amplitude",
            "0.1",
            "--phase-step",
            "1.2",
            "--period",
            "1",
            "--mu",
            "2",
            "--format",
            "json",
        ];
        a.extend(extra);
        common::ok(&a).stdout
    };
    let want = lc(&["--length", "0.5", "--p", "10"]);
    assert_eq!(lc(&["--lengths", "0.5", "--ps", "10,10,10,10,10"]), want);
    assert_eq!(
        lc(&["--length", "0.5", "--p", "10", "--mus", "2,2,2,2,2"]),
        want
    );
}

#[test]
fn a_uniform_body_of_another_coefficient_scales_the_cost() {
    // body: mus = 2 (mu = 1) at (w, c) = (0.6, 0.4); scalar: mu = 2 at (0.3, 0.2)
    let common = [
        "--segments",
        "4",
        "--length",
        "1",
        "--p",
        "4",
        "--harmonics",
        "2",
        "--force",
        "0.05",
    ];
    let mut b = common.to_vec();
    b.extend(["--mus", "2", "--w", "0.6", "--cost", "0.4"]);
    let body = optimize(&b);
    let mut s = common.to_vec();
    s.extend(["--mu", "2", "--w", "0.3", "--cost", "0.2"]);
    let scalar = optimize(&s);
    assert_eq!(body["mus"], serde_json::json!([2.0, 2.0, 2.0, 2.0]));
    assert!(scalar.get("mus").is_none());
    for key in ["displacement", "eigen_gait_displacement", "stall_force"] {
        let (x, y) = (num(&body, key), num(&scalar, key));
        assert!(close(x, y, 1e-8), "{key}: {x} vs {y}");
    }
    assert!(close(num(&body, "cost"), 2.0 * num(&scalar, "cost"), 1e-12));
    // the multiplier ∂Δx0/∂c: the body's cost is twice the scalar's
    let (x, y) = (num(&body, "multiplier"), num(&scalar, "multiplier"));
    assert!(close(2.0 * x, y, 1e-6), "multiplier {x} vs {y}");
    // the cost is in units of mu: mus = 2, 4, 2, 2 with mu = 2 at the force F is mus = 1, 2, 1, 1
    // with mu = 1 at F/2 (eq. 11: q scales as 1/μ, v depends on the ratios)
    let run = |mus: &str, mu: &str, force: &str| {
        optimize(&[
            "--segments",
            "4",
            "--length",
            "1",
            "--p",
            "4",
            "--harmonics",
            "2",
            "--w",
            "0.6",
            "--cost",
            "0.4",
            "--mus",
            mus,
            "--mu",
            mu,
            "--force",
            force,
        ])
    };
    let (a, b) = (run("2,4,2,2", "2", "0.1"), run("1,2,1,1", "1", "0.05"));
    for key in ["displacement", "cost", "eigen_gait_displacement", "gain"] {
        let (x, y) = (num(&a, key), num(&b, key));
        assert!(close(x, y, 1e-8), "{key}: {x} vs {y}");
    }
    // the check uses the true coefficients and force: it agrees only if the scaling is right
    assert!(
        num(&a, "check_difference") <= 1e-9,
        "{}",
        a["check_difference"]
    );
    assert!(close(
        num(&a, "stall_force"),
        2.0 * num(&b, "stall_force"),
        1e-8
    ));
}

/// A 5-segment body with a passive, three-times-heavier, longer head.
const HEAD: [&str; 10] = [
    "--segments",
    "5",
    "--lengths",
    "1.5,1,1,1,1",
    "--mus",
    "3,1,1,1,1",
    "--p",
    "3",
    "--passive",
    "1",
];

#[test]
fn optimize_on_a_passive_heavy_head() {
    let mut a = HEAD.to_vec();
    a.extend(["--w", "0.5", "--cost", "0.2", "--harmonics", "2"]);
    let r = optimize(&a);
    // shown convergence: the cost met, the projected gradient at the tolerance
    assert!(num(&r, "constraint_residual") <= 1e-12, "{r}");
    assert!(num(&r, "gradient_norm") <= 1e-10, "{r}");
    // at least as good as the body's eigen gait at the same cost (it is one of the starts)
    assert!(num(&r, "gain") >= 1.0 - 1e-9, "gain {}", num(&r, "gain"));
    // re-evaluated by the dynamics' adaptive quadrature with the body's crawler
    assert!(
        num(&r, "check_difference") <= 1e-9,
        "{}",
        r["check_difference"]
    );
    // the passive head has zero coefficients, modulus and phase, and no active margin
    for key in ["coefficients", "eigen_gait_coefficients"] {
        let row = |part: &str, n: usize| -> Vec<f64> {
            let rows = r[key][part].as_array().unwrap();
            assert_eq!(rows.len(), 5);
            rows[n]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        for part in ["cos", "sin"] {
            assert!(
                row(part, 0).iter().all(|x| *x == 0.0),
                "{key}.{part}: {:?}",
                row(part, 0)
            );
        }
        for n in 1..5 {
            let moving = row("cos", n)
                .iter()
                .chain(&row("sin", n))
                .any(|x| *x != 0.0);
            assert!(moving, "{key}: segment {} is still", n + 1);
        }
    }
    assert_eq!(nums(&r, "moduli")[0], 0.0);
    assert_eq!(
        nums(&r, "phase_steps").len(),
        3,
        "steps between the 4 actuated"
    );
    assert!(!r["active_margins"].as_array().unwrap().contains(&1.into()));
    // the body as given; length the mean, p the largest actuated
    assert_eq!(r["passive"], serde_json::json!([1]));
    assert_eq!(r["mus"], serde_json::json!([3.0, 1.0, 1.0, 1.0, 1.0]));
    assert_eq!(num(&r, "length"), 5.5 / 5.0);
    assert_eq!(num(&r, "p"), 3.0);
    assert!(num(&r, "displacement") != 0.0);
}

#[test]
fn a_one_harmonic_optimum_replays_in_simulate_and_its_eigen_gait_is_gaits() {
    let mut a = HEAD.to_vec();
    a.extend(["--w", "0.5", "--cost", "0.05", "--harmonics", "1"]);
    let r = optimize(&a);
    assert!(num(&r, "constraint_residual") <= 1e-12);
    assert!(num(&r, "gain") >= 1.0 - 1e-9);
    let rows = |key: &str, part: &str| -> Vec<f64> {
        r[key][part]
            .as_array()
            .unwrap()
            .iter()
            .map(|row| row[0].as_f64().unwrap())
            .collect()
    };
    let (c, s) = (rows("coefficients", "cos"), rows("coefficients", "sin"));
    let amps: Vec<String> = c
        .iter()
        .zip(&s)
        .map(|(a, b)| format!("{:?}", a.hypot(*b)))
        .collect();
    let phases: Vec<String> = c
        .iter()
        .zip(&s)
        .map(|(a, b)| format!("{:?}", a.atan2(*b)))
        .collect();
    let (amps, phases) = (amps.join(","), phases.join(","));
    let mut sim = vec!["simulate"];
    sim.extend(HEAD);
    sim.extend([
        "--amplitudes",
        &amps,
        "--phases",
        &phases,
        "--period",
        "1",
        "--periods",
        "1",
        "--format",
        "json",
    ]);
    let sim = json(&sim);
    let (d, x) = (
        num(&sim, "displacement_per_period"),
        num(&r, "displacement"),
    );
    assert!(close(d, x, 1e-6), "simulate {d} vs optimize {x}");
    // the eigen gait is the body's small-deformation gait: the moduli of `gait` up to scale
    let mut g = vec!["gait"];
    g.extend(HEAD);
    g.extend(["--w", "0.5", "--cost", "0.05", "--format", "json"]);
    let g = json(&g);
    let (ec, es) = (
        rows("eigen_gait_coefficients", "cos"),
        rows("eigen_gait_coefficients", "sin"),
    );
    let em: Vec<f64> = ec.iter().zip(&es).map(|(a, b)| a.hypot(*b)).collect();
    let gm = nums(&g, "moduli");
    let (se, sg) = (em[1], gm[1]);
    for i in 0..5 {
        assert!(
            (em[i] / se - gm[i] / sg).abs() <= 1e-9,
            "segment {}: {} vs {}",
            i + 1,
            em[i] / se,
            gm[i] / sg
        );
    }
    // its predicted displacement is gait's at the same cost (λcT/2π)
    assert!(close(
        num(&r, "linear_prediction"),
        num(&g, "displacement_per_period"),
        1e-9
    ));
}

/// `load-curve` on the head body with `extra`, as JSON.
fn load_curve(extra: &[&str]) -> Value {
    let mut a = vec!["load-curve"];
    a.extend(HEAD);
    a.extend(["--format", "json"]);
    a.extend(extra);
    json(&a)
}

#[test]
fn a_bodys_load_line_is_simulates() {
    let ipd = ["--amplitude", "0.1", "--phase-step", "1", "--period", "1"];
    let r = load_curve(&ipd);
    let sim = |force: f64| {
        let f = format!("{force:?}");
        let mut a = vec!["simulate"];
        a.extend(HEAD);
        a.extend(ipd);
        a.extend(["--periods", "1", "--force", &f, "--format", "json"]);
        json(&a)
    };
    let free = num(&r, "free_displacement");
    let s0 = sim(0.0);
    assert!(close(free, num(&s0, "displacement_per_period"), 1e-6));
    assert!(close(
        free,
        num(&s0, "quadrature_displacement_per_period"),
        1e-9
    ));
    let stall = num(&r, "stall_force");
    assert!(stall * free < 0.0);
    let at_stall = num(&sim(stall), "displacement_per_period");
    assert!(
        at_stall.abs() <= 1e-6 * free.abs(),
        "{at_stall} at the stall force"
    );
    // half the stall force: half the free displacement (the line)
    let half = num(&sim(stall / 2.0), "displacement_per_period");
    assert!(close(half, free / 2.0, 1e-6), "{half} vs {}", free / 2.0);
    assert!(num(&r, "linearity_check") <= 1e-9);
    // the gait source and the body recorded
    assert_eq!(num(&r, "amplitude"), 0.1);
    assert_eq!(num(&r, "phase_step"), 1.0);
    for key in ["coefficients_json", "eigen_gait", "gait_csv"] {
        assert!(r.get(key).is_none(), "{key} in {r}");
    }
    assert_eq!(r["passive"], serde_json::json!([1]));
    assert_eq!(r["lengths"], serde_json::json!([1.5, 1.0, 1.0, 1.0, 1.0]));
}

/// A load-curve sweep over the passive head's friction (`"mus.1"`) gives, point by point, the
/// bits of the single runs with that head (and the same bytes at 1 and 2 threads).
#[test]
fn a_load_curve_sweep_over_the_heads_mu_is_the_single_runs() {
    let t = tempfile::tempdir().unwrap();
    let f = t.path().join("s.toml");
    std::fs::write(
        &f,
        "command = \"load-curve\"\nsegments = 5\nlengths = [1.5, 1, 1, 1, 1]\np = 3\npassive = [1]\namplitude = 0.1\nphase-step = 1.0\nperiod = 1.0\n[grid]\n\"mus.1\" = [1, 3, 30]\n[sweep]\noutputs = [\"stall_force\", \"free_displacement\"]\n",
    )
    .unwrap();
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    for (dir, threads) in [(&a, "1"), (&b, "2")] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_peristalsis"))
            .args(["sweep", &s(&f), "--out", &s(dir), "--threads", threads])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let csv = std::fs::read_to_string(a.join("sweep.csv")).unwrap();
    assert_eq!(csv, std::fs::read_to_string(b.join("sweep.csv")).unwrap());
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[..3], ["mus.1", "stall_force", "free_displacement"]);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    for row in &rows {
        let mus = format!("{},1,1,1,1", row[0]);
        let v = json(&[
            "load-curve",
            "--segments",
            "5",
            "--lengths",
            "1.5,1,1,1,1",
            "--mus",
            &mus,
            "--p",
            "3",
            "--passive",
            "1",
            "--amplitude",
            "0.1",
            "--phase-step",
            "1",
            "--period",
            "1",
            "--format",
            "json",
        ]);
        for (i, key) in [(1, "stall_force"), (2, "free_displacement")] {
            assert_eq!(
                row[i].parse::<f64>().unwrap().to_bits(),
                num(&v, key).to_bits(),
                "{key}: {row:?}"
            );
        }
    }
    // the axis reaches the computation: the head's friction changes the stall force
    assert_ne!(rows[0][1], rows[2][1]);
}

#[test]
fn gait_and_optimize_files_chain_into_load_curve() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let mut g = vec!["gait"];
    g.extend(HEAD);
    g.extend(["--w", "1", "--format", "json", "--out", out]);
    let g = json(&g);
    let file = dir.path().join("coefficients.json");
    let file = file.to_str().unwrap();
    let r = load_curve(&["--coefficients-json", file]);
    let (x, y) = (
        num(&r, "free_displacement"),
        num(&g, "nonlinear_displacement_per_period"),
    );
    assert!(close(x, y, 1e-9), "load-curve {x} vs gait {y}");
    assert_eq!(r["coefficients_json"], Value::from(file));
    assert_eq!(r["eigen_gait"], Value::from(false));
    assert!(r.get("amplitude").is_none());
    // another body is refused, naming the option that differs
    let mut other = vec!["load-curve"];
    other.extend(HEAD);
    other[6] = "2,1,1,1,1";
    other.extend(["--coefficients-json", file]);
    fails_with(
        &other,
        &[
            "option --mus",
            "mus = [3.0, 1.0, 1.0, 1.0, 1.0]",
            "[2.0, 1.0",
        ],
    );
    fails_with(
        &[
            "load-curve",
            "--lengths",
            "1,1,1",
            "--p",
            "3",
            "--coefficients-json",
            file,
        ],
        &["option --lengths", "3 values", "segments is 5"],
    );
    // optimize's summary: the optimum and its eigen gait
    let dir2 = tempfile::tempdir().unwrap();
    let mut a = HEAD.to_vec();
    a.extend([
        "--w",
        "0.5",
        "--cost",
        "0.2",
        "--harmonics",
        "2",
        "--force",
        "-0.01",
    ]);
    a.extend(["--out", dir2.path().to_str().unwrap()]);
    let o = optimize(&a);
    let summary = dir2.path().join("summary.json");
    let summary = summary.to_str().unwrap();
    let r = load_curve(&["--coefficients-json", summary]);
    let (x, y) = (num(&r, "free_displacement"), num(&o, "free_displacement"));
    assert!(close(x, y, 1e-12), "{x} vs {y}");
    assert!(close(num(&r, "stall_force"), num(&o, "stall_force"), 1e-12));
    let e = load_curve(&["--coefficients-json", summary, "--eigen-gait"]);
    assert_eq!(e["eigen_gait"], Value::from(true));
    assert!(close(
        num(&e, "stall_force"),
        num(&o, "eigen_gait_stall_force"),
        1e-12
    ));
}

#[test]
fn bad_bodies_name_the_option() {
    let opt = |extra: &[&'static str]| {
        let mut a = vec![
            "optimize",
            "--segments",
            "3",
            "--w",
            "1",
            "--cost",
            "0.1",
            "--harmonics",
            "1",
        ];
        a.extend(extra);
        a
    };
    fails_with(
        &opt(&["--lengths", "1,2", "--p", "3"]),
        &["option --lengths", "2 values", "segments is 3"],
    );
    fails_with(
        &opt(&["--length", "1", "--p", "3", "--mus", "1,2,3,4"]),
        &["option --mus", "4 values", "segments is 3"],
    );
    fails_with(
        &opt(&["--length", "1", "--ps", "3,-1,3"]),
        &["--ps", "p = -1"],
    );
    fails_with(
        &opt(&["--length", "1", "--p", "3", "--passive", "1,3"]),
        &["option --passive", "1 actuated segment"],
    );
    fails_with(
        &opt(&["--length", "1", "--ps", "3,inf,inf", "--passive", "1"]),
        &["option --ps", "p = inf"],
    );
    fails_with(
        &opt(&["--length", "1", "--ps", "1,1,3", "--passive", "3"]),
        &["option --ps", "p = 1"],
    );
    fails_with(
        &opt(&["--length", "1", "--p", "3", "--mus", "1,2,1", "--mu", "0"]),
        &["option --mu", "mu = 0"],
    );
    // mu is the cost's unit: coefficients 1e300 times it overflowed the friction power (the
    // optimizer reported a NaN strain)
    fails_with(
        &opt(&[
            "--length", "1", "--p", "3", "--mus", "1,2,1", "--mu", "1e-300",
        ]),
        &["option --mu", "mu = 1e-300", "μ_n/mu ranges from 1.000e300"],
    );
    let lc = |extra: &[&'static str]| {
        let mut a = vec![
            "load-curve",
            "--segments",
            "3",
            "--amplitude",
            "0.1",
            "--phase-step",
            "1",
            "--period",
            "1",
        ];
        a.extend(extra);
        a
    };
    fails_with(
        &lc(&["--length", "1", "--p", "3", "--mus", "1,2"]),
        &["option --mus", "2 values", "segments is 3"],
    );
    fails_with(
        &lc(&["--length", "1", "--p", "3", "--passive", "4"]),
        &["option --passive", "segment 4"],
    );
}
