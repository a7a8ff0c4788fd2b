//! `peristalsis reproduce`: every figure of the paper from the scenarios shipped in `configs/`
//! (embedded in the binary, so the command needs no files), each as CSV + SVG + PNG, two
//! animations, and `report.html` / `report.json`: each figure beside the paper's claim it
//! illustrates, the key numbers and a pass/fail check of each claim.
//!
//! The figures are computed by the same code paths as the subcommands (`wave::compute`,
//! `gait::compute`, the sweep engine, …), so a number in the report is what
//! `peristalsis run configs/…` prints. A failed claim is reported as failed and makes the
//! command exit non-zero after every file has been written.
//!
//! Files: this one holds the command (its options, the embedded scenarios, the report's
//! [`Section`] and [`Claim`], the helpers every figure uses, the figure list and [`run`]);
//! each figure is made by its own file: `friction_law` (Figure 2), `waves` (Figures 4 and 5),
//! `gaits` (Figures 6, 7 and 9), `wavenumber` (Figure 10), `fang` (Figure 11),
//! `long_crawler` (long crawlers, issue 7), `large_deformation` (problem 29 and loads),
//! `hetero` (heterogeneous bodies, issue 20) and `animations`; `report` writes `report.html` and `report.json`.

mod animations;
mod fang;
mod friction_law;
mod gaits;
mod hetero;
mod large_deformation;
mod long_crawler;
mod report;
mod wavenumber;
mod waves;

use animations::animations;
use anyhow::{Context, Result, anyhow, bail};
use fang::fig11;
use friction_law::fig2;
use gaits::{fig6, fig7, fig9};
use long_crawler::long_crawler;
use peristalsis::output::{fmt_num, write_atomic};
use peristalsis::scenario::Source;
use report::{report_html, report_json};
use serde_json::{Map, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use wavenumber::fig10;
use waves::{fig4, fig5};

#[derive(Debug)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct ReproduceArgs {
    /// Output directory (created if missing; files of other names in it are left alone)
    #[cfg_attr(feature = "clap", arg(long, default_value = "out"))]
    pub out: PathBuf,
    /// Worker threads (default: all cores); the files are the same bytes for any count
    #[cfg_attr(feature = "clap", arg(long))]
    pub threads: Option<usize>,
    /// Only these figures (comma-separated ids: fig2, fig4, fig5, fig6, fig7, fig9, fig10,
    /// fig11, long, optimize, hetero, animations); the report then covers just them
    #[cfg_attr(feature = "clap", arg(long, value_delimiter = ','))]
    pub only: Vec<String>,
}

/// The scenarios the figures are made from: the files of `configs/`, embedded at build time.
macro_rules! embedded {
    ($path:literal) => {
        ($path, include_str!(concat!("../../../../", $path)))
    };
}

const FIG4: [(&str, &str); 5] = [
    embedded!("configs/fig4/smooth_p0.toml"),
    embedded!("configs/fig4/smooth_p0.5.toml"),
    embedded!("configs/fig4/smooth_p2.toml"),
    embedded!("configs/fig4/smooth_p10.toml"),
    embedded!("configs/fig4/smooth_pinf.toml"),
];
const FIG5: [(&str, &str); 5] = [
    embedded!("configs/fig5/square_p0.toml"),
    embedded!("configs/fig5/square_p0.5.toml"),
    embedded!("configs/fig5/square_p2.toml"),
    embedded!("configs/fig5/square_p10.toml"),
    embedded!("configs/fig5/square_pinf.toml"),
];
const FIG6: (&str, &str) = embedded!("configs/fig6_gait_n15.toml");
const FIG7: (&str, &str) = embedded!("configs/fig7_gait_n25.toml");
const FIG9_FINITE: (&str, &str) = embedded!("configs/fig9_finite.toml");
const FIG9_PERIODIC: (&str, &str) = embedded!("configs/fig9_periodic.toml");
const FIG10: (&str, &str) = embedded!("configs/fig10_wavenumber_map.toml");
const FIG11: (&str, &str) = embedded!("configs/fig11_fang.toml");
const LONG: (&str, &str) = embedded!("configs/long_crawler.toml");
const FANG_GAIT: (&str, &str) = embedded!("configs/fang_n25.toml");

