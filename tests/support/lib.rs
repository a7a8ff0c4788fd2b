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

/// The `p = ∞` displacement per period of an N-segment crawler computed without the library's
/// envelope: the history is only *evaluated* (`eval`), the candidate switch times `events` are
/// supplied by the caller (found independently for the history's form), and on every piece
/// between consecutive events the lowest group is read off the strains at the piece's middle
/// (segments within `tie` of the minimum share the grip). On each piece the middles of the
/// gripping segments stay fixed, so `Δx0 = −(L/k) Σ_{n∈S} [Σ_{m<n} ε_m + ε_n/2]` between its
/// ends (the potential written out here, not the library's).
pub fn grip_displacement_reference(
    h: &dyn peristalsis_kinematics::StrainHistory,
    length: f64,
    events: &[f64],
    tie: f64,
) -> f64 {
    let n = h.segments();
    let period = h.period();
    let mut ts: Vec<f64> = events
        .iter()
        .map(|t| t.rem_euclid(period))
        .chain([0.0, period])
        .collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let potential = |e: &[f64], group: &[usize]| {
        let mut total = 0.0;
        for &g in group {
            let before: f64 = e[..g].iter().sum();
            total += length * (before + 0.5 * e[g]);
        }
        total / group.len() as f64
    };
    let mut dx = 0.0;
    for w in ts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b - a <= 0.0 {
            continue;
        }
        h.eval(0.5 * (a + b), &mut e, &mut r);
        let min = e.iter().copied().fold(f64::INFINITY, f64::min);
        let group: Vec<usize> = (0..n).filter(|&k| e[k] <= min + tie).collect();
        h.eval(b, &mut e, &mut r);
        let pb = potential(&e, &group);
        h.eval(a, &mut e, &mut r);
        let pa = potential(&e, &group);
        dx -= pb - pa;
    }
    dx
}

/// The times in `[0, T)` at which `m_i + a_i sin(ωt + φ_i)` and `m_j + a_j sin(ωt + φ_j)`
/// are equal, for every pair: with `u = tan(ωt/2)` the difference
/// `Δm + α sin ωt + β cos ωt` vanishes where `(Δm − β)u² + 2αu + (Δm + β) = 0` (and at
/// `ωt = π` when `Δm = β`). A derivation independent of the library's `asin` form.
pub fn harmonic_pair_roots(mean: &[f64], amp: &[f64], phase: &[f64], period: f64) -> Vec<f64> {
    let n = amp.len();
    let omega = std::f64::consts::TAU / period;
    let mut out = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let dm = mean[i] - mean[j];
            let alpha = amp[i] * phase[i].cos() - amp[j] * phase[j].cos();
            let beta = amp[i] * phase[i].sin() - amp[j] * phase[j].sin();
            let (qa, qb, qc) = (dm - beta, 2.0 * alpha, dm + beta);
            let mut us = Vec::new();
            if qa.abs() < 1e-300 {
                out.push(std::f64::consts::PI / omega);
                if qb != 0.0 {
                    us.push(-qc / qb);
                }
            } else {
                let disc = qb * qb - 4.0 * qa * qc;
                if disc >= 0.0 {
                    let s = disc.sqrt();
                    let q = -0.5 * (qb + qb.signum() * s);
                    if q != 0.0 {
                        us.push(q / qa);
                        us.push(qc / q);
                    } else {
                        us.push(0.0);
                    }
                }
            }
            for u in us {
                let theta = 2.0 * u.atan();
                out.push((theta / omega).rem_euclid(period));
            }
        }
    }
    out
}

/// Sign changes of `ε_i − ε_j`, every pair, by sampling `samples` points per period and
/// bisecting each change (for smooth histories whose pair differences have well separated
/// roots; only `eval` is used).
pub fn sampled_pair_roots(
    h: &dyn peristalsis_kinematics::StrainHistory,
    samples: usize,
) -> Vec<f64> {
    let n = h.segments();
    let period = h.period();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut at = |t: f64| {
        h.eval(t, &mut e, &mut r);
        e.clone()
    };
    let grid: Vec<Vec<f64>> = (0..=samples)
        .map(|k| at(k as f64 * period / samples as f64))
        .collect();
    let mut out = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            for k in 0..samples {
                let (da, db) = (grid[k][i] - grid[k][j], grid[k + 1][i] - grid[k + 1][j]);
                if (da >= 0.0) != (db >= 0.0) {
                    let (mut lo, mut hi) = (
                        k as f64 * period / samples as f64,
                        (k + 1) as f64 * period / samples as f64,
                    );
                    for _ in 0..100 {
                        let mid = 0.5 * (lo + hi);
                        let v = at(mid);
                        if (v[i] - v[j] >= 0.0) == (da >= 0.0) {
                            lo = mid
                        } else {
                            hi = mid
                        }
                    }
                    out.push(0.5 * (lo + hi));
                }
            }
        }
    }
    out
}

/// A heterogeneous body for the references below: per-segment lengths, coefficients,
/// exponents (finite, moderate: plain powers) and passive flags.
#[derive(Debug, Clone)]
pub struct BodyRef {
    pub lengths: Vec<f64>,
    pub mus: Vec<f64>,
    pub ps: Vec<f64>,
}

