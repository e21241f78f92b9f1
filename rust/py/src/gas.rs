//! Bindings of the gas injector (paper 001): parameter sets in both forms, one injection, the
//! injected mass, the chart, 2-D sweeps. Thin: convert and check arguments, release the GIL
//! around the Rust work (`py.detach`), map errors (bad input -> ValueError / TypeError).
//! Units at this edge: ms, bar (absolute), mg; parameter dicts in SI with the unit in the name.

use crate::convert::{finite, method_from, to_py_err, vec1};
use jetcore_core::models::gas::{
    self as gas, Closing, DimensionlessParams, GasEffects, GasInjector, GasInjectorSi, Injection, PhysicalParams,
    RunConfig, SweepItem, Trajectory, GAS_EFFECTS,
};
use jetcore_core::error::short;
use jetcore_core::Options;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

const BAR: f64 = 1e5;

/// {name: float} as (name, value) pairs; non-str names / non-real values are a TypeError, NaN a
/// ValueError (the core checks ranges and unknown names).
fn pairs_from(what: &str, d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, f64)>> {
    let mut out = Vec::new();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let name: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{what} names must be str, got {}",
                    k.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            if v.is_instance_of::<pyo3::types::PyBool>() {
                return Err(PyTypeError::new_err(format!("{what} {name} must be a real number, got a bool")));
            }
            let value: f64 = v.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "{what} {name} must be a real number, got {}",
                    v.repr().map(|r| r.to_string()).unwrap_or_default()
                ))
            })?;
            let value = finite(&name, value)?;
            out.push((name, value));
        }
    }
    Ok(out)
}

fn dimensionless_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<DimensionlessParams> {
    DimensionlessParams::paper().with_pairs(&pairs_from("parameter", d)?).map_err(to_py_err)
}

fn physical_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<PhysicalParams> {
    PhysicalParams::paper().with_pairs(&pairs_from("parameter", d)?).map_err(to_py_err)
}

/// The parameter set in the form the model runs in (dimensionless); `form` says how `params` is given.
pub(crate) fn params_from(form: &str, d: Option<&Bound<'_, PyDict>>) -> PyResult<DimensionlessParams> {
    match form {
        "dimensionless" => dimensionless_from(d),
        "physical" => Ok(physical_from(d)?.to_dimensionless()),
        other => Err(PyValueError::new_err(format!("form = {other:?}; allowed: 'dimensionless', 'physical'"))),
    }
}

pub(crate) fn effects_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<GasEffects> {
    GasEffects::none().with_pairs(&pairs_from("effect parameter", d)?).map_err(to_py_err)
}

fn pairs_dict<'py>(py: Python<'py>, pairs: &[(&'static str, f64)]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in pairs {
        d.set_item(*k, *v)?;
    }
    Ok(d)
}

fn pressure_pa(pressure_bar: f64) -> PyResult<f64> {
    let p = finite("pressure_bar", pressure_bar)?;
    if p <= 0.0 || p > 1000.0 {
        return Err(PyValueError::new_err(format!(
            "pressure_bar = {} is outside the allowed range (0, 1000] bar (absolute rail pressure)",
            short(p)
        )));
    }
    Ok(p * BAR)
}

fn pulse_ms(name: &str, t: f64) -> PyResult<f64> {
    let t = finite(name, t)?;
    if !(0.0..=1e4).contains(&t) {
        return Err(PyValueError::new_err(format!("{name} = {} ms is outside the allowed range [0, 10000] ms", short(t))));
    }
    Ok(t)
}

/// Options of a run beyond the integrator: the closing phase, its horizon, and the event layer.
pub(crate) struct RunExtras<'a> {
    /// "auto" (closed form for dopri5 and rk4, numerical for euler), "analytic" or "numerical"
    /// ([`Closing`]).
    pub closing: &'a str,
    pub closing_horizon_ms: f64,
    pub event_samples: Option<usize>,
    /// Relative time tolerance of event location (default 1e-12, allowed [1e-16, 1e-6]).
    pub event_tol: Option<f64>,
}

impl Default for RunExtras<'_> {
    fn default() -> Self {
        RunExtras { closing: "auto", closing_horizon_ms: 100.0, event_samples: None, event_tol: None }
    }
}

