//! `simulate` with per-segment harmonics (`--amplitudes/--phases/--means`, the form `gait`
//! prints) and at `p = ∞`, end to end through the binary.

mod common;
use common::{fails_with, json, num, ok};
use serde_json::Value;

fn list(v: &Value, key: &str) -> String {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
        .iter()
        .map(|x| format!("{}", x.as_f64().unwrap()))
        .collect::<Vec<_>>()
        .join(",")
}

#[test]
fn a_gait_replays_exactly_through_simulate() {
    let g = json(&[
        "gait",
        "--segments",
        "9",
        "--length",
        "0.5",
        "--p",
        "20",
        "--w",
        "1",
        "--format",
        "json",
    ]);
    let (amps, phases) = (list(&g, "moduli"), list(&g, "phases"));
    let s = json(&[
        "simulate",
        "--amplitudes",
        &amps,
        "--phases",
        &phases,
        "--length",
        "0.5",
        "--p",
        "20",
        "--period",
        "1",
        "--periods",
        "3",
        "--format",
        "json",
    ]);
    assert_eq!(s["segments"].as_f64(), Some(9.0));
    let expected = num(&g, "nonlinear_displacement_per_period");
    // gait's check is a quadrature at 1e-12, simulate's ODE runs at rtol 1e-10
    for key in [
        "displacement_per_period",
        "quadrature_displacement_per_period",
    ] {
        let d = num(&s, key);
        assert!(
            (d - expected).abs() <= 1e-9 * expected.abs(),
            "{key}: {d} vs gait's {expected}"
        );
    }
    assert!((num(&s, "displacement") - 3.0 * num(&s, "displacement_per_period")).abs() < 1e-15);
    assert_eq!(list(&s, "amplitudes"), amps);
}

#[test]
fn means_shift_the_strains_and_a_scenario_takes_arrays() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.toml");
    std::fs::write(
        &path,
        "command = \"simulate\"\nlength = 1.0\np = \"inf\"\nperiod = 2.0\nperiods = 1\n\
         amplitudes = [0.2, 0.3, 0.1]\nphases = [0.0, 1.0, 2.0]\nmeans = [-0.3, -0.3, -0.3]\n\
         format = \"json\"\n",
    )
    .unwrap();
    let file = json(&["run", path.to_str().unwrap()]);
    let flags = json(&[
        "simulate",
        "--amplitudes",
        "0.2,0.3,0.1",
        "--phases",
        "0,1,2",
        "--means=-0.3,-0.3,-0.3",
        "--length",
        "1",
        "--p",
        "inf",
        "--period",
        "2",
        "--periods",
        "1",
        "--format",
        "json",
    ]);
    assert_eq!(file["displacement"], flags["displacement"]);
    // a force does not move a body that always grips (every strain below 0)
    let loaded = json(&[
        "simulate",
        "--amplitudes",
        "0.2,0.3,0.1",
        "--phases",
        "0,1,2",
        "--means=-0.3,-0.3,-0.3",
        "--length",
        "1",
        "--p",
        "inf",
        "--period",
        "2",
        "--periods",
        "1",
        "--force",
        "3",
        "--format",
        "json",
    ]);
    assert_eq!(loaded["displacement"], flags["displacement"]);
}

#[test]
fn perfect_grip_with_ties_is_exact_and_agrees_with_large_p() {
    // the README's parameters at p = ∞ (a 5-way tie of identical segments at all times)
    let base = [
        "simulate",
        "--segments",
        "50",
        "--length",
        "1",
        "--amplitude",
        "0.3",
        "--phase-step",
        "0.6283185307179586",
        "--period",
        "1",
        "--periods",
        "5",
        "--format",
        "json",
    ];
    let run = |p: &str| {
        let mut args = base.to_vec();
        args.extend(["--p", p]);
        json(&args)
    };
    let inf = run("inf");
    let (d, q) = (
        num(&inf, "displacement_per_period"),
        num(&inf, "quadrature_displacement_per_period"),
    );
    assert!((d - q).abs() <= 1e-12 * d.abs(), "{d} vs {q}");
    assert_eq!(inf["direction"].as_str(), Some("retrograde"));
    // the finite law converges to it: 7e-7 off at p = 10⁴ (relative), 2e-9 at p = 10⁵
    let far = num(&run("100000"), "quadrature_displacement_per_period");
    assert!((far - d).abs() <= 1e-8 * d.abs(), "p = 1e5: {far} vs {d}");
}

