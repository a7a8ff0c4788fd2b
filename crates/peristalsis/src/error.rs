//! The library's error: one enum, [`Error`], for everything a scenario, a computation or a
//! sweep can refuse or fail with, and [`Result`].
//!
//! Each variant says what kind of failure it is and carries what a front end needs without
//! parsing text: the option or scenario key an error is about ([`Error::key`]), the path of a
//! file, the I/O error under it. Its text is the message the command line prints after
//! `error: `, which names the option the way the user gave it: `option --p` on the command
//! line, `FILE:LINE:COL: key `p`` in a scenario file (see [`crate::scenario::describe`]).
//!
//! `{}` prints the error's own message; `{:#}` appends the messages of its sources, each after
//! `: ` (as `anyhow` prints a chain), so an error read from a file reads
//! `cannot read sweep file a.toml: No such file or directory (os error 2)`, and a point of a
//! sweep `at p = 2 of the grid: …`. The physics crates' errors that reach a caller unlabelled
//! are wrapped as they are ([`Error::Optim`], [`Error::Dynamics`], …), their text unchanged;
//! where an option causes them, they are [`Error::Invalid`] naming it.

use crate::scenario::{Source, describe};
use crate::sweep::{Interrupted, PointsFailed};
use peristalsis_dynamics::DynamicsError;
use peristalsis_friction::FrictionError;
use peristalsis_kinematics::KinematicsError;
use peristalsis_optim::OptimError;
use std::fmt;
use std::path::PathBuf;

/// `Result` with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything the library refuses or fails with. Its `Display` is the message the command
/// line prints (see the [module docs](self) for `{:#}`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The value of an option or scenario key is not allowed (or options contradict each
    /// other; `key` is then the one the message names first). Reads `{at}: {message}`.
    Invalid {
        /// The option's name as the command line and the TOML key spell it (`phase-step`).
        key: String,
        /// Where it came from, as [`describe`] renders it: `option --p`,
        /// `run.toml:3:1: key `p``, `run.toml: key `p` (default)`.
        at: String,
        /// What was given and what is allowed.
        message: String,
    },
    /// A scenario or sweep file whose text or structure is wrong (TOML syntax, a missing
    /// `command`, a `[grid]` key that names no option): `{at}: {message}`, `at` being
    /// `FILE:LINE:COL`, `FILE:LINE` or `FILE`.
    Scenario { at: String, message: String },
    /// Reading or writing a file or directory failed: `{action} {path}`, the I/O error as the
    /// source (`{:#}` prints it after `: `).
    Io {
        /// `cannot read`, `cannot write`, `cannot create output directory`, …
        action: String,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// An input file (a gait CSV, a coefficients JSON) is malformed: `{at}: {message}`, `at`
    /// being `FILE:LINE`, `FILE:LINE:COL` or `FILE`.
    Input { at: String, message: String },
    /// A computation would need more memory than is available, or more work than a cap
    /// allows ([`crate::limits`]): `{at}: {message}`.
    Limit {
        /// The option that drives the cost, when one does.
        key: Option<String>,
        /// Where the option came from, as [`describe`] renders it.
        at: String,
        message: String,
    },
    /// A sweep's run, checkpoint, resume, shard or merge cannot go on (an output directory
    /// that holds another sweep, a corrupt checkpoint, shards that do not fit together).
    Sweep { message: String },
    /// Points of a sweep failed (the CSV is written, the messages in its `error` column).
    PointsFailed(PointsFailed),
    /// A sweep stopped by its progress callback; resume finishes it.
    Interrupted(Interrupted),
    /// A computation produced a number that is not finite, or a solver did not converge.
    Numerical { message: String },
    /// An error of `peristalsis-optim`, unlabelled.
    Optim(OptimError),
    /// An error of `peristalsis-dynamics`, unlabelled.
    Dynamics(DynamicsError),
    /// An error of `peristalsis-kinematics`, unlabelled.
    Kinematics(KinematicsError),
    /// An error of `peristalsis-friction`, unlabelled.
    Friction(FrictionError),
    /// A bug: a state the library's own checks should have made impossible.
    Internal { message: String },
    /// `source` with what was being done when it happened (`at p = 2 of the grid`):
    /// `{context}`, and `{context}: {source}` with `{:#}`.
    Context {
        context: String,
        #[source]
        source: Box<Error>,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Invalid { at, message, .. }
            | Error::Scenario { at, message }
            | Error::Input { at, message }
            | Error::Limit { at, message, .. } => write!(f, "{at}: {message}")?,
            Error::Io { action, path, .. } => write!(f, "{action} {}", path.display())?,
            Error::Sweep { message }
            | Error::Numerical { message }
            | Error::Internal { message } => f.write_str(message)?,
            Error::PointsFailed(e) => write!(f, "{e}")?,
            Error::Interrupted(e) => write!(f, "{e}")?,
            Error::Optim(e) => write!(f, "{e}")?,
            Error::Dynamics(e) => write!(f, "{e}")?,
            Error::Kinematics(e) => write!(f, "{e}")?,
            Error::Friction(e) => write!(f, "{e}")?,
            Error::Context { context, .. } => f.write_str(context)?,
        }
        if f.alternate() {
            let mut source = std::error::Error::source(self);
            while let Some(s) = source {
                write!(f, ": {s}")?;
                source = s.source();
            }
        }
        Ok(())
    }
}