/// Integrator from its Python name; `atol` defaults to `rtol` (the model's state is O(1)).
pub(crate) fn run_config(integrator: &str, rtol: f64, atol: Option<f64>, dt_ms: f64, extras: RunExtras<'_>) -> PyResult<RunConfig> {
    let method = method_from(integrator, rtol, atol.unwrap_or(rtol), dt_ms)?;
    let mut cfg = RunConfig::with_method(method);
    cfg.closing_horizon_ms = finite("closing_horizon_ms", extras.closing_horizon_ms)?;
    cfg.closing = Closing::from_name(extras.closing).map_err(to_py_err)?;
    if let Some(n) = extras.event_samples {
        if n > 64 {
            return Err(PyValueError::new_err(format!("event_samples = {n} is outside the allowed range [0, 64]")));
        }
        cfg.options = Options { event_samples: n, ..cfg.options };
    }
    if let Some(tol) = extras.event_tol {
        let tol = finite("event_tol", tol)?;
        if !(1e-16..=1e-6).contains(&tol) {
            return Err(PyValueError::new_err(format!("event_tol = {} is outside the allowed range [1e-16, 1e-6]", short(tol))));
        }
        cfg.options = Options { event_tol: tol, ..cfg.options };
    }
    cfg.validate().map_err(to_py_err)?;
    Ok(cfg)
}

fn times_from(name: &str, a: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let arr: PyReadonlyArray1<'_, f64> = a.extract().map_err(|_| {
        PyTypeError::new_err(format!("{name} must be a 1-D float64 numpy array (got {})", a.get_type().name().map(|n| n.to_string()).unwrap_or_default()))
    })?;
    let v = vec1(name, &arr)?;
    if v.is_empty() {
        return Err(PyValueError::new_err(format!("{name} is empty; give at least one value")));
    }
    for (k, &t) in v.iter().enumerate() {
        if t < 0.0 {
            return Err(PyValueError::new_err(format!("{name}[{k}] = {} ms is negative; allowed range [0, 10000] ms", short(t))));
        }
    }
    Ok(v)
}

fn model_from(form: &str, params: Option<&Bound<'_, PyDict>>, effects: Option<&Bound<'_, PyDict>>, pressure_bar: f64) -> PyResult<GasInjector> {
    let p = params_from(form, params)?;
    let e = effects_from(effects)?;
    GasInjector::new(&p, &e, pressure_pa(pressure_bar)?).map_err(to_py_err)
}

fn trajectory_dict<'py>(py: Python<'py>, t: &Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t_s", PyArray1::from_slice(py, &t.t_s))?;
    d.set_item("lift", PyArray1::from_slice(py, &t.lift))?;
    d.set_item("lift_mm", PyArray1::from_slice(py, &t.lift_mm))?;
    d.set_item("velocity_m_s", PyArray1::from_slice(py, &t.velocity_m_s))?;
    d.set_item("current_a", PyArray1::from_slice(py, &t.current_a))?;
    d.set_item("mass_flow_mg_per_ms", PyArray1::from_slice(py, &t.mass_flow_mg_per_ms))?;
    d.set_item("mass_mg", PyArray1::from_slice(py, &t.mass_mg))?;
    d.set_item("pressure_bar", PyArray1::from_slice(py, &t.pressure_bar))?;
    Ok(d)
}

fn injection_dict<'py>(py: Python<'py>, inj: &Injection) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("trajectory", trajectory_dict(py, &inj.trajectory)?)?;
    d.set_item("samples", trajectory_dict(py, &inj.samples)?)?;
    let ev = PyDict::new(py);
    let col = |f: &dyn Fn(&gas::EventRecord) -> f64| inj.events.iter().map(f).collect::<Vec<f64>>();
    ev.set_item("t_s", PyArray1::from_vec(py, col(&|e| e.t_s)))?;
    ev.set_item("label", PyList::new(py, inj.events.iter().map(|e| e.label))?)?;
    ev.set_item("lift_before", PyArray1::from_vec(py, col(&|e| e.lift_before)))?;
    ev.set_item("lift_after", PyArray1::from_vec(py, col(&|e| e.lift_after)))?;
    ev.set_item("velocity_before_m_s", PyArray1::from_vec(py, col(&|e| e.velocity_before_m_s)))?;
    ev.set_item("velocity_after_m_s", PyArray1::from_vec(py, col(&|e| e.velocity_after_m_s)))?;
    d.set_item("events", ev)?;
    d.set_item("mass_mg", inj.mass_mg)?;
    d.set_item("end_s", inj.end_s)?;
    d.set_item("opened", inj.opened)?;
    d.set_item("choked", inj.choked)?;
    d.set_item("stats", crate::convert::stats_dict(py, &inj.stats)?)?;
    Ok(d)
}

