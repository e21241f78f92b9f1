"""Hidden-effect data: measurement tables made by a model *with* chosen effects plus seeded noise,
for testing diagnosis on known truth, and the small bundled datasets of the demo and the docs.

The bundled files (``jetcore/data/*.csv``) were written by :func:`write_bundled`; each one's
truth is in :data:`BUNDLED`.
"""

from __future__ import annotations

import os
from importlib import resources
from typing import Optional, Sequence

import numpy as np

from jetcore.measurements import Measurements, load
from jetcore.synthetic import gas_chart_table, jet_trace_table

#: name -> (model kind, hidden effect parameters, generator arguments)
BUNDLED = {
    "gas_eddy_lag": ("gas_injector", {"tau_eddy_ms": 0.15}, {"seed": 11}),
    "gas_two_effects": ("gas_injector", {"tau_eddy_ms": 0.15, "rail_compliance": 0.05}, {"seed": 12}),
    "gas_no_effect": ("gas_injector", {}, {"seed": 13}),
    "jet_tip_stiffening": ("jet_injector", {"tip_cubic_stiffness": 2e10}, {"seed": 21}),
}

#: A moderate size of every catalogued effect, per model: each makes the base fit's chi2/dof
#: several times the noise on the tests' data (gas: charts at 9 and 10 bar, 0.05 mg; jet: the
#: default traces). The tests and ``benchmarks/diagnosis_hit_rates.py`` hide these. The gas gap
#: force and seat restitution are mimicked to first order by the force scale and by xi, so the
#: score test alone may miss them; the seat restitution is two-sided (here a softer seat).
MODERATE_EFFECTS = {
    "gas_injector": {
        "eddy_current_lag": {"tau_eddy_ms": 0.15},
        "current_decay": {"tau_off_ms": 0.15},
        "lift_saturated_flow": {"lift_saturation": 0.15},
        "rail_pressure_drop": {"rail_compliance": 0.05},
        "supply_droop": {"source_resistance_ohm": 2.0},
        "gap_dependent_force": {"gap_force_gain": 0.2},
        "asymmetric_restitution": {"xi_seat_delta": -0.15},
    },
    "jet_injector": {
        "nonlinear_tip_stiffness": {"tip_cubic_stiffness": 2e10},
        "semi_inductance": {"semi_inductance_K": 0.05},
        "bl_variation": {"bl_curvature": 0.004},
        "orifice_discharge": {"discharge_loss": 0.1},
        "orifice_distension": {"orifice_compliance": 0.01},
        "eddy_current_lag": {"tau_eddy_ms": 0.3},
    },
}

GAS_PRESSURES_BAR = (8.0, 9.0, 10.0)
GAS_TIMES_MS = tuple(np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 10))
GAS_STD_MG = 0.05
JET_TIMES_MS = tuple(np.round(np.arange(0.5, 25.0 + 1e-9, 0.5), 10))
JET_STD_MM = 0.02


def hidden_effect_table(kind: str, hidden: dict, *, seed: int, model=None, pressures_bar: Sequence[float] = GAS_PRESSURES_BAR,
                        injection_times_ms: Sequence[float] = GAS_TIMES_MS, std: Optional[float] = None,
                        times_ms: Sequence[float] = JET_TIMES_MS) -> Measurements:
    """A table from the default model of ``kind`` (or ``model``) with the ``hidden`` effect
    parameters set, plus Gaussian noise of ``std`` (mg for charts, mm for positions), seeded."""
    from jetcore.gas import GasInjector
    from jetcore.jet import JetInjector

    if kind == "gas_injector":
        base = model if model is not None else GasInjector.paper()
        truth = base.with_params(**hidden) if hidden else base
        return gas_chart_table(truth, pressures_bar, injection_times_ms, std_mg=GAS_STD_MG if std is None else std,
                               seed=seed)
    if kind == "jet_injector":
        base = model if model is not None else JetInjector.default()
        truth = base.with_params(**hidden) if hidden else base
        return jet_trace_table(truth, times_ms=times_ms, std=JET_STD_MM if std is None else std, seed=seed)
    raise ValueError(f"unknown model {kind!r}; allowed: gas_injector, jet_injector")


def bundled_path(name: str) -> str:
    """Path of a bundled dataset (see :data:`BUNDLED`)."""
    if name not in BUNDLED:
        raise ValueError(f"unknown dataset {name!r}; bundled: {', '.join(BUNDLED)}")
    return str(resources.files("jetcore") / "data" / f"{name}.csv")


def bundled(name: str) -> Measurements:
    return load(bundled_path(name))


def write_bundled(out_dir: str) -> list[str]:
    """(Re)write every bundled dataset into ``out_dir``."""
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for name, (kind, hidden, kw) in BUNDLED.items():
        path = os.path.join(out_dir, f"{name}.csv")
        hidden_effect_table(kind, hidden, **kw).write_csv(path)
        paths.append(path)
    return paths


if __name__ == "__main__":  # python -m jetcore.datasets OUT_DIR
    import sys

    for p in write_bundled(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "data")):
        print(p)
