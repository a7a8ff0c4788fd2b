//! The building blocks of the small-deformation theory as NumPy arrays: `V`, `G = D(0) + wI`,
//! the exact `D(ε)` and the velocity coefficients `v(ε), q(ε)` of eq. (11), from the physics
//! crates (the same closed forms and code as every command).

use crate::errors;
use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1};
use peristalsis::args::PValue;
use peristalsis_dynamics::Crawler;
use peristalsis_friction::PModel;
use peristalsis_optim::OptimError;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyString};

/// `p`: a number ≥ 0 or `"inf"` / `math.inf`, as the commands take it.
fn friction(p: &Bound<'_, PyAny>) -> PyResult<PModel> {
    let v = if let Ok(s) = p.cast::<PyString>() {
        s.to_cow()?
            .parse::<PValue>()
            .map_err(|e| errors::message(format!("argument `p`: {e}")))?
            .0
    } else if p.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(
            "argument `p`: a number ≥ 0 or \"inf\", not a bool",
        ));
    } else {
        p.extract::<f64>()
            .map_err(|_| PyTypeError::new_err("argument `p`: a number ≥ 0 or \"inf\""))?
    };
    PModel::new(v).map_err(|e| errors::message(format!("argument `p`: {e}")))
}

/// An error of the physics crates, naming the Python argument (`n` where the library says
/// `segments`, `eps` where the length comes from the strain vector).
fn optim_error(e: OptimError, segments_name: &str) -> PyErr {
    match e {
        OptimError::InvalidParameter {
            name,
            value,
            allowed,
        } => {
            let (name, shown) = if name == "segments" {
                let shown = if segments_name == "eps" {
                    format!("len(eps) = {value}")
                } else {
                    format!("{segments_name} = {value}")
                };
                (segments_name, shown)
            } else {
                (name, format!("{name} = {value:?}"))
            };
            errors::message(format!(
                "argument `{name}`: {shown} is not allowed: {allowed}"
            ))
        }
        other => errors::message(other.to_string()),
    }
}

fn matrix<'py>(py: Python<'py>, m: &faer::Mat<f64>) -> Bound<'py, PyArray2<f64>> {
    let (r, c) = (m.nrows(), m.ncols());
    let a = Array2::from_shape_fn((r, c), |(i, j)| m[(i, j)]);
    PyArray2::from_owned_array(py, a)
}

/// `V = skw(∂v/∂ε at ε = 0)` (N×N), closed form of Appendix A.
#[pyfunction]
pub fn v_matrix<'py>(
    py: Python<'py>,
    n: usize,
    length: f64,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let f = friction(p)?;
    let m = peristalsis_optim::v_matrix(n, length, f).map_err(|e| optim_error(e, "n"))?;
    Ok(matrix(py, &m))
}

/// `G = D(0) + w I` (N×N), closed form of section 3.2.
#[pyfunction]
pub fn g_matrix<'py>(
    py: Python<'py>,
    n: usize,
    length: f64,
    w: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let m = peristalsis_optim::g_matrix(n, length, w).map_err(|e| optim_error(e, "n"))?;
    Ok(matrix(py, &m))
}

fn crawler(n: usize, length: f64, p: &Bound<'_, PyAny>, mu: f64) -> PyResult<Crawler> {
    Crawler::new(n, length, friction(p)?, mu).map_err(|e| {
        let text = e.to_string();
        let text = text.replace("segments = 0", "len(eps) = 0");
        errors::message(text)
    })
}

/// The exact dissipation matrix `D(ε)` (N×N, divided by μ) of an admissible strain vector.
#[pyfunction]
pub fn dissipation_matrix<'py>(
    py: Python<'py>,
    eps: PyReadonlyArray1<'py, f64>,
    length: f64,
    p: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let eps = eps.as_array().to_vec();
    let c = crawler(eps.len(), length, p, 1.0)?;
    let m = py
        .detach(|| peristalsis_optim::dissipation_matrix(&c, &eps))
        .map_err(|e| optim_error(e, "eps"))?;
    Ok(matrix(py, &m))
}

/// `v(ε)` (N) and `q(ε)` of eq. (11): `ẋ0 = v(ε)·ε̇ + q(ε) F_e`.
#[pyfunction]
#[pyo3(signature = (eps, length, p, mu=1.0))]
pub fn velocity_coefficients<'py>(
    py: Python<'py>,
    eps: PyReadonlyArray1<'py, f64>,
    length: f64,
    p: &Bound<'py, PyAny>,
    mu: f64,
) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    let eps = eps.as_array().to_vec();
    let c = crawler(eps.len(), length, p, mu)?;
    let mut v = vec![0.0; eps.len()];
    let q = c
        .velocity_coefficients(&eps, &mut v)
        .map_err(|e| errors::message(e.to_string()))?;
    Ok((PyArray1::from_vec(py, v), q))
}
