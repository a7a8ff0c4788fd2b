//! Exact optimal gaits of long crawlers in O(N log N): the periodic part by FFT plus the rank-2
//! edge correction (section 3.2, "The Edge-Effect"; issue 7).
//!
//! **Quasi-circulant structure.** With `ε = J u` (eq. 15) the pencil `(iV, M)`, `M = G` or `I`,
//! is congruent to `(iV_u, M_u)`, `V_u = JᵀVJ`, `M_u = JᵀMJ`: same eigenvalues, eigenvectors
//! mapped by `J`. `J` differs from `J_per` (eq. 41) in one entry, `J = J_per + r e₀e_{N−1}ᵀ`,
//! `r = 1/L`, so (with `Vᵀ = −V`, `Mᵀ = M`, `e₀ᵀVe₀ = 0`)
//!
//! `V_u = V_u* + a e_{N−1}ᵀ − e_{N−1} aᵀ`, `a = r J_perᵀ V e₀`;
//! `M_u = M_u* + g e_{N−1}ᵀ + e_{N−1} gᵀ`, `g = r J_perᵀ M e₀ + ½ r² M₀₀ e_{N−1}`,
//!
//! and `V_u*`, `M_u*` are circulant (first rows in O(N) from the closed forms, see
//! [`crate::periodic`]). With the unitary DFT `F` (columns `f_k/√N`), for a shift `σ`
//!
//! `F^H (iV_u − σM_u) F = D(σ) + x̂ ê^H + ê x̂^H`, `D = diag(i v̂_k − σ m̂_k)`,
//! `x̂ = F^H(i a − σ g)`, `ê = F^H e_{N−1}` (`ê_k = e^{2πik/N}/√N`):
//!
//! a real diagonal plus a Hermitian rank-2 term `W Γ W^H`, `W = [x̂, ê]`, `Γ = [[0,1],[1,0]]`.
//!
//! **Counting eigenvalues (Sylvester, Haynsworth).** For a Hermitian-definite pencil the number
//! of eigenvalues above `σ` is the number of positive eigenvalues of `iV_u − σM_u`. The diagonal
//! is singular at the constant mode `k = 0` (both circulants vanish there) and wherever `σ`
//! equals a periodic mode eigenvalue; those indices `Z` get the value `δ > 0` in `D̃` and the
//! difference `d_k − δ` joins the low-rank part, `W = [x̂, ê, e_k (k ∈ Z)]`,
//! `Γ = diag([[0,1],[1,0]], d_k − δ)`. Inertia additivity on the bordered matrix
//! `[[D̃, W], [W^H, −Γ⁻¹]]` gives `In(D̃ + WΓW^H) = In(D̃) + In(S) − In(−Γ⁻¹)` with the
//! capacitance matrix `S = −Γ⁻¹ − W^H D̃⁻¹ W` (size `2 + |Z|`), and `π(−Γ⁻¹) = 1 + |Z|`, so
//!
//! **`#{λ > σ} = #{k ∉ Z : d_k(σ) > 0} + π(S(σ)) − 1`**, in O(N) per shift.
//!
//! **Eigenpairs.** Bisection on the count gives the largest eigenvalues (the counts of earlier
//! bisections bracket the later ones); the eigenvalue returned is the Rayleigh quotient of the
//! eigenvector computed there ([`StructuredPencil::refine`]), accurate to rounding. At an eigenvalue `λ` the kernel of
//! `D̃ + WΓW^H` is `z = −D̃⁻¹ W y` with `S(λ) y = 0` (derivation: `z = −D̃⁻¹WΓW^H z`, so
//! `y = ΓW^H z` satisfies `Γ⁻¹y = −W^H D̃⁻¹ W y`); `u = F z` by one inverse FFT and `e = J u`.
//! The residual `‖iVe − λMe‖ / (‖V‖_F ‖e‖)` is evaluated with O(N) products by `V` (Toeplitz
//! with linear entries: prefix sums) and `G` (semiseparable `f(min) h(max)` off the diagonal:
//! prefix sums). **Accuracy of the eigenvector:** by the Davis–Kahan theorem the angle to the
//! exact eigenvector is at most `‖r‖ / (gap·λ_min(M))`-ish; in the `M`-inner product,
//! `sin∠ ≤ ‖M^{-1/2} r‖ / (λ₁ − λ₂)` with `r = iVe − λ₁Me`, `e^H M e = 1`.

