//! Bindings of the needle-free jet injector (paper 000): parameters, one shot, sweeps, the
//! closed-form steady state. Thin: convert, release the GIL around the Rust work, map errors.
//! Everything crosses in SI (s, V, m, Pa, m^3); `jetcore.jet` converts to ms, mm, MPa, uL.

use crate::convert::{finite, method_from, to_py_err, vec1};
use jetcore_core::models::jet::{
    self as jet, shot::default_atol, Drive, FrictionModel, JetInjector, JetParams, ShotSummary, SimOptions, Trajectory,
    PARAM_SPECS,
};
use jetcore_core::SolveError;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

/// Parameters from a dict {name: float} over the defaults. Unknown names and non-numbers are a
/// TypeError; a value out of its range, or parameters that do not fit together, a ValueError.
pub(crate) fn params_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<JetParams> {
    let mut p = JetParams::default();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let name: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "parameter names must be str, got {}",
                    k.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            if JetParams::spec(&name).is_none() {
                return Err(PyTypeError::new_err(format!(
                    "unknown jet-injector parameter {name:?}; known: {}",
                    JetParams::names().collect::<Vec<_>>().join(", ")
                )));
            }
            let value: f64 = v.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "parameter {name} must be a real number, got {}",
                    v.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            p.set(&name, value).map_err(to_py_err)?;
        }
    }
    p.validate().map_err(to_py_err)?;
    Ok(p)
}

fn params_dict<'py>(py: Python<'py>, p: &JetParams) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for s in PARAM_SPECS {
        d.set_item(s.name, p.get(s.name).unwrap_or(f64::NAN))?;
    }
    Ok(d)
}

pub(crate) fn friction_from(name: &str) -> PyResult<FrictionModel> {
    FrictionModel::from_name(name).map_err(to_py_err)
}

/// The drive: a sampled trace if both arrays are given, else a step.
pub(crate) fn drive_from(
    voltage: f64,
    duration_s: f64,
    trace_t_s: Option<Vec<f64>>,
    trace_v: Option<Vec<f64>>,
) -> PyResult<Drive> {
    match (trace_t_s, trace_v) {
        (Some(t), Some(v)) => Drive::samples(&t, &v).map_err(to_py_err),
        (None, None) => Drive::step(voltage, duration_s).map_err(to_py_err),
        _ => Err(PyValueError::new_err("a voltage trace needs both its times and its voltages")),
    }
}

fn trajectory_dict<'py>(py: Python<'py>, tr: &Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, col) in tr.columns() {
        d.set_item(name, PyArray1::from_slice(py, col))?;
    }
    Ok(d)
}

/// A summary in SI; undefined quantities are None.
fn summary_dict<'py>(py: Python<'py>, s: &ShotSummary) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("time_to_first_jet_s", s.time_to_first_jet_s)?;
    d.set_item("peak_jet_speed_m_s", s.peak_jet_speed_m_s)?;
    d.set_item("time_of_peak_jet_s", s.time_of_peak_jet_s)?;
    d.set_item("steady_jet_speed_m_s", s.steady_jet_speed_m_s)?;
    d.set_item("delivered_volume_m3", s.delivered_volume_m3)?;
    d.set_item("peak_pressure_Pa", s.peak_pressure_pa)?;
    d.set_item("peak_current_A", s.peak_current_a)?;
    d.set_item("max_tip_advance_m", s.max_tip_advance_m)?;
    d.set_item("tip_advance_at_pulse_end_m", s.tip_advance_at_pulse_end_m)?;
    d.set_item("refill_volume_m3", s.refill_volume_m3)?;
    d.set_item("final_time_s", s.final_time_s)?;
    Ok(d)
}

/// Every parameter: name, paper symbol, unit, default, allowed range, effect, source.
#[pyfunction]
fn jet_param_specs<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    crate::convert::specs_list(py, PARAM_SPECS)
}

/// The default parameter set (docs/models/jet.md), every effect at its null value.
#[pyfunction]
fn jet_default_params<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    params_dict(py, &JetParams::default())
}

