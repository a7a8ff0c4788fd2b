//! `peristalsis sweep` and `peristalsis merge`: batch runs of one computation over a grid of
//! its numeric options.
//!
//! A sweep file is a scenario (`command = "gait"` and fixed options as top-level keys) plus a
//! `[grid]` table of axes and an optional `[sweep]` table of settings:
//!
//! ```toml
//! command = "gait"
//! periodic = true
//! length = 1.0
//! p = 100
//!
//! [grid]
//! segments = { range = [3, 250] }              # integers, inclusive (optional 3rd entry: step)
//! w = [0.0, { logspace = [1e-3, 100.0, 199] }] # literal values and generators, concatenated
//!
//! [sweep]
//! outputs = ["wavenumber"]                     # the columns written [default: every output]
//! heatmap = "wavenumber"                       # the column drawn for a 2D grid
//! title = "Figure 10"                          # the heatmap's title
//! checkpoint-every = 256                       # points per checkpoint
//! ```
//!
//! An axis is a generator table or an array of numbers and generator tables. Generators:
//! `range = [from, to]` or `[from, to, step]` (integers, `from ≤ to`), `linspace = [from, to,
//! points]`, `logspace = [from, to, points]` (`0 < from < to`, geometric, the endpoints exact),
//! `list = [..]`. The grid is the Cartesian product of the axes in the order they are written,
//! the first axis outermost (rows of the CSV in that order).
//!
//! **Outputs.** `outputs` names the CSV columns after the axes, in that order; each must be a
//! scalar output of the command with the sweep's options (flattened: `ipd.rho`), neither an
//! axis nor a fixed option. What nobody asked for is not computed where the command can leave
//! it out (`gait`: the nonlinear check, the band, the gait itself for a periodic wavenumber;
//! `simulate`: the ODE integration or the quadrature of eq. (12); `load-curve`: the linearity
//! check's quadratures; `fang`: the multi-start optimisation for outputs of the eigen gait
//! alone, the quadrature check, the eigen gait's exact speed); every column written has the
//! bits of the sweep without `outputs`. `wave` and `optimize` have nothing to leave out.
//!
//! **Determinism.** Each point is computed independently (dense linear algebra single-threaded)
//! and its outputs are stored as text in `checkpoint.jsonl`; the CSV is always assembled from
//! that file in grid order, so the thread count, the chunking, an interruption and a resume
//! cannot change a byte of it. **Crash safety.** Completed chunks are appended to the
//! checkpoint; `--resume` drops a torn last line, checks the fingerprint of the sweep in
//! `manifest.json` and computes only the missing points. **Shards.** `--shard K/M` (0 ≤ K < M)
//! takes the points with index ≡ K (mod M); `merge` joins the checkpoints of the M shard
//! directories and writes exactly the CSV of a single run.
//!
//! The engine by responsibility: `grid` expands the axes, `command` says what each command
//! takes and gives (numeric options, outputs, default heatmap), `plan` reads and checks a sweep
//! file whole (the points' typed options, the outputs wanted, the fingerprint, the memory),
//! `point` computes one point and flattens its outputs into cells, `checkpoint` records and
//! reads the points' results and the manifest, `assemble` writes the CSV from them, `heatmap`
//! makes a 2D grid's heatmap data, `run` drives a run (threads, chunks, resume, progress) and
//! `merge` takes shards apart and joins them.

mod assemble;
mod checkpoint;
mod command;
mod grid;
mod heatmap;
mod indexed;
mod merge;
mod plan;
mod point;
mod run;

pub use grid::MAX_POINTS;
pub use heatmap::Heatmap;
pub use merge::{Merged, Shard, merge};
pub use plan::{Plan, plan};
pub use run::{
    Evaluated, Finished, Interrupted, PointsFailed, Progress, RunOptions, Silent, default_out,
    evaluate, run, run_source,
};

/// A sweep file given as text, for the unit tests.
#[cfg(test)]
fn src(text: &str) -> crate::scenario::Source {
    crate::scenario::Source {
        path: "t.toml".into(),
        text: text.into(),
    }
}
