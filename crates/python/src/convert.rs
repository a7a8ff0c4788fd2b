//! Values across the edge. In: Python arguments as TOML values (what a scenario file would
//! hold, so that serde applies the library's defaults and checks). Out: a JSON summary as
//! Python objects, either exactly as JSON (`to_dict`) or as attributes (numeric arrays as
//! NumPy arrays, `"inf"` as `math.inf`), and CSV tables as NumPy columns.

use numpy::ndarray::Array2;
use numpy::{PyArray1, PyArray2};
use peristalsis::output::{INTEGER_COLUMNS, Table};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Value};

/// The TOML value of the Python argument `name` (None: the argument was left at its default,
/// so the key is left out and serde's default applies). NumPy arrays and scalars go through
/// `tolist()`; paths through `os.fspath`.
pub fn to_toml(v: &Bound<'_, PyAny>, name: &str) -> PyResult<Option<toml::Value>> {
    if v.is_none() {
        return Ok(None);
    }
    // exact types first: the common case costs one type check
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(Some(toml::Value::Boolean(b.is_true())));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Some(toml::Value::Float(v.extract::<f64>()?)));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(Some(toml::Value::Integer(i))),
            Err(_) => Err(crate::errors::message(format!(
                "argument `{name}`: {} is too large (integers are 64-bit)",
                v.str()?
            ))),
        };
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Some(toml::Value::String(s.to_cow()?.into_owned())));
    }
    if let Ok(l) = v.cast::<PyList>() {
        return array(l.iter(), name);
    }
    if let Ok(t) = v.cast::<PyTuple>() {
        return array(t.iter(), name);
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, x) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("argument `{name}`: table keys must be strings"))
            })?;
            if let Some(x) = to_toml(&x, &format!("{name}.{key}"))? {
                table.insert(key.replace('_', "-"), x);
            }
        }
        return Ok(Some(toml::Value::Table(table)));
    }
    // NumPy arrays and scalars (np.float32, np.int64, np.bool_): their Python equivalents
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return to_toml(&plain, name);
        }
    }
    let py = v.py();
    let os = py.import("os")?;
    if v.is_instance(&os.getattr("PathLike")?)? {
        let path = os.call_method1("fspath", (v,))?;
        return to_toml(&path, name);
    }
    if v.hasattr("__index__")? {
        return to_toml(&v.call_method0("__index__")?, name);
    }
    if v.hasattr("__float__")? {
        return to_toml(&v.call_method0("__float__")?, name);
    }
    Err(PyTypeError::new_err(format!(
        "argument `{name}`: a {} is not a number, string, bool, sequence or path",
        v.get_type().name()?
    )))
}

fn array<'py>(
    items: impl Iterator<Item = Bound<'py, PyAny>>,
    name: &str,
) -> PyResult<Option<toml::Value>> {
    let mut out = Vec::new();
    for (i, x) in items.enumerate() {
        match to_toml(&x, &format!("{name}[{i}]"))? {
            Some(x) => out.push(x),
            None => {
                return Err(PyTypeError::new_err(format!(
                    "argument `{name}`: entry {i} is None"
                )));
            }
        }
    }
    Ok(Some(toml::Value::Array(out)))
}

/// The JSON value as plain Python objects: what `json.loads` of the command line's output
/// gives (integers stay `int`, numbers with a fraction or exponent `float`).
pub fn plain<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => number(py, n)?,
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let items: Vec<Bound<'py, PyAny>> =
                a.iter().map(|x| plain(py, x)).collect::<PyResult<_>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => plain_object(py, m)?.into_any(),
    })
}

pub fn plain_object<'py>(py: Python<'py>, m: &Map<String, Value>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, x) in m {
        d.set_item(k, plain(py, x)?)?;
    }
    Ok(d)
}

fn number<'py>(py: Python<'py>, n: &serde_json::Number) -> PyResult<Bound<'py, PyAny>> {
    if let Some(i) = n.as_i64() {
        Ok(i.into_pyobject(py)?.into_any())
    } else if let Some(u) = n.as_u64() {
        Ok(u.into_pyobject(py)?.into_any())
    } else {
        Ok(PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any())
    }
}

/// The JSON object as attributes: numeric arrays as NumPy arrays (`int64` when every entry is
/// a JSON integer, else `float64`; an array of equally long numeric arrays as a 2-D array),
/// the string `"inf"` (how the JSON writes p = ∞) as `math.inf`, nested objects as
/// `record(dict)` (the Python layer's `Record`) of the same kind.
pub fn attrs<'py>(
    record: &Bound<'py, PyAny>,
    m: &Map<String, Value>,
) -> PyResult<Bound<'py, PyDict>> {
    let py = record.py();
    let d = PyDict::new(py);
    for (k, x) in m {
        d.set_item(k, attr_named(record, k, x)?)?;
    }
    Ok(d)
}