fn source((path, text): (&str, &str)) -> Source {
    Source {
        path: PathBuf::from(path),
        text: text.to_string(),
    }
}

/// One checked statement of the paper.
pub struct Claim {
    pub text: String,
    pub passed: bool,
    /// The numbers the verdict rests on.
    pub detail: String,
}

pub(crate) fn claim(text: impl Into<String>, passed: bool, detail: impl Into<String>) -> Claim {
    Claim {
        text: text.into(),
        passed,
        detail: detail.into(),
    }
}

/// One figure of the report.
pub struct Section {
    pub id: &'static str,
    pub title: String,
    /// What the paper says the figure shows (paraphrased, with equation numbers).
    pub paper: &'static str,
    pub scenarios: Vec<String>,
    /// File names inside the output directory; the first `.svg` is shown.
    pub files: Vec<String>,
    pub numbers: Vec<(String, Value)>,
    pub claims: Vec<Claim>,
}

impl Section {
    pub(crate) fn new(id: &'static str, title: &str, paper: &'static str) -> Self {
        Self {
            id,
            title: title.to_string(),
            paper,
            scenarios: vec![],
            files: vec![],
            numbers: vec![],
            claims: vec![],
        }
    }
    pub(crate) fn number(&mut self, name: impl Into<String>, v: impl Into<Value>) {
        self.numbers.push((name.into(), v.into()));
    }
    pub(crate) fn wrote(&mut self, dir: &Path, paths: Vec<PathBuf>) {
        for p in paths {
            let name = p
                .strip_prefix(dir)
                .map(|q| q.display().to_string())
                .unwrap_or_else(|_| p.display().to_string());
            self.files.push(name);
        }
    }
}

/// A CSV with named columns (shortest round-trip numbers).
pub(crate) fn csv(header: &[String], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|x| fmt_num(*x)).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

pub(crate) fn write_csv(dir: &Path, sec: &mut Section, name: &str, text: &str) -> Result<()> {
    write_atomic(dir, name, text)?;
    sec.files.push(name.to_string());
    Ok(())
}

fn num(summary: &Map<String, Value>, key: &str) -> Result<f64> {
    summary
        .get(key)
        .and_then(Value::as_f64)
        .ok_or_else(|| anyhow!("internal: summary has no number `{key}`"))
}

fn array(summary: &Map<String, Value>, key: &str) -> Result<Vec<f64>> {
    summary
        .get(key)
        .and_then(Value::as_array)
        .map(|a| a.iter().filter_map(Value::as_f64).collect())
        .ok_or_else(|| anyhow!("internal: summary has no array `{key}`"))
}

fn p_label(p: f64) -> String {
    if p.is_infinite() {
        "p = ∞".into()
    } else {
        format!("p = {}", short_num(p))
    }
}

fn short_num(x: f64) -> String {
    crate::plot::short(&format!("{x}"))
}

fn sci(x: f64) -> String {
    format!("{x:.3e}")
}

/// The number in column `k` of a sweep row (`what` names the sweep in the error).
fn cell(r: &BTreeMap<String, String>, k: &str, what: &str) -> Result<f64> {
    r.get(k)
        .and_then(|v| v.parse::<f64>().ok())
        .ok_or_else(|| anyhow!("internal: {what} row without a number `{k}`"))
}

type Step = fn(&Path) -> Result<Section>;

