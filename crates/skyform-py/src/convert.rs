//! Conversions between Python objects and the core's types: TOML values for
//! `Scenario.set`, float arrays in and out, JSON documents as Python objects.

use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A Python value as a TOML value (bool, int, float, str, list/tuple, dict).
pub fn to_toml(path: &str, v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v.extract::<i64>().map(toml::Value::Integer).map_err(|_| {
            PyValueError::new_err(format!("{path}: the integer {v} does not fit in 64 bits"))
        });
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = v.try_iter()?.collect::<PyResult<_>>()?;
        return items
            .iter()
            .map(|x| to_toml(path, x))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!("{path}: table keys must be strings, not {k}"))
            })?;
            t.insert(key.clone(), to_toml(&format!("{path}.{key}"), &x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    // numpy scalars and arrays: ints through __index__, floats through __float__, arrays
    // through tolist()
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) && (plain.is_instance_of::<PyList>() || !plain.hasattr("tolist")?) {
            return to_toml(path, &plain);
        }
    }
    Err(PyTypeError::new_err(format!(
        "{path}: cannot set a value of type {}; use bool, int, float, str, list or dict",
        v.get_type().name()?
    )))
}

/// Any array-like as a C-contiguous float64 array (ints, lists and read-only arrays
/// accepted) with its shape.
pub fn floats(v: &Bound<'_, PyAny>, what: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let np = v.py().import("numpy")?;
    let a = np
        .call_method1("ascontiguousarray", (v,))
        .and_then(|a| a.call_method1("astype", ("float64",)))
        .map_err(|e| PyTypeError::new_err(format!("{what}: not an array of numbers ({e})")))?;
    let a = a
        .cast_into::<numpy::PyArrayDyn<f64>>()
        .map_err(|_| PyTypeError::new_err(format!("{what}: not an array of float64 numbers")))?;
    let shape = a.shape().to_vec();
    let ro = a
        .try_readonly()
        .map_err(|e| PyValueError::new_err(format!("{what}: the array cannot be read ({e})")))?;
    let data = ro
        .as_slice()
        .map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?
        .to_vec();
    if let Some(k) = data.iter().position(|x| !x.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "{what}: element {k} (flat index) is {}; every value must be finite",
            data[k]
        )));
    }
    Ok((data, shape))
}

/// A float array of `shape` from row-major data.
pub fn array<'py>(py: Python<'py>, data: Vec<f64>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray1::from_vec(py, data).reshape(shape)?.into_any())
}

/// A JSON document as Python objects (`json.loads`), so that dicts equal the files the
/// command line writes with the same serializer.
pub fn json<'py, T: serde::Serialize>(py: Python<'py>, value: &T) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| PyValueError::new_err(format!("cannot convert to JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}
