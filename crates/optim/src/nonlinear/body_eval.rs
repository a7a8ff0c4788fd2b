//! The integrands of problem (29) for a heterogeneous body at the quadrature nodes: `Δx0`, `D`
//! and their gradients, and the node Hessian of the Lagrangian (derivation in the docs of
//! [`super::BodyNonlinearProblem`], "Gradients for a body").

use super::body::BodyTerms;
use super::*;

/// Per-node quantities of a body (all `N` segments; passive ones at `e = r = 0`).
struct Node {
    /// Strains and rates of all `N` segments.
    e: Vec<f64>,
    r: Vec<f64>,
    /// `c̃_n = c_n / max c`, `C = Σ c̃_n`, the log scale `ln max c`.
    w: Vec<f64>,
    big_c: f64,
    scale: f64,
    /// `ρ_n = 2P_n + L_n r_n`, `ū = Σ c̃ρ / C`, `u = −ū/2`.
    rho: Vec<f64>,
    ubar: f64,
    u: f64,
    /// `κ_n = u + P_n`, `φ_n = κ_n² + L_n κ_n r_n + L_n² r_n²/3`.
    k: Vec<f64>,
    phi: Vec<f64>,
    /// `R_n = Σ_{m>n} c̃_m`.
    big_r: Vec<f64>,
}

impl BodyTerms {
    /// The node quantities from the actuated strains `ea` and rates `ra` (segment order).
    fn node(&self, ea: &[f64], ra: &[f64]) -> Result<Node, OptimError> {
        let n = self.body.segments();
        let len = self.body.lengths();
        let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
        for (j, &i) in self.actuated.iter().enumerate() {
            e[i] = ea[j];
            r[i] = ra[j];
        }
        let mut w = vec![0.0; n];
        let scale = self.body.normalised_weights(&e, &mut w)?;
        let big_c: f64 = w.iter().sum();
        let mut rho = vec![0.0; n];
        let (mut prefix, mut wr) = (0.0, 0.0);
        for i in 0..n {
            rho[i] = 2.0 * prefix + len[i] * r[i];
            prefix += len[i] * r[i];
            wr += w[i] * rho[i];
        }
        let ubar = wr / big_c;
        let u = -0.5 * ubar;
        let (mut k, mut phi) = (vec![0.0; n], vec![0.0; n]);
        let mut p_sum = 0.0;
        for i in 0..n {
            k[i] = u + p_sum;
            p_sum += len[i] * r[i];
            phi[i] = k[i] * k[i] + len[i] * k[i] * r[i] + len[i] * len[i] * r[i] * r[i] / 3.0;
        }
        let mut big_r = vec![0.0; n];
        let mut suffix = 0.0;
        for i in (0..n).rev() {
            big_r[i] = suffix;
            suffix += w[i];
        }
        Ok(Node {
            e,
            r,
            w,
            big_c,
            scale,
            rho,
            ubar,
            u,
            k,
            phi,
            big_r,
        })
    }

    /// `q = e^{−scale}/C`, refused if it overflows (a free slip).
    fn compliance(&self, nd: &Node) -> Result<f64, OptimError> {
        let q = (-nd.scale).exp() / nd.big_c;
        if !q.is_finite() {
            return Err(OptimError::Overflow {
                what: "load term q(ε) = 1/Σ μ_n L_n (1+ε_n)^(1−p_n)",
            });
        }
        Ok(q)
    }

    /// `e^{scale}`, the factor of the dissipation, refused if it overflows.
    fn factor(nd: &Node) -> Result<f64, OptimError> {
        let f = nd.scale.exp();
        if !f.is_finite() {
            return Err(OptimError::Overflow {
                what: "dissipation weights μ_n L_n (1+ε_n)^(1−p_n)",
            });
        }
        Ok(f)
    }
}