/// `(id, progress text, step)`, in report order.
const STEPS: [(&str, &str, Step); 12] = [
    ("fig2", "Figure 2 (friction law)", fig2),
    ("fig4", "Figure 4 (smooth wave)", fig4),
    ("fig5", "Figure 5 (square wave)", fig5),
    ("fig6", "Figure 6 (optimal gait, N = 15)", fig6),
    ("fig7", "Figure 7 (strain field, N = 25)", fig7),
    ("fig9", "Figure 9 (finite vs periodic)", fig9),
    ("fig10", "Figure 10 (wavenumber map)", fig10),
    ("fig11", "Figure 11 (Fang et al.)", fig11),
    ("long", "long crawlers (N up to 2^20)", long_crawler),
    (
        "optimize",
        "large deformations and loads",
        large_deformation::section,
    ),
    (
        "hetero",
        "heterogeneous bodies (beyond the paper)",
        hetero::section,
    ),
    ("animations", "animations", animations),
];

/// Progress of `reproduce`, one report per figure.
pub trait Progress {
    /// `total` figures are about to be made.
    fn start(&self, _total: usize) {}
    /// The figure `name` is being made.
    fn step(&self, _name: &str) {}
    /// The figure `name` is done: `passed` of `claims` claims passed in `seconds`.
    fn done(&self, _name: &str, _passed: usize, _claims: usize, _seconds: f64) {}
    /// Every figure is done.
    fn finish(&self) {}
}

/// No progress reports.
pub struct Silent;
impl Progress for Silent {}

/// What `reproduce` made: the sections (figures and their claims) and where the report is.
pub struct Report {
    pub sections: Vec<Section>,
    /// `report.html` in the output directory (`report.json` beside it).
    pub html: PathBuf,
    pub seconds: f64,
}

impl Report {
    /// The claims that failed, as `section: claim`.
    pub fn failed(&self) -> Vec<String> {
        self.sections
            .iter()
            .flat_map(|s| {
                s.claims
                    .iter()
                    .filter(|c| !c.passed)
                    .map(move |c| format!("{}: {}", s.id, c.text))
            })
            .collect()
    }
}

/// Regenerates the figures `a.only` (all when empty) into `a.out`, checks each claim, and
/// writes `report.html` and `report.json`. A failed claim is in the report, not an error.
pub fn run(a: &ReproduceArgs, progress: &dyn Progress) -> Result<Report> {
    let threads = match a.threads {
        Some(0) => bail!("option --threads: 0 is not allowed: at least 1 thread"),
        Some(t) => t,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let ids: Vec<&str> = STEPS.iter().map(|s| s.0).collect();
    for o in &a.only {
        if !ids.contains(&o.as_str()) {
            bail!(
                "option --only: unknown figure `{o}`; allowed: {}",
                ids.join(", ")
            );
        }
    }
    let steps: Vec<&(&str, &str, Step)> = STEPS
        .iter()
        .filter(|s| a.only.is_empty() || a.only.iter().any(|o| o == s.0))
        .collect();
    let dir = a.out.clone();
    std::fs::create_dir_all(&dir).with_context(|| {
        format!(
            "option --out: cannot create output directory {}",
            dir.display()
        )
    })?;
    // probe writability before minutes of work
    write_atomic(&dir, ".peristalsis-write-test", "")
        .with_context(|| format!("option --out: {} is not writable", dir.display()))?;
    let _ = std::fs::remove_file(dir.join(".peristalsis-write-test"));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow!("cannot start {threads} threads: {e}"))?;
    progress.start(steps.len());
    let start = std::time::Instant::now();
    let mut sections = Vec::new();
    for &&(_, name, step) in &steps {
        progress.step(name);
        let t0 = std::time::Instant::now();
        let sec = pool
            .install(|| step(&dir))
            .with_context(|| format!("reproducing {name}"))?;
        progress.done(
            name,
            sec.claims.iter().filter(|c| c.passed).count(),
            sec.claims.len(),
            t0.elapsed().as_secs_f64(),
        );
        sections.push(sec);
    }
    progress.finish();
    write_atomic(&dir, "report.html", &report_html(&sections))?;
    let json = report_json(&sections);
    peristalsis::output::check_finite(&json, "report")?;
    write_atomic(
        &dir,
        "report.json",
        &(serde_json::to_string_pretty(&json)? + "\n"),
    )?;
    Ok(Report {
        sections,
        html: dir.join("report.html"),
        seconds: start.elapsed().as_secs_f64(),
    })
}
