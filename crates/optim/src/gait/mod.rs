//! Optimal gaits in the small-deformation regime (section 2.2, eqs. 20–25; section 3.2).
//!
//! For `ε(t) = Re(a e^{2πikt/T})`, `a ∈ ℂᴺ`, averaging over a period gives
//! `∫_0^T ε̇·Vε dt = −πk a^H (iV) a` and
//! `∫_0^T (Aε·ε + Bε̇·ε̇) dt = (T/2) a^H M_k a`, `M_k = A + (2πk/T)² B`.
//! A general periodic gait is a sum of harmonics and both functionals are sums over `k` of
//! these terms (the cross terms average to zero), so the cost can be spent on any mix of
//! harmonics and the displacement is a weighted sum of the per-harmonic optima: the optimum
//! puts the whole cost `c` on the best single harmonic (the paper's "difficult" case A, B ≠ 0
//! is therefore a one-dimensional search over `k`). For harmonic `k`, with `e` the eigenvector
//! of the largest eigenvalue `λ_k` of `iV e = λ M_k e` (`e^H M_k e = 1`), the optimum is
//! `a = |α| ē` (moving right) or `a = |α| e` (moving left), `|α|² = 2c/T`, and
//!
//! **predicted displacement per period `Δx0 = 2π k λ_k c / T`.**
//!
//! Special cases: `A = 0` (the paper's main case, `B = G`): `k* = 1` and, with `λ_B` the
//! eigenvalue of `(iV, B)`, `Δx0 = λ_B c T / (2π)`; `B = 0` with the frequency prescribed
//! (`k = 1`, eq. 23): `Δx0 = 2π λ_A c / T`. When both are non-zero, `λ_k ≤ λ_B (T/2πk)²`
//! bounds `Δ_k ≤ λ_B c T/(2πk)`, which ends the search over `k`.
//!
//! The gait is reported as `ε_n(t) = ρ_n sin(2πkt/T + ϑ_n)` (eq. 25) with the phase of segment
//! 1 set to zero (a time shift, equally optimal).

use crate::OptimError;
use crate::cases::{Term, combine, gait_from, solve_cases, unit_scaling};
use crate::eigen::{Eigenpair, largest_eigenpair};
use crate::kernel::Dispatch;
use crate::matrices::{g_matrix, v_matrix};
use crate::structured::{Cost, StructuredPencil};
use faer::{Mat, c64};
use peristalsis_friction::PModel;
use std::f64::consts::{PI, TAU};

mod arrays;
mod ipd;
#[cfg(test)]
mod tests;

pub(crate) use arrays::{GaitArrays, amplitudes_moduli_phases};
pub use ipd::{ipd_fit, ipd_fit_amplitudes};
pub(crate) use ipd::{ipd_fit_amplitudes_with, regression_from_sums};

/// The largest harmonic the search of the case A, B ≠ 0 examines. The scan ends at the first
/// `k` whose bound `λ_B c T/(2πk)` (module docs) is below the best displacement so far; one
/// that has not ended by this harmonic is an error ([`OptimError::HarmonicSearch`]), not an
/// answer (the scan had stopped at 100000 and reported it as optimal with the displacement
/// still growing). Each harmonic is one eigenproblem: 10⁴ of them take about 0.1 s at N = 10.
pub const MAX_HARMONIC: usize = 10_000;

/// Which eigensolver runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// Cholesky reduction and a dense symmetric eigensolve, O(N³) ([`crate::eigen`]).
    Dense,
    /// Fourier modes plus the rank-2 edge correction, O(N log N) ([`crate::structured`]).
    Structured,
    /// `Structured` from [`AUTO_THRESHOLD`] segments on, `Dense` below.
    #[default]
    Auto,
}

/// The segment count from which `Solver::Auto` uses the structured solver: measured with
/// `cargo bench --bench structured` (`crossover/*`, `benches/README.md`), the two cost the
/// same near N ≈ 26–27 on the reference machine (three series, after the branch-free count
/// kernel and the LDLᴴ inertia; it was 43–44 before).
pub const AUTO_THRESHOLD: usize = 27;

impl Solver {
    /// `Dense` or `Structured` for `n` segments.
    pub fn resolve(self, n: usize) -> Solver {
        match self {
            Solver::Auto if n >= AUTO_THRESHOLD => Solver::Structured,
            Solver::Auto => Solver::Dense,
            s => s,
        }
    }
}