use crate::OptimError;
use crate::eigen::Eigenpair;
use crate::matrices::g_entries;
use faer::{Mat, Side, c64};
use peristalsis_friction::PModel;
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use std::f64::consts::TAU;

/// Relative gap below which the structured solver reports a degenerate top eigenspace. Its
/// eigenvalues agree with the dense solver's to about 1e-14 relative (tests), so it resolves
/// gaps the dense solver (1e-10, [`crate::eigen::DEGENERACY_TOLERANCE`]) cannot: the gap of the
/// top pair shrinks like N⁻² (6e-12 at N = 10⁶, p = 100, w = 1).
pub const STRUCTURED_DEGENERACY_TOLERANCE: f64 = 1e-13;

/// The cost matrix `M` of the pencil `(iV, M)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cost {
    /// `G = D(0) + w I` (section 3.2).
    Dissipation {
        w: f64,
    },
    Identity,
}

/// The pencil `(iV, M)` of an N-segment crawler in the Fourier/low-rank form of the module docs.
#[derive(Debug, Clone)]
pub struct StructuredPencil {
    n: usize,
    length: f64,
    cost: Cost,
    /// `s` of `V_ij = s(N + i − j)` (i < j).
    v_scale: f64,
    /// `i v̂_k` and `m̂_k`, the mode eigenvalues of `iV_u*` and `M_u*`.
    dv: Vec<f64>,
    dm: Vec<f64>,
    /// `F^H a`, `F^H g`, `F^H e_{N−1}`.
    a_hat: Vec<c64>,
    g_hat: Vec<c64>,
    e_hat: Vec<c64>,
    dv_max: f64,
    dm_max: f64,
    /// The edge vectors `a`, `g` themselves (for the tests and for users).
    a: Vec<f64>,
    g: Vec<f64>,
    /// `â_k = a_c`, `ĝ_k = g_c0 + g_c1 ê_k` (`k ≥ 1`) and `i v̂_k = cv sin θ_k`.
    a_c: f64,
    g_c0: f64,
    g_c1: f64,
    cv: f64,
}

fn fft(x: &mut [Complex<f64>], inverse: bool) {
    let mut planner = FftPlanner::<f64>::new();
    let plan = if inverse {
        planner.plan_fft_inverse(x.len())
    } else {
        planner.plan_fft_forward(x.len())
    };
    plan.process(x);
}

fn to_c64(z: Complex<f64>) -> c64 {
    c64::new(z.re, z.im)
}

/// Number of positive eigenvalues of a small Hermitian matrix.
fn positive(s: &Mat<c64>) -> Result<usize, OptimError> {
    let ev = s.self_adjoint_eigenvalues(Side::Lower).map_err(|_| {
        OptimError::EigenSolver("the capacitance eigensolver did not converge".into())
    })?;
    Ok(ev.iter().filter(|&&x| x > 0.0).count())
}