/// The paper set (Tables 3, 4; 13 V, air, A_FO = 2.0 mm^2) as a dimensionless dict;
/// `derived_plus`: the exactly continuous "+" set of eqs. 18-21.
#[pyfunction]
#[pyo3(signature = (derived_plus=false))]
fn gas_paper_params<'py>(py: Python<'py>, derived_plus: bool) -> PyResult<Bound<'py, PyDict>> {
    let p = if derived_plus { DimensionlessParams::paper_derived_plus() } else { DimensionlessParams::paper() };
    pairs_dict(py, &p.to_pairs())
}

/// A dimensionless dict (missing names: the paper's) in physical form.
#[pyfunction]
#[pyo3(signature = (params=None))]
fn gas_to_physical<'py>(py: Python<'py>, params: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyDict>> {
    pairs_dict(py, &dimensionless_from(params)?.to_physical().to_pairs())
}

/// A physical dict (missing names: the paper's) in dimensionless form.
#[pyfunction]
#[pyo3(signature = (params=None))]
fn gas_to_dimensionless<'py>(py: Python<'py>, params: Option<&Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyDict>> {
    let p = physical_from(params)?.to_dimensionless();
    p.validate().map_err(to_py_err)?;
    pairs_dict(py, &p.to_pairs())
}

/// The complete, validated dict of a (partial) parameter dict in `form`.
#[pyfunction]
#[pyo3(signature = (params=None, form="dimensionless"))]
fn gas_check_params<'py>(py: Python<'py>, params: Option<&Bound<'py, PyDict>>, form: &str) -> PyResult<Bound<'py, PyDict>> {
    match form {
        "dimensionless" => pairs_dict(py, &dimensionless_from(params)?.to_pairs()),
        "physical" => pairs_dict(py, &physical_from(params)?.to_pairs()),
        other => Err(PyValueError::new_err(format!("form = {other:?}; allowed: 'dimensionless', 'physical'"))),
    }
}

/// The same physics at another supply voltage (through the physical form; gamma2, lambda1, I_g change).
#[pyfunction]
#[pyo3(signature = (params, supply_voltage_v))]
fn gas_at_supply_voltage<'py>(py: Python<'py>, params: Option<&Bound<'py, PyDict>>, supply_voltage_v: f64) -> PyResult<Bound<'py, PyDict>> {
    let v = finite("supply_voltage_v", supply_voltage_v)?;
    let p = dimensionless_from(params)?.at_supply_voltage(v).map_err(to_py_err)?;
    pairs_dict(py, &p.to_pairs())
}

/// Set the fitted "-" groups; the "+" set follows through eqs. 18-21 (L+/L- and I_g fixed).
#[pyfunction]
#[pyo3(signature = (params, g2_minus, theta_minus, l2_minus))]
fn gas_with_fitted_minus<'py>(py: Python<'py>, params: Option<&Bound<'py, PyDict>>, g2_minus: f64, theta_minus: f64, l2_minus: f64) -> PyResult<Bound<'py, PyDict>> {
    let p = dimensionless_from(params)?.with_fitted_minus(
        finite("g2_minus", g2_minus)?,
        finite("theta_minus", theta_minus)?,
        finite("l2_minus", l2_minus)?,
    );
    p.validate().map_err(to_py_err)?;
    pairs_dict(py, &p.to_pairs())
}

/// The "+" set derived from the "-" set by eqs. 18-21 with L+/L- = `inductance_ratio`.
#[pyfunction]
#[pyo3(signature = (params, inductance_ratio=gas::params::PAPER_INDUCTANCE_RATIO))]
fn gas_with_derived_plus<'py>(py: Python<'py>, params: Option<&Bound<'py, PyDict>>, inductance_ratio: f64) -> PyResult<Bound<'py, PyDict>> {
    let r = finite("inductance_ratio", inductance_ratio)?;
    if !(r > 0.0 && r <= 1.0) {
        return Err(PyValueError::new_err(format!("inductance_ratio = {} is outside the allowed range (0, 1] (L+/L-)", short(r))));
    }
    let p = dimensionless_from(params)?.with_derived_plus(r);
    p.validate().map_err(to_py_err)?;
    pairs_dict(py, &p.to_pairs())
}

