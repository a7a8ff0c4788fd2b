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

/// [`wrap_angle`] for a difference of two angles in `(−π, π]`, i.e. `x ∈ (−2π, 2π)`: one
/// comparison instead of a floating-point remainder.
#[inline(always)]
fn wrap_difference(x: f64) -> f64 {
    if x > PI {
        x - TAU
    } else if x <= -PI {
        x + TAU
    } else {
        x
    }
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

/// `(−1)^k/(2k + 1)`, `k = 0..20`: the Taylor series `atan t = t Σ (−1)^k t^{2k}/(2k + 1)`,
/// whose 20 terms leave a relative error below 0.8 ulp for `|t| ≤ tan(π/8)` (the first term
/// left out is `t^41/41 < 2⁻⁵³ t` there; measured against `long double` with 2·10⁵ points).
const ATAN_TAYLOR: [f64; 20] = {
    let mut c = [0.0; 20];
    let mut k = 0;
    while k < 20 {
        let v = 1.0 / (2 * k + 1) as f64;
        c[k] = if k % 2 == 0 { v } else { -v };
        k += 1;
    }
    c
};

/// `π − fl(π)`: with `fl(π)` the two-term `π` (and its halves and quarters, exactly).
const PI_LO: f64 = 1.224_646_799_147_353_2e-16;

/// `atan2(y, x)` without branches, for vectorised loops: the octant by `|x|`, `|y|`, a swap
/// and one division (`t = min/max`, or `(t − 1)/(t + 1)` past `tan(π/8)`, so `|t| ≤ tan(π/8)`),
/// the Taylor series of [`ATAN_TAYLOR`], then `π/4 +`, `π/2 −`, `π −` with two-term constants,
/// and the sign of `y`. Within 2 ulps of the correctly rounded value (unit test against
/// `f64::atan2`); the same IEEE operations on every target (no fused multiply-add), so the
/// same bits. `atan2(±0, −0)` gives `±0` where `f64::atan2` gives `±π`.
#[inline(always)]
fn atan2_branchless(y: f64, x: f64) -> f64 {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    const TAN_PI_8: f64 = 0.414_213_562_373_095_03;
    let (ax, ay) = (x.abs(), y.abs());
    let swap = ay > ax;
    let (num, den) = if swap { (ax, ay) } else { (ay, ax) };
    let big = num > TAN_PI_8 * den;
    let (p, q) = if big {
        (num - den, num + den)
    } else {
        (num, den)
    };
    let t = if q > 0.0 { p / q } else { 0.0 };
    // atan t = t + t z Q(z), Q = Σ_{k≥1} (−1)^k z^{k−1}/(2k + 1): the correction is below
    // z/3 < 6 % of t, so its rounding adds < 0.06 ulp
    let z = t * t;
    let mut s = ATAN_TAYLOR[19];
    for k in (1..19).rev() {
        s = s * z + ATAN_TAYLOR[k];
    }
    let mut r = t + (t * z) * s;
    r = if big {
        FRAC_PI_4 + (r + 0.25 * PI_LO)
    } else {
        r
    };
    r = if swap {
        (FRAC_PI_2 - r) + 0.5 * PI_LO
    } else {
        r
    };
    r = if x < 0.0 { (PI - r) + PI_LO } else { r };
    r.copysign(y)
}

/// What [`amplitudes_moduli_phases`] computes in its pass.
pub(crate) struct GaitArrays {
    pub(crate) amplitudes: Vec<c64>,
    pub(crate) moduli: Vec<f64>,
    pub(crate) phases: Vec<f64>,
    pub(crate) steps: Vec<f64>,
    /// [`regression_sums`] of the moduli and steps (the same bits).
    pub(crate) sums: (f64, f64, f64),
}

/// The amplitudes `a_n = conj(e_n)·α`, their moduli `|a_n|`, their phases relative to
/// segment 1, `arg(a_n conj(a_1))` ([`atan2_branchless`]), and the phase steps
/// `wrap(ϑ_{n+1} − ϑ_n)` ([`wrap_difference`]) with the sums of the IPD regression
/// ([`RegressionLanes`], in its order), in one pass over the segments instead of five (at
/// N = 10⁶ the passes are bound by memory; ~10 % of a solve), block by block into the vectors'
/// spare capacity (the steps and sums read each block back while it is in cache);
/// compiled for AVX-512 or AVX2 as `d` selects ([`crate::kernel`]), with the same operations,
/// hence the same bits, on every path (unit test).
pub(crate) fn amplitudes_moduli_phases(e: &[c64], alpha: f64, d: Dispatch) -> GaitArrays {
    /// Segments per block (a multiple of the regression's lanes): the block's moduli and
    /// phases stay in L1 for its steps and sums.
    const BLOCK: usize = 512;
    const W: usize = REGRESSION_LANES;
    const _: () = assert!(BLOCK.is_multiple_of(W));
    #[inline(always)]
    fn run(e: &[c64], alpha: f64) -> GaitArrays {
        let n = e.len();
        let mut lanes = RegressionLanes::new(n);
        let Some(&e0) = e.first() else {
            return GaitArrays {
                amplitudes: Vec::new(),
                moduli: Vec::new(),
                phases: Vec::new(),
                steps: Vec::new(),
                sums: lanes.totals(),
            };
        };
        let r = (e0.conj() * alpha).conj();
        let (mut amp, mut modulus, mut phase, mut steps): (Vec<c64>, Vec<f64>, Vec<f64>, Vec<f64>) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n - 1),
        );
        let mut st = [0.0f64; BLOCK];
        let mut start = 0;
        // plain loops (an iterator chain's closures are not inlined into the target-feature
        // functions); each block written into the vectors' spare capacity, then read back
        while start < n {
            let len = BLOCK.min(n - start);
            let z = &e[start..start + len];
            let (a, m, p) = (
                &mut amp.spare_capacity_mut()[..len],
                &mut modulus.spare_capacity_mut()[..len],
                &mut phase.spare_capacity_mut()[..len],
            );
            for i in 0..len {
                let x = z[i].conj() * alpha;
                a[i].write(x);
                m[i].write((x.re * x.re + x.im * x.im).sqrt());
                let v = x * r;
                p[i].write(atan2_branchless(v.im, v.re));
            }
            // SAFETY: the three vectors had length `start` and capacity `n ≥ start + len`, and
            // the loop above wrote their slots start..start + len.
            unsafe {
                amp.set_len(start + len);
                modulus.set_len(start + len);
                phase.set_len(start + len);
            }
            let (ph, md) = (&phase[start..], &modulus[start..]);
            // the steps into the block's segments: from the previous block's last phase, then
            // within the block (st[0] = 0 for segment 0, which has none)
            st[0] = if start > 0 {
                wrap_difference(ph[0] - phase[start - 1])
            } else {
                0.0
            };
            for i in 1..len {
                st[i] = wrap_difference(ph[i] - ph[i - 1]);
            }
            steps.extend_from_slice(&st[if start > 0 { 0 } else { 1 }..len]);
            // the regression's sums, chunk by chunk (start is a multiple of the lanes)
            let chunks = len / W;
            for c in 0..chunks {
                lanes.add_chunk(start + W * c, &md[W * c..], &st[W * c..]);
            }
            for i in W * chunks..len {
                lanes.add(i % W, (start + i) as f64, md[i], st[i]);
            }
            start += len;
        }
        debug_assert_eq!(steps.len(), n - 1);
        GaitArrays {
            amplitudes: amp,
            moduli: modulus,
            phases: phase,
            steps,
            sums: lanes.totals(),
        }
    }
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn wide(e: &[c64], alpha: f64) -> GaitArrays {
            run(e, alpha)
        }
        #[target_feature(enable = "avx2")]
        fn avx2(e: &[c64], alpha: f64) -> GaitArrays {
            run(e, alpha)
        }
        if d.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe { wide(e, alpha) };
        }
        if d.avx2() {
            // SAFETY: the AVX2 kernel is chosen only where the CPU has AVX2 (`kernel`).
            return unsafe { avx2(e, alpha) };
        }
    }
    run(e, alpha)
}

