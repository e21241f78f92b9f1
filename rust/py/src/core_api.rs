//! Bindings of the core's test body (harmonic oscillator, bouncing ball, Coulomb block): the
//! exact-solution workhorse of the Python tests and the bouncing-ball demo.

use crate::convert::{finite, free_method_from, options, to_py_err};
use jetcore_core::hybrid::record::Recorder;
use jetcore_core::testsystems::{Oscillator, OscillatorParams};
use jetcore_core::{integrate, Method, Options, State};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The integrators every model accepts and the limits of their numbers (the same for every
/// model): `names`, `aliases` (alias -> name), `rtol`, `atol` (DOPRI5, RODAS) and `dt_ms` (the fixed
/// step of RK4 / Euler, ms) as (lowest, highest) allowed.
#[pyfunction]
fn integrators<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("names", Method::NAMES.to_vec())?;
    let aliases = PyDict::new(py);
    aliases.set_item("rk45", "dopri5")?;
    d.set_item("aliases", aliases)?;
    d.set_item("rtol", Method::RTOL_RANGE)?;
    d.set_item("atol", Method::ATOL_RANGE)?;
    d.set_item("dt_ms", Method::DT_MS_RANGE)?;
    Ok(d)
}

/// The core's resource limits: `max_steps` (accepted steps of one run), `prediction_max_steps`
/// (of one adaptive run inside a prediction of measured data: a fit, a diagnosis) and
/// `max_abs_voltage_V` (the largest |V| of a jet drive: a step, a trace sample, the steady state).
#[pyfunction]
fn limits<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("max_steps", Options::default().max_steps)?;
    d.set_item("prediction_max_steps", jetcore_core::solver::PREDICTION_MAX_ADAPTIVE_STEPS)?;
    d.set_item("max_abs_voltage_V", jetcore_core::models::jet::drive::MAX_ABS_VOLTAGE)?;
    Ok(d)
}

/// Simulate the test body m x'' = -k x - c x' + force - friction between optional stops.
/// Returns a dict of numpy arrays (t, x, v), the event log and the work counters.
#[pyfunction]
#[pyo3(signature = (*, x0, v0, t_end, mass=1.0, stiffness=0.0, damping=0.0, force=0.0, friction=0.0,
    lower=None, upper=None, e_lower=1.0, e_upper=1.0, rest_speed=1e-9,
    integrator="dopri5", rtol=1e-8, atol=1e-10, dt=1e-3, event_samples=4, sample_times=None))]
#[allow(clippy::too_many_arguments)]
fn simulate_oscillator<'py>(
    py: Python<'py>,
    x0: f64,
    v0: f64,
    t_end: f64,
    mass: f64,
    stiffness: f64,
    damping: f64,
    force: f64,
    friction: f64,
    lower: Option<f64>,
    upper: Option<f64>,
    e_lower: f64,
    e_upper: f64,
    rest_speed: f64,
    integrator: &str,
    rtol: f64,
    atol: f64,
    dt: f64,
    event_samples: usize,
    sample_times: Option<PyReadonlyArray1<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let t_end = finite("t_end", t_end)?;
    if t_end < 0.0 {
        return Err(PyValueError::new_err(format!("t_end = {} must be >= 0", jetcore_core::error::short(t_end))));
    }
    let method = free_method_from(integrator, rtol, atol, dt)?;
    let samples = match &sample_times {
        Some(a) => {
            let v = crate::convert::vec1("sample_times", a)?;
            if v.windows(2).any(|w| w[1] <= w[0]) {
                return Err(PyValueError::new_err("sample_times must be strictly increasing"));
            }
            v
        }
        None => Vec::new(),
    };
    let p = OscillatorParams { mass, stiffness, damping, force, friction, lower, upper, e_lower, e_upper, rest_speed };
    let mut sys = Oscillator::new(p, x0, v0).map_err(to_py_err)?;
    let opts = options(event_samples);
    let y0 = State::<2>::new(x0, v0);
    let (rec, sol, motion) = py
        .detach(move || {
            let mut rec = Recorder::new(true, samples);
            rec.start(0.0, &y0);
            let sol = integrate(&mut sys, 0.0, y0, t_end, method, &opts, &mut rec)?;
            rec.finish(&sol.y);
            Ok((rec, sol, sys.contact.motion))
        })
        .map_err(to_py_err)?;

    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&State<2>) -> f64, ys: &[State<2>]| ys.iter().map(f).collect::<Vec<f64>>();
    d.set_item("t", PyArray1::from_vec(py, rec.t.clone()))?;
    d.set_item("x", PyArray1::from_vec(py, col(&|y| y[0], &rec.y)))?;
    d.set_item("v", PyArray1::from_vec(py, col(&|y| y[1], &rec.y)))?;
    d.set_item("sample_x", PyArray1::from_vec(py, col(&|y| y[0], &rec.samples)))?;
    d.set_item("sample_v", PyArray1::from_vec(py, col(&|y| y[1], &rec.samples)))?;
    d.set_item("event_t", PyArray1::from_vec(py, rec.events.iter().map(|e| e.t).collect::<Vec<_>>()))?;
    d.set_item("event_kind", rec.events.iter().map(|e| e.label).collect::<Vec<_>>())?;
    d.set_item("event_x_before", PyArray1::from_vec(py, rec.events.iter().map(|e| e.before[0]).collect::<Vec<_>>()))?;
    d.set_item("event_v_before", PyArray1::from_vec(py, rec.events.iter().map(|e| e.before[1]).collect::<Vec<_>>()))?;
    d.set_item("event_x_after", PyArray1::from_vec(py, rec.events.iter().map(|e| e.after[0]).collect::<Vec<_>>()))?;
    d.set_item("event_v_after", PyArray1::from_vec(py, rec.events.iter().map(|e| e.after[1]).collect::<Vec<_>>()))?;
    d.set_item("t_final", sol.t)?;
    d.set_item("x_final", sol.y[0])?;
    d.set_item("v_final", sol.y[1])?;
    d.set_item("final_mode", format!("{motion:?}"))?;
    d.set_item("stats", crate::convert::stats_dict(py, &sol.stats)?)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate_oscillator, m)?)?;
    m.add_function(wrap_pyfunction!(integrators, m)?)?;
    m.add_function(wrap_pyfunction!(limits, m)?)?;
    Ok(())
}
