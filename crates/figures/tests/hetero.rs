//! The reproduce section `hetero` (issue 20, beyond the paper): every claim passes, the files
//! are written and parse, and the reported displacement of the heavy-passive-head gait is
//! checked against the dynamics alone: the gait read back from the CSV (moduli and unwrapped
//! phases), scaled by s, drives `period_displacement` of `Crawler::with_body` (eq. 12 by
//! quadrature, no eigensolver), and `Δx₀(s)/s²` must approach the reported number with an error
//! that falls like s² (small-deformation expansion: the cubic terms average out over a
//! harmonic).

use peristalsis_dynamics::{Body, Crawler, period_displacement};
use peristalsis_figures::reproduce::{ReproduceArgs, Silent, run};
use peristalsis_kinematics::Harmonics;
use serde_json::Value;

fn columns(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn hetero_section_claims_pass_and_its_displacement_is_the_dynamics_limit() {
    let dir = tempfile::tempdir().unwrap();
    let report = run(
        &ReproduceArgs {
            out: dir.path().to_path_buf(),
            threads: Some(1),
            only: vec!["hetero".into()],
        },
        &Silent,
    )
    .unwrap();
    assert_eq!(report.sections.len(), 1);
    let sec = &report.sections[0];
    assert_eq!(sec.id, "hetero");
    assert!(sec.claims.len() >= 7, "{} claims", sec.claims.len());
    assert!(report.failed().is_empty(), "{:?}", report.failed());
    for f in [
        "hetero_bodies.svg",
        "hetero_bodies.png",
        "hetero_gait_n20.csv",
        "hetero_head_friction.csv",
    ] {
        assert!(
            sec.files.iter().any(|x| x == f),
            "{f} not in {:?}",
            sec.files
        );
        assert!(dir.path().join(f).is_file(), "{f}");
    }
    let number = |name: &str| -> f64 {
        sec.numbers
            .iter()
            .find(|(k, _)| k == name)
            .and_then(|(_, v)| v.as_f64())
            .unwrap_or_else(|| panic!("no number {name}"))
    };
    let reported = number("heavy passive head displacement per period");
    let homogeneous = number("homogeneous displacement per period");
    assert!(reported > 0.0 && homogeneous > 0.0);

    // the sweep: 13 factors from 1 to 100, ratios consistent with the reported displacements
    let sweep = std::fs::read_to_string(dir.path().join("hetero_head_friction.csv")).unwrap();
    let (h, rows) = columns(&sweep);
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    assert_eq!(rows.len(), 13);
    assert_eq!(rows[0][col("head_mu_factor")], 1.0);
    assert!((rows[12][col("head_mu_factor")] - 100.0).abs() < 1e-12);
    for r in &rows {
        let ratio = r[col("passive_displacement")] / homogeneous;
        assert!((ratio - r[col("passive_ratio")]).abs() <= 1e-15 * ratio.abs().max(1.0));
    }
    // the row at 3× (not on the log grid) is the section's (a); 1× actuated is the homogeneous
    assert!(
        (rows[0][col("actuated_displacement")] - homogeneous).abs() <= 1e-12 * homogeneous,
        "{} vs {homogeneous}",
        rows[0][col("actuated_displacement")]
    );

    // the heavy-head gait through the dynamics alone
    let gait = std::fs::read_to_string(dir.path().join("hetero_gait_n20.csv")).unwrap();
    let (h, rows) = columns(&gait);
    let col = |name: &str| h.iter().position(|x| x == name).unwrap();
    let moduli: Vec<f64> = rows.iter().map(|r| r[col("heavy_head_modulus")]).collect();
    let phases: Vec<f64> = rows
        .iter()
        .map(|r| r[col("heavy_head_phase_unwrapped")])
        .collect();
    assert_eq!(moduli.len(), 20);
    assert_eq!(moduli[0], 0.0, "the passive head does not move");
    assert_eq!(rows[0][col("heavy_head_actuated")], 0.0);
    let mut mus = vec![1.0; 20];
    mus[0] = 3.0;
    let body = Body::new(20, 1.0, mus, 100.0, &[1]).unwrap();
    let crawler = Crawler::with_body(body);
    let err = |s: f64| {
        let amp: Vec<f64> = moduli.iter().map(|r| s * r).collect();
        let hist = Harmonics::new(amp, phases.clone(), 1.0).unwrap();
        let d = period_displacement(&crawler, &hist, 0.0, 1e-13).unwrap();
        (d / (s * s) - reported) / reported
    };
    let (e1, e2) = (err(0.01), err(0.005));
    // O(s²): a 2× smaller amplitude, a 4× smaller error (±10 %); quadrature at 1e-13 is far
    // below these errors (≥ 1e-5 here at p = 100)
    assert!(
        ((e1 / e2) - 4.0).abs() < 0.4,
        "errors {e1:e}, {e2:e}: ratio {}",
        e1 / e2
    );
    let extrapolated = (4.0 * e2 - e1) / 3.0;
    assert!(extrapolated.abs() < 1e-6, "extrapolated {extrapolated:e}");

    // the JSON report has the section and the same verdicts
    let json: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("report.json")).unwrap())
            .unwrap();
    let fig = &json["figures"][0];
    assert_eq!(fig["id"], "hetero");
    assert_eq!(
        fig["claims"].as_array().unwrap().len(),
        sec.claims.len(),
        "{fig:#}"
    );
}
