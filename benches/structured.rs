//! Speed of the structured (O(N log N)) optimal-gait solver (issues 3 and 7):
//! `GaitProblem::solve_with(Solver::Structured)` for the paper's main case (A = 0, B = G),
//! p = 100, L = 1, w = 1 — Fourier modes of the circulant part, the rank-2 edge correction,
//! eigenvalue counts by the inertia of the capacitance matrix, bisection, eigenvector and
//! Rayleigh quotient (`crates/optim/src/structured/`), then the gait and its IPD fit:
//! - `structured/N`, N = 10³, 10⁴, 10⁵, 10⁶ (flat sampling, 10 samples for the large ones);
//! - `crossover/dense/N` and `crossover/structured/N`, N = 8..64: where the structured solver
//!   overtakes the dense one (`Solver::Auto` switches at `AUTO_THRESHOLD`);
//! - `pencil/N`, N = 10³..10⁶: the eigenpair alone (`StructuredPencil::new` and
//!   `largest_eigenpair`); `structured/N` minus it is the gait built from the eigenvector
//!   (moduli, phases, IPD fit in `crates/optim/src/gait.rs`);
//! - `count/N`, N = 10³..10⁶: one eigenvalue count (`StructuredPencil::count_above`) at a shift
//!   just above the top eigenvalue, the kernel a solve runs 38–83 times (N = 10⁶ … 10³).
//!
//! Before timing, λ of both solvers are checked against each other at the crossover sizes, and
//! λ of every large case (the Rayleigh quotient the solver returns, and the bisected value
//! before it) is printed to stderr (`structured: N=… lambda=… bisected=…`) for comparison with
//! `python3 benches/numpy_structured.py --rust FILE`. Baselines: `benches/numpy_structured.py` (the same
//! algorithm in NumPy) and `benches/scipy_gait.py` (dense `scipy.linalg.eigh`); figures in
//! `benches/README.md`.

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use peristalsis_friction::PModel;
use peristalsis_optim::{Cost, CostMatrix, GaitProblem, Solver, StructuredPencil};
use std::hint::black_box;
use std::time::Duration;

/// As the `peristalsis` binary: mimalloc, which keeps freed pages for the next vectors (the
/// system allocator returns them, and a solve at N = 10⁶ then spends ~20 % of its time
/// faulting in and zeroing fresh pages; `benches/README.md`).
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

const LARGE: [usize; 4] = [1_000, 10_000, 100_000, 1_000_000];
const SMALL: [usize; 7] = [8, 12, 16, 24, 32, 48, 64];

fn problem(n: usize, w: f64) -> GaitProblem {
    GaitProblem {
        segments: n,
        length: 1.0,
        friction: PModel::new(100.0).unwrap(),
        w,
        period: 1.0,
        cost: 1.0,
        a: CostMatrix::Zero,
        b: CostMatrix::Dissipation,
    }
}

fn lambda(p: &GaitProblem, solver: Solver) -> f64 {
    p.solve_with(solver).unwrap().eigen.lambda
}

/// Both solvers must compute the same eigenvalue where they are compared.
fn check() {
    for n in SMALL {
        let p = problem(n, 1.0);
        let (d, s) = (lambda(&p, Solver::Dense), lambda(&p, Solver::Structured));
        assert!(
            (d - s).abs() <= 1e-10 * d.abs(),
            "N = {n}: dense λ = {d:e}, structured λ = {s:e}"
        );
    }
    for n in LARGE {
        let g = problem(n, 1.0).solve_with(Solver::Structured).unwrap();
        // the bisected top eigenvalues, before the Rayleigh-quotient refinement
        let bisected = pencil(n).largest_eigenvalues(2).unwrap();
        eprintln!(
            "structured: N={n} lambda={:.17e} bisected={:.17e} second={:.17e} residual={:.3e}",
            g.eigen.lambda, bisected[0], g.eigen.second, g.eigen.residual
        );
    }
}

fn pencil(n: usize) -> StructuredPencil {
    StructuredPencil::new(
        n,
        1.0,
        PModel::new(100.0).unwrap(),
        Cost::Dissipation { w: 1.0 },
    )
    .unwrap()
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    check();

    let mut group = c.benchmark_group("structured");
    group.sampling_mode(SamplingMode::Flat);
    for n in LARGE {
        let p = problem(n, 1.0);
        if n >= 100_000 {
            group.sample_size(10);
            group.warm_up_time(Duration::from_secs(1));
            group.measurement_time(Duration::from_secs(if n >= 1_000_000 { 8 } else { 4 }));
        } else {
            group.sample_size(30);
            group.warm_up_time(Duration::from_secs(1));
            group.measurement_time(Duration::from_secs(3));
        }
        group.bench_with_input(BenchmarkId::from_parameter(n), &p, |b, p| {
            b.iter(|| lambda(black_box(p), Solver::Structured))
        });
    }
    group.finish();

    let mut group = c.benchmark_group("pencil");
    group.sampling_mode(SamplingMode::Flat);
    for n in LARGE {
        let large = n >= 100_000;
        group.sample_size(if large { 10 } else { 30 });
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(if large { 4 } else { 3 }));
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| pencil(black_box(n)).largest_eigenpair().unwrap().lambda)
        });
    }
    group.finish();

    let mut group = c.benchmark_group("count");
    for n in LARGE {
        let sp = pencil(n);
        // a shift of the last bisection steps: just above λ₁ (count 0)
        let sigma = sp.largest_eigenvalues(1).unwrap()[0] * (1.0 + 1e-9);
        assert_eq!(sp.count_above(sigma).unwrap(), 0);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(2));
        group.bench_with_input(BenchmarkId::from_parameter(n), &sigma, |b, &s| {
            b.iter(|| sp.count_above(black_box(s)).unwrap())
        });
    }
    group.finish();

    let mut group = c.benchmark_group("crossover");
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(2));
    for n in SMALL {
        let p = problem(n, 1.0);
        for (name, solver) in [("dense", Solver::Dense), ("structured", Solver::Structured)] {
            group.bench_with_input(BenchmarkId::new(name, n), &p, |b, p| {
                b.iter(|| lambda(black_box(p), solver))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