impl StructuredPencil {
    /// Builds the pencil in O(N log N): first rows of the circulants, the edge vectors `a`, `g`
    /// and their Fourier transforms.
    pub fn new(
        n: usize,
        length: f64,
        friction: PModel,
        cost: Cost,
    ) -> Result<StructuredPencil, OptimError> {
        if friction.is_neutral() {
            return Err(OptimError::NoMotion);
        }
        crate::matrices::check(n, length)?;
        let p = crate::matrices::finite_p(friction)?;
        let (w, identity) = match cost {
            Cost::Dissipation { w } => {
                crate::matrices::check_w(w)?;
                (w, false)
            }
            Cost::Identity => (0.0, true),
        };
        let (l, nf) = (length, n as f64);
        let l2 = l * l;
        // mode eigenvalues in closed form (crate::periodic::mode_closed_forms), accurate at small θ
        let (mut dv, mut dm) = (vec![0.0; n], vec![0.0; n]);
        for k in 1..n {
            let (v, m) = crate::periodic::mode_closed_forms(n, l, p, w, identity, k);
            dv[k] = v;
            dm[k] = m;
        }
        // edge vectors (module docs), from the first columns of V and M:
        // a = (s/L²)(N e₀ − 1), s = L(p − 1)/(2N²);
        // g = β 1 + (g₀ − β) e₀ + (g_{N−1} − β) e_{N−1} with, for G,
        //   β = L/(2N), g₀ = (L³(3 − N)/(6N) + w)/L², g_{N−1} = (L³(9 − 4N)/(24N) − w/2)/L²,
        // and for I: β = 0, g₀ = 1/L², g_{N−1} = −1/(2L²)
        let s_v = l * (p - 1.0) / (2.0 * nf * nf);
        let mut a_real = vec![-s_v / l2; n];
        a_real[0] += nf * s_v / l2;
        let (beta, g0, glast) = if identity {
            (0.0, 1.0 / l2, -0.5 / l2)
        } else {
            let l3 = l * l2;
            (
                l / (2.0 * nf),
                (l3 * (3.0 - nf) / (6.0 * nf) + w) / l2,
                (l3 * (9.0 - 4.0 * nf) / (24.0 * nf) - 0.5 * w) / l2,
            )
        };
        let mut g_real = vec![beta; n];
        g_real[0] = g0;
        g_real[n - 1] = glast;
        // their unitary DFTs in closed form: F^H e₀ = 1/√N, F^H 1 = √N e₀, F^H e_{N−1} = ê
        let sq = nf.sqrt();
        let e_hat: Vec<c64> = (0..n)
            .map(|k| c64::from_polar(1.0 / sq, TAU * k as f64 / n as f64))
            .collect();
        let a_hat: Vec<c64> = (0..n)
            .map(|k| c64::new(if k == 0 { 0.0 } else { s_v * sq / l2 }, 0.0))
            .collect();
        let g_hat: Vec<c64> = (0..n)
            .map(|k| {
                let mut z = e_hat[k] * (glast - beta) + c64::new((g0 - beta) / sq, 0.0);
                if k == 0 {
                    z += c64::new(beta * sq, 0.0);
                }
                z
            })
            .collect();
        let dv_max = dv.iter().fold(0.0f64, |x, y| x.max(y.abs()));
        let dm_max = dm.iter().fold(0.0f64, |x, y| x.max(y.abs()));
        Ok(StructuredPencil {
            n,
            length,
            cost,
            v_scale: s_v,
            dv,
            dm,
            a_hat,
            g_hat,
            e_hat,
            dv_max,
            dm_max,
            a: a_real,
            g: g_real,
            a_c: s_v * sq / l2,
            g_c0: (g0 - beta) / sq,
            g_c1: glast - beta,
            cv: -(p - 1.0) / (nf * l),
        })
    }

    pub fn segments(&self) -> usize {
        self.n
    }

    /// The mode eigenvalues `i v̂_k` of `iV_u*` and `m̂_k` of `M_u*`, `k = 0..N` (0 at `k = 0`).
    pub fn mode_eigenvalues(&self) -> (&[f64], &[f64]) {
        (&self.dv, &self.dm)
    }

    /// The edge vectors `a` and `g` of `V_u − V_u* = a e_{N−1}ᵀ − e_{N−1}aᵀ` and
    /// `M_u − M_u* = g e_{N−1}ᵀ + e_{N−1}gᵀ`.
    pub fn edge_vectors(&self) -> (&[f64], &[f64]) {
        (&self.a, &self.g)
    }

