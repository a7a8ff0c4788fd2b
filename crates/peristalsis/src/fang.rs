//! `peristalsis fang`: Fang et al.'s optimal harmonic phases against the eigen gait (§4.1).

use crate::args::FangArgs;
use crate::limits::Need;
use crate::output::{Computed, Table, columns};
use crate::scenario::{Source, describe};
use anyhow::{Result, anyhow};
use peristalsis_friction::PModel;
use peristalsis_optim::{FangProblem, OptimError};
use serde_json::{Map, json};

fn explain(e: OptimError, src: Option<&Source>) -> anyhow::Error {
    match &e {
        OptimError::InvalidParameter { name, .. } => anyhow!("{}: {e}", describe(src, name)),
        OptimError::NoMotion => anyhow!("{}: {e}", describe(src, "p")),
        _ => anyhow!("{e}"),
    }
}

/// `prograde` if the body (moving right) moves with the wave, `retrograde` against it: the
/// crests of `sin(ωt + η_n)` move toward lower n when the phase steps are positive.
pub fn direction(steps: &[f64]) -> &'static str {
    let s: f64 = steps.iter().map(|x| x.sin()).sum();
    if s > 0.0 { "retrograde" } else { "prograde" }
}

/// The caps on the work (segments, starts; stated in `--help`) and the memory: the dense eigen
/// gait and the optimiser's matrices, O(N²), and the starts' phases.
pub fn needs(a: &FangArgs, src: Option<&Source>) -> Result<Need> {
    use crate::limits::{FANG_MAX_SEGMENTS, FANG_MAX_STARTS, FANG_PER_ENTRY, PER_ROW, cap};
    cap(
        &describe(src, "segments"),
        "segments",
        a.segments,
        FANG_MAX_SEGMENTS,
        "each start optimises N − 1 phases at O(N³) (12 s per start at N = 400)",
    )?;
    cap(
        &describe(src, "starts"),
        "starts",
        a.starts,
        FANG_MAX_STARTS,
        "every start is a full optimisation (about 25 ms at N = 25, 12 s at N = 400)",
    )?;
    let n = a.segments as f64;
    Ok(Need::new()
        .add(
            describe(src, "segments"),
            format!("segments = {}", a.segments),
            "the eigen gait and the optimiser's O(N²) matrices",
            n * n * FANG_PER_ENTRY,
        )
        .add(
            describe(src, "starts"),
            format!("starts = {}", a.starts),
            "the phases of every start",
            a.starts as f64 * n * PER_ROW,
        ))
}

pub fn compute(a: &FangArgs, src: Option<&Source>, _tables: bool) -> Result<Computed> {
    let friction = PModel::new(a.p.0).map_err(|e| anyhow!("{}: {e}", describe(src, "p")))?;
    if a.starts == 0 {
        return Err(anyhow!(
            "{}: starts = 0 is not allowed: at least 1 start",
            describe(src, "starts")
        ));
    }
    needs(a, src)?.check()?;
    let problem = FangProblem::new(a.segments, a.length, friction, a.amplitude, a.period)
        .map_err(|e| explain(e, src))?;
    let c = problem
        .compare(a.starts, a.seed)
        .map_err(|e| explain(e, src))?;
    let eigen_steps: Vec<f64> = c
        .eigen_phases
        .windows(2)
        .map(|w| peristalsis_optim::wrap_angle(w[1] - w[0]))
        .collect();
    let mut s = Map::new();
    s.insert("command".into(), json!("fang"));
    s.insert("segments".into(), json!(a.segments));
    s.insert("length".into(), json!(a.length));
    s.insert("p".into(), a.p.to_json());
    s.insert("amplitude".into(), json!(a.amplitude));
    s.insert("period".into(), json!(a.period));
    s.insert("cost".into(), json!(c.cost));
    s.insert("fang_speed".into(), json!(c.best.speed.abs()));
    s.insert("eigen_speed".into(), json!(c.eigen_speed.abs()));
    s.insert("gain".into(), json!(c.eigen_speed / c.best.speed));
    s.insert("fang_linear_speed".into(), json!(c.best.linear_speed));
    s.insert("eigen_linear_speed".into(), json!(c.eigen_linear_speed));
    s.insert("eigenvalue".into(), json!(c.eigenvalue));
    s.insert(
        "fang_direction".into(),
        json!(direction(&c.phase_differences)),
    );
    s.insert("eigen_direction".into(), json!(direction(&eigen_steps)));
    s.insert("motion".into(), json!("right"));
    s.insert("phase_differences".into(), json!(c.phase_differences));
    s.insert("symmetry_error".into(), json!(c.symmetry_error));
    s.insert("starts".into(), json!(a.starts));
    s.insert("starts_at_best".into(), json!(c.starts_at_best));
    s.insert("relative_gradient".into(), json!(c.best.relative_gradient));
    s.insert("quadrature_check".into(), json!(c.quadrature_check));
    s.insert("eigen_moduli".into(), json!(c.eigen_moduli));
    s.insert("eigen_phases".into(), json!(c.eigen_phases));
    s.insert("fang_phases".into(), json!(c.best.phases));
    let n = a.segments;
    let table = Table {
        header: columns(&["segment", "fang_phase", "eigen_modulus", "eigen_phase"]),
        rows: (0..n)
            .map(|i| {
                vec![
                    (i + 1) as f64,
                    c.best.phases[i],
                    c.eigen_moduli[i],
                    c.eigen_phases[i],
                ]
            })
            .collect(),
    };
    Ok(Computed {
        summary: s,
        tables: vec![("phases.csv", table)],
        files: vec![],
        warnings: vec![],
    })
}
