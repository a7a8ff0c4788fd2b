//! End-to-end tests of `peristalsis sweep` and `peristalsis merge`: byte-identical output
//! whatever the thread count, after a kill -9 and a resume, and when shards are merged; the
//! Figure 10 map against the O(1) closed form of the optimal wavenumber; bad input refused
//! with nothing overwritten.

mod common;
use common::{bin, fails_with, ok, run};

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A small 2D periodic-gait sweep (fast: the structured path).
const PERIODIC: &str = r#"
command = "gait"
periodic = true
length = 1.0
p = 100
[grid]
segments = { range = [3, 40] }
w = [0.0, { logspace = [1e-2, 10.0, 13] }]
[sweep]
checkpoint-every = 16
"#;

#[test]
fn one_and_two_threads_give_the_same_bytes_and_the_heatmap_is_written() {
    let t = tempfile::tempdir().unwrap();
    let f = write(t.path(), "p.toml", PERIODIC);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["sweep", s(&f), "--out", s(&a), "--threads", "1"]);
    ok(&["sweep", s(&f), "--out", s(&b), "--threads", "2"]);
    for name in ["sweep.csv", "heatmap.svg", "heatmap.png"] {
        assert_eq!(read(&a.join(name)), read(&b.join(name)), "{name} differs");
    }
    let csv = String::from_utf8(read(&a.join("sweep.csv"))).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..2], ["segments", "w"]);
    assert!(header.contains(&"wavenumber"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 38 * 14);
    // grid order: segments outer, w inner
    assert!(rows[0].starts_with("3,0.0,"));
    assert!(rows[1].starts_with("3,0.01,"));
    assert!(rows[14].starts_with("4,0.0,"));
    assert!(rows[13].starts_with("3,10.0,"));
    // the PNG decodes as a PNG, the SVG is an SVG document
    let png = read(&a.join("heatmap.png"));
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = String::from_utf8(read(&a.join("heatmap.svg"))).unwrap();
    assert!(svg.contains("<svg") && svg.trim_end().ends_with("</svg>"));
}

#[test]
fn the_wavenumber_map_matches_the_closed_form() {
    let t = tempfile::tempdir().unwrap();
    let f = write(t.path(), "p.toml", PERIODIC);
    let out = t.path().join("o");
    ok(&["sweep", s(&f), "--out", s(&out)]);
    let csv = String::from_utf8(read(&out.join("sweep.csv"))).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (kw, ev) = (col("wavenumber"), col("eigenvalue"));
    let friction = peristalsis_friction::PModel::new(100.0).unwrap();
    let mut checked = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let n: usize = cells[0].parse().unwrap();
        let w: f64 = cells[1].parse().unwrap();
        let (k, mu) = peristalsis_optim::optimal_wavenumber(n, 1.0, friction, w, false).unwrap();
        assert_eq!(cells[kw].parse::<usize>().unwrap(), k, "N={n} w={w}");
        let e: f64 = cells[ev].parse().unwrap();
        assert!((e - mu).abs() <= 1e-12 * mu, "N={n} w={w}: {e} vs {mu}");
        checked += 1;
    }
    assert_eq!(checked, 38 * 14);
}

/// Slow enough per point (dense eigenproblem and the nonlinear check) to be killed part-way.
const SLOW: &str = r#"
command = "gait"
length = 1.0
p = 5
[grid]
segments = { range = [20, 49] }
w = { logspace = [0.1, 10.0, 20] }
[sweep]
checkpoint-every = 4
"#;

fn lines(p: &Path) -> usize {
    std::fs::read_to_string(p)
        .map(|t| t.matches('\n').count())
        .unwrap_or(0)
}