impl Error {
    /// The option or scenario key this error is about (`p`, `phase-step`), if it is about
    /// one; through [`Error::Context`] to its source.
    pub fn key(&self) -> Option<&str> {
        match self {
            Error::Invalid { key, .. } => Some(key),
            Error::Limit { key, .. } => key.as_deref(),
            Error::Context { source, .. } => source.key(),
            _ => None,
        }
    }

    /// The error under the [`Error::Context`] wrappers.
    pub fn root(&self) -> &Error {
        match self {
            Error::Context { source, .. } => source.root(),
            e => e,
        }
    }

    /// `message` about the option `key` of the scenario `src` (the command line when `None`),
    /// located as [`describe`] does.
    pub fn invalid(src: Option<&Source>, key: &str, message: impl fmt::Display) -> Error {
        Error::invalid_at(describe(src, key), key, message)
    }

    /// `message` about the option `key`, its location `at` already rendered.
    pub fn invalid_at(at: impl Into<String>, key: &str, message: impl fmt::Display) -> Error {
        Error::Invalid {
            key: key.to_string(),
            at: at.into(),
            message: message.to_string(),
        }
    }

    /// A scenario or sweep file's located error.
    pub fn scenario(at: impl fmt::Display, message: impl fmt::Display) -> Error {
        Error::Scenario {
            at: at.to_string(),
            message: message.to_string(),
        }
    }

    /// A malformed input file's located error.
    pub fn input(at: impl fmt::Display, message: impl fmt::Display) -> Error {
        Error::Input {
            at: at.to_string(),
            message: message.to_string(),
        }
    }

    /// An I/O error of `action` (`cannot read`) on `path`.
    pub fn io(
        action: impl Into<String>,
        path: impl Into<PathBuf>,
        source: std::io::Error,
    ) -> Error {
        Error::Io {
            action: action.into(),
            path: path.into(),
            source,
        }
    }

    /// A sweep that cannot go on.
    pub fn sweep(message: impl fmt::Display) -> Error {
        Error::Sweep {
            message: message.to_string(),
        }
    }

    /// A numerical failure.
    pub fn numerical(message: impl fmt::Display) -> Error {
        Error::Numerical {
            message: message.to_string(),
        }
    }

    /// A bug in the library.
    pub fn internal(message: impl fmt::Display) -> Error {
        Error::Internal {
            message: message.to_string(),
        }
    }

    /// `self` with what was being done when it happened.
    pub fn context(self, context: impl fmt::Display) -> Error {
        Error::Context {
            context: context.to_string(),
            source: Box::new(self),
        }
    }

    /// Whether the error is, or comes from, writing to a closed pipe.
    pub fn is_broken_pipe(&self) -> bool {
        let mut e: Option<&(dyn std::error::Error + 'static)> = Some(self);
        while let Some(c) = e {
            if c.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            {
                return true;
            }
            e = c.source();
        }
        false
    }
}

macro_rules! physics {
    ($($variant:ident($t:ty)),*) => {$(
        impl From<$t> for Error {
            fn from(e: $t) -> Error {
                Error::$variant(e)
            }
        }
    )*};
}
physics!(
    Optim(OptimError),
    Dynamics(DynamicsError),
    Kinematics(KinematicsError),
    Friction(FrictionError),
    PointsFailed(PointsFailed),
    Interrupted(Interrupted)
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alternate_prints_the_chain_as_anyhow_does() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = Error::io("cannot read", "a.csv", io).context("at p = 2 of the grid");
        assert_eq!(e.to_string(), "at p = 2 of the grid");
        assert_eq!(
            format!("{e:#}"),
            "at p = 2 of the grid: cannot read a.csv: gone"
        );
        let a = anyhow::Error::new(e);
        assert_eq!(
            format!("{a:#}"),
            "at p = 2 of the grid: cannot read a.csv: gone"
        );
    }

    #[test]
    fn the_key_is_found_through_context() {
        let e = Error::invalid(None, "phase-step", "phase-step = 2 is not allowed");
        assert_eq!(
            e.to_string(),
            "option --phase-step: phase-step = 2 is not allowed"
        );
        let e = e.context("at N = 3 of the grid");
        assert_eq!(e.key(), Some("phase-step"));
        assert!(matches!(e.root(), Error::Invalid { .. }));
        let src = Source::inline("p = 3\n");
        let e = Error::invalid(Some(&src), "p", "no");
        assert_eq!(e.to_string(), "<inline>:1:1: key `p`: no");
        assert_eq!(Error::sweep("x").key(), None);
    }

    #[test]
    fn physics_errors_keep_their_text() {
        let f = peristalsis_friction::PModel::new(-1.0).unwrap_err();
        let text = f.to_string();
        let e = Error::from(f);
        assert_eq!(e.to_string(), text);
        assert_eq!(format!("{e:#}"), text);
    }

    #[test]
    fn a_broken_pipe_is_found_under_context() {
        let io = std::io::Error::new(std::io::ErrorKind::BrokenPipe, "pipe");
        assert!(
            Error::io("cannot write", "-", io)
                .context("x")
                .is_broken_pipe()
        );
        assert!(!Error::sweep("x").is_broken_pipe());
    }
}
