# Stubs of the jet-injector bindings in jetcore._core (rust/py/src/jet.rs), to merge into
# _core.pyi. Everything crosses in SI; jetcore.jet converts to ms, mm, MPa, uL.
from typing import Any, Dict, List, Optional, Union

import numpy as np
import numpy.typing as npt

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
    dt_s: float = 1e-7,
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
    dt_s: float = 1e-7,
    parallel: bool = True,
) -> List[Union[Dict[str, Optional[float]], str]]: ...
def jet_steady_state(params: Optional[Dict[str, float]] = None, voltage: float = 304.0) -> Dict[str, float]: ...
