//! `peristalsis reproduce`: every expected file exists and parses (CSV columns, SVG as XML, PNG
//! and GIF decode), the report lists every claim as passed, other files in the directory are
//! left alone, the bytes do not depend on the thread count, and bad options are refused.
//! Spot checks compare the figures' data with values computed here or by other subcommands.

mod common;
use common::root;

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Output;

/// Runs the binary in the workspace root (where `reproduce` looks for nothing but writes `out/`
/// by default).
fn run(args: &[&str]) -> Output {
    common::bin()
        .args(args)
        .current_dir(root())
        .output()
        .expect("spawn peristalsis")
}

/// The figures: file stem and the CSV columns each must have.
const FIGURES: [(&str, &[&str]); 10] = [
    (
        "fig2_friction",
        &["strain", "g_p0", "g_p0.5", "g_p1", "g_p2", "g_p5", "g_p10"],
    ),
    (
        "fig4_smooth_wave",
        &["t", "x1_p=0", "x1_p=0.5", "x1_p=2", "x1_p=10", "x1_p=∞"],
    ),
    (
        "fig5_square_wave",
        &["t", "x1_p=0", "x1_p=0.5", "x1_p=2", "x1_p=10", "x1_p=∞"],
    ),
    (
        "fig6_gait_n15",
        &[
            "segment",
            "modulus",
            "phase_unwrapped",
            "ipd_modulus",
            "ipd_phase",
            "relative_error",
        ],
    ),
    (
        "fig7_field_n25",
        &["t", "segment", "x_left", "x_right", "strain"],
    ),
    (
        "fig9_components",
        &[
            "segment",
            "finite_re",
            "finite_im",
            "periodic_re",
            "periodic_im",
        ],
    ),
    ("fig10_wavenumber_map", &["segments", "w", "wavenumber"]),
    (
        "fig11_fang",
        &[
            "p",
            "segments",
            "fang_speed",
            "eigen_speed",
            "gain",
            "starts_at_best",
        ],
    ),
    (
        "long_crawler",
        &["segments", "eigenvalue", "relative_gap", "ipd.step"],
    ),
    (
        "optimize_vs_cost",
        &[
            "harmonics",
            "cost",
            "displacement",
            "eigen_gait_displacement",
            "gain",
        ],
    ),
];

const ANIMATIONS: [&str; 2] = ["anim_fig7_gait", "anim_fang_gait"];

/// Columns of a CSV by name; the named columns must parse as finite numbers on every row.
fn read_csv(path: &Path, numeric: &[&str]) -> BTreeMap<String, Vec<f64>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    for c in numeric {
        assert!(
            header.iter().any(|h| h == c),
            "{}: no column {c} in {header:?}",
            path.display()
        );
    }
    let mut cols: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut rows = 0;
    for rec in r.records() {
        let rec = rec.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(rec.len(), header.len(), "{}: ragged row", path.display());
        for c in numeric {
            let i = header.iter().position(|h| h == c).unwrap();
            let v: f64 = rec[i].parse().unwrap_or_else(|_| {
                panic!("{}: {c} = {:?} is not a number", path.display(), &rec[i])
            });
            assert!(v.is_finite(), "{}: {c} = {v}", path.display());
            cols.entry(c.to_string()).or_default().push(v);
        }
        rows += 1;
    }
    assert!(rows > 0, "{}: no rows", path.display());
    cols
}

fn check_svg(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap();
    let doc = roxmltree::Document::parse(&text)
        .unwrap_or_else(|e| panic!("{} is not XML: {e}", path.display()));
    assert_eq!(
        doc.root_element().tag_name().name(),
        "svg",
        "{}",
        path.display()
    );
    let texts = doc.descendants().filter(|n| n.has_tag_name("text")).count();
    assert!(
        texts >= 3,
        "{}: {texts} text elements (labels missing?)",
        path.display()
    );
}

fn check_png(path: &Path) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder
        .read_info()
        .unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert!(
        info.width >= 600 && info.height >= 400,
        "{}: {}×{}",
        path.display(),
        info.width,
        info.height
    );
    // a drawn figure has many colours (text antialiasing, lines), not a blank canvas
    let px = info.color_type.samples();
    let mut colours = std::collections::HashSet::new();
    for p in buf[..info.buffer_size()].chunks(px).step_by(7) {
        colours.insert(p.to_vec());
    }
    assert!(
        colours.len() > 20,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
}

fn check_gif(path: &Path) {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
    let mut frames = 0;
    while d.read_next_frame().unwrap().is_some() {
        frames += 1;
    }
    assert!(frames >= 48, "{}: {frames} frames", path.display());
}

