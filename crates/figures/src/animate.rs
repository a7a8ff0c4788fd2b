//! `peristalsis animate`: an animation of an N-segment crawler for a gait, fang or simulate
//! scenario, as an animated SVG (SMIL) or GIF.
//!
//! The motion is the nonlinear dynamics of eq. (11) ([`peristalsis_dynamics::simulate`]): the
//! left end `x0(t)` from the integrator, node `n` at `x0 + L Σ_{j≤n} (1 + ε_j(t))`. Each
//! segment is a rectangle from `x_{n−1}` to `x_n`, filled by a diverging map of its strain
//! (blue contracted, white 0, red extended, symmetric about 0 over the whole animation) and of
//! height `∝ 1/√(1+ε)` (a volume-preserving look: contracted segments are fatter). The ground
//! carries ticks fixed in the world frame, a dashed line marks where the front end started.
//!
//! Both formats draw the same scene (one list of items): the SVG is written as text, with one
//! discrete `<animate>` per changing attribute; the GIF frames are drawn with plotters and the
//! bundled DejaVu Sans ([`crate::plot::fonts`]) and encoded with the `gif` crate on one global
//! palette (greys for text, 221 levels of the strain map), each frame after the first storing
//! only the pixels that changed (the others transparent), which keeps the file small. Why the
//! `gif` crate and not plotters' `gif_backend`: that backend quantises every frame to a local
//! palette of its own (larger, slower, colours that drift between frames) and writes whole
//! frames, while here every strain level has one exact palette entry in both formats.

use crate::plot::short;
use anyhow::{Context, Result, anyhow, bail};
use peristalsis::args::{FangArgs, GaitArgs, SimulateArgs};
use peristalsis::scenario::{Source, describe};
use peristalsis_dynamics::{Crawler, SimulationOptions, simulate};
use peristalsis_friction::PModel;
use peristalsis_kinematics::{
    Crossings, Harmonics, KinematicsError, SegmentMinimum, StrainHistory, check_admissible,
};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde_json::Value;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// `peristalsis animate`: an animation of a crawler for a scenario file.
#[derive(Debug)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct AnimateArgs {
    /// The TOML scenario, as `peristalsis run` reads it: `command = "gait"`, `"fang"` or
    /// `"simulate"`, the other keys that subcommand's option names
    pub scenario: PathBuf,
    /// Output file: `.svg` (animated SVG) or `.gif` (animated GIF)
    #[cfg_attr(feature = "clap", arg(long, value_name = "FILE"))]
    pub out: PathBuf,
    /// Scale every strain by the positive factor that makes the largest |ε| equal to S
    /// (0 < S < 1) [default: 0.25 for gait and fang, whose amplitude is arbitrary; simulate:
    /// the strains as given]
    #[cfg_attr(
        feature = "clap",
        arg(long, value_name = "S", allow_negative_numbers = true)
    )]
    pub max_strain: Option<f64>,
    /// Number of periods shown
    #[cfg_attr(feature = "clap", arg(long, value_name = "K", default_value_t = 2))]
    pub periods: usize,
    /// Frames per period (≥ 2)
    #[cfg_attr(feature = "clap", arg(long, value_name = "F", default_value_t = 48))]
    pub frames_per_period: usize,
    /// Playback duration of one period, in seconds
    #[cfg_attr(
        feature = "clap",
        arg(
            long,
            value_name = "SECONDS",
            default_value_t = 2.0,
            allow_negative_numbers = true
        )
    )]
    pub seconds_per_period: f64,
}

/// Positions and strains of a discrete crawler sampled over `periods` periods.
///
/// Frame `i` is at `times[i] = i T / F` for `i = 0..K·F` (the state at `K T` is the first
/// frame's shape moved by the displacement; it is not repeated, so a looping animation shows
/// every instant once).
pub struct Frames {
    pub times: Vec<f64>,
    /// N+1 node positions x_0..x_N per frame.
    pub nodes: Vec<Vec<f64>>,
    /// N strains per frame.
    pub strains: Vec<Vec<f64>>,
    pub period: f64,
    pub segment_length: f64,
}