/// Every parameter of one form (`"dimensionless"` or `"physical"`): name, paper symbol, unit,
/// default (the paper set), allowed range, meaning and source.
#[pyfunction]
#[pyo3(signature = (form="dimensionless"))]
fn gas_param_specs<'py>(py: Python<'py>, form: &str) -> PyResult<Bound<'py, PyList>> {
    match form {
        "dimensionless" => crate::convert::specs_list(py, &gas::specs::dimensionless_specs()),
        "physical" => crate::convert::specs_list(py, &gas::specs::physical_specs()),
        other => Err(PyValueError::new_err(format!("form = {other:?}; allowed: 'dimensionless', 'physical'"))),
    }
}

/// What the flow model says at a rail pressure: the full-open mass flow of eq. 15 (X = 1) in
/// mg/ms, whether the nozzle is choked there (eq. 15 holds) and the gas's critical pressure ratio.
#[pyfunction]
#[pyo3(signature = (pressure_bar, params=None, form="dimensionless"))]
fn gas_flow_at<'py>(py: Python<'py>, pressure_bar: f64, params: Option<&Bound<'py, PyDict>>, form: &str) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(form, params)?;
    let pa = pressure_pa(pressure_bar)?;
    let c = &p.conditions;
    let d = PyDict::new(py);
    d.set_item("full_open_rate_mg_per_ms", p.full_open_mass_flow(pa) * 1e3)?;
    d.set_item("critical_pressure_ratio", c.gas.critical_pressure_ratio())?;
    d.set_item("choked", pa / c.ambient_pressure >= c.gas.critical_pressure_ratio())?;
    Ok(d)
}

/// Check effect parameters against their ranges for a parameter set (the seat restitution's
/// range depends on xi); returns the complete effect dict.
#[pyfunction]
#[pyo3(signature = (effects=None, params=None, form="dimensionless"))]
fn gas_check_effects<'py>(py: Python<'py>, effects: Option<&Bound<'py, PyDict>>, params: Option<&Bound<'py, PyDict>>, form: &str) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(form, params)?;
    let e = effects_from(effects)?;
    e.validate(p.xi).map_err(to_py_err)?;
    pairs_dict(py, &e.to_pairs())
}

/// The effect catalogue (docs/effects.md): name, parameter, unit, null, bounds, term.
#[pyfunction]
fn gas_effects_catalogue<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    let l = PyList::empty(py);
    for e in GAS_EFFECTS.iter() {
        let d = PyDict::new(py);
        d.set_item("name", e.name)?;
        d.set_item("parameter", e.parameter)?;
        d.set_item("unit", e.unit)?;
        d.set_item("null", e.null)?;
        d.set_item("lower", e.lower)?;
        d.set_item("upper", e.upper)?;
        d.set_item("open_bounds", e.open_bounds)?;
        d.set_item("term", e.term)?;
        l.append(d)?;
    }
    Ok(l)
}

/// One injection: trajectory (every step end and reset; in a closed-form closing phase every
/// sub-step of at most 0.02 theta and every reset), dense samples (exact there), event log, mass.
/// `closing`: "auto" (closed form for dopri5 / rk4, numerical for euler), "analytic",
/// "numerical"; `event_tol`: relative time tolerance of event location.
#[pyfunction]
#[pyo3(signature = (injection_time_ms, pressure_bar=9.0, params=None, effects=None, form="dimensionless",
    integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1.0/3200.0, sample_times_ms=None,
    closing_horizon_ms=100.0, event_samples=None, closing="auto", event_tol=None))]
#[allow(clippy::too_many_arguments)]
fn gas_simulate<'py>(
    py: Python<'py>,
    injection_time_ms: f64,
    pressure_bar: f64,
    params: Option<&Bound<'py, PyDict>>,
    effects: Option<&Bound<'py, PyDict>>,
    form: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    sample_times_ms: Option<&Bound<'py, PyAny>>,
    closing_horizon_ms: f64,
    event_samples: Option<usize>,
    closing: &str,
    event_tol: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let t = pulse_ms("injection_time_ms", injection_time_ms)?;
    let model = model_from(form, params, effects, pressure_bar)?;
    let cfg = run_config(integrator, rtol, atol, dt_ms, RunExtras { closing, closing_horizon_ms, event_samples, event_tol })?;
    let samples = match sample_times_ms {
        Some(a) if !a.is_none() => times_from("sample_times_ms", a)?,
        _ => Vec::new(),
    };
    let inj = py.detach(move || gas::simulate(&model, t, &samples, &cfg)).map_err(to_py_err)?;
    injection_dict(py, &inj)
}