    /// The diagonal `D̃`, the singular set `Z` and `δ` at the shift `σ`.
    fn diagonal(&self, sigma: f64) -> (Vec<f64>, Vec<usize>, f64) {
        // δ > 0 on the scale of the diagonal (1 if the diagonal vanishes, as for N = 2 at σ = 0)
        let scale = self.dv_max + sigma.abs() * self.dm_max;
        let delta = if scale > 0.0 { scale } else { 1.0 };
        let tol = 1e-13 * scale;
        let mut z = vec![0];
        let mut d = Vec::with_capacity(self.n);
        d.push(delta);
        for k in 1..self.n {
            let x = self.dv[k] - sigma * self.dm[k];
            if x.abs() <= tol {
                z.push(k);
                d.push(delta);
            } else {
                d.push(x);
            }
        }
        (d, z, delta)
    }

    /// The capacitance matrix `S(σ)` and the number of positive `D̃` entries outside `Z`.
    fn capacitance(&self, sigma: f64) -> (Mat<c64>, Vec<f64>, Vec<usize>, Vec<c64>, usize) {
        let (d, z, delta) = self.diagonal(sigma);
        let x: Vec<c64> = (0..self.n)
            .map(|k| c64::new(0.0, 1.0) * self.a_hat[k] - self.g_hat[k] * sigma)
            .collect();
        let (mut q11, mut q12, mut q22) = (0.0, c64::new(0.0, 0.0), 0.0);
        let mut pos = 0;
        for k in 0..self.n {
            let inv = 1.0 / d[k];
            q11 += x[k].norm_sqr() * inv;
            q12 += x[k].conj() * self.e_hat[k] * inv;
            q22 += self.e_hat[k].norm_sqr() * inv;
            if k != 0 && d[k] > 0.0 && !z.contains(&k) {
                pos += 1;
            }
        }
        let m = 2 + z.len();
        let mut s = Mat::<c64>::zeros(m, m);
        s[(0, 0)] = c64::new(-q11, 0.0);
        s[(0, 1)] = c64::new(-1.0, 0.0) - q12;
        s[(1, 0)] = s[(0, 1)].conj();
        s[(1, 1)] = c64::new(-q22, 0.0);
        for (c, &k) in z.iter().enumerate() {
            // (W^H D̃⁻¹ W)_{1,z} = conj(x̂_k)/δ, (·)_{2,z} = conj(ê_k)/δ, (·)_{z,z} = 1/δ
            s[(0, 2 + c)] = -x[k].conj() / delta;
            s[(2 + c, 0)] = s[(0, 2 + c)].conj();
            s[(1, 2 + c)] = -self.e_hat[k].conj() / delta;
            s[(2 + c, 1)] = s[(1, 2 + c)].conj();
            let dk = self.dv[k] - sigma * self.dm[k];
            s[(2 + c, 2 + c)] = c64::new(1.0 / (delta - dk) - 1.0 / delta, 0.0);
        }
        (s, d, z, x, pos)
    }

