//! The cost: its a priori bound, the eigen gait of the linear theory as a start, and the
//! radial scaling of a gait onto `D[ε] = c`.

use super::*;

impl NonlinearProblem {
    /// An a priori bound on the cost of every admissible gait of `K` harmonics: the strain of a
    /// zero-mean trigonometric polynomial of degree `K` with `ε ≥ m − 1` stays below
    /// `K(1 − m)` (Fejér: a non-negative one is at most `K + 1` times its mean), so its range is at
    /// most `(K+1)(1−m)` and `|ε̇| ≤ Kω(K+1)(1−m)/2` (Bernstein); with `u = 0` in the
    /// dissipation (which `u = v·ε̇` minimises), `d₁ ≤ w_max L³ |ε̇|²_∞ N(N+1)(2N+1)/6`.
    pub fn cost_bound(&self) -> f64 {
        if let Some(b) = &self.body {
            return self.body_cost_bound(b);
        }
        let (n, kf, m1) = (
            self.segments as f64,
            self.harmonics as f64,
            1.0 - self.margin,
        );
        let omega = TAU / self.period;
        let rate = kf * omega * (kf + 1.0) * m1 / 2.0;
        let wmax = if self.p > 1.0 {
            self.margin.powf(1.0 - self.p)
        } else {
            (1.0 + kf * m1).powf(1.0 - self.p)
        };
        self.period
            * rate
            * rate
            * (wmax * self.length.powi(3) * n * (n + 1.0) * (2.0 * n + 1.0) / 6.0 + self.w * n)
    }

    /// The small-deformation optimum (section 3.2: `A = 0`, `B = G`, harmonic 1, moving right)
    /// as a gait of `K` harmonics, at the linearised cost `c_lin`.
    pub fn eigen_gait(&self, c_lin: f64) -> Result<HarmonicGait, OptimError> {
        Ok(self.eigen_gait_and_prediction(c_lin)?.0)
    }

    /// The eigen gait at linearised cost `c_lin` and its predicted displacement `λ c T/2π`.
    pub(super) fn eigen_gait_and_prediction(
        &self,
        c_lin: f64,
    ) -> Result<(HarmonicGait, f64), OptimError> {
        if let Some(b) = &self.body {
            return self.body_eigen_gait(b, c_lin);
        }
        let g = GaitProblem {
            segments: self.segments,
            length: self.length,
            friction: self.friction,
            w: self.w,
            period: self.period,
            cost: c_lin,
            a: CostMatrix::Zero,
            b: CostMatrix::Dissipation,
        }
        .solve_with(Solver::Auto)?;
        // ρ sin(ωt + ϑ) = ρ sin ϑ cos ωt + ρ cos ϑ sin ωt
        let mut cos = vec![vec![0.0; self.harmonics]; self.segments];
        let mut sin = vec![vec![0.0; self.harmonics]; self.segments];
        for n in 0..self.segments {
            let (s, c) = g.phases[n].sin_cos();
            cos[n][0] = g.moduli[n] * s;
            sin[n][0] = g.moduli[n] * c;
        }
        Ok((HarmonicGait { cos, sin }, g.predicted_displacement))
    }

    /// The gait scaled by `s > 0` so that its exact cost is `cost`, and `s`.
    pub fn rescale(
        &self,
        gait: &HarmonicGait,
        cost: f64,
        nodes: usize,
    ) -> Result<(HarmonicGait, f64), OptimError> {
        self.check_gait(gait)?;
        self.check_cost(cost)?;
        let x = gait.flat();
        let (s, _) = self.scale_to(&x, cost, &self.grid(nodes), 1.0)?;
        let y: Vec<f64> = x.iter().map(|v| v * s).collect();
        Ok((
            HarmonicGait::from_flat(self.segments, self.harmonics, &y),
            s,
        ))
    }

    pub(super) fn check_cost(&self, cost: f64) -> Result<(), OptimError> {
        if !(cost.is_finite() && cost > 0.0) {
            return Err(invalid("cost", cost, "a finite number > 0"));
        }
        let bound = self.cost_bound();
        if cost > bound {
            return Err(OptimError::CostUnreachable {
                cost,
                reached: bound,
                detail: "an upper bound on the cost of every admissible gait with these harmonics and margin (Fejér and Bernstein bounds)",
            });
        }
        Ok(())
    }

    /// `s` with `D[s x] = cost` by safeguarded Newton–bisection on `[0, s_adm]`, `guess` the
    /// first Newton point; also the evaluation at `s x`.
    pub(super) fn scale_to(
        &self,
        x: &[f64],
        cost: f64,
        g: &Grid,
        guess: f64,
    ) -> Result<(f64, Evaluation), OptimError> {
        let lowest = self
            .minima_flat(x)
            .iter()
            .map(|m| m.stretch - 1.0)
            .fold(f64::INFINITY, f64::min);
        if !(lowest < 0.0) {
            return Err(invalid(
                "coefficients",
                lowest,
                "a gait that contracts somewhere (a zero-mean strain)",
            ));
        }
        let s_adm = (1.0 - self.margin) / -lowest;
        let at = |s: f64| -> Result<Evaluation, OptimError> {
            let y: Vec<f64> = x.iter().map(|v| v * s).collect();
            self.eval_flat(&y, g)
        };
        let top = at(s_adm)?;
        if top.cost < cost {
            return Err(OptimError::CostUnreachable {
                cost,
                reached: top.cost,
                detail: "the largest cost of this gait shape before its most contracted point reaches the margin",
            });
        }
        let (mut lo, mut hi) = (0.0, s_adm);
        let mut s = if guess > 0.0 && guess < s_adm {
            guess
        } else {
            0.5 * s_adm
        };
        for _ in 0..200 {
            let ev = at(s)?;
            let f = ev.cost - cost;
            if f.abs() <= 1e-15 * cost {
                return Ok((s, ev));
            }
            if f < 0.0 {
                lo = s;
            } else {
                hi = s;
            }
            // dD/ds = ∇D(sx)·x
            let slope = dot(&ev.cost_gradient, x);
            let newton = s - f / slope;
            let next = if slope > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - s).abs() <= 4.0 * f64::EPSILON * s || hi - lo <= 4.0 * f64::EPSILON * hi {
                let ev = at(next)?;
                return Ok((next, ev));
            }
            s = next;
        }
        let ev = at(s)?;
        Ok((s, ev))
    }
}
