//! End-to-end tests of the `peristalsis` binary: the JSON contract, scenario files, output
//! files, and bad input (clear message, non-zero exit, nothing written).

mod common;
use common::{fails_with, json, num, ok, root, run};

use serde_json::Value;

const SMOOTH: [&str; 14] = [
    "wave",
    "--shape",
    "smooth",
    "--amplitude",
    "0.6",
    "--speed",
    "1.5",
    "--length",
    "1",
    "--t-end",
    "4",
    "--format",
    "json",
    "--p",
];

#[test]
fn wave_json_matches_the_papers_newtonian_closed_form() {
    let mut a = SMOOTH.to_vec();
    a.push("0");
    let v = json(&a);
    // x1(t) = −(ε₀L/2π) sin(2πct/L) + ε₀² c t / 2, at t = 4 (sin(12π) = 0)
    let exact =
        0.36 * 1.5 * 4.0 / 2.0 - 0.6 / std::f64::consts::TAU * (std::f64::consts::TAU * 6.0).sin();
    assert!((num(&v, "x_final") - exact).abs() < 1e-9, "{v}");
    assert!((num(&v, "mean_velocity") - 0.27).abs() < 1e-9);
    assert_eq!(v["direction"], "prograde");
}

#[test]
fn wave_square_p_inf_grips_on_the_contracted_part() {
    let v = json(&[
        "wave",
        "--shape",
        "square",
        "--amplitude",
        "0.6",
        "--xi",
        "0.5",
        "--speed",
        "1.5",
        "--length",
        "1",
        "--p",
        "inf",
        "--t-end",
        "1",
        "--format",
        "json",
    ]);
    // A = 0, B = −2δc while ct mod L > L − ξ: mean −2δc·ξ/L = −0.9; x1(1) = −2δc·(t − (L−ξ)/c) for t in [β, ...]
    assert!((num(&v, "mean_velocity") + 0.9).abs() < 1e-9);
    assert_eq!(v["p"], "inf");
    assert_eq!(v["direction"], "retrograde");
    // t = 1: one full period β = 2/3 (−0.6) plus τ = 1/3 = α: A-phase only, no motion
    assert!((num(&v, "x_final") + 0.6).abs() < 1e-9, "{v}");
}

#[test]
fn simulate_json_holds_the_contract_and_agrees_with_its_quadrature_check() {
    let v = json(&[
        "simulate",
        "--segments",
        "10",
        "--length",
        "1",
        "--p",
        "3",
        "--amplitude",
        "0.2",
        "--phase-step",
        "0.7",
        "--period",
        "2",
        "--periods",
        "4",
        "--format",
        "json",
    ]);
    let d = num(&v, "displacement");
    let dpp = num(&v, "displacement_per_period");
    assert!((d - 4.0 * dpp).abs() <= 1e-12 * d.abs());
    let q = num(&v, "quadrature_displacement_per_period");
    assert!((dpp - q).abs() <= 1e-8 * q.abs(), "{dpp} vs {q}");
    assert_eq!(v["wave_direction"], "left");
    assert_eq!(v["direction"], "retrograde");
    assert!(dpp > 0.0);
}

#[test]
fn scenario_file_equals_the_flags() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.toml");
    std::fs::write(
        &f,
        "command = \"wave\"\nshape = \"smooth\"\namplitude = 0.6\nspeed = 1.5\nlength = 1\np = 2\nt-end = 4\n",
    )
    .unwrap();
    let from_file = run(&["run", f.to_str().unwrap(), "--format", "json"]);
    let mut a = SMOOTH.to_vec();
    a.push("2");
    let from_flags = run(&a);
    assert!(from_file.status.success());
    assert_eq!(from_file.stdout, from_flags.stdout, "byte-identical JSON");
}

