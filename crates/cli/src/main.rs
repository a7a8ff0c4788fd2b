//! `peristalsis`: the command-line front end of the peristalsis toolkit.
//!
//! A thin binary over the library crates (ripgrep's layout): argument and scenario parsing,
//! the mapping of library errors to messages that name the option or TOML key, and all IO
//! (CSV in, JSON/CSV/table out, atomic files). No physics lives here.

use clap::{Parser, Subcommand};
use peristalsis_cli::{
    animate, args, fang, gait, load_curve, optimize, output, progress, reproduce, scenario,
    simulate, sweep, wave,
};
use std::io::Write;
use std::process::ExitCode;

/// Locomotion of crawling, earthworm-like robots under the p-friction law
/// (Agostinelli, Alouges & DeSimone 2018).
#[derive(Debug, Parser)]
#[command(name = "peristalsis", version, about, long_about = None, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Continuous crawler driven by a travelling strain wave (paper section 2.1, eq. 5; 3.1)
    Wave(args::WaveArgs),
    /// N-segment crawler driven by a strain history (paper section 2.2, eqs. 11-12)
    Simulate(args::SimulateArgs),
    /// Optimal gait in the small-deformation regime (paper sections 2.2 and 3.2, eqs. 20-25)
    Gait(args::GaitArgs),
    /// Fang et al. (2015) harmonic gaits: optimal phases (multi-start) against the eigen gait
    /// at the same cost (paper section 4.1, eqs. 43-49, Figure 11)
    Fang(args::FangArgs),
    /// Optimal gait at large deformations (problem 29): K harmonics per segment, exact cost
    /// (28), admissibility margin, optional load; against the eigen gait at the same cost
    Optimize(args::OptimizeArgs),
    /// Displacement per period against a constant external force, and the stall force, of a
    /// gait (IPD peristalsis, a strain log, or Fourier coefficients from `optimize`)
    LoadCurve(args::LoadCurveArgs),
    /// Run a TOML scenario file (`command = "wave"`, `"simulate"` or `"gait"`; other keys =
    /// option names)
    Run(args::RunArgs),
    /// Run a computation over a grid of its numeric options (TOML sweep file with [grid]):
    /// parallel, checkpointed, resumable, shardable; CSV in grid order, heatmap for 2D grids
    Sweep(sweep::SweepArgs),
    /// Join the shard directories of one sweep into the CSV a single run writes
    Merge(sweep::MergeArgs),
    /// Animate a crawler (segments coloured by strain, the body moving) for a gait, fang or
    /// simulate scenario: animated SVG or GIF
    Animate(animate::AnimateArgs),
    /// Regenerate every figure of the paper (CSV, SVG, PNG), two animations and report.html
    /// with each claim of the paper checked, from the embedded configs/ scenarios
    Reproduce(reproduce::ReproduceArgs),
}

/// The exit statuses, as `--help` states them (README "Exit status").
const EXIT_CODES: &str = "Exit status: 0 success (also when stdout is closed early, e.g. by `| head`); \
1 error (bad input, a refused limit, a numerical failure, a failed `reproduce` claim); \
2 command-line usage error; 3 a sweep in which some points failed (its CSV is written, \
failed points in the `error` column).";

/// mimalloc: it keeps freed pages for the next vectors, where the system allocator returns
/// them to the kernel and a structured solve at N = 10⁶ spends ~20 % of its time faulting in
/// and zeroing fresh ones (sweeps, `reproduce`; `benches/README.md`).
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    let cli = Cli::parse();
    // single-threaded dense linear algebra: the same input gives the same bytes on any machine
    faer::set_global_parallelism(faer::Par::Seq);
    // a spinner after a second of work on a terminal (sweeps and reproduce draw their own bars)
    let busy = |name: &str| progress::Busy::start(format!("peristalsis {name}: computing"));
    let result = match cli.command {
        Command::Wave(a) => {
            let _b = busy("wave");
            wave::run(a, None)
        }
        Command::Simulate(a) => {
            let _b = busy("simulate");
            simulate::run(a, None)
        }
        Command::Gait(a) => {
            let _b = busy("gait");
            gait::run(a, None)
        }
        Command::Fang(a) => {
            let _b = busy("fang");
            fang::run(a, None)
        }
        Command::Optimize(a) => {
            let _b = busy("optimize");
            optimize::run(a, None)
        }
        Command::LoadCurve(a) => {
            let _b = busy("load-curve");
            load_curve::run(a, None)
        }
        Command::Run(r) => {
            let _b = busy("run");
            scenario::run(r)
        }
        Command::Sweep(a) => sweep::run(a),
        Command::Merge(a) => sweep::merge(a),
        Command::Animate(a) => {
            let _b = busy("animate");
            animate::run(a)
        }
        Command::Reproduce(a) => reproduce::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // the reader went away (`| head`): the output it wanted was written; end quietly
        Err(e) if output::is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            // a closed stderr must not turn an error into a panic
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            if e.downcast_ref::<sweep::PointsFailed>().is_some() {
                ExitCode::from(3)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
