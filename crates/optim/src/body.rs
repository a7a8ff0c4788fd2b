//! Optimal gaits of heterogeneous bodies (issue 20): the small-deformation problem of
//! [`crate::gait`] (section 2.2, eqs. 20–25) for a `peristalsis_dynamics::Body` — per-segment
//! lengths `L_n`, coefficients `μ_n`, exponents `p_n`, passive segments — restricted to the
//! actuated segments.
//!
//! # The restricted problem
//!
//! Passive strains vanish identically, so every admissible gait is `ε = Pᵀ ε_A`, `P` the `M × N`
//! selection of the actuated segments (in segment order). The displacement `∫ ε̇·Vε dt` and the
//! cost `∫ (Aε·ε + Bε̇·ε̇) dt` of such a gait are the same quadratic forms of `ε_A` with the
//! compressed matrices `V_A = P V Pᵀ`, `A_A = P A Pᵀ`, `B_A = P B Pᵀ` — the rows and columns of
//! the actuated segments. So the optimal gait on the subspace `{ε_n = 0, n passive}` is the
//! optimal gait of the compressed problem, and everything of [`crate::gait`] carries over: the
//! single harmonic, the search over `k` when `A` and `B` are both non-zero, the top eigenpair of
//! `iV_A e = λ M_A e` (the Rayleigh quotient `e^H iV e / e^H M e` restricted to the subspace is
//! the compressed pencil's) and the predicted displacement `2πk*λc/T`. `V_A` and `G_A` are
//! [`crate::body_v_matrix`] and [`crate::body_g_matrix`] (derived in [`crate::matrices`]); the
//! suite checks them against finite differences of the dynamics and a quadrature of the
//! friction power, and the restricted optimum against an independent dense solve of the full
//! problem with the passive rows and columns removed.
//!
//! # Conventions
//!
//! - `G = D(0) + w I` with the friction power `D` of the coefficients `μ_n` as given (a heavier
//!   segment dissipates more); [`GaitProblem`] is the case `μ = 1`. A homogeneous body of
//!   coefficient `μ` has `G = μ D₁(0) + w I = μ G₁(w/μ)`, so its eigenvalues are those of the
//!   [`GaitProblem`] with `w/μ`, divided by `μ` (its eigenvectors by `√μ`).
//! - The gait ([`BodyGait::gait`]) lists the actuated segments in order: phases relative to the
//!   first actuated segment, phase steps and the IPD fit (eqs. 32–33) between consecutive
//!   actuated segments (a passive segment in the middle is skipped over).
//!   [`BodyGait::amplitudes`], [`BodyGait::moduli`] and [`BodyGait::phases`] cover all `N`
//!   segments, zero on the passive ones.
//! - Solvers: a body for which `Body::is_uniform` holds (equal values, no passive segment) is the
//!   paper's crawler and goes to [`GaitProblem`] with any [`Solver`] — the same bits as
//!   [`GaitProblem::solve_with`] when `μ = 1`. Any other body is solved densely (Cholesky and a
//!   symmetric eigensolve of the compressed pencil, [`crate::eigen`]): [`Solver::Auto`] chooses it
//!   whatever `N`, and [`Solver::Structured`] is refused with
//!   [`OptimError::StructuredNeedsHomogeneousBody`] (its Fourier diagonal needs shift
//!   invariance). The dense pencil is solved at unit mean length, as [`GaitProblem`]'s:
//!   `V(ℓL) = ℓV(L)`, `G(ℓL, w) = ℓ³G(L, w/ℓ³)` hold for a body too (every entry of `V` carries
//!   one length, of `D` three).

use crate::cases::{Term, combine, gait_from, solve_cases, unit_scaling};
use crate::eigen::{Eigenpair, largest_eigenpair, top_eigenpairs};
use crate::gait::name;
use crate::kernel::Dispatch;
use crate::matrices::{actuated_for_matrices, body_dissipation_matrix, body_v_matrix, check_w};
use crate::structured::Cost;
use crate::{CostMatrix, GaitProblem, OptimError, OptimalGait, Solver};
use faer::{Mat, c64};
use peristalsis_dynamics::Body;
use std::f64::consts::TAU;

