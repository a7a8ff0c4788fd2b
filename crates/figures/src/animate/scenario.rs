//! The history to animate for one scenario file ([`from_scenario`]): a gait or fang scenario is
//! solved by the library (`peristalsis::gait::compute`, `peristalsis::fang::compute`) and its
//! small-deformation optimum (eq. 25, `ε_n = ρ_n sin(2πkt/T + ϑ_n)`, or Fang's equal-amplitude
//! harmonics) scaled to `--max-strain` (default 0.25: the linear theory fixes the shape, not the
//! amplitude); a simulate scenario's strains are taken as given, or scaled by a positive factor
//! ([`Scaled`]) to the requested peak `max |ε|` ([`peak`]); every scaled history is checked
//! admissible (`ε > −1`, eq. 2). Also the title and caption that say what is shown.

use crate::plot::short;
use anyhow::{Result, anyhow, bail};
use peristalsis::args::{FangArgs, GaitArgs, SimulateArgs};
use peristalsis::scenario::{Source, describe};
use peristalsis_dynamics::Crawler;
use peristalsis_friction::PModel;
use peristalsis_kinematics::{
    Crossings, Harmonics, KinematicsError, SegmentMinimum, StrainHistory, check_admissible,
};
use serde_json::Value;

/// The default `--max-strain` of the linear-theory gaits (gait, fang).
const DEFAULT_MAX_STRAIN: f64 = 0.25;

pub(super) fn check_max_strain(s: f64) -> Result<()> {
    if !(s > 0.0 && s < 1.0) {
        bail!(
            "option --max-strain: max-strain = {s} is not allowed: 0 < S < 1 (the largest |ε| after scaling; S ≥ 1 makes 1 + ε ≤ 0, a folded segment)"
        );
    }
    Ok(())
}

/// A history scaled by a positive factor (the gait's shape unchanged).
struct Scaled {
    inner: Box<dyn StrainHistory>,
    factor: f64,
}

impl StrainHistory for Scaled {
    fn segments(&self) -> usize {
        self.inner.segments()
    }
    fn period(&self) -> f64 {
        self.inner.period()
    }
    fn eval(&self, t: f64, strain: &mut [f64], rate: &mut [f64]) {
        self.inner.eval(t, strain, rate);
        for v in strain.iter_mut().chain(rate.iter_mut()) {
            *v *= self.factor;
        }
    }
    fn minima(&self) -> Vec<SegmentMinimum> {
        // a positive factor keeps the time of each minimum
        self.inner
            .minima()
            .into_iter()
            .map(|m| SegmentMinimum {
                value: m.value * self.factor,
                time: m.time,
            })
            .collect()
    }
    fn breakpoints(&self) -> Vec<f64> {
        self.inner.breakpoints()
    }
    fn crossings(&self, i: usize, j: usize) -> Crossings {
        // a positive factor keeps every sign change and its direction
        self.inner.crossings(i, j)
    }
    fn rate_bound(&self) -> f64 {
        self.inner.rate_bound() * self.factor.abs()
    }
}

/// `max_{n,t} |ε_n(t)|`: the exact minima, and a fine sampling (with the breakpoints) for the
/// maxima (exact for zero-mean harmonics and piecewise-linear tables).
fn peak(h: &dyn StrainHistory) -> f64 {
    let n = h.segments();
    let mut best = h.minima().iter().fold(0.0f64, |a, m| a.max(-m.value));
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let samples = 4096;
    let times = (0..samples)
        .map(|j| j as f64 * h.period() / samples as f64)
        .chain(h.breakpoints());
    for t in times {
        h.eval(t, &mut e, &mut r);
        best = e.iter().fold(best, |a, x| a.max(x.abs()));
    }
    best
}

fn floats(v: &Value, key: &str) -> Result<Vec<f64>> {
    v.get(key)
        .and_then(Value::as_array)
        .and_then(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>())
        .ok_or_else(|| anyhow!("internal: `{key}` missing from the summary"))
}