/// Least-squares IPD fit `ρ_n ≈ ρ̄`, `ϑ_n ≈ nϑ* + ϑ₀` of a gait given by its moduli and phase
/// steps (phases unwrapped by accumulating the steps from `ϑ_1 = 0`).
pub fn ipd_fit(moduli: &[f64], phase_steps: &[f64]) -> IpdFit {
    let (rho, step, theta0, theta) = ipd_regression(moduli, phase_steps, true);
    // |ρ_n e^{iϑ_n} − ρ̄ e^{iφ_n}| = |ρ_n − ρ̄ e^{i(φ_n − ϑ_n)}|: one sin_cos per segment
    let relative_errors: Vec<f64> = (0..moduli.len())
        .map(|i| {
            let (s, c) = ((i as f64 + 1.0) * step + theta0 - theta[i]).sin_cos();
            let (re, im) = (moduli[i] - rho * c, rho * s);
            (re * re + im * im).sqrt() / moduli[i].max(f64::MIN_POSITIVE)
        })
        .collect();
    IpdFit::new(rho, step, theta0, relative_errors)
}

/// [`ipd_fit`] of a gait given by its complex amplitudes as well (`a_n = ρ_n e^{i(ϑ_n + ϑ_a)}`
/// for one constant `ϑ_a`, as [`GaitProblem::solve`] builds them): the same regression, and
/// the relative errors without a sine per segment, `|a_n u − ρ̄ E_n|/ρ_n` with
/// `u = conj(a_1)/|a_1|` (so `a_n u = ρ_n e^{iϑ_n}`) and `E_n = e^{i(nϑ* + ϑ₀)}` from two
/// tables of `⌈√(N+1)⌉` phasors, `E_n = e^{iϑ₀} e^{i⌊n/B⌋Bϑ*} e^{i(n mod B)ϑ*}` (each table
/// entry one `sin_cos` of an argument rounded once, as `nϑ* + ϑ₀` is in [`ipd_fit`]; the
/// products add a few ulps). The loop runs the kernel in effect on this thread
/// ([`crate::kernel`]; the same bits on every kernel), auto if `PERISTALSIS_KERNEL` is invalid
/// (which the solvers report).
pub fn ipd_fit_amplitudes(amplitudes: &[c64], moduli: &[f64], phase_steps: &[f64]) -> IpdFit {
    let (rho, step, theta0, _) = ipd_regression(moduli, phase_steps, false);
    let d = Dispatch::current().unwrap_or_else(|_| Dispatch::auto());
    ipd_fit_amplitudes_with(amplitudes, moduli, (rho, step, theta0), d)
}

