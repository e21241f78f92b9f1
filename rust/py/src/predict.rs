//! Bindings of the predictors behind comparison, calibration and diagnosis: many parameter sets
//! x many experiments in one call, the GIL released around the parallel Rust grid. Failed items
//! are NaN rows with their error message (no exception for one bad parameter set).

use crate::convert::{finite, method_from, to_py_err};
use jetcore_core::custom::{CustomTerms, GAS_SLOTS, GAS_VARIABLES, JET_SLOTS, JET_VARIABLES};
use jetcore_core::models::gas::predict::{predict_grid as gas_grid, GasGroup, GasModelSpec, GasTrace};
use jetcore_core::models::jet::predict::{predict_grid as jet_grid, JetExperiment, JetQuantity};
use jetcore_core::models::jet::shot::default_atol;
use jetcore_core::models::jet::SharedExtra;
use jetcore_core::{Options, SolveError};
use numpy::{PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Arc;

/// User terms: (slot, expression) pairs, parameter names, and one row of values per set.
type Custom = (Vec<(String, String)>, Vec<String>, Vec<Vec<f64>>);

fn custom_rows(custom: &Option<Custom>, n_sets: usize) -> PyResult<()> {
    if let Some((_, names, values)) = custom {
        if values.len() != n_sets {
            return Err(PyValueError::new_err(format!("custom values: {} rows for {n_sets} parameter sets", values.len())));
        }
        if let Some(r) = values.iter().find(|r| r.len() != names.len()) {
            return Err(PyValueError::new_err(format!("custom values: a row of {} for {} names", r.len(), names.len())));
        }
    }
    Ok(())
}

/// Gather per-item results into an (n_sets, n_obs) array: each set's experiments concatenated.
fn assemble<'py>(py: Python<'py>, n_sets: usize, n_exp: usize, sizes: &[usize], results: Vec<Result<Vec<f64>, SolveError>>) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyList>)> {
    let n_obs: usize = sizes.iter().sum();
    let mut data = vec![f64::NAN; n_sets * n_obs];
    let mut errors: Vec<Option<String>> = vec![None; n_sets];
    for (k, r) in results.into_iter().enumerate() {
        let (i, j) = (k / n_exp, k % n_exp);
        let offset: usize = sizes[..j].iter().sum();
        match r {
            Ok(v) if v.len() == sizes[j] => data[i * n_obs + offset..i * n_obs + offset + v.len()].copy_from_slice(&v),
            Ok(v) => errors[i] = Some(format!("experiment {j}: {} values for {} observations", v.len(), sizes[j])),
            Err(e) => {
                if errors[i].is_none() {
                    errors[i] = Some(format!("experiment {j}: {e}"));
                }
            }
        }
    }
    for (i, e) in errors.iter().enumerate() {
        if e.is_some() {
            data[i * n_obs..(i + 1) * n_obs].iter_mut().for_each(|v| *v = f64::NAN);
        }
    }
    let arr = numpy::PyArray1::from_vec(py, data).reshape([n_sets, n_obs])?;
    Ok((arr, PyList::new(py, errors)?))
}

