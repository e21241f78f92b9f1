"""The gas injector's measurement tables (docs/measurements.md): the quantities it predicts and
the condition columns of an experiment, with units, defaults (the paper's 13 V and 293 K, from
the core's paper set) and the values the model runs (the core's ranges)."""

from __future__ import annotations

from jetcore import _core
from jetcore import arguments as arg
from jetcore.arguments import Range
from jetcore.models.base import Condition, Quantity

_PAPER = _core.gas_paper_params()
_SPECS = {s["name"]: s for s in _core.gas_param_specs("dimensionless")}


def _core_range(name: str) -> Range:
    """The allowed range of a condition that is also a model parameter (the core's table)."""
    s = _SPECS[name]
    return Range(float(s["lo"]), float(s["hi"]), lo_open=bool(s["lo_open"]))


QUANTITIES = {
    "injected_mass": Quantity("mg", "scalar", label="injected mass"),
    "current": Quantity("A", "trace", label="coil current"),
    "needle_lift": Quantity("mm", "trace", label="needle lift"),
}

CONDITIONS = {
    # (0, 1000] bar is the core's rail-pressure range; a run also needs the pressure above the
    # model's ambient pressure (checked where the table meets the model, GasKind.condition_problem).
    "pressure_bar": Condition("bar", None, True, Range(0.0, 1000.0, lo_open=True),
                              description="rail pressure, absolute, upstream"),
    "injection_time_ms": Condition("ms", None, True, Range(0.0, arg.MAX_TIME_MS, lo_open=True),
                                   description="electrical pulse length"),
    "supply_voltage_V": Condition("V", float(_PAPER["supply_voltage_v"]), False, _core_range("supply_voltage_v"),
                                  description="supply voltage of the coil"),
    "temperature_K": Condition("K", float(_PAPER["temperature_k"]), False, _core_range("temperature_k"),
                               description="gas temperature upstream"),
}