#[test]
fn a_sweep_killed_part_way_and_resumed_writes_the_same_bytes() {
    let t = tempfile::tempdir().unwrap();
    let f = write(t.path(), "slow.toml", SLOW);
    let (killed, whole) = (t.path().join("killed"), t.path().join("whole"));
    let mut child = bin()
        .args(["sweep", s(&f), "--out", s(&killed), "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let ck = killed.join("checkpoint.jsonl");
    let start = Instant::now();
    while lines(&ck) < 8 {
        assert!(start.elapsed() < Duration::from_secs(60), "no progress");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = lines(&ck);
    assert!(
        partial < 600 && !killed.join("sweep.csv").exists(),
        "the sweep finished before it was killed ({partial} points): make it longer"
    );
    // a torn last line, as a crash in the middle of a write leaves it
    let mut text = std::fs::read_to_string(&ck).unwrap();
    text.push_str("{\"i\":599,\"ok\":{\"eigen");
    std::fs::write(&ck, text).unwrap();
    // without --resume the directory is refused, and nothing is touched
    let manifest = read(&killed.join("manifest.json"));
    fails_with(&["sweep", s(&f), "--out", s(&killed)], &["--resume"]);
    assert_eq!(read(&killed.join("manifest.json")), manifest);
    ok(&[
        "sweep",
        s(&f),
        "--out",
        s(&killed),
        "--resume",
        "--threads",
        "2",
    ]);
    ok(&["sweep", s(&f), "--out", s(&whole), "--threads", "2"]);
    assert_eq!(
        read(&killed.join("sweep.csv")),
        read(&whole.join("sweep.csv"))
    );
    assert_eq!(lines(&killed.join("sweep.csv")), 601);
    assert_eq!(
        read(&killed.join("heatmap.png")),
        read(&whole.join("heatmap.png"))
    );
    // resuming a finished sweep changes nothing
    ok(&["sweep", s(&f), "--out", s(&killed), "--resume"]);
    assert_eq!(
        read(&killed.join("sweep.csv")),
        read(&whole.join("sweep.csv"))
    );
}

#[test]
fn shards_merged_equal_the_single_run() {
    let t = tempfile::tempdir().unwrap();
    let f = write(t.path(), "p.toml", PERIODIC);
    let single = t.path().join("single");
    ok(&["sweep", s(&f), "--out", s(&single)]);
    let dirs: Vec<PathBuf> = (0..3).map(|k| t.path().join(format!("shard{k}"))).collect();
    for (k, d) in dirs.iter().enumerate() {
        ok(&["sweep", s(&f), "--out", s(d), "--shard", &format!("{k}/3")]);
        assert!(!d.join("heatmap.png").exists(), "a shard draws no heatmap");
    }
    // merge in any order: to stdout, and into a directory
    let out = ok(&["merge", s(&dirs[2]), s(&dirs[0]), s(&dirs[1])]);
    assert_eq!(out.stdout, read(&single.join("sweep.csv")));
    let merged = t.path().join("merged");
    ok(&[
        "merge",
        s(&dirs[0]),
        s(&dirs[1]),
        s(&dirs[2]),
        "--out",
        s(&merged),
    ]);
    for name in ["sweep.csv", "heatmap.svg", "heatmap.png"] {
        assert_eq!(read(&merged.join(name)), read(&single.join(name)), "{name}");
    }
    // a missing shard, a repeated one, a shard of another sweep: refused
    fails_with(&["merge", s(&dirs[0]), s(&dirs[1])], &["missing"]);
    fails_with(
        &["merge", s(&dirs[0]), s(&dirs[0]), s(&dirs[1])],
        &["both shard 0/3"],
    );
    let g = write(t.path(), "q.toml", &PERIODIC.replace("p = 100", "p = 50"));
    let other = t.path().join("other");
    ok(&["sweep", s(&g), "--out", s(&other), "--shard", "2/3"]);
    fails_with(
        &["merge", s(&dirs[0]), s(&dirs[1]), s(&other)],
        &["different sweeps"],
    );
}

#[test]
fn bad_sweeps_are_refused_with_file_line_and_reason() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("o");
    let case = |name: &str, text: &str, needles: &[&str]| {
        let f = write(t.path(), name, text);
        fails_with(&["sweep", s(&f), "--out", s(&out)], needles);
        assert!(!out.join("sweep.csv").exists());
    };
    let head = "command = \"gait\"\nperiodic = true\nlength = 1.0\np = 100\nw = 1.0\n[grid]\n";
    case(
        "key.toml",
        &format!("{head}segment = {{ range = [3, 9] }}\n"),
        &[
            "key.toml:7",
            "`segment` is not a numeric option of `gait`",
            "segments",
        ],
    );
    case(
        "rev.toml",
        &format!("{head}segments = {{ range = [9, 3] }}\n"),
        &["rev.toml:7", "reversed"],
    );
    case(
        "empty.toml",
        &format!("{head}segments = []\n"),
        &["empty.toml:7", "empty"],
    );
    case(
        "log.toml",
        "command = \"gait\"\nperiodic = true\nlength = 1.0\np = 100\nsegments = 8\n[grid]\nw = { logspace = [0.0, 10.0, 5] }\n",
        &["log.toml:7", "positive"],
    );
    case(
        "int.toml",
        &format!("{head}segments = {{ linspace = [3.0, 9.0, 4] }}\n"),
        &["int.toml:7", "integers"],
    );
    case(
        "both.toml",
        &format!("{head}w = [1.0, 2.0]\nsegments = [4]\n"),
        &["both.toml:7", "both a fixed option"],
    );
    case(
        "type.toml",
        "command = \"gait\"\nperiodic = true\nlength = \"long\"\np = 100\n[grid]\nsegments = [4, 5]\nw = [1.0]\n",
        &["type.toml:3:1: key `length`", "point 0", "expected f64"],
    );
    case(
        "nogrid.toml",
        "command = \"gait\"\nsegments = 4\n",
        &["nogrid.toml", "[grid]"],
    );
    case(
        "cmd.toml",
        "command = \"fly\"\n[grid]\nw = [1.0]\n",
        &["cmd.toml:1", "unknown command `fly`"],
    );
    let f = write(t.path(), "good.toml", PERIODIC);
    fails_with(
        &["sweep", s(&f), "--out", s(&out), "--shard", "3/2"],
        &["3/2", "must be < M"],
    );
    fails_with(
        &["sweep", s(&f), "--out", s(&out), "--threads", "0"],
        &["--threads"],
    );
    // a resume directory written by a different sweep file: refused, nothing overwritten
    ok(&["sweep", s(&f), "--out", s(&out)]);
    let before = read(&out.join("sweep.csv"));
    let g = write(
        t.path(),
        "other.toml",
        &PERIODIC.replace("p = 100", "p = 50"),
    );
    fails_with(
        &["sweep", s(&g), "--out", s(&out), "--resume"],
        &["different sweep", "refusing to mix"],
    );
    fails_with(
        &[
            "sweep",
            s(&f),
            "--out",
            s(&out),
            "--resume",
            "--shard",
            "0/2",
        ],
        &["same shard"],
    );
    assert_eq!(read(&out.join("sweep.csv")), before);
}

#[test]
fn failed_points_are_reported_in_an_error_column() {
    // p = 1 moves nothing (V = 0): that point fails, the others are computed
    let t = tempfile::tempdir().unwrap();
    let f = write(
        t.path(),
        "p1.toml",
        "command = \"gait\"\nperiodic = true\nlength = 1.0\nw = 1.0\n[grid]\np = [0.5, 1.0, 3.0]\nsegments = [6]\n",
    );
    let out = t.path().join("o");
    // the CSV is written, and the status says that points failed (3, documented in --help)
    let r = run(&["sweep", s(&f), "--out", s(&out)]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(3), "{err}");
    assert!(
        err.contains("1 of 3 points failed") && err.contains("error` column"),
        "{err}"
    );
    assert!(err.contains("p = 1"), "{err}");
    let csv = String::from_utf8(read(&out.join("sweep.csv"))).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"error"));
    let row = csv.lines().nth(2).unwrap();
    assert!(row.starts_with("1.0,6,") && row.contains("p = 1"), "{row}");
    assert!(!csv.contains("NaN") && !csv.contains("null"));
    // every point failing: the same status, the CSV of errors written
    let g = write(
        t.path(),
        "all.toml",
        "command = \"gait\"\nperiodic = true\nlength = 1.0\nw = 1.0\n[grid]\np = [1.0]\nsegments = [6, 7]\n",
    );
    let all = t.path().join("all");
    let r = run(&["sweep", s(&g), "--out", s(&all)]);
    assert_eq!(r.status.code(), Some(3));
    assert!(String::from_utf8_lossy(&r.stderr).contains("2 of 2 points failed"));
    assert_eq!(
        read(&all.join("sweep.csv"))
            .iter()
            .filter(|&&b| b == b'\n')
            .count(),
        3
    );
}

