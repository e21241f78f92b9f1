"""Hidden-effect data: measurement tables made by a model *with* chosen effects plus seeded noise,
for testing diagnosis on known truth, and the small bundled datasets of the demo and the docs.

The bundled files (``jetcore/data/bundled/*.csv``) are written by this module; run
``python -m jetcore.data.bundled`` to regenerate them (their truth is :data:`BUNDLED`).
"""

from __future__ import annotations

import os
from importlib import resources
from typing import Optional

from jetcore.data.synthetic import table
from jetcore.data.table import Measurements, load
from jetcore.models import registry

__all__ = ["BUNDLED", "MODERATE_EFFECTS", "hidden_effect_table", "bundled", "bundled_path", "write_bundled"]

#: name -> (model, hidden effect parameters, generator arguments)
BUNDLED = {
    "gas_eddy_lag": ("gas_injector", {"tau_eddy_ms": 0.15}, {"seed": 11}),
    "gas_two_effects": ("gas_injector", {"tau_eddy_ms": 0.15, "rail_compliance": 0.05}, {"seed": 12}),
    "gas_no_effect": ("gas_injector", {}, {"seed": 13}),
    "jet_tip_stiffening": ("jet_injector", {"tip_cubic_stiffness": 2e10}, {"seed": 21}),
}

#: model -> the moderate effect sizes of its kind (``ModelKind.moderate_effects``), which tests hide
#: in synthetic data.
MODERATE_EFFECTS = {k.name: dict(k.moderate_effects) for k in registry.kinds()}


def hidden_effect_table(kind: str, hidden: dict, *, seed: int, model=None, **layout) -> Measurements:
    """A table from the default model of ``kind`` (or ``model``) with the ``hidden`` effect
    parameters set, plus seeded noise, in the kind's bench layout (``layout`` overrides it)."""
    base = registry.kind(kind).default_model() if model is None else model
    truth = base.with_params(**hidden) if hidden else base
    return table(truth, seed=seed, **layout)


def bundled_path(name: str) -> str:
    """Path of a bundled dataset (see :data:`BUNDLED`)."""
    if name not in BUNDLED:
        raise ValueError(f"unknown dataset {name!r}; bundled: {', '.join(BUNDLED)}")
    return str(resources.files("jetcore.data") / "bundled" / f"{name}.csv")


def bundled(name: str) -> Measurements:
    """A bundled dataset (see :data:`BUNDLED`)."""
    return load(bundled_path(name))


def write_bundled(out_dir: Optional[str] = None) -> list:
    """(Re)write every bundled dataset into ``out_dir`` (default: the package's own folder)."""
    out_dir = out_dir or os.path.join(os.path.dirname(__file__), "bundled")
    os.makedirs(out_dir, exist_ok=True)
    paths = []
    for name, (kind, hidden, kw) in BUNDLED.items():
        path = os.path.join(out_dir, f"{name}.csv")
        hidden_effect_table(kind, hidden, **kw).write_csv(path)
        paths.append(path)
    return paths


if __name__ == "__main__":  # python -m jetcore.data.bundled [OUT_DIR]
    import sys

    for p in write_bundled(sys.argv[1] if len(sys.argv) > 1 else None):
        print(p)