/// Samples the crawler's motion under `history` (no external force) with the nonlinear
/// dynamics of eq. (11): `frames_per_period` frames per period over `periods` periods.
pub fn frames(
    crawler: &Crawler,
    history: &dyn StrainHistory,
    periods: usize,
    frames_per_period: usize,
) -> Result<Frames> {
    if periods == 0 {
        bail!("option --periods: periods = 0 is not allowed: an integer K ≥ 1");
    }
    if frames_per_period < 2 {
        bail!(
            "option --frames-per-period: frames-per-period = {frames_per_period} is not allowed: an integer ≥ 2"
        );
    }
    let n = crawler.segments();
    if history.segments() != n {
        bail!(
            "the strain history has {} segments, the crawler {n}",
            history.segments()
        );
    }
    let opts = SimulationOptions {
        samples_per_period: frames_per_period,
        ..Default::default()
    };
    let traj = simulate(crawler, history, 0.0, periods, &opts).map_err(|e| anyhow!("{e}"))?;
    let count = periods * frames_per_period;
    let l = crawler.length();
    let (mut e, mut r) = (vec![0.0; n], vec![0.0; n]);
    let mut out = Frames {
        times: Vec::with_capacity(count),
        nodes: Vec::with_capacity(count),
        strains: Vec::with_capacity(count),
        period: history.period(),
        segment_length: l,
    };
    for i in 0..count {
        let t = traj.times[i];
        history.eval(t, &mut e, &mut r);
        let mut x = traj.x0[i];
        let mut nodes = Vec::with_capacity(n + 1);
        nodes.push(x);
        for &ej in &e {
            x += l * (1.0 + ej);
            nodes.push(x);
        }
        if nodes.iter().chain(&e).any(|v| !v.is_finite()) {
            bail!("numerical failure: non-finite position or strain at t = {t}");
        }
        out.times.push(t);
        out.nodes.push(nodes);
        out.strains.push(e.clone());
    }
    Ok(out)
}

/// The two output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Svg,
    Gif,
}

fn kind_of(path: &Path) -> Result<Kind> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    match ext.as_deref() {
        Some("svg") => Ok(Kind::Svg),
        Some("gif") => Ok(Kind::Gif),
        Some(other) => bail!(
            "option --out: {} has the extension `.{other}`; allowed: .svg (animated SVG) or .gif (animated GIF)",
            path.display()
        ),
        None => bail!(
            "option --out: {} has no extension; allowed: .svg (animated SVG) or .gif (animated GIF)",
            path.display()
        ),
    }
}

fn check_seconds(s: f64) -> Result<()> {
    if !(s.is_finite() && s > 0.0) {
        bail!(
            "option --seconds-per-period: seconds-per-period = {s} is not allowed: a finite number of seconds > 0"
        );
    }
    Ok(())
}