/// The optimal-control problem of [`GaitProblem`] on a heterogeneous body.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyGaitProblem {
    pub body: Body,
    /// Weight `w` of the control cost in `G = D(0) + w I`.
    pub w: f64,
    pub period: f64,
    /// The cost `c` of eq. (17) per period.
    pub cost: f64,
    pub a: CostMatrix,
    pub b: CostMatrix,
}

/// The optimal gait of a body.
#[derive(Debug, Clone)]
pub struct BodyGait {
    /// The gait of the actuated segments, in segment order (module docs): `gait.moduli[j]` is
    /// segment `actuated[j] + 1`'s.
    pub gait: OptimalGait,
    /// The actuated segments' indices `0..N` (segment `n` is index `n − 1`).
    pub actuated: Vec<usize>,
    /// `ε_n(t) = Re(a_n e^{2πik*t/T})` for all `N` segments, 0 on the passive ones.
    pub amplitudes: Vec<c64>,
    /// `ρ_n` of `ε_n(t) = ρ_n sin(2πk*t/T + ϑ_n)` for all `N` segments (0 on passive ones).
    pub moduli: Vec<f64>,
    /// `ϑ_n` for all `N` segments, relative to the first actuated segment (0 on passive ones).
    pub phases: Vec<f64>,
    /// The solver that ran ([`Solver::Dense`] or [`Solver::Structured`]).
    pub solver: Solver,
}

/// The near-optimal band of a body ([`GaitProblem::band`] on the compressed pencil).
#[derive(Debug, Clone)]
pub struct BodyBand {
    pub gaits: Vec<BodyGait>,
    /// The eigenvalue after the band.
    pub next: f64,
}

impl GaitProblem {
    /// This problem's `w`, period, cost and cost matrices on `body` (which replaces the
    /// segments, length and friction law).
    pub fn for_body(&self, body: Body) -> BodyGaitProblem {
        BodyGaitProblem {
            body,
            w: self.w,
            period: self.period,
            cost: self.cost,
            a: self.a,
            b: self.b,
        }
    }
}

/// Why a body is not homogeneous, for [`OptimError::StructuredNeedsHomogeneousBody`].
fn non_uniform_reason(body: &Body) -> String {
    if let Some(s) = body.passive_segments().first() {
        return format!("segment {s} is passive");
    }
    let first = |v: &[f64]| (1..v.len()).find(|&i| v[i] != v[0]);
    if let Some(i) = first(body.lengths()) {
        return format!(
            "segment {} has length {} where segment 1 has {}",
            i + 1,
            body.lengths()[i],
            body.lengths()[0]
        );
    }
    if let Some(i) = first(body.mus()) {
        return format!(
            "segment {} has μ = {} where segment 1 has {}",
            i + 1,
            body.mus()[i],
            body.mus()[0]
        );
    }
    let ps: Vec<f64> = body.exponents().iter().map(|e| e.p()).collect();
    match first(&ps) {
        Some(i) => format!(
            "segment {} has p = {} where segment 1 has {}",
            i + 1,
            ps[i],
            ps[0]
        ),
        None => "it is not homogeneous".into(),
    }
}

/// The compressed pencil's matrices at one length scale: `V_A` and `D_A(0)`.
struct Pencil {
    v: Mat<f64>,
    d: Mat<f64>,
}

impl Pencil {
    fn new(body: &Body) -> Result<Self, OptimError> {
        Ok(Self {
            v: body_v_matrix(body)?,
            d: body_dissipation_matrix(body, &vec![0.0; body.segments()])?,
        })
    }

    /// `scale·(D + w I)` or `scale·I`.
    fn cost(&self, cost: Cost, scale: f64) -> Mat<f64> {
        let m = self.d.nrows();
        match cost {
            Cost::Dissipation { w } => Mat::from_fn(m, m, |i, j| {
                scale * (self.d[(i, j)] + if i == j { w } else { 0.0 })
            }),
            Cost::Identity => Mat::from_fn(m, m, |i, j| if i == j { scale } else { 0.0 }),
        }
    }
}

