//! `peristalsis optimize`: the optimal gait at large deformations (problem 29 with K harmonics
//! per segment, the exact cost of eq. 28, admissibility with a margin), optionally under a
//! constant load, against the small-deformation eigen gait rescaled to the same cost.

use crate::args::OptimizeArgs;
use crate::limits::Need;
use crate::output::{Computed, Table, columns};
use crate::scenario::{Source, describe};
use anyhow::{Result, anyhow};
use peristalsis_dynamics::{Crawler, DynamicsError, LoadLine, load_line};
use peristalsis_friction::PModel;
use peristalsis_kinematics::Fourier;
use peristalsis_optim::{
    HarmonicGait, NonlinearOptimum, NonlinearProblem, OptimError, SolveOptions,
};
use serde_json::{Map, Value, json};

/// Library errors as messages naming the option (or the scenario key).
pub fn explain(e: OptimError, src: Option<&Source>) -> anyhow::Error {
    match &e {
        OptimError::InvalidParameter { name, .. } => anyhow!("{}: {e}", describe(src, name)),
        OptimError::NoMotion => anyhow!("{}: {e}", describe(src, "p")),
        OptimError::CostUnreachable { .. } => anyhow!(
            "{}: {e}; lower the cost, lower the margin or allow more harmonics",
            describe(src, "cost")
        ),
        OptimError::NotConverged { .. } => anyhow!(
            "{e}; try a larger max-iterations, a looser tolerance or a smaller cost ({})",
            describe(src, "max-iterations")
        ),
        _ => anyhow!("{e}"),
    }
}

/// `{"cos": [[a_nk; K]; N], "sin": [[b_nk; K]; N]}`.
pub fn coefficients_json(g: &HarmonicGait) -> Value {
    json!({"cos": g.cos, "sin": g.sin})
}

/// The load line of a gait through the dynamics crate (adaptive Gauss–Legendre, independent
/// of the optimiser's trapezoid rule).
fn line_of(
    g: &HarmonicGait,
    crawler: &Crawler,
    period: f64,
) -> std::result::Result<LoadLine, DynamicsError> {
    let history = Fourier::new(
        vec![0.0; g.segments()],
        g.cos.clone(),
        g.sin.clone(),
        period,
    )?;
    load_line(crawler, &history, 1e-12)
}

/// The caps on the optimizer's work (N·K, max-iterations; stated in `--help`) and its memory:
/// dense Hessians and KKT matrices of the 2NK unknowns.
pub fn needs(a: &OptimizeArgs, src: Option<&Source>) -> Result<Need> {
    use crate::limits::{OPTIMIZE_MAX_ITERATIONS, OPTIMIZE_MAX_UNKNOWNS, OPTIMIZE_PER_UNKNOWN2};
    let nk = (a.segments as f64) * (a.harmonics as f64);
    if nk > OPTIMIZE_MAX_UNKNOWNS as f64 {
        // name the larger factor: that is the one to lower
        let key = if a.segments >= a.harmonics {
            "segments"
        } else {
            "harmonics"
        };
        return Err(anyhow!(
            "{}: segments × harmonics = {} × {} = {nk:e} is above the limit of {OPTIMIZE_MAX_UNKNOWNS}: the optimizer's Newton steps are O((NK)³) (15 s at N·K = 320, about 8× per doubling; see --help)",
            describe(src, key),
            a.segments,
            a.harmonics
        ));
    }
    crate::limits::cap(
        &describe(src, "max-iterations"),
        "max-iterations",
        a.max_iterations,
        OPTIMIZE_MAX_ITERATIONS,
        "Newton converges in tens of steps; more only delays a failure",
    )?;
    Ok(Need::new().add(
        describe(src, "segments"),
        format!("segments = {}, harmonics = {}", a.segments, a.harmonics),
        "the optimizer's dense matrices of 2NK unknowns",
        nk * nk * OPTIMIZE_PER_UNKNOWN2,
    ))
}

/// The optimum of problem (29) for the options of `a`.
pub fn optimum(a: &OptimizeArgs, src: Option<&Source>) -> Result<NonlinearOptimum> {
    let friction = PModel::new(a.p.0).map_err(|e| anyhow!("{}: {e}", describe(src, "p")))?;
    if a.max_iterations == 0 {
        return Err(anyhow!(
            "{}: max-iterations = 0 is not allowed: at least 1",
            describe(src, "max-iterations")
        ));
    }
    needs(a, src)?.check()?;
    let problem = NonlinearProblem::new(
        a.segments,
        a.length,
        friction,
        a.w,
        a.period,
        a.harmonics,
        a.force,
        a.mu,
        a.margin,
    )
    .map_err(|e| explain(e, src))?;
    let opts = SolveOptions {
        tolerance: a.tolerance,
        max_iterations: a.max_iterations,
    };
    problem.solve(a.cost, &opts).map_err(|e| explain(e, src))
}

