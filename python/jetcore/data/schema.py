"""The tidy measurement table (docs/measurements.md): its standard columns, the error every
rule break raises, and each model's vocabulary (quantities and condition columns), which the
model's kind owns and the registry hands out.
"""

from __future__ import annotations

from typing import Mapping

from jetcore.models import registry

__all__ = ["MeasurementError", "DefaultConditionWarning", "REQUIRED", "STANDARD", "USER_PREFIX",
           "models", "quantities", "conditions", "input_quantities", "units"]

#: Columns every table has.
REQUIRED = ("model", "experiment", "quantity", "value")
#: The standard columns (conditions come from the model).
STANDARD = ("model", "experiment", "quantity", "time_ms", "value", "std")
#: Columns of the user's own (kept as text, ignored by jetcore) start with this prefix.
USER_PREFIX = "x_"


class MeasurementError(ValueError):
    """A measurement table that breaks a rule of docs/measurements.md.

    ``str(err)`` is one line ``FILE:LINE: column COL: problem``; the parts are also attributes
    (``source``, ``line``, ``column``, ``problem``).
    """

    def __init__(self, source: str, line: int, column: str, problem: str) -> None:
        self.source = str(source)
        self.line = int(line)
        self.column = " ".join(repr(str(column))[1:-1].split())  # printable, one line
        self.problem = " ".join(str(problem).split())  # one line, whatever the cell held
        super().__init__(f"{self.source}:{self.line}: column {self.column}: {self.problem}")

    def __reduce__(self):  # keep it picklable despite the 4-argument constructor
        return (type(self), (self.source, self.line, self.column, self.problem))


class DefaultConditionWarning(UserWarning):
    """A table lacks a condition the model needs; the model's documented default is used."""


def models() -> list:
    """The model names a table may hold."""
    return registry.names()


def quantities(model: str) -> Mapping:
    """quantity -> :class:`jetcore.models.base.Quantity` of ``model``."""
    return registry.kind(model).quantities


def conditions(model: str) -> Mapping:
    """condition column -> :class:`jetcore.models.base.Condition` of ``model``."""
    return registry.kind(model).conditions


def input_quantities(model: str) -> frozenset:
    """The quantities that are the model's input (the jet's measured drive voltage)."""
    return frozenset(q for q, s in quantities(model).items() if s.is_input)


def units() -> dict:
    """quantity -> unit over every model (a quantity name means one unit everywhere)."""
    return {q: s.unit for name in models() for q, s in quantities(name).items()}


def owner_of(quantity: str):
    """The model a quantity belongs to, or None."""
    return next((m for m in models() if quantity in quantities(m)), None)
