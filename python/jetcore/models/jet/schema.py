"""The jet injector's measurement tables (docs/measurements.md): the traces it predicts, the
measured drive voltage it takes as its input, and the step conditions used where an experiment
has no voltage trace, with the values the model runs (the core's voltage limit)."""

from __future__ import annotations

from jetcore import arguments as arg
from jetcore.arguments import Range
from jetcore.models.base import Condition, Quantity

_VOLTS = Range(-arg.LIMITS["max_abs_voltage_V"], arg.LIMITS["max_abs_voltage_V"])

QUANTITIES = {
    "coil_position": Quantity("mm", "trace", label="coil position"),
    "piston_position": Quantity("mm", "trace", label="piston-tip position"),
    "jet_speed": Quantity("m/s", "trace", label="jet speed"),
    "voltage": Quantity("V", "trace", is_input=True, label="drive voltage", allowed=_VOLTS),
}

CONDITIONS = {
    "step_voltage_V": Condition("V", None, False, _VOLTS, replaced_by_input="voltage",
                                description="voltage of a step drive"),
    "step_duration_ms": Condition("ms", None, False, Range(0.0, arg.MAX_TIME_MS, lo_open=True),
                                  replaced_by_input="voltage", description="duration of a step drive"),
}
