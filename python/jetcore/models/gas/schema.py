"""The gas injector's measurement tables (docs/measurements.md): the quantities it predicts and
the condition columns of an experiment, with units and defaults (the paper's 13 V and 293 K,
from the core's paper set)."""

from __future__ import annotations

from jetcore import _core
from jetcore.models.base import Condition, Quantity

_PAPER = _core.gas_paper_params()

QUANTITIES = {
    "injected_mass": Quantity("mg", "scalar", label="injected mass"),
    "current": Quantity("A", "trace", label="coil current"),
    "needle_lift": Quantity("mm", "trace", label="needle lift"),
}

CONDITIONS = {
    "pressure_bar": Condition("bar", None, True, True, description="rail pressure, absolute, upstream"),
    "injection_time_ms": Condition("ms", None, True, True, description="electrical pulse length"),
    "supply_voltage_V": Condition("V", float(_PAPER["supply_voltage_v"]), False, True,
                                  description="supply voltage of the coil"),
    "temperature_K": Condition("K", float(_PAPER["temperature_k"]), False, True,
                               description="gas temperature upstream"),
}