impl NonlinearProblem {
    /// [`NonlinearProblem::eval_flat`] for a body: the trapezoid sums of `u + Fq` and of
    /// `ε̇·(D(ε) + wI)ε̇` and their gradients in the actuated coefficients.
    pub(super) fn eval_body(
        &self,
        b: &BodyTerms,
        x: &[f64],
        g: &Grid,
    ) -> Result<Evaluation, OptimError> {
        let m = self.segments;
        let kk = self.harmonics;
        let n = b.body.segments();
        let len = b.body.lengths();
        let (mut ea, mut ra) = (vec![0.0; m], vec![0.0; m]);
        let (mut de_f, mut dr_f, mut de_d, mut dr_d) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut gd = vec![0.0; x.len()];
        let mut gc = vec![0.0; x.len()];
        let (mut delta, mut cost) = (0.0, 0.0);
        for j in 0..g.nodes {
            let cs = &g.cos[j * kk..(j + 1) * kk];
            let sn = &g.sin[j * kk..(j + 1) * kk];
            for i in 0..m {
                let (mut ei, mut ri) = (0.0, 0.0);
                for k in 0..kk {
                    let (ac, bs) = (x[(i * kk + k) * 2], x[(i * kk + k) * 2 + 1]);
                    let wk = g.omega * (k + 1) as f64;
                    ei += ac * cs[k] + bs * sn[k];
                    ri += wk * (bs * cs[k] - ac * sn[k]);
                }
                ea[i] = ei;
                ra[i] = ri;
            }
            let nd = b.node(&ea, &ra)?;
            let (e, r, w) = (&nd.e, &nd.r, &nd.w);
            let mut f = nd.u;
            let q = if self.force != 0.0 {
                let q = b.compliance(&nd)?;
                f += self.force * q;
                q
            } else {
                0.0
            };
            let mut suffix = 0.0;
            for i in (0..n).rev() {
                dr_f[i] = -len[i] * (0.5 * w[i] + suffix) / nd.big_c;
                suffix += w[i];
                let share = b.slope[i] * w[i] / (nd.big_c * (1.0 + e[i]));
                de_f[i] = -0.5 * share * (nd.rho[i] - nd.ubar) - self.force * q * share;
            }
            let factor = BodyTerms::factor(&nd)?;
            let d1: f64 = w.iter().zip(&nd.phi).map(|(a, b)| a * b).sum();
            let mut tail = 0.0; // Σ_{n>m} c̃_n (2κ_n + L_n r_n)
            let mut rr = 0.0;
            for i in (0..n).rev() {
                let (li, ki) = (len[i], nd.k[i]);
                de_d[i] = factor * b.slope[i] * w[i] * nd.phi[i] / (1.0 + e[i]);
                dr_d[i] = factor * li * (tail + w[i] * (ki + 2.0 * li * r[i] / 3.0))
                    + 2.0 * self.w * r[i];
                tail += w[i] * (2.0 * ki + li * r[i]);
                rr += r[i] * r[i];
            }
            let d = factor * d1 + self.w * rr;
            if !d.is_finite() {
                return Err(OptimError::Overflow {
                    what: "dissipation ε̇·D(ε)ε̇",
                });
            }
            delta += f;
            cost += d;
            for (a, &i) in b.actuated.iter().enumerate() {
                for k in 0..kk {
                    let wk = g.omega * (k + 1) as f64;
                    let (ck, sk) = (cs[k], sn[k]);
                    let ia = (a * kk + k) * 2;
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

    /// The `M × M` blocks `ee`, `er`, `rr` (row-major, actuated segments) of the Hessian of
    /// `u + Fq − λ(d₁ + w r·r)` at one node (docs of [`super::BodyNonlinearProblem`]).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn body_node_hessian(
        &self,
        b: &BodyTerms,
        ea: &[f64],
        ra: &[f64],
        lambda: f64,
        hee: &mut [f64],
        her: &mut [f64],
        hrr: &mut [f64],
    ) -> Result<(), OptimError> {
        let m = self.segments;
        let n = b.body.segments();
        let len = b.body.lengths();
        let nd = b.node(ea, ra)?;
        let (e, r, w, big_c) = (&nd.e, &nd.r, &nd.w, nd.big_c);
        // c'_n and c''_n over c̃ (zero on passive segments: slope 0)
        let w1: Vec<f64> = (0..n).map(|i| b.slope[i] * w[i] / (1.0 + e[i])).collect();
        let w2: Vec<f64> = (0..n)
            .map(|i| b.slope[i] * (b.slope[i] - 1.0) * w[i] / ((1.0 + e[i]) * (1.0 + e[i])))
            .collect();
        let fq = if self.force != 0.0 {
            self.force * b.compliance(&nd)?
        } else {
            0.0
        };
        let act = &b.actuated;
        for (x, &k) in act.iter().enumerate() {
            for (y, &l) in act.iter().enumerate() {
                let diag = k == l;
                let mut ee =
                    -w1[k] * w1[l] * (nd.rho[k] + nd.rho[l] - 2.0 * nd.ubar) / (big_c * big_c);
                if diag {
                    ee += w2[k] * (nd.rho[k] - nd.ubar) / big_c;
                }
                let mut hq = 2.0 * w1[k] * w1[l] / (big_c * big_c);
                if diag {
                    hq -= w2[k] / big_c;
                }
                hee[x * m + y] = -0.5 * ee + fq * hq;
                let ind = if diag {
                    1.0
                } else if k > l {
                    2.0
                } else {
                    0.0
                };
                her[x * m + y] =
                    -0.5 * w1[k] * len[l] / big_c * (ind - (w[l] + 2.0 * nd.big_r[l]) / big_c);
                hrr[x * m + y] = 0.0;
            }
        }
        if lambda == 0.0 {
            return Ok(());
        }
        let lf = lambda * BodyTerms::factor(&nd)?;
        // Φ_u· : e part and r part
        let pu_e: Vec<f64> = (0..n)
            .map(|i| w1[i] * (2.0 * nd.k[i] + len[i] * r[i]))
            .collect();
        let pu_r: Vec<f64> = (0..n)
            .map(|i| len[i] * (w[i] + 2.0 * nd.big_r[i]))
            .collect();
        let puu = 2.0 * big_c;
        for (x, &k) in act.iter().enumerate() {
            for (y, &l) in act.iter().enumerate() {
                let mut pee = if k == l { w2[k] * nd.phi[k] } else { 0.0 };
                let dphi = if l < k {
                    len[l] * (2.0 * nd.k[k] + len[k] * r[k])
                } else if l == k {
                    len[k] * nd.k[k] + 2.0 * len[k] * len[k] * r[k] / 3.0
                } else {
                    0.0
                };
                let mut per = w1[k] * dphi;
                let mut prr = 2.0 * nd.big_r[k.max(l)];
                if k < l {
                    prr += w[l];
                } else if l < k {
                    prr += w[k];
                } else {
                    prr += 2.0 * w[k] / 3.0;
                }
                let mut prr = len[k] * len[l] * prr;
                pee -= pu_e[k] * pu_e[l] / puu;
                per -= pu_e[k] * pu_r[l] / puu;
                prr -= pu_r[k] * pu_r[l] / puu;
                hee[x * m + y] -= lf * pee;
                her[x * m + y] -= lf * per;
                hrr[x * m + y] -= lf * prr;
            }
            hrr[x * m + x] -= 2.0 * lambda * self.w;
        }
        Ok(())
    }
}