/// The field `name` of an object as an attribute (see [`attrs`]).
pub fn attr_named<'py>(
    record: &Bound<'py, PyAny>,
    name: &str,
    x: &Value,
) -> PyResult<Bound<'py, PyAny>> {
    match x {
        Value::Array(a) if a.is_empty() && INTEGER_ARRAYS.contains(&name) => {
            Ok(PyArray1::<i64>::zeros(record.py(), 0, false).into_any())
        }
        _ => attr(record, x),
    }
}

/// Arrays of integers that may be empty (an empty JSON array has no type): `int64` always.
/// Other empty arrays are `float64`.
pub const INTEGER_ARRAYS: [&str; 2] = ["active_margins", "passive"];

fn attr<'py>(record: &Bound<'py, PyAny>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    let py = record.py();
    match v {
        Value::String(s) if s == "inf" => Ok(PyFloat::new(py, f64::INFINITY).into_any()),
        Value::String(s) if s == "-inf" => Ok(PyFloat::new(py, f64::NEG_INFINITY).into_any()),
        Value::Array(a) => {
            if let Some(arr) = numeric_array(py, a)? {
                return Ok(arr);
            }
            let items: Vec<Bound<'py, PyAny>> =
                a.iter().map(|x| attr(record, x)).collect::<PyResult<_>>()?;
            Ok(PyList::new(py, items)?.into_any())
        }
        Value::Object(m) => record.call1((attrs(record, m)?,)),
        other => plain(py, other),
    }
}

/// Whether every number in `v` is finite (the command line refuses to print anything else).
pub fn finite(v: &Value) -> bool {
    match v {
        Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        Value::Null => false,
        Value::Array(a) => a.iter().all(finite),
        Value::Object(o) => o.values().all(finite),
        _ => true,
    }
}

/// A 1-D float64 array: small ones copied into NumPy's own memory (no owner object to make),
/// large ones handed over without a copy.
fn vector<'py>(py: Python<'py>, v: Vec<f64>) -> Bound<'py, PyAny> {
    if v.len() <= 4096 {
        PyArray1::from_slice(py, &v).into_any()
    } else {
        PyArray1::from_vec(py, v).into_any()
    }
}

fn is_integer(v: &Value) -> bool {
    matches!(v, Value::Number(n) if !n.is_f64())
}

/// A NumPy array for a JSON array of numbers (1-D) or of equally long arrays of numbers
/// (2-D); None for anything else.
fn numeric_array<'py>(py: Python<'py>, a: &[Value]) -> PyResult<Option<Bound<'py, PyAny>>> {
    if a.iter().all(Value::is_number) {
        if !a.is_empty() && a.iter().all(is_integer) {
            let v: Vec<i64> = a.iter().map(|x| x.as_i64().unwrap_or(i64::MAX)).collect();
            return Ok(Some(PyArray1::from_vec(py, v).into_any()));
        }
        let v: Vec<f64> = a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
        return Ok(Some(vector(py, v)));
    }
    let Some(Value::Array(first)) = a.first() else {
        return Ok(None);
    };
    let cols = first.len();
    let rect = a.iter().all(|r| match r {
        Value::Array(r) => r.len() == cols && r.iter().all(Value::is_number),
        _ => false,
    });
    if !rect || cols == 0 {
        return Ok(None);
    }
    let rows = a.len();
    let integer = a
        .iter()
        .all(|r| r.as_array().is_some_and(|r| r.iter().all(is_integer)));
    let flat = a.iter().flat_map(|r| r.as_array().into_iter().flatten());
    if integer {
        let v: Vec<i64> = flat.map(|x| x.as_i64().unwrap_or(i64::MAX)).collect();
        let m = Array2::from_shape_vec((rows, cols), v).expect("rectangular");
        Ok(Some(PyArray2::from_owned_array(py, m).into_any()))
    } else {
        let v: Vec<f64> = flat.map(|x| x.as_f64().unwrap_or(f64::NAN)).collect();
        let m = Array2::from_shape_vec((rows, cols), v).expect("rectangular");
        Ok(Some(PyArray2::from_owned_array(py, m).into_any()))
    }
}

/// A CSV table as a dict of columns in header order: `int64` for the columns that count
/// things ([`INTEGER_COLUMNS`]: segment, harmonic, rank), `float64` for the others.
pub fn table_columns<'py>(py: Python<'py>, t: &Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (j, name) in t.header.iter().enumerate() {
        let col = t.rows.iter().map(|r| r.get(j).copied().unwrap_or(f64::NAN));
        if INTEGER_COLUMNS.contains(&name.as_str()) {
            d.set_item(
                name,
                PyArray1::from_vec(py, col.map(|x| x as i64).collect()),
            )?;
        } else {
            d.set_item(name, PyArray1::from_vec(py, col.collect()))?;
        }
    }
    Ok(d)
}