/// [`ipd_fit_amplitudes`] given its regression `(ρ̄, ϑ*, ϑ₀)`.
pub(crate) fn ipd_fit_amplitudes_with(
    amplitudes: &[c64],
    moduli: &[f64],
    (rho, step, theta0): (f64, f64, f64),
    d: Dispatch,
) -> IpdFit {
    let n = moduli.len();
    let b = ((n + 1) as f64).sqrt().ceil() as usize;
    let phasor = |x: f64| {
        let (s, c) = x.sin_cos();
        c64::new(c, s)
    };
    let lo: Vec<c64> = (0..b).map(|l| phasor(l as f64 * step)).collect();
    let hi: Vec<c64> = (0..=(n / b))
        .map(|m| phasor((m * b) as f64 * step) * phasor(theta0) * rho)
        .collect();
    let a1 = amplitudes.first().copied().unwrap_or(c64::new(1.0, 0.0));
    let u = a1.conj()
        * (1.0
            / moduli
                .first()
                .copied()
                .unwrap_or(1.0)
                .max(f64::MIN_POSITIVE));
    IpdFit::new(
        rho,
        step,
        theta0,
        relative_errors(amplitudes, moduli, u, (&lo, &hi, b), d),
    )
}

/// The relative errors `|a_n u − E_n|/ρ_n` of [`ipd_fit_amplitudes`] (`E_n = hi[m]·lo[l]`,
/// `n + 1 = m b + l`), block by block, so that no index is divided (an integer division per
/// segment cost ~7 % of a solve at N = 10⁶), into an uninitialised buffer; compiled for
/// AVX-512 or AVX2 as `d` selects (the same IEEE operations, the same bits: unit test).
fn relative_errors(
    amplitudes: &[c64],
    moduli: &[f64],
    u: c64,
    tables: (&[c64], &[c64], usize),
    d: Dispatch,
) -> Vec<f64> {
    #[inline(always)]
    fn run(
        amplitudes: &[c64],
        moduli: &[f64],
        u: c64,
        (lo, hi, b): (&[c64], &[c64], usize),
    ) -> Vec<f64> {
        let n = moduli.len();
        let mut out: Vec<f64> = Vec::with_capacity(n);
        let buf = &mut out.spare_capacity_mut()[..n];
        // segment j = i + 1 = m b + l
        for (m, &h) in hi.iter().enumerate() {
            let (start, end) = ((m * b).max(1), ((m + 1) * b).min(n + 1));
            if start >= end {
                continue;
            }
            let (a, r) = (&amplitudes[start - 1..end - 1], &moduli[start - 1..end - 1]);
            let o = &mut buf[start - 1..end - 1];
            let l = &lo[start - m * b..end - m * b];
            // a plain loop (closures are not inlined into the target-feature functions)
            for i in 0..a.len() {
                let d = a[i] * u - h * l[i];
                o[i].write((d.re * d.re + d.im * d.im).sqrt() / r[i].max(f64::MIN_POSITIVE));
            }
        }
        // SAFETY: the blocks m = 0..hi.len() cover the segments 1..=N (hi has ⌊N/b⌋ + 1
        // entries), each writing its slots start − 1..end − 1: all of 0..N.
        debug_assert!(hi.len() * b > n);
        unsafe { out.set_len(n) };
        out
    }
    let (lo, hi, b) = tables;
    // every slot written needs every block: ⌊N/b⌋ + 1 of them
    assert!(hi.len() * b > moduli.len() && amplitudes.len() >= moduli.len() && lo.len() >= b);
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx512f")]
        fn wide(a: &[c64], m: &[f64], u: c64, t: (&[c64], &[c64], usize)) -> Vec<f64> {
            run(a, m, u, t)
        }
        #[target_feature(enable = "avx2")]
        fn avx2(a: &[c64], m: &[f64], u: c64, t: (&[c64], &[c64], usize)) -> Vec<f64> {
            run(a, m, u, t)
        }
        if d.avx512() {
            // SAFETY: the AVX-512 kernel is chosen only where the CPU has AVX-512F (`kernel`).
            return unsafe { wide(amplitudes, moduli, u, tables) };
        }
        if d.avx2() {
            // SAFETY: the AVX2 kernel is chosen only where the CPU has AVX2 (`kernel`).
            return unsafe { avx2(amplitudes, moduli, u, tables) };
        }
    }
    run(amplitudes, moduli, u, tables)
}

