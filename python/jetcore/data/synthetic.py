"""Synthetic measurement tables: what a model predicts for an experiment plan, plus seeded
Gaussian noise, in the tidy format of docs/measurements.md, so that every workflow (compare,
fit, validate, diagnose) can be tested on known truth.

One path for every model: the model's kind lays out the plan (:meth:`ModelKind.plan`: the gas
injector's charts over pressures and pulse lengths, the jet injector's step-response traces),
the plan becomes a noiseless table (value 0, std filled), the model predicts every row through
its prediction problem (the same code the fits use, one parallel Rust call), then
``value = prediction + std * N(0, 1)`` with ``numpy.random.default_rng(seed)``, one draw per row
in table order. The model is used as given, effects included
(``GasInjector.paper().with_params(tau_eddy_ms=0.3)`` makes data with an eddy-current lag).

A std may be one number for every row of a quantity, an array with one value per row of that
quantity (table order), or a callable taking the noiseless values and returning the std
(``lambda m: 0.02 * m + 0.03`` for 2 % plus 0.03 mg). The std column holds exactly the std the
noise was drawn with; a std of 0 gives noiseless rows whose std cell is empty (unknown).
Noise is not clipped: a closed-valve point (0 mg) may come out slightly negative, as a real
scale's reading can.
"""

from __future__ import annotations

from typing import Callable, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from jetcore.data.table import Measurements
from jetcore.models import registry

__all__ = ["StdSpec", "table", "noisy_table"]

#: One std for all rows, one per row, or a function of the noiseless values.
StdSpec = Union[float, Sequence[float], np.ndarray, Callable[[np.ndarray], np.ndarray]]


def table(model, *, seed: Optional[int] = 0, problem_options: Optional[Mapping] = None, **layout) -> Measurements:
    """A noisy table predicted by ``model`` in its kind's bench layout; ``layout`` overrides the
    layout's defaults (gas: ``pressures_bar``, ``injection_times_ms``, ``std`` [mg],
    ``supply_voltage_V``, ``temperature_K``, ``traces``, ``trace_std``, ``traces_at_ms``; jet:
    ``step_voltage_V``, ``duration_ms``, ``times_ms``, ``quantities``, ``std``, ``repeats``).
    ``problem_options`` go to the prediction problem (``integrator``, ``rtol``, ``friction``)."""
    rows, std = registry.kind_of(model).plan(**layout)
    return noisy_table(model, rows, std, seed, problem_options)


def noisy_table(model, rows: list, std_by_quantity: Mapping[str, StdSpec], seed: Optional[int],
                problem_options: Optional[Mapping] = None) -> Measurements:
    """The rows of a plan predicted by ``model``, plus noise of ``std_by_quantity``."""
    frame = pd.DataFrame(rows)
    frame["value"] = 0.0
    frame["std"] = np.nan
    plan = Measurements.from_frame(frame, source="<synthetic plan>")
    problem = registry.kind_of(model).problem(model, plan, **dict(problem_options or {}))
    clean = np.full(len(frame), np.nan)
    clean[problem.rows] = problem.predict_at()
    if not np.all(np.isfinite(clean)):
        bad = int(np.flatnonzero(~np.isfinite(clean))[0])
        why = problem.first_error()
        raise ValueError(f"the model failed to predict experiment {frame['experiment'].iat[bad]} "
                         f"({frame['quantity'].iat[bad]}){': ' + why if why else ''}")
    std = np.zeros(len(frame))
    quantity = frame["quantity"].to_numpy()
    for name, spec in std_by_quantity.items():
        rows_q = np.flatnonzero(quantity == name)
        std[rows_q] = _std_values(name, spec, clean[rows_q])
    rng = np.random.default_rng(seed)
    frame["value"] = clean + std * rng.standard_normal(len(frame))
    frame["std"] = np.where(std > 0, std, np.nan)  # noise-free rows: no stated scatter
    return Measurements.from_frame(frame, source="<synthetic>")


def _std_values(quantity: str, spec: StdSpec, clean: np.ndarray) -> np.ndarray:
    what = f"std of {quantity}"
    values = spec(clean.copy()) if callable(spec) else spec
    try:
        std = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be a number, an array or a callable returning numbers; got {values!r}") from None
    if std.ndim == 0:
        std = np.full(clean.shape, float(std))
    std = std.ravel()
    if std.size != clean.size:
        raise ValueError(f"{what} has {std.size} values for {clean.size} rows")
    bad = np.flatnonzero(~np.isfinite(std) | (std < 0))
    if bad.size:
        raise ValueError(f"{what}[{bad[0]}] = {std[bad[0]]}: must be finite and >= 0")
    return std
