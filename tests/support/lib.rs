//! Shared helpers of the workspace-level integration tests and benches: reference
//! computations written independently of the library code under test.

use peristalsis_friction::PModel;

/// `p` as a friction law, panicking on bad input (tests only).
pub fn pmodel(p: f64) -> PModel {
    PModel::new(p).expect("valid p")
}

/// Relative difference `|a − b| / max(|b|, floor)`.
pub fn rel(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / b.abs().max(floor)
}

/// The body velocity of the N-segment crawler straight from the force balance of section 2.2,
/// without the rearranged sums of eq. (11): the friction density `−μ (1+ε_n)^{−p} v` is pulled
/// back to the reference segment (`× (1+ε_n)`) and integrated by a midpoint rule with `sub`
/// points per segment, `ṡ(X)` being the integral of the piecewise-constant `ε̇` (eq. 10), and
/// the total friction plus `F` is solved for `ẋ0`. Plain powers: only for moderate `p`.
pub fn velocity_by_force_balance(
    strain: &[f64],
    rate: &[f64],
    length: f64,
    p: f64,
    mu: f64,
    force: f64,
    sub: usize,
) -> f64 {
    // friction = −μ Σ_n w_n ∫_seg (ẋ0 + ṡ) dX = −μ ẋ0 Σ w_n L − μ Σ w_n ∫ ṡ
    let (mut drag, mut thrust) = (0.0, 0.0);
    let mut s_left = 0.0; // ṡ at the left end of the segment
    for (e, r) in strain.iter().zip(rate) {
        let w = (1.0 + e).powf(1.0 - p);
        let h = length / sub as f64;
        let mut integral = 0.0;
        for k in 0..sub {
            let x = (k as f64 + 0.5) * h;
            integral += (s_left + x * r) * h;
        }
        drag += w * length;
        thrust += w * integral;
        s_left += length * r;
    }
    (force / mu - thrust) / drag
}

/// An independent solver for the small-deformation optimum over gaits with harmonics
/// `k = 1..=kmax`: in real coordinates `a_k = x_k + i y_k` the displacement is
/// `Σ_k 2πk x_kᵀ V y_k` and the cost `Σ_k (T/2)(x_kᵀ M_k x_k + y_kᵀ M_k y_k)`,
/// `M_k = A + (2πk/T)² B`; the best displacement at cost `c` is `c` times the largest
/// eigenvalue of that block-diagonal symmetric-definite pencil (nalgebra Cholesky + symmetric
/// eigen, no code shared with the optim crate). Returns (best displacement, harmonic of the
/// block carrying the optimum).
pub fn brute_force_optimum(
    v: &[Vec<f64>],
    a: Option<&[Vec<f64>]>,
    b: Option<&[Vec<f64>]>,
    period: f64,
    cost: f64,
    kmax: usize,
) -> (f64, usize) {
    use nalgebra::DMatrix;
    let n = v.len();
    let size = 2 * n * kmax;
    let mut p = DMatrix::<f64>::zeros(size, size);
    let mut q = DMatrix::<f64>::zeros(size, size);
    for k in 1..=kmax {
        let off = 2 * n * (k - 1);
        let s = (2.0 * std::f64::consts::PI * k as f64 / period).powi(2);
        for i in 0..n {
            for j in 0..n {
                let pk = std::f64::consts::PI * k as f64 * v[i][j];
                p[(off + i, off + n + j)] += pk;
                p[(off + n + j, off + i)] += pk;
                let mut m = 0.0;
                if let Some(a) = a {
                    m += a[i][j];
                }
                if let Some(b) = b {
                    m += s * b[i][j];
                }
                q[(off + i, off + j)] = 0.5 * period * m;
                q[(off + n + i, off + n + j)] = 0.5 * period * m;
            }
        }
    }
    let chol = nalgebra::Cholesky::new(q).expect("cost positive definite");
    let l = chol.l();
    let li = l.clone().try_inverse().expect("invertible");
    let red = &li * p * li.transpose();
    let red = (&red + red.transpose()) * 0.5;
    let eig = nalgebra::SymmetricEigen::new(red);
    let (imax, lmax) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(y.1))
        .map(|(i, l)| (i, *l))
        .unwrap();
    let z = li.transpose() * eig.eigenvectors.column(imax);
    let weights: Vec<f64> = (0..kmax)
        .map(|k| (0..2 * n).map(|i| z[2 * n * k + i].powi(2)).sum())
        .collect();
    let kbest = weights
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.total_cmp(y.1))
        .unwrap()
        .0
        + 1;
    (lmax * cost, kbest)
}

/// `d₁ = ∫_0^{NL} (1+ε)^{1−p} (ẋ0 + ṡ)² dX` by a midpoint rule with `sub` points per segment
/// (plain powers, moderate p), `ẋ0` from the force balance.
pub fn dissipation_by_quadrature(
    strain: &[f64],
    rate: &[f64],
    length: f64,
    p: f64,
    sub: usize,
) -> f64 {
    let x0dot = velocity_by_force_balance(strain, rate, length, p, 1.0, 0.0, 4);
    let mut s_left = 0.0;
    let mut total = 0.0;
    for (e, r) in strain.iter().zip(rate) {
        let w = (1.0 + e).powf(1.0 - p);
        let h = length / sub as f64;
        for k in 0..sub {
            let x = (k as f64 + 0.5) * h;
            let vel = x0dot + s_left + x * r;
            total += w * vel * vel * h;
        }
        s_left += length * r;
    }
    total
}
