//! `peristalsis.sweep`: the library's sweep engine (checkpointed chunks in a pool of its own)
//! on a worker thread, watched from the calling thread for Ctrl-C and progress; the CSV it
//! wrote comes back as typed columns, as `pandas.read_csv` types them (int64, float64, bool,
//! text), with the numbers parsed exactly.

use crate::errors;
use crate::watch::{POLL, internal, panic_message};
use numpy::PyArray1;
use peristalsis::scenario::Source;
use peristalsis::sweep::{self as engine, Progress, RunOptions, Shard};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// The progress the worker threads report and the flag the calling thread raises to stop.
#[derive(Default)]
struct Watch {
    total: AtomicUsize,
    done: AtomicUsize,
    cancel: AtomicBool,
}

impl Progress for Watch {
    fn start(&self, total: usize) {
        self.total.store(total, Ordering::Relaxed);
    }
    fn point_done(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }
    fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// What the Python layer gets: the CSV's columns in order (name, column), the failed points'
/// messages, and the number of points.
type Columns = (Vec<(String, Py<PyAny>)>, Vec<String>, usize);

/// Runs a sweep file or dict (its `[grid]`/`[sweep]` as nested dicts) into `out`.
#[pyfunction]
#[pyo3(signature = (scenario, out, threads=None, resume=false, shard=None, progress=None))]
pub fn sweep(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    out: PathBuf,
    threads: Option<usize>,
    resume: bool,
    shard: Option<&str>,
    progress: Option<Py<PyAny>>,
) -> PyResult<Columns> {
    let fail = |e: peristalsis::Error| errors::error(e, "sweep", &[]);
    let shard = shard
        .map(|s| {
            s.parse::<Shard>()
                .map_err(|e| errors::message(format!("argument `shard`: {e}")))
        })
        .transpose()?;
    enum Input {
        File(PathBuf),
        Inline(Source),
    }
    let input = if let Ok(d) = scenario.cast::<PyDict>() {
        let t = match crate::convert::to_toml(d.as_any(), "scenario")? {
            Some(toml::Value::Table(t)) => t,
            _ => return Err(PyTypeError::new_err("sweep: the scenario dict is empty")),
        };
        Input::Inline(Source::inline(sweep_text(&t)))
    } else {
        Input::File(scenario.extract().map_err(|_| {
            PyTypeError::new_err("sweep: the scenario is a path (str or os.PathLike) or a dict")
        })?)
    };
    let o = RunOptions {
        out: Some(out),
        resume,
        shard,
        threads,
    };
    let watch = Watch::default();
    let mut raised: Option<PyErr> = None;
    let mut shown = (usize::MAX, usize::MAX);
    // Ok(result of the library) or Err(a panic's message)
    let finished: Result<peristalsis::Result<engine::Finished>, String> = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::sync_channel(1);
            let (watch, o) = (&watch, &o);
            std::thread::Builder::new()
                .name("peristalsis-sweep".into())
                .spawn_scoped(scope, move || {
                    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                        crate::fork::guarded(|| match input {
                            Input::File(p) => engine::run(&p, o, watch),
                            Input::Inline(src) => engine::run_source(src, o, watch),
                        })
                    }));
                    let _ = tx.send(r.map_err(|p| panic_message(&p)));
                })
                .map_err(|e| format!("cannot start the sweep's thread: {e}"))?;
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(r) => break r,
                    Err(mpsc::RecvTimeoutError::Disconnected) => {
                        break Err("the sweep's thread ended without a result".into());
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) if raised.is_none() => {
                        Python::attach(|py| {
                            let now = (
                                watch.done.load(Ordering::Relaxed),
                                watch.total.load(Ordering::Relaxed),
                            );
                            let r = py.check_signals().and_then(|()| match &progress {
                                Some(f) if now != shown => {
                                    shown = now;
                                    f.call1(py, now).map(drop)
                                }
                                _ => Ok(()),
                            });
                            if let Err(e) = r {
                                // stop between points; the checkpoint keeps what is done
                                watch.cancel.store(true, Ordering::Relaxed);
                                raised = Some(e);
                            }
                        });
                    }
                    Err(mpsc::RecvTimeoutError::Timeout) => {}
                }
            }
        })
    });
    if let Some(e) = raised {
        return Err(e);
    }
    let finished = match finished {
        Ok(Ok(f)) => f,
        Ok(Err(e)) => return Err(fail(e)),
        Err(panic) => return Err(internal(&panic)),
    };
    if let Some(f) = &progress {
        let n = watch.done.load(Ordering::Relaxed);
        f.call1(py, (n, watch.total.load(Ordering::Relaxed).max(n)))?;
    }
    let columns = read_columns(py, &finished.csv)?;
    Ok((columns, finished.failed, finished.points))
}

