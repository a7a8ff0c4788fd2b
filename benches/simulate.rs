//! Speed of `simulate` on the workload of issue 2: N = 50 segments, p = 100, A = 0.3,
//! Δφ = 2π/10, T = 1, 50 periods, rtol 1e-10 (diffsol Tsit45).
//!
//! Two variants:
//! - `simulate_n50_p100_50periods`: what `peristalsis simulate` does — one period integrated,
//!   continued exactly by periodicity (the right-hand side of eq. 11 is T-periodic and does
//!   not depend on x0);
//! - `integrate_n50_p100_50periods_direct`: all 50 periods integrated step by step, the
//!   like-for-like counterpart of SciPy's `solve_ivp(RK45, rtol=1e-10)` in
//!   `benches/scipy_simulate.py`.
//!
//! `benches/compare.sh` runs both sides on the same machine and prints the ratios; the figures
//! are recorded in `benches/README.md`.

use criterion::{Criterion, criterion_group, criterion_main};
use peristalsis_dynamics::{Crawler, SimulationOptions, integrate, simulate};
use peristalsis_friction::PModel;
use peristalsis_kinematics::Harmonics;
use std::f64::consts::TAU;
use std::hint::black_box;

fn workload() -> (Crawler, Harmonics) {
    let h = Harmonics::peristalsis(50, 0.3, TAU / 10.0, 1.0).unwrap();
    let c = Crawler::new(50, 1.0, PModel::new(100.0).unwrap(), 1.0).unwrap();
    (c, h)
}

fn bench(c: &mut Criterion) {
    let (crawler, history) = workload();
    let opts = SimulationOptions {
        rtol: 1e-10,
        ..Default::default()
    };
    c.bench_function("simulate_n50_p100_50periods", |b| {
        b.iter(|| {
            simulate(black_box(&crawler), &history, 0.0, 50, &opts)
                .unwrap()
                .displacement
        })
    });
    let samples: Vec<f64> = (0..=5000).map(|j| j as f64 * 0.01).collect();
    c.bench_function("integrate_n50_p100_50periods_direct", |b| {
        b.iter(|| {
            integrate(black_box(&crawler), &history, &|_| 0.0, &samples, &opts)
                .unwrap()
                .0[5000]
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