#[test]
fn every_shipped_scenario_runs() {
    let mut files = Vec::new();
    for d in ["configs", "configs/fig4", "configs/fig5"] {
        for e in std::fs::read_dir(root().join(d)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                files.push(p);
            }
        }
    }
    assert!(files.len() >= 14);
    let tmp = tempfile::tempdir().unwrap();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        if text.contains("\n[grid]") {
            // a sweep file: `run` points to `sweep`, and the sweep writes its CSV and heatmap
            let out = run(&["run", f.to_str().unwrap()]);
            assert!(!out.status.success());
            assert!(String::from_utf8_lossy(&out.stderr).contains("peristalsis sweep"));
            let dir = tmp.path().join(f.file_stem().unwrap());
            let out = run(&["sweep", f.to_str().unwrap(), "--out", dir.to_str().unwrap()]);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(dir.join("sweep.csv").exists());
            // a heatmap for a 2D grid only
            let grid = text.split("\n[grid]").nth(1).unwrap();
            let grid = grid.split("\n[").next().unwrap();
            let axes = grid
                .lines()
                .filter(|l| l.contains('=') && !l.trim_start().starts_with('#'))
                .count();
            assert_eq!(
                dir.join("heatmap.png").exists(),
                axes == 2,
                "{}",
                f.display()
            );
            continue;
        }
        let v = json(&["run", f.to_str().unwrap(), "--format", "json"]);
        // every computation reports how far the body goes: per period, or as Fang's u_s
        let key = if v["command"] == "fang" {
            "fang_speed"
        } else {
            "displacement_per_period"
        };
        assert!(v.get(key).is_some(), "{}", f.display());
    }
}

#[test]
fn out_writes_csv_and_json_and_leaves_other_files_alone() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("notes.txt"), "mine").unwrap();
    let out = dir.path().to_str().unwrap();
    let v = json(&[
        "simulate",
        "--segments",
        "4",
        "--length",
        "1",
        "--p",
        "0",
        "--amplitude",
        "0.1",
        "--phase-step",
        "1",
        "--period",
        "1",
        "--periods",
        "3",
        "--samples-per-period",
        "20",
        "--format",
        "json",
        "--out",
        out,
    ]);
    let csv = std::fs::read_to_string(dir.path().join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,x0,xN,velocity"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 61);
    assert!((rows[60][1] - num(&v, "displacement")).abs() < 1e-15);
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary, v);
    assert_eq!(
        std::fs::read_to_string(dir.path().join("notes.txt")).unwrap(),
        "mine"
    );
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 3, "no temporary files left: {names:?}");
}