/// The injected mass of one pulse [mg]. `closing`: "auto" (closed form for dopri5 / rk4,
/// numerical for euler), "analytic", "numerical".
#[pyfunction]
#[pyo3(signature = (injection_time_ms, pressure_bar=9.0, params=None, effects=None, form="dimensionless",
    integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1.0/3200.0, closing_horizon_ms=100.0, model="dimensionless",
    closing="auto", event_tol=None))]
#[allow(clippy::too_many_arguments)]
fn gas_injected_mass_mg(
    py: Python<'_>,
    injection_time_ms: f64,
    pressure_bar: f64,
    params: Option<&Bound<'_, PyDict>>,
    effects: Option<&Bound<'_, PyDict>>,
    form: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    closing_horizon_ms: f64,
    model: &str,
    closing: &str,
    event_tol: Option<f64>,
) -> PyResult<f64> {
    let t = pulse_ms("injection_time_ms", injection_time_ms)?;
    let cfg = run_config(integrator, rtol, atol, dt_ms, RunExtras { closing, closing_horizon_ms, event_tol, ..RunExtras::default() })?;
    match model {
        "dimensionless" => {
            let m = model_from(form, params, effects, pressure_bar)?;
            py.detach(move || gas::injected_mass_mg(&m, t, &cfg)).map_err(to_py_err)
        }
        "si" => {
            let m = si_model(form, params, effects, pressure_bar)?;
            py.detach(move || gas::injected_mass_mg(&m, t, &cfg)).map_err(to_py_err)
        }
        other => Err(PyValueError::new_err(format!("model = {other:?}; allowed: 'dimensionless', 'si'"))),
    }
}

/// The SI base model (no effects: it exists to check the dimensionless one).
fn si_model(form: &str, params: Option<&Bound<'_, PyDict>>, effects: Option<&Bound<'_, PyDict>>, pressure_bar: f64) -> PyResult<GasInjectorSi> {
    if !effects_from(effects)?.is_null() {
        return Err(PyValueError::new_err("model = 'si' is the base model only: every effect must be at its null value"));
    }
    let p = match form {
        "physical" => physical_from(params)?,
        _ => params_from(form, params)?.to_physical(),
    };
    GasInjectorSi::new(&p, pressure_pa(pressure_bar)?).map_err(to_py_err)
}

/// The injected-mass chart [mg] for an array of pulse lengths [ms] (opening phase once, closing
/// phases in parallel unless `parallel=False`; bit-identical either way). `closing`: "auto"
/// (closed form for dopri5 / rk4, numerical for euler), "analytic", "numerical".
#[pyfunction]
#[pyo3(signature = (injection_time_ms, pressure_bar=9.0, params=None, effects=None, form="dimensionless",
    integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1.0/3200.0, closing_horizon_ms=100.0, parallel=true,
    model="dimensionless", closing="auto", event_tol=None))]
#[allow(clippy::too_many_arguments)]
fn gas_chart<'py>(
    py: Python<'py>,
    injection_time_ms: &Bound<'py, PyAny>,
    pressure_bar: f64,
    params: Option<&Bound<'py, PyDict>>,
    effects: Option<&Bound<'py, PyDict>>,
    form: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    closing_horizon_ms: f64,
    parallel: bool,
    model: &str,
    closing: &str,
    event_tol: Option<f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let ts = times_from("injection_time_ms", injection_time_ms)?;
    let cfg = run_config(integrator, rtol, atol, dt_ms, RunExtras { closing, closing_horizon_ms, event_tol, ..RunExtras::default() })?;
    let out = match model {
        "dimensionless" => {
            let m = model_from(form, params, effects, pressure_bar)?;
            py.detach(move || gas::chart(&m, &ts, &cfg, parallel))
        }
        "si" => {
            let m = si_model(form, params, effects, pressure_bar)?;
            py.detach(move || gas::chart(&m, &ts, &cfg, parallel))
        }
        other => return Err(PyValueError::new_err(format!("model = {other:?}; allowed: 'dimensionless', 'si'"))),
    }
    .map_err(to_py_err)?;
    Ok(PyArray1::from_vec(py, out))
}

