//! TOML scenarios: `command = "<subcommand>"` plus the subcommand's option names as keys.
//! Errors point at the file, line and column, and list the keys allowed.

use crate::args::{
    FangArgs, Format, GaitArgs, LoadCurveArgs, OptimizeArgs, SimulateArgs, WaveArgs,
};
use crate::output::Computed;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Where a scenario came from, for error messages and relative paths.
pub struct Source {
    pub path: PathBuf,
    pub text: String,
}

impl Source {
    /// A scenario given as text rather than read from a file (its messages say `<inline>`;
    /// relative paths in it are resolved against the current directory).
    pub fn inline(text: impl Into<String>) -> Self {
        Self {
            path: PathBuf::from("<inline>"),
            text: text.into(),
        }
    }

    /// Reads the scenario file `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::io("cannot read scenario", path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            text,
        })
    }

    /// `FILE:LINE:COL` of a byte offset.
    pub fn position(&self, offset: usize) -> String {
        let before = &self.text[..offset.min(self.text.len())];
        let line = before.matches('\n').count() + 1;
        let col = before
            .rsplit('\n')
            .next()
            .map(|l| l.chars().count())
            .unwrap_or(0)
            + 1;
        format!("{}:{line}:{col}", self.path.display())
    }

    /// `FILE:LINE` of the top-level key `key`, if present.
    pub fn key_position(&self, key: &str) -> Option<String> {
        let mut offset = 0;
        for line in self.text.split_inclusive('\n') {
            let t = line.trim_start();
            if let Some(rest) = t.strip_prefix(key)
                && rest.trim_start().starts_with('=')
            {
                return Some(self.position(offset + (line.len() - t.len())));
            }
            offset += line.len();
        }
        None
    }

    /// Directory against which relative input paths of the scenario are resolved.
    pub fn base_dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new("."))
    }
}

/// Describes where an option came from: `--name` on the command line, or the key in a file.
pub fn describe(src: Option<&Source>, key: &str) -> String {
    match src {
        None => format!("option --{key}"),
        Some(s) => match s.key_position(key) {
            Some(pos) => format!("{pos}: key `{key}`"),
            None => format!("{}: key `{key}` (default)", s.path.display()),
        },
    }
}

/// Parses the scenario text as `T`; a TOML error names `FILE:LINE:COL`.
pub fn parse<T: serde::de::DeserializeOwned>(src: &Source) -> Result<T> {
    toml::from_str::<T>(&src.text).map_err(|e| {
        let at = e
            .span()
            .map(|s| src.position(s.start))
            .unwrap_or_else(|| src.path.display().to_string());
        Error::scenario(at, e.message().trim())
    })
}

/// The options every subcommand shares, which `peristalsis run` may override.
pub trait Overrides {
    fn outputs(&mut self) -> (&mut Format, &mut Option<PathBuf>);
}

macro_rules! overrides {
    ($($t:ty),*) => {$(
        impl Overrides for $t {
            fn outputs(&mut self) -> (&mut Format, &mut Option<PathBuf>) {
                (&mut self.format, &mut self.out)
            }
        }
    )*};
}
overrides!(
    WaveArgs,
    SimulateArgs,
    GaitArgs,
    FangArgs,
    OptimizeArgs,
    LoadCurveArgs
);

/// The commands a scenario file may name (`command = "…"`), in the order help lists them.
pub const COMMANDS: [&str; 6] = ["wave", "simulate", "gait", "fang", "optimize", "load-curve"];

/// `"wave", "simulate", …` for messages.
fn command_list() -> String {
    COMMANDS.map(|c| format!("\"{c}\"")).join(", ")
}

/// A scenario's options, parsed as the subcommand its `command` key names.
#[derive(Debug, Clone)]
pub enum Scenario {
    Wave(WaveArgs),
    Simulate(SimulateArgs),
    Gait(GaitArgs),
    Fang(FangArgs),
    Optimize(OptimizeArgs),
    LoadCurve(LoadCurveArgs),
}

