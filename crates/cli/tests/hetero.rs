//! End-to-end tests of the heterogeneous-body options (issue 20): `--lengths`, `--mus`, `--ps`,
//! `--passive` of `gait` and `simulate` (and their TOML keys) and the messages for bad bodies
//! (`optimize` and `load-curve` on bodies: `hetero_optimize.rs`).
//!
//! References: equal-valued lists must give the scalar options' bytes; a heterogeneous gait's
//! eigenvalue must be `optim::BodyGaitProblem`'s (solved here directly) and must satisfy
//! relations derived independently of the code: the uniform-μ scaling `λ(μ, w) = λ(1, w/μ)/μ`
//! (G = μ G₁(w/μ), V independent of μ), the mirror symmetry (the mirrored body's pencil is
//! unitarily similar to the original's up to the sign of V, whose spectrum is ± symmetric),
//! and the nonlinear dynamics (`Crawler::with_body`) agreeing with the small-deformation
//! prediction to O(amplitude).

mod common;
use common::{fails_with, json, num, ok, run};

use peristalsis_dynamics::Body;
use peristalsis_optim::{BodyGaitProblem, CostMatrix, Solver};
use std::io::Write;

fn stdout(args: &[&str]) -> Vec<u8> {
    ok(args).stdout
}

fn gait(extra: &[&str]) -> Vec<String> {
    let mut v: Vec<String> = ["gait", "--w", "1", "--format", "json"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    v.extend(extra.iter().map(|s| s.to_string()));
    v
}

fn refs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// A scenario file with `text`.
fn scenario(text: &str) -> tempfile::NamedTempFile {
    let mut f = tempfile::Builder::new().suffix(".toml").tempfile().unwrap();
    f.write_all(text.as_bytes()).unwrap();
    f
}

#[test]
fn equal_lists_give_the_scalar_options_bytes() {
    for extra in [
        &[][..],
        &["--a", "identity"],
        &["--band", "2"],
        &["--a", "identity", "--b", "zero"],
    ] {
        let mut scalar = vec!["--segments", "5", "--length", "1.5", "--p", "3"];
        scalar.extend(extra);
        let want = stdout(&refs(&gait(&scalar)));
        for lists in [
            &[
                "--segments",
                "5",
                "--lengths",
                "1.5,1.5,1.5,1.5,1.5",
                "--ps",
                "3",
            ][..],
            &[
                "--segments",
                "5",
                "--lengths",
                "1.5",
                "--ps",
                "3,3,3,3,3",
                "--mus",
                "1,1,1,1,1",
            ],
            &[
                "--segments",
                "5",
                "--length",
                "1.5",
                "--p",
                "3",
                "--mus",
                "1",
            ],
        ] {
            let mut l = lists.to_vec();
            l.extend(extra);
            assert_eq!(
                String::from_utf8_lossy(&stdout(&refs(&gait(&l)))),
                String::from_utf8_lossy(&want),
                "{l:?}"
            );
        }
    }
    let sim = |body: &[&str]| {
        let mut v = vec![
            "simulate",
            "--segments",
            "4",
            "--amplitude",
            "0.1",
            "--phase-step",
            "0.6",
            "--period",
            "1",
            "--periods",
            "2",
            "--format",
            "json",
            "--force",
            "-0.01",
        ];
        v.extend(body);
        stdout(&v)
    };
    let want = sim(&["--length", "1", "--p", "3", "--mu", "2"]);
    assert_eq!(
        sim(&["--lengths", "1,1,1,1", "--ps", "3", "--mus", "2,2,2,2"]),
        want
    );
    assert_eq!(sim(&["--lengths", "1", "--p", "3", "--mus", "2"]), want);
}

#[test]
fn a_heterogeneous_gait_is_the_body_problems() {
    let args = gait(&[
        "--segments",
        "5",
        "--lengths",
        "1,2,1,1.5,0.5",
        "--mus",
        "3,1,1,1,2",
        "--ps",
        "2,3,3,4,5",
        "--passive",
        "2",
    ]);
    let v = json(&refs(&args));
    let body = Body::new(
        5,
        vec![1.0, 2.0, 1.0, 1.5, 0.5],
        vec![3.0, 1.0, 1.0, 1.0, 2.0],
        vec![2.0, 3.0, 3.0, 4.0, 5.0],
        &[2],
    )
    .unwrap();
    let problem = BodyGaitProblem {
        body,
        w: 1.0,
        period: 1.0,
        cost: 1.0,
        a: CostMatrix::Zero,
        b: CostMatrix::Dissipation,
    };
    let g = problem.solve_with(Solver::Dense).unwrap();
    assert_eq!(
        num(&v, "eigenvalue").to_bits(),
        g.gait.eigen.lambda.to_bits()
    );
    assert_eq!(v["solver"], "dense");
    assert_eq!(v["lengths"], serde_json::json!([1.0, 2.0, 1.0, 1.5, 0.5]));
    assert_eq!(v["mus"], serde_json::json!([3.0, 1.0, 1.0, 1.0, 2.0]));
    assert_eq!(v["ps"], serde_json::json!([2.0, 3.0, 3.0, 4.0, 5.0]));
    assert_eq!(v["passive"], serde_json::json!([2]));
    // documented: length is the mean, p the largest actuated exponent
    assert_eq!(num(&v, "length"), 6.0 / 5.0);
    assert_eq!(num(&v, "p"), 5.0);
    let moduli = v["moduli"].as_array().unwrap();
    assert_eq!(moduli.len(), 5);
    assert_eq!(moduli[1].as_f64(), Some(0.0));
    assert_eq!(v["phase_steps"].as_array().unwrap().len(), 3);
    // the nonlinear dynamics of the body agrees with the prediction to O(amplitude)
    let small = json(&refs(&gait(&[
        "--segments",
        "5",
        "--lengths",
        "1,2,1,1.5,0.5",
        "--mus",
        "3,1,1,1,2",
        "--ps",
        "2,3,3,4,5",
        "--passive",
        "2",
        "--cost",
        "1e-6",
    ])));
    let (lin, non) = (
        num(&small, "displacement_per_period"),
        num(&small, "nonlinear_displacement_per_period"),
    );
    let rho = small["moduli"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|x| x.as_f64())
        .fold(0.0, f64::max);
    assert!(
        lin > 0.0 && (non / lin - 1.0).abs() < 20.0 * rho,
        "{lin} vs {non} at ρ = {rho}"
    );
}

#[test]
fn uniform_mu_scales_the_eigenvalue() {
    // G = μ D₁ + w I = μ (D₁ + (w/μ) I) and V does not depend on μ: λ(μ, w) = λ(1, w/μ)/μ
    for (mu, w) in [(2.0, 1.0), (0.25, 3.0)] {
        let body = json(&refs(&[
            "gait".into(),
            "--segments".into(),
            "6".into(),
            "--length".into(),
            "1".into(),
            "--p".into(),
            "3".into(),
            "--format".into(),
            "json".into(),
            "--w".into(),
            format!("{w}"),
            "--mus".into(),
            format!("{mu}"),
        ]));
        assert_eq!(body["mus"].as_array().unwrap().len(), 6);
        let scalar = json(&[
            "gait",
            "--segments",
            "6",
            "--length",
            "1",
            "--p",
            "3",
            "--format",
            "json",
            "--w",
            &format!("{}", w / mu),
        ]);
        let (a, b) = (num(&body, "eigenvalue"), num(&scalar, "eigenvalue") / mu);
        assert!((a / b - 1.0).abs() < 1e-12, "μ = {mu}: {a} vs {b}");
    }
}

#[test]
fn the_mirrored_body_has_the_same_eigenvalue() {
    let e = |lengths: &str, mus: &str, ps: &str| {
        num(
            &json(&refs(&gait(&[
                "--segments",
                "4",
                "--lengths",
                lengths,
                "--mus",
                mus,
                "--ps",
                ps,
            ]))),
            "eigenvalue",
        )
    };
    let (a, b) = (
        e("1,2,3,4", "1,5,1,2", "2,3,4,5"),
        e("4,3,2,1", "2,1,5,1", "5,4,3,2"),
    );
    assert!((a / b - 1.0).abs() < 1e-12, "{a} vs {b}");
    // and a heavy head breaks the symmetry of the uniform body
    let c = e("1", "10,1,1,1", "3");
    let d = e("1", "1,1,1,1", "3");
    assert!((c / d - 1.0).abs() > 1e-3, "{c} vs {d}");
}

#[test]
fn the_out_files_replay_the_body() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let args = gait(&[
        "--segments",
        "4",
        "--lengths",
        "1,2,1,1",
        "--mus",
        "1,1,4,1",
        "--ps",
        "3",
        "--passive",
        "4",
        "--out",
        out,
    ]);
    let v = json(&refs(&args));
    let csv = std::fs::read_to_string(dir.path().join("gait.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3, "{csv}");
    let toml = std::fs::read_to_string(dir.path().join("harmonics.toml")).unwrap();
    assert!(toml.contains("lengths = [1.0, 2.0, 1.0, 1.0]"), "{toml}");
    assert!(toml.contains("passive = [4]"), "{toml}");
    let replay = json(&[
        "run",
        dir.path().join("harmonics.toml").to_str().unwrap(),
        "--format",
        "json",
    ]);
    let (a, b) = (
        num(&replay, "displacement"),
        num(&v, "nonlinear_displacement_per_period"),
    );
    assert!((a - b).abs() <= 1e-7 * b.abs(), "{a} vs {b}");
    let field = std::fs::read_to_string(dir.path().join("field.csv")).unwrap();
    // segment 2 spans [1, 3]
    assert!(
        field.lines().nth(2).unwrap().contains(",2,1.0,3.0,"),
        "{field}"
    );
}

#[test]
fn the_table_shows_the_body() {
    let out = ok(&[
        "gait",
        "--segments",
        "3",
        "--lengths",
        "1,2,1",
        "--ps",
        "3",
        "--w",
        "1",
        "--passive",
        "3",
    ]);
    let s = String::from_utf8_lossy(&out.stdout);
    assert!(s.contains("lengths = [1.0, 2.0, 1.0]"), "{s}");
    assert!(s.contains("passive = [3]"), "{s}");
}

fn g<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["gait", "--w", "1"];
    v.extend(extra);
    v
}

#[test]
fn known_traps_name_the_right_option() {
    // a head 1e200 times stickier: the range of μ, not p
    let e = fails_with(
        &g(&[
            "--segments",
            "3",
            "--length",
            "1",
            "--p",
            "2",
            "--mus",
            "1e200,1,1",
        ]),
        &["option --mus", "segment 1", "ratio", "1e12"],
    );
    assert!(!e.contains("option --p:"), "{e}");
    let e = fails_with(
        &g(&["--segments", "3", "--length", "1", "--ps", "1,1,1"]),
        &["option --ps", "p = 1"],
    );
    assert!(!e.contains("option --p:"), "{e}");
    let e = fails_with(
        &g(&["--segments", "3", "--lengths", "1e-300,1,1e300", "--p", "2"]),
        &["option --lengths", "ratio", "segment 3"],
    );
    assert!(!e.contains("--w"), "{e}");
    fails_with(
        &g(&[
            "--segments",
            "3",
            "--length",
            "1",
            "--p",
            "2",
            "--mus",
            "1,2",
        ]),
        &[
            "option --mus",
            "mus has 2 values, segments is 3",
            "3 values",
        ],
    );
    fails_with(
        &g(&["--segments", "3", "--lengths", "1,1,-1", "--p", "2"]),
        &["option --lengths: segment 3: L = -1 is not allowed (L > 0, finite)"],
    );
    fails_with(
        &g(&["--segments", "3", "--lengths", "nan,1,1", "--p", "2"]),
        &["option --lengths: segment 1: L = NaN"],
    );
    fails_with(
        &g(&["--segments", "3", "--lengths", "1,0,1", "--p", "2"]),
        &["segment 2: L = 0 is not allowed"],
    );
    fails_with(
        &g(&[
            "--segments",
            "3",
            "--length",
            "1",
            "--p",
            "2",
            "--mus",
            "1,-2,1",
        ]),
        &["option --mus: segment 2: μ = -2"],
    );
    for (passive, needle) in [
        ("0", "segment 0 is not a segment"),
        ("4", "segment 4 is not a segment"),
        ("2,2", "segment 2 is listed twice"),
        ("1,2,3", "all 3 segments are passive"),
        ("1,2", "actuated"),
    ] {
        fails_with(
            &g(&[
                "--segments",
                "3",
                "--length",
                "1",
                "--p",
                "2",
                "--passive",
                passive,
            ]),
            &["option --passive", needle],
        );
    }
    fails_with(
        &g(&["--segments", "3", "--length", "1", "--ps", "2,inf,2"]),
        &["option --ps"],
    );
    fails_with(
        &g(&["--segments", "3", "--length", "1", "--ps", "inf"]),
        &["option --ps", "inf"],
    );
    fails_with(
        &g(&[
            "--segments",
            "3",
            "--length",
            "1",
            "--lengths",
            "1,1,1",
            "--p",
            "2",
        ]),
        &["--length", "--lengths"],
    );
    fails_with(
        &g(&[
            "--segments",
            "3",
            "--lengths",
            "1,2,1",
            "--p",
            "2",
            "--solver",
            "structured",
        ]),
        &["option --solver", "homogeneous"],
    );
    fails_with(
        &g(&[
            "--segments",
            "8",
            "--lengths",
            "1,2,1,1,1,1,1,1",
            "--p",
            "2",
            "--periodic",
        ]),
        &["option --periodic", "option --lengths"],
    );
}

#[test]
fn simulate_takes_a_body_and_keeps_passive_segments_still() {
    let base = [
        "simulate",
        "--segments",
        "3",
        "--lengths",
        "1,2,1",
        "--mus",
        "1,3,1",
        "--p",
        "3",
        "--period",
        "1",
        "--periods",
        "1",
        "--format",
        "json",
    ];
    let mut ipd = base.to_vec();
    ipd.extend(["--amplitude", "0.1", "--phase-step", "1", "--passive", "2"]);
    let a = json(&ipd);
    let mut per = base.to_vec();
    per.extend([
        "--amplitudes",
        "0.1,0,0.1",
        "--phases",
        "1,2,3",
        "--passive",
        "2",
    ]);
    let b = json(&per);
    // `--amplitude` drives the actuated segments only, with their phases nΔφ
    assert_eq!(
        num(&a, "displacement_per_period").to_bits(),
        num(&b, "displacement_per_period").to_bits()
    );
    assert_eq!(a["passive"], serde_json::json!([2]));
    let (x, q) = (
        num(&a, "displacement_per_period"),
        num(&a, "quadrature_displacement_per_period"),
    );
    assert!(x != 0.0 && (x - q).abs() <= 1e-6 * x.abs(), "{x} vs {q}");
    let mut bad = base.to_vec();
    bad.extend([
        "--amplitudes",
        "0.1,0.1,0.1",
        "--phases",
        "1,2,3",
        "--passive",
        "2",
    ]);
    fails_with(&bad, &["option --amplitudes", "segment 2 is passive"]);
}

#[test]
fn toml_errors_are_located() {
    let f = scenario("command = \"gait\"\nsegments = 3\nlengths = [1, -1, 1]\np = 2\nw = 1\n");
    let path = f.path().to_str().unwrap();
    let e = fails_with(&["run", path], &[":3:1: key `lengths`: segment 2: L = -1"]);
    assert!(e.contains(path), "{e}");
    let f = scenario(
        "command = \"gait\"\nsegments = 3\nlength = 1\nlengths = [1, 2, 1]\np = 2\nw = 1\n",
    );
    fails_with(
        &["run", f.path().to_str().unwrap()],
        &[":3:1: key `length`", ":4:1: key `lengths`"],
    );
    let f = scenario("command = \"gait\"\nsegments = 3\nlength = 1\nps = [2, \"x\", 2]\nw = 1\n");
    fails_with(&["run", f.path().to_str().unwrap()], &[":4:", "segment 2"]);
    // one value means all segments, `ps` takes "inf", and a scalar key works as a one-entry list
    let f = scenario(
        "command = \"simulate\"\nsegments = 3\nlengths = [1, 2, 1]\nmus = 2\nps = [\"inf\", \"inf\", \"inf\"]\namplitude = 0.1\nphase-step = 1\nperiod = 1\nperiods = 1\n",
    );
    let out = run(&["run", f.path().to_str().unwrap(), "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["mus"], serde_json::json!([2.0, 2.0, 2.0]));
    assert_eq!(v["ps"], serde_json::json!(["inf", "inf", "inf"]));
    let f = scenario(
        "command = \"optimize\"\nsegments = 3\nlength = 1\np = 2\nw = 1\ncost = 0.1\nharmonics = 1\npassive = [1, 2]\n",
    );
    fails_with(
        &["run", f.path().to_str().unwrap()],
        &[":8:1: key `passive`", "1 actuated segment(s) of 3"],
    );
}

#[test]
fn a_sweep_over_one_segments_mu_is_the_single_runs() {
    let t = tempfile::tempdir().unwrap();
    let f = t.path().join("s.toml");
    std::fs::write(
        &f,
        "command = \"gait\"\nsegments = 4\nlengths = [1, 2, 1, 1]\np = 3\nmus = [1, 1, 2, 1]\n[grid]\n\"mus.1\" = [1, 2, 5]\nw = [0.5, 1.0]\n[sweep]\noutputs = [\"eigenvalue\", \"displacement_per_period\"]\n",
    )
    .unwrap();
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    let s = |p: &std::path::Path| p.to_str().unwrap().to_string();
    ok(&["sweep", &s(&f), "--out", &s(&a), "--threads", "1"]);
    ok(&["sweep", &s(&f), "--out", &s(&b), "--threads", "2"]);
    let csv = std::fs::read_to_string(a.join("sweep.csv")).unwrap();
    assert_eq!(csv, std::fs::read_to_string(b.join("sweep.csv")).unwrap());
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..2], ["mus.1", "w"]);
    let ev = header.iter().position(|h| *h == "eigenvalue").unwrap();
    let rows: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
    assert_eq!(rows.len(), 6);
    for row in &rows {
        let mus = format!("{},1,2,1", row[0]);
        let v = json(&[
            "gait",
            "--segments",
            "4",
            "--lengths",
            "1,2,1,1",
            "--p",
            "3",
            "--w",
            &row[1],
            "--mus",
            &mus,
            "--format",
            "json",
        ]);
        let want = num(&v, "eigenvalue");
        assert_eq!(
            row[ev].parse::<f64>().unwrap().to_bits(),
            want.to_bits(),
            "{row:?}"
        );
    }
}

#[test]
fn bad_indexed_grid_keys_are_refused() {
    let t = tempfile::tempdir().unwrap();
    let sweep = |grid: &str, command: &str| {
        let f = t.path().join("bad.toml");
        std::fs::write(&f, format!("{command}\n[grid]\n{grid}\n")).unwrap();
        let out = t.path().join("out");
        let _ = std::fs::remove_dir_all(&out);
        (
            f.to_str().unwrap().to_string(),
            out.to_str().unwrap().to_string(),
        )
    };
    let gait = "command = \"gait\"\nsegments = 3\nlength = 1\np = 3\nw = 1";
    for (grid, needle) in [
        ("\"mus.0\" = [1, 2]", "segment 0 is not a segment"),
        ("\"mus.4\" = [1, 2]", "segment 4 is not a segment"),
        ("\"lengths.x\" = [1, 2]", "not a segment number"),
        ("\"widths.1\" = [1, 2]", "lengths, mus, ps"),
        ("\"lengths.2\" = [1, -2]", "segment 2: L = -2"),
    ] {
        let (f, out) = sweep(grid, gait);
        fails_with(&["sweep", &f, "--out", &out], &[needle]);
    }
    let (f, out) = sweep(
        "\"mus.1\" = [1, 2]",
        "command = \"fang\"\nsegments = 3\nlength = 1\np = 3\namplitude = 0.1\nperiod = 1",
    );
    fails_with(
        &["sweep", &f, "--out", &out],
        &["fang", "has no option `mus`"],
    );
}
