//! The objective and the cost of problem (29) at the quadrature nodes, with their exact
//! gradients and the Lagrangian's Hessian (module docs of [`super`], "Gradients").

use super::*;

impl NonlinearProblem {
    pub(super) fn eval_flat(&self, x: &[f64], g: &Grid) -> Result<Evaluation, OptimError> {
        if let Some(b) = &self.body {
            return self.eval_body(b, x, g);
        }
        let n = self.segments;
        let kk = self.harmonics;
        let l = self.length;
        let a = 1.0 - self.p;
        let (mut e, mut r, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut de_f, mut dr_f, mut de_d, mut dr_d) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut rho, mut c, mut phi) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut gd = vec![0.0; x.len()];
        let mut gc = vec![0.0; x.len()];
        let (mut delta, mut cost) = (0.0, 0.0);
        for j in 0..g.nodes {
            let cs = &g.cos[j * kk..(j + 1) * kk];
            let sn = &g.sin[j * kk..(j + 1) * kk];
            for i in 0..n {
                let (mut ei, mut ri) = (0.0, 0.0);
                for k in 0..kk {
                    let (ac, bs) = (x[(i * kk + k) * 2], x[(i * kk + k) * 2 + 1]);
                    let wk = g.omega * (k + 1) as f64;
                    ei += ac * cs[k] + bs * sn[k];
                    ri += wk * (bs * cs[k] - ac * sn[k]);
                }
                e[i] = ei;
                r[i] = ri;
            }
            let scale = self.friction.normalised_weights(&e, &mut w)?.0;
            let big_w: f64 = w.iter().sum();
            let mut prefix = 0.0;
            let mut wr = 0.0;
            for i in 0..n {
                rho[i] = r[i] + 2.0 * prefix;
                prefix += r[i];
                wr += w[i] * rho[i];
            }
            let ubar = wr / big_w;
            let u = -0.5 * l * ubar;
            // displacement integrand u + F q and its partial derivatives
            let mut f = u;
            let q = if self.force != 0.0 {
                let q = (-scale).exp() / (self.mu * l * big_w);
                if !q.is_finite() {
                    return Err(OptimError::Overflow {
                        what: "load term q(ε) = 1/(μLΣ(1+ε)^(1−p))",
                    });
                }
                f += self.force * q;
                q
            } else {
                0.0
            };
            let mut suffix = 0.0;
            for i in (0..n).rev() {
                dr_f[i] = -0.5 * l * (w[i] + 2.0 * suffix) / big_w;
                suffix += w[i];
                let share = w[i] / (big_w * (1.0 + e[i]));
                de_f[i] = -0.5 * l * a * share * (rho[i] - ubar) - self.force * q * a * share;
            }
            // dissipation d1 = L Σ w_n φ_n, φ_n = c_n² + L c_n r_n + L² r_n²/3
            let factor = scale.exp();
            if !factor.is_finite() {
                return Err(OptimError::Overflow {
                    what: "dissipation weights (1+ε)^(1−p)",
                });
            }
            let lf = l * factor;
            let mut p_sum = 0.0;
            let mut d1 = 0.0;
            for i in 0..n {
                c[i] = u + l * p_sum;
                p_sum += r[i];
                phi[i] = c[i] * c[i] + l * c[i] * r[i] + l * l * r[i] * r[i] / 3.0;
                d1 += w[i] * phi[i];
            }
            let mut tail = 0.0; // Σ_{n>m} w_n (2c_n + L r_n)
            let mut rr = 0.0;
            for i in (0..n).rev() {
                de_d[i] = lf * a * w[i] * phi[i] / (1.0 + e[i]);
                dr_d[i] = lf * (l * tail + w[i] * (l * c[i] + 2.0 * l * l * r[i] / 3.0))
                    + 2.0 * self.w * r[i];
                tail += w[i] * (2.0 * c[i] + l * r[i]);
                rr += r[i] * r[i];
            }
            let d = lf * d1 + self.w * rr;
            if !d.is_finite() {
                return Err(OptimError::Overflow {
                    what: "dissipation ε̇·D(ε)ε̇",
                });
            }
            delta += f;
            cost += d;
            for i in 0..n {
                for k in 0..kk {
                    let wk = g.omega * (k + 1) as f64;
                    let (ck, sk) = (cs[k], sn[k]);
                    let ia = (i * kk + k) * 2;
                    gd[ia] += de_f[i] * ck - dr_f[i] * wk * sk;
                    gd[ia + 1] += de_f[i] * sk + dr_f[i] * wk * ck;
                    gc[ia] += de_d[i] * ck - dr_d[i] * wk * sk;
                    gc[ia + 1] += de_d[i] * sk + dr_d[i] * wk * ck;
                }
            }
        }
        let h = self.period / g.nodes as f64;
        for v in gd.iter_mut().chain(gc.iter_mut()) {
            *v *= h;
        }
        Ok(Evaluation {
            displacement: delta * h,
            cost: cost * h,
            displacement_gradient: gd,
            cost_gradient: gc,
        })
    }

    /// The exact Hessian of the quadrature of `v·ε̇ + Fq − λ ε̇·(D(ε) + wI)ε̇` with respect to
    /// the flat coefficients. At each node the `2N × 2N` Hessian in `(e, r)` is formed in
    /// closed form (module docs: second derivatives of `ū = Σ w_n ρ_n / W`, of `q`, and of
    /// `d₁ = min_u Φ` as the Schur complement `Φ_xx − Φ_xu Φ_uxᵀ/Φ_uu`), then pulled back
    /// through the trigonometric basis.
    pub(super) fn lagrangian_hessian(
        &self,
        x: &[f64],
        g: &Grid,
        lambda: f64,
    ) -> Result<Mat<f64>, OptimError> {
        let n = self.segments;
        let kk = self.harmonics;
        let l = self.length;
        let a = 1.0 - self.p;
        let nd = self.dim();
        let two_k = 2 * kk;
        let (mut e, mut r, mut w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut w1, mut w2, mut rho, mut c, mut phi, mut big_r) = (
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
        );
        // node Hessian blocks ee, er (row e, column r), rr
        let mut hee = vec![0.0; n * n];
        let mut her = vec![0.0; n * n];
        let mut hrr = vec![0.0; n * n];
        let block = 32.min(g.nodes);
        let mut stack = vec![0.0; n * n * 4 * block];
        let mut basis = Mat::<f64>::zeros(4 * block, two_k * two_k);
        let mut acc = Mat::<f64>::zeros(n * n, two_k * two_k);
        let mut jb = 0;
        let (mut be, mut br) = (vec![0.0; two_k], vec![0.0; two_k]);
        let mut pu = vec![0.0; 2 * n]; // Φ_ux
        for j in 0..g.nodes {
            let cs = &g.cos[j * kk..(j + 1) * kk];
            let sn = &g.sin[j * kk..(j + 1) * kk];
            for k in 0..kk {
                let wk = g.omega * (k + 1) as f64;
                be[2 * k] = cs[k];
                be[2 * k + 1] = sn[k];
                br[2 * k] = -wk * sn[k];
                br[2 * k + 1] = wk * cs[k];
            }
            for i in 0..n {
                let row = &x[i * two_k..(i + 1) * two_k];
                e[i] = dot(row, &be);
                r[i] = dot(row, &br);
            }
            if let Some(b) = &self.body {
                self.body_node_hessian(b, &e, &r, lambda, &mut hee, &mut her, &mut hrr)?;
            } else {
                let scale = self.friction.normalised_weights(&e, &mut w)?.0;
                let big_w: f64 = w.iter().sum();
                let mut prefix = 0.0;
                let mut wr = 0.0;
                for i in 0..n {
                    w1[i] = a * w[i] / (1.0 + e[i]);
                    w2[i] = a * (a - 1.0) * w[i] / ((1.0 + e[i]) * (1.0 + e[i]));
                    rho[i] = r[i] + 2.0 * prefix;
                    prefix += r[i];
                    wr += w[i] * rho[i];
                }
                let mut suffix = 0.0;
                for i in (0..n).rev() {
                    big_r[i] = suffix;
                    suffix += w[i];
                }
                let ubar = wr / big_w;
                let u = -0.5 * l * ubar;
                let cq = if self.force != 0.0 {
                    self.force * (-scale).exp() / (self.mu * l)
                } else {
                    0.0
                };
                // f = −(L/2) ū + F q
                let fl = -0.5 * l;
                for k in 0..n {
                    for m in 0..n {
                        let mut ee =
                            -w1[k] * w1[m] * (rho[k] + rho[m] - 2.0 * ubar) / (big_w * big_w);
                        if k == m {
                            ee += w2[k] * (rho[k] - ubar) / big_w;
                        }
                        let mut hq = 2.0 * w1[k] * w1[m] / (big_w * big_w * big_w);
                        if k == m {
                            hq -= w2[k] / (big_w * big_w);
                        }
                        hee[k * n + m] = fl * ee + cq * hq;
                        // ∂²ū/∂e_k∂r_m = (w'_k/W)(δ_km + 2[k>m] − (w_m + 2R_m)/W)
                        let ind = if k == m {
                            1.0
                        } else if k > m {
                            2.0
                        } else {
                            0.0
                        };
                        her[k * n + m] =
                            fl * w1[k] / big_w * (ind - (w[m] + 2.0 * big_r[m]) / big_w);
                        hrr[k * n + m] = 0.0;
                    }
                }
                if lambda != 0.0 {
                    let factor = scale.exp();
                    if !factor.is_finite() {
                        return Err(OptimError::Overflow {
                            what: "dissipation weights (1+ε)^(1−p)",
                        });
                    }
                    let lf = lambda * l * factor;
                    let mut p_sum = 0.0;
                    for i in 0..n {
                        c[i] = u + l * p_sum;
                        p_sum += r[i];
                        phi[i] = c[i] * c[i] + l * c[i] * r[i] + l * l * r[i] * r[i] / 3.0;
                        pu[i] = w1[i] * (2.0 * c[i] + l * r[i]);
                        pu[n + i] = l * (w[i] + 2.0 * big_r[i]);
                    }
                    let puu = 2.0 * big_w;
                    for k in 0..n {
                        for m in 0..n {
                            // Φ_ee diagonal; Φ_er[k][m] = w'_k ∂φ_k/∂r_m; Φ_rr
                            let mut pee = if k == m { w2[k] * phi[k] } else { 0.0 };
                            let dphi = if m < k {
                                l * (2.0 * c[k] + l * r[k])
                            } else if m == k {
                                l * c[k] + 2.0 * l * l * r[k] / 3.0
                            } else {
                                0.0
                            };
                            let mut per = w1[k] * dphi;
                            let hi = k.max(m);
                            let mut prr = 2.0 * big_r[hi];
                            if k < m {
                                prr += w[m];
                            } else if m < k {
                                prr += w[k];
                            } else {
                                prr += 2.0 * w[k] / 3.0;
                            }
                            let mut prr = l * l * prr;
                            pee -= pu[k] * pu[m] / puu;
                            per -= pu[k] * pu[n + m] / puu;
                            prr -= pu[n + k] * pu[n + m] / puu;
                            hee[k * n + m] -= lf * pee;
                            her[k * n + m] -= lf * per;
                            prr *= lf;
                            hrr[k * n + m] -= prr;
                        }
                        hrr[k * n + k] -= 2.0 * lambda * self.w;
                    }
                }
            }
            // pull back: block (k,m)(α,β) += Σ_uv H_uv[k,m] β_u(α) β_v(β), gathered for a
            // block of nodes and applied as one product (node blocks)·(basis products)
            let col = |q: usize| (q * block + jb) * n * n;
            for km in 0..n * n {
                let (k, m) = (km / n, km % n);
                stack[col(0) + km] = hee[km];
                stack[col(1) + km] = her[km];
                stack[col(2) + km] = her[m * n + k];
                stack[col(3) + km] = hrr[km];
            }
            for (q, (bu, bv)) in [(&be, &be), (&be, &br), (&br, &be), (&br, &br)]
                .into_iter()
                .enumerate()
            {
                for al in 0..two_k {
                    for bt in 0..two_k {
                        basis[(q * block + jb, al * two_k + bt)] = bu[al] * bv[bt];
                    }
                }
            }
            jb += 1;
            if jb == block || j + 1 == g.nodes {
                if jb < block {
                    // a last, partial block: the unused rows must not count
                    for q in 0..4 {
                        for rest in jb..block {
                            for c in 0..4 * kk * kk {
                                basis[(q * block + rest, c)] = 0.0;
                            }
                        }
                    }
                }
                let lhs = faer::MatRef::from_column_major_slice(&stack, n * n, 4 * block);
                faer::linalg::matmul::matmul(
                    acc.as_mut(),
                    faer::Accum::Add,
                    lhs,
                    basis.as_ref(),
                    1.0,
                    faer::Par::Seq,
                );
                jb = 0;
            }
        }
        let h = self.period / g.nodes as f64;
        let at = |i: usize, j: usize| {
            let (k, al, m, bt) = (i / two_k, i % two_k, j / two_k, j % two_k);
            acc[(k * n + m, al * two_k + bt)]
        };
        Ok(Mat::from_fn(nd, nd, |i, j| h * 0.5 * (at(i, j) + at(j, i))))
    }
}
