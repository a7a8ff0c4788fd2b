//! The trust-region Newton–KKT step on the constraint manifold: restoration onto the
//! constraints, multipliers, the step in the Hessian's eigenbasis, and the small dense
//! linear algebra it needs.

use super::*;

/// Subtracts from `v` its components along the (Gram–Schmidt orthonormalised) `rows`.
pub(super) fn project_out(v: &[f64], basis: &[Vec<f64>]) -> Vec<f64> {
    let mut out = v.to_vec();
    for _ in 0..2 {
        for b in basis {
            let c = dot(&out, b);
            for (o, bi) in out.iter_mut().zip(b) {
                *o -= c * bi;
            }
        }
    }
    out
}

/// An orthonormal basis of the span of `rows` (modified Gram–Schmidt, twice).
pub(super) fn orthonormal(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut basis: Vec<Vec<f64>> = Vec::new();
    for r in rows {
        let v = project_out(r, &basis);
        let nv = norm(&v);
        if nv > 1e-13 * norm(r) {
            basis.push(v.iter().map(|x| x / nv).collect());
        }
    }
    basis
}

/// Solves the small dense system `m y = b` (partial pivoting); `None` if singular.
pub(super) fn solve_small(mut m: Vec<Vec<f64>>, mut b: Vec<f64>) -> Option<Vec<f64>> {
    let n = b.len();
    for col in 0..n {
        let piv = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if !(m[piv][col].abs() > 0.0) {
            return None;
        }
        m.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = m[row][col] / m[col][col];
            for k in col..n {
                m[row][k] -= f * m[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut y = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| m[i][k] * y[k]).sum();
        y[i] = (b[i] - s) / m[i][i];
    }
    Some(y)
}

/// The minimum-norm `d` with `J d = −r` for the rows `J`, and whether `J Jᵀ` was regular.
pub(super) fn min_norm_step(rows: &[Vec<f64>], r: &[f64]) -> Option<Vec<f64>> {
    let m = rows.len();
    let gram: Vec<Vec<f64>> = (0..m)
        .map(|i| (0..m).map(|j| dot(&rows[i], &rows[j])).collect())
        .collect();
    let y = solve_small(gram, r.to_vec())?;
    let mut d = vec![0.0; rows[0].len()];
    for (yi, row) in y.iter().zip(rows) {
        for (di, ri) in d.iter_mut().zip(row) {
            *di -= yi * ri;
        }
    }
    Some(d)
}

impl NonlinearProblem {
    /// Brings `x` onto `D = cost` and the active margins: radial scaling when no margin is
    /// active (exact to rounding), otherwise Gauss–Newton minimum-norm steps on all of them.
    /// Margins crossed on the way join `active`.
    pub(super) fn restore(
        &self,
        x: &[f64],
        cost: f64,
        g: &Grid,
        active: &mut Vec<usize>,
    ) -> Result<(Vec<f64>, Evaluation), OptimError> {
        if active.is_empty() {
            match self.scale_to(x, cost, g, 1.0) {
                Ok((s, ev)) => return Ok((x.iter().map(|v| v * s).collect(), ev)),
                Err(OptimError::CostUnreachable { .. }) => {}
                Err(e) => return Err(e),
            }
        }
        // put the most contracted point on the margin if the gait crosses it, then Newton
        let mut y = x.to_vec();
        let lowest = self
            .minima_flat(&y)
            .iter()
            .map(|m| m.stretch)
            .fold(f64::INFINITY, f64::min);
        if lowest < self.margin {
            let s = (1.0 - self.margin) / (1.0 - lowest);
            y.iter_mut().for_each(|v| *v *= s);
        }
        for _ in 0..40 {
            let mins = self.minima_flat(&y);
            for (n, m) in mins.iter().enumerate() {
                if m.stretch < self.margin * (1.0 + 1e-12) && !active.contains(&n) {
                    active.push(n);
                }
            }
            if active.is_empty() {
                // the margin is not the obstacle any more: scaling does it
                let (s, ev) = self.scale_to(&y, cost, g, 1.0)?;
                return Ok((y.iter().map(|v| v * s).collect(), ev));
            }
            let ev = self.eval_flat(&y, g)?;
            let mut rows = vec![ev.cost_gradient.clone()];
            let mut r = vec![ev.cost - cost];
            for &n in active.iter() {
                rows.push(self.margin_vectors(n, &mins[n]).0);
                r.push(mins[n].stretch - self.margin);
            }
            let done = (r[0] / cost).abs() <= 1e-14 && r[1..].iter().all(|v| v.abs() <= 1e-14);
            if done {
                return Ok((y, ev));
            }
            let d = min_norm_step(&rows, &r).ok_or(OptimError::CostUnreachable {
                cost,
                reached: ev.cost,
                detail: "the cost of the gait when the margins fix its most contracted points (the constraints became dependent)",
            })?;
            // damp a step that would leave the admissible set badly
            let mut t = 1.0;
            let mut next = y.clone();
            for _ in 0..30 {
                next = y.iter().zip(&d).map(|(a, b)| a + t * b).collect();
                let low = self
                    .minima_flat(&next)
                    .iter()
                    .map(|m| m.stretch)
                    .fold(f64::INFINITY, f64::min);
                if low > 0.5 * self.margin {
                    break;
                }
                t *= 0.5;
            }
            y = next;
        }
        let ev = self.eval_flat(&y, g)?;
        Err(OptimError::CostUnreachable {
            cost,
            reached: ev.cost,
            detail: "the cost reached with the active margins held (Gauss–Newton restoration stalled)",
        })
    }

    /// The exact Hessian of `Δx0 − λ D` with respect to the flat coefficients (row-major
    /// `2NK × 2NK`), on `nodes` trapezoid nodes; the optimiser's Newton steps use it.
    pub fn lagrangian_hessian_of(
        &self,
        gait: &HarmonicGait,
        nodes: usize,
        lambda: f64,
    ) -> Result<Vec<Vec<f64>>, OptimError> {
        self.check_gait(gait)?;
        if nodes == 0 {
            return Err(invalid("nodes", 0.0, "at least one quadrature node"));
        }
        let h = self.lagrangian_hessian(&gait.flat(), &self.grid(nodes), lambda)?;
        Ok((0..h.nrows())
            .map(|i| (0..h.ncols()).map(|j| h[(i, j)]).collect())
            .collect())
    }

    /// Constraint rows at `x`: `∇D`, `τ(x)`, and `∇h_n` of the active margins; the minima.
    pub(super) fn constraint_rows(
        &self,
        x: &[f64],
        ev: &Evaluation,
        active: &[usize],
    ) -> (Vec<Vec<f64>>, Vec<SegmentMinimum>) {
        let mins = self.minima_flat(x);
        let mut rows = vec![ev.cost_gradient.clone(), self.shift_generator(x)];
        for &n in active {
            rows.push(self.margin_vectors(n, &mins[n]).0);
        }
        (rows, mins)
    }

    /// Least-squares multipliers `y` of `∇Δx0 ≈ Σ y_i row_i` and the projected gradient.
    pub(super) fn multipliers(rows: &[Vec<f64>], grad: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let m = rows.len();
        let gram: Vec<Vec<f64>> = (0..m)
            .map(|i| (0..m).map(|j| dot(&rows[i], &rows[j])).collect())
            .collect();
        let rhs: Vec<f64> = rows.iter().map(|r| dot(r, grad)).collect();
        let y = solve_small(gram, rhs).unwrap_or_else(|| vec![0.0; m]);
        let mut pg = grad.to_vec();
        for (yi, row) in y.iter().zip(rows) {
            for (p, r) in pg.iter_mut().zip(row) {
                *p -= yi * r;
            }
        }
        (y, pg)
    }

    /// One Newton–KKT solve at `cost` from `x0` (see the module docs): a trust-region Newton
    /// method in the null space of the active constraints, each step restored onto them.
    pub(super) fn newton(
        &self,
        x0: &[f64],
        cost: f64,
        g: &Grid,
        tol: f64,
        max_iter: usize,
        mut active: Vec<usize>,
    ) -> Result<Run, OptimError> {
        let nd = self.dim();
        let (mut x, mut ev) = self.restore(x0, cost, g, &mut active)?;
        let mut radius = 0.25 * norm(&x);
        let mut last = (f64::INFINITY, f64::INFINITY);
        let mut iter = 0;
        // (Hessian data) reused while steps are rejected
        while iter <= max_iter {
            let (rows, mins) = self.constraint_rows(&x, &ev, &active);
            let (y, pg) = Self::multipliers(&rows, &ev.displacement_gradient);
            let xn = norm(&x);
            let rel = norm(&pg) * xn / ev.displacement.abs().max(f64::MIN_POSITIVE);
            let residual = (ev.cost - cost).abs() / cost;
            last = (rel, residual);
            if rel <= tol && residual <= 1e-12 {
                // a margin whose multiplier says "the interior is better" leaves the set
                let wrong = (0..active.len())
                    .filter(|i| y[2 + i] > 0.0)
                    .max_by(|a, b| y[2 + a].total_cmp(&y[2 + b]));
                match wrong {
                    Some(i) if iter < max_iter => {
                        active.remove(i);
                        iter += 1;
                        continue;
                    }
                    _ => {
                        return Ok(Run {
                            x,
                            eval: ev,
                            active,
                            iterations: iter,
                        });
                    }
                }
            }
            if iter == max_iter {
                break;
            }
            iter += 1;
            // the Hessian of the Lagrangian and the margins' curvature
            let lambda = y[0];
            let mut hs = self.lagrangian_hessian(&x, g, lambda)?;
            for (i, &n) in active.iter().enumerate() {
                let m = &mins[n];
                if m.curvature > 0.0 {
                    let (_, psi) = self.margin_vectors(n, m);
                    let nu = y[2 + i];
                    for a in 0..nd {
                        for b in 0..nd {
                            hs[(a, b)] += nu * psi[a] * psi[b] / m.curvature;
                        }
                    }
                }
            }
            // null space of the constraint rows: the last columns of Q in rowsᵀ = QR
            let basis = orthonormal(&rows);
            let mcount = basis.len();
            let at = Mat::<f64>::from_fn(nd, mcount, |i, j| basis[j][i]);
            let q = at.qr().compute_Q();
            let z = q.subcols(mcount, nd - mcount).to_owned();
            // normal step onto the linearised constraints (zero after an exact restoration)
            let mut r = vec![ev.cost - cost, 0.0];
            for &n in &active {
                r.push(mins[n].stretch - self.margin);
            }
            let dn = min_norm_step(&rows, &r).unwrap_or_else(|| vec![0.0; nd]);
            let dn_m = Mat::<f64>::from_fn(nd, 1, |i, _| dn[i]);
            let g_m = Mat::<f64>::from_fn(nd, 1, |i, _| ev.displacement_gradient[i]);
            let hr = z.transpose() * &hs * &z;
            let gt = z.transpose() * (&g_m + &hs * &dn_m);
            let evd = hr.self_adjoint_eigen(Side::Lower).map_err(|_| {
                OptimError::EigenSolver("the reduced Hessian eigensolver did not converge".into())
            })?;
            let (u, sv) = (evd.U(), evd.S());
            let k = nd - mcount;
            let s: Vec<f64> = (0..k).map(|i| sv[i]).collect();
            let ug_m = u.transpose() * &gt;
            let ug: Vec<f64> = (0..k).map(|i| ug_m[(i, 0)]).collect();
            let pg_norm = norm(&pg);
            let mut accepted = false;
            for _ in 0..40 {
                let (coef, predicted) = trust_region_step(&s, &ug, radius);
                let coef_m = Mat::<f64>::from_fn(k, 1, |i, _| coef[i]);
                let dt = &z * (u * &coef_m);
                let dx: Vec<f64> = (0..nd).map(|i| dn[i] + dt[(i, 0)]).collect();
                let step = norm(&coef);
                let trial: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + b).collect();
                let mins_t = self.minima_flat(&trial);
                if mins_t.iter().all(|m| m.stretch > 0.0) {
                    let crossed: Vec<usize> = (0..self.segments)
                        .filter(|n| mins_t[*n].stretch < self.margin && !active.contains(n))
                        .collect();
                    if !crossed.is_empty() {
                        // the step reaches new margins: they join the set, the step is redone
                        active.extend(crossed);
                        break;
                    }
                    let mut act_t = active.clone();
                    if let Ok((xt, evt)) = self.restore(&trial, cost, g, &mut act_t) {
                        let actual = evt.displacement - ev.displacement;
                        let ratio = actual / predicted.max(f64::MIN_POSITIVE);
                        // below the rounding of Δx0 the gradient decides
                        let flat = actual.abs() <= 1e-13 * ev.displacement.abs();
                        let ok = if flat {
                            let (rows_t, _) = self.constraint_rows(&xt, &evt, &act_t);
                            let (_, pg_t) = Self::multipliers(&rows_t, &evt.displacement_gradient);
                            norm(&pg_t) < pg_norm
                        } else {
                            ratio > 1e-4
                        };
                        if ok {
                            if !flat && ratio > 0.75 && step >= 0.99 * radius {
                                radius = (2.0 * radius).min(xn);
                            } else if !flat && ratio < 0.25 {
                                radius = 0.5 * step;
                            }
                            x = xt;
                            ev = evt;
                            active = act_t;
                            accepted = true;
                            break;
                        }
                    }
                }
                radius = 0.25 * step.min(radius);
                if radius <= 1e-15 * xn {
                    break;
                }
            }
            if !accepted && radius <= 1e-15 * xn {
                break;
            }
        }
        Err(OptimError::NotConverged {
            what: format!("Newton–KKT at cost {cost}"),
            iterations: iter,
            gradient: last.0,
            constraint: last.1,
        })
    }
}

