//! `peristalsis._native`: the extension module under the `peristalsis` Python package. It
//! owns the edge between Python and the `peristalsis` library, and nothing else: keyword
//! arguments become the command's TOML table and then its typed scenario through serde (so
//! defaults and validation are the library's), a result becomes Python objects (the JSON
//! summary with NumPy arrays, the CSV tables as columns), a library error becomes
//! `peristalsis.Error` naming the argument as Python spells it. Long calls run with the GIL
//! released on a worker thread while the calling thread watches for Ctrl-C ([`watch`]).
//!
//! The Python-facing API (signatures, defaults shown by `help`, docstrings with units, result
//! classes) is `python/peristalsis/__init__.py`; this crate is called only through it.

mod blocks;
mod commands;
mod convert;
mod errors;
mod fork;
mod sweep;
mod watch;

use pyo3::prelude::*;

/// The allocator of the command line (`crates/cli/src/main.rs`): it keeps freed pages for the
/// next vectors; the system allocator returns them to the kernel and a structured solve at
/// N = 10⁶ spends ~20 % of its time faulting them in again. Only Rust allocations of this
/// module go through it (NumPy arrays made from Rust vectors are freed by Rust).
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // single-threaded dense linear algebra, as the command line sets it in `main`: the same
    // input gives the same bits as `peristalsis` on this machine, at any thread count
    faer::set_global_parallelism(faer::Par::Seq);
    fork::register();
    let py = m.py();
    m.add("Error", py.get_type::<errors::Error>())?;
    m.add(
        "PeristalsisWarning",
        py.get_type::<errors::PeristalsisWarning>(),
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<commands::Output>()?;
    m.add_function(wrap_pyfunction!(commands::restore_output, m)?)?;
    m.add_function(wrap_pyfunction!(commands::compute, m)?)?;
    m.add_function(wrap_pyfunction!(commands::register_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(commands::run, m)?)?;
    m.add_function(wrap_pyfunction!(commands::time_library, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(blocks::v_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(blocks::g_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(blocks::dissipation_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(blocks::velocity_coefficients, m)?)?;
    Ok(())
}