/// Predict gas-injector observations. `groups`: dicts with `pressure_bar`, `supply_voltage_V`,
/// `temperature_K`, `pulses_ms` (chart masses) and `traces` [(pulse_ms, [(quantity, time_ms)])].
/// `closing`: "auto" (closed form for dopri5 / rk4, numerical for euler), "analytic",
/// "numerical"; traces through a closed-form closing phase are sampled from the closed form.
/// Returns (array (n_sets, n_obs), errors per set).
#[pyfunction]
#[pyo3(signature = (param_sets, effects, groups, *, form="dimensionless", integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1.0/3200.0, custom=None, parallel=true, closing="auto"))]
#[allow(clippy::too_many_arguments)]
fn gas_predict<'py>(
    py: Python<'py>,
    param_sets: Vec<Bound<'py, PyDict>>,
    effects: Vec<Bound<'py, PyDict>>,
    groups: Vec<Bound<'py, PyDict>>,
    form: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    custom: Option<Custom>,
    parallel: bool,
    closing: &str,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyList>)> {
    if param_sets.len() != effects.len() {
        return Err(PyValueError::new_err(format!("{} parameter sets but {} effect sets", param_sets.len(), effects.len())));
    }
    custom_rows(&custom, param_sets.len())?;
    let extras = crate::gas::RunExtras { closing, ..crate::gas::RunExtras::default() };
    let mut cfg = crate::gas::run_config(integrator, rtol, atol, dt_ms, extras)?;
    // A pulse inside a fit is capped like a shot (jetcore_core::solver::PREDICTION_MAX_ADAPTIVE_STEPS).
    cfg.options.max_steps = Options::for_prediction(cfg.method).max_steps;
    let mut specs = Vec::with_capacity(param_sets.len());
    for (i, (p, e)) in param_sets.iter().zip(&effects).enumerate() {
        let params = crate::gas::params_from(form, Some(p))?;
        let effects = crate::gas::effects_from(Some(e))?;
        let extra = match &custom {
            Some((terms, names, values)) => {
                let ct = CustomTerms::compile(&GAS_SLOTS, &GAS_VARIABLES, terms, names, &values[i]).map_err(to_py_err)?;
                let ct = ct.with_scales(1e-3 * params.scales.omega_n, params.current_scale());
                Some(Arc::new(ct) as Arc<dyn jetcore_core::models::gas::extra::GasExtraTerms + Send + Sync>)
            }
            None => None,
        };
        specs.push(GasModelSpec { params, effects, extra });
    }
    let mut gs = Vec::with_capacity(groups.len());
    let mut sizes = Vec::with_capacity(groups.len());
    for g in &groups {
        let get = |k: &str| -> PyResult<f64> {
            let v: f64 = g.get_item(k)?.ok_or_else(|| PyValueError::new_err(format!("group needs {k:?}")))?.extract()?;
            finite(k, v)
        };
        let pressure_bar = get("pressure_bar")?;
        if pressure_bar <= 0.0 {
            return Err(PyValueError::new_err(format!("pressure_bar = {} must be > 0", jetcore_core::error::short(pressure_bar))));
        }
        let pulses_ms: Vec<f64> = g.get_item("pulses_ms")?.map(|v| v.extract()).transpose()?.unwrap_or_default();
        let raw: Vec<(f64, Vec<(String, f64)>)> = g.get_item("traces")?.map(|v| v.extract()).transpose()?.unwrap_or_default();
        let mut traces = Vec::with_capacity(raw.len());
        for (pulse, obs) in raw {
            let obs = obs.into_iter().map(|(q, t)| Ok((GasTrace::from_name(&q).map_err(to_py_err)?, finite("time_ms", t)?))).collect::<PyResult<Vec<_>>>()?;
            traces.push((finite("pulse_ms", pulse)?, obs));
        }
        sizes.push(pulses_ms.len() + traces.iter().map(|t| t.1.len()).sum::<usize>());
        gs.push(GasGroup { pressure_pa: pressure_bar * 1e5, supply_voltage_v: get("supply_voltage_V")?, temperature_k: get("temperature_K")?, pulses_ms, traces });
    }
    let n_sets = specs.len();
    let n_exp = gs.len();
    let results = py.detach(move || gas_grid(&specs, &gs, &cfg, parallel));
    assemble(py, n_sets, n_exp, &sizes, results)
}

