//! The six commands and `run`: keyword arguments → the command's TOML table → its typed
//! scenario (serde: the library's defaults, names and checks) → `Scenario::compute` → an
//! [`Output`] holding the summary and tables exactly as the command line has them.

use crate::convert;
use crate::errors;
use peristalsis::args::{GaitArgs, SolverArg};
use peristalsis::output::{Computed, Table, check_finite, summary_json, write_out};
use peristalsis::scenario::{COMMANDS, Scenario, Source, parse_scenario};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use serde_json::{Map, Value};
use std::path::PathBuf;
use std::rc::Rc;

/// A command's result as the library computed it: the JSON summary (what `--format json`
/// prints), the CSV tables (what `--out` writes) and the warnings. Immutable; the Python
/// result classes are views of it.
#[pyclass(module = "peristalsis._native", frozen)]
pub struct Output {
    command: String,
    summary: Map<String, Value>,
    /// (file stem, table), in the order `--out` writes them.
    tables: Vec<(String, Table)>,
    warnings: Vec<String>,
}

#[pymethods]
impl Output {
    /// The command that computed it (`gait`, `load-curve`, …).
    #[getter]
    fn command(&self) -> &str {
        &self.command
    }

    /// Warnings of the computation (the command line prints them on stderr).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// The summary as attributes: NumPy arrays for numeric arrays, `math.inf` for `"inf"`,
    /// nested objects as `record(dict)`.
    fn attrs<'py>(&self, record: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        convert::attrs(record, &self.summary)
    }

    /// Whether the summary has the field `name`.
    fn has(&self, name: &str) -> bool {
        self.summary.contains_key(name)
    }

    /// The summary's field names, in the JSON's order.
    fn keys(&self) -> Vec<String> {
        self.summary.keys().cloned().collect()
    }

    /// One field as an attribute (see `attrs`); KeyError if absent.
    fn field<'py>(&self, name: &str, record: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        match self.summary.get(name) {
            Some(v) => convert::attr_named(record, name, v),
            None => Err(pyo3::exceptions::PyKeyError::new_err(name.to_string())),
        }
    }

    /// The summary as `json.loads` of the command line's `--format json` output.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        convert::plain_object(py, &self.summary)
    }

    /// The command line's `--format json` output (and `summary.json`), byte for byte.
    fn to_json(&self) -> PyResult<String> {
        summary_json(&self.summary).map_err(|e| errors::error(e, &self.function(), &[]))
    }

    /// The tables `--out` writes, by file stem: each a dict of NumPy columns.
    fn tables<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, t) in &self.tables {
            d.set_item(name, convert::table_columns(py, t)?)?;
        }
        Ok(d)
    }

    /// The CSV text `--out` writes for the table `name` (a file stem), or None.
    fn table_csv(&self, name: &str) -> Option<String> {
        self.tables
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, t)| t.to_csv())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        let Ok(o) = other.cast::<Output>() else {
            return false;
        };
        let o = o.get();
        self.command == o.command
            && self.summary == o.summary
            && self.warnings == o.warnings
            && self.tables.len() == o.tables.len()
            && self
                .tables
                .iter()
                .zip(&o.tables)
                .all(|((a, ta), (b, tb))| a == b && ta.to_csv() == tb.to_csv())
    }

    /// Pickling: the summary as JSON text and the tables as CSV text, both exact (shortest
    /// round-trip numbers).
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let me = slf.get();
        let json = serde_json::to_string(&me.summary)
            .map_err(|e| errors::message(format!("cannot pickle: {e}")))?;
        let tables: Vec<(String, String)> = me
            .tables
            .iter()
            .map(|(n, t)| (n.clone(), t.to_csv()))
            .collect();
        let restore = py
            .import("peristalsis._native")?
            .getattr("restore_output")?;
        let args = (me.command.clone(), json, tables, me.warnings.clone()).into_pyobject(py)?;
        Ok((restore, args))
    }
}

impl Output {
    fn new(command: &str, c: Computed) -> Self {
        Output {
            command: command.to_string(),
            summary: c.summary,
            tables: c
                .tables
                .into_iter()
                .map(|(name, t)| (name.trim_end_matches(".csv").to_string(), t))
                .collect(),
            warnings: c.warnings,
        }
    }

    /// The Python function's name (`load_curve` for `load-curve`).
    fn function(&self) -> String {
        self.command.replace('-', "_")
    }
}