impl BodyRef {
    /// The node velocities `ẋ_0..ẋ_N` of a body with strains `ε` and rates `ε̇` under the
    /// external force `F`, by a direct force balance in the *current* configuration, solved as
    /// one dense `(N+1) × (N+1)` linear system (nalgebra LU): rows `1..N` are the kinematic
    /// constraints `ẋ_n − ẋ_{n−1} = L_n ε̇_n` (segment n's current length is `L_n(1+ε_n)`), row 0
    /// the balance `Σ_n F_n + F = 0` with the p-model force of segment n,
    /// `F_n = −μ_n (1+ε_n)^{−p_n} ∫_{x_{n−1}}^{x_n} v dx = −μ_n (1+ε_n)^{−p_n} L_n(1+ε_n)
    /// (ẋ_{n−1} + ẋ_n)/2` (the velocity is linear along the segment, the trapezoid is exact).
    /// No code or rearrangement shared with eq. (11).
    pub fn node_velocities(&self, strain: &[f64], rate: &[f64], force: f64) -> Vec<f64> {
        let (a, rhs) = self.system(strain, rate, force);
        let x = a.lu().solve(&rhs).expect("the balance is solvable");
        x.iter().copied().collect()
    }

    /// The 2-norm condition number of the system of [`BodyRef::node_velocities`] (SVD): its LU
    /// solution has a relative error of order `cond · (N+1) · ε_mach`.
    pub fn condition(&self, strain: &[f64]) -> f64 {
        let n = strain.len();
        let (a, _) = self.system(strain, &vec![0.0; n], 0.0);
        let sv = a.singular_values();
        let (max, min) = sv
            .iter()
            .fold((0.0f64, f64::INFINITY), |(a, b), &x| (a.max(x), b.min(x)));
        max / min
    }

    fn system(
        &self,
        strain: &[f64],
        rate: &[f64],
        force: f64,
    ) -> (nalgebra::DMatrix<f64>, nalgebra::DVector<f64>) {
        use nalgebra::{DMatrix, DVector};
        let n = strain.len();
        let mut a = DMatrix::<f64>::zeros(n + 1, n + 1);
        let mut rhs = DVector::<f64>::zeros(n + 1);
        for s in 0..n {
            let g = self.mus[s] * (1.0 + strain[s]).powf(-self.ps[s]);
            let k = g * self.lengths[s] * (1.0 + strain[s]) / 2.0;
            a[(0, s)] += k;
            a[(0, s + 1)] += k;
            a[(s + 1, s + 1)] = 1.0;
            a[(s + 1, s)] = -1.0;
            rhs[s + 1] = self.lengths[s] * rate[s];
        }
        rhs[0] = force;
        // the balance row scaled to unit maximum (the constraint rows have entries ±1)
        let big = (0..=n).map(|j| a[(0, j)].abs()).fold(0.0, f64::max);
        for j in 0..=n {
            a[(0, j)] /= big;
        }
        rhs[0] /= big;
        (a, rhs)
    }

    /// `ẋ_0` of [`BodyRef::node_velocities`].
    pub fn velocity(&self, strain: &[f64], rate: &[f64], force: f64) -> f64 {
        self.node_velocities(strain, rate, force)[0]
    }

    /// The friction power `d₁ = Σ_n μ_n (1+ε_n)^{−p_n} ∫_{x_{n−1}}^{x_n} v² dx` at `F = 0`, with
    /// `∫ v² dx = ℓ_n (v_a² + v_a v_b + v_b²)/3` for the linear velocity between the nodes
    /// (exact), from [`BodyRef::node_velocities`].
    pub fn dissipation(&self, strain: &[f64], rate: &[f64]) -> f64 {
        let x = self.node_velocities(strain, rate, 0.0);
        (0..strain.len())
            .map(|s| {
                let g = self.mus[s] * (1.0 + strain[s]).powf(-self.ps[s]);
                let len = self.lengths[s] * (1.0 + strain[s]);
                let (va, vb) = (x[s], x[s + 1]);
                g * len * (va * va + va * vb + vb * vb) / 3.0
            })
            .sum()
    }

    /// `D(ε)` by polarisation of [`BodyRef::dissipation`]:
    /// `D_ij = (d₁(e_i + e_j) − d₁(e_i − e_j))/4`, all `N` segments.
    pub fn dissipation_matrix(&self, strain: &[f64]) -> Vec<Vec<f64>> {
        let n = strain.len();
        let unit = |i: usize, j: usize, s: f64| {
            let mut r = vec![0.0; n];
            r[i] += 1.0;
            r[j] += s;
            r
        };
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        (self.dissipation(strain, &unit(i, j, 1.0))
                            - self.dissipation(strain, &unit(i, j, -1.0)))
                            / 4.0
                    })
                    .collect()
            })
            .collect()
    }

    /// `∂v/∂ε` at `ε = 0` by central differences of step `h` of the coefficients
    /// `v_k(ε) = ẋ_0(ε, e_k, F = 0)` of [`BodyRef::velocity`], all `N` segments:
    /// `jac[k][j] = ∂v_k/∂ε_j`.
    pub fn velocity_jacobian(&self, h: f64) -> Vec<Vec<f64>> {
        let n = self.lengths.len();
        let coeff = |strain: &[f64], k: usize| {
            let mut r = vec![0.0; n];
            r[k] = 1.0;
            self.velocity(strain, &r, 0.0)
        };
        (0..n)
            .map(|k| {
                (0..n)
                    .map(|j| {
                        let (mut plus, mut minus) = (vec![0.0; n], vec![0.0; n]);
                        plus[j] = h;
                        minus[j] = -h;
                        (coeff(&plus, k) - coeff(&minus, k)) / (2.0 * h)
                    })
                    .collect()
            })
            .collect()
    }
}

