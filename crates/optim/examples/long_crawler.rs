//! Long-crawler behaviour of the optimal gait (issue 7, item 5), with the structured solver:
//! at fixed segment length L = 1, p = 100, w = 1 and N = 2^6 … 2^20,
//! - `λ_max · N` against its limit, the periodic crawler's `sup_θ μ(θ)·N`, and the fitted rate;
//! - the phase step per segment in the middle half of the body (median of |ϑ_{n+1} − ϑ_n|)
//!   against the periodic crawler's optimal step θ* = arccos(½(6w − L³)/(3w + L³));
//! - the edge layer: how many segments from each end have a modulus below 90% of the largest,
//!   and that count as a fraction of N.
//!
//! `cargo run --release -p peristalsis-optim --example long_crawler [w]`

use peristalsis_friction::PModel;
use peristalsis_optim::{CostMatrix, GaitProblem, Solver};

fn main() {
    let w: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("w is a number"))
        .unwrap_or(1.0);
    let l = 1.0f64;
    let theta_star = (0.5 * (6.0 * w - l.powi(3)) / (3.0 * w + l.powi(3))).acos();
    // the periodic crawler's sup over θ of μ·N = (p − 1) sin θ / ĝ(θ) (optim::periodic docs)
    let s2 = (0.5 * theta_star).sin().powi(2);
    let limit = 99.0 * theta_star.sin() / (l * (1.0 - 2.0 / 3.0 * s2) + 4.0 * w * s2 / (l * l));
    println!("p = 100, L = {l}, w = {w}; periodic optimal phase step θ* = {theta_star:.12}");
    println!("periodic limit of λ·N: (p − 1) sin θ* / ĝ(θ*) = {limit:.14}");
    println!(
        "{:>8} {:>20} {:>10} {:>16} {:>11} {:>6} {:>6} {:>8} {:>10}",
        "N", "lambda*N", "limit-λN", "interior step", "step - θ*", "left", "right", "edge/N", "gap"
    );
    let mut fit: Vec<(f64, f64)> = Vec::new();
    for e in 6..=20 {
        let n = 1usize << e;
        let problem = GaitProblem {
            segments: n,
            length: l,
            friction: PModel::new(100.0).unwrap(),
            w,
            period: 1.0,
            cost: 1.0,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        };
        let g = problem.solve_with(Solver::Structured).expect("solvable");
        let ln = g.eigen.lambda * n as f64;
        let mut steps: Vec<f64> = g.phase_steps[n / 4..3 * n / 4]
            .iter()
            .map(|x| x.abs())
            .collect();
        steps.sort_by(f64::total_cmp);
        let interior = steps[steps.len() / 2];
        // edge layer: segments from each end whose modulus is below 90% of the largest
        let top = g.moduli.iter().copied().fold(0.0, f64::max);
        let low = |x: &f64| *x < 0.9 * top;
        let left = g.moduli.iter().take_while(|x| low(x)).count();
        let right = g.moduli.iter().rev().take_while(|x| low(x)).count();
        fit.push(((n as f64).ln(), (limit - ln).abs().max(1e-300).ln()));
        println!(
            "{n:>8} {ln:>20.14} {:>10.3e} {interior:>16.12} {:>11.3e} {left:>6} {right:>6} {:>8.4} {:>10.3e}",
            limit - ln,
            interior - theta_star,
            (left + right) as f64 / (2.0 * n as f64),
            g.eigen.relative_gap
        );
    }
    // least-squares slope of log|limit − λN| against log N
    let m = fit.len() as f64;
    let (mx, my) = (
        fit.iter().map(|p| p.0).sum::<f64>() / m,
        fit.iter().map(|p| p.1).sum::<f64>() / m,
    );
    let slope = fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>()
        / fit.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>();
    println!("fitted rate: |limit − λN| ~ N^{slope:.2}");
}