#[test]
fn reproduce_writes_every_figure_and_every_claim_passes() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    std::fs::write(dir.join("notes.txt"), "mine, not peristalsis'").unwrap();
    std::fs::write(dir.join("fig2_friction.txt"), "also mine").unwrap();
    let out = run(&["reproduce", "--out", dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "reproduce failed: {}\n{stdout}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (stem, columns) in FIGURES {
        read_csv(&dir.join(format!("{stem}.csv")), columns);
        check_svg(&dir.join(format!("{stem}.svg")));
        check_png(&dir.join(format!("{stem}.png")));
    }
    read_csv(
        &dir.join("optimize_load_curves.csv"),
        &["force", "optimum", "eigen_gait", "optimum_under_load"],
    );
    for stem in ANIMATIONS {
        check_svg(&dir.join(format!("{stem}.svg")));
        check_gif(&dir.join(format!("{stem}.gif")));
    }
    // the report: every claim passed, in the JSON and in the HTML
    let report: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let claims = report["claims"].as_u64().unwrap();
    assert!(claims >= 25, "{claims} claims");
    assert_eq!(report["passed"].as_u64(), Some(claims), "{report:#}");
    let ids: Vec<&str> = report["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["id"].as_str().unwrap())
        .collect();
    assert_eq!(
        ids,
        [
            "fig2",
            "fig4",
            "fig5",
            "fig6",
            "fig7",
            "fig9",
            "fig10",
            "fig11",
            "long",
            "optimize",
            "hetero",
            "animations"
        ]
    );
    for f in report["figures"].as_array().unwrap() {
        for c in f["claims"].as_array().unwrap() {
            assert_eq!(c["passed"], Value::Bool(true), "{c}");
        }
        for file in f["files"].as_array().unwrap() {
            assert!(
                dir.join(file.as_str().unwrap()).exists(),
                "{file} listed but missing"
            );
        }
    }
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert_eq!(
        html.matches("class=\"pass\">passed<").count() as u64,
        claims,
        "every claim appears as passed in report.html"
    );
    assert!(!html.contains("FAILED"));
    for (stem, _) in FIGURES {
        assert!(
            html.contains(&format!("<img src=\"{stem}.svg\"")),
            "{stem} not shown"
        );
    }
    assert!(stdout.contains(&format!("{claims} of {claims} claims passed")));
    // files that are not reproduce's are left alone
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine, not peristalsis'"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("fig2_friction.txt")).unwrap(),
        "also mine"
    );
    // no temporary file is left behind
    for e in std::fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.contains(".tmp-"), "leftover temporary {name}");
    }

    // spot checks of the data against independent computations
    let g = read_csv(&dir.join("fig2_friction.csv"), &["strain", "g_p2", "g_p10"]);
    for (i, e) in g["strain"].iter().enumerate() {
        for (col, p) in [("g_p2", 2.0), ("g_p10", 10.0)] {
            let want = 1.0 / (1.0 + e).powi(p as i32);
            assert!((g[col][i] - want).abs() <= 1e-14 * want, "{col} at ε = {e}");
        }
    }
    // Newtonian smooth wave: x₁ after six periods = 6 · (ε₀² c / 2) · T with T = L/c
    let w = read_csv(&dir.join("fig4_smooth_wave.csv"), &["t", "x1_p=0"]);
    let (t, x) = (*w["t"].last().unwrap(), *w["x1_p=0"].last().unwrap());
    assert_eq!(t, 4.0);
    assert!((x - 0.36 * 1.5 / 2.0 * 4.0).abs() < 1e-9, "x1(4) = {x}");
    // Figure 6 is what `peristalsis run` prints for the same scenario
    let cli = run(&["run", "configs/fig6_gait_n15.toml", "--format", "json"]);
    assert!(cli.status.success());
    let cli: Value = serde_json::from_slice(&cli.stdout).unwrap();
    let m = read_csv(&dir.join("fig6_gait_n15.csv"), &["modulus"]);
    let want: Vec<f64> = cli["moduli"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(m["modulus"], want);
    // Figure 10 at w = 0: the wavenumber is ⌊N/3⌋ or ⌈N/3⌉
    let k = read_csv(
        &dir.join("fig10_wavenumber_map.csv"),
        &["segments", "w", "wavenumber"],
    );
    let mut at_zero = 0;
    for i in 0..k["w"].len() {
        if k["w"][i] == 0.0 {
            let third = k["segments"][i] / 3.0;
            assert!(
                k["wavenumber"][i] == third.floor() || k["wavenumber"][i] == third.ceil(),
                "N = {}: k = {}",
                k["segments"][i],
                k["wavenumber"][i]
            );
            at_zero += 1;
        }
    }
    assert_eq!(at_zero, 248);
    let f = read_csv(&dir.join("fig11_fang.csv"), &["fang_speed", "eigen_speed"]);
    assert_eq!(f["fang_speed"].len(), 10);
    for i in 0..10 {
        assert!(f["eigen_speed"][i] > f["fang_speed"][i]);
    }
}

#[test]
fn reproduce_gives_the_same_bytes_on_one_and_two_threads() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    for (dir, threads) in [(a.path(), "1"), (b.path(), "2")] {
        let out = run(&[
            "reproduce",
            "--only",
            "fig9,fig11",
            "--threads",
            threads,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let mut names: Vec<String> = std::fs::read_dir(a.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    assert!(names.contains(&"fig11_fang.csv".to_string()), "{names:?}");
    assert!(
        !names.contains(&"fig2_friction.csv".to_string()),
        "--only fig9,fig11 wrote {names:?}"
    );
    for n in &names {
        let (x, y) = (
            std::fs::read(a.path().join(n)).unwrap(),
            std::fs::read(b.path().join(n)).unwrap(),
        );
        assert!(x == y, "{n} differs between 1 and 2 threads");
    }
}

#[test]
fn reproduce_refuses_bad_options() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let under_file = file.join("out");
    let cases: [(&[&str], &[&str]); 3] = [
        (
            &[
                "reproduce",
                "--only",
                "fig3",
                "--out",
                tmp.path().to_str().unwrap(),
            ],
            &["--only", "fig3", "fig10"],
        ),
        (
            &[
                "reproduce",
                "--threads",
                "0",
                "--out",
                tmp.path().to_str().unwrap(),
            ],
            &["--threads"],
        ),
        (
            &["reproduce", "--out", under_file.to_str().unwrap()],
            &["--out", "a-file"],
        ),
    ];
    for (args, needles) in cases {
        let out = run(args);
        assert!(!out.status.success(), "{args:?} should fail");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("panicked"), "{err}");
        for n in needles {
            assert!(err.contains(n), "{args:?}: `{n}` not in {err}");
        }
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
}
