//! End-to-end tests of the limits (issue 16 §3, issue 21): memory refused before it is
//! allocated (under `ulimit -v`), caps on work that cannot finish, a closed stdout, the
//! regressions found by fuzzing `peristalsis run FILE --format json`; and the honest outputs of
//! issue 16 §2: zero motion, options that do not apply. Every failure is checked for the option
//! or key it names, FILE:LINE for scenario files, and exit status 1 — never a panic (101) or an
//! abort (signal 6, 134 from a shell).

mod common;
use common::{bin, json, num, ok, run};

use peristalsis::limits;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Waits for `child` at most `secs` (a guard against a hang, not a speed test).
fn wait_within(mut child: std::process::Child, secs: u64, what: &str) -> Output {
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            panic!("{what}: still running after {secs} s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Runs the binary with `args`, killing it (and failing) after 120 s.
fn run_guarded(args: &[&str]) -> Output {
    let child = bin()
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    wait_within(child, 120, &format!("{args:?}"))
}

/// Asserts a refusal: exit status exactly 1 (no panic, no abort), every needle in stderr,
/// nothing on stdout. Returns the message.
fn refused(out: &Output, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "status {:?}: {err}", out.status);
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation"),
        "{err}"
    );
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    for n in needles {
        assert!(err.contains(n), "message lacks `{n}`: {err}");
    }
    err
}

/// Runs the binary under `ulimit -v kb` (through `sh`, as a user would).
fn under_ulimit(kb: u64, args: &[&str]) -> Output {
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let script = format!(
        "ulimit -v {kb} && exec '{}' {}",
        env!("CARGO_BIN_EXE_peristalsis"),
        quoted.join(" ")
    );
    let child = Command::new("sh")
        .args(["-c", &script])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn sh");
    wait_within(child, 120, &script)
}