/// Validate a parameter dict over the defaults; returns the full validated set.
#[pyfunction]
#[pyo3(signature = (params=None))]
fn jet_validate_params<'py>(py: Python<'py>, params: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(params)?;
    params_dict(py, &p)
}

/// One shot. Drive: a step (`voltage` V for `duration_s`) or a sampled trace
/// (`trace_t_s`, `trace_v`). Returns a dict: `steps` / `samples` (dicts of SI arrays or None),
/// `event_t_s`, `event_label`, `summary`, `final_state`, `stopped_early`, `stats`, `energy`.
#[pyfunction]
#[pyo3(signature = (params=None, *, voltage=304.0, duration_s=0.025, trace_t_s=None, trace_v=None, t_end_s=0.035,
    friction="regularized", integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1e-4, sample_times_s=None,
    record_steps=true, energy=false, first_jet_threshold_m_s=1.0))]
#[allow(clippy::too_many_arguments)]
fn jet_simulate<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyDict>>,
    voltage: f64,
    duration_s: f64,
    trace_t_s: Option<PyReadonlyArray1<'py, f64>>,
    trace_v: Option<PyReadonlyArray1<'py, f64>>,
    t_end_s: f64,
    friction: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    sample_times_s: Option<PyReadonlyArray1<'py, f64>>,
    record_steps: bool,
    energy: bool,
    first_jet_threshold_m_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(params)?;
    let fr = friction_from(friction)?;
    let tt = trace_t_s.as_ref().map(|a| vec1("voltage trace times", a)).transpose()?;
    let tv = trace_v.as_ref().map(|a| vec1("voltage trace volts", a)).transpose()?;
    let drive = drive_from(voltage, duration_s, tt, tv)?;
    let atol = finite("atol", atol.unwrap_or(default_atol(rtol)))?;
    let mut opts = SimOptions::new(finite("t_end", t_end_s)?, rtol);
    opts.method = method_from(integrator, rtol, atol, dt_ms)?.in_time_unit(1e-3);
    opts.record_steps = record_steps;
    opts.sample_times_s = sample_times_s.as_ref().map(|a| vec1("sample_times", a)).transpose()?.unwrap_or_default();
    opts.energy_audit = energy;
    opts.first_jet_threshold_m_s = first_jet_threshold_m_s;
    let model = JetInjector::new(p, drive, fr).map_err(to_py_err)?;
    let shot = py.detach(move || jet::simulate(&model, &opts)).map_err(to_py_err)?;

    let d = PyDict::new(py);
    d.set_item("steps", shot.steps.as_ref().map(|t| trajectory_dict(py, t)).transpose()?)?;
    d.set_item("samples", shot.samples.as_ref().map(|t| trajectory_dict(py, t)).transpose()?)?;
    d.set_item("event_t_s", PyArray1::from_vec(py, shot.events.iter().map(|e| e.t_s).collect::<Vec<_>>()))?;
    d.set_item("event_label", shot.events.iter().map(|e| e.label).collect::<Vec<_>>())?;
    d.set_item("summary", summary_dict(py, &shot.summary)?)?;
    let f = shot.final_state;
    let fs = PyDict::new(py);
    for (name, v) in jet::state::STATE_NAMES.iter().zip([
        f.current_a,
        f.coil_pos_m,
        f.coil_vel_m_s,
        f.tip_pos_m,
        f.tip_vel_m_s,
        f.pressure_pa,
        f.delivered_m3,
        f.eddy_force_n,
        f.semi_1_a,
        f.semi_2_a,
    ]) {
        fs.set_item(*name, v)?;
    }
    d.set_item("final_state", fs)?;
    d.set_item("stopped_early", shot.stopped_early)?;
    d.set_item("stats", crate::convert::stats_dict(py, &shot.stats)?)?;
    match shot.energy {
        Some(e) => {
            let ed = PyDict::new(py);
            for (k, v) in [
                ("electrical_input_J", e.electrical_input),
                ("extra_input_J", e.extra_input),
                ("resistive_loss_J", e.resistive_loss),
                ("semi_inductance_loss_J", e.semi_inductance_loss),
                ("eddy_lag_work_J", e.eddy_lag_work),
                ("coil_damping_loss_J", e.coil_damping_loss),
                ("piston_damping_loss_J", e.piston_damping_loss),
                ("friction_loss_J", e.friction_loss),
                ("jet_outflow_J", e.jet_outflow),
                ("jet_kinetic_flux_J", e.jet_kinetic_flux),
                ("delta_magnetic_J", e.delta_magnetic),
                ("delta_semi_inductance_J", e.delta_semi_inductance),
                ("delta_kinetic_J", e.delta_kinetic),
                ("delta_spring_J", e.delta_spring),
                ("delta_fluid_J", e.delta_fluid),
                ("reset_jumps_J", e.reset_jumps),
                ("creep_inertia_J", e.creep_inertia),
                ("residual_J", e.residual),
            ] {
                ed.set_item(k, v)?;
            }
            d.set_item("energy", ed)?;
        }
        None => d.set_item("energy", py.None())?,
    }
    Ok(d)
}