/// The largest eigenvalue of the Hermitian-definite pencil `iV e = λ M e` (`V` real skew, `M`
/// symmetric positive definite) and its eigenvector (`e^H M e = 1`, as `(re, im)` pairs), by
/// nalgebra only: Cholesky `M = LLᵀ`, `S = L⁻¹VL⁻ᵀ`, the real symmetric embedding
/// `[[0, −S], [S, 0]]` of the Hermitian `iS` (its eigenvector `(x; y)` is `u = x + iy`), and
/// `e = L⁻ᵀu`. Also returns the next eigenvalue below (the embedding doubles each one).
pub fn top_pencil_eigenpair(v: &[Vec<f64>], m: &[Vec<f64>]) -> (f64, Vec<(f64, f64)>, f64) {
    use nalgebra::DMatrix;
    let n = v.len();
    let vm = DMatrix::from_fn(n, n, |i, j| v[i][j]);
    let mm = DMatrix::from_fn(n, n, |i, j| m[i][j]);
    let chol = nalgebra::Cholesky::new(mm).expect("M positive definite");
    let l = chol.l();
    let li = l.clone().try_inverse().expect("invertible");
    let s = &li * vm * li.transpose();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            let sij = 0.5 * (s[(i, j)] - s[(j, i)]);
            h[(i, n + j)] = -sij;
            h[(n + i, j)] = sij;
        }
    }
    let eig = nalgebra::SymmetricEigen::new(h);
    let mut order: Vec<usize> = (0..2 * n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let top = order[0];
    let lambda = eig.eigenvalues[top];
    let second = if 2 * n > 2 {
        eig.eigenvalues[order[2]]
    } else {
        0.0
    };
    let col = eig.eigenvectors.column(top);
    let norm: f64 = col.iter().map(|x| x * x).sum::<f64>().sqrt();
    let lt_inv = li.transpose();
    let (x, y): (Vec<f64>, Vec<f64>) = (
        (0..n).map(|i| col[i] / norm).collect(),
        (0..n).map(|i| col[n + i] / norm).collect(),
    );
    let e: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let (mut re, mut im) = (0.0, 0.0);
            for k in 0..n {
                re += lt_inv[(i, k)] * x[k];
                im += lt_inv[(i, k)] * y[k];
            }
            (re, im)
        })
        .collect();
    (lambda, e, second)
}

/// The `p = ∞` displacement per period of a heterogeneous body, as
/// [`grip_displacement_reference`] (pieces between the caller's events, the lowest group read
/// off at each piece's middle), with the group's grip shared in proportion to `μ_n L_n`: on a
/// piece the weighted middle `Σ_S μ_n L_n x_mid,n / Σ_S μ_n L_n` stays put, so
/// `Δx0 = −[Φ(b) − Φ(a)]`, `Φ = Σ_S μ_n L_n (Σ_{m<n} L_m ε_m + L_n ε_n/2) / Σ_S μ_n L_n`.
pub fn body_grip_displacement_reference(
    h: &dyn peristalsis_kinematics::StrainHistory,
    lengths: &[f64],
    mus: &[f64],
    events: &[f64],
    tie: f64,
) -> f64 {
    let n = h.segments();
    let period = h.period();
    let mut ts: Vec<f64> = events
        .iter()
        .map(|t| t.rem_euclid(period))
        .chain([0.0, period])
        .collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let potential = |e: &[f64], group: &[usize]| {
        let (mut total, mut weight) = (0.0, 0.0);
        for &g in group {
            let before: f64 = (0..g).map(|m| lengths[m] * e[m]).sum();
            let a = mus[g] * lengths[g];
            total += a * (before + 0.5 * lengths[g] * e[g]);
            weight += a;
        }
        total / weight
    };
    let mut dx = 0.0;
    for w in ts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b - a <= 0.0 {
            continue;
        }
        h.eval(0.5 * (a + b), &mut e, &mut r);
        let min = e.iter().copied().fold(f64::INFINITY, f64::min);
        let group: Vec<usize> = (0..n).filter(|&k| e[k] <= min + tie).collect();
        h.eval(b, &mut e, &mut r);
        let pb = potential(&e, &group);
        h.eval(a, &mut e, &mut r);
        let pa = potential(&e, &group);
        dx -= pb - pa;
    }
    dx
}