/// `x.iter().fold(0.0, f64::max)` in eight lanes (elementwise maxima, a vector loop: the fold
/// is a chain of dependent maxima, 1.3 ms at N = 10⁶). A maximum does not depend on the order,
/// NaNs included (`f64::max` ignores them either way), so this is the fold's value.
fn lane_max(x: &[f64]) -> f64 {
    let mut m = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..8 {
            m[l] = m[l].max(c[l]);
        }
    }
    for (l, &v) in rest.iter().enumerate() {
        m[l] = m[l].max(v);
    }
    m.iter().copied().fold(0.0, f64::max)
}

impl IpdFit {
    fn new(rho: f64, step: f64, theta0: f64, relative_errors: Vec<f64>) -> IpdFit {
        let max_relative_error = lane_max(&relative_errors);
        IpdFit {
            rho,
            step,
            theta0,
            relative_errors,
            max_relative_error,
        }
    }

    /// The fit of the mirrored gait `ϑ_n → −ϑ_n` (the left-moving one): `ϑ* → −ϑ*`,
    /// `ϑ₀ → −ϑ₀`, the same `ρ̄` and relative errors (those of the complex conjugate). Exactly
    /// the regression [`ipd_fit`] gives for the negated steps, as negation is exact, unless a
    /// step is exactly `π` (wrapped to `π`, not `−π`): `None` then.
    pub fn mirrored(&self, phase_steps: &[f64]) -> Option<IpdFit> {
        if phase_steps.contains(&PI) {
            return None;
        }
        Some(IpdFit {
            step: -self.step,
            theta0: -self.theta0,
            ..self.clone()
        })
    }
}