/// A sweep dict as TOML text that keeps its order: the grid's axes are in the order written
/// (the first is the outermost), which `toml::to_string` would not keep (it writes plain
/// values before tables). Top-level values first, then one `[section]` per table, each entry
/// on one line (inline tables and arrays).
fn sweep_text(t: &toml::Table) -> String {
    let key = |k: &str| {
        if !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            k.to_string()
        } else {
            toml::Value::String(k.to_string()).to_string()
        }
    };
    let (mut top, mut sections) = (String::new(), String::new());
    for (k, v) in t {
        match v {
            toml::Value::Table(sub) => {
                sections.push_str(&format!("\n[{}]\n", key(k)));
                for (k2, v2) in sub {
                    sections.push_str(&format!("{} = {v2}\n", key(k2)));
                }
            }
            _ => top.push_str(&format!("{} = {v}\n", key(k))),
        }
    }
    top + &sections
}

/// The column types `pandas.read_csv` infers, decided the same way here.
enum Kind {
    Int,
    Float,
    Bool,
    Text,
}

fn kind(cells: &[&str]) -> Kind {
    let filled: Vec<&str> = cells.iter().copied().filter(|c| !c.is_empty()).collect();
    let complete = filled.len() == cells.len();
    if filled.is_empty() {
        return Kind::Float;
    }
    if complete && filled.iter().all(|c| c.parse::<i64>().is_ok()) {
        return Kind::Int;
    }
    if filled.iter().all(|c| c.parse::<f64>().is_ok()) {
        return Kind::Float;
    }
    let boolean = |c: &&str| matches!(*c, "true" | "false" | "True" | "False" | "TRUE" | "FALSE");
    if complete && filled.iter().all(boolean) {
        return Kind::Bool;
    }
    Kind::Text
}

fn read_columns(py: Python<'_>, path: &Path) -> PyResult<Vec<(String, Py<PyAny>)>> {
    let bad =
        |e: &dyn std::fmt::Display| errors::message(format!("cannot read {}: {e}", path.display()));
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(path)
        .map_err(|e| bad(&e))?;
    let header: Vec<String> = r
        .headers()
        .map_err(|e| bad(&e))?
        .iter()
        .map(String::from)
        .collect();
    let records: Vec<csv::StringRecord> =
        r.records().collect::<Result<_, _>>().map_err(|e| bad(&e))?;
    let mut out = Vec::with_capacity(header.len());
    for (j, name) in header.iter().enumerate() {
        let cells: Vec<&str> = records.iter().map(|rec| rec.get(j).unwrap_or("")).collect();
        let col: Py<PyAny> = match kind(&cells) {
            Kind::Int => {
                let v: Vec<i64> = cells.iter().map(|c| c.parse().unwrap_or(0)).collect();
                PyArray1::from_vec(py, v).into_any().unbind()
            }
            Kind::Float => {
                let v: Vec<f64> = cells
                    .iter()
                    .map(|c| c.parse().unwrap_or(f64::NAN))
                    .collect();
                PyArray1::from_vec(py, v).into_any().unbind()
            }
            Kind::Bool => {
                let v: Vec<bool> = cells
                    .iter()
                    .map(|c| c.eq_ignore_ascii_case("true"))
                    .collect();
                PyArray1::from_vec(py, v).into_any().unbind()
            }
            Kind::Text => {
                let items: Vec<Option<&str>> = cells
                    .iter()
                    .map(|c| (!c.is_empty()).then_some(*c))
                    .collect();
                PyList::new(py, items)?.into_any().unbind()
            }
        };
        out.push((name.clone(), col));
    }
    Ok(out)
}
