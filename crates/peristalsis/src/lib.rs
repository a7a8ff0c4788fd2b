//! `peristalsis`: the library every front end of the toolkit sits on (the `peristalsis`
//! command line, the Python package, the web explorer). It owns the typed scenario of each
//! command ([`args`]; serde, and clap behind the `clap` feature so flags and TOML keys are one
//! definition), the [`scenario::Scenario`] read from TOML with errors located at
//! `FILE:LINE:COL`, the computation of each command (its typed result, [`results`], with its
//! tables, [`output`]), the limits checked before anything is allocated ([`limits`]) and the
//! sweep engine ([`sweep`]: grid, checkpoint, resume, shard, merge, progress through a callback). It prints nothing,
//! never exits the process and keeps no global state; the physics lives in the crates below
//! (`peristalsis-kinematics`, `-friction`, `-dynamics`, `-optim`).
//!
//! Each command module ([`wave`], [`simulate`], [`gait`], [`fang`], [`optimize`],
//! [`load_curve`]) has `run(&args, source, tables)`, which returns its typed result
//! ([`output::Outcome`]; an example in each module's docs), and `compute`, the same as the JSON
//! summary the command line prints. The meaning and unit of every field of every result is in
//! its doc comment, in the JSON Schema ([`results::schema`]) and in `docs/outputs.md`.
//!
//! ```
//! use peristalsis::scenario::{Scenario, Source};
//!
//! let src = Source::inline("command = \"gait\"\nsegments = 15\nlength = 1.0\np = 100\nw = 1.0\n");
//! let scenario = Scenario::parse(&src).unwrap();
//! let out = scenario.compute(Some(&src), false).unwrap();
//! let eig = out.summary["eigenvalue"].as_f64().unwrap();
//! assert!(eig > 0.0);
//! ```

pub mod args;
pub mod body;
pub mod error;
pub mod fang;
pub mod gait;
pub mod gait_csv;
pub mod limits;
pub mod load_curve;
pub mod optimize;
pub mod output;
pub mod results;
pub mod scenario;
pub mod simulate;
pub mod sweep;
pub mod want;
pub mod wave;

pub use error::{Error, Result};