/// Issue 16 §3: the whole sweep file is checked before anything is computed or written — the
/// heatmap column against the command's outputs, every grid value against the command's
/// checks and caps, the grid size with its count and limit (a misspelled heatmap used to be a
/// warning after the whole run, with status 0).
#[test]
fn the_whole_file_is_checked_before_computing() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("o");
    let case = |name: &str, text: &str, needles: &[&str]| {
        let f = write(t.path(), name, text);
        let r = bin()
            .args(["sweep", s(&f), "--out", s(&out)])
            .output()
            .unwrap();
        assert_eq!(r.status.code(), Some(1), "{name}");
        let err = String::from_utf8_lossy(&r.stderr);
        for n in needles {
            assert!(err.contains(n), "{name}: lacks `{n}`: {err}");
        }
        assert!(!out.exists(), "{name}: {} was created", out.display());
    };
    case(
        "typo.toml",
        &PERIODIC.replace("checkpoint-every = 16", "heatmap = \"wavenumbr\""),
        &[
            "typo.toml:10:1",
            "heatmap = \"wavenumbr\" is not a numeric output of `gait`",
            "wavenumber",
        ],
    );
    case(
        "oned.toml",
        "command = \"gait\"\nperiodic = true\nlength = 1.0\np = 100\nw = 1.0\n[grid]\nsegments = [4, 5]\n[sweep]\nheatmap = \"wavenumber\"\n",
        &["oned.toml:9:1", "heatmap applies to a 2D grid"],
    );
    case(
        "huge.toml",
        "command = \"gait\"\nperiodic = true\nlength = 1.0\np = 100\n[grid]\nsegments = { range = [3, 20002] }\nw = { linspace = [0.0, 1.0, 20000] }\n",
        &[
            "huge.toml:7:1",
            "grid axis `w`",
            "points = 20000: too many",
            "limit of 100000000 points; 5000 values",
        ],
    );
    // a value deep in an axis, refused by the command's cap (point 2 of 3, not point 0)
    case(
        "starts.toml",
        "command = \"fang\"\nsegments = 5\nlength = 1.0\np = 3\namplitude = 0.1\nperiod = 1.0\n[grid]\nstarts = [1, 2, 50000000]\n",
        &[
            "starts.toml:8:1: key `starts`",
            "starts = 50000000",
            "limit of 10000",
        ],
    );
    // an option that does not apply, in the fixed part
    case(
        "solver.toml",
        &PERIODIC.replace("p = 100", "p = 100\nsolver = \"dense\""),
        &["solver.toml:6:1: key `solver`", "periodic"],
    );
}