/// The pencil at the body's lengths and, when the mean length `ℓ` is not 1, at unit mean length.
struct Pencils {
    plain: Pencil,
    unit: Option<Pencil>,
    ell: f64,
}

impl Pencils {
    fn new(body: &Body) -> Result<Self, OptimError> {
        let ell = body.total_length() / body.segments() as f64;
        let unit = if ell != 1.0 && ell.is_normal() {
            let lengths: Vec<f64> = body.lengths().iter().map(|l| l / ell).collect();
            let ps: Vec<f64> = body.exponents().iter().map(|e| e.p()).collect();
            let scaled = Body::new(
                body.segments(),
                lengths,
                body.mus().to_vec(),
                ps,
                &body.passive_segments(),
            );
            match scaled {
                Ok(b) => Some(Pencil::new(&b)?),
                Err(_) => None,
            }
        } else {
            None
        };
        Ok(Self {
            plain: Pencil::new(body)?,
            unit,
            ell,
        })
    }

    /// The pencil `(V, M)` to solve for the cost `scale·M(cost)`, and the eigenvalue and
    /// eigenvector factors back to the body's lengths.
    fn for_cost(&self, cost: Cost, scale: f64) -> (&Mat<f64>, Mat<f64>, f64, f64) {
        if let Some(unit) = &self.unit
            && let Some((c1, lf, vf)) = unit_scaling(self.ell, cost)
        {
            return (&unit.v, unit.cost(c1, scale), lf, vf);
        }
        (&self.plain.v, self.plain.cost(cost, scale), 1.0, 1.0)
    }
}

