"""Effects: physical mechanisms a paper's base model leaves out, as optional terms of the Rust
models, off at a null value (docs/effects.md).

A built-in effect's equations are in the Rust core (``rust/core/src/models/gas/effects.rs``,
``rust/core/src/models/jet/effects.rs``); each model's kind builds its catalogue from the core's
list plus a one-line mechanism and a source. A :class:`CustomEffect` is a user's own term: an
expression over the model's state, inputs and its own parameters on a named slot, parsed once
and evaluated inside the Rust integrator (``rust/core/src/custom.rs``); from then on it is used
like a built-in one (simulate, fit, diagnose).
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from typing import Mapping, Optional, Sequence

from jetcore import _core
from jetcore.fit.parameters import Parameter

__all__ = ["EffectParam", "Effect", "CustomEffect", "custom_effect", "load_custom", "vocabulary"]


@dataclass(frozen=True)
class EffectParam:
    """One parameter of an effect: off at ``null``, allowed in [lower, upper], ``scale`` its
    typical (moderate) size away from null."""

    name: str
    unit: str
    null: float
    lower: float
    upper: float
    scale: float

    def free(self) -> Parameter:
        return Parameter(self.name, self.lower, self.upper, self.scale, unit=self.unit)

    @property
    def one_sided(self) -> bool:
        """The null value is a bound: the effect can only act one way."""
        return self.null <= self.lower or self.null >= self.upper

    def to_dict(self) -> dict:
        return {"name": self.name, "unit": self.unit, "null": self.null, "typical": self.scale,
                "lower": self.lower, "upper": self.upper}


@dataclass(frozen=True)
class Effect:
    """An effect of one model: name, mechanism, source, parameters, and the term it adds."""

    name: str
    model: str
    description: str
    source: str
    params: tuple
    term: str = ""

    @property
    def param_names(self) -> list:
        return [p.name for p in self.params]

    def free(self) -> list:
        return [p.free() for p in self.params]

    def null_values(self) -> dict:
        return {p.name: p.null for p in self.params}

    def to_dict(self) -> dict:
        return {"name": self.name, "model": self.model, "mechanism": self.description, "source": self.source,
                "term": self.term, "params": [p.to_dict() for p in self.params]}


@dataclass(frozen=True)
class CustomEffect(Effect):
    """A user-defined effect: ``expression`` on ``slot``, over the model's variables and the
    effect's own parameters (:func:`vocabulary`)."""

    slot: str = ""
    expression: str = ""

    def to_dict(self) -> dict:
        d = super().to_dict()
        d.update({"slot": self.slot, "expression": self.expression})
        return d


def vocabulary(model: str) -> dict:
    """The slots and variables of user-defined terms of ``model`` (from the core):
    ``{"slots": [...], "variables": [...]}``."""
    vocab = _core.custom_vocabulary()
    if model not in vocab:
        raise ValueError(f"unknown model {model!r}; allowed: {', '.join(vocab)}")
    return vocab[model]


def typical_scale(null: float, lower: float, upper: float) -> float:
    """A typical size when none is given: a tenth of the allowed range on the acting side."""
    span = (upper - null) if upper > null else (null - lower)
    if not math.isfinite(span) or span <= 0:
        span = max(abs(null), 1.0)
    return 0.1 * span


_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def custom_effect(model: str, name: str, slot: str, expression: str, params: Mapping,
                  description: str = "", source: str = "user-defined") -> CustomEffect:
    """A user-defined effect. ``params`` maps each parameter name to
    ``{"null": 0.0, "lower": 0.0, "upper": 1.0, "unit": "N", "typical": 0.1}`` (``unit`` and
    ``typical`` optional). The expression is compiled once here, so that errors show now."""
    vocab = vocabulary(model)
    if slot not in vocab["slots"]:
        raise ValueError(f"unknown slot {slot!r} for {model}; allowed: {', '.join(vocab['slots'])}")
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"effect name {name!r} must be an identifier")
    if not isinstance(expression, str) or not expression.strip():
        raise ValueError(f"effect {name!r}: the expression must be a non-empty string")
    if not isinstance(params, Mapping):
        raise TypeError(f"effect {name!r}: params must be a mapping of parameter name -> spec")
    ps = []
    for pname, spec in params.items():
        if not isinstance(pname, str) or not _NAME.match(pname) or pname in vocab["variables"]:
            raise ValueError(f"parameter name {pname!r} must be an identifier that is not a model variable")
        try:
            null, lo, hi = float(spec["null"]), float(spec["lower"]), float(spec["upper"])
        except (KeyError, TypeError, ValueError, OverflowError):
            raise ValueError(f"parameter {pname!r} needs numbers 'null', 'lower' and 'upper'") from None
        if not all(math.isfinite(v) for v in (null, lo, hi)) or not (lo <= null <= hi and lo < hi):
            raise ValueError(f"parameter {pname!r}: need finite lower <= null <= upper (got {lo}, {null}, {hi})")
        typical = spec.get("typical")
        scale = typical_scale(null, lo, hi) if typical is None else float(typical)
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError(f"parameter {pname!r}: typical = {typical!r} must be a number > 0")
        ps.append(EffectParam(pname, str(spec.get("unit", "")), null, lo, hi, scale))
    _core.check_custom_terms(model, [(slot, expression)], [p.name for p in ps])
    return CustomEffect(name, model, description or f"{slot} += {expression}", source, tuple(ps),
                        f"{slot}: {expression}", slot=slot, expression=expression)


def load_custom(path: str, model: Optional[str] = None) -> list:
    """User-defined effects from a JSON file: one object or a list of objects with ``name``,
    ``slot``, ``expression``, ``params`` (and optionally ``model``, ``description``)."""
    with open(path, encoding="utf-8") as fh:
        try:
            items = json.load(fh)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}:{e.lineno}: not valid JSON: {e.msg}") from None
    if isinstance(items, dict):
        items = [items]
    if not isinstance(items, list):
        raise ValueError(f"{path}: expected an object or a list of objects")
    out = []
    for k, it in enumerate(items):
        if not isinstance(it, dict):
            raise ValueError(f"{path}: item {k} must be an object")
        m = it.get("model", model)
        try:
            out.append(custom_effect(m, it["name"], it["slot"], it["expression"], it.get("params", {}),
                                     it.get("description", "")))
        except KeyError as e:
            raise ValueError(f"{path}: item {k} lacks {e.args[0]!r}") from None
        except (ValueError, TypeError) as e:
            raise ValueError(f"{path}: item {k}: {e}") from None
    return out


def catalogue_from(model: str, entries: Sequence[dict], texts: Mapping[str, tuple],
                   typical: Mapping[str, float]) -> list:
    """Effects from the core's entries (one per effect parameter: ``effect``, ``name``,
    ``unit``, ``null``, ``lower``, ``upper``, ``term``), with the mechanism and source from
    ``texts`` (effect -> (mechanism, source)) and typical sizes from ``typical``."""
    grouped: dict = {}
    for e in entries:
        lo, hi, null = float(e["lower"]), float(e["upper"]), float(e["null"])
        scale = typical.get(e["name"]) or typical_scale(null, lo, hi)
        grouped.setdefault(e["effect"], []).append((EffectParam(e["name"], e["unit"], null, lo, hi, scale),
                                                    e.get("term", "")))
    out = []
    for name, items in grouped.items():
        mechanism, source = texts.get(name, (items[0][1], "the effect catalogue"))
        out.append(Effect(name, model, mechanism, source, tuple(p for p, _ in items), items[0][1]))
    return out
