//! End-to-end speed of the Figure 10 sweep (issue 17): `peristalsis::sweep::run` over
//! `configs/fig10_wavenumber_map.toml` as shipped (N = 3..250 × 200 values of w, 49 600 points,
//! `[sweep] outputs = ["wavenumber"]`), into a fresh output directory at every iteration: the
//! file read and checked whole, the points on a rayon pool, `checkpoint.jsonl`, `sweep.csv` and
//! `manifest.json` written (each file synced to disk) — all that `peristalsis sweep` does but
//! draw the heatmap.
//!
//! - `fig10_sweep/run_2_threads` and `fig10_sweep/run_1_thread`: one whole sweep (divide by
//!   49 600 for a point);
//! - `fig10_sweep/plan`: the part before any point, the file read and checked whole
//!   (`sweep::plan`: the grid, every value against the command's options and checks, the
//!   memory of the heaviest point).
//!
//! Before timing, the CSV of one run is checked: every row's wavenumber against the FFT path
//! (`periodic_optimum`, which the closed form of the sweep must reproduce). `SWEEP_OUT` sets the
//! parent of the output directories (default: the system's temporary directory). Baseline:
//! `benches/numpy_fig10.py` (dense); both run by `benches/compare.sh sweep`, figures in
//! `benches/README.md`.

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use peristalsis::sweep::{RunOptions, Silent, run};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

// the allocator of the `peristalsis` binary, so that the figures are the command's
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

const CONFIG: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/configs/fig10_wavenumber_map.toml"
);

fn parent() -> PathBuf {
    std::env::var_os("SWEEP_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir)
}

/// One sweep into a new directory under `parent`, removed afterwards; its duration.
fn once(parent: &Path, n: &mut usize, threads: usize) -> Duration {
    *n += 1;
    let dir = parent.join(format!(
        "peristalsis-fig10-bench-{}-{n}",
        std::process::id()
    ));
    let o = RunOptions {
        out: Some(dir.clone()),
        threads: Some(threads),
        ..Default::default()
    };
    let t = Instant::now();
    let done = run(Path::new(CONFIG), &o, &Silent).expect("the Figure 10 sweep runs");
    let elapsed = t.elapsed();
    assert_eq!(done.points, 248 * 200);
    std::fs::remove_dir_all(&dir).expect("remove the bench's output directory");
    elapsed
}

/// The CSV of one run: N, w, wavenumber on every row, the wavenumber that of the FFT path.
fn check(parent: &Path) {
    let dir = parent.join(format!("peristalsis-fig10-check-{}", std::process::id()));
    let o = RunOptions {
        out: Some(dir.clone()),
        ..Default::default()
    };
    run(Path::new(CONFIG), &o, &Silent).expect("the Figure 10 sweep runs");
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).expect("sweep.csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("segments,w,wavenumber"));
    let friction = peristalsis_friction::PModel::new(100.0).unwrap();
    let mut rows = 0;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let (n, w, k): (usize, f64, usize) = (
            cells[0].parse().unwrap(),
            cells[1].parse().unwrap(),
            cells[2].parse().unwrap(),
        );
        let fft = peristalsis_optim::periodic_optimum(n, 1.0, friction, w).unwrap();
        assert_eq!(k, fft.wavenumber, "N={n} w={w}");
        rows += 1;
    }
    assert_eq!(rows, 248 * 200);
    std::fs::remove_dir_all(&dir).unwrap();
    eprintln!(
        "fig10_sweep: {rows} rows, wavenumbers equal to the FFT path's; output under {}",
        parent.display()
    );
}

fn bench(c: &mut Criterion) {
    let parent = parent();
    check(&parent);
    let mut n = 0;
    let mut group = c.benchmark_group("fig10_sweep");
    group.sampling_mode(SamplingMode::Flat);
    group.warm_up_time(Duration::from_secs(2));
    group.measurement_time(Duration::from_secs(8));
    group.sample_size(20);
    group.bench_function("plan", |b| {
        b.iter(|| {
            let src = peristalsis::scenario::Source::read(Path::new(CONFIG)).unwrap();
            peristalsis::sweep::plan(src, peristalsis::sweep::MAX_POINTS).unwrap()
        })
    });
    for (name, threads) in [("run_2_threads", 2), ("run_1_thread", 1)] {
        group.bench_function(name, |b| {
            b.iter_custom(|iters| (0..iters).map(|_| once(&parent, &mut n, threads)).sum())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