fn scenario(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Issue 16 §3: `simulate --segments 100000000` aborted (SIGABRT, 134) and `gait --segments
/// 100000000 --summary` grew past 5.8 GB. Under a 2 GB address-space limit both are refused
/// up front, naming the option, the estimate and the limit.
#[test]
fn memory_is_refused_before_it_is_allocated() {
    if !cfg!(target_os = "linux") {
        return;
    }
    let kb = 2_000_000;
    let sim = under_ulimit(
        kb,
        &[
            "simulate",
            "--segments",
            "100000000",
            "--length",
            "1",
            "--p",
            "2",
            "--amplitude",
            "0.3",
            "--phase-step",
            "0.6",
            "--period",
            "1",
            "--periods",
            "2",
            "--format",
            "json",
        ],
    );
    let e = refused(
        &sim,
        &[
            "option --segments",
            "segments = 100000000",
            "of memory",
            "available",
            "ulimit -v",
        ],
    );
    // the estimate is the documented one: N × bytes per segment
    let est = limits::bytes(1e8 * limits::SIMULATE_PER_SEGMENT);
    assert!(e.contains(&est), "{est}: {e}");
    let gait = under_ulimit(
        kb,
        &[
            "gait",
            "--segments",
            "100000000",
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            "1",
            "--summary",
            "--format",
            "json",
        ],
    );
    refused(
        &gait,
        &["option --segments", "segments = 100000000", "ulimit -v"],
    );
    // a sweep point that would not fit, with the threads that run at once
    let dir = tempfile::tempdir().unwrap();
    let f = scenario(
        dir.path(),
        "big.toml",
        "command = \"gait\"\nlength = 1.0\np = 100\nw = 1.0\nsummary = true\n[grid]\nsegments = [100, 100000000]\n",
    );
    let out = dir.path().join("o");
    let sw = under_ulimit(kb, &["sweep", s(&f), "--out", s(&out), "--threads", "2"]);
    refused(&sw, &["big.toml:7:1", "segments = 100000000", "--threads"]);
    assert!(!out.join("sweep.csv").exists());
    // the same small problem runs under the same limit
    let small = under_ulimit(
        kb,
        &[
            "gait",
            "--segments",
            "1000",
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            "1",
            "--summary",
            "--format",
            "json",
        ],
    );
    assert!(
        small.status.success(),
        "{}",
        String::from_utf8_lossy(&small.stderr)
    );
}

/// Issue 16 §3: `gait ... --format csv | head -1` printed `error: Broken pipe` and exited 1.
#[test]
fn a_closed_stdout_ends_quietly_with_status_0() {
    // 10⁵ rows of trajectory: far more than a pipe buffer, so the writer meets the closed pipe
    let mut child = bin()
        .args([
            "simulate",
            "--segments",
            "4",
            "--length",
            "1",
            "--p",
            "2",
            "--amplitude",
            "0.2",
            "--phase-step",
            "0.5",
            "--period",
            "1",
            "--periods",
            "1000",
            "--format",
            "csv",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert_eq!(first, "t,x0,xN,velocity\n");
    // the reader is dropped here: the pipe is closed while the binary still writes
    let out = wait_within(child, 120, "simulate | head -1");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // and through a shell pipe, as the issue ran it
    let script = format!(
        "'{}' gait --segments 3000 --length 1 --p 100 --w 1 --format csv | head -1; echo \"status ${{PIPESTATUS:-unknown}}\"",
        env!("CARGO_BIN_EXE_peristalsis")
    );
    let sh = Command::new("bash").args(["-c", &script]).output().unwrap();
    let text = String::from_utf8_lossy(&sh.stdout);
    assert!(text.starts_with("segment,modulus"), "{text}");
    assert!(text.contains("status 0"), "{text}");
    assert!(
        sh.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&sh.stderr)
    );
}

/// Issue 21: the five inputs found by fuzzing `peristalsis run FILE --format json`.
#[test]
fn issue_21_regressions() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // 1. simulate, periods = 5·10⁷: the summary is O(1) (x0 is periodic plus a drift); only
    //    a trajectory grows, and that one is refused naming `periods`
    let f = scenario(
        d,
        "periods.toml",
        "command = \"simulate\"\nsegments = 5\nlength = 1.0\np = 2\namplitude = 0.3\nphase-step = 0.6\nperiod = 1.0\nperiods = 50000000\n",
    );
    let out = run_guarded(&["run", s(&f), "--format", "json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let dpp = num(&v, "displacement_per_period");
    assert_eq!(num(&v, "displacement"), 50_000_000.0 * dpp);
    let q = num(&v, "quadrature_displacement_per_period");
    assert!((dpp - q).abs() <= 1e-8 * q.abs(), "{dpp} vs {q}");
    // the same per period as a short run
    let short = json(&[
        "simulate",
        "--segments",
        "5",
        "--length",
        "1",
        "--p",
        "2",
        "--amplitude",
        "0.3",
        "--phase-step",
        "0.6",
        "--period",
        "1",
        "--periods",
        "3",
        "--format",
        "json",
    ]);
    assert_eq!(num(&short, "displacement_per_period"), dpp);
    refused(
        &run_guarded(&["run", s(&f), "--format", "csv"]),
        &[
            "periods.toml:8:1: key `periods`",
            "periods = 50000000",
            "of memory",
        ],
    );

    // 2. optimize, segments = 5·10⁷: refused with the cap
    let f = scenario(
        d,
        "opt.toml",
        "command = \"optimize\"\nsegments = 50000000\nlength = 1.0\np = 100\nw = 1.0\ncost = 0.1\nharmonics = 2\n",
    );
    refused(
        &run_guarded(&["run", s(&f), "--format", "json"]),
        &[
            "opt.toml:2:1: key `segments`",
            &format!("limit of {}", limits::OPTIMIZE_MAX_UNKNOWNS),
        ],
    );

    // 3. gait, segments = 99999999999: refused by its memory estimate
    let f = scenario(
        d,
        "gait.toml",
        "command = \"gait\"\nsegments = 99999999999\nlength = 1.0\np = 100\nw = 1.0\n",
    );
    refused(
        &run_guarded(&["run", s(&f), "--format", "json"]),
        &[
            "gait.toml:2:1: key `segments`",
            "segments = 99999999999",
            "of memory",
        ],
    );

    // 4. fang, starts = 5·10⁷: refused with the cap
    let f = scenario(
        d,
        "fang.toml",
        "command = \"fang\"\nsegments = 25\nlength = 1.0\np = 100\namplitude = 0.001\nperiod = 1.0\nstarts = 50000000\n",
    );
    refused(
        &run_guarded(&["run", s(&f), "--format", "json"]),
        &[
            "fang.toml:7:1: key `starts`",
            "starts = 50000000",
            &format!("limit of {}", limits::FANG_MAX_STARTS),
        ],
    );

    // 5. simulate, period = 1e-300, phase-step = -0.0: the integrator failed with no file,
    //    line or key; now the input is named, in the file and on the command line
    let f = scenario(
        d,
        "tiny.toml",
        "command = \"simulate\"\nsegments = 5\nlength = 1.0\np = 2\namplitude = 0.3\nphase-step = -0.0\nperiod = 1e-300\nperiods = 2\n",
    );
    refused(
        &run_guarded(&["run", s(&f), "--format", "json"]),
        &[
            "tiny.toml:7:1: key `period`",
            "period = 1e-300",
            "too small",
            "period ≥ 1e-9",
        ],
    );
    refused(
        &run_guarded(&[
            "simulate",
            "--segments",
            "5",
            "--length",
            "1",
            "--p",
            "2",
            "--amplitude",
            "0.3",
            "--phase-step",
            "-0.0",
            "--period",
            "1e-300",
            "--periods",
            "2",
        ]),
        &["option --period", "too small"],
    );
    // 6. simulate, period = 1e308: the end time overflowed ("non-finite x0 at inf"); now the
    //    period is refused above its limit, naming the key, and a period at the limit runs
    let f = scenario(
        d,
        "huge.toml",
        "command = \"simulate\"\nsegments = 3\nlength = 1.0\np = 2\namplitude = 0.1\nphase-step = 1.0\nperiod = 1e308\nperiods = 5\n",
    );
    refused(
        &run_guarded(&["run", s(&f), "--format", "json"]),
        &[
            "huge.toml:7:1: key `period`",
            "period = 1e308",
            "too large",
            &format!("period ≤ {:e}", limits::SIMULATE_MAX_PERIOD),
        ],
    );
    let at_max = json(&[
        "simulate",
        "--segments",
        "5",
        "--length",
        "1",
        "--p",
        "2",
        "--amplitude",
        "0.3",
        "--phase-step",
        "0.6",
        "--period",
        &limits::SIMULATE_MAX_PERIOD.to_string(),
        "--periods",
        "2",
        "--format",
        "json",
    ]);
    assert!((num(&at_max, "displacement_per_period") - dpp).abs() <= 1e-8 * dpp);
    // the limit is not above what the integrator does: a period at it runs
    let at_limit = json(&[
        "simulate",
        "--segments",
        "5",
        "--length",
        "1",
        "--p",
        "2",
        "--amplitude",
        "0.3",
        "--phase-step",
        "0.6",
        "--period",
        &limits::SIMULATE_MIN_PERIOD.to_string(),
        "--periods",
        "2",
        "--format",
        "json",
    ]);
    assert!((num(&at_limit, "displacement_per_period") - dpp).abs() <= 1e-8 * dpp);
}

/// The caps on work that cannot finish are stated in `--help` and enforced, naming the option.
#[test]
fn caps_are_stated_in_help_and_enforced() {
    let help = |sub: &str| String::from_utf8(ok(&[sub, "--help"]).stdout).unwrap();
    let fang = help("fang");
    assert!(
        fang.contains(&format!("N ≤ {}", limits::FANG_MAX_SEGMENTS)),
        "{fang}"
    );
    assert!(
        fang.contains(&format!("at most {}", limits::FANG_MAX_STARTS)),
        "{fang}"
    );
    let opt = help("optimize");
    assert!(
        opt.contains(&format!("N·K ≤ {}", limits::OPTIMIZE_MAX_UNKNOWNS)),
        "{opt}"
    );
    assert!(
        opt.contains(&format!("at most {}", limits::OPTIMIZE_MAX_ITERATIONS)),
        "{opt}"
    );
    let gait = help("gait");
    assert!(
        gait.contains(&format!("N ≤ {}", limits::DENSE_MAX_SEGMENTS)),
        "{gait}"
    );
    let wave = help("wave");
    assert_eq!(limits::WAVE_MAX_SAMPLES, 1_000_000);
    assert!(wave.contains("at most 10⁶"), "{wave}");
    assert!(
        wave.contains(&format!(
            "at most {} wave periods",
            limits::WAVE_MAX_PERIODS
        )),
        "{wave}"
    );
    let sim = help("simulate");
    assert!(
        sim.contains(&format!("at least {:e}", limits::SIMULATE_MIN_PERIOD)),
        "{sim}"
    );
    let top = String::from_utf8(ok(&["--help"]).stdout).unwrap();
    assert!(
        top.contains("Exit status") && top.contains("3 a sweep"),
        "{top}"
    );

    let over = |x: usize| (x + 1).to_string();
    let fang_args = |n: &str, starts: &str| {
        run(&[
            "fang",
            "--segments",
            n,
            "--length",
            "1",
            "--p",
            "3",
            "--amplitude",
            "0.1",
            "--period",
            "1",
            "--starts",
            starts,
        ])
    };
    refused(
        &fang_args(&over(limits::FANG_MAX_SEGMENTS), "2"),
        &["option --segments", "limit of"],
    );
    refused(
        &fang_args("5", &over(limits::FANG_MAX_STARTS)),
        &["option --starts", "limit of"],
    );
    let optimize = |n: &str, k: &str, it: &str| {
        run(&[
            "optimize",
            "--segments",
            n,
            "--length",
            "1",
            "--p",
            "3",
            "--w",
            "1",
            "--cost",
            "0.1",
            "--harmonics",
            k,
            "--max-iterations",
            it,
        ])
    };
    refused(
        &optimize("4", "251", "100"),
        &["option --harmonics", "4 × 251"],
    );
    refused(
        &optimize("501", "2", "100"),
        &["option --segments", "501 × 2"],
    );
    refused(
        &optimize("4", "2", &over(limits::OPTIMIZE_MAX_ITERATIONS)),
        &["option --max-iterations", "limit of"],
    );
    refused(
        &run(&[
            "gait",
            "--segments",
            &over(limits::DENSE_MAX_SEGMENTS),
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            "1",
            "--solver",
            "dense",
        ]),
        &["option --segments", "dense solver", "structured"],
    );
    let wave = |t_end: &str, samples: &str| {
        run(&[
            "wave",
            "--shape",
            "smooth",
            "--amplitude",
            "0.6",
            "--speed",
            "1.5",
            "--length",
            "1",
            "--p",
            "2",
            "--t-end",
            t_end,
            "--samples",
            samples,
            "--format",
            "json",
        ])
    };
    refused(
        &wave("1", &over(limits::WAVE_MAX_SAMPLES)),
        &["option --samples", "limit of"],
    );
    // issue 16 §3: `wave --t-end 1e9` failed with "adaptive quadrature did not converge"
    refused(
        &wave("1e9", "401"),
        &[
            "option --t-end",
            "t-end = 1000000000",
            "the limit is 100 periods",
        ],
    );
    // just inside the limit it runs, and agrees with the closed form of the paper
    let period = 1.0 / 1.5;
    let inside = wave(
        &(0.99 * limits::WAVE_MAX_PERIODS * period).to_string(),
        "401",
    );
    assert!(
        inside.status.success(),
        "{}",
        String::from_utf8_lossy(&inside.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&inside.stdout).unwrap();
    let cf = num(&v["closed_form"], "mean_velocity");
    assert!((num(&v, "mean_velocity") - cf).abs() <= 1e-8 * cf.abs());
}

/// Issue 16 §2: zero motion is `direction: none`, without a warning about a relative
/// disagreement of two numbers that are both zero to the integrator's accuracy.
#[test]
fn zero_motion_has_no_direction_and_no_warning() {
    let sim = |p: &str| {
        run(&[
            "simulate",
            "--segments",
            "10",
            "--length",
            "1",
            "--p",
            p,
            "--amplitude",
            "0.3",
            "--phase-step",
            "0.6",
            "--period",
            "1",
            "--periods",
            "5",
            "--format",
            "json",
        ])
    };
    let out = sim("1");
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("warning"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["direction"], "none");
    assert_eq!(v["wave_direction"], "left");
    // the spurious motion is below the integrator's absolute tolerance rtol · L · N · ρ
    assert!(num(&v, "displacement_per_period").abs() <= 1e-10 * 10.0 * 0.3);
    // just off p = 1 the motion is real and has its direction (prograde below 1, retrograde
    // above, against a wave moving left)
    for (p, dir) in [("0.99", "prograde"), ("1.01", "retrograde")] {
        let out = sim(p);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["direction"], dir, "p = {p}: {v}");
        assert!(
            out.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// Issue 16 §2: an option that does not apply is an error naming it.
#[test]
fn options_that_do_not_apply_are_errors() {
    let wave = |extra: &[&str]| {
        let mut a = vec![
            "wave", "--speed", "1", "--length", "1", "--p", "2", "--t-end", "1",
        ];
        a.extend_from_slice(extra);
        run(&a)
    };
    refused(
        &wave(&["--shape", "smooth", "--amplitude", "0.5", "--xi", "0.3"]),
        &["option --xi", "square"],
    );
    refused(
        &wave(&["--shape", "smooth", "--amplitude", "0.5", "--cos", "0.1"]),
        &["option --cos", "fourier"],
    );
    refused(
        &wave(&[
            "--shape",
            "fourier",
            "--amplitude",
            "0.5",
            "--cos",
            "0.1",
            "--sin",
            "0",
        ]),
        &["option --amplitude", "fourier"],
    );
    refused(
        &run(&[
            "gait",
            "--segments",
            "8",
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            "0",
            "--periodic",
            "--solver",
            "dense",
        ]),
        &["option --solver", "periodic"],
    );
    let sim = [
        "simulate",
        "--segments",
        "5",
        "--length",
        "1",
        "--p",
        "2",
        "--amplitude",
        "0.3",
        "--phase-step",
        "0.6",
        "--period",
        "1",
        "--periods",
        "2",
        "--interpolation",
        "linear",
    ];
    refused(&run(&sim), &["option --interpolation", "gait-csv"]);
    let dir = tempfile::tempdir().unwrap();
    let f = scenario(
        dir.path(),
        "interp.toml",
        "command = \"simulate\"\nsegments = 5\nlength = 1.0\np = 2\namplitude = 0.3\nphase-step = 0.6\nperiod = 1.0\nperiods = 2\ninterpolation = \"cubic\"\n",
    );
    refused(
        &run(&["run", s(&f)]),
        &["interp.toml:9:1: key `interpolation`", "gait-csv"],
    );
    let lc = |extra: &[&str]| {
        let mut a = vec!["load-curve", "--length", "1", "--p", "20"];
        a.extend_from_slice(extra);
        run(&a)
    };
    refused(
        &lc(&[
            "--segments",
            "5",
            "--amplitude",
            "0.3",
            "--phase-step",
            "0.6",
            "--period",
            "1",
            "--eigen-gait",
        ]),
        &["option --eigen-gait", "coefficients-json"],
    );
    // a gait from `optimize` is optimal at its p and length: another is an error
    let opt = dir.path().join("opt");
    ok(&[
        "optimize",
        "--segments",
        "4",
        "--length",
        "1",
        "--p",
        "20",
        "--w",
        "1",
        "--cost",
        "0.05",
        "--harmonics",
        "1",
        "--out",
        s(&opt),
    ]);
    let summary = opt.join("summary.json");
    let with = |p: &str, l: &str| {
        run(&[
            "load-curve",
            "--coefficients-json",
            s(&summary),
            "--length",
            l,
            "--p",
            p,
            "--format",
            "json",
        ])
    };
    assert!(with("20", "1").status.success());
    refused(&with("5", "1"), &["option --p", "p = 5", "p = 20"]);
    refused(
        &with("20", "2"),
        &["option --length", "length = 2", "length = 1"],
    );
}

/// Issue 16 §2: `gait --periodic` computes its residual (it printed 0.0).
#[test]
fn periodic_gait_reports_a_computed_residual() {
    for (n, w, b) in [
        ("8", "10", "dissipation"),
        ("30", "0", "dissipation"),
        ("25", "1", "identity"),
    ] {
        let v = json(&[
            "gait",
            "--segments",
            n,
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            w,
            "--b",
            b,
            "--periodic",
            "--format",
            "json",
        ]);
        let r = num(&v, "residual");
        // rounding of O(N) products against ‖V‖_F ‖e‖
        assert!(r <= 1e-13, "N = {n}: residual {r:e}");
    }
}

/// Issue 16 §5, the fuzzer's `scenario` timeout: a square wave at p = inf sampled at whole wave
/// periods hung (the outer quadrature bisected the rounding noise of ẋ1 ≈ 0 on a sliver
/// `[4.4e-16, 8.9e-16]` of reduced time). Every committed `scenario` finding runs through
/// `peristalsis run` without a panic; the whole-period one gives the closed form: at p = inf the
/// contracted band (ε = −δ, length ξ) grips, the body is still while the band is inside and
/// moves at −2δc once it touches X = 0, so x1(kλ/c) = −2δξk exactly.
#[test]
fn fuzzed_scenarios_run_and_square_wave_at_whole_periods_is_exact() {
    let dir = common::root().join("fuzz/regressions/scenario");
    let mut seen = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        let out = run_guarded(&["run", s(&path), "--format", "json"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            matches!(out.status.code(), Some(0) | Some(1)) && !err.contains("panicked"),
            "{}: status {:?}: {err}",
            path.display(),
            out.status
        );
        seen += 1;
    }
    assert!(seen >= 2, "the committed findings are missing from {dir:?}");
    let out = run_guarded(&[
        "wave",
        "--shape",
        "square",
        "--amplitude",
        "0.6",
        "--xi",
        "0.2",
        "--speed",
        "1.5",
        "--length",
        "1",
        "--p",
        "inf",
        "--t-end",
        "8",
        "--samples",
        "13",
        "--format",
        "csv",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 13);
    let (delta, xi) = (0.6, 0.2);
    for (k, row) in rows.iter().enumerate() {
        let exact = -2.0 * delta * xi * k as f64;
        // t = 8k/12 carries a rounding error of one ulp of t, moved at |ẋ1| ≤ 2δc
        let bound = 8.0 * f64::EPSILON * (1.0 + exact.abs()) + 4.0 * f64::EPSILON * 8.0 * 1.8;
        assert!(
            (row[1] - exact).abs() <= bound,
            "k = {k}: x1 = {} vs {exact}",
            row[1]
        );
    }
}

/// The `scenario_wide` fuzz finding of the CI run on 80c85de: a Fourier profile of 8192
/// harmonics (any count was accepted) spent its time in the grid search for the stationary
/// points, 64·K points of K terms each, before any quadrature; a smooth wave of wavelength
/// L/1000 ran for minutes. Both counts are now bounded (`WAVE_MAX_FEATURES`) and refused
/// before the profile is built, naming the key; at the limit a scenario still runs.
#[test]
fn wave_fields_with_too_many_stationary_points_are_refused() {
    assert_eq!(limits::WAVE_MAX_FEATURES, 256.0);
    let help = String::from_utf8(run(&["wave", "--help"]).stdout).unwrap();
    assert!(help.contains("at most 64 harmonics"), "{help}");
    assert!(help.contains("λ ≥ L/127"), "{help}");
    let dir = tempfile::tempdir().unwrap();
    let fourier = |k: usize, extra: &str| {
        let c = vec![format!("{:?}", 0.3 / k as f64); k].join(", ");
        format!(
            "command = \"wave\"\nshape = \"fourier\"\ncos = [{c}]\nsin = [{c}]\nspeed = 1.0\nlength = 1.0\np = 10\nt-end = 2.0\n{extra}"
        )
    };
    for k in [65, 8192] {
        let path = scenario(dir.path(), &format!("k{k}.toml"), &fourier(k, ""));
        let err = refused(
            &run_guarded(&["run", s(&path), "--format", "json"]),
            &[
                &format!("k{k}.toml:3"),
                "cos",
                &format!("{k} harmonics"),
                "the limit is 256",
            ],
        );
        assert!(err.contains("eq. (5)"), "{err}");
    }
    let smooth = |wavelength: &str| {
        run_guarded(&[
            "wave",
            "--shape",
            "smooth",
            "--amplitude",
            "0.3",
            "--speed",
            "1",
            "--length",
            "1",
            "--wavelength",
            wavelength,
            "--p",
            "2",
            "--t-end",
            "0.01",
            "--samples",
            "2",
            "--format",
            "json",
        ])
    };
    refused(
        &smooth("0.001"),
        &[
            "option --wavelength",
            "wavelength = 0.001",
            "the limit is 256",
        ],
    );
    // L/λ = 127: 2 · (127 + 1) = 256, at the limit, runs
    let at = smooth(&(1.0 / 127.0).to_string());
    assert!(
        at.status.success(),
        "{}",
        String::from_utf8_lossy(&at.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&at.stdout).unwrap();
    assert!(num(&v, "mean_velocity").is_finite());
}

/// The gait's nonlinear check is a quadrature whose rounding floor is first order in the
/// amplitude while the displacement is second order: at `--cost 1e-280` it printed 1.6e-157 for
/// a predicted 1.3e-281. Below the floor the check is not evaluated and says why; at a small but
/// resolvable cost it is evaluated and agrees with the prediction to the O(ρ) of the expansion.
#[test]
fn nonlinear_check_is_skipped_below_its_rounding_floor() {
    let gait = |cost: &str| {
        json(&[
            "gait",
            "--segments",
            "5",
            "--length",
            "1",
            "--p",
            "10",
            "--w",
            "1",
            "--cost",
            cost,
            "--format",
            "json",
        ])
    };
    let tiny = gait("1e-280");
    assert!(
        tiny.get("nonlinear_displacement_per_period")
            .is_none_or(|v| v.is_null()),
        "{tiny}"
    );
    let note = tiny["nonlinear_note"].as_str().expect("a note");
    assert!(note.contains("rounding floor"), "{note}");
    let small = gait("1e-8");
    let (lin, non) = (
        num(&small, "displacement_per_period"),
        num(&small, "nonlinear_displacement_per_period"),
    );
    let rho = small["moduli"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .fold(0.0, f64::max);
    assert!(
        (non - lin).abs() <= 10.0 * rho * lin.abs(),
        "{non:e} vs {lin:e}, ρ = {rho:e}"
    );
}
