//! Chaining (issue 17): `gait --out DIR` writes the gait in the forms the other commands read
//! unchanged, and each chain gives the number `gait` itself reports for the nonlinear dynamics
//! (`nonlinear_displacement_per_period`, a quadrature of eq. 11 at 1e-12).

mod common;
use common::{json, num, ok};
use std::path::Path;

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn a_gait_written_with_out_replays_through_run_simulate_load_curve_and_animate() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path().join("gait");
    ok(&[
        "gait",
        "--segments",
        "9",
        "--length",
        "0.5",
        "--p",
        "20",
        "--w",
        "1",
        "--out",
        s(&d),
    ]);
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    let expected = num(&g, "nonlinear_displacement_per_period");
    let close = |what: &str, got: f64, rel: f64| {
        assert!(
            (got - expected).abs() <= rel * expected.abs(),
            "{what}: {got} vs gait's {expected}"
        );
    };

    // 1. the per-segment harmonics, as a simulate scenario (ODE at rtol 1e-10; quadrature 1e-13)
    let h = json(&["run", s(&d.join("harmonics.toml")), "--format", "json"]);
    assert_eq!(h["command"], "simulate");
    assert_eq!(num(&h, "segments"), 9.0);
    close("harmonics.toml displacement", num(&h, "displacement"), 1e-9);
    close(
        "harmonics.toml quadrature",
        num(&h, "quadrature_displacement_per_period"),
        1e-11,
    );

    // 2. the strain log over one period, interpolated by a periodic cubic spline: 512 samples
    //    a period reproduce ρ sin(ωt + ϑ) to (5/384)(2π/512)⁴ρ ≈ 3e-10 ρ, so the displacement
    //    (a smooth functional of the strains, O(ρ²)) agrees to ~1e-9 relative; 1e-7 is the bound
    let log = std::fs::read_to_string(d.join("strain_log.csv")).unwrap();
    assert!(log.starts_with("t,eps_1,eps_2,"), "{}", &log[..40]);
    assert_eq!(log.lines().count(), 1 + 512);
    let c = json(&[
        "simulate",
        "--gait-csv",
        s(&d.join("strain_log.csv")),
        "--interpolation",
        "cubic",
        "--length",
        "0.5",
        "--p",
        "20",
        "--period",
        "1",
        "--periods",
        "1",
        "--format",
        "json",
    ]);
    close(
        "strain_log.csv quadrature",
        num(&c, "quadrature_displacement_per_period"),
        1e-7,
    );

    // 3. the Fourier coefficients, as load-curve reads them (N and T from the file)
    let l = json(&[
        "load-curve",
        "--coefficients-json",
        s(&d.join("coefficients.json")),
        "--length",
        "0.5",
        "--p",
        "20",
        "--format",
        "json",
    ]);
    close("coefficients.json", num(&l, "free_displacement"), 1e-10);
    // ...and refuses them at another p, naming the file's
    let bad = common::run(&[
        "load-curve",
        "--coefficients-json",
        s(&d.join("coefficients.json")),
        "--length",
        "0.5",
        "--p",
        "5",
    ]);
    assert_eq!(bad.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("p = 20"));

    // 4. animate reads the simulate scenario
    let svg = dir.path().join("gait.svg");
    ok(&[
        "animate",
        s(&d.join("harmonics.toml")),
        "--out",
        s(&svg),
        "--periods",
        "1",
        "--frames-per-period",
        "4",
    ]);
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<svg"));

    // segment numbers are integers in the tables
    let table = std::fs::read_to_string(d.join("gait.csv")).unwrap();
    assert!(table.lines().nth(1).unwrap().starts_with("1,"), "{table}");
    assert!(table.lines().nth(9).unwrap().starts_with("9,"), "{table}");
}
