//! Conversions between Python values and the Rust crates' values.
//!
//! This module owns the numpy conversions (faer columns and matrices to
//! `float64` arrays, array-likes to checked columns) and the translation of
//! a Python mapping into TOML text, so that a scenario given as a dict goes
//! through the very parser and validation of a scenario file.

use faer::{Col, ColRef, MatRef};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike1, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyMapping, PyString, PyTuple};

/// A column as a new 1-D array.
pub fn col<'py>(py: Python<'py>, c: ColRef<'_, f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_iter(py, c.iter().copied())
}

/// A slice as a new 1-D array.
pub fn vec1<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, v)
}

/// A matrix as a new 2-D array (C order).
pub fn mat<'py>(py: Python<'py>, m: MatRef<'_, f64>) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(
        py,
        Array2::from_shape_fn((m.nrows(), m.ncols()), |(i, j)| m[(i, j)]),
    )
}

/// Row-major rows (all of length `ncols`) as a new 2-D array.
pub fn rows<'py>(py: Python<'py>, r: &[Vec<f64>], ncols: usize) -> Bound<'py, PyArray2<f64>> {
    PyArray2::from_owned_array(py, Array2::from_shape_fn((r.len(), ncols), |(i, j)| r[i][j]))
}

/// The `parallel` argument: `False` or `"sequential"` (one mode after the
/// other), `True` or `"auto"` (rayon only where a measurement from x0 finds it
/// faster, as `rmpc simulate --parallel`), `"rayon"` (always the pool);
/// `ValueError` naming the argument otherwise.
pub fn parallelism_arg(obj: &Bound<'_, PyAny>) -> PyResult<anytime::Parallelism> {
    use anytime::Parallelism;
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(if b.is_true() { Parallelism::Auto } else { Parallelism::Sequential });
    }
    if let Ok(s) = obj.cast::<PyString>() {
        match s.to_cow()?.as_ref() {
            "sequential" => return Ok(Parallelism::Sequential),
            "auto" => return Ok(Parallelism::Auto),
            "rayon" => return Ok(Parallelism::Rayon),
            _ => {}
        }
    }
    Err(PyValueError::new_err(format!(
        "parallel: {} is not one of False, True, \"sequential\", \"auto\", \"rayon\"",
        obj.repr()?
    )))
}

/// A 1-D array-like of `n` finite numbers as a column; `ValueError`
/// naming `what` otherwise.
pub fn vector_arg(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Col<f64>> {
    let mut out = Col::zeros(n);
    fill_vector(obj, what, &mut out)?;
    Ok(out)
}

/// [`vector_arg`] that lets NaN and infinite entries through (the
/// controller treats them as an estimate fault).
pub fn vector_arg_nonfinite(obj: &Bound<'_, PyAny>, what: &str, n: usize) -> PyResult<Col<f64>> {
    let mut out = Col::zeros(n);
    fill(obj, what, &mut out, false)?;
    Ok(out)
}

/// [`vector_arg`] into an existing column of length `n` (no allocation for
/// a contiguous `float64` array).
pub fn fill_vector(obj: &Bound<'_, PyAny>, what: &str, out: &mut Col<f64>) -> PyResult<()> {
    fill(obj, what, out, true)
}

fn fill(obj: &Bound<'_, PyAny>, what: &str, out: &mut Col<f64>, finite: bool) -> PyResult<()> {
    let n = out.nrows();
    let mut copy = |s: &[f64]| -> PyResult<()> {
        if s.len() != n {
            return Err(PyValueError::new_err(format!(
                "{what} must have {n} entries, found {}",
                s.len()
            )));
        }
        for (i, &v) in s.iter().enumerate() {
            if finite && !v.is_finite() {
                return Err(PyValueError::new_err(format!("{what}[{i}] is not finite ({v})")));
            }
            out[i] = v;
        }
        Ok(())
    };
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let ro = a.try_readonly().map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?;
        if let Ok(s) = ro.as_slice() {
            return copy(s);
        }
        let v: Vec<f64> = ro.as_array().iter().copied().collect();
        return copy(&v);
    }
    let a: PyArrayLike1<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|_| PyValueError::new_err(format!("{what} must be a 1-D array of {n} numbers")))?;
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    copy(&v)
}

/// A Python value (dict, list, tuple, numpy array or scalar, str,
/// `os.PathLike`, bool, int, float) as a TOML value; `path` names the key
/// in errors.
pub fn to_toml(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    let py = obj.py();
    if obj.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        let v: i64 = obj
            .extract()
            .map_err(|_| PyValueError::new_err(format!("`{path}`: integer out of range")))?;
        return Ok(toml::Value::Integer(v));
    }
    if obj.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(obj.extract()?));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(obj.extract()?));
    }
    if let Ok(m) = obj.cast::<PyMapping>() {
        return table(m, path).map(toml::Value::Table);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut out = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            out.push(to_toml(&item?, &format!("{path}[{i}]"))?);
        }
        return Ok(toml::Value::Array(out));
    }
    let os = py.import("os")?;
    if obj.is_instance(&os.getattr("PathLike")?)? {
        let s: String = os.call_method1("fspath", (obj,))?.extract()?;
        return Ok(toml::Value::String(s));
    }
    // numpy arrays and scalars (and anything else with `tolist`/`item`).
    for method in ["tolist", "item"] {
        if obj.hasattr(method)? {
            let plain = obj.call_method0(method)?;
            if !plain.is(obj) {
                return to_toml(&plain, path);
            }
        }
    }
    if obj.is_none() {
        return Err(PyValueError::new_err(format!(
            "`{path}`: None has no TOML equivalent (leave the key out for its default)"
        )));
    }
    Err(PyTypeError::new_err(format!(
        "`{path}`: cannot use a value of type {} in a scenario",
        obj.get_type().name()?
    )))
}

fn table(m: &Bound<'_, PyMapping>, path: &str) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for item in m.items()?.iter() {
        let (k, v): (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract()?;
        let key: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!("`{path}`: keys must be strings, found {k}"))
        })?;
        let sub = if path.is_empty() { key.clone() } else { format!("{path}.{key}") };
        t.insert(key, to_toml(&v, &sub)?);
    }
    Ok(t)
}

/// A TOML value as plain Python values (dict, list, str, int, float, bool).
pub fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => PyString::new(py, s).into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(f) => PyFloat::new(py, *f).into_any(),
        toml::Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        toml::Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_toml(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A JSON text as Python values (through the standard `json` module).
pub fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}