    /// The number of eigenvalues of the pencil greater than `σ`, in O(N): one pass over the
    /// modes `k ≤ N/2`, each with its partner `N − k` (`ê_{N−k} = conj ê_k`,
    /// `i v̂_{N−k} = −i v̂_k`, `m̂_{N−k} = m̂_k`, `â_k = â` and `ĝ_k = ĝ⁰ + ĝ¹ ê_k` for `k ≠ 0`).
    pub fn count_above(&self, sigma: f64) -> Result<usize, OptimError> {
        let n = self.n;
        let scale = self.dv_max + sigma.abs() * self.dm_max;
        let delta = if scale > 0.0 { scale } else { 1.0 };
        let tol = 1e-13 * scale;
        let sq = (n as f64).sqrt();
        // â_k = a_c and ĝ_k = g0 + g1 ê_k for k ≥ 1; i v̂_k = cv sin θ_k = cv √N Im ê_k
        let (a_c, g0r, g1r, cv) = (self.a_c, self.g_c0, self.g_c1, self.cv);
        let (mut q11, mut q12r, mut q12i, mut inv_sum) = (0.0, 0.0, 0.0, 0.0);
        let mut pos = 0usize;
        let mut z: Vec<usize> = vec![0];
        let mut term = |k: usize,
                        er: f64,
                        ei: f64,
                        d: f64,
                        q11: &mut f64,
                        q12r: &mut f64,
                        q12i: &mut f64,
                        inv_sum: &mut f64| {
            let dd = if d.abs() <= tol {
                z.push(k);
                delta
            } else {
                if d > 0.0 {
                    pos += 1;
                }
                d
            };
            let inv = 1.0 / dd;
            // x = i â − σ ĝ
            let xr = -sigma * (g0r + g1r * er);
            let xi = a_c - sigma * g1r * ei;
            *q11 += (xr * xr + xi * xi) * inv;
            // conj(x) ê
            *q12r += (xr * er + xi * ei) * inv;
            *q12i += (xr * ei - xi * er) * inv;
            *inv_sum += inv;
        };
        // k = 0 is in Z: D̃ = δ
        {
            let x0 = c64::new(0.0, 1.0) * self.a_hat[0] - self.g_hat[0] * sigma;
            let e0 = self.e_hat[0];
            let inv = 1.0 / delta;
            q11 += x0.norm_sqr() * inv;
            let c = x0.conj() * e0 * inv;
            q12r += c.re;
            q12i += c.im;
            inv_sum += inv;
        }
        let half = (n - 1) / 2;
        for k in 1..=half {
            let e = self.e_hat[k];
            let dv = cv * sq * e.im;
            let dm = self.dm[k];
            term(
                k,
                e.re,
                e.im,
                dv - sigma * dm,
                &mut q11,
                &mut q12r,
                &mut q12i,
                &mut inv_sum,
            );
            term(
                n - k,
                e.re,
                -e.im,
                -dv - sigma * dm,
                &mut q11,
                &mut q12r,
                &mut q12i,
                &mut inv_sum,
            );
        }
        if n % 2 == 0 && n >= 2 {
            let k = n / 2;
            let e = self.e_hat[k];
            term(
                k,
                e.re,
                e.im,
                self.dv[k] - sigma * self.dm[k],
                &mut q11,
                &mut q12r,
                &mut q12i,
                &mut inv_sum,
            );
        }
        let q22 = inv_sum / n as f64;
        z.sort_unstable();
        let m = 2 + z.len();
        let mut s = Mat::<c64>::zeros(m, m);
        s[(0, 0)] = c64::new(-q11, 0.0);
        s[(0, 1)] = c64::new(-1.0 - q12r, -q12i);
        s[(1, 0)] = s[(0, 1)].conj();
        s[(1, 1)] = c64::new(-q22, 0.0);
        for (c, &k) in z.iter().enumerate() {
            let xk = c64::new(0.0, 1.0) * self.a_hat[k] - self.g_hat[k] * sigma;
            s[(0, 2 + c)] = -xk.conj() / delta;
            s[(2 + c, 0)] = s[(0, 2 + c)].conj();
            s[(1, 2 + c)] = -self.e_hat[k].conj() / delta;
            s[(2 + c, 1)] = s[(1, 2 + c)].conj();
            let dk = self.dv[k] - sigma * self.dm[k];
            s[(2 + c, 2 + c)] = c64::new(1.0 / (delta - dk) - 1.0 / delta, 0.0);
        }
        let p = positive(&s)?;
        (pos + p).checked_sub(1).ok_or_else(|| {
            OptimError::EigenSolver(format!(
                "inconsistent inertia at σ = {sigma} (capacitance matrix has no positive eigenvalue)"
            ))
        })
    }