/// The trust-region step of the model `m(d) = gᵀd + ½ dᵀ diag(s) d` (maximised) in the
/// eigenbasis: `d = g/(σ − s)` with the smallest `σ ≥ max(0, max s)` (strictly above, if
/// any `s ≥ 0`) that keeps `‖d‖ ≤ radius`; returns `d` and the predicted increase `m(d)`.
pub(super) fn trust_region_step(s: &[f64], g: &[f64], radius: f64) -> (Vec<f64>, f64) {
    let top = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let scale = s
        .iter()
        .map(|v| v.abs())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let step = |sigma: f64| -> Vec<f64> {
        s.iter()
            .zip(g)
            .map(|(si, gi)| gi / (sigma - si).max(1e-14 * scale))
            .collect()
    };
    let len = |sigma: f64| norm(&step(sigma));
    let mut sigma = if top < 0.0 { 0.0 } else { top + 1e-10 * scale };
    if len(sigma) > radius {
        // ‖d(σ)‖ decreases in σ: bracket and solve ‖d(σ)‖ = radius (1/‖d‖ is nearly linear)
        let mut lo = sigma;
        let mut hi = sigma + scale.max(norm(g) / radius);
        while len(hi) > radius {
            hi = lo + 2.0 * (hi - lo);
        }
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if len(mid) > radius {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-12 * hi {
                break;
            }
        }
        sigma = hi;
    }
    let d = step(sigma);
    let predicted: f64 = d
        .iter()
        .zip(g)
        .zip(s)
        .map(|((di, gi), si)| gi * di + 0.5 * si * di * di)
        .sum();
    (d, predicted)
}

/// Rotates every harmonic of the flat gait `x` as `ε(t) ↦ ε(t + t₀)`.
pub(super) fn time_shift(
    x: &[f64],
    segments: usize,
    harmonics: usize,
    omega: f64,
    t0: f64,
) -> Vec<f64> {
    let mut y = x.to_vec();
    for n in 0..segments {
        for k in 0..harmonics {
            let i = (n * harmonics + k) * 2;
            let (s, c) = (omega * (k + 1) as f64 * t0).sin_cos();
            let (a, b) = (x[i], x[i + 1]);
            y[i] = a * c + b * s;
            y[i + 1] = b * c - a * s;
        }
    }
    y
}
