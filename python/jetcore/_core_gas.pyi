# Stubs of the gas-injector functions of jetcore._core (rust/py/src/gas.rs); merge into _core.pyi.
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import numpy.typing as npt

_Params = Optional[Dict[str, float]]

def gas_paper_params(derived_plus: bool = False) -> Dict[str, float]: ...
def gas_to_physical(params: _Params = None) -> Dict[str, float]: ...
def gas_to_dimensionless(params: _Params = None) -> Dict[str, float]: ...
def gas_check_params(params: _Params = None, form: str = "dimensionless") -> Dict[str, float]: ...
def gas_at_supply_voltage(params: _Params, supply_voltage_v: float) -> Dict[str, float]: ...
def gas_with_fitted_minus(params: _Params, g2_minus: float, theta_minus: float, l2_minus: float) -> Dict[str, float]: ...
def gas_with_derived_plus(params: _Params, inductance_ratio: float = ...) -> Dict[str, float]: ...
def gas_effects_catalogue() -> List[Dict[str, Any]]: ...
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
) -> Tuple[npt.NDArray[np.float64], List[Optional[str]]]: ...