/// A quadratic cost term of eq. (17).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CostMatrix {
    Zero,
    Identity,
    /// `G = D(0) + w I` (section 3.2).
    Dissipation,
}

/// The optimal-control problem.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitProblem {
    pub segments: usize,
    pub length: f64,
    pub friction: PModel,
    /// Weight `w` of the control cost in `G = D(0) + w I`.
    pub w: f64,
    pub period: f64,
    /// The cost `c` of eq. (17) per period.
    pub cost: f64,
    pub a: CostMatrix,
    pub b: CostMatrix,
}

/// The identical-phase-difference fit of section 3.2 (eqs. 32–33, Figure 6).
#[derive(Debug, Clone, PartialEq)]
pub struct IpdFit {
    /// `ρ̄`: mean modulus.
    pub rho: f64,
    /// `ϑ*`: fitted phase step (least squares on the unwrapped phases).
    pub step: f64,
    /// `ϑ₀` with `ϑ_n ≈ nϑ* + ϑ₀`, `n = 1..N`.
    pub theta0: f64,
    /// `|ρ_n e^{iϑ_n} − ρ̄ e^{i(nϑ*+ϑ₀)}| / ρ_n` per segment.
    pub relative_errors: Vec<f64>,
    pub max_relative_error: f64,
}

/// The optimal gait and its diagnostics.
#[derive(Debug, Clone)]
pub struct OptimalGait {
    /// Top eigenpair of `(iV, M)` for the cost matrix `M` used (`B` if `A = 0`, `A` if `B = 0`,
    /// `A + (2πk*/T)² B` otherwise).
    pub eigen: Eigenpair,
    /// The optimal harmonic `k*`.
    pub harmonic: usize,
    /// Complex amplitudes of the right-moving gait, `ε_n(t) = Re(a_n e^{2πik*t/T})`.
    pub amplitudes: Vec<c64>,
    /// `ρ_n`, `ϑ_n` of `ε_n(t) = ρ_n sin(2πk*t/T + ϑ_n)`, `ϑ_1 = 0`.
    pub moduli: Vec<f64>,
    pub phases: Vec<f64>,
    /// `ϑ_{n+1} − ϑ_n` wrapped to `(−π, π]`.
    pub phase_steps: Vec<f64>,
    pub ipd: IpdFit,
    /// `2πk*λc/T`, the small-deformation displacement per period (to the right).
    pub predicted_displacement: f64,
    /// `(k, Δ_k)` for every harmonic examined.
    pub harmonics_examined: Vec<(usize, f64)>,
}

/// Wraps an angle to `(−π, π]`.
pub fn wrap_angle(x: f64) -> f64 {
    let mut y = x.rem_euclid(TAU);
    if y > PI {
        y -= TAU;
    }
    y
}

fn cost_matrix(kind: CostMatrix, g: &Mat<f64>) -> Option<Mat<f64>> {
    let n = g.nrows();
    match kind {
        CostMatrix::Zero => None,
        CostMatrix::Identity => Some(Mat::identity(n, n)),
        CostMatrix::Dissipation => Some(g.clone()),
    }
}

