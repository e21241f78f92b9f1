"""The registry of models: one entry per model, the module that holds its kind.

Entries are module paths, imported on first use, so that the layers below the models (the
measurement tables, which need each model's vocabulary) can ask the registry without importing
every model first. A new model is a subpackage with a ``kind`` module that defines ``KIND`` (a
:class:`jetcore.models.base.ModelKind`), plus one line here.
"""

from __future__ import annotations

import importlib
from typing import Any, Dict, List

__all__ = ["ENTRIES", "names", "kind", "kinds", "kind_of"]

#: model name -> the module whose ``KIND`` describes it
ENTRIES: Dict[str, str] = {
    "gas_injector": "jetcore.models.gas.kind",
    "jet_injector": "jetcore.models.jet.kind",
}

_LOADED: Dict[str, Any] = {}


def names() -> List[str]:
    """The model names (as in measurement tables and JSON)."""
    return list(ENTRIES)


def kind(name: str):
    """The kind of the model called ``name`` (its short name, e.g. ``"gas"``, works too)."""
    if not isinstance(name, str):
        raise TypeError(f"a model name must be a str, got {type(name).__name__}")
    if name not in ENTRIES:
        for full in ENTRIES:
            if kind(full).short == name:
                return kind(full)
        raise ValueError(f"unknown model {name!r}; known: {', '.join(ENTRIES)}")
    if name not in _LOADED:
        _LOADED[name] = importlib.import_module(ENTRIES[name]).KIND
    return _LOADED[name]


def kinds() -> list:
    """Every model's kind, in registry order."""
    return [kind(n) for n in ENTRIES]


def kind_of(obj: Any):
    """The kind of a model object (its ``KIND``), of a measurement table (its ``model``) or of a
    model name; a TypeError for anything else."""
    if isinstance(obj, str):
        return kind(obj)
    name = getattr(type(obj), "KIND", None)
    if isinstance(name, str) and name in ENTRIES:
        return kind(name)
    name = getattr(obj, "model", None)
    if isinstance(name, str) and name in ENTRIES and hasattr(obj, "experiments"):
        return kind(name)
    raise TypeError(f"expected a jetcore model ({', '.join(k.model_class.__name__ for k in kinds())}), "
                    f"got {type(obj).__name__}")