/// Unpickles an [`Output`] (see `Output.__reduce__`).
#[pyfunction]
pub fn restore_output(
    command: String,
    json: &str,
    tables: Vec<(String, String)>,
    warnings: Vec<String>,
) -> PyResult<Output> {
    let bad = |what: &str| errors::message(format!("cannot unpickle a result: {what}"));
    let summary: Map<String, Value> =
        serde_json::from_str(json).map_err(|e| bad(&e.to_string()))?;
    let tables = tables
        .into_iter()
        .map(|(n, csv)| {
            parse_csv(&csv)
                .map(|t| (n, t))
                .ok_or_else(|| bad("a table"))
        })
        .collect::<PyResult<_>>()?;
    Ok(Output {
        command,
        summary,
        tables,
        warnings,
    })
}

/// The CSV text of [`Table::to_csv`] back as a table.
fn parse_csv(text: &str) -> Option<Table> {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next()?.split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|x| x.parse::<f64>().ok()).collect())
        .collect::<Option<Vec<Vec<f64>>>>()?;
    Some(Table::with_header(header, rows))
}

/// Keyword arguments (Python names; None means the default) as the command's TOML table,
/// and the output directory when `out` is given.
fn table_of(kwargs: &Bound<'_, PyDict>) -> PyResult<(toml::Table, Option<PathBuf>)> {
    let mut tables = None;
    table_and_tables(kwargs, &mut tables, None)
}

/// [`table_of`], with the key `tables` (not an option of the command: whether to compute
/// the tables) read into `tables`, and the arguments left at the signature's default (the
/// very object of `defaults`, see [`register_defaults`]) left out: serde's default is the
/// same value (tests/test_api.py checks every one), and skipping them saves most of the
/// conversion of a call.
fn table_and_tables(
    kwargs: &Bound<'_, PyDict>,
    tables: &mut Option<bool>,
    defaults: Option<&Bound<'_, PyDict>>,
) -> PyResult<(toml::Table, Option<PathBuf>)> {
    let mut t = toml::Table::new();
    let mut out = None;
    for (k, v) in kwargs.iter() {
        if v.is_none() {
            continue;
        }
        if let Some(d) = defaults
            && d.get_item(&k)?.is_some_and(|x| x.is(&v))
        {
            continue;
        }
        let k = k
            .cast_into::<PyString>()
            .map_err(|_| PyTypeError::new_err("argument names must be strings"))?;
        with_key_names(&k, |snake, kebab| {
            if snake == "tables" {
                *tables = Some(v.is_truthy()?);
            } else if snake == "out" {
                match convert::to_toml(&v, "out")? {
                    Some(toml::Value::String(s)) => out = Some(PathBuf::from(s)),
                    _ => return Err(PyTypeError::new_err("argument `out`: a directory path")),
                }
            } else if let Some(x) = convert::to_toml(&v, snake)? {
                t.insert(kebab.to_string(), x);
            }
            Ok(())
        })?;
    }
    Ok((t, out))
}

/// The argument names whose TOML spelling differs (`phase_step`), for messages.
fn names_of(kwargs: Option<&Bound<'_, PyDict>>) -> Vec<String> {
    kwargs
        .into_iter()
        .flat_map(|d| d.keys())
        .filter_map(|k| k.extract::<String>().ok())
        .filter(|k| k.contains('_') && k != "tables")
        .collect()
}

/// The keyword defaults of the Python command functions (`gait.__kwdefaults__`, copied),
/// registered once by `__init__.py`.
static DEFAULTS: std::sync::Mutex<Vec<(String, Py<PyDict>)>> = std::sync::Mutex::new(Vec::new());

/// Registers the signature defaults of the Python function of `command` (see
/// [`table_and_tables`]).
#[pyfunction]
pub fn register_defaults(command: &str, defaults: &Bound<'_, PyDict>) -> PyResult<()> {
    let copy = defaults.copy()?.unbind();
    let mut d = DEFAULTS
        .lock()
        .map_err(|_| crate::watch::internal("defaults lock"))?;
    d.retain(|(c, _)| c != command);
    d.push((command.to_string(), copy));
    Ok(())
}

fn defaults_of<'py>(py: Python<'py>, command: &str) -> Option<Bound<'py, PyDict>> {
    let d = DEFAULTS.lock().ok()?;
    d.iter()
        .find(|(c, _)| c == command)
        .map(|(_, x)| x.bind(py).clone())
}

/// Argument names (the keyword arguments of the Python functions are the same string objects
/// at every call) and their TOML spelling, remembered per string object, which the entry
/// keeps alive so that its address stays its own. At most [`KEY_CACHE`] entries.
const KEY_CACHE: usize = 512;

/// A key's string object (kept alive), its Python and its TOML spelling.
type KeyEntry = (Py<PyString>, Rc<str>, Rc<str>);

