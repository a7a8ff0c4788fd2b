//! What the command line shows: a result on stdout (JSON, CSV or a table for people) with its
//! `--out` files, the progress bars of `sweep` and `reproduce`, and their closing lines.

use anyhow::Result;
use clap::Args;
use peristalsis::args::Format;
use peristalsis::output::{Computed, summary_json, table_text, write_out};
use peristalsis::sweep::{self, Finished, Merged, RunOptions, Shard};
use peristalsis_figures::{plot, reproduce};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// Whether `e` comes from writing to a closed pipe (`peristalsis … | head -1`): the command
/// then ends quietly with status 0, as `head` asked for no more.
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// Prints the result in the requested format (`table`: the key numbers with their meaning and
/// units, the library's [`table_text`]) and writes `--out` files: `summary.json` and each named
/// table (the first one is what `--format csv` prints). Warnings go to stderr.
pub fn emit(format: Format, c: &Computed, out: Option<&Path>, quiet: bool) -> Result<()> {
    let json = summary_json(&c.summary)?;
    if let Some(dir) = out {
        write_out(dir, c)?;
    }
    for w in c.warnings.iter().filter(|_| !quiet) {
        let _ = writeln!(std::io::stderr(), "warning: {w}");
    }
    let mut lock = std::io::stdout().lock();
    match format {
        Format::Json => lock.write_all(json.as_bytes())?,
        Format::Csv => {
            let csv = c.tables.first().map(|t| t.1.to_csv()).unwrap_or_default();
            lock.write_all(csv.as_bytes())?
        }
        Format::Table => lock.write_all(table_text(&c.summary).as_bytes())?,
    }
    Ok(())
}

/// `peristalsis sweep`: run a computation over a grid.
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// The TOML sweep file (`command`, fixed options, `[grid]`, optional `[sweep]`)
    pub file: PathBuf,
    /// Output directory: sweep.csv, manifest.json, checkpoint.jsonl, heatmap.svg/.png for a
    /// 2D grid [default: out/<file stem>]
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Finish an interrupted sweep in --out (refused if that directory holds another sweep)
    #[arg(long)]
    pub resume: bool,
    /// Run the points whose index is K modulo M (0 ≤ K < M), for M machines sharing a sweep
    #[arg(long, value_name = "K/M")]
    pub shard: Option<Shard>,
    /// Worker threads [default: one per core]
    #[arg(long)]
    pub threads: Option<usize>,
}

/// `peristalsis merge`: join the shard directories of one sweep.
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// The shard directories (each written by `sweep --shard K/M`)
    #[arg(required = true, num_args = 1..)]
    pub dirs: Vec<PathBuf>,
    /// Directory for the merged sweep.csv (and heatmap) [default: the CSV on stdout]
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// A progress bar on stderr when it is a terminal, hidden otherwise.
struct Bar(indicatif::ProgressBar);

impl Bar {
    fn new(template: &str, quiet: bool) -> Self {
        let b = if std::io::stderr().is_terminal() && !quiet {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(template)
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b
        } else {
            indicatif::ProgressBar::hidden()
        };
        Bar(b)
    }
}

impl sweep::Progress for Bar {
    fn start(&self, total: usize) {
        self.0.set_length(total as u64);
    }
    fn point_done(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

impl reproduce::Progress for Bar {
    fn start(&self, total: usize) {
        self.0.set_length(total as u64);
    }
    fn step(&self, name: &str) {
        self.0.set_message(name.to_string());
    }
    fn done(&self, name: &str, passed: usize, claims: usize, seconds: f64) {
        self.0.println(format!(
            "{name}: {passed} of {claims} claims passed ({seconds:.1} s)"
        ));
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// The closing lines of a sweep: what was written; the heatmap drawn into the directory.
fn finished(f: Finished, quiet: bool) -> Result<()> {
    let mut lines = vec![format!("{} points -> {}", f.points, f.csv.display())];
    if let Some(map) = &f.heatmap {
        for p in plot::write_heatmap(map, &f.dir, "heatmap")? {
            lines.push(format!("heatmap -> {}", p.display()));
        }
    }
    if let Some(column) = f.heatmap_missing.as_ref().filter(|_| !quiet) {
        let _ = writeln!(
            std::io::stderr(),
            "warning: no point has a numeric column `{column}`; no heatmap (set [sweep] heatmap to one of the CSV's columns)"
        );
    }
    let mut out = std::io::stdout().lock();
    let written = lines.iter().try_for_each(|l| writeln!(out, "{l}"));
    // the CSV is written; the status says that it holds failures (exit status 3)
    f.into_result()?;
    written?;
    Ok(())
}

pub fn sweep(a: SweepArgs, quiet: bool) -> Result<()> {
    let bar = Bar::new(
        "sweep [{bar:40}] {pos}/{len} points, {elapsed} elapsed, eta {eta}",
        quiet,
    );
    let o = RunOptions {
        out: a.out,
        resume: a.resume,
        shard: a.shard,
        threads: a.threads,
    };
    finished(sweep::run(&a.file, &o, &bar)?, quiet)
}

pub fn merge(a: MergeArgs, quiet: bool) -> Result<()> {
    match sweep::merge(&a.dirs, a.out.as_deref())? {
        Merged::Csv(csv) => {
            std::io::stdout().lock().write_all(csv.as_bytes())?;
            Ok(())
        }
        Merged::Written(f) => finished(*f, quiet),
    }
}

pub fn reproduce(a: reproduce::ReproduceArgs, quiet: bool) -> Result<()> {
    let bar = Bar::new("reproduce [{bar:30}] {pos}/{len} {msg} ({elapsed})", quiet);
    let report = reproduce::run(&a, &bar)?;
    let mut out = std::io::stdout().lock();
    for s in &report.sections {
        writeln!(out, "{}", s.title)?;
        for c in &s.claims {
            writeln!(
                out,
                "  [{}] {} — {}",
                if c.passed { "pass" } else { "FAIL" },
                c.text,
                c.detail
            )?;
        }
    }
    let failed = report.failed();
    let total: usize = report.sections.iter().map(|s| s.claims.len()).sum();
    writeln!(
        out,
        "{} of {total} claims passed; report -> {}",
        total - failed.len(),
        report.html.display()
    )?;
    if !quiet {
        let _ = writeln!(
            std::io::stderr(),
            "reproduce: {} figures in {:.1} s",
            report.sections.len(),
            report.seconds
        );
    }
    if !failed.is_empty() {
        anyhow::bail!(
            "{} claim(s) failed (shown as FAILED in the report): {}",
            failed.len(),
            failed.join("; ")
        );
    }
    Ok(())
}