/// Step responses over parameter sets x voltages (parameter-major), in parallel. One entry per
/// item: its summary dict (SI), or the error message (str) of that item alone.
#[pyfunction]
#[pyo3(signature = (param_sets, voltages, *, duration_s=0.025, t_end_s=0.035, friction="regularized",
    integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1e-4, parallel=true))]
#[allow(clippy::too_many_arguments)]
fn jet_sweep_step<'py>(
    py: Python<'py>,
    param_sets: Vec<Bound<'py, PyDict>>,
    voltages: PyReadonlyArray1<'py, f64>,
    duration_s: f64,
    t_end_s: f64,
    friction: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    parallel: bool,
) -> PyResult<Bound<'py, PyList>> {
    let sets = param_sets.iter().map(|d| params_from(Some(d))).collect::<PyResult<Vec<_>>>()?;
    let volts = vec1("voltages", &voltages)?;
    let fr = friction_from(friction)?;
    let atol = finite("atol", atol.unwrap_or(default_atol(rtol)))?;
    let method = method_from(integrator, rtol, atol, dt_ms)?.in_time_unit(1e-3);
    let t_end = finite("t_end", t_end_s)?;
    let solver = jetcore_core::Options::default();
    let results: Vec<Result<ShotSummary, SolveError>> =
        py.detach(move || jet::sweep_step_voltages(&sets, &volts, duration_s, t_end, fr, method, &solver, parallel));
    let out = PyList::empty(py);
    for r in &results {
        match r {
            Ok(s) => out.append(summary_dict(py, s)?)?,
            Err(e) => out.append(e.to_string())?,
        }
    }
    Ok(out)
}

/// The steady sliding state at constant `voltage` (closed form, SI).
#[pyfunction]
#[pyo3(signature = (params=None, voltage=304.0))]
fn jet_steady_state<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyDict>>,
    voltage: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(params)?;
    let s = jet::steady_state(&p, voltage).map_err(to_py_err)?;
    let d = PyDict::new(py);
    d.set_item("jet_speed_m_s", s.jet_speed_m_s)?;
    d.set_item("pressure_Pa", s.pressure_pa)?;
    d.set_item("slide_speed_m_s", s.slide_speed_m_s)?;
    d.set_item("current_A", s.current_a)?;
    d.set_item("tip_compression_m", s.tip_compression_m)?;
    d.set_item("flow_m3_s", s.flow_m3_s)?;
    Ok(d)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(jet_param_specs, m)?)?;
    m.add_function(wrap_pyfunction!(jet_default_params, m)?)?;
    m.add_function(wrap_pyfunction!(jet_validate_params, m)?)?;
    m.add_function(wrap_pyfunction!(jet_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(jet_sweep_step, m)?)?;
    m.add_function(wrap_pyfunction!(jet_steady_state, m)?)?;
    Ok(())
}