thread_local! {
    static KEYS: std::cell::RefCell<std::collections::HashMap<usize, KeyEntry>> =
        std::cell::RefCell::new(std::collections::HashMap::new());
}

fn with_key_names<T>(
    k: &Bound<'_, PyString>,
    f: impl FnOnce(&str, &str) -> PyResult<T>,
) -> PyResult<T> {
    let id = k.as_ptr() as usize;
    let cached = KEYS.with(|c| c.borrow().get(&id).map(|(_, s, k)| (s.clone(), k.clone())));
    let (snake, kebab) = match cached {
        Some(hit) => hit,
        None => {
            let snake: Rc<str> = k.to_cow()?.into();
            let kebab: Rc<str> = snake.replace('_', "-").into();
            KEYS.with(|c| {
                let mut c = c.borrow_mut();
                if c.len() < KEY_CACHE {
                    c.insert(id, (k.clone().unbind(), snake.clone(), kebab.clone()));
                }
            });
            (snake, kebab)
        }
    };
    f(&snake, &kebab)
}

/// The scenario of `command` from its table (serde: missing, unknown and mistyped keys are
/// refused here, with the library's message).
fn scenario(command: &str, t: toml::Table) -> anyhow::Result<Scenario> {
    let v = toml::Value::Table(t);
    Ok(match command {
        "wave" => Scenario::Wave(v.try_into().map_err(serde_error)?),
        "simulate" => Scenario::Simulate(v.try_into().map_err(serde_error)?),
        "gait" => Scenario::Gait(v.try_into().map_err(serde_error)?),
        "fang" => Scenario::Fang(v.try_into().map_err(serde_error)?),
        "optimize" => Scenario::Optimize(v.try_into().map_err(serde_error)?),
        "load-curve" | "load_curve" => Scenario::LoadCurve(v.try_into().map_err(serde_error)?),
        other => anyhow::bail!(
            "unknown command `{other}`; allowed: {}",
            COMMANDS.map(|c| format!("\"{c}\"")).join(", ")
        ),
    })
}

/// serde's message about a value (`MESSAGE\nin `KEY`\n` from toml) as `option --KEY: MESSAGE`,
/// the form the library's own checks take (and [`errors::pythonize`] rewrites).
fn serde_error(e: toml::de::Error) -> anyhow::Error {
    let text = e.to_string();
    match text.trim_end().rsplit_once("\nin `") {
        Some((message, key)) => {
            let key = key.trim_end_matches('`');
            anyhow::Error::new(peristalsis::Error::invalid(None, key, message.trim()))
        }
        None => anyhow::anyhow!("{}", text.trim()),
    }
}

/// Whether the computation is short enough (a few milliseconds at most) to run on the calling
/// thread. Only small gaits are: every other command integrates an ODE or a quadrature over
/// time, or runs an optimizer, for milliseconds at least.
fn short(s: &Scenario) -> bool {
    match s {
        Scenario::Gait(a) => short_gait(a),
        _ => false,
    }
}

fn short_gait(a: &GaitArgs) -> bool {
    let n = a.segments;
    let dense = !a.periodic
        && (a.solver == SolverArg::Dense
            || (a.solver == SolverArg::Auto && n < peristalsis_optim::AUTO_THRESHOLD));
    let band = a.band.unwrap_or(0);
    // dense: O(N³); structured and periodic: O(N log N), plus the nonlinear check of eq. (11),
    // O(N) per quadrature node, up to N = 5000
    let small = if dense { n <= 32 } else { n <= 200 };
    small && band <= 8 && a.field_samples <= 1000
}

/// Where tables are needed: `--out`, or the caller asked. By default only the trajectories
/// of `wave` and `simulate`, which the JSON does not hold; the other commands' tables repeat
/// arrays of their JSON (and building them is a large part of a small gait's time).
fn wants_tables(s: &Scenario, tables: Option<bool>, out: bool) -> bool {
    out || tables.unwrap_or(matches!(s, Scenario::Wave(_) | Scenario::Simulate(_)))
}

/// Computes `scenario` (with `src` for located messages and relative paths) and writes the
/// `--out` files when asked.
fn compute_scenario(
    py: Python<'_>,
    s: Scenario,
    src: Option<Source>,
    tables: Option<bool>,
    out: Option<PathBuf>,
    kwargs: Option<&Bound<'_, PyDict>>,
) -> PyResult<Output> {
    let command = s.name();
    let function = command.replace('-', "_");
    let tables = wants_tables(&s, tables, out.is_some());
    let is_short = short(&s);
    let result = crate::watch::run(py, is_short, move || {
        crate::fork::guarded(|| {
            let c = s.compute(src.as_ref(), tables)?;
            // as the command line refuses to print it: a non-finite number is an error
            if !c.summary.values().all(convert::finite) {
                check_finite(&serde_json::Value::Object(c.summary.clone()), "summary")?;
            }
            if let Some(dir) = &out {
                write_out(dir, &c)?;
            }
            Ok::<_, peristalsis::Error>(c)
        })
    })?;
    match result {
        Ok(c) => Ok(Output::new(command, c)),
        Err(e) => Err(errors::error(e, &function, &names_of(kwargs))),
    }
}

