//! From the library's documents to Python objects: JSON values become dicts, lists and NumPy
//! arrays (a list of numbers is a 1-D array, a rectangular list of such lists a 2-D array; a JSON
//! `null` in a list of numbers, a value that is not finite, is NaN). The profiles' arrays are
//! moved out of the outcome into NumPy without a copy.

use forcelattice::engine::Profile;
use ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use pyo3::IntoPyObjectExt;
use serde_json::{Map, Value};

/// Keys whose values stay plain Python objects (lists, not arrays): the scenario, so that it can
/// be passed to `run` again.
const PLAIN_KEYS: [&str; 2] = ["scenario", "resolved"];

/// A JSON value as Python: objects as dicts (keys in the document's order), lists of numbers
/// as NumPy arrays (int64 when every element is an integer, else float64), other lists as lists.
pub fn value<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    match v {
        Value::Object(m) => Ok(object(py, m)?.into_any()),
        Value::Array(items) => {
            if let Some(a) = numeric_array(py, items)? {
                return Ok(a);
            }
            let list = PyList::empty(py);
            for item in items {
                list.append(value(py, item)?)?;
            }
            Ok(list.into_any())
        }
        other => plain(py, other),
    }
}

/// A JSON object as a dict, converted by [`value`] (its [`PLAIN_KEYS`] by [`plain`]).
pub fn object<'py>(py: Python<'py>, m: &Map<String, Value>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in m {
        let item = if PLAIN_KEYS.contains(&k.as_str()) {
            plain(py, v)?
        } else {
            value(py, v)?
        };
        d.set_item(k, item)?;
    }
    Ok(d)
}

/// A JSON value as plain Python objects (`json.loads` would give the same).
pub fn plain<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    match v {
        Value::Null => Ok(py.None().into_bound(py)),
        Value::Bool(b) => b.into_bound_py_any(py),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_bound_py_any(py)
            } else if let Some(u) = n.as_u64() {
                u.into_bound_py_any(py)
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_bound_py_any(py)
            }
        }
        Value::String(s) => s.into_bound_py_any(py),
        Value::Array(items) => {
            let list = PyList::empty(py);
            for item in items {
                list.append(plain(py, item)?)?;
            }
            Ok(list.into_any())
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, v) in m {
                d.set_item(k, plain(py, v)?)?;
            }
            Ok(d.into_any())
        }
    }
}

/// A number of a numeric list: an integer, a float, or `null` (not finite); `None` for anything
/// else.
fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::Null => Some(f64::NAN),
        _ => None,
    }
}

/// A non-empty list of numbers (with at least one number) as a 1-D array, or a rectangular list
/// of such lists as a 2-D float array; `None` when the list is not of that shape.
fn numeric_array<'py>(py: Python<'py>, items: &[Value]) -> PyResult<Option<Bound<'py, PyAny>>> {
    if items.is_empty() || items.iter().all(Value::is_null) {
        return Ok(None);
    }
    if items.iter().all(|v| v.is_i64()) {
        let ints: Vec<i64> = items.iter().filter_map(Value::as_i64).collect();
        return Ok(Some(ints.into_pyarray(py).into_any()));
    }
    if let Some(floats) = items.iter().map(number).collect::<Option<Vec<f64>>>() {
        return Ok(Some(floats.into_pyarray(py).into_any()));
    }
    // a matrix: every row a numeric list of one length
    let rows: Option<Vec<Vec<f64>>> = items
        .iter()
        .map(|r| r.as_array()?.iter().map(number).collect())
        .collect();
    let Some(rows) = rows else {
        return Ok(None);
    };
    let width = rows.first().map_or(0, Vec::len);
    if width == 0 || rows.iter().any(|r| r.len() != width) {
        return Ok(None);
    }
    let flat: Vec<f64> = rows.into_iter().flatten().collect();
    let Ok(m) = Array2::from_shape_vec((items.len(), width), flat) else {
        return Ok(None);
    };
    Ok(Some(m.into_pyarray(py).into_any()))
}

/// The per-site arrays of a profile, moved out of it (the profile is left with empty arrays).
fn take_arrays(p: &mut Profile) -> Vec<(&'static str, Vec<f64>)> {
    let mut out = vec![
        ("x", std::mem::take(&mut p.x)),
        ("sigma_zz", std::mem::take(&mut p.sigma_zz)),
        ("sigma_xz", std::mem::take(&mut p.sigma_xz)),
        ("force_z", std::mem::take(&mut p.force_z)),
        ("force_x", std::mem::take(&mut p.force_x)),
        ("cell_width", std::mem::take(&mut p.cell_width)),
    ];
    let optional = [
        ("sigma_zz_mean", p.sigma_zz_mean.take()),
        ("sigma_zz_stderr", p.sigma_zz_stderr.take()),
        ("sigma_xz_mean", p.sigma_xz_mean.take()),
        ("sigma_xz_stderr", p.sigma_xz_stderr.take()),
    ];
    out.extend(optional.into_iter().filter_map(|(k, v)| v.map(|v| (k, v))));
    out
}

/// A profile as a dict: the document's entry `json` (its scalars, `layer` and `z`, converted by
/// [`value`]) with the arrays moved out of `p` into NumPy without a copy (`p` is left with empty
/// arrays; the document's copies of them are not converted).
pub fn profile<'py>(py: Python<'py>, json: Value, p: &mut Profile) -> PyResult<Bound<'py, PyDict>> {
    let arrays = take_arrays(p);
    let mut rest = match json {
        Value::Object(m) => m,
        _ => Map::new(),
    };
    for (k, _) in &arrays {
        rest.remove(*k);
    }
    let d = object(py, &rest)?;
    for (k, v) in arrays {
        d.set_item(k, PyArray1::from_vec(py, v))?;
    }
    Ok(d)
}

/// A 2-D array as NumPy (moved, not copied).
pub fn matrix<'py>(py: Python<'py>, m: Array2<f64>) -> Bound<'py, PyAny> {
    m.into_pyarray(py).into_any()
}