/// The regression of [`ipd_fit`]: `ρ̄`, `ϑ*`, `ϑ₀` and the unwrapped phases (empty unless
/// `keep`). With `j̄ = (N + 1)/2` exact, `Σ(j − j̄)(ϑ_j − ϑ̄) = Σ(j − j̄)ϑ_j`, and with
/// `ϑ_1 = 0`, `ϑ_j = Σ_{m<j} s_m` (`s_m` the step from segment m to m + 1) both sums of the
/// phases are sums of the steps with integer weights, `Σ_j ϑ_j = Σ_m (N − m) s_m` and
/// `Σ_j (j − j̄)ϑ_j = Σ_m m(N − m)/2 · s_m` (`Σ_{j=m+1}^N (j − j̄) = m(N − m)/2`): no chain of
/// dependent additions, so the sums run in [`REGRESSION_LANES`] lanes (vector operations).
fn ipd_regression(moduli: &[f64], phase_steps: &[f64], keep: bool) -> (f64, f64, f64, Vec<f64>) {
    let n = moduli.len();
    let steps = &phase_steps[..n.saturating_sub(1)];
    let (rho, step, theta0) = regression_from_sums(n, regression_sums(moduli, steps));
    let theta = if keep {
        let mut t = 0.0;
        std::iter::once(0.0)
            .chain(steps.iter().map(|s| {
                t += s;
                t
            }))
            .take(n)
            .collect()
    } else {
        Vec::new()
    };
    (rho, step, theta0, theta)
}

/// The lanes of [`RegressionLanes`]: segment `i` (0-based) goes to lane `i mod 8`, each lane
/// sums in index order, the lanes are added in order (fixed: the same bits on every target and
/// in every pass that feeds them).
const REGRESSION_LANES: usize = 8;

/// The three sums of [`ipd_regression`] in [`REGRESSION_LANES`] lanes: `Σ ρ_i`,
/// `Σ (N − i) s_i` and `Σ i(N − i)/2 · s_i` over the segments `i = 0..N` (0-based), `s_i` the
/// phase step into segment `i` (`phase_steps[i − 1]`, and 0 for `i = 0`, whose terms are then
/// `+0`: the same sums as over `m = 1..N−1`).
#[derive(Clone, Copy)]
struct RegressionLanes {
    nf: f64,
    r: [f64; REGRESSION_LANES],
    t: [f64; REGRESSION_LANES],
    x: [f64; REGRESSION_LANES],
}

impl RegressionLanes {
    fn new(n: usize) -> RegressionLanes {
        RegressionLanes {
            nf: n as f64,
            r: [0.0; REGRESSION_LANES],
            t: [0.0; REGRESSION_LANES],
            x: [0.0; REGRESSION_LANES],
        }
    }

    /// Segment `i = m` in lane `l = i mod 8`; the weights are exact integers (below 2⁵³ for
    /// N < 9·10⁷).
    #[inline(always)]
    fn add(&mut self, l: usize, m: f64, modulus: f64, step: f64) {
        let w = self.nf - m;
        self.r[l] += modulus;
        self.t[l] += w * step;
        self.x[l] += (0.5 * m * w) * step;
    }

    /// Segments `i0..i0 + 8`, `i0` a multiple of 8 (one operation per statement on all lanes;
    /// one integer conversion per chunk, as x86-64 before AVX-512DQ converts 64-bit integers
    /// one at a time, and `i0 + l` exact).
    #[inline(always)]
    fn add_chunk(&mut self, i0: usize, moduli: &[f64], steps: &[f64]) {
        let (moduli, steps) = (&moduli[..REGRESSION_LANES], &steps[..REGRESSION_LANES]);
        let base = i0 as f64;
        for l in 0..REGRESSION_LANES {
            self.add(l, base + l as f64, moduli[l], steps[l]);
        }
    }

    fn totals(&self) -> (f64, f64, f64) {
        let total = |v: &[f64; REGRESSION_LANES]| v.iter().fold(0.0, |a, b| a + b);
        (total(&self.r), total(&self.t), total(&self.x))
    }
}

/// `Σ ρ_j`, `Σ_m (N − m) s_m` and `Σ_m m(N − m)/2 · s_m` (`m = 1..N−1`, `s_m = steps[m − 1]`,
/// `N = moduli.len()`) of [`ipd_regression`], by [`RegressionLanes`].
fn regression_sums(moduli: &[f64], steps: &[f64]) -> (f64, f64, f64) {
    const W: usize = REGRESSION_LANES;
    let n = moduli.len();
    let step = |i: usize| if i == 0 { 0.0 } else { steps[i - 1] };
    let mut lanes = RegressionLanes::new(n);
    // the first chunk (its step into segment 0 is 0), the chunks, the rest
    let mut i = 0;
    while i < n.min(W) {
        lanes.add(i, i as f64, moduli[i], step(i));
        i += 1;
    }
    if n >= W {
        for (c, (m, s)) in moduli[W..]
            .chunks_exact(W)
            .zip(steps[W - 1..].chunks_exact(W))
            .enumerate()
        {
            lanes.add_chunk(W * (c + 1), m, s);
        }
        i = W * (n / W);
    }
    for i in i..n {
        lanes.add(i % W, i as f64, moduli[i], step(i));
    }
    lanes.totals()
}