    /// The eigenvector for the eigenvalue `lambda` (ε-coordinates, `e^H M e = 1`).
    pub fn eigenvector(&self, lambda: f64) -> Result<Vec<c64>, OptimError> {
        let z = self.fourier_eigenvector(lambda)?;
        self.to_strains(z)
    }

    /// The eigenvector in Fourier coordinates of `u` (`u = F z`): `z = −D̃⁻¹ W y`, `S(λ) y = 0`.
    pub fn fourier_eigenvector(&self, lambda: f64) -> Result<Vec<c64>, OptimError> {
        let (s, d, z, x, _) = self.capacitance(lambda);
        let evd = s.self_adjoint_eigen(Side::Lower).map_err(|_| {
            OptimError::EigenSolver("the capacitance eigensolver did not converge".into())
        })?;
        let vals = evd.S();
        let mut best = 0;
        for i in 0..s.nrows() {
            if vals[i].re.abs() < vals[best].re.abs() {
                best = i;
            }
        }
        let y: Vec<c64> = (0..s.nrows()).map(|i| evd.U()[(i, best)]).collect();
        let n = self.n;
        let buf: Vec<c64> = (0..n)
            .map(|k| {
                let mut wy = x[k] * y[0] + self.e_hat[k] * y[1];
                for (c, &kz) in z.iter().enumerate() {
                    if kz == k {
                        wy += y[2 + c];
                    }
                }
                -wy / d[k]
            })
            .collect();
        Ok(buf)
    }

    /// `e = J F z`, normalised `e^H M e = 1`.
    fn to_strains(&self, z: Vec<c64>) -> Result<Vec<c64>, OptimError> {
        let n = self.n;
        let mut buf: Vec<Complex<f64>> = z.into_iter().map(|v| Complex::new(v.re, v.im)).collect();
        // u = F z: the unnormalised inverse transform divided by √N
        fft(&mut buf, true);
        let sq = (n as f64).sqrt();
        let u: Vec<c64> = buf.into_iter().map(|w| to_c64(w / sq)).collect();
        // e = J u
        let mut e: Vec<c64> = (0..n)
            .map(|i| {
                let prev = if i == 0 { c64::new(0.0, 0.0) } else { u[i - 1] };
                (u[i] - prev) / self.length
            })
            .collect();
        let me = self.apply_cost(&e);
        let norm: f64 = e
            .iter()
            .zip(&me)
            .map(|(a, b)| (a.conj() * b).re)
            .sum::<f64>();
        if !(norm > 0.0) {
            return Err(OptimError::EigenSolver(
                "the structured eigenvector vanished".into(),
            ));
        }
        let scale = 1.0 / norm.sqrt();
        for v in &mut e {
            *v *= scale;
        }
        Ok(e)
    }

    /// The Rayleigh quotient in Fourier coordinates, `z^H (D_V + i(âê^H − êâ^H)) z /
    /// z^H (D_M + ĝê^H + êĝ^H) z = (Σ iv̂_k|z_k|² − 2 Im(conj(â^H z) ê^H z)) / (Σ m̂_k|z_k|² +
    /// 2 Re(conj(ĝ^H z) ê^H z))`: sums of like-signed terms, accurate to rounding at any N (the
    /// ε-space quotient with O(N) prefix sums loses ~N² ε: 9e-12 at N = 10⁶).
    pub fn fourier_rayleigh_quotient(&self, z: &[c64]) -> f64 {
        let (mut nv, mut nm) = (0.0, 0.0);
        let (mut pa, mut pe, mut pg) = (c64::new(0.0, 0.0), c64::new(0.0, 0.0), c64::new(0.0, 0.0));
        for k in 0..self.n {
            let w = z[k].norm_sqr();
            nv += self.dv[k] * w;
            nm += self.dm[k] * w;
            pa += self.a_hat[k].conj() * z[k];
            pe += self.e_hat[k].conj() * z[k];
            pg += self.g_hat[k].conj() * z[k];
        }
        let num = nv - 2.0 * (pa.conj() * pe).im;
        let den = nm + 2.0 * (pg.conj() * pe).re;
        num / den
    }