#[test]
fn gait_csv_replays_a_log_and_reports_bad_rows() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("log.csv");
    // IPD gait sampled at 400 points: must reproduce the analytic simulation
    let mut s = String::from("t,eps_1,eps_2,eps_3\n");
    for j in 0..400 {
        let t = j as f64 / 400.0;
        let e: Vec<String> = (1..=3)
            .map(|n| {
                format!(
                    "{:?}",
                    0.2 * (std::f64::consts::TAU * t + n as f64 * 0.9).sin()
                )
            })
            .collect();
        s.push_str(&format!("{t:?},{}\n", e.join(",")));
    }
    std::fs::write(&good, s).unwrap();
    let base = [
        "--length",
        "1",
        "--p",
        "2",
        "--period",
        "1",
        "--periods",
        "1",
        "--format",
        "json",
    ];
    let mut a = vec!["simulate", "--gait-csv", good.to_str().unwrap()];
    a.extend(base);
    let from_log = num(&json(&a), "displacement");
    let mut b = vec![
        "simulate",
        "--segments",
        "3",
        "--amplitude",
        "0.2",
        "--phase-step",
        "0.9",
    ];
    b.extend(base);
    let analytic = num(&json(&b), "displacement");
    assert!(
        (from_log - analytic).abs() < 1e-7 * analytic.abs(),
        "{from_log} vs {analytic}"
    );

    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, "t,eps_1\n0,0.1\n0.5,abc\n").unwrap();
    let mut c = vec!["simulate", "--gait-csv", bad.to_str().unwrap()];
    c.extend(base);
    fails_with(&c, &["bad.csv:3", "eps_1", "abc"]);
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    let sim = || {
        let mut a = vec![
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
            "0.5",
            "--period",
            "1",
            "--periods",
            "2",
            "--out",
        ];
        a.push(o);
        a
    };
    let mut a = sim();
    a[8] = "1.2";
    fails_with(&a, &["--amplitude", "segment", "ε = -1.2", "t = "]);
    let mut a = sim();
    a[2] = "0";
    fails_with(&a, &["--segments", "N ≥ 1"]);
    let mut a = sim();
    a[4] = "-1";
    fails_with(&a, &["--length", "> 0"]);
    let mut a = sim();
    a[6] = "-1";
    fails_with(&a, &["p = -1", "[0, ∞]"]);
    let mut a = sim();
    a[6] = "NaN";
    fails_with(&a, &["p = NaN"]);
    let mut a = sim();
    a[12] = "0";
    fails_with(&a, &["--period", "> 0"]);
    let mut a = sim();
    a[12] = "-2";
    fails_with(&a, &["--period", "> 0"]);
    assert!(!out.exists(), "a failed run created its output directory");

    let f = dir.path().join("typo.toml");
    std::fs::write(&f, "command = \"wave\"\nshape = \"smooth\"\namplitude = 0.6\nspeeed = 1.5\nlength = 1\np = 0\nt-end = 1\n").unwrap();
    fails_with(
        &["run", f.to_str().unwrap()],
        &["typo.toml:4:1", "speeed", "`speed`", "`t-end`"],
    );
    std::fs::write(&f, "command = \"wave\"\nshape = \"smooth\"\namplitude = 1.5\nspeed = 1.5\nlength = 1\np = 0\nt-end = 1\n").unwrap();
    fails_with(
        &["run", f.to_str().unwrap()],
        &["typo.toml:3", "amplitude", "X = ", "t = "],
    );
    std::fs::write(&f, "command = \"crawl\"\n").unwrap();
    fails_with(
        &["run", f.to_str().unwrap()],
        &["unknown command", "\"wave\""],
    );
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["wave", "simulate", "run"] {
        let out = run(&[sub, "--help"]);
        assert!(out.status.success());
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}

