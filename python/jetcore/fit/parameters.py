"""The one parameter type of fits: a named model parameter with its bounds and typical size, and,
once fitted, its value, standard error and correlations.

A fit moves the parameters that ``vary``; ``scale`` is a typical magnitude (it sizes the finite-
difference steps and the trust region, and is the unit of "far" in a multistart). Bounds are
physical ranges, not tuned to any data. ``FreeParameter`` is the same type (the name the fit
engine's callers have always used).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Mapping, Optional

__all__ = ["Parameter", "FreeParameter"]


@dataclass(frozen=True)
class Parameter:
    """A model parameter in a fit: ``name``, bounds [``lower``, ``upper``], typical ``scale``;
    after a fit also ``value``, ``stderr`` (inf where the data do not identify it) and
    ``correlations`` (other name -> correlation coefficient). ``unit`` is for display."""

    name: str
    lower: float
    upper: float
    scale: float = 1.0
    value: Optional[float] = None
    unit: str = ""
    vary: bool = True
    stderr: Optional[float] = None
    correlations: Mapping[str, float] = field(default_factory=dict, compare=False)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a parameter needs a name, got {self.name!r}")
        lo, hi = float(self.lower), float(self.upper)
        if math.isnan(lo) or math.isnan(hi) or lo == math.inf or hi == -math.inf or not lo < hi:
            raise ValueError(f"parameter {self.name!r}: bounds [{self.lower}, {self.upper}] must be increasing")
        if not (math.isfinite(self.scale) and self.scale > 0):
            raise ValueError(f"parameter {self.name!r}: scale = {self.scale} must be a finite number > 0")

    def with_value(self, value: float, stderr: Optional[float] = None, correlations=None) -> "Parameter":
        """A copy holding a (fitted) value."""
        return replace(self, value=float(value), stderr=None if stderr is None else float(stderr),
                       correlations=dict(correlations or {}))

    @property
    def relative_stderr(self) -> Optional[float]:
        """stderr / |value| (inf when the value is 0 and the stderr is not); None before a fit."""
        if self.stderr is None or self.value is None:
            return None
        if self.value == 0:
            return 0.0 if self.stderr == 0 else math.inf
        return self.stderr / abs(self.value)


#: The name fits have always used for a parameter they move.
FreeParameter = Parameter