/// Issue 17: `[sweep] outputs` writes the axes and the columns named, in their order, each the
/// bytes of the same column in the sweep without it; the same bytes at any thread count and
/// after shards are merged; a name that is not an output is refused with the file, line, the
/// name and the names allowed, before anything is written.
#[test]
fn outputs_write_the_full_sweeps_columns() {
    let t = tempfile::tempdir().unwrap();
    let finite = "command = \"gait\"\nlength = 1.0\np = 5\n[grid]\nsegments = { range = [3, 24] }\nw = [0.1, 1.0, 10.0]\n";
    let full = t.path().join("full");
    ok(&[
        "sweep",
        s(&write(t.path(), "full.toml", finite)),
        "--out",
        s(&full),
    ]);
    let selected = format!(
        "{finite}[sweep]\noutputs = [\"nonlinear_displacement_per_period\", \"eigenvalue\", \"ipd.rho\"]\n"
    );
    let f = write(t.path(), "some.toml", &selected);
    let (a, b) = (t.path().join("a"), t.path().join("b"));
    ok(&["sweep", s(&f), "--out", s(&a), "--threads", "1"]);
    ok(&["sweep", s(&f), "--out", s(&b), "--threads", "2"]);
    for name in ["sweep.csv", "heatmap.svg", "heatmap.png"] {
        assert_eq!(read(&a.join(name)), read(&b.join(name)), "{name} differs");
    }
    let table = |p: &Path| -> (Vec<String>, Vec<Vec<String>>) {
        let text = String::from_utf8(read(p)).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(String::from).collect())
            .collect();
        (header, rows)
    };
    let (h, rows) = table(&a.join("sweep.csv"));
    assert_eq!(
        h,
        [
            "segments",
            "w",
            "nonlinear_displacement_per_period",
            "eigenvalue",
            "ipd.rho"
        ]
    );
    let (fh, frows) = table(&full.join("sweep.csv"));
    assert_eq!(rows.len(), 22 * 3);
    assert_eq!(rows.len(), frows.len());
    for (j, name) in h.iter().enumerate() {
        let k = fh.iter().position(|x| x == name).unwrap();
        for (r, fr) in rows.iter().zip(&frows) {
            assert_eq!(r[j], fr[k], "column {name}");
        }
    }
    // shards of the selection merge into the single run's bytes
    let dirs: Vec<PathBuf> = (0..2).map(|k| t.path().join(format!("s{k}"))).collect();
    for (k, d) in dirs.iter().enumerate() {
        ok(&["sweep", s(&f), "--out", s(d), "--shard", &format!("{k}/2")]);
    }
    let merged = ok(&["merge", s(&dirs[1]), s(&dirs[0])]);
    assert_eq!(merged.stdout, read(&a.join("sweep.csv")));
    // an unknown name: refused, nothing written
    let out = t.path().join("bad");
    fails_with(
        &[
            "sweep",
            s(&write(
                t.path(),
                "bad.toml",
                &format!("{finite}[sweep]\noutputs = [\"eigenvalu\"]\n"),
            )),
            "--out",
            s(&out),
        ],
        &[
            "bad.toml:8",
            "`eigenvalu` is not an output of `gait`",
            "allowed:",
            "eigenvalue",
            "nonlinear_displacement_per_period",
        ],
    );
    assert!(!out.exists());
}