/// Predict jet-injector observations. `experiments`: dicts with either `step_voltage_V` and
/// `step_duration_ms`, or `trace_t_ms` and `trace_V`; `observations` [(quantity, time_ms)];
/// `t_end_ms`. Returns (array (n_sets, n_obs), errors per set).
#[pyfunction]
#[pyo3(signature = (param_sets, experiments, *, friction="regularized", integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1e-4, custom=None, parallel=true))]
#[allow(clippy::too_many_arguments)]
fn jet_predict<'py>(
    py: Python<'py>,
    param_sets: Vec<Bound<'py, PyDict>>,
    experiments: Vec<Bound<'py, PyDict>>,
    friction: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    custom: Option<Custom>,
    parallel: bool,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyList>)> {
    custom_rows(&custom, param_sets.len())?;
    let fr = crate::jet::friction_from(friction)?;
    let atol = finite("atol", atol.unwrap_or(default_atol(rtol)))?;
    let method = method_from(integrator, rtol, atol, dt_ms)?.in_time_unit(1e-3);
    let params = param_sets.iter().map(|p| crate::jet::params_from(Some(p))).collect::<PyResult<Vec<_>>>()?;
    let extra: Vec<Option<SharedExtra>> = match &custom {
        Some((terms, names, values)) => values
            .iter()
            .map(|row| {
                let ct = CustomTerms::compile(&JET_SLOTS, &JET_VARIABLES, terms, names, row).map_err(to_py_err)?;
                Ok(Some(Arc::new(ct) as SharedExtra))
            })
            .collect::<PyResult<_>>()?,
        None => vec![None; params.len()],
    };
    let mut exps = Vec::with_capacity(experiments.len());
    let mut sizes = Vec::with_capacity(experiments.len());
    for e in &experiments {
        let opt = |k: &str| -> PyResult<Option<f64>> { e.get_item(k)?.map(|v| v.extract::<f64>()).transpose() };
        let arr = |k: &str| -> PyResult<Option<Vec<f64>>> { e.get_item(k)?.map(|v| v.extract::<Vec<f64>>()).transpose() };
        let tt = arr("trace_t_ms")?.map(|v| v.into_iter().map(|t| 1e-3 * t).collect::<Vec<_>>());
        let drive = crate::jet::drive_from(opt("step_voltage_V")?.unwrap_or(0.0), 1e-3 * opt("step_duration_ms")?.unwrap_or(0.0), tt, arr("trace_V")?)?;
        let raw: Vec<(String, f64)> = e.get_item("observations")?.map(|v| v.extract()).transpose()?.unwrap_or_default();
        let observations = raw.into_iter().map(|(q, t)| Ok((JetQuantity::from_name(&q).map_err(to_py_err)?, 1e-3 * finite("time_ms", t)?))).collect::<PyResult<Vec<_>>>()?;
        let t_end_s = 1e-3 * finite("t_end_ms", opt("t_end_ms")?.ok_or_else(|| PyValueError::new_err("experiment needs t_end_ms"))?)?;
        sizes.push(observations.len());
        exps.push(JetExperiment { drive, observations, t_end_s });
    }
    let n_sets = params.len();
    let n_exp = exps.len();
    let results = py.detach(move || jet_grid(&params, &exps, fr, method, &extra, parallel));
    assemble(py, n_sets, n_exp, &sizes, results)
}

/// The slots and variables of user-defined terms per model ("gas_injector", "jet_injector"):
/// {model: {"slots": [...], "variables": [...]}} (meanings in rust/core/src/custom.rs and
/// docs/effects.md).
#[pyfunction]
fn custom_vocabulary<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (model, slots, vars) in [
        ("gas_injector", &GAS_SLOTS[..], &GAS_VARIABLES[..]),
        ("jet_injector", &JET_SLOTS[..], &JET_VARIABLES[..]),
    ] {
        let d = PyDict::new(py);
        d.set_item("slots", slots.to_vec())?;
        d.set_item("variables", vars.to_vec())?;
        out.set_item(model, d)?;
    }
    Ok(out)
}

/// Compile user terms once to report errors (unknown slot or name, syntax) as a ValueError.
#[pyfunction]
fn check_custom_terms(model: &str, terms: Vec<(String, String)>, param_names: Vec<String>) -> PyResult<()> {
    let (slots, vars): (&[&str], &[&str]) = match model {
        "gas_injector" => (&GAS_SLOTS, &GAS_VARIABLES),
        "jet_injector" => (&JET_SLOTS, &JET_VARIABLES),
        other => return Err(PyValueError::new_err(format!("unknown model {other:?}; allowed: gas_injector, jet_injector"))),
    };
    let zeros = vec![0.0; param_names.len()];
    CustomTerms::compile(slots, vars, &terms, &param_names, &zeros).map(|_| ()).map_err(to_py_err)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(check_custom_terms, m)?)?;
    m.add_function(wrap_pyfunction!(custom_vocabulary, m)?)?;
    m.add_function(wrap_pyfunction!(gas_predict, m)?)?;
    m.add_function(wrap_pyfunction!(jet_predict, m)?)?;
    Ok(())
}
