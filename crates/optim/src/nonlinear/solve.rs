//! The driver: quadrature nodes doubled until converged, the continuation from the eigen
//! gait, and [`NonlinearProblem::solve`] with its independent starts.

use super::newton::time_shift;
use super::*;

impl NonlinearProblem {
    /// The doubling difference `max(|Δ(M) − Δ(2M)|/|Δ(2M)|, |D(M) − D(2M)|/D(2M))` at `x`.
    pub(super) fn doubling(&self, x: &[f64], nodes: usize) -> Result<f64, OptimError> {
        let a = self.eval_flat(x, &self.grid(nodes))?;
        let b = self.eval_flat(x, &self.grid(2 * nodes))?;
        let scale = b.displacement.abs().max(1e-300);
        Ok(((a.displacement - b.displacement).abs() / scale)
            .max((a.cost - b.cost).abs() / b.cost.max(1e-300)))
    }

    /// The smallest node count `≥ nodes` (doubling) whose doubling difference at `x` is within
    /// [`QUADRATURE_TOLERANCE`].
    pub(super) fn nodes_for(&self, x: &[f64], mut nodes: usize) -> Result<usize, OptimError> {
        while nodes < MAX_NODES && self.doubling(x, nodes)? > QUADRATURE_TOLERANCE {
            nodes *= 2;
        }
        Ok(nodes)
    }

    /// Continuation in the cost from `c_start` to `cost`, each stage started from the last
    /// optimum; returns the final run and the number of stages.
    pub(super) fn continuation(
        &self,
        x_start: &[f64],
        c_start: f64,
        cost: f64,
        g: &Grid,
        opts: &SolveOptions,
    ) -> Result<(Run, usize), OptimError> {
        let stage_tol = opts.tolerance.max(1e-7);
        let mut run = self.newton(
            x_start,
            c_start,
            g,
            if c_start >= cost {
                opts.tolerance
            } else {
                stage_tol
            },
            opts.max_iterations,
            vec![],
        )?;
        let mut c = c_start;
        let mut stages = 1;
        let mut factor: f64 = 16.0;
        let mut iterations = run.iterations;
        while c < cost {
            let next = (c * factor).min(cost);
            let tol = if next >= cost {
                opts.tolerance
            } else {
                stage_tol
            };
            let pred: Vec<f64> = run.x.iter().map(|v| v * (next / c).sqrt()).collect();
            match self.newton(&pred, next, g, tol, opts.max_iterations, run.active.clone()) {
                Ok(r) => {
                    iterations += r.iterations;
                    run = r;
                    c = next;
                    stages += 1;
                    factor = (factor * 2.0).min(16.0);
                }
                Err(e) => {
                    factor = factor.sqrt();
                    if factor < 1.01 {
                        return Err(e);
                    }
                }
            }
        }
        run.iterations = iterations;
        Ok((run, stages))
    }

