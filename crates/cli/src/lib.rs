//! The `peristalsis` command line as a library: the subcommands' options (clap and TOML
//! scenario shapes), their computations, output formatting, sweeps, figures and `reproduce`.
//! The binary (`main.rs`) only parses the command line and maps errors to exit codes; fuzz
//! targets and tests drive these modules directly.

pub mod animate;
pub mod args;
pub mod chart;
pub mod fang;
pub mod gait;
pub mod gait_csv;
pub mod limits;
pub mod load_curve;
pub mod optimize;
pub mod output;
pub mod plot;
pub mod progress;
pub mod reproduce;
pub mod scenario;
pub mod simulate;
pub mod sweep;
pub mod wave;