/// The computation behind the subcommand: its JSON summary and its CSV table.
pub fn compute(a: &OptimizeArgs, src: Option<&Source>, _tables: bool) -> Result<Computed> {
    let o = optimum(a, src)?;
    let friction = PModel::new(a.p.0).map_err(|e| anyhow!("{}: {e}", describe(src, "p")))?;
    let crawler = Crawler::new(a.segments, a.length, friction, a.mu)
        .map_err(|e| crate::wave::explain(e, src))?;
    let line = line_of(&o.gait, &crawler, a.period).map_err(|e| anyhow!("{e}"))?;
    let eigen_line = line_of(&o.eigen_gait, &crawler, a.period).map_err(|e| anyhow!("{e}"))?;
    let check = line.displacement(a.force);
    let mut s = Map::new();
    s.insert("command".into(), json!("optimize"));
    s.insert("segments".into(), json!(a.segments));
    s.insert("length".into(), json!(a.length));
    s.insert("p".into(), a.p.to_json());
    s.insert("w".into(), json!(a.w));
    s.insert("period".into(), json!(a.period));
    s.insert("harmonics".into(), json!(a.harmonics));
    s.insert("force".into(), json!(a.force));
    s.insert("mu".into(), json!(a.mu));
    s.insert("margin".into(), json!(a.margin));
    s.insert("target_cost".into(), json!(a.cost));
    s.insert("cost".into(), json!(o.cost));
    s.insert("displacement".into(), json!(o.displacement));
    // the key every computation shares (`displacement` is per period too)
    s.insert("displacement_per_period".into(), json!(o.displacement));
    s.insert("mean_velocity".into(), json!(o.displacement / a.period));
    s.insert(
        "eigen_gait_displacement".into(),
        json!(o.eigen_displacement),
    );
    s.insert("gain".into(), json!(o.gain));
    s.insert("linear_prediction".into(), json!(o.linear_prediction));
    s.insert("multiplier".into(), json!(o.multiplier));
    s.insert("gradient_norm".into(), json!(o.gradient_norm));
    s.insert("constraint_residual".into(), json!(o.constraint_residual));
    s.insert("iterations".into(), json!(o.iterations));
    s.insert("continuation_stages".into(), json!(o.continuation_stages));
    s.insert("starts".into(), json!(o.starts.len()));
    s.insert("starts_agreeing".into(), json!(o.starts_agreeing));
    s.insert("quadrature_nodes".into(), json!(o.quadrature_nodes));
    s.insert("quadrature_check".into(), json!(o.quadrature_check));
    s.insert("check_displacement".into(), json!(check));
    s.insert(
        "check_difference".into(),
        json!((check - o.displacement).abs() / o.displacement.abs().max(f64::MIN_POSITIVE)),
    );
    s.insert("free_displacement".into(), json!(line.free_displacement));
    s.insert("compliance".into(), json!(line.compliance));
    if let (Some(fs), Some(fe)) = (line.stall_force(), eigen_line.stall_force()) {
        s.insert("stall_force".into(), json!(fs));
        s.insert("eigen_gait_stall_force".into(), json!(fe));
    }
    s.insert("min_stretch".into(), json!(o.min_stretch));
    s.insert("active_margins".into(), json!(o.active_margins));
    s.insert("harmonic_content".into(), json!(o.harmonic_content));
    s.insert("ipd_harmonic".into(), json!(o.ipd_harmonic));
    s.insert(
        "ipd".into(),
        json!({
            "rho": o.ipd.rho,
            "step": o.ipd.step,
            "theta0": o.ipd.theta0,
            "max_relative_error": o.ipd.max_relative_error,
            "relative_errors": o.ipd.relative_errors,
        }),
    );
    s.insert("moduli".into(), json!(o.moduli));
    s.insert("phases".into(), json!(o.phases));
    s.insert("phase_steps".into(), json!(o.phase_steps));
    let starts: Vec<Value> = o
        .starts
        .iter()
        .map(|r| match (r.displacement, &r.failure) {
            (Some(d), _) => json!({"name": r.name, "converged": true, "displacement": d, "iterations": r.iterations}),
            (None, f) => json!({"name": r.name, "converged": false, "failure": f.clone().unwrap_or_default()}),
        })
        .collect();
    s.insert("start_results".into(), Value::Array(starts));
    s.insert("coefficients".into(), coefficients_json(&o.gait));
    s.insert(
        "eigen_gait_coefficients".into(),
        coefficients_json(&o.eigen_gait),
    );
    let mut rows = Vec::new();
    for n in 0..a.segments {
        for k in 0..a.harmonics {
            rows.push(vec![
                (n + 1) as f64,
                (k + 1) as f64,
                o.gait.cos[n][k],
                o.gait.sin[n][k],
                o.eigen_gait.cos[n][k],
                o.eigen_gait.sin[n][k],
            ]);
        }
    }
    let table = Table {
        header: columns(&[
            "segment",
            "harmonic",
            "cos",
            "sin",
            "eigen_cos",
            "eigen_sin",
        ]),
        rows,
    };
    Ok(Computed {
        summary: s,
        tables: vec![("coefficients.csv", table)],
        files: vec![],
        warnings: vec![],
    })
}