/// `peristalsis.<command>(**kwargs)`: the Python functions of `__init__.py` call this with
/// every parameter (None for the defaults), `tables` and `out` included.
#[pyfunction]
#[pyo3(signature = (command, kwargs, tables=None))]
pub fn compute(
    py: Python<'_>,
    command: &str,
    kwargs: &Bound<'_, PyDict>,
    tables: Option<bool>,
) -> PyResult<Output> {
    let mut tables = tables;
    let defaults = defaults_of(py, command);
    let (t, out) = table_and_tables(kwargs, &mut tables, defaults.as_ref())?;
    let function = command.replace('-', "_");
    let s =
        scenario(command, t).map_err(|e| errors::error(e, &function, &names_of(Some(kwargs))))?;
    compute_scenario(py, s, None, tables, out, Some(kwargs))
}

/// `peristalsis.run(path_or_dict)`: a scenario file (messages located in it, relative paths
/// resolved against its directory, its `out` key honoured) or a dict of the same keys
/// (`command` plus the command's options; relative paths against the working directory).
#[pyfunction]
#[pyo3(signature = (scenario, tables=None, out=None))]
pub fn run(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    tables: Option<bool>,
    out: Option<PathBuf>,
) -> PyResult<Output> {
    if let Ok(d) = scenario.cast::<PyDict>() {
        let d = d.copy()?;
        let command = match d.get_item("command")? {
            Some(c) => c.extract::<String>().map_err(|_| {
                errors::message(format!(
                    "run: `command` must be a string, one of {}",
                    COMMANDS.join(", ")
                ))
            })?,
            None => {
                return Err(errors::message(format!(
                    "run: the dict has no `command`; a scenario names its command: one of {}",
                    COMMANDS.join(", ")
                )));
            }
        };
        d.del_item("command")?;
        if d.contains("grid")? {
            return Err(errors::message(
                "run: this scenario has a `grid`: it is a sweep; run it with peristalsis.sweep",
            ));
        }
        let (t, dict_out) = table_of(&d)?;
        let function = command.replace('-', "_");
        let s = self::scenario(&command, t)
            .map_err(|e| errors::error(e, &function, &names_of(Some(&d))))?;
        return compute_scenario(py, s, None, tables, out.or(dict_out), Some(&d));
    }
    let path: PathBuf = scenario.extract().map_err(|_| {
        PyTypeError::new_err("run: the scenario is a path (str or os.PathLike) or a dict")
    })?;
    let src = Source::read(&path).map_err(|e| errors::error(e, "run", &[]))?;
    let mut s = parse_scenario(&src).map_err(|e| errors::error(e, "run", &[]))?;
    let (_, file_out) = s.outputs();
    let out = out.or_else(|| file_out.take());
    compute_scenario(py, s, Some(src), tables, out, None)
}

/// For `benches/`: seconds per call of the library's computation alone (the same scenario,
/// parsed once, computed and its result freed `repeat` times in Rust on this thread), one
/// entry per call.
#[pyfunction]
#[pyo3(signature = (command, kwargs, repeat, tables=None))]
pub fn time_library<'py>(
    py: Python<'py>,
    command: &str,
    kwargs: &Bound<'py, PyDict>,
    repeat: usize,
    tables: Option<bool>,
) -> PyResult<Bound<'py, PyList>> {
    let (t, out) = table_of(kwargs)?;
    let names = names_of(Some(kwargs));
    let s = scenario(command, t).map_err(|e| errors::error(e, command, &names))?;
    let tables = wants_tables(&s, tables, out.is_some());
    let times = py.detach(|| {
        let mut times = Vec::with_capacity(repeat);
        for _ in 0..repeat {
            // what a Rust caller's loop does: compute, and free the result
            let start = std::time::Instant::now();
            drop(std::hint::black_box(s.compute(None, tables)?));
            times.push(start.elapsed().as_secs_f64());
        }
        Ok::<_, peristalsis::Error>(times)
    });
    let times = times.map_err(|e| errors::error(e, command, &names))?;
    PyList::new(py, times)
}