/// 2-D sweep: items (parameter set, effects, pressure) x pulse lengths, parallel across items.
/// Returns (masses_mg [n_items x n_pulses], NaN rows for failed items; errors: list of str or None).
#[pyfunction]
#[pyo3(signature = (injection_time_ms, pressures_bar, params_list, effects_list, form="dimensionless",
    integrator="dopri5", rtol=1e-8, atol=None, dt_ms=1.0/3200.0, closing_horizon_ms=100.0, closing="auto"))]
#[allow(clippy::too_many_arguments)]
fn gas_sweep<'py>(
    py: Python<'py>,
    injection_time_ms: &Bound<'py, PyAny>,
    pressures_bar: &Bound<'py, PyAny>,
    params_list: &Bound<'py, PyList>,
    effects_list: &Bound<'py, PyList>,
    form: &str,
    integrator: &str,
    rtol: f64,
    atol: Option<f64>,
    dt_ms: f64,
    closing_horizon_ms: f64,
    closing: &str,
) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyList>)> {
    let ts = times_from("injection_time_ms", injection_time_ms)?;
    // Pressures are checked per item by the core (a bad one fails its row only).
    let ps: Vec<f64> = {
        let arr: PyReadonlyArray1<'_, f64> = pressures_bar
            .extract()
            .map_err(|_| PyTypeError::new_err("pressures_bar must be a 1-D float64 numpy array"))?;
        arr.as_slice()
            .map_err(|_| PyValueError::new_err("pressures_bar must be a contiguous 1-D float64 array"))?
            .to_vec()
    };
    let n = ps.len();
    if params_list.len() != n || effects_list.len() != n {
        return Err(PyValueError::new_err(format!(
            "pressures_bar, params_list and effects_list must have the same length (got {n}, {}, {})",
            params_list.len(),
            effects_list.len()
        )));
    }
    let cfg = run_config(integrator, rtol, atol, dt_ms, RunExtras { closing, closing_horizon_ms, ..RunExtras::default() })?;
    let mut items = Vec::with_capacity(n);
    for (k, &p_bar) in ps.iter().enumerate() {
        let pd = params_list.get_item(k)?;
        let ed = effects_list.get_item(k)?;
        let pd = pd.cast::<PyDict>().map_err(|_| PyTypeError::new_err(format!("params_list[{k}] must be a dict")))?;
        let ed = ed.cast::<PyDict>().map_err(|_| PyTypeError::new_err(format!("effects_list[{k}] must be a dict")))?;
        items.push(SweepItem { params: params_from(form, Some(pd))?, effects: effects_from(Some(ed))?, pressure: p_bar * BAR });
    }
    let m = ts.len();
    let results = py.detach(move || gas::sweep(&items, &ts, &cfg));
    let mut flat = Vec::with_capacity(n * m);
    let errors = PyList::empty(py);
    for r in &results {
        match r {
            Ok(row) => {
                flat.extend_from_slice(row);
                errors.append(py.None())?;
            }
            Err(e) => {
                flat.extend(std::iter::repeat_n(f64::NAN, m));
                errors.append(e.to_string())?;
            }
        }
    }
    let arr = PyArray1::from_vec(py, flat).reshape([n, m])?;
    Ok((arr, errors))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(gas_paper_params, m)?)?;
    m.add_function(wrap_pyfunction!(gas_to_physical, m)?)?;
    m.add_function(wrap_pyfunction!(gas_to_dimensionless, m)?)?;
    m.add_function(wrap_pyfunction!(gas_check_params, m)?)?;
    m.add_function(wrap_pyfunction!(gas_at_supply_voltage, m)?)?;
    m.add_function(wrap_pyfunction!(gas_with_fitted_minus, m)?)?;
    m.add_function(wrap_pyfunction!(gas_with_derived_plus, m)?)?;
    m.add_function(wrap_pyfunction!(gas_effects_catalogue, m)?)?;
    m.add_function(wrap_pyfunction!(gas_param_specs, m)?)?;
    m.add_function(wrap_pyfunction!(gas_flow_at, m)?)?;
    m.add_function(wrap_pyfunction!(gas_check_effects, m)?)?;
    m.add_function(wrap_pyfunction!(gas_simulate, m)?)?;
    m.add_function(wrap_pyfunction!(gas_injected_mass_mg, m)?)?;
    m.add_function(wrap_pyfunction!(gas_chart, m)?)?;
    m.add_function(wrap_pyfunction!(gas_sweep, m)?)?;
    Ok(())
}