    /// The eigenvector at a bisected eigenvalue and the eigenvalue refined as its Rayleigh
    /// quotient (error quadratic in the eigenvector's, evaluated in Fourier coordinates): the
    /// count's zero crossing can be off by ~1e-12 relative when the capacitance sums cancel
    /// (identity cost at large N), the Rayleigh quotient is not. A refinement that moves the eigenvalue by more than 1e-8 relative means
    /// the two disagree, and is reported.
    pub fn refine(&self, lambda: f64) -> Result<(f64, Vec<c64>), OptimError> {
        let z = self.fourier_eigenvector(lambda)?;
        let rq = self.fourier_rayleigh_quotient(&z);
        let e = self.to_strains(z)?;
        if !((rq - lambda).abs() <= 1e-8 * lambda.abs()) {
            return Err(OptimError::EigenSolver(format!(
                "structured solver: bisection gives λ = {lambda}, the Rayleigh quotient of its eigenvector {rq}"
            )));
        }
        Ok((rq, e))
    }

    /// `V x` in O(N) (prefix sums of `x_j` and `j x_j`).
    pub fn apply_v(&self, x: &[c64]) -> Vec<c64> {
        let n = self.n;
        let nf = n as f64;
        let s = self.v_scale;
        let zero = c64::new(0.0, 0.0);
        // suffix sums over j > i of x_j and j x_j; prefix sums over j < i
        let (mut suf0, mut suf1) = (zero, zero);
        for (j, xj) in x.iter().enumerate() {
            suf0 += xj;
            suf1 += xj * j as f64;
        }
        let (mut pre0, mut pre1) = (zero, zero);
        let mut out = vec![zero; n];
        for i in 0..n {
            suf0 -= x[i];
            suf1 -= x[i] * i as f64;
            let fi = i as f64;
            // Σ_{j>i} s(N + i − j) x_j − Σ_{j<i} s(N + j − i) x_j
            out[i] = (suf0 * (nf + fi) - suf1) * s - (pre0 * (nf - fi) + pre1) * s;
            pre0 += x[i];
            pre1 += x[i] * fi;
        }
        out
    }

    /// `M x` in O(N): `G` is `c f(min) h(max)` off the diagonal, `f(i) = 2i + 1`,
    /// `h(j) = 2N − 2j − 1` (0-based), `c = L³/(4N)`, plus its own diagonal.
    pub fn apply_cost(&self, x: &[c64]) -> Vec<c64> {
        let n = self.n;
        match self.cost {
            Cost::Identity => x.to_vec(),
            Cost::Dissipation { w } => {
                let g = g_entries(n, self.length, w).expect("validated in new");
                let nf = n as f64;
                let c = self.length.powi(3) / (4.0 * nf);
                let f = |i: usize| 2.0 * i as f64 + 1.0;
                let h = |j: usize| 2.0 * nf - 2.0 * j as f64 - 1.0;
                let zero = c64::new(0.0, 0.0);
                let mut suf: c64 = x.iter().enumerate().map(|(j, xj)| xj * h(j)).sum();
                let mut pre = zero;
                let mut out = vec![zero; n];
                for i in 0..n {
                    suf -= x[i] * h(i);
                    out[i] = (pre * h(i) + suf * f(i)) * c + x[i] * g(i, i);
                    pre += x[i] * f(i);
                }
                out
            }
        }
    }

    /// `‖V‖_F = s √2 · N(N − 1)/2` (closed form: `N − d` pairs at distance `d`, each `s(N − d)`).
    pub fn v_frobenius(&self) -> f64 {
        let nf = self.n as f64;
        self.v_scale.abs() * std::f64::consts::SQRT_2 * nf * (nf - 1.0) / 2.0
    }