pub(crate) fn name(kind: CostMatrix, role: &'static str) -> &'static str {
    match (kind, role) {
        (CostMatrix::Dissipation, "a") => "A = G = D(0) + w·I",
        (CostMatrix::Dissipation, _) => "B = G = D(0) + w·I",
        (_, "a") => "A",
        _ => "B",
    }
}

impl GaitProblem {
    fn validate(&self) -> Result<(), OptimError> {
        for (name, v) in [("period", self.period), ("cost", self.cost)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(OptimError::InvalidParameter {
                    name,
                    value: v,
                    allowed: "a finite number > 0",
                });
            }
        }
        if self.friction.is_neutral() {
            return Err(OptimError::NoMotion);
        }
        if self.a == CostMatrix::Zero && self.b == CostMatrix::Zero {
            return Err(OptimError::NoCost);
        }
        Ok(())
    }

    /// Solves the problem (see the module docs) with the dense solver.
    pub fn solve(&self) -> Result<OptimalGait, OptimError> {
        self.solve_with(Solver::Dense)
    }

    /// `sa·A + sb·B` as `scale·G(w')` or `scale·I` (`G(w') = D(0) + w' I`), with the
    /// friction coefficient `mu` of [`combine`] (1 for this problem).
    fn combine(&self, sa: f64, sb: f64, mu: f64) -> Option<(Cost, f64)> {
        combine(self.a, self.b, self.w, sa, sb, mu)
    }

    /// The structured pencil of the problem at unit length, and the factors that take its
    /// eigenvalues and eigenvectors to length `L`: `V(L) = L V(1)` (`V ∝ L(p − 1)/(2N²)`),
    /// `G(L, w) = L³ G(1, w/L³)` (every entry of `D(0)` carries `L³`, eq. 27) and `I` fixed, so
    /// `(iV(L), M(L))` has the eigenvalues `λ(1)/L²` (`M = G`, with `w/L³`) or `L λ(1)`
    /// (`M = I`), the same eigenvectors, `M(L)`-normalised as `e(1) L^{−3/2}` or `e(1)`, and the
    /// same relative residual (the dense path takes the same scaling, `unit_dense`). Solved at
    /// `L = 1` the pencil is as well scaled for every `L`:
    /// at N = 20000, `L = 10³`, `w = 10⁹` the pencil built at that length gave residual 1.0e-10
    /// and λ 4.5e-13 away, at unit length 4.6e-14 (suite test
    /// `structured_gaits_are_invariant_under_length_scaling`). `L = 1` (or a scaling out of
    /// range) is the pencil itself, factors 1: the same bits as before.
    fn unit_pencil(&self, cost: Cost) -> Result<(StructuredPencil, f64, f64), OptimError> {
        match self.unit_scaling(cost) {
            Some((c, lf, vf)) => Ok((
                StructuredPencil::new(self.segments, 1.0, self.friction, c)?,
                lf,
                vf,
            )),
            None => Ok((
                StructuredPencil::new(self.segments, self.length, self.friction, cost)?,
                1.0,
                1.0,
            )),
        }
    }

    /// The cost at unit length and the eigenvalue and eigenvector factors of
    /// [`unit_pencil`](Self::unit_pencil); `None` at `L = 1` or where the scaling leaves the
    /// range of normal numbers.
    fn unit_scaling(&self, cost: Cost) -> Option<(Cost, f64, f64)> {
        unit_scaling(self.length, cost)
    }

    /// The dense matrices `V(1)` and `scale·M(1)` of the unit-length problem of
    /// [`unit_scaling`](Self::unit_scaling).
    fn unit_dense(&self, cost: Cost, scale: f64) -> Result<(Mat<f64>, Mat<f64>), OptimError> {
        let (v, m) = self.dense_pencil(1.0, cost)?;
        if scale == 1.0 {
            return Ok((v, m));
        }
        let n = self.segments;
        Ok((v, Mat::from_fn(n, n, |i, j| scale * m[(i, j)])))
    }

    /// The dense `V` and cost matrix (`G` with its `w`, or `I`) at length `length`.
    fn dense_pencil(&self, length: f64, cost: Cost) -> Result<(Mat<f64>, Mat<f64>), OptimError> {
        let n = self.segments;
        let m = match cost {
            Cost::Dissipation { w } => g_matrix(n, length, w)?,
            Cost::Identity => Mat::identity(n, n),
        };
        Ok((v_matrix(n, length, self.friction)?, m))
    }

    /// The top eigenpair of `(iV, scale·M)` by the chosen solver, normalised `e^H (scale·M) e = 1`.
    fn eigenpair(
        &self,
        v: &Mat<f64>,
        dense: &Mat<f64>,
        cost: Cost,
        scale: f64,
        solver: Solver,
        b_name: &'static str,
    ) -> Result<Eigenpair, OptimError> {
        match solver.resolve(self.segments) {
            Solver::Structured => {
                let (sp, lf, vf) = self.unit_pencil(cost)?;
                let e = sp.largest_eigenpair()?;
                let r = scale.sqrt();
                // in place (the same divisions, no second vector of 16 N bytes), and not at all
                // for the scale 1 of a single cost matrix at L = 1 (a division by 1 is exact)
                let mut vector = e.vector;
                if vf != 1.0 {
                    for z in &mut vector {
                        *z *= vf;
                    }
                }
                if r != 1.0 {
                    for z in &mut vector {
                        *z /= r;
                    }
                }
                Ok(Eigenpair {
                    lambda: e.lambda * lf / scale,
                    vector,
                    second: e.second * lf / scale,
                    relative_gap: e.relative_gap,
                    residual: e.residual,
                })
            }
            // the dense solver on the unit-length problem too: at N = 1001, L = 10⁴ the
            // matrices at that length gave λ 2e-5 off (residual 2.3e-7), at L = 100 a spurious
            // degeneracy
            _ => match self.unit_scaling(cost) {
                Some((c, lf, vf)) => {
                    let (v1, m1) = self.unit_dense(c, scale)?;
                    let e = largest_eigenpair(&v1, &m1, b_name)?;
                    Ok(Eigenpair {
                        lambda: e.lambda * lf,
                        vector: e.vector.iter().map(|z| z * vf).collect(),
                        second: e.second * lf,
                        relative_gap: e.relative_gap,
                        residual: e.residual,
                    })
                }
                None => largest_eigenpair(v, dense, b_name),
            },
        }
    }

    /// Solves the problem with the dense (O(N³)) or the structured (O(N log N), module
    /// [`crate::structured`]) eigensolver; `Auto` picks by [`AUTO_THRESHOLD`].
    ///
    /// The structured solver and the gait's vectorised loops run the kernel in effect on this
    /// thread ([`crate::kernel`]; [`crate::with_kernel`] forces one).
    pub fn solve_with(&self, solver: Solver) -> Result<OptimalGait, OptimError> {
        self.solve_with_mu(solver, 1.0)
    }

    /// [`solve_with`](Self::solve_with) when the dissipation is that of friction coefficient
    /// `mu` (`G = μ D(0) + w I`, [`combine`]); `mu = 1` is this problem (the same bits).
    pub(crate) fn solve_with_mu(&self, solver: Solver, mu: f64) -> Result<OptimalGait, OptimError> {
        self.validate()?;
        let dispatch = Dispatch::current()?;
        let structured = solver.resolve(self.segments) == Solver::Structured;
        // the dense matrices only when the dense solver runs
        let (v, g) = if structured {
            crate::matrices::check(self.segments, self.length)?;
            crate::matrices::check_w(self.w)?;
            (Mat::zeros(0, 0), Mat::zeros(0, 0))
        } else if mu == 1.0 {
            (
                v_matrix(self.segments, self.length, self.friction)?,
                g_matrix(self.segments, self.length, self.w)?,
            )
        } else {
            let g = g_matrix(self.segments, self.length, self.w / mu)?;
            (
                v_matrix(self.segments, self.length, self.friction)?,
                Mat::from_fn(g.nrows(), g.ncols(), |i, j| mu * g[(i, j)]),
            )
        };
        let empty = Mat::<f64>::zeros(0, 0);
        let a = if structured {
            None
        } else {
            cost_matrix(self.a, &g)
        };
        let b = if structured {
            None
        } else {
            cost_matrix(self.b, &g)
        };
        let has_a = self.a != CostMatrix::Zero;
        let mut eig = |term: Term| {
            let (sa, sb) = term.weights();
            let (cost, sc) = self.combine(sa, sb, mu).ok_or(OptimError::NoCost)?;
            match term {
                Term::B => self.eigenpair(
                    &v,
                    b.as_ref().unwrap_or(&empty),
                    cost,
                    sc,
                    solver,
                    name(self.b, "b"),
                ),
                Term::A => self.eigenpair(
                    &v,
                    a.as_ref().unwrap_or(&empty),
                    cost,
                    sc,
                    solver,
                    name(self.a, "a"),
                ),
                Term::Both(s) => {
                    let m = match (&a, &b) {
                        (Some(am), Some(bm)) => {
                            Mat::from_fn(am.nrows(), am.ncols(), |i, j| am[(i, j)] + s * bm[(i, j)])
                        }
                        _ => Mat::zeros(0, 0),
                    };
                    self.eigenpair(&v, &m, cost, sc, solver, "A + (2πk/T)²·B")
                }
            }
        };
        let (eigen, harmonic, examined, lambda_m) =
            solve_cases(self.a, self.b, self.period, self.cost, &mut eig)?;
        Ok(gait_from(
            self.period,
            self.cost,
            eigen,
            harmonic,
            lambda_m,
            has_a,
            examined,
            dispatch,
        ))
    }

    /// The `k` best gaits (the near-optimal band, section "band" of issue 7) for `A = 0`: the
    /// eigenvectors of the `k` largest eigenvalues of `(iV, B)`, each as a gait of cost `c`, and
    /// the eigenvalue after them (`band_next`), so `(λ_k − λ_{k+1})/λ_1` is the gap after the band.
    pub fn band(&self, k: usize, solver: Solver) -> Result<Band, OptimError> {
        self.band_mu(k, solver, 1.0)
    }

    /// [`band`](Self::band) when the dissipation is that of friction coefficient `mu`
    /// ([`combine`]); `mu = 1` is this problem (the same bits).
    pub(crate) fn band_mu(&self, k: usize, solver: Solver, mu: f64) -> Result<Band, OptimError> {
        self.validate()?;
        let dispatch = Dispatch::current()?;
        if self.a != CostMatrix::Zero {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "a band of gaits only for a = zero (one harmonic, one pencil (iV, B))",
            });
        }
        let n = self.segments;
        if k == 0 || k > n / 2 {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "1 ≤ K ≤ ⌊N/2⌋ (the positive eigenvalues of (iV, B))",
            });
        }
        let (cost, scale) = self.combine(0.0, 1.0, mu).ok_or(OptimError::NoCost)?;
        let (pairs, next) = match solver.resolve(n) {
            Solver::Structured => {
                let (sp, lf, vf) = self.unit_pencil(cost)?;
                let positive = sp.count_above(0.0)?;
                // the band and the eigenvalue after it in one joint bisection
                let mut lams =
                    sp.largest_eigenvalues_above_zero((k + 1).min(positive), positive)?;
                let next = if positive > k {
                    lams.pop().unwrap_or(0.0)
                } else {
                    0.0
                };
                let mut pairs = Vec::with_capacity(k);
                for l in lams {
                    let (lambda, mut e, residual) = sp.refine(l)?;
                    if vf != 1.0 {
                        for z in &mut e {
                            *z *= vf;
                        }
                    }
                    pairs.push((lambda * lf, e, residual));
                }
                (pairs, next * lf)
            }
            _ => match self.unit_scaling(cost) {
                Some((c, lf, vf)) => {
                    let (v, m) = self.unit_dense(c, 1.0)?;
                    let (pairs, next) = crate::eigen::top_eigenpairs(&v, &m, k, name(self.b, "b"))?;
                    (
                        pairs
                            .into_iter()
                            .map(|(l, e, r)| (l * lf, e.iter().map(|z| z * vf).collect(), r))
                            .collect(),
                        next * lf,
                    )
                }
                None => {
                    let (v, m) = self.dense_pencil(self.length, cost)?;
                    crate::eigen::top_eigenpairs(&v, &m, k, name(self.b, "b"))?
                }
            },
        };
        let r = scale.sqrt();
        let top = pairs.first().map(|p| p.0 / scale).unwrap_or(0.0);
        let gaits = pairs
            .into_iter()
            .map(|(lambda, e, residual)| {
                let lambda = lambda / scale;
                let eigen = Eigenpair {
                    lambda,
                    vector: e.iter().map(|z| z / r).collect(),
                    second: f64::NAN,
                    relative_gap: (top - lambda) / top,
                    residual,
                };
                let lm = lambda * (self.period / TAU).powi(2);
                let d = TAU * lm * self.cost / self.period;
                gait_from(
                    self.period,
                    self.cost,
                    eigen,
                    1,
                    lm,
                    false,
                    vec![(1, d)],
                    dispatch,
                )
            })
            .collect();
        Ok(Band {
            gaits,
            next: next / scale,
        })
    }
}

/// The near-optimal band: the `K` best gaits (best first) and the eigenvalue after them. In each
/// gait `eigen.relative_gap` is `(λ₁ − λ_j)/λ₁`, its distance below the optimum.
#[derive(Debug, Clone)]
pub struct Band {
    pub gaits: Vec<OptimalGait>,
    pub next: f64,
}
