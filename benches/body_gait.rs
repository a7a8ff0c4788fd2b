//! Speed of the optimal gait of a heterogeneous body (issue 20): `BodyGaitProblem::solve`
//! (`V_A`, `G_A` of the actuated segments from their O(1)-per-entry sums, Cholesky reduction,
//! the top eigenpair of `(iV_A, G_A)` with its eigenvector, the gait and its IPD fit;
//! single-threaded dense linear algebra) at N = 100 and 1000 segments: a passive head three
//! times heavier (μ_1 = 3) and, on the other segments, lengths in [0.5, 1.5) and coefficients
//! μ_n in [0.5, 2) from a fixed xorshift seed; p = 100, w = 1, T = 1, c = 1, A = 0, B = G.
//!
//! Baseline: `benches/scipy_body_gait.py`, `scipy.linalg.eigh(1j*V_A, G_A)` on the same
//! matrices. With `BODY_GAIT_MATRICES=DIR` the bench first writes, for each N,
//! `DIR/body_gait_n{N}.f64` (little-endian f64: N, M, the Rust eigenvalue λ, then `V_A` and
//! `G_A` row-major, M × M each), which the script reads, so both sides solve the same pencil;
//! the script checks its λ against the Rust one. `benches/compare.sh body` runs both;
//! figures in `benches/README.md`.

use criterion::{Criterion, criterion_group, criterion_main};
use peristalsis_dynamics::Body;
use peristalsis_optim::{BodyGaitProblem, CostMatrix, body_g_matrix, body_v_matrix};
use std::hint::black_box;

/// The benchmarked body of `n` segments (module docs).
fn body(n: usize) -> Body {
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15 ^ n as u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut lengths = Vec::with_capacity(n);
    let mut mus = Vec::with_capacity(n);
    for i in 0..n {
        let (l, m) = (0.5 + next(), 0.5 + 1.5 * next());
        lengths.push(l);
        mus.push(if i == 0 { 3.0 } else { m });
    }
    Body::new(n, lengths, mus, 100.0, &[1]).unwrap()
}

fn problem(n: usize) -> BodyGaitProblem {
    BodyGaitProblem {
        body: body(n),
        w: 1.0,
        period: 1.0,
        cost: 1.0,
        a: CostMatrix::Zero,
        b: CostMatrix::Dissipation,
    }
}

/// Writes the pencil of `problem(n)` for the SciPy baseline (module docs).
fn export(dir: &str, n: usize) {
    let p = problem(n);
    let lambda = p.solve().unwrap().gait.eigen.lambda;
    let v = body_v_matrix(&p.body).unwrap();
    let g = body_g_matrix(&p.body, p.w).unwrap();
    let m = v.nrows();
    let mut out: Vec<f64> = vec![n as f64, m as f64, lambda];
    for mat in [&v, &g] {
        for i in 0..m {
            for j in 0..m {
                out.push(mat[(i, j)]);
            }
        }
    }
    let bytes: Vec<u8> = out.iter().flat_map(|x| x.to_le_bytes()).collect();
    let path = format!("{dir}/body_gait_n{n}.f64");
    std::fs::write(&path, bytes).unwrap();
    eprintln!("body_gait: wrote {path} (M = {m}, lambda {lambda:.15e})");
}

fn bench(c: &mut Criterion) {
    faer::set_global_parallelism(faer::Par::Seq);
    if let Ok(dir) = std::env::var("BODY_GAIT_MATRICES") {
        for n in [100usize, 1000] {
            export(&dir, n);
        }
    }
    let mut group = c.benchmark_group("body_gait");
    group.sample_size(10);
    for n in [100usize, 1000] {
        let p = problem(n);
        group.bench_function(format!("n{n}"), |b| {
            b.iter(|| black_box(&p).solve().unwrap().gait.eigen.lambda)
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