#[test]
fn per_segment_lists_are_checked() {
    let base = [
        "simulate",
        "--length",
        "1",
        "--p",
        "2",
        "--period",
        "1",
        "--periods",
        "1",
    ];
    fn join<'a>(base: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        let mut a = base.to_vec();
        a.extend_from_slice(extra);
        a
    }
    let with = |extra: &[&'static str]| join(&base, extra);
    fails_with(
        &with(&["--amplitudes", "0.1,0.2", "--phases", "0,1,2"]),
        &["--phases", "3 entries", "amplitudes has 2"],
    );
    fails_with(
        &with(&[
            "--amplitudes",
            "0.1,0.2",
            "--phases",
            "0,1",
            "--segments",
            "3",
        ]),
        &["--segments", "segments = 3", "2 entries"],
    );
    fails_with(
        &with(&["--amplitudes", "0.1,1.5", "--phases", "0,1"]),
        &["--amplitudes", "segment 2"],
    );
    fails_with(
        &with(&["--amplitudes", "0.1,inf", "--phases", "0,1"]),
        &["--amplitudes", "amplitudes[2]", "not a finite number"],
    );
    // clap: the lists replace --amplitude/--phase-step
    let out = common::run(&with(&[
        "--amplitudes",
        "0.1",
        "--phases",
        "0",
        "--amplitude",
        "0.1",
    ]));
    assert_eq!(out.status.code(), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        "command = \"simulate\"\nlength = 1.0\np = 2\nperiod = 1.0\nperiods = 1\n\
         amplitudes = [0.2, 0.3]\nphases = [0.0]\n",
    )
    .unwrap();
    let p = path.to_str().unwrap();
    fails_with(
        &["run", p],
        &[&format!("{p}:7"), "key `phases`", "1 entries"],
    );
    ok(&["simulate", "--help"]);
}

/// A list whose first entry is negative (`--amplitudes -0.3,0.2`) is a value, not an unknown
/// flag: clap's `allow_negative_numbers` only accepts a whole token that is one number, so the
/// comma lists allow hyphen values. The result is the `--amplitudes=-0.3,...` form's, bit for
/// bit, and the numbers arrive with their signs (the mirror of the gait moves the other way).
#[test]
fn lists_may_start_with_a_negative_number() {
    let args = |amps: &str, means: &str| {
        vec![
            "simulate".to_string(),
            amps.to_string(),
            "--phases".into(),
            "0,1.3,2.1".into(),
            means.to_string(),
            "--length".into(),
            "1".into(),
            "--p".into(),
            "3".into(),
            "--period".into(),
            "1".into(),
            "--periods".into(),
            "1".into(),
            "--format".into(),
            "json".into(),
        ]
    };
    let split = args("--amplitudes", "--means");
    let mut split = split;
    split.insert(2, "-0.3,0.2,-0.1".into());
    split.insert(6, "-0.01,0,0.01".into());
    let joined = args("--amplitudes=-0.3,0.2,-0.1", "--means=-0.01,0,0.01");
    let a = json(&split.iter().map(String::as_str).collect::<Vec<_>>());
    let b = json(&joined.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(a, b);
    let d = num(&a, "displacement_per_period");
    assert!(d.is_finite() && d != 0.0, "{a}");
    // the signs arrived: the amplitudes with the opposite signs give another gait
    let mut flipped = split.clone();
    flipped[2] = "0.3,-0.2,0.1".into();
    let c = json(&flipped.iter().map(String::as_str).collect::<Vec<_>>());
    assert_ne!(num(&c, "displacement_per_period").to_bits(), d.to_bits());

    // wave's Fourier coefficients too
    let w = |cos: &[&str]| {
        let mut v = vec!["wave", "--shape", "fourier"];
        v.extend_from_slice(cos);
        v.extend_from_slice(&[
            "--speed", "1.5", "--length", "1", "--p", "2", "--t-end", "2", "--format", "json",
        ]);
        json(&v)
    };
    assert_eq!(
        w(&["--cos", "-0.3,0.1", "--sin", "-0.05,0"]),
        w(&["--cos=-0.3,0.1", "--sin=-0.05,0"])
    );
}