/// Writes `path` (.svg or .gif by extension) atomically (temporary file in the same directory
/// + rename).
pub fn write(
    frames: &Frames,
    title: &str,
    caption: &str,
    seconds_per_period: f64,
    path: &Path,
) -> Result<()> {
    let kind = kind_of(path)?;
    check_seconds(seconds_per_period)?;
    let per_period = frames
        .times
        .iter()
        .take_while(|&&t| t < frames.period * (1.0 - 1e-12))
        .count();
    if frames.nodes.is_empty() || per_period == 0 {
        bail!("nothing to animate: no frames");
    }
    let n = frames.strains[0].len();
    if n == 0
        || frames.nodes.len() != frames.times.len()
        || frames.strains.len() != frames.times.len()
        || frames.nodes.iter().any(|x| x.len() != n + 1)
        || frames.strains.iter().any(|e| e.len() != n)
    {
        bail!("inconsistent frames: every frame needs N + 1 nodes and N strains");
    }
    crate::plot::fonts();
    let scene = Scene::new(frames, title, caption);
    let frame_seconds = seconds_per_period / per_period as f64;
    let bytes = match kind {
        Kind::Svg => svg(&scene, frames, frame_seconds).into_bytes(),
        Kind::Gif => gif_bytes(&scene, frames, frame_seconds)?,
    };
    write_atomic(path, &bytes)
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| anyhow!("option --out: {} is not a file name", path.display()))?
        .to_string_lossy()
        .into_owned();
    std::fs::create_dir_all(&dir)
        .with_context(|| format!("cannot create output directory {}", dir.display()))?;
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> Result<()> {
        let mut f = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot write to output directory {}", dir.display()))?;
        f.write_all(bytes)
            .and_then(|_| f.sync_all())
            .with_context(|| format!("cannot write {}", tmp.display()))?;
        drop(f);
        std::fs::rename(&tmp, path).with_context(|| format!("cannot create {}", path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

// ---------------------------------------------------------------------------------------------
// Scenarios

/// The default `--max-strain` of the linear-theory gaits (gait, fang).
const DEFAULT_MAX_STRAIN: f64 = 0.25;

fn check_max_strain(s: f64) -> Result<()> {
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
            let friction = friction_of(a.p.0)?;
            let crawler = Crawler::new(a.segments, a.length, friction, 1.0)
                .map_err(|e| peristalsis::wave::explain(e, Some(src)))?;
            let title = format!(
                "Optimal gait: N = {}, p = {}, w = {}{} ({file})",
                a.segments,
                p_text(a.p.0),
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
            let friction = friction_of(a.p.0)?;
            if a.force != 0.0 {
                bail!(
                    "{}: force = {} is not supported: animate shows the force-free motion (set force = 0)",
                    describe(Some(src), "force"),
                    a.force
                );
            }
            let mut history = peristalsis::simulate::history(&a, Some(src))?;
            let crawler = Crawler::new(history.segments(), a.length, friction, a.mu)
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
                p_text(a.p.0)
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

/// What [`run`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    pub path: PathBuf,
    /// `"animated SVG"` or `"animated GIF"`.
    pub kind: &'static str,
    pub frames: usize,
    pub bytes: u64,
    /// How far the left end x0 moved over the frames shown.
    pub moved: f64,
}

/// `peristalsis animate`: reads the scenario, samples the motion and writes the animation.
pub fn run(a: &AnimateArgs) -> Result<Written> {
    let kind = kind_of(&a.out)?;
    if a.periods == 0 {
        bail!("option --periods: periods = 0 is not allowed: an integer K ≥ 1");
    }
    if a.frames_per_period < 2 {
        bail!(
            "option --frames-per-period: frames-per-period = {} is not allowed: an integer ≥ 2",
            a.frames_per_period
        );
    }
    check_seconds(a.seconds_per_period)?;
    if let Some(s) = a.max_strain {
        check_max_strain(s)?;
    }
    let text = std::fs::read_to_string(&a.scenario)
        .map_err(|e| anyhow!("cannot read scenario {}: {e}", a.scenario.display()))?;
    let src = Source {
        path: a.scenario.clone(),
        text,
    };
    let (crawler, history, title, caption) = from_scenario(&src, a.max_strain)?;
    needs(a, crawler.segments())?.check()?;
    let f = frames(&crawler, history.as_ref(), a.periods, a.frames_per_period)?;
    write(&f, &title, &caption, a.seconds_per_period, &a.out)?;
    let bytes = std::fs::metadata(&a.out).map(|m| m.len()).unwrap_or(0);
    let last = f.nodes.len() - 1;
    Ok(Written {
        path: a.out.clone(),
        kind: match kind {
            Kind::Svg => "animated SVG",
            Kind::Gif => "animated GIF",
        },
        frames: f.times.len(),
        bytes,
        moved: f.nodes[last][0] - f.nodes[0][0],
    })
}

/// The memory of an animation of `n` segments: per frame its nodes and strains, its share of
/// the SVG text (about 56 B per segment and frame for the Figure 7 gait) or of the encoded GIF
/// (about 4 kB a frame), rounded up.
fn needs(a: &AnimateArgs, n: usize) -> Result<peristalsis::limits::Need> {
    let frames = a.periods as f64 * a.frames_per_period as f64;
    let (key, value) = if a.periods >= a.frames_per_period {
        ("periods", a.periods)
    } else {
        ("frames-per-period", a.frames_per_period)
    };
    Ok(peristalsis::limits::Need::new().add(
        format!("option --{key}"),
        format!("{key} = {value}"),
        format!("{frames:e} frames (periods × frames-per-period) of {n} segments"),
        frames * (n as f64 * 150.0 + 20e3),
    ))
}

// ---------------------------------------------------------------------------------------------
// The scene: one description for both renderers

const WIDTH: u32 = 720;
const HEIGHT: u32 = 270;
const PAD: f64 = 16.0;
/// Strain levels of the colour map on each side of 0 (2·HALF + 1 colours).
const HALF: i32 = 110;
/// Greys of the GIF palette (text antialiasing, lines).
const GREYS: usize = 32;

type Rgb = [u8; 3];

fn grey(k: usize) -> Rgb {
    let v = (k as f64 * 255.0 / (GREYS - 1) as f64).round() as u8;
    [v, v, v]
}
const BLACK_K: usize = 0;
const TEXT_DIM: usize = 11;
const OUTLINE: usize = 7;
const GROUND: usize = 5;
const MARKER: usize = 13;
const WHITE_K: usize = GREYS - 1;

/// The project's diverging map on `s ∈ [−1, 1]` (blue contracted, white 0, red extended).
fn diverging(s: f64) -> Rgb {
    let c = crate::plot::diverging(s);
    [c.0, c.1, c.2]
}

fn level_colour(level: i32) -> Rgb {
    diverging(level as f64 / HALF as f64)
}

fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Anchor {
    Left,
    Middle,
    Right,
}

/// A static drawing item, in pixels.
enum Item {
    Line {
        from: (f64, f64),
        to: (f64, f64),
        colour: Rgb,
        dashed: bool,
    },
    Text {
        at: (f64, f64),
        size: f64,
        colour: Rgb,
        anchor: Anchor,
        text: String,
    },
    /// The colour bar of the legend, `−1..1` from left to right.
    Bar { at: (f64, f64), w: f64, h: f64 },
}

/// One segment in one frame, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Seg {
    x: f64,
    w: f64,
    y: f64,
    h: f64,
    level: i32,
}

struct Scene {
    items: Vec<Item>,
    /// `px = x_origin + x_scale · x`.
    x_origin: f64,
    x_scale: f64,
    ground: f64,
    h0: f64,
    range: f64,
    /// The per-frame text (time and displacement): position, size.
    clock: (f64, f64),
    clock_size: f64,
}

/// A round step (1, 2 or 5 × 10^k) not below `raw`.
fn round_step(raw: f64) -> f64 {
    let e = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * e)
        .find(|&s| s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * e)
}

fn text_width(text: &str, size: f64) -> f64 {
    ("sans-serif", size)
        .into_font()
        .box_size(text)
        .map(|(w, _)| w as f64)
        .unwrap_or(0.6 * size * text.chars().count() as f64)
}

/// Greedy word wrap to `width` pixels.
fn wrap(text: &str, size: f64, width: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && text_width(&candidate, size) > width {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

fn signed(x: f64, decimals: usize) -> String {
    let s = format!("{:.decimals$}", x.abs());
    if s.trim_start_matches(['0', '.']).is_empty() {
        s
    } else if x < 0.0 {
        format!("−{s}")
    } else {
        format!("+{s}")
    }
}

impl Scene {
    fn new(frames: &Frames, title: &str, caption: &str) -> Scene {
        let (w, h) = (WIDTH as f64, HEIGHT as f64);
        let n = frames.strains[0].len();
        let mut items = Vec::new();
        // title (shrunk to fit) and caption (wrapped)
        let mut title_size = 17.0;
        while title_size > 11.0 && text_width(title, title_size) > w - 2.0 * PAD + 8.0 {
            title_size -= 1.0;
        }
        items.push(Item::Text {
            at: (PAD - 4.0, 8.0),
            size: title_size,
            colour: grey(BLACK_K),
            anchor: Anchor::Left,
            text: title.to_string(),
        });
        let cap_size = 12.0;
        let mut y = 32.0;
        for line in wrap(caption, cap_size, w - 2.0 * PAD + 8.0)
            .into_iter()
            .take(4)
        {
            items.push(Item::Text {
                at: (PAD - 4.0, y),
                size: cap_size,
                colour: grey(TEXT_DIM),
                anchor: Anchor::Left,
                text: line,
            });
            y += 15.0;
        }
        let label_top = y + 6.0;
        let body_top = label_top + 18.0;
        let ground = h - 62.0;
        // colour range and heights over the whole animation
        let (mut lo_e, mut hi_abs) = (0.0f64, 0.0f64);
        for e in frames.strains.iter().flatten() {
            lo_e = lo_e.min(*e);
            hi_abs = hi_abs.max(e.abs());
        }
        let range = if hi_abs > 0.0 { hi_abs } else { 1.0 };
        let tallest = 1.0 / (1.0 + lo_e).sqrt();
        let h0 = (40.0f64).min((ground - body_top) / tallest).max(4.0);
        // the view: the body over all frames, with a margin
        let (mut x_lo, mut x_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for x in &frames.nodes {
            x_lo = x_lo.min(x[0]);
            x_hi = x_hi.max(x[n]);
        }
        let span = (x_hi - x_lo).max(1e-300);
        let (v_lo, v_hi) = (x_lo - 0.04 * span, x_hi + 0.04 * span);
        let x_scale = (w - 2.0 * PAD) / (v_hi - v_lo);
        let x_origin = PAD - x_scale * v_lo;
        let px = |x: f64| x_origin + x_scale * x;
        // ground and ticks fixed in the world frame
        items.push(Item::Line {
            from: (PAD, ground),
            to: (w - PAD, ground),
            colour: grey(GROUND),
            dashed: false,
        });
        let step = round_step((v_hi - v_lo) / 12.0);
        let decimals = (-step.log10()).ceil().max(0.0) as usize;
        let label_every = [1usize, 2, 5, 10]
            .into_iter()
            .find(|&k| k as f64 * step * x_scale >= 44.0)
            .unwrap_or(10);
        let first = (v_lo / step).ceil() as i64;
        let last = (v_hi / step).floor() as i64;
        for k in first..=last {
            let x = px(k as f64 * step);
            let major = k.rem_euclid(label_every as i64) == 0;
            items.push(Item::Line {
                from: (x, ground),
                to: (x, ground + if major { 7.0 } else { 4.0 }),
                colour: grey(GROUND),
                dashed: false,
            });
            if major {
                let v = k as f64 * step;
                let text = format!("{:.decimals$}", v);
                let text = if text.trim_start_matches(['-', '0', '.']).is_empty() {
                    text.trim_start_matches('-').to_string()
                } else {
                    text.replace('-', "−")
                };
                items.push(Item::Text {
                    at: (x, ground + 10.0),
                    size: 10.0,
                    colour: grey(TEXT_DIM),
                    anchor: Anchor::Middle,
                    text,
                });
            }
        }
        items.push(Item::Text {
            at: (w - PAD + 3.0, ground - 6.0),
            size: 10.0,
            colour: grey(TEXT_DIM),
            anchor: Anchor::Left,
            text: "x".into(),
        });
        // the front end at t = 0: x_N if the body moves right, x_0 if it moves left
        let moved = frames.nodes[frames.nodes.len() - 1][0] - frames.nodes[0][0];
        let (start, which) = if moved >= 0.0 {
            (frames.nodes[0][n], "front (x_N)")
        } else {
            (frames.nodes[0][0], "front (x_0)")
        };
        let mx = px(start);
        items.push(Item::Line {
            from: (mx, label_top + 14.0),
            to: (mx, ground),
            colour: grey(MARKER),
            dashed: true,
        });
        let label = format!("{which} at t = 0");
        let lw = text_width(&label, 11.0);
        let (lx, anchor) = if mx + lw / 2.0 > w - PAD {
            (mx + 3.0, Anchor::Right)
        } else if mx - lw / 2.0 < PAD {
            (mx - 3.0, Anchor::Left)
        } else {
            (mx, Anchor::Middle)
        };
        items.push(Item::Text {
            at: (lx, label_top),
            size: 11.0,
            colour: grey(MARKER),
            anchor,
            text: label,
        });
        // legend
        let (bar_w, bar_h) = (150.0, 10.0);
        let bar_x = w - PAD - bar_w - 8.0;
        let bar_y = h - 34.0;
        items.push(Item::Bar {
            at: (bar_x, bar_y),
            w: bar_w,
            h: bar_h,
        });
        items.push(Item::Text {
            at: (bar_x - 8.0, bar_y - 1.0),
            size: 11.0,
            colour: grey(BLACK_K),
            anchor: Anchor::Right,
            text: "strain ε".into(),
        });
        let digits = if range >= 0.1 {
            2
        } else {
            (2.0 - range.log10().floor()) as usize
        };
        for (s, at) in [(-range, 0.0), (0.0, 0.5), (range, 1.0)] {
            items.push(Item::Text {
                at: (bar_x + at * bar_w, bar_y + bar_h + 3.0),
                size: 10.0,
                colour: grey(TEXT_DIM),
                anchor: Anchor::Middle,
                text: if s == 0.0 {
                    "0".into()
                } else {
                    signed(s, digits)
                },
            });
        }
        Scene {
            items,
            x_origin,
            x_scale,
            ground,
            h0,
            range,
            clock: (PAD - 4.0, h - 36.0),
            clock_size: 14.0,
        }
    }

    fn segments(&self, frames: &Frames, i: usize) -> Vec<Seg> {
        let x = &frames.nodes[i];
        frames.strains[i]
            .iter()
            .enumerate()
            .map(|(j, &e)| {
                let (a, b) = (
                    self.x_origin + self.x_scale * x[j],
                    self.x_origin + self.x_scale * x[j + 1],
                );
                let h = self.h0 / (1.0 + e).max(1e-12).sqrt();
                Seg {
                    x: a,
                    w: b - a,
                    y: self.ground - h,
                    h,
                    level: ((e / self.range) * HALF as f64)
                        .round()
                        .clamp(-HALF as f64, HALF as f64) as i32,
                }
            })
            .collect()
    }

    /// The per-frame texts (time, displacement) and where they start.
    fn clock_text(&self, frames: &Frames, i: usize) -> [((f64, f64), String); 2] {
        let moved = frames.nodes[i][0] - frames.nodes[0][0];
        let scale = frames.segment_length * frames.strains[0].len() as f64;
        let decimals = (3.0 - scale.log10().floor()).clamp(0.0, 12.0) as usize;
        [
            (
                self.clock,
                format!("t/T = {:.2}", frames.times[i] / frames.period),
            ),
            (
                (self.clock.0 + 8.0 * self.clock_size, self.clock.1),
                format!("x0 − x0(0) = {}", signed(moved, decimals)),
            ),
        ]
    }
}

// ---------------------------------------------------------------------------------------------
// SVG

fn f2(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" || s.is_empty() {
        "0".into()
    } else {
        s.to_string()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Ascender minus descender of DejaVu Sans, in em (the bitmap's font scale).
const FONT_HEIGHT_EM: f64 = (1901.0 + 483.0) / 2048.0;

fn svg_text(
    out: &mut String,
    at: (f64, f64),
    size: f64,
    colour: Rgb,
    anchor: Anchor,
    text: &str,
    extra: &str,
) {
    let anchor = match anchor {
        Anchor::Left => "start",
        Anchor::Middle => "middle",
        Anchor::Right => "end",
    };
    // the bitmap's text (plotters + ab_glyph) scales the font to `size` pixels from descender
    // to ascender and puts the baseline `size / 2` below the anchor: the same here
    let _ = write!(
        out,
        "<text x=\"{}\" y=\"{}\" font-size=\"{}\" fill=\"{}\" text-anchor=\"{anchor}\"{extra}>{}",
        f2(at.0),
        f2(at.1 + 0.5 * size),
        f2(size / FONT_HEIGHT_EM),
        hex(colour),
        escape(text)
    );
}

fn svg(scene: &Scene, frames: &Frames, frame_seconds: f64) -> String {
    let count = frames.times.len();
    let dur = format!("{}s", short(&format!("{}", frame_seconds * count as f64)));
    let mut o = String::new();
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{WIDTH}\" height=\"{HEIGHT}\" viewBox=\"0 0 {WIDTH} {HEIGHT}\" font-family=\"sans-serif\" data-frames=\"{count}\" data-period=\"{}\" data-duration=\"{dur}\" data-x-origin=\"{:?}\" data-x-scale=\"{:?}\">",
        frames.period, scene.x_origin, scene.x_scale
    );
    let _ = writeln!(
        o,
        "<rect width=\"{WIDTH}\" height=\"{HEIGHT}\" fill=\"{}\"/>",
        hex(grey(WHITE_K))
    );
    for item in &scene.items {
        match item {
            Item::Line {
                from,
                to,
                colour,
                dashed,
            } => {
                let _ = writeln!(
                    o,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" stroke-width=\"1\"{}/>",
                    f2(from.0),
                    f2(from.1),
                    f2(to.0),
                    f2(to.1),
                    hex(*colour),
                    if *dashed {
                        " stroke-dasharray=\"4 3\""
                    } else {
                        ""
                    }
                );
            }
            Item::Text {
                at,
                size,
                colour,
                anchor,
                text,
            } => {
                svg_text(&mut o, *at, *size, *colour, *anchor, text, "");
                o.push_str("</text>\n");
            }
            Item::Bar { at, w, h } => {
                let _ = writeln!(o, "<defs><linearGradient id=\"strain-map\">");
                for s in [-1.0, -0.5, 0.0, 0.5, 1.0] {
                    let _ = writeln!(
                        o,
                        "<stop offset=\"{}\" stop-color=\"{}\"/>",
                        f2(0.5 * (s + 1.0)),
                        hex(diverging(s))
                    );
                }
                let _ = writeln!(o, "</linearGradient></defs>");
                let _ = writeln!(
                    o,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"url(#strain-map)\" stroke=\"{}\" stroke-width=\"0.5\"/>",
                    f2(at.0),
                    f2(at.1),
                    f2(*w),
                    f2(*h),
                    hex(grey(OUTLINE))
                );
            }
        }
    }
    // the segments: one rectangle each, its attributes animated frame by frame (discrete
    // values without keyTimes: each value holds for an equal share of the duration)
    let segs: Vec<Vec<Seg>> = (0..count).map(|i| scene.segments(frames, i)).collect();
    let n = segs[0].len();
    let anim = |o: &mut String, attr: &str, values: &[String]| {
        if values.iter().all(|v| *v == values[0]) {
            return;
        }
        let _ = writeln!(
            o,
            "<animate attributeName=\"{attr}\" dur=\"{dur}\" repeatCount=\"indefinite\" calcMode=\"discrete\" values=\"{}\"/>",
            values.join(";")
        );
    };
    let _ = writeln!(
        o,
        "<g id=\"body\" stroke=\"{}\" stroke-width=\"1\">",
        hex(grey(OUTLINE))
    );
    for j in 0..n {
        let col =
            |f: &dyn Fn(&Seg) -> String| -> Vec<String> { segs.iter().map(|s| f(&s[j])).collect() };
        let x = col(&|s| f2(s.x));
        let w = col(&|s| f2(s.w));
        let y = col(&|s| f2(s.y));
        let h = col(&|s| f2(s.h));
        let fill = col(&|s| hex(level_colour(s.level)));
        let _ = writeln!(
            o,
            "<rect class=\"segment\" data-segment=\"{}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\">",
            j + 1,
            x[0],
            y[0],
            w[0],
            h[0],
            fill[0]
        );
        anim(&mut o, "x", &x);
        anim(&mut o, "width", &w);
        anim(&mut o, "y", &y);
        anim(&mut o, "height", &h);
        anim(&mut o, "fill", &fill);
        o.push_str("</rect>\n");
    }
    o.push_str("</g>\n");
    // the clock: one text per frame, visible during its frame
    let _ = writeln!(o, "<g id=\"clock\">");
    for i in 0..count {
        let visible = if i == 0 { "visible" } else { "hidden" };
        let c = count as f64;
        let (values, times) = if i == 0 {
            ("visible;hidden".to_string(), format!("0;{}", 1.0 / c))
        } else if i + 1 == count {
            ("hidden;visible".to_string(), format!("0;{}", i as f64 / c))
        } else {
            (
                "hidden;visible;hidden".to_string(),
                format!("0;{};{}", i as f64 / c, (i + 1) as f64 / c),
            )
        };
        let _ = writeln!(
            o,
            "<g visibility=\"{visible}\"><animate attributeName=\"visibility\" dur=\"{dur}\" repeatCount=\"indefinite\" calcMode=\"discrete\" values=\"{values}\" keyTimes=\"{times}\"/>"
        );
        for (at, text) in scene.clock_text(frames, i) {
            svg_text(
                &mut o,
                at,
                scene.clock_size,
                grey(BLACK_K),
                Anchor::Left,
                &text,
                "",
            );
            o.push_str("</text>");
        }
        o.push_str("</g>\n");
    }
    o.push_str("</g>\n</svg>\n");
    o
}

// ---------------------------------------------------------------------------------------------
// GIF

/// The global palette: 0 transparent (never drawn), greys, then the strain levels.
fn palette() -> Vec<Rgb> {
    let mut p = vec![[255, 0, 255]];
    p.extend((0..GREYS).map(grey));
    p.extend((-HALF..=HALF).map(level_colour));
    p
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

fn font(size: f64, colour: Rgb, anchor: Anchor) -> TextStyle<'static> {
    let h = match anchor {
        Anchor::Left => HPos::Left,
        Anchor::Middle => HPos::Center,
        Anchor::Right => HPos::Right,
    };
    ("sans-serif", size)
        .into_font()
        .color(&rgb(colour))
        .pos(Pos::new(h, VPos::Top))
}

fn ipx(v: f64) -> i32 {
    v.round() as i32
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw_err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing the animation: {e:?}")
}

fn draw_static(root: &Area, scene: &Scene) -> Result<()> {
    root.fill(&rgb(grey(WHITE_K))).map_err(draw_err)?;
    for item in &scene.items {
        match item {
            Item::Line {
                from,
                to,
                colour,
                dashed,
            } => {
                let (x0, y0, x1, y1) = (from.0, from.1, to.0, to.1);
                let len = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
                let pieces: Vec<(f64, f64)> = if *dashed {
                    (0..)
                        .map(|k| (7.0 * k as f64, 7.0 * k as f64 + 4.0))
                        .take_while(|p| p.0 < len)
                        .map(|(a, b)| (a / len, (b / len).min(1.0)))
                        .collect()
                } else {
                    vec![(0.0, 1.0)]
                };
                for (a, b) in pieces {
                    let p = |u: f64| (ipx(x0 + u * (x1 - x0)), ipx(y0 + u * (y1 - y0)));
                    root.draw(&PathElement::new(vec![p(a), p(b)], rgb(*colour)))
                        .map_err(draw_err)?;
                }
            }
            Item::Text {
                at,
                size,
                colour,
                anchor,
                text,
            } => {
                root.draw(&Text::new(
                    text.clone(),
                    (ipx(at.0), ipx(at.1)),
                    font(*size, *colour, *anchor),
                ))
                .map_err(draw_err)?;
            }
            Item::Bar { at, w, h } => {
                let (x0, x1) = (ipx(at.0), ipx(at.0 + w));
                let (y0, y1) = (ipx(at.1), ipx(at.1 + h));
                for x in x0..x1 {
                    let s = -1.0 + 2.0 * ((x - x0) as f64 + 0.5) / (x1 - x0) as f64;
                    let level = (s * HALF as f64).round() as i32;
                    root.draw(&Rectangle::new(
                        [(x, y0), (x + 1, y1)],
                        rgb(level_colour(level)).filled(),
                    ))
                    .map_err(draw_err)?;
                }
                root.draw(&Rectangle::new(
                    [(x0, y0), (x1, y1)],
                    rgb(grey(OUTLINE)).stroke_width(1),
                ))
                .map_err(draw_err)?;
            }
        }
    }
    Ok(())
}

fn draw_frame(root: &Area, scene: &Scene, frames: &Frames, i: usize) -> Result<()> {
    for s in scene.segments(frames, i) {
        let corners = [(ipx(s.x), ipx(s.y)), (ipx(s.x + s.w), ipx(scene.ground))];
        root.draw(&Rectangle::new(
            corners,
            rgb(level_colour(s.level)).filled(),
        ))
        .map_err(draw_err)?;
        root.draw(&Rectangle::new(corners, rgb(grey(OUTLINE)).stroke_width(1)))
            .map_err(draw_err)?;
    }
    for (at, text) in scene.clock_text(frames, i) {
        root.draw(&Text::new(
            text,
            (ipx(at.0), ipx(at.1)),
            font(scene.clock_size, grey(BLACK_K), Anchor::Left),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

/// Delays in hundredths of a second, rounded so that the total stays exact; at least 2
/// (viewers slow shorter delays down).
fn delays(count: usize, frame_seconds: f64) -> Vec<u16> {
    let cs = |i: usize| (100.0 * frame_seconds * i as f64).round();
    (0..count)
        .map(|i| (cs(i + 1) - cs(i)).clamp(2.0, u16::MAX as f64) as u16)
        .collect()
}

fn gif_bytes(scene: &Scene, frames: &Frames, frame_seconds: f64) -> Result<Vec<u8>> {
    let (w, h) = (WIDTH as usize, HEIGHT as usize);
    if frame_seconds < 0.02 {
        eprintln!(
            "warning: GIF frames last at least 0.02 s (requested {frame_seconds:.4} s per frame); the GIF plays slower than --seconds-per-period asks"
        );
    }
    let pal = palette();
    let flat: Vec<u8> = pal.iter().flatten().copied().collect();
    let mut cache: HashMap<Rgb, u8> = HashMap::new();
    for (i, c) in pal.iter().enumerate().skip(1) {
        cache.entry(*c).or_insert(i as u8);
    }
    let mut index_of = |c: Rgb| -> u8 {
        *cache.entry(c).or_insert_with(|| {
            let d = |p: &Rgb| -> i32 {
                (0..3)
                    .map(|k| (p[k] as i32 - c[k] as i32).pow(2))
                    .sum::<i32>()
            };
            (1..pal.len()).min_by_key(|&i| d(&pal[i])).unwrap_or(1) as u8
        })
    };
    let mut base = vec![0u8; w * h * 3];
    {
        let root = BitMapBackend::with_buffer(&mut base, (WIDTH, HEIGHT)).into_drawing_area();
        draw_static(&root, scene)?;
        root.present().map_err(draw_err)?;
    }
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, WIDTH as u16, HEIGHT as u16, &flat)
            .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
        let delay = delays(frames.times.len(), frame_seconds);
        // the previous frame's pixels (RGB) and palette indices
        let mut prev: Option<(Vec<u8>, Vec<u8>)> = None;
        let mut buf = base.clone();
        for i in 0..frames.times.len() {
            buf.copy_from_slice(&base);
            {
                let root =
                    BitMapBackend::with_buffer(&mut buf, (WIDTH, HEIGHT)).into_drawing_area();
                draw_frame(&root, scene, frames, i)?;
                root.present().map_err(draw_err)?;
            }
            // after the first frame only the changed pixels (the rest transparent, kept); only
            // those are looked up in the palette
            let (idx, pixels) = match &prev {
                None => {
                    let idx: Vec<u8> = buf
                        .chunks_exact(3)
                        .map(|p| index_of([p[0], p[1], p[2]]))
                        .collect();
                    (idx.clone(), idx)
                }
                Some((prev_rgb, prev_idx)) => {
                    let mut idx = prev_idx.clone();
                    let mut pixels = vec![0u8; idx.len()];
                    for (k, (p, q)) in buf
                        .chunks_exact(3)
                        .zip(prev_rgb.chunks_exact(3))
                        .enumerate()
                    {
                        if p != q {
                            let c = index_of([p[0], p[1], p[2]]);
                            if c != prev_idx[k] {
                                pixels[k] = c;
                            }
                            idx[k] = c;
                        }
                    }
                    (idx, pixels)
                }
            };
            let frame = gif::Frame {
                width: WIDTH as u16,
                height: HEIGHT as u16,
                delay: delay[i],
                dispose: gif::DisposalMethod::Keep,
                transparent: Some(0),
                buffer: std::borrow::Cow::Owned(pixels),
                ..Default::default()
            };
            enc.write_frame(&frame)
                .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
            prev = Some((buf.clone(), idx));
        }
        enc.into_inner()
            .map_err(|e| anyhow!("encoding the GIF: {e}"))?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where strain level `level` sits in [`palette`].
    fn level_index(level: i32) -> u8 {
        (1 + GREYS as i32 + HALF + level) as u8
    }

    #[test]
    fn colour_map_is_diverging_and_symmetric_in_shape() {
        assert_eq!(diverging(0.0), [255, 255, 255]);
        let (b, r) = (diverging(-1.0), diverging(1.0));
        assert!(b[2] > b[0], "contracted is blue: {b:?}");
        assert!(r[0] > r[2], "extended is red: {r:?}");
        assert_eq!(palette().len(), 1 + GREYS + (2 * HALF + 1) as usize);
        assert!(palette().len() <= 256);
        assert_eq!(palette()[level_index(0) as usize], [255, 255, 255]);
        assert_eq!(palette()[level_index(-HALF) as usize], b);
    }

    #[test]
    fn delays_keep_the_total() {
        let d = delays(48, 2.0 / 48.0);
        assert_eq!(d.iter().map(|&x| x as u32).sum::<u32>(), 200);
        assert!(d.iter().all(|&x| x == 4 || x == 5));
    }

    #[test]
    fn round_steps() {
        assert_eq!(round_step(1.3), 2.0);
        assert_eq!(round_step(0.3), 0.5);
        assert_eq!(round_step(5.0), 5.0);
        assert!((round_step(0.07) - 0.1).abs() < 1e-15);
    }

    #[test]
    fn extensions() {
        assert_eq!(kind_of(Path::new("a/b.SVG")).unwrap(), Kind::Svg);
        assert_eq!(kind_of(Path::new("b.gif")).unwrap(), Kind::Gif);
        let e = kind_of(Path::new("b.png")).unwrap_err().to_string();
        assert!(
            e.contains("--out") && e.contains(".svg") && e.contains(".gif"),
            "{e}"
        );
        assert!(kind_of(Path::new("b")).is_err());
    }
}
