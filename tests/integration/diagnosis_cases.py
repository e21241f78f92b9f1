"""Reference truths for diagnosis tests (shared by the tests of this folder): a case drawn
around a model's defaults with an optional hidden effect (:func:`reference_case`) and its table
of measurements in a small bench layout (:func:`reference_table`), made by the independent
reference models of ``tests/reference``."""

import numpy as np
from reference import cases

from jetcore.data import Measurements

GAS_LAYOUT = {"pressures_bar": (9.0, 10.0), "injection_times_ms": tuple(np.round(np.arange(1.0, 6.0 + 1e-9, 0.1), 10))}
JET_LAYOUT = {"steps": ((304.0, 25.0),), "times_ms": tuple(np.round(np.arange(0.5, 25.0 + 1e-9, 0.5), 10))}


def reference_case(kind, seed, spread, effect=None, size=None, fixed=(), exact=None):
    """A reference truth: the default free set and ``fixed`` off by up to ``spread``, the effect
    at ``size`` times its typical size (its first allowed side), ``exact`` deviations on top."""
    names = [p.name for p in kind.default_free()] + list(fixed)
    case = cases.draw_case(kind.name, seed, names, spread)
    if effect is not None:
        for p in kind.effect(effect).params:
            side = 1.0 if p.null + size * p.scale <= p.upper else -1.0
            case["effect_params"][p.name] = p.null + side * size * p.scale
        case["effect"] = effect
    case["base"].update(exact or {})
    return case


def reference_table(case, **kw) -> Measurements:
    layout = GAS_LAYOUT if case["model"] == "gas_injector" else JET_LAYOUT
    return Measurements.from_frame(cases.case_table(case, **{**layout, **kw}), source="<reference>")
