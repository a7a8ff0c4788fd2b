//! `peristalsis`: the command-line front end of the peristalsis toolkit.
//!
//! A thin binary over the `peristalsis` library and `peristalsis-figures` (ripgrep's layout):
//! clap parses the command line into the library's typed scenarios; this crate owns the
//! terminal (progress bars, the table printed for people), stdout and the exit status. No
//! physics and no computation lives here.

mod print;
mod progress;

use anyhow::Result;
use clap::{Parser, Subcommand};
use peristalsis::args::{
    FangArgs, Format, GaitArgs, LoadCurveArgs, OptimizeArgs, RunArgs, SimulateArgs, WaveArgs,
};
use peristalsis::scenario::{Scenario, Source};
use peristalsis_figures::{animate, reproduce};
use std::io::Write;
use std::process::ExitCode;

/// Locomotion of crawling, earthworm-like robots under the p-friction law
/// (Agostinelli, Alouges & DeSimone 2018).
#[derive(Debug, Parser)]
#[command(name = "peristalsis", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    /// No progress bars, spinners or warnings on stderr (errors are still printed)
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Continuous crawler driven by a travelling strain wave (paper section 2.1, eq. 5; 3.1)
    #[command(
        after_help = "Example: peristalsis wave --shape smooth --amplitude 0.6 --speed 1.5 --length 1 --p 2 --t-end 4\nUnits: lengths in the unit of --length, times in the unit of --t-end, speeds in length/time; strains dimensionless"
    )]
    Wave(WaveArgs),
    /// N-segment crawler driven by a strain history (paper section 2.2, eqs. 11-12)
    #[command(
        after_help = "Example: peristalsis simulate --segments 50 --length 1 --p 100 --amplitude 0.3 --phase-step 0.6283185307179586 --period 1 --periods 50\nUnits: lengths in the unit of --length (one segment), times in the unit of --period, phases in radians, forces in the unit of mu * length^2 / time"
    )]
    Simulate(SimulateArgs),
    /// Optimal gait in the small-deformation regime (paper sections 2.2 and 3.2, eqs. 20-25)
    #[command(
        after_help = "Example: peristalsis gait --segments 15 --length 1 --p 100 --w 1 --format json\nUnits: lengths in the unit of --length, times in the unit of --period, phases in radians; strains dimensionless"
    )]
    Gait(GaitArgs),
    /// Fang et al. (2015) harmonic gaits: optimal phases (multi-start) against the eigen gait
    /// at the same cost (paper section 4.1, eqs. 43-49, Figure 11)
    #[command(
        after_help = "Example: peristalsis fang --segments 50 --length 1 --p 100 --amplitude 0.0009765625 --period 1\nUnits: lengths in the unit of --length, times in the unit of --period, phases in radians; speeds in length/time"
    )]
    Fang(FangArgs),
    /// Optimal gait at large deformations (problem 29): K harmonics per segment, exact cost
    /// (28), admissibility margin, optional load; against the eigen gait at the same cost
    #[command(
        after_help = "Example: peristalsis run configs/optimize_n10.toml --format json\nUnits: lengths in the unit of --length, times in the unit of --period, forces in the unit of mu * length^2 / time"
    )]
    Optimize(OptimizeArgs),
    /// Displacement per period against a constant external force, and the stall force, of a
    /// gait (IPD peristalsis, a strain log, or Fourier coefficients from `optimize`)
    #[command(
        after_help = "Example: peristalsis run configs/load_curve.toml\nUnits: lengths in the unit of --length, times in the unit of --period, forces in the unit of mu * length^2 / time"
    )]
    LoadCurve(LoadCurveArgs),
    /// Run a TOML scenario file (`command` = wave, simulate, gait, fang, optimize or
    /// load-curve; the other keys are that command's option names)
    #[command(
        after_help = "Example: peristalsis run configs/fig6_gait_n15.toml --format json\nUnits: those of the command the scenario names"
    )]
    Run(RunArgs),
    /// Run a computation over a grid of its numeric options (TOML sweep file with [grid]):
    /// parallel, checkpointed, resumable, shardable; CSV in grid order, heatmap for 2D grids
    #[command(
        after_help = "Example: peristalsis sweep configs/fig10_wavenumber_map.toml --out out/fig10\nUnits: those of the swept command"
    )]
    Sweep(print::SweepArgs),
    /// Join the shard directories of one sweep into the CSV a single run writes
    #[command(after_help = "Example: peristalsis merge out/s0 out/s1 --out out/all")]
    Merge(print::MergeArgs),
    /// Animate a crawler (segments coloured by strain, the body moving) for a gait, fang or
    /// simulate scenario: animated SVG or GIF
    #[command(
        after_help = "Example: peristalsis animate configs/fig7_gait_n25.toml --out fig7.gif\nUnits: seconds of playback per period of the gait (--seconds-per-period)"
    )]
    Animate(animate::AnimateArgs),
    /// Regenerate every figure of the paper (CSV, SVG, PNG), two animations and report.html
    /// with each claim of the paper checked, from the embedded configs/ scenarios
    #[command(after_help = "Example: peristalsis reproduce --out out")]
    Reproduce(reproduce::ReproduceArgs),
    /// Print the JSON Schema of a command's JSON result (`--format json`, summary.json): every
    /// field with its type, meaning and unit (`x-unit`)
    #[command(
        after_help = "Example: peristalsis schema gait > gait.schema.json\nThe same files are docs/schema/COMMAND.json; docs/outputs.md lists the fields as a table"
    )]
    Schema {
        /// The command whose result is described
        #[arg(value_parser = clap::builder::PossibleValuesParser::new(peristalsis::scenario::COMMANDS))]
        command: String,
    },
    /// Serve the web explorer on this machine: one page (controls, plots, the crawler animated)
    /// and a JSON API, `POST /api/run` with a scenario's TOML keys as JSON; assets embedded,
    /// nothing loaded from the network; Ctrl-C stops it
    #[command(after_help = SERVE_HELP)]
    Serve(peristalsis_serve::ServeArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell) to stdout
    #[command(
        after_help = "Example: peristalsis completions bash > ~/.local/share/bash-completion/completions/peristalsis"
    )]
    Completions {
        /// The shell
        shell: clap_complete::Shell,
    },
}

