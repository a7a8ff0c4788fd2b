//! The JSON results are a contract: sweeps, `reproduce` and scripts read them by key. Each
//! scenario here prints, byte for byte, the JSON recorded in `tests/golden/` by the binary of
//! commit 7452f67, whose commands built their summaries key by key (before the typed results
//! of `peristalsis::results`). A difference is a changed key or number; if a fix changes one
//! on purpose, say why in its commit and re-record with `PERISTALSIS_BLESS=1`.

mod common;
use common::root;

/// (golden file, arguments run from the workspace root)
const CASES: &[(&str, &[&str])] = &[
    ("wave_smooth_p2", &["run", "configs/fig4/smooth_p2.toml"]),
    (
        "wave_square_pinf",
        &["run", "configs/fig5/square_pinf.toml"],
    ),
    (
        "wave_fourier",
        &[
            "wave", "--shape", "fourier", "--mean", "0", "--cos", "0.3,0.1", "--sin", "0,0.05",
            "--speed", "1", "--length", "1", "--p", "10", "--t-end", "2",
        ],
    ),
    (
        "wave_backward_loaded",
        &[
            "wave",
            "--shape",
            "smooth",
            "--amplitude",
            "0.3",
            "--speed",
            "-1",
            "--length",
            "1",
            "--wavelength",
            "0.5",
            "--p",
            "0.5",
            "--t-end",
            "2",
            "--force",
            "0.01",
        ],
    ),
    ("simulate_ipd_n50", &["run", "configs/peristalsis_n50.toml"]),
    ("simulate_robot_log", &["run", "configs/robot_log.toml"]),
    (
        "simulate_harmonics",
        &[
            "simulate",
            "--amplitudes",
            "0.073,0.076,0.077,0.076,0.073",
            "--phases",
            "0,1.078,2.147,-3.067,-1.989",
            "--length",
            "1",
            "--p",
            "100",
            "--period",
            "1",
            "--periods",
            "10",
        ],
    ),
    (
        "simulate_means_p1",
        &[
            "simulate",
            "--segments",
            "8",
            "--length",
            "1",
            "--p",
            "1",
            "--amplitudes",
            "0.1,0.1,0.1,0.1,0.1,0.1,0.1,0.1",
            "--phases",
            "0,1,2,3,4,5,6,7",
            "--means",
            "0.1,0,0,0,0,0,0,0",
            "--period",
            "1",
            "--periods",
            "3",
        ],
    ),
    (
        "simulate_standing",
        &[
            "simulate",
            "--segments",
            "8",
            "--length",
            "1",
            "--p",
            "0.5",
            "--amplitude",
            "0.3",
            "--phase-step",
            "0",
            "--period",
            "1",
            "--periods",
            "3",
        ],
    ),
    ("gait_fig6", &["run", "configs/fig6_gait_n15.toml"]),
    ("gait_fig9_periodic", &["run", "configs/fig9_periodic.toml"]),
    ("gait_fig9_finite", &["run", "configs/fig9_finite.toml"]),
    (
        "gait_band_structured",
        &[
            "gait",
            "--segments",
            "200",
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            "1",
            "--band",
            "5",
        ],
    ),
    (
        "gait_band_left",
        &[
            "gait",
            "--segments",
            "10",
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            "1",
            "--band",
            "3",
            "--direction",
            "left",
        ],
    ),
    (
        "gait_identity_dissipation",
        &[
            "gait",
            "--segments",
            "12",
            "--length",
            "1",
            "--p",
            "2",
            "--w",
            "1",
            "--a",
            "identity",
            "--b",
            "dissipation",
        ],
    ),
    (
        "gait_summary_long",
        &[
            "gait",
            "--segments",
            "6000",
            "--length",
            "1",
            "--p",
            "100",
            "--w",
            "1",
            "--summary",
        ],
    ),
    ("fang_n25", &["run", "configs/fang_n25.toml"]),
    ("optimize_n10", &["run", "configs/optimize_n10.toml"]),
    ("load_curve", &["run", "configs/load_curve.toml"]),
];

#[test]
fn json_results_are_unchanged() {
    let dir = root().join("crates/cli/tests/golden");
    let bless = std::env::var_os("PERISTALSIS_BLESS").is_some();
    let mut differ = Vec::new();
    for (name, args) in CASES {
        let mut args = args.to_vec();
        args.extend(["--format", "json"]);
        let out = ok_in_root(&args);
        let path = dir.join(format!("{name}.json"));
        if bless {
            std::fs::write(&path, &out).unwrap();
            continue;
        }
        let golden =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        if out != golden {
            differ.push(format!("{name} ({args:?})"));
        }
    }
    assert!(
        differ.is_empty(),
        "JSON differs from tests/golden/ for: {differ:#?}"
    );
}

/// Runs the binary from the workspace root (the scenarios' relative paths), returning stdout.
fn ok_in_root(args: &[&str]) -> String {
    let out = common::bin()
        .args(args)
        .current_dir(root())
        .output()
        .expect("spawn peristalsis");
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("UTF-8 JSON")
}

/// `peristalsis schema COMMAND` prints the committed `docs/schema/COMMAND.json`.
#[test]
fn schema_subcommand_prints_the_committed_schemas() {
    for command in ["wave", "simulate", "gait", "fang", "optimize", "load-curve"] {
        let printed = ok_in_root(&["schema", command]);
        let committed =
            std::fs::read_to_string(root().join(format!("docs/schema/{command}.json"))).unwrap();
        assert_eq!(printed, committed, "{command}");
    }
    common::fails_with(&["schema", "sweep"], &["invalid value 'sweep'"]);
}