impl Scenario {
    /// The shared output options (`format`, `out`) of whichever subcommand this is.
    pub fn outputs(&mut self) -> (&mut Format, &mut Option<PathBuf>) {
        match self {
            Self::Wave(a) => a.outputs(),
            Self::Simulate(a) => a.outputs(),
            Self::Gait(a) => a.outputs(),
            Self::Fang(a) => a.outputs(),
            Self::Optimize(a) => a.outputs(),
            Self::LoadCurve(a) => a.outputs(),
        }
    }

    /// The subcommand's computation (no printing, no files): its JSON summary and, when
    /// `tables`, its CSV tables.
    /// A summary holding a number that is not finite is an error ("numerical failure"), never
    /// a result: every front end gets the same refusal the CLI's JSON writer makes.
    pub fn compute(&self, src: Option<&Source>, tables: bool) -> Result<Computed> {
        let c = match self {
            Self::Wave(a) => crate::wave::compute(a, src, tables),
            Self::Simulate(a) => crate::simulate::compute(a, src, tables),
            Self::Gait(a) => crate::gait::compute(a, src, tables),
            Self::Fang(a) => crate::fang::compute(a, src, tables),
            Self::Optimize(a) => crate::optimize::compute(a, src, tables),
            Self::LoadCurve(a) => crate::load_curve::compute(a, src, tables),
        }?;
        for (key, value) in &c.summary {
            crate::output::check_finite(value, &format!("summary.{key}"))?;
        }
        Ok(c)
    }

    /// Parses a scenario text (see [`parse_scenario`]).
    pub fn parse(src: &Source) -> Result<Self> {
        parse_scenario(src)
    }

    /// The subcommand's name, as `command = "…"` spells it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Wave(_) => "wave",
            Self::Simulate(_) => "simulate",
            Self::Gait(_) => "gait",
            Self::Fang(_) => "fang",
            Self::Optimize(_) => "optimize",
            Self::LoadCurve(_) => "load-curve",
        }
    }
}

/// Parses a scenario text as `peristalsis run` does: refuses a sweep (`[grid]`), dispatches on
/// `command` and parses the other keys as that subcommand's options. Nothing is computed.
pub fn parse_scenario(src: &Source) -> Result<Scenario> {
    let table: toml::Table = parse(src)?;
    if table.contains_key("grid") {
        return Err(Error::scenario(
            src.key_position("[grid]")
                .unwrap_or_else(|| src.path.display().to_string()),
            format!(
                "this file has a [grid]: it is a sweep; run it with `peristalsis sweep {}`",
                src.path.display()
            ),
        ));
    }
    let command = match table.get("command") {
        Some(toml::Value::String(s)) => s.clone(),
        Some(other) => {
            return Err(Error::scenario(
                src.key_position("command")
                    .unwrap_or_else(|| src.path.display().to_string()),
                format!(
                    "`command` must be a string (one of {}), found {other}",
                    command_list()
                ),
            ));
        }
        None => {
            return Err(Error::scenario(
                src.path.display(),
                format!(
                    "missing key `command`; a scenario names its subcommand: command = one of {}",
                    command_list()
                ),
            ));
        }
    };
    Ok(match command.as_str() {
        "wave" => Scenario::Wave(parse(src)?),
        "simulate" => Scenario::Simulate(parse(src)?),
        "gait" => Scenario::Gait(parse(src)?),
        "fang" => Scenario::Fang(parse(src)?),
        "optimize" => Scenario::Optimize(parse(src)?),
        "load-curve" => Scenario::LoadCurve(parse(src)?),
        other => {
            return Err(Error::scenario(
                src.key_position("command")
                    .unwrap_or_else(|| src.path.display().to_string()),
                format!("unknown command `{other}`; allowed: {}", command_list()),
            ));
        }
    })
}