impl BodyGaitProblem {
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
        if self.a == CostMatrix::Zero && self.b == CostMatrix::Zero {
            return Err(OptimError::NoCost);
        }
        check_w(self.w)?;
        let act = actuated_for_matrices(&self.body)?;
        if act.iter().all(|&i| self.body.exponents()[i].is_neutral()) {
            return Err(OptimError::NoMotion);
        }
        Ok(())
    }

    /// The homogeneous problem of a uniform body and its coefficient `μ`.
    fn uniform(&self) -> Option<(GaitProblem, f64)> {
        if !self.body.is_uniform() {
            return None;
        }
        let (length, friction, mu) = self.body.homogeneous()?;
        Some((
            GaitProblem {
                segments: self.body.segments(),
                length,
                friction,
                w: self.w,
                period: self.period,
                cost: self.cost,
                a: self.a,
                b: self.b,
            },
            mu,
        ))
    }

    /// The solver that runs for `solver`, or the refusal of the structured one.
    fn resolve(&self, solver: Solver) -> Result<Solver, OptimError> {
        if self.body.is_uniform() {
            return Ok(solver.resolve(self.body.segments()));
        }
        match solver {
            Solver::Structured => Err(OptimError::StructuredNeedsHomogeneousBody {
                reason: non_uniform_reason(&self.body),
            }),
            _ => Ok(Solver::Dense),
        }
    }

    /// Solves with the dense solver (as [`GaitProblem::solve`]).
    pub fn solve(&self) -> Result<BodyGait, OptimError> {
        self.solve_with(Solver::Dense)
    }

    /// Solves the restricted problem (module docs): a uniform body by [`GaitProblem`] with
    /// `solver`, any other densely (`Auto` chooses dense, `Structured` is an error).
    pub fn solve_with(&self, solver: Solver) -> Result<BodyGait, OptimError> {
        let ran = self.resolve(solver)?;
        if let Some((problem, mu)) = self.uniform() {
            let gait = problem.solve_with_mu(solver, mu)?;
            return Ok(self.embed(gait, ran));
        }
        self.validate()?;
        let dispatch = Dispatch::current()?;
        let pencils = Pencils::new(&self.body)?;
        let mut eig = |term: Term| -> Result<Eigenpair, OptimError> {
            let (sa, sb) = term.weights();
            let (cost, scale) =
                combine(self.a, self.b, self.w, sa, sb, 1.0).ok_or(OptimError::NoCost)?;
            let (v, m, lf, vf) = pencils.for_cost(cost, scale);
            let label = match term {
                Term::B => name(self.b, "b"),
                Term::A => name(self.a, "a"),
                Term::Both(_) => "A + (2πk/T)²·B",
            };
            let e = largest_eigenpair(v, &m, label)?;
            Ok(Eigenpair {
                lambda: e.lambda * lf,
                vector: e.vector.iter().map(|z| z * vf).collect(),
                second: e.second * lf,
                relative_gap: e.relative_gap,
                residual: e.residual,
            })
        };
        let (eigen, harmonic, examined, lambda_m) =
            solve_cases(self.a, self.b, self.period, self.cost, &mut eig)?;
        let gait = gait_from(
            self.period,
            self.cost,
            eigen,
            harmonic,
            lambda_m,
            self.a != CostMatrix::Zero,
            examined,
            dispatch,
        );
        Ok(self.embed(gait, ran))
    }

    /// The `k` best gaits for `A = 0` ([`GaitProblem::band`]) on the compressed pencil.
    pub fn band(&self, k: usize, solver: Solver) -> Result<BodyBand, OptimError> {
        let ran = self.resolve(solver)?;
        if let Some((problem, mu)) = self.uniform() {
            let band = problem.band_mu(k, solver, mu)?;
            return Ok(BodyBand {
                gaits: band.gaits.into_iter().map(|g| self.embed(g, ran)).collect(),
                next: band.next,
            });
        }
        self.validate()?;
        let dispatch = Dispatch::current()?;
        if self.a != CostMatrix::Zero {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "a band of gaits only for a = zero (one harmonic, one pencil (iV, B))",
            });
        }
        let m = self.body.actuated_indices().len();
        if k == 0 || k > m / 2 {
            return Err(OptimError::InvalidParameter {
                name: "band",
                value: k as f64,
                allowed: "1 ≤ K ≤ ⌊M/2⌋, M the number of actuated segments (the positive eigenvalues of (iV, B))",
            });
        }
        let (cost, scale) =
            combine(self.a, self.b, self.w, 0.0, 1.0, 1.0).ok_or(OptimError::NoCost)?;
        let pencils = Pencils::new(&self.body)?;
        let (v, mat, lf, vf) = pencils.for_cost(cost, scale);
        let (pairs, next) = top_eigenpairs(v, &mat, k, name(self.b, "b"))?;
        let top = pairs.first().map(|p| p.0 * lf).unwrap_or(0.0);
        let gaits = pairs
            .into_iter()
            .map(|(lambda, e, residual)| {
                let lambda = lambda * lf;
                let eigen = Eigenpair {
                    lambda,
                    vector: e.iter().map(|z| z * vf).collect(),
                    second: f64::NAN,
                    relative_gap: (top - lambda) / top,
                    residual,
                };
                let lm = lambda * (self.period / TAU).powi(2);
                let d = TAU * lm * self.cost / self.period;
                let g = gait_from(
                    self.period,
                    self.cost,
                    eigen,
                    1,
                    lm,
                    false,
                    vec![(1, d)],
                    dispatch,
                );
                self.embed(g, ran)
            })
            .collect();
        Ok(BodyBand {
            gaits,
            next: next * lf,
        })
    }

    /// The gait of the actuated segments with its all-segment arrays.
    fn embed(&self, gait: OptimalGait, solver: Solver) -> BodyGait {
        let n = self.body.segments();
        let actuated = self.body.actuated_indices();
        let mut amplitudes = vec![c64::new(0.0, 0.0); n];
        let (mut moduli, mut phases) = (vec![0.0; n], vec![0.0; n]);
        for (j, &i) in actuated.iter().enumerate() {
            amplitudes[i] = gait.amplitudes[j];
            moduli[i] = gait.moduli[j];
            phases[i] = gait.phases[j];
        }
        BodyGait {
            gait,
            actuated,
            amplitudes,
            moduli,
            phases,
            solver,
        }
    }
}
