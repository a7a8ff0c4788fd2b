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
//!
//! Files: this one holds the command (its options, the sampled [`Frames`], [`write()`] and
//! [`run`]); `scenario` turns a gait, fang or simulate scenario into the history to animate
//! ([`from_scenario`]); `scene` lays out the picture both formats draw (geometry, colours,
//! text); `svg` and `raster` render it as an animated SVG and as a GIF.

mod raster;
mod scenario;
mod scene;
mod svg;

pub use scenario::from_scenario;

use anyhow::{Context, Result, anyhow, bail};
use peristalsis::scenario::Source;
use peristalsis_dynamics::{Crawler, SimulationOptions, simulate};
use peristalsis_kinematics::StrainHistory;
use raster::gif_bytes;
use scenario::check_max_strain;
use scene::Scene;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use svg::svg;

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

#[cfg(test)]
mod tests {
    use super::*;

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
