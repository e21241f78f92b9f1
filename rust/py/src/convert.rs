//! Conversions shared by every binding: integrator choice, error mapping, array checks.

use jetcore_core::error::short;
use jetcore_core::{Method, Options, SolveError, Stats};
use numpy::PyReadonlyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use jetcore_core::models::spec::ParamSpec;
use pyo3::types::{PyDict, PyList};

/// Map a core error to a Python exception: bad input is a `ValueError` (a fixed step beyond its
/// stability limit too: the step is the caller's choice), an integration failure a
/// `RuntimeError`; the message is the core's own.
pub fn to_py_err(e: SolveError) -> PyErr {
    match e {
        SolveError::InvalidInput(m) => PyValueError::new_err(m),
        e @ SolveError::UnstableStep { .. } => PyValueError::new_err(e.to_string()),
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// Build a [`Method`] from the Python-facing arguments and check it against the limits every
/// model shares ([`Method::check_limits`]); `dt_ms` is the fixed step in ms.
pub fn method_from(name: &str, rtol: f64, atol: f64, dt_ms: f64) -> PyResult<Method> {
    let m = Method::from_name(name, finite("rtol", rtol)?, finite("atol", atol)?, finite("dt_ms", dt_ms)?)
        .map_err(to_py_err)?;
    m.check_limits().map_err(to_py_err)?;
    Ok(m)
}

/// A [`Method`] for the test body, whose time unit is the caller's own: only the method's own
/// consistency is checked ([`Method::validate`]).
pub fn free_method_from(name: &str, rtol: f64, atol: f64, dt: f64) -> PyResult<Method> {
    let m = Method::from_name(name, rtol, atol, dt).map_err(to_py_err)?;
    m.validate().map_err(to_py_err)?;
    Ok(m)
}

/// Default options with a given number of interior event samples.
pub fn options(event_samples: usize) -> Options {
    Options { event_samples, ..Options::default() }
}

/// A 1-D float64 array as a Vec, with the array's name in every error.
pub fn vec1(name: &str, a: &PyReadonlyArray1<'_, f64>) -> PyResult<Vec<f64>> {
    let s = a
        .as_slice()
        .map_err(|_| PyValueError::new_err(format!("{name} must be a contiguous 1-D float64 array")))?;
    if let Some(i) = s.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!("{name}[{i}] = {} is not a finite number", short(s[i]))));
    }
    Ok(s.to_vec())
}

/// Check a scalar is finite.
pub fn finite(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PyValueError::new_err(format!("{name} = {} is not a finite number", short(v))))
    }
}

/// The solver's work counters as a dict (n_rhs, n_steps, n_accepted, n_rejected, n_events, and
/// RODAS's n_jac, n_lu).
pub fn stats_dict<'py>(py: Python<'py>, s: &Stats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("n_rhs", s.n_rhs)?;
    d.set_item("n_steps", s.n_steps)?;
    d.set_item("n_accepted", s.n_accepted)?;
    d.set_item("n_rejected", s.n_rejected)?;
    d.set_item("n_events", s.n_events)?;
    d.set_item("n_jac", s.n_jac)?;
    d.set_item("n_lu", s.n_lu)?;
    Ok(d)
}

/// Parameter specs as a list of dicts: name, symbol, unit, default, lo, lo_open, hi, range,
/// effect, doc.
pub fn specs_list<'py>(py: Python<'py>, specs: &[ParamSpec]) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for s in specs {
        let d = PyDict::new(py);
        d.set_item("name", s.name)?;
        d.set_item("symbol", s.symbol)?;
        d.set_item("unit", s.unit)?;
        d.set_item("default", s.default)?;
        d.set_item("lo", s.lo)?;
        d.set_item("lo_open", s.lo_open)?;
        d.set_item("hi", s.hi)?;
        d.set_item("range", s.range_text())?;
        d.set_item("effect", s.effect)?;
        d.set_item("doc", s.doc)?;
        out.append(d)?;
    }
    Ok(out)
}