    /// `‖iVe − λMe‖ / (‖V‖_F ‖e‖)` in O(N).
    pub fn residual(&self, lambda: f64, e: &[c64]) -> f64 {
        let ve = self.apply_v(e);
        let me = self.apply_cost(e);
        let r: f64 = ve
            .iter()
            .zip(&me)
            .map(|(v, m)| (c64::new(0.0, 1.0) * v - m * lambda).norm_sqr())
            .sum::<f64>()
            .sqrt();
        let en: f64 = e.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        r / (self.v_frobenius() * en).max(f64::MIN_POSITIVE)
    }

    /// The `k` largest eigenvalues, descending, each to machine precision by bisection on
    /// [`count_above`](Self::count_above). Errors if the pencil has fewer than `k` positive
    /// eigenvalues.
    pub fn largest_eigenvalues(&self, k: usize) -> Result<Vec<f64>, OptimError> {
        if k == 0 {
            return Ok(vec![]);
        }
        let positive = self.count_above(0.0)?;
        if positive < k {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "at most the number of positive eigenvalues, ⌊N/2⌋",
            });
        }
        // upper bound: double a periodic estimate until nothing lies above it
        let mut hi = (1..self.n)
            .filter(|&j| self.dm[j] > 0.0)
            .map(|j| (self.dv[j] / self.dm[j]).abs())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut evaluated: Vec<(f64, usize)> = vec![(0.0, positive)];
        let mut tries = 0;
        loop {
            let c = self.count_above(hi)?;
            evaluated.push((hi, c));
            if c == 0 {
                break;
            }
            hi *= 2.0;
            tries += 1;
            if tries > 2000 {
                return Err(OptimError::Overflow {
                    what: "the eigenvalue bracket",
                });
            }
        }
        let mut out = Vec::with_capacity(k);
        for j in 1..=k {
            // bracket from all counts so far: count(lo) ≥ j > count(hi)
            let lo0 = evaluated
                .iter()
                .filter(|(_, c)| *c >= j)
                .map(|(s, _)| *s)
                .fold(f64::NEG_INFINITY, f64::max);
            let hi0 = evaluated
                .iter()
                .filter(|(_, c)| *c < j)
                .map(|(s, _)| *s)
                .fold(f64::INFINITY, f64::min);
            let (mut lo, mut hi) = (lo0, hi0);
            for _ in 0..1100 {
                let mid = 0.5 * (lo + hi);
                if !(mid > lo && mid < hi) || hi - lo <= 2.0 * f64::EPSILON * hi {
                    break;
                }
                let c = self.count_above(mid)?;
                evaluated.push((mid, c));
                if c >= j {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        Ok(out)
    }

    /// The top eigenpair, the next eigenvalue, the relative gap and the residual, as the dense
    /// solver reports them ([`crate::largest_eigenpair`]).
    pub fn largest_eigenpair(&self) -> Result<Eigenpair, OptimError> {
        // the second eigenvalue below λ₁ is 0 (odd N) or −λ₁ when there is one positive pair
        let k = self.count_above(0.0)?.clamp(1, 2);
        let top = self.largest_eigenvalues(k)?;
        let lambda = top[0];
        let second = top.get(1).copied().unwrap_or(0.0);
        if !(lambda > 0.0) {
            return Err(OptimError::NoMotion);
        }
        let relative_gap = (lambda - second) / lambda;
        if relative_gap <= STRUCTURED_DEGENERACY_TOLERANCE {
            return Err(OptimError::DegenerateEigenspace { lambda, second });
        }
        let (lambda, vector) = self.refine(lambda)?;
        let residual = self.residual(lambda, &vector);
        Ok(Eigenpair {
            lambda,
            vector,
            second,
            relative_gap,
            residual,
        })
    }
}
