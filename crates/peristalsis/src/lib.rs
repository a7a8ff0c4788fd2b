//! `peristalsis`: the library every front end of the toolkit sits on (the `peristalsis`
//! command line, the Python package, the web explorer). It owns the typed scenario of each
//! command ([`args`]; serde, and clap behind the `clap` feature so flags and TOML keys are one
//! definition), the [`scenario::Scenario`] read from TOML with errors located at
//! `FILE:LINE:COL`, the computation of each command (its summary and tables, [`output`]), the
//! limits checked before anything is allocated ([`limits`]) and the sweep engine ([`sweep`]:
//! grid, checkpoint, resume, shard, merge, progress through a callback). It prints nothing,
//! never exits the process and keeps no global state; the physics lives in the crates below
//! (`peristalsis-kinematics`, `-friction`, `-dynamics`, `-optim`).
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
pub mod fang;
pub mod gait;
pub mod gait_csv;
pub mod limits;
pub mod load_curve;
pub mod optimize;
pub mod output;
pub mod scenario;
pub mod simulate;
pub mod sweep;
pub mod want;
pub mod wave;
