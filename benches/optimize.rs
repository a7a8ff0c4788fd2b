//! Time to solution of the nonlinear optimal-control problem (29) (`optim::nonlinear`, what
//! `peristalsis optimize` runs): K = 3 harmonics per segment, p = 100, w = 1, L = 1, T = 1,
//! margin 0.1, at a moderate cost (the eigen gait's largest strain about 3.5 % at N = 10 and
//! 2 % at N = 50 — already strongly nonlinear at p = 100, gain 1.87 and 1.11), N = 10 and 50:
//! all three starts (continuation, rescaled eigen gait, perturbed) to a relative projected
//! gradient of 1e-10, with the starts in parallel (rayon, the default pool) and on one thread
//! (`*_one_thread`).
//! Figures in `benches/README.md`.

use criterion::{Criterion, criterion_group, criterion_main};
use peristalsis_friction::PModel;
use peristalsis_optim::{NonlinearProblem, SolveOptions};
use std::hint::black_box;
use std::time::Duration;

fn problem(n: usize) -> NonlinearProblem {
    NonlinearProblem::new(
        n,
        1.0,
        PModel::new(100.0).unwrap(),
        1.0,
        1.0,
        3,
        0.0,
        1.0,
        0.1,
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    let mut g = c.benchmark_group("optimize");
    g.sample_size(10).measurement_time(Duration::from_secs(20));
    for (n, cost) in [(10usize, 1.0), (50, 1.0)] {
        let p = problem(n);
        let opts = SolveOptions::default();
        g.bench_function(format!("optimize_n{n}_k3_c{cost}"), |b| {
            b.iter(|| black_box(&p).solve(cost, &opts).unwrap().displacement)
        });
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        g.bench_function(format!("optimize_n{n}_k3_c{cost}_one_thread"), |b| {
            b.iter(|| one.install(|| black_box(&p).solve(cost, &opts).unwrap().displacement))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