/// `ρ̄`, `ϑ*` and `ϑ₀` from the sums of [`regression_sums`].
pub(crate) fn regression_from_sums(
    n: usize,
    (rho_sum, theta_sum, sxy): (f64, f64, f64),
) -> (f64, f64, f64) {
    let nf = n as f64;
    // regression of ϑ on the index j = 1..N: mean (N + 1)/2 (exact), Σ(j − j̄)² = N(N² − 1)/12
    let jm = 0.5 * (nf + 1.0);
    let rho = rho_sum / nf;
    let tm = theta_sum / nf;
    let sxx = nf * (nf * nf - 1.0) / 12.0;
    let step = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let theta0 = tm - step * jm;
    (rho, step, theta0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance in units in the last place between two finite doubles of one sign.
    fn ulps(a: f64, b: f64) -> u64 {
        if a == b {
            return 0;
        }
        assert_eq!(
            a.is_sign_negative(),
            b.is_sign_negative(),
            "{a:e} against {b:e}"
        );
        (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs()
    }

    /// `atan2_branchless` against the correctly rounded `f64::atan2` (glibc's is within one
    /// ulp): pseudo-random points of every quadrant and scale, and the hard places (the axes,
    /// the diagonals, the reduction point `tan(π/8)`, tiny and huge ratios, signed zeros).
    #[test]
    fn branchless_atan2_is_within_two_ulps() {
        let mut next = crate::uniform(0x9e37_79b9_7f4a_7c15);
        let mut points = vec![
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (0.414_213_562_373_095_03, 1.0),
            (0.414_213_562_373_095_1, 1.0),
            (1.0, 0.414_213_562_373_095_03),
        ];
        for _ in 0..200_000 {
            let scale = 10f64.powf(40.0 * next() - 20.0);
            let (y, x) = (2.0 * next() - 1.0, 2.0 * next() - 1.0);
            points.push((y * scale, x * scale));
            // near the diagonals and the reduction point
            let t = 0.414_213_562_373_095 * (1.0 + 1e-6 * (next() - 0.5));
            points.push((t * x, x));
            points.push((x, x * (1.0 + 1e-9 * (next() - 0.5))));
        }
        let mut worst = 0;
        for (y, x) in points {
            let (got, want) = (atan2_branchless(y, x), y.atan2(x));
            let d = ulps(got, want);
            worst = worst.max(d);
            assert!(
                d <= 2,
                "atan2({y:e}, {x:e}) = {got:e}, want {want:e} ({d} ulps)"
            );
        }
        eprintln!("branchless atan2: worst {worst} ulps");
    }

    /// Auto and every kernel the CPU runs ([`crate::kernel`]).
    fn dispatches() -> Vec<Dispatch> {
        let mut d = vec![Dispatch::auto()];
        d.extend(
            crate::Kernel::supported()
                .into_iter()
                .map(|k| Dispatch::forced(k, "test").unwrap()),
        );
        d
    }

    /// The dispatched, blocked phase loop gives the bits of the baseline formulas, the steps
    /// and the regression's sums included, at lengths around its block size (512) and the
    /// lanes (8): one segment, within a block, on a block boundary and past it; with auto and
    /// every kernel the CPU runs.
    #[test]
    fn phases_are_the_same_bits_on_every_path() {
        let alpha = 0.73;
        for (n, d) in [1usize, 2, 7, 8, 9, 511, 512, 513, 1037, 1536, 1537, 1545]
            .into_iter()
            .flat_map(|n| dispatches().into_iter().map(move |d| (n, d)))
        {
            let e: Vec<c64> = (0..n)
                .map(|j| c64::from_polar(1.0 + 0.1 * (j as f64).sin(), 0.37 * j as f64))
                .collect();
            let GaitArrays {
                amplitudes: amp,
                moduli: modulus,
                phases: phase,
                steps,
                sums,
            } = amplitudes_moduli_phases(&e, alpha, d);
            // the pass's regression sums are those of the separate function, to the bit
            let want = regression_sums(&modulus, &steps);
            assert_eq!(
                [sums.0, sums.1, sums.2].map(f64::to_bits),
                [want.0, want.1, want.2].map(f64::to_bits),
                "N = {n}"
            );
            assert_eq!((amp.len(), modulus.len(), phase.len()), (n, n, n));
            assert_eq!(steps.len(), n - 1);
            let r = (e[0].conj() * alpha).conj();
            for (j, z) in e.iter().enumerate() {
                let a = z.conj() * alpha;
                let v = a * r;
                assert_eq!(
                    (amp[j].re.to_bits(), amp[j].im.to_bits()),
                    (a.re.to_bits(), a.im.to_bits())
                );
                assert_eq!(
                    modulus[j].to_bits(),
                    (a.re * a.re + a.im * a.im).sqrt().to_bits()
                );
                assert_eq!(
                    phase[j].to_bits(),
                    atan2_branchless(v.im, v.re).to_bits(),
                    "{j}"
                );
            }
            for (j, w) in phase.windows(2).enumerate() {
                assert_eq!(
                    steps[j].to_bits(),
                    wrap_difference(w[1] - w[0]).to_bits(),
                    "N = {n}, step {j}"
                );
            }
        }
        for d in dispatches() {
            assert_eq!(amplitudes_moduli_phases(&[], alpha, d).amplitudes.len(), 0);
        }
    }

    /// The dispatched relative errors give the bits of the formula `|a_n u − hi[m] lo[l]|/ρ_n`
    /// (`n + 1 = m b + l`) evaluated here segment by segment with its own divisions, with auto
    /// and every kernel the CPU runs.
    #[test]
    fn relative_errors_are_the_same_bits_on_every_path() {
        for (n, d) in [1usize, 2, 3, 15, 16, 17, 1000, 4097]
            .into_iter()
            .flat_map(|n| dispatches().into_iter().map(move |d| (n, d)))
        {
            let b = ((n + 1) as f64).sqrt().ceil() as usize;
            let a: Vec<c64> = (0..n)
                .map(|j| c64::from_polar(1.0 + 0.3 * (j as f64).cos(), 0.41 * j as f64))
                .collect();
            let rho: Vec<f64> = a.iter().map(|z| z.norm()).collect();
            let lo: Vec<c64> = (0..b)
                .map(|l| c64::from_polar(1.0, 0.4 * l as f64))
                .collect();
            let hi: Vec<c64> = (0..=n / b)
                .map(|m| c64::from_polar(1.1, 0.4 * (m * b) as f64 + 0.2))
                .collect();
            let u = c64::from_polar(1.0, -0.3);
            let got = relative_errors(&a, &rho, u, (&lo, &hi, b), d);
            assert_eq!(got.len(), n);
            assert_eq!(
                lane_max(&got).to_bits(),
                got.iter().copied().fold(0.0, f64::max).to_bits()
            );
            for i in 0..n {
                let j = i + 1;
                let d = a[i] * u - hi[j / b] * lo[j % b];
                let want = (d.re * d.re + d.im * d.im).sqrt() / rho[i].max(f64::MIN_POSITIVE);
                assert_eq!(got[i].to_bits(), want.to_bits(), "N = {n}, segment {j}");
            }
        }
    }

    /// The regression's step-weighted sums against the definition: the phases unwrapped one
    /// step at a time, then `Σ ϑ_j` and `Σ (j − j̄) ϑ_j` in exact rational arithmetic (integer
    /// steps, so every partial sum is an exact integer or half-integer in f64), at lengths
    /// around the lane count.
    #[test]
    fn regression_sums_match_the_unwrapped_phases() {
        for n in [1usize, 2, 7, 8, 9, 16, 17, 1001] {
            let moduli: Vec<f64> = (0..n).map(|j| (j % 5) as f64 + 1.0).collect();
            let steps: Vec<f64> = (1..n).map(|m| ((m * 7) % 11) as f64 - 5.0).collect();
            let (r, t, x) = regression_sums(&moduli, &steps);
            let mut theta = vec![0.0f64; n];
            for j in 1..n {
                theta[j] = theta[j - 1] + steps[j - 1];
            }
            let jm = 0.5 * (n as f64 + 1.0);
            let want_t: f64 = theta.iter().sum();
            let want_x: f64 = (0..n).map(|j| (j as f64 + 1.0 - jm) * theta[j]).sum();
            assert_eq!(r, moduli.iter().sum::<f64>(), "N = {n}");
            assert_eq!(t, want_t, "N = {n}");
            assert_eq!(x, want_x, "N = {n}");
        }
    }
}