    /// Solves problem (29) at cost `c` (see the module docs): three starts, the best returned
    /// with the evidence of its convergence. Fails with [`OptimError::NotConverged`] when no
    /// start converges and with [`OptimError::CostUnreachable`] when no admissible gait along
    /// the way reaches `c`.
    pub fn solve(&self, cost: f64, opts: &SolveOptions) -> Result<NonlinearOptimum, OptimError> {
        self.check_cost(cost)?;
        if !(opts.tolerance > 0.0 && opts.tolerance < 1.0) {
            return Err(invalid("tolerance", opts.tolerance, "0 < tolerance < 1"));
        }
        let (n, kk) = (self.segments, self.harmonics);
        let omega = TAU / self.period;
        let (unit, per_cost) = self.eigen_gait_and_prediction(1.0)?;
        let unit = unit.flat();
        let amp = self
            .minima_flat(&unit)
            .iter()
            .map(|m| 1.0 - m.stretch)
            .fold(0.0, f64::max);
        // the eigen gait at its largest strain 0.01, and at the target cost
        let small: Vec<f64> = unit.iter().map(|v| v * 0.01 / amp).collect();
        let mut nodes = self.nodes_for(&small, self.initial_nodes())?;
        let (eig_at_c, _) = self.scale_to(&unit, cost, &self.grid(nodes), 1.0).map_err(|e| match e {
            OptimError::CostUnreachable { cost, reached, .. } => OptimError::CostUnreachable {
                cost,
                reached,
                detail: "the largest cost of the eigen gait before its most contracted point reaches the margin (the gain over it is undefined beyond)",
            },
            other => other,
        })?;
        let eig_x: Vec<f64> = unit.iter().map(|v| v * eig_at_c).collect();
        nodes = self.nodes_for(&eig_x, nodes)?;
        let mut state = 0x5eed_0f6a_u64;
        let mut perturbed = eig_x.clone();
        let noise: Vec<f64> = (0..perturbed.len())
            .map(|_| (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64 - 0.5)
            .collect();
        let f = 0.1 * norm(&eig_x) / norm(&noise);
        perturbed
            .iter_mut()
            .zip(&noise)
            .for_each(|(p, z)| *p += f * z);
        let starts: [(&'static str, &[f64]); 3] = [
            ("continuation from the eigen gait", &small),
            ("eigen gait rescaled to the cost", &eig_x),
            ("perturbed eigen gait", &perturbed),
        ];
        // the starts are independent: in parallel, collected in order (same result on any
        // thread count)
        // per start: the run and its continuation stages, and the node count it ended on
        type Outcome = (Result<(Run, usize), OptimError>, usize);
        let runs: Vec<Outcome> = starts
            .par_iter()
            .enumerate()
            .map(|(which, (_, x0))| {
                // solve, then refine the nodes until the doubling check passes
                let mut m = nodes;
                let result = (|| -> Result<(Run, usize), OptimError> {
                    let g = self.grid(m);
                    let c0 = self.eval_flat(x0, &g)?.cost;
                    let (mut run, stages) = if which == 0 && c0 < cost {
                        self.continuation(x0, c0, cost, &g, opts)?
                    } else {
                        let start = if which == 0 { &eig_x } else { *x0 };
                        let run = self.newton(
                            start,
                            cost,
                            &g,
                            opts.tolerance,
                            opts.max_iterations,
                            vec![],
                        )?;
                        (run, 1)
                    };
                    while m < MAX_NODES && self.doubling(&run.x, m)? > QUADRATURE_TOLERANCE {
                        m *= 2;
                        let g = self.grid(m);
                        let it = run.iterations;
                        run = self.newton(
                            &run.x,
                            cost,
                            &g,
                            opts.tolerance,
                            opts.max_iterations,
                            run.active.clone(),
                        )?;
                        run.iterations += it;
                    }
                    Ok((run, stages))
                })();
                (result, m)
            })
            .collect();
        let mut reports = Vec::new();
        let mut best: Option<(Run, usize)> = None;
        let mut first_error = None;
        for ((name, _), (result, m)) in starts.iter().zip(runs) {
            match result {
                Ok((run, stages)) => {
                    reports.push(StartReport {
                        name,
                        displacement: Some(run.eval.displacement),
                        iterations: run.iterations,
                        failure: None,
                    });
                    // a later start replaces an earlier one only if it is better beyond rounding
                    if best.as_ref().is_none_or(|(b, _)| {
                        run.eval.displacement - b.eval.displacement
                            > 1e-12 * b.eval.displacement.abs()
                    }) {
                        nodes = m;
                        best = Some((run, stages));
                    }
                }
                Err(e) => {
                    reports.push(StartReport {
                        name,
                        displacement: None,
                        iterations: 0,
                        failure: Some(e.to_string()),
                    });
                    first_error.get_or_insert(e);
                }
            }
        }
        let Some((run, stages)) = best else {
            return Err(first_error.expect("a start failed"));
        };
        let top = run.eval.displacement;
        let starts_agreeing = reports
            .iter()
            .filter(|r| {
                r.displacement
                    .is_some_and(|d| (d - top).abs() <= 1e-9 * top.abs())
            })
            .count();
        // the share of ∫ε̇·ε̇ dt in each harmonic (invariant under time shifts)
        let mut energy = vec![0.0; kk];
        for i in 0..n {
            for k in 0..kk {
                let j = (i * kk + k) * 2;
                energy[k] += ((k + 1) as f64).powi(2) * (run.x[j].powi(2) + run.x[j + 1].powi(2));
            }
        }
        let total: f64 = energy.iter().sum();
        let harmonic_content: Vec<f64> = energy.iter().map(|e| e / total).collect();
        let dominant = (0..kk)
            .max_by(|a, b| harmonic_content[*a].total_cmp(&harmonic_content[*b]))
            .unwrap_or(0);
        // canonical time origin: segment 1's dominant harmonic is ρ sin(kωt + 0)
        let j1 = dominant * 2;
        let theta1 = run.x[j1].atan2(run.x[j1 + 1]);
        let kw = omega * (dominant + 1) as f64;
        let shifted = time_shift(&run.x, n, kk, omega, -theta1 / kw);
        let g = self.grid(nodes);
        let mut act = run.active.clone();
        let (x, ev) = self.restore(&shifted, cost, &g, &mut act)?;
        let (rows, mins) = self.constraint_rows(&x, &ev, &act);
        let (y, pg) = Self::multipliers(&rows, &ev.displacement_gradient);
        let gradient_norm = norm(&pg) * norm(&x) / ev.displacement.abs();
        let quadrature_check = self.doubling(&x, nodes)?;
        if quadrature_check > 1e-8 {
            return Err(OptimError::NotConverged {
                what: format!(
                    "the trapezoid rule on {nodes} nodes (doubling difference {quadrature_check:.1e}: the strains are too sharp for the quadrature)"
                ),
                iterations: run.iterations,
                gradient: gradient_norm,
                constraint: (ev.cost - cost).abs() / cost,
            });
        }
        let (sc, eig_ev) = self.scale_to(&eig_x, cost, &g, 1.0)?;
        let eig_x: Vec<f64> = eig_x.iter().map(|v| v * sc).collect();
        let moduli: Vec<f64> = (0..n)
            .map(|i| x[i * kk * 2 + j1].hypot(x[i * kk * 2 + j1 + 1]))
            .collect();
        let raw: Vec<f64> = (0..n)
            .map(|i| x[i * kk * 2 + j1].atan2(x[i * kk * 2 + j1 + 1]))
            .collect();
        let phases: Vec<f64> = raw.iter().map(|t| wrap_angle(t - raw[0])).collect();
        let phase_steps: Vec<f64> = phases.windows(2).map(|w| wrap_angle(w[1] - w[0])).collect();
        let ipd = ipd_fit(&moduli, &phase_steps);
        let min_stretch = mins.iter().map(|m| m.stretch).fold(f64::INFINITY, f64::min);
        let mut active_margins: Vec<usize> = act.iter().map(|i| i + 1).collect();
        active_margins.sort_unstable();
        Ok(NonlinearOptimum {
            gait: HarmonicGait::from_flat(n, kk, &x),
            displacement: ev.displacement,
            cost: ev.cost,
            eigen_gait: HarmonicGait::from_flat(n, kk, &eig_x),
            eigen_displacement: eig_ev.displacement,
            gain: ev.displacement / eig_ev.displacement,
            linear_prediction: per_cost * cost,
            gradient_norm,
            constraint_residual: (ev.cost - cost).abs() / cost,
            iterations: run.iterations,
            continuation_stages: stages,
            starts: reports,
            starts_agreeing,
            quadrature_nodes: nodes,
            quadrature_check,
            harmonic_content,
            ipd_harmonic: dominant + 1,
            moduli,
            phases,
            phase_steps,
            ipd,
            min_stretch,
            active_margins,
            multiplier: y[0],
        })
    }
}
