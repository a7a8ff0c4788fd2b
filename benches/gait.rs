//! Speed of the optimal gait (issue 3): V and G from their closed forms, Cholesky reduction and
//! the top eigenpair of `(iV, G)` with its eigenvector, single-threaded dense linear algebra
//! (what `peristalsis gait` runs), at N = 50, 250, 1000, p = 100, w = 1; and the sweep
//! N = 3..250 × 20 values of w (0 and a log grid 1e-2..1e2), points in parallel with rayon.
//! The same cases with the structured O(N log N) solver (`crates/optim/src/structured/`):
//! `gait_structured_n50/250/1000` (`Solver::Structured`) and the sweep with `Solver::Auto`
//! (dense below `AUTO_THRESHOLD` segments, structured from there on); the dense cases are
//! unchanged (`solve()` is `solve_with(Solver::Dense)`).
//! Baseline: `benches/scipy_gait.py` (`scipy.linalg.eigh(1j*V, G)`); figures in
//! `benches/README.md` and `benches/STRUCTURED.md`.

use criterion::{Criterion, criterion_group, criterion_main};
use peristalsis_optim::{CostMatrix, GaitProblem, Solver};
use rayon::prelude::*;
use std::hint::black_box;

fn problem(n: usize, w: f64) -> GaitProblem {
    GaitProblem {
        segments: n,
        length: 1.0,
        friction: peristalsis_friction::PModel::new(100.0).unwrap(),
        w,
        period: 1.0,
        cost: 1.0,
        a: CostMatrix::Zero,
        b: CostMatrix::Dissipation,
    }
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    for n in [50usize, 250, 1000] {
        let p = problem(n, 1.0);
        c.bench_function(&format!("gait_n{n}"), |b| {
            b.iter(|| black_box(&p).solve().unwrap().eigen.lambda)
        });
    }
    for n in [50usize, 250, 1000] {
        let p = problem(n, 1.0);
        c.bench_function(&format!("gait_structured_n{n}"), |b| {
            b.iter(|| {
                black_box(&p)
                    .solve_with(Solver::Structured)
                    .unwrap()
                    .eigen
                    .lambda
            })
        });
    }
    let ws: Vec<f64> = std::iter::once(0.0)
        .chain((0..19).map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / 18.0)))
        .collect();
    let points: Vec<(usize, f64)> = (3..=250)
        .flat_map(|n| ws.iter().map(move |&w| (n, w)))
        .collect();
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("gait_sweep_n3_250_w20", |b| {
        b.iter(|| {
            points
                .par_iter()
                .map(|&(n, w)| problem(n, w).solve().unwrap().eigen.lambda)
                .sum::<f64>()
        })
    });
    group.bench_function("gait_sweep_n3_250_w20_auto", |b| {
        b.iter(|| {
            points
                .par_iter()
                .map(|&(n, w)| problem(n, w).solve_with(Solver::Auto).unwrap().eigen.lambda)
                .sum::<f64>()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
