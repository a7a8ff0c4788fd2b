//! Speed of the Figure 10 wavenumber map (issue 4): the optimal wavenumber `k*` of the periodic
//! crawler at every point of the grid N = 3..=250 × 200 values of w (0, then
//! `w_i = 10^(−3 + 5i/198)`, i = 0..198), L = 1, p = 100 — 49 600 points, collected as one
//! `Vec` of `k*` in grid order (N outer, w inner):
//! - `fig10_closed_form/rayon`: `optimal_wavenumber` (O(1) per point), the rows of N spread over
//!   the cores with rayon;
//! - `fig10_closed_form/single_thread`: the same on one thread;
//! - `fig10_fft/rayon` and `fig10_fft/single_thread`: `periodic_optimum` (first rows of the
//!   circulants in O(N), rustfft).
//!
//! Before timing, the four maps are checked against each other (the closed form against the
//! FFT path up to genuine ties), and with `FIG10_MAP=path` the closed-form map is written as
//! CSV `N,w,k` (w printed with `{:?}`) for `python3 benches/numpy_fig10.py --compare path`.
//! Baseline: `benches/numpy_fig10.py`; figures in `benches/README.md`.

use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use peristalsis_friction::PModel;
use peristalsis_optim::{optimal_wavenumber, periodic_optimum};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::hint::black_box;
use std::time::Duration;

const LENGTH: f64 = 1.0;

fn grid_w() -> Vec<f64> {
    std::iter::once(0.0)
        .chain((0..199).map(|i| 10f64.powf(-3.0 + 5.0 * i as f64 / 198.0)))
        .collect()
}

fn grid_n() -> Vec<usize> {
    (3..=250).collect()
}

fn closed_form(n: usize, friction: PModel, w: f64) -> usize {
    optimal_wavenumber(n, LENGTH, friction, w, false).unwrap().0
}

fn fft(n: usize, friction: PModel, w: f64) -> usize {
    periodic_optimum(n, LENGTH, friction, w).unwrap().wavenumber
}

/// `k*` over the grid, one rayon task per N (row of the map).
fn map_rayon(
    ns: &[usize],
    ws: &[f64],
    friction: PModel,
    k: impl Fn(usize, PModel, f64) -> usize + Sync,
) -> Vec<usize> {
    let mut out = vec![0; ns.len() * ws.len()];
    out.par_chunks_mut(ws.len())
        .zip(ns.par_iter())
        .for_each(|(row, &n)| {
            for (slot, &w) in row.iter_mut().zip(ws) {
                *slot = k(n, friction, w);
            }
        });
    out
}

/// `k*` over the grid on the calling thread.
fn map_single(
    ns: &[usize],
    ws: &[f64],
    friction: PModel,
    k: impl Fn(usize, PModel, f64) -> usize,
) -> Vec<usize> {
    let mut out = Vec::with_capacity(ns.len() * ws.len());
    for &n in ns {
        out.extend(ws.iter().map(|&w| k(n, friction, w)));
    }
    out
}

/// The four maps must be the same computation: single-threaded and rayon maps are identical,
/// and the closed form may differ from the FFT path only where two modes tie.
fn check_maps(ns: &[usize], ws: &[f64], friction: PModel) -> Vec<usize> {
    let closed = map_rayon(ns, ws, friction, closed_form);
    assert_eq!(closed, map_single(ns, ws, friction, closed_form));
    let by_fft = map_rayon(ns, ws, friction, fft);
    assert_eq!(by_fft, map_single(ns, ws, friction, fft));
    let mut ties = 0;
    for (i, &n) in ns.iter().enumerate() {
        for (j, &w) in ws.iter().enumerate() {
            let (a, b) = (closed[i * ws.len() + j], by_fft[i * ws.len() + j]);
            if a != b {
                let mu = periodic_optimum(n, LENGTH, friction, w).unwrap();
                let gap = (mu.mode_eigenvalues[a].abs() - mu.eigenvalue).abs() / mu.eigenvalue;
                assert!(
                    gap <= 1e-12,
                    "N={n} w={w:?}: k* {a} (closed form) vs {b} (FFT)"
                );
                eprintln!("fig10: tie at N={n} w={w:?}: k {a} vs {b}, relative gap {gap:.1e}");
                ties += 1;
            }
        }
    }
    eprintln!(
        "fig10: {} points, closed form = FFT path except {ties} ties; rayon threads {}",
        closed.len(),
        rayon::current_num_threads()
    );
    closed
}

fn write_map(path: &str, ns: &[usize], ws: &[f64], ks: &[usize]) {
    let mut csv = String::from("N,w,k\n");
    for (i, &n) in ns.iter().enumerate() {
        for (j, &w) in ws.iter().enumerate() {
            writeln!(csv, "{n},{w:?},{}", ks[i * ws.len() + j]).unwrap();
        }
    }
    std::fs::write(path, csv).unwrap_or_else(|e| panic!("FIG10_MAP={path}: {e}"));
    eprintln!("fig10: wrote {path} ({} points)", ks.len());
}

fn bench(c: &mut Criterion) {
    let friction = PModel::new(100.0).unwrap();
    let (ns, ws) = (grid_n(), grid_w());
    let ks = check_maps(&ns, &ws, friction);
    if let Some(path) = std::env::var_os("FIG10_MAP") {
        write_map(&path.to_string_lossy(), &ns, &ws, &ks);
    }

    let mut group = c.benchmark_group("fig10_closed_form");
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(3));
    group.sample_size(50);
    group.bench_function("rayon", |b| {
        b.iter(|| {
            map_rayon(
                black_box(&ns),
                black_box(&ws),
                black_box(friction),
                closed_form,
            )
        })
    });
    group.bench_function("single_thread", |b| {
        b.iter(|| {
            map_single(
                black_box(&ns),
                black_box(&ws),
                black_box(friction),
                closed_form,
            )
        })
    });
    group.finish();

    let mut group = c.benchmark_group("fig10_fft");
    group.sampling_mode(SamplingMode::Flat);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(4));
    group.sample_size(10);
    group.bench_function("rayon", |b| {
        b.iter(|| map_rayon(black_box(&ns), black_box(&ws), black_box(friction), fft))
    });
    group.bench_function("single_thread", |b| {
        b.iter(|| map_single(black_box(&ns), black_box(&ws), black_box(friction), fft))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
