"""Part-to-part spreads: ``NAME=REL`` makes a parameter vary uniformly over
value x (1 - REL) .. value x (1 + REL), the interval clipped to the parameter's allowed range
(the core's; an open end stays excluded), ``value`` being the study model's own."""

from __future__ import annotations

import math
from typing import Any, Mapping, Tuple

import numpy as np

from jetcore import arguments as arg
from jetcore.tolerance.sampling import Space

__all__ = ["parse_spread", "spread_space", "REL_RANGE"]

#: A relative spread lies strictly between 0 and 1 (at 1 a parameter would reach zero).
REL_RANGE = arg.Range(0.0, 1.0, lo_open=True, hi_open=True)


def _rel(name: str, value: Any) -> float:
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise ValueError(f"spread of {name}: {value[:40]!r} is not a number; give NAME=REL with REL in "
                             f"{REL_RANGE.text()}") from None
    rel = arg.real(f"spread of {name}", value)
    if not REL_RANGE.contains(rel):
        raise ValueError(f"spread of {name} = {arg.short(rel)} is outside {REL_RANGE.text()}: REL is the relative "
                         "half-width (0.05 for +-5 %)")
    return rel


def parse_spread(text: str) -> Tuple[str, float]:
    """``"g4=0.05"`` -> ``("g4", 0.05)`` (the name is checked against the model later)."""
    name, sep, rel = str(text).partition("=")
    name = name.strip()
    if not sep or not name:
        raise ValueError(f"spread {text[:40]!r}: expected NAME=REL, e.g. g4=0.05 (+-5 %)")
    return name, _rel(name, rel.strip())


def spread_space(kind, model, spreads: Mapping[str, Any]) -> Space:
    """The :class:`Space` of ``spreads`` (name -> REL) around ``model``'s values, each name one
    of ``kind``'s parameters (a ValueError names the allowed ones and the allowed REL)."""
    if not isinstance(spreads, Mapping) or not spreads:
        raise ValueError("give at least one spread, NAME=REL (e.g. g4=0.05)")
    specs = {s.name: s for s in kind.parameters()}
    names, nominal, low, high = [], [], [], []
    for name, rel in spreads.items():
        if name not in specs:
            raise ValueError(f"unknown parameter {arg.short(name)} in a spread; the {kind.name}'s parameters: "
                             f"{', '.join(specs)}")
        r = _rel(name, rel)
        value = float(model.value_of(name))
        if value == 0.0:
            raise ValueError(f"{name} is 0 in the study's model: a relative spread does not vary it")
        a, b = sorted((value * (1 - r), value * (1 + r)))
        bounds = specs[name].bounds
        if bounds.lo is not None and a <= bounds.lo:
            a = float(np.nextafter(bounds.lo, math.inf)) if bounds.lo_open else bounds.lo
        if bounds.hi is not None and b > bounds.hi:
            b = bounds.hi  # samples lie in [a, b): b itself is never drawn
        if not a < b:
            raise ValueError(f"{name} = {value:g} with spread {r:g}: nothing is left inside its allowed range "
                             f"{bounds.text(specs[name].unit)}")
        names.append(name)
        nominal.append(value)
        low.append(a)
        high.append(b)
    return Space(tuple(names), tuple(nominal), tuple(low), tuple(high))