fn number(v: &Value, key: &str) -> Result<f64> {
    v.get(key)
        .and_then(Value::as_f64)
        .ok_or_else(|| anyhow!("internal: `{key}` missing from the summary"))
}

fn num(x: f64) -> String {
    short(&format!("{x}"))
}

fn p_text(p: f64) -> String {
    if p.is_infinite() {
        "∞".into()
    } else {
        num(p)
    }
}

fn scaling_note(factor: f64, s: f64) -> String {
    format!(
        "strains scaled ×{} to max |ε| = {}; the body motion is the nonlinear dynamics at that amplitude.",
        num(factor),
        num(s)
    )
}

/// The history to animate for a parsed gait/fang/simulate scenario, with the caption text
/// saying what it is (and the scaling applied).
pub fn from_scenario(
    src: &Source,
    max_strain: Option<f64>,
) -> Result<(Crawler, Box<dyn StrainHistory>, String, String)> {
    if let Some(s) = max_strain {
        check_max_strain(s)?;
    }
    let table: toml::Table = peristalsis::scenario::parse(src)?;
    let at = |key: &str| {
        src.key_position(key)
            .unwrap_or_else(|| src.path.display().to_string())
    };
    if table.contains_key("grid") {
        bail!(
            "{}: this file has a [grid]: it is a sweep; animate takes one gait, fang or simulate scenario",
            at("[grid]")
        );
    }
    let command = match table.get("command") {
        Some(toml::Value::String(s)) => s.clone(),
        Some(other) => bail!(
            "{}: `command` must be a string (\"gait\", \"fang\" or \"simulate\"), found {other}",
            at("command")
        ),
        None => bail!(
            "{}: missing key `command`; animate takes a scenario with command = \"gait\", \"fang\" or \"simulate\"",
            src.path.display()
        ),
    };
    let file = src
        .path
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_default();
    let friction_of =
        |p: f64| PModel::new(p).map_err(|e| anyhow!("{}: {e}", describe(Some(src), "p")));
    match command.as_str() {
        "gait" => {
            let mut a: GaitArgs = peristalsis::scenario::parse(src)?;
            a.summary = false;
            let c = peristalsis::gait::compute(&a, Some(src), false)?;
            let v = Value::Object(c.summary);
            let mut moduli = floats(&v, "moduli")?;
            let phases = floats(&v, "phases")?;
            let k = number(&v, "harmonic")?;
            let period = number(&v, "period")?;
            let s = max_strain.unwrap_or(DEFAULT_MAX_STRAIN);
            let top = moduli.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            if !(top > 0.0) {
                bail!("{}: the gait has zero amplitude", src.path.display());
            }
            let factor = s / top;
            for m in &mut moduli {
                *m *= factor;
            }
            let history = Harmonics::new(moduli, phases, period / k)?;
            let friction = friction_of(a.p().0)?;
            let crawler = Crawler::new(a.segments, a.length(), friction, 1.0)
                .map_err(|e| peristalsis::wave::explain(e, Some(src)))?;
            let title = format!(
                "Optimal gait: N = {}, p = {}, w = {}{} ({file})",
                a.segments,
                p_text(a.p().0),
                num(a.w),
                if a.periodic { ", periodic crawler" } else { "" }
            );
            let harmonic = if k > 1.0 {
                format!(" (harmonic k = {k}: the animation's period is T/{k})")
            } else {
                String::new()
            };
            let caption = format!(
                "Small-deformation optimum ε_n = ρ_n sin(2πkt/T + ϑ_n){}, T = {}{harmonic}; {}",
                if a.periodic {
                    " of the periodic crawler, on the finite body"
                } else {
                    ""
                },
                num(period),
                scaling_note(factor, s)
            );
            Ok((crawler, Box::new(history), title, caption))
        }
        "fang" => {
            let a: FangArgs = peristalsis::scenario::parse(src)?;
            let c = peristalsis::fang::compute(&a, Some(src), false)?;
            let v = Value::Object(c.summary);
            let phases = floats(&v, "fang_phases")?;
            let s = max_strain.unwrap_or(DEFAULT_MAX_STRAIN);
            let factor = s / a.amplitude.abs();
            let history = Harmonics::new(vec![s; phases.len()], phases, a.period)?;
            let friction = friction_of(a.p.0)?;
            let crawler = Crawler::new(a.segments, a.length, friction, 1.0)
                .map_err(|e| peristalsis::wave::explain(e, Some(src)))?;
            let title = format!(
                "Fang et al. harmonic gait: N = {}, p = {} ({file})",
                a.segments,
                p_text(a.p.0)
            );
            let caption = format!(
                "ε_n = a sin(2πt/T + η_n) with the phases η_n optimised ({} starts), a = {}, T = {}; {}",
                a.starts,
                num(a.amplitude),
                num(a.period),
                scaling_note(factor, s)
            );
            Ok((crawler, Box::new(history), title, caption))
        }
        "simulate" => {
            let a: SimulateArgs = peristalsis::scenario::parse(src)?;
            let friction = friction_of(a.p().0)?;
            if a.force != 0.0 {
                bail!(
                    "{}: force = {} is not supported: animate shows the force-free motion (set force = 0)",
                    describe(Some(src), "force"),
                    a.force
                );
            }
            let mut history = peristalsis::simulate::history(&a, Some(src))?;
            let crawler = Crawler::new(history.segments(), a.length(), friction, a.mu)
                .map_err(|e| peristalsis::wave::explain(e, Some(src)))?;
            let what = match (&a.gait_csv, a.amplitude, a.phase_step) {
                (Some(path), _, _) => format!(
                    "Strain log {} ({} interpolation), period T = {}",
                    path.display(),
                    format!(
                        "{:?}",
                        a.interpolation
                            .unwrap_or(peristalsis::args::InterpolationArg::Cubic)
                    )
                    .to_lowercase(),
                    num(a.period)
                ),
                (None, Some(amp), Some(dphi)) => format!(
                    "Peristalsis ε_n = {} sin(2πt/T + nΔφ), Δφ = {}, T = {}",
                    num(amp),
                    num(dphi),
                    num(a.period)
                ),
                _ if !a.amplitudes.is_empty() => format!(
                    "Per-segment harmonics ε_n = m_n + A_n sin(2πt/T + φ_n), N = {}, T = {}",
                    a.amplitudes.len(),
                    num(a.period)
                ),
                _ => String::new(),
            };
            let caption = match max_strain {
                Some(s) => {
                    let top = peak(history.as_ref());
                    if !(top > 0.0) {
                        bail!(
                            "option --max-strain: the strains of {} are all zero; there is nothing to scale",
                            src.path.display()
                        );
                    }
                    let factor = s / top;
                    history = Box::new(Scaled {
                        inner: history,
                        factor,
                    });
                    check_admissible(history.as_ref()).map_err(|e| {
                        anyhow!("option --max-strain: max-strain = {s} is too large: {e}")
                    })?;
                    format!("{what}; {}", scaling_note(factor, s))
                }
                None => {
                    let key = if a.gait_csv.is_some() {
                        "gait-csv"
                    } else {
                        "amplitude"
                    };
                    check_admissible(history.as_ref()).map_err(|e| match e {
                        KinematicsError::Inadmissible { .. } => {
                            anyhow!("{}: {e}", describe(Some(src), key))
                        }
                        other => anyhow!("{other}"),
                    })?;
                    format!(
                        "{what}; the strains as given, the body motion by the nonlinear dynamics."
                    )
                }
            };
            let title = format!(
                "{}: N = {}, p = {} ({file})",
                if a.gait_csv.is_some() {
                    "Replayed strain log"
                } else {
                    "Peristaltic gait"
                },
                crawler.segments(),
                p_text(a.p().0)
            );
            Ok((crawler, history, title, caption))
        }
        "wave" => bail!(
            "{}: animate takes gait, fang or simulate scenarios (an N-segment crawler); command = \"wave\" is the continuous crawler",
            at("command")
        ),
        other => bail!(
            "{}: unknown command `{other}`; animate takes \"gait\", \"fang\" or \"simulate\"",
            at("command")
        ),
    }
}
