"""The jet injector's measurement tables (docs/measurements.md): the traces it predicts, the
measured drive voltage it takes as its input, and the step conditions used where an experiment
has no voltage trace."""

from __future__ import annotations

from jetcore.models.base import Condition, Quantity

QUANTITIES = {
    "coil_position": Quantity("mm", "trace", label="coil position"),
    "piston_position": Quantity("mm", "trace", label="piston-tip position"),
    "jet_speed": Quantity("m/s", "trace", label="jet speed"),
    "voltage": Quantity("V", "trace", is_input=True, label="drive voltage"),
}

CONDITIONS = {
    "step_voltage_V": Condition("V", None, False, False, replaced_by_input="voltage",
                                description="voltage of a step drive"),
    "step_duration_ms": Condition("ms", None, False, True, replaced_by_input="voltage",
                                  description="duration of a step drive"),
}