/// The exit statuses, as `--help` states them (README "Exit status").
const EXIT_CODES: &str = "Exit status: 0 success (also when stdout is closed early, e.g. by `| head`); \
1 error (bad input, a refused limit, a numerical failure, a failed `reproduce` claim); \
2 command-line usage error; 3 a sweep in which some points failed (its CSV is written, \
failed points in the `error` column).";

/// `serve --help`: the API's statuses and interactive caps (`peristalsis_serve::api::CAPS`).
const SERVE_HELP: &str = "Example: peristalsis serve --port 8080   (then open http://127.0.0.1:8080/?command=gait&segments=15&length=1&p=100&w=1)
API: POST /api/run with {\"command\": \"gait\", \"segments\": 15, \"length\": 1, \"p\": 100, \"w\": 1} answers what `peristalsis run` prints as JSON (\"format\": \"csv\" or \"table\" for those). 400 {\"error\", \"option\"}: bad JSON or a scenario `run` refuses, and keys naming files (gait-csv, coefficients-json, out); 413: a body over 1 MiB; 422 {\"error\", \"option\", \"cap\"}: above an interactive cap; 503: past the time limit (--timeout).
Interactive caps: gait segments <= 1000000 (dense solver <= 1000), band <= 16, segments*field-samples <= 1000000 (format csv); simulate segments <= 10000, periods*samples-per-period <= 1000000 (format csv); wave samples <= 10000; fang segments <= 200, starts <= 100; optimize segments*harmonics <= 160; load-curve points <= 1000, segments <= 10000 (GET /api/caps lists them).";

/// mimalloc: it keeps freed pages for the next vectors, where the system allocator returns
/// them to the kernel and a structured solve at N = 10⁶ spends ~20 % of its time faulting in
/// and zeroing fresh ones (sweeps, `reproduce`; `benches/README.md`).
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Computes a scenario and shows it (stdout in its format, `--out` files, warnings).
fn show(scenario: Scenario, src: Option<&Source>, quiet: bool) -> Result<()> {
    let (format, out) = match &scenario {
        Scenario::Wave(a) => (a.format, &a.out),
        Scenario::Simulate(a) => (a.format, &a.out),
        Scenario::Gait(a) => (a.format, &a.out),
        Scenario::Fang(a) => (a.format, &a.out),
        Scenario::Optimize(a) => (a.format, &a.out),
        Scenario::LoadCurve(a) => (a.format, &a.out),
    };
    // the tables only when they are printed or written: a simulate summary is O(1) in the
    // periods, a gait's tables are O(N) rows
    let tables = out.is_some() || format == Format::Csv;
    let busy = (!quiet)
        .then(|| progress::Busy::start(format!("peristalsis {}: computing", scenario.name())));
    let computed = scenario.compute(src, tables)?;
    drop(busy);
    print::emit(format, &computed, out.as_deref(), quiet)
}

fn run() -> Result<()> {
    let cli = Cli::parse();
    let quiet = cli.quiet;
    // single-threaded dense linear algebra: the same input gives the same bytes on any machine
    faer::set_global_parallelism(faer::Par::Seq);
    match cli.command {
        Command::Wave(a) => show(Scenario::Wave(a), None, quiet),
        Command::Simulate(a) => show(Scenario::Simulate(a), None, quiet),
        Command::Gait(a) => show(Scenario::Gait(a), None, quiet),
        Command::Fang(a) => show(Scenario::Fang(a), None, quiet),
        Command::Optimize(a) => show(Scenario::Optimize(a), None, quiet),
        Command::LoadCurve(a) => show(Scenario::LoadCurve(a), None, quiet),
        Command::Run(r) => {
            let src = Source::read(&r.file)?;
            let mut scenario = Scenario::parse(&src)?;
            let (format, out) = scenario.outputs();
            if let Some(f) = r.format {
                *format = f;
            }
            if r.out.is_some() {
                *out = r.out;
            }
            show(scenario, Some(&src), quiet)
        }
        Command::Sweep(a) => print::sweep(a, quiet),
        Command::Merge(a) => print::merge(a, quiet),
        Command::Animate(a) => {
            let busy =
                (!quiet).then(|| progress::Busy::start("peristalsis animate: computing".into()));
            let w = animate::run(&a)?;
            drop(busy);
            writeln!(
                std::io::stdout(),
                "wrote {} ({}, {} frames, {} bytes); x0 moved {} over the frames shown",
                w.path.display(),
                w.kind,
                w.frames,
                w.bytes,
                w.moved
            )?;
            Ok(())
        }
        Command::Reproduce(a) => print::reproduce(a, quiet),
        Command::Schema { command } => {
            let text = peristalsis::results::schema_text(&command)
                .ok_or_else(|| anyhow::anyhow!("no command `{command}`"))?;
            std::io::stdout().lock().write_all(text.as_bytes())?;
            Ok(())
        }
        Command::Serve(a) => peristalsis_serve::run(&a, |url| {
            let _ = writeln!(
                std::io::stdout(),
                "peristalsis serve: listening on {url} (Ctrl-C stops it)"
            );
            let _ = std::io::stdout().flush();
        }),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut out = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "peristalsis", &mut out);
            std::io::stdout().lock().write_all(&out)?;
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        // the reader went away (`| head`): the output it wanted was written; end quietly
        Err(e) if print::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // a closed stderr must not turn an error into a panic
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            if e.downcast_ref::<peristalsis::Error>()
                .is_some_and(|e| matches!(e, peristalsis::Error::PointsFailed(_)))
            {
                ExitCode::from(3)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