fn arr(v: &Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("{key} missing"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn gait_json_holds_the_contract() {
    let v = json(&[
        "gait",
        "--segments",
        "15",
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "1",
        "--format",
        "json",
    ]);
    let lambda = num(&v, "eigenvalue");
    assert_eq!(v["harmonic"], 1);
    let moduli = arr(&v, "moduli");
    let phases = arr(&v, "phases");
    let steps = arr(&v, "phase_steps");
    assert_eq!((moduli.len(), phases.len(), steps.len()), (15, 15, 14));
    // Δx0 = λ c T / 2π with c = T = 1
    assert!(
        (num(&v, "displacement_per_period") - lambda / std::f64::consts::TAU).abs()
            < 1e-12 * lambda
    );
    for i in 0..15 {
        assert!((moduli[i] - moduli[14 - i]).abs() < 1e-10 * moduli[i]);
    }
    for i in 0..14 {
        assert!((steps[i] - steps[13 - i]).abs() < 1e-9);
        let d = (phases[i + 1] - phases[i] - steps[i]).rem_euclid(std::f64::consts::TAU);
        assert!(!(1e-9..=std::f64::consts::TAU - 1e-9).contains(&d));
    }
    let ipd = &v["ipd"];
    for k in ["rho", "step", "theta0", "max_relative_error"] {
        assert!(ipd[k].as_f64().is_some(), "ipd.{k}");
    }
    assert!(num(&v, "residual") < 1e-12);
    // the left-moving gait: same moduli, opposite steps and displacement
    let l = json(&[
        "gait",
        "--segments",
        "15",
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "1",
        "--direction",
        "left",
        "--format",
        "json",
    ]);
    assert!(
        (num(&l, "displacement_per_period") + num(&v, "displacement_per_period")).abs() < 1e-15
    );
    let lsteps = arr(&l, "phase_steps");
    assert!(
        lsteps
            .iter()
            .zip(&steps)
            .all(|(a, b)| (a + b).abs() < 1e-12)
    );
}

#[test]
fn gait_out_writes_segment_and_field_tables() {
    let dir = tempfile::tempdir().unwrap();
    let o = dir.path().to_str().unwrap();
    let cfg = root().join("configs/fig7_gait_n25.toml");
    let out = run(&["run", cfg.to_str().unwrap(), "--out", o]);
    assert!(out.status.success());
    let field = std::fs::read_to_string(dir.path().join("field.csv")).unwrap();
    assert_eq!(
        field.lines().next(),
        Some("t,segment,x_left,x_right,strain")
    );
    assert_eq!(field.lines().count(), 1 + 101 * 25);
    let gait = std::fs::read_to_string(dir.path().join("gait.csv")).unwrap();
    assert_eq!(gait.lines().count(), 26);
    assert!(dir.path().join("summary.json").exists());
}

/// Per-period sample counts share one name: gait's `--field-samples` is also
/// `--samples-per-period` (simulate's name), on the command line and in TOML.
#[test]
fn gait_samples_per_period_is_field_samples() {
    let field = |args: &[&str], toml: Option<&str>| {
        let dir = tempfile::tempdir().unwrap();
        let o = dir.path().join("out");
        let o = o.to_str().unwrap();
        let out = match toml {
            Some(text) => {
                let f = dir.path().join("s.toml");
                std::fs::write(&f, text).unwrap();
                run(&["run", f.to_str().unwrap(), "--out", o])
            }
            None => {
                let mut a = vec![
                    "gait",
                    "--segments",
                    "6",
                    "--length",
                    "1",
                    "--p",
                    "3",
                    "--w",
                    "1",
                    "--out",
                    o,
                ];
                a.extend_from_slice(args);
                run(&a)
            }
        };
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::read_to_string(std::path::Path::new(o).join("field.csv")).unwrap()
    };
    let reference = field(&["--field-samples", "7"], None);
    assert_eq!(reference.lines().count(), 1 + 8 * 6);
    assert_eq!(field(&["--samples-per-period", "7"], None), reference);
    let toml =
        "command = \"gait\"\nsegments = 6\nlength = 1\np = 3\nw = 1\nsamples-per-period = 7\n";
    assert_eq!(field(&[], Some(toml)), reference);
}

#[test]
fn gait_bad_input_says_why() {
    let base = ["gait", "--segments", "6", "--length", "1", "--p"];
    let mut a = base.to_vec();
    a.extend(["1", "--w", "1"]);
    fails_with(&a, &["--p", "p = 1", "V = 0"]);
    let mut a = base.to_vec();
    a.extend(["3", "--w", "-100"]);
    fails_with(&a, &["--w", "not positive definite", "G"]);
    let mut a = base.to_vec();
    a.extend(["3", "--w", "1", "--a", "zero", "--b", "zero"]);
    fails_with(&a, &["cannot both be zero"]);
    fails_with(
        &[
            "gait",
            "--segments",
            "1",
            "--length",
            "1",
            "--w",
            "1",
            "--p",
            "3",
        ],
        &["--segments", "N ≥ 2"],
    );
    fails_with(
        &[
            "gait",
            "--segments",
            "6",
            "--length",
            "1",
            "--w",
            "1",
            "--p",
            "inf",
        ],
        &["--p", "finite"],
    );
}

#[test]
fn gait_periodic_is_exact_peristalsis() {
    for (n, w) in [(8usize, 10.0f64), (30, 0.0), (25, 1.0)] {
        let (ns, ws) = (n.to_string(), w.to_string());
        let v = json(&[
            "gait",
            "--segments",
            &ns,
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            &ws,
            "--periodic",
            "--format",
            "json",
        ]);
        let k = v["wavenumber"].as_u64().unwrap() as usize;
        assert!(k >= 1 && k <= n / 2);
        let kappa = num(&v, "wavenumber_formula");
        assert!(
            k == (kappa.floor() as usize).max(1) || k == (kappa.ceil() as usize).min(n / 2),
            "k={k} κ={kappa}"
        );
        let moduli = arr(&v, "moduli");
        assert!(
            moduli
                .iter()
                .all(|m| (m - moduli[0]).abs() <= 1e-12 * moduli[0])
        );
        let step = std::f64::consts::TAU * k as f64 / n as f64;
        for s in arr(&v, "phase_steps") {
            assert!((s.abs() - step).abs() < 1e-12, "{s} vs ±{step}");
        }
        assert!(v["ipd"]["max_relative_error"].as_f64().unwrap() < 1e-12);
    }
    // w = 0: one wave every three segments
    let v = json(&[
        "gait",
        "--segments",
        "30",
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "0",
        "--periodic",
        "--format",
        "json",
    ]);
    assert_eq!(v["wavenumber"], 10);
}

#[test]
fn gait_solvers_band_and_summary() {
    let base = [
        "gait",
        "--segments",
        "60",
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "1",
        "--format",
        "json",
    ];
    let with = |extra: &[&str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        json(&v)
    };
    let d = with(&["--solver", "dense"]);
    let s = with(&["--solver", "structured"]);
    let auto = with(&[]);
    assert_eq!(d["solver"], "dense");
    assert_eq!(s["solver"], "structured");
    assert_eq!(auto["solver"], "structured"); // N = 60 ≥ the auto threshold
    let (ld, ls) = (num(&d, "eigenvalue"), num(&s, "eigenvalue"));
    assert!((ld - ls).abs() <= 1e-12 * ld, "{ld} vs {ls}");
    assert!(num(&s, "residual") <= 1e-10 && num(&d, "residual") <= 1e-10);
    for i in 0..60 {
        let (a, b) = (
            d["moduli"][i].as_f64().unwrap(),
            s["moduli"][i].as_f64().unwrap(),
        );
        assert!((a - b).abs() <= 1e-8 * a.max(1e-3));
    }
    // the band: K eigenvalues, best first, the first the optimum, and the gap after them
    let b = with(&["--band", "3"]);
    let ev: Vec<f64> = b["band"]["eigenvalues"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(ev.len(), 3);
    assert!((ev[0] - ls).abs() <= 1e-12 * ls && ev[0] > ev[1] && ev[1] > ev[2]);
    let next = num(&b["band"], "next_eigenvalue");
    assert!(next < ev[2]);
    assert!((num(&b["band"], "gap_after") - (ev[2] - next) / ev[0]).abs() <= 1e-12);
    assert_eq!(b["band"]["moduli"].as_array().unwrap().len(), 3);
    // --summary drops the per-segment arrays; --out still writes them as CSV
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    let sm = with(&["--band", "3", "--summary", "--out", out]);
    assert!(sm.get("moduli").is_none() && sm["band"].get("moduli").is_none());
    assert!(sm["ipd"].get("relative_errors").is_none());
    assert_eq!(num(&sm, "eigenvalue"), num(&b, "eigenvalue"));
    let gait_csv = std::fs::read_to_string(dir.path().join("gait.csv")).unwrap();
    assert_eq!(gait_csv.lines().count(), 61);
    let band_csv = std::fs::read_to_string(dir.path().join("band.csv")).unwrap();
    assert_eq!(band_csv.lines().count(), 1 + 3 * 60);
    assert!(!dir.path().join("field.csv").exists());
    // bad input
    fails_with(&[&base[..], &["--band", "0"]].concat(), &["band", "1 ≤ K"]);
    fails_with(&[&base[..], &["--band", "31"]].concat(), &["band", "⌊N/2⌋"]);
    fails_with(
        &[&base[..], &["--band", "2", "--periodic"]].concat(),
        &["--band", "periodic"],
    );
    fails_with(&[&base[..], &["--solver", "fast"]].concat(), &["fast"]);
    // the help states the threshold that `auto` uses
    let help = String::from_utf8(ok(&["gait", "--help"]).stdout).unwrap();
    let threshold = format!("N ≥ {} segments", peristalsis_optim::AUTO_THRESHOLD);
    assert!(help.contains(&threshold), "{help}");
    // the identity cost at N = 10⁵ (an inconsistent eigenpair by the u-form before the
    // skew-circulant form): residual at rounding, λ within 2/N² of the continuum limit
    // (p − 1)L/(2u*), tan u* = −u*/3 (u* = 2.455643862879440; suite test for the rate)
    let n: u64 = 100_000;
    let id = json(&[
        "gait",
        "--segments",
        &n.to_string(),
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "1",
        "--b",
        "identity",
        "--summary",
        "--format",
        "json",
    ]);
    assert_eq!(id["solver"], "structured");
    // closed-form entries and a residual sweep over N terms: the probabilistic rounding bound
    // c·√N·ε with c = 4.5 (the suite's `identity_cost_eigenpairs_stay_at_rounding`)
    assert!(
        num(&id, "residual") <= 1e-15 * (n as f64).sqrt(),
        "{}",
        id["residual"]
    );
    let limit = 99.0 / (2.0 * 2.455_643_862_879_44);
    let rel = (limit - num(&id, "eigenvalue")) / limit;
    assert!(rel > 0.0 && rel <= 2.0 / (n * n) as f64, "{rel:e}");
}

/// `PERISTALSIS_KERNEL` forces the structured solver's kernel: every kernel this CPU runs gives
/// the gait of auto (λ within 1e-12 relative: at N = 1000 each kernel's eigenvalue lies within
/// 3.6e-15 of the exact one by the suite's a-posteriori bound; residual within the solver's
/// requirement 1e-10); a kernel the CPU lacks and an unknown name are clear errors.
#[test]
fn gait_kernel_is_chosen_by_the_environment() {
    use peristalsis_optim::{KERNEL_ENV, Kernel};
    let args = [
        "gait",
        "--segments",
        "1000",
        "--length",
        "1",
        "--p",
        "100",
        "--w",
        "1",
        "--solver",
        "structured",
        "--summary",
        "--format",
        "json",
    ];
    let with = |value: &str| {
        common::bin()
            .env(KERNEL_ENV, value)
            .args(args)
            .output()
            .expect("spawn peristalsis")
    };
    let parse = |out: &std::process::Output| -> Value {
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("one JSON object on stdout")
    };
    let auto = parse(&with("auto"));
    let lambda = num(&auto, "eigenvalue");
    for kernel in Kernel::ALL {
        let out = with(kernel.name());
        if kernel.is_supported() {
            let v = parse(&out);
            let l = num(&v, "eigenvalue");
            assert!(
                (l - lambda).abs() <= 1e-12 * lambda,
                "{kernel}: {l} vs {lambda}"
            );
            assert!(num(&v, "residual") <= 1e-10, "{kernel}: {}", v["residual"]);
        } else {
            assert!(!out.status.success(), "{kernel} should fail here");
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(!err.contains("panicked"), "{err}");
            for needle in [KERNEL_ENV, kernel.name(), "this CPU cannot run"] {
                assert!(
                    err.contains(needle),
                    "{kernel}: message lacks `{needle}`: {err}"
                );
            }
            assert!(out.stdout.is_empty(), "{kernel}: wrote to stdout");
        }
    }
    let out = with("sse9");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    for needle in [
        "PERISTALSIS_KERNEL",
        "\"sse9\"",
        "auto, portable, avx2, avx512",
    ] {
        assert!(err.contains(needle), "message lacks `{needle}`: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn fang_compares_the_harmonic_optimum_with_the_eigen_gait() {
    let base = [
        "fang",
        "--segments",
        "25",
        "--length",
        "1",
        "--amplitude",
        "0.0009765625",
        "--period",
        "6.283185307179586",
        "--starts",
        "4",
        "--format",
        "json",
        "--p",
    ];
    for (p, dir) in [("0", "prograde"), ("100", "retrograde")] {
        let v = json(&[&base[..], &[p]].concat());
        let (f, e) = (num(&v, "fang_speed"), num(&v, "eigen_speed"));
        assert!(f > 0.0 && e > f, "p = {p}: fang {f}, eigen {e}");
        assert_eq!(v["fang_direction"], dir);
        assert_eq!(v["eigen_direction"], dir);
        assert_eq!(v["phase_differences"].as_array().unwrap().len(), 24);
        assert_eq!(v["starts_at_best"], 4);
        assert!(num(&v, "symmetry_error") < 1e-9);
        // the cost c* = (2N/T)(aπ)² is shared by both gaits
        let c = 2.0 * 25.0 / std::f64::consts::TAU * (0.0009765625 * std::f64::consts::PI).powi(2);
        assert!((num(&v, "cost") - c).abs() <= 1e-15 * c);
        let s2: f64 = v["eigen_moduli"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap().powi(2))
            .sum();
        assert!((s2 - 25.0 * 0.0009765625f64.powi(2)).abs() <= 1e-12 * s2);
    }
    let args = |a: &str, s: &str| {
        vec![
            "fang",
            "--segments",
            "5",
            "--length",
            "1",
            "--p",
            "3",
            "--period",
            "1",
            "--amplitude",
            a,
            "--starts",
            s,
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>()
    };
    fn refs(v: &[String]) -> Vec<&str> {
        v.iter().map(|s| s.as_str()).collect()
    }
    fails_with(&refs(&args("1.2", "2")), &["--amplitude", "1 + ε > 0"]);
    fails_with(&refs(&args("0.1", "0")), &["--starts", "at least 1"]);
    let owned = args("0.1", "2");
    let mut bad = refs(&owned);
    bad.extend(["--out", "/proc/version/x"]);
    fails_with(&bad, &["output directory"]);
}

/// Issue 17: `simulate --nodes --out DIR` writes every node's trajectory. Each segment's
/// length x_k − x_{k−1} is L(1 + ε_k(t)) with ε_k = ρ sin(2πt/T + kΔφ) evaluated here, the
/// first column is trajectory.csv's x0 and the last its xN (the same sum, so to the bit);
/// without --out the option is refused, naming it.
#[test]
fn simulate_nodes_writes_every_nodes_trajectory() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let (n, l, rho, dphi, period) = (5usize, 0.2, 0.15, 0.9, 2.0);
    let args = |extra: &[&str]| {
        let mut v = vec![
            "simulate".to_owned(),
            "--segments".into(),
            n.to_string(),
            "--length".into(),
            l.to_string(),
            "--p".into(),
            "4".into(),
            "--amplitude".into(),
            rho.to_string(),
            "--phase-step".into(),
            dphi.to_string(),
            "--period".into(),
            period.to_string(),
            "--periods".into(),
            "2".into(),
            "--samples-per-period".into(),
            "8".into(),
            "--nodes".into(),
        ];
        v.extend(extra.iter().map(|s| s.to_string()));
        v
    };
    let owned = args(&["--out", out.to_str().unwrap(), "--format", "json"]);
    ok(&owned.iter().map(String::as_str).collect::<Vec<_>>());
    let read = |name: &str| -> (Vec<String>, Vec<Vec<f64>>) {
        let text = std::fs::read_to_string(out.join(name)).unwrap();
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_owned)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        (header, rows)
    };
    let (header, nodes) = read("nodes.csv");
    let expected: Vec<String> = std::iter::once("t".to_owned())
        .chain((0..=n).map(|k| format!("x{k}")))
        .collect();
    assert_eq!(header, expected);
    let (_, traj) = read("trajectory.csv");
    assert_eq!(nodes.len(), traj.len());
    assert_eq!(nodes.len(), 2 * 8 + 1);
    for (row, tr) in nodes.iter().zip(&traj) {
        let t = row[0];
        assert_eq!(t.to_bits(), tr[0].to_bits());
        assert_eq!(row[1].to_bits(), tr[1].to_bits(), "x0 at t = {t}");
        assert_eq!(row[n + 1].to_bits(), tr[2].to_bits(), "xN at t = {t}");
        for k in 1..=n {
            let eps = rho * (std::f64::consts::TAU * t / period + k as f64 * dphi).sin();
            let seg = row[k + 1] - row[k];
            // one rounding of each node position (|x| ≤ 2) on top of L(1 + ε)
            assert!(
                (seg - l * (1.0 + eps)).abs() <= 8.0 * f64::EPSILON * 2.0,
                "t = {t}, segment {k}: {seg} vs {}",
                l * (1.0 + eps)
            );
        }
    }
    let owned = args(&["--format", "json"]);
    fails_with(
        &owned.iter().map(String::as_str).collect::<Vec<_>>(),
        &["option --nodes", "out"],
    );
}
