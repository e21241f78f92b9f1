# Type stubs for the compiled module jetcore._core (rust/py/src/*.rs).
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

# --- rust/py/src/core_api.rs: the test body ------------------------------------------------
def simulate_oscillator(
    *, x0: float, v0: float, t_end: float, mass: float = 1.0, stiffness: float = 0.0, damping: float = 0.0,
    force: float = 0.0, friction: float = 0.0, lower: Optional[float] = None, upper: Optional[float] = None,
    e_lower: float = 1.0, e_upper: float = 1.0, rest_speed: float = 1e-9, integrator: str = "dopri5",
    rtol: float = 1e-8, atol: float = 1e-10, dt: float = 1e-3, event_samples: int = 4,
    sample_times: Optional[npt.NDArray[np.float64]] = None,
) -> Dict[str, Any]: ...

def integrators() -> Dict[str, Any]: ...
def limits() -> Dict[str, Any]: ...

# --- rust/py/src/predict.rs: many parameter sets x experiments ------------------------------
def custom_vocabulary() -> Dict[str, Dict[str, List[str]]]: ...
def check_custom_terms(model: str, terms: List[Tuple[str, str]], param_names: List[str]) -> None: ...
_Custom = Optional[Tuple[List[Tuple[str, str]], List[str], List[List[float]]]]
def gas_predict(
    param_sets: List[Dict[str, float]], effects: List[Dict[str, float]], groups: List[Dict[str, Any]], *,
    form: str = "dimensionless", integrator: str = "dopri5", rtol: float = 1e-8, atol: Optional[float] = None,
    dt_ms: float = 1.0 / 3200.0, custom: _Custom = None, parallel: bool = True, closing: str = "auto",
) -> Tuple[npt.NDArray[np.float64], List[Optional[str]]]: ...
def jet_predict(
    param_sets: List[Dict[str, float]], experiments: List[Dict[str, Any]], *, friction: str = "regularized",
    integrator: str = "dopri5", rtol: float = 1e-8, atol: Optional[float] = None, dt_ms: float = 1e-4,
    custom: _Custom = None, parallel: bool = True,
) -> Tuple[npt.NDArray[np.float64], List[Optional[str]]]: ...

# --- rust/py/src/gas.rs ---------------------------------------------------------------------


_Params = Optional[Dict[str, float]]

def gas_paper_params(derived_plus: bool = False) -> Dict[str, float]: ...
def gas_to_physical(params: _Params = None) -> Dict[str, float]: ...
def gas_to_dimensionless(params: _Params = None) -> Dict[str, float]: ...
def gas_check_params(params: _Params = None, form: str = "dimensionless") -> Dict[str, float]: ...
def gas_at_supply_voltage(params: _Params, supply_voltage_v: float) -> Dict[str, float]: ...
def gas_with_fitted_minus(params: _Params, g2_minus: float, theta_minus: float, l2_minus: float) -> Dict[str, float]: ...
def gas_with_derived_plus(params: _Params, inductance_ratio: float = ...) -> Dict[str, float]: ...
def gas_effects_catalogue() -> List[Dict[str, Any]]: ...
def gas_param_specs(form: str = "dimensionless") -> List[Dict[str, Any]]: ...
def gas_flow_at(pressure_bar: float, params: _Params = None, form: str = "dimensionless") -> Dict[str, Any]: ...
def gas_check_effects(effects: _Params = None, params: _Params = None, form: str = "dimensionless") -> Dict[str, float]: ...
def gas_simulate(
    injection_time_ms: float,
    pressure_bar: float = 9.0,
    params: _Params = None,
    effects: _Params = None,
    form: str = "dimensionless",
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: Optional[float] = None,
    dt_ms: float = 1.0 / 3200.0,
    sample_times_ms: Optional[npt.NDArray[np.float64]] = None,
    closing_horizon_ms: float = 100.0,
    event_samples: Optional[int] = None,
    closing: str = "auto",
    event_tol: Optional[float] = None,
) -> Dict[str, Any]: ...
def gas_injected_mass_mg(
    injection_time_ms: float,
    pressure_bar: float = 9.0,
    params: _Params = None,
    effects: _Params = None,
    form: str = "dimensionless",
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: Optional[float] = None,
    dt_ms: float = 1.0 / 3200.0,
    closing_horizon_ms: float = 100.0,
    model: str = "dimensionless",
    closing: str = "auto",
    event_tol: Optional[float] = None,
) -> float: ...
def gas_chart(
    injection_time_ms: npt.NDArray[np.float64],
    pressure_bar: float = 9.0,
    params: _Params = None,
    effects: _Params = None,
    form: str = "dimensionless",
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: Optional[float] = None,
    dt_ms: float = 1.0 / 3200.0,
    closing_horizon_ms: float = 100.0,
    parallel: bool = True,
    model: str = "dimensionless",
    closing: str = "auto",
    event_tol: Optional[float] = None,
) -> npt.NDArray[np.float64]: ...
def gas_sweep(
    injection_time_ms: npt.NDArray[np.float64],
    pressures_bar: npt.NDArray[np.float64],
    params_list: List[Dict[str, float]],
    effects_list: List[Dict[str, float]],
    form: str = "dimensionless",
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: Optional[float] = None,
    dt_ms: float = 1.0 / 3200.0,
    closing_horizon_ms: float = 100.0,
    closing: str = "auto",
) -> Tuple[npt.NDArray[np.float64], List[Optional[str]]]: ...

# --- rust/py/src/jet.rs ---------------------------------------------------------------------


def jet_param_specs() -> List[Dict[str, Any]]: ...
def jet_default_params() -> Dict[str, float]: ...
def jet_validate_params(params: Optional[Dict[str, float]] = None) -> Dict[str, float]: ...
def jet_simulate(
    params: Optional[Dict[str, float]] = None,
    *,
    voltage: float = 304.0,
    duration_s: float = 0.025,
    trace_t_s: Optional[npt.NDArray[np.float64]] = None,
    trace_v: Optional[npt.NDArray[np.float64]] = None,
    t_end_s: float = 0.035,
    friction: str = "regularized",
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: Optional[float] = None,
    dt_ms: float = 1e-4,
    sample_times_s: Optional[npt.NDArray[np.float64]] = None,
    record_steps: bool = True,
    energy: bool = False,
    first_jet_threshold_m_s: float = 1.0,
) -> Dict[str, Any]: ...
def jet_sweep_step(
    param_sets: List[Dict[str, float]],
    voltages: npt.NDArray[np.float64],
    *,
    duration_s: float = 0.025,
    t_end_s: float = 0.035,
    friction: str = "regularized",
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: Optional[float] = None,
    dt_ms: float = 1e-4,
    parallel: bool = True,
) -> List[Union[Dict[str, Optional[float]], str]]: ...
def jet_steady_state(params: Optional[Dict[str, float]] = None, voltage: float = 304.0) -> Dict[str, float]: ...
