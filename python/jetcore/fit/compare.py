"""A model against measurements: every measured row predicted (one parallel Rust call) and the
agreement overall, per quantity and per region (:func:`compare`, :class:`Comparison`).

The regions are the model's (its kind's ``region_kinds``): for the gas injector per pressure,
per injection-time zone (bounce zone below ``zone_boundary_ms``, linear zone above) and per
trace time window; for the jet injector per trace time window and per experiment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Optional, Sequence

import numpy as np
import pandas as pd

from jetcore._json import json_safe
from jetcore.data.schema import MeasurementError, units as quantity_units
from jetcore.data.table import Measurements
from jetcore.fit.metrics import breakdown, metrics
from jetcore.models import registry
from jetcore.report.reader import ReaderViews

__all__ = ["Comparison", "compare", "comparison", "check_data"]


def check_data(model, data, what: str = "data") -> Any:
    """The kind of ``model`` after checking, before anything runs, that ``model`` is a model
    object, that ``data`` is a table of the same model, and that the model can run every
    experiment of it: a TypeError says what was expected, a ValueError which model the data
    belong to, a :class:`MeasurementError` the file, line and experiment the model cannot run.
    Every workflow that puts a model next to data (compare, calibrate, diagnose) starts here."""
    classes = tuple(k.model_class for k in registry.kinds())
    if not isinstance(model, classes):
        raise TypeError(f"model must be a jetcore model ({', '.join(c.__name__ for c in classes)}), "
                        f"got {type(model).__name__}")
    kind = registry.kind_of(model)
    if not isinstance(data, Measurements):
        raise TypeError(f"{what} must be a Measurements table (jetcore.load(path)), got {type(data).__name__}")
    if data.model != kind.name:
        raise ValueError(f"{what} {data.source} hold {data.model} data; the model is a {kind.name}")
    for experiment in data.experiments():
        problem = kind.condition_problem(model, data.conditions(experiment))
        if problem is not None:
            column, reason = problem
            raise MeasurementError(data.source, data.line_of(experiment), column,
                                   f"{reason}; the model cannot run experiment {experiment}")
    return kind


@dataclass
class Comparison(ReaderViews):
    """A model's predictions next to the measured rows.

    ``frame``: the compared rows of the measurement frame (model inputs such as the jet's
    voltage trace left out) plus ``predicted`` and ``residual`` (predicted - measured), in the
    quantity's unit. ``metrics``: overall agreement (:func:`jetcore.fit.metrics.metrics` keys
    plus ``unit``; when the quantities have different units, the dimensionless overall line of
    :func:`jetcore.fit.metrics.breakdown`). ``by_quantity``: quantity -> metrics. ``regions``:
    the breakdown lines (overall, per quantity, per region).
    """

    REPORT_KIND: ClassVar[str] = "comparison"

    model: Any
    data: Measurements
    frame: pd.DataFrame
    metrics: dict
    by_quantity: dict
    regions: list
    n_params: int = 0
    #: The prediction problem whose ``predict_at()`` gives ``frame["predicted"]`` (figures draw the
    #: model on a dense grid through it); None when unknown.
    problem: Any = None

    def to_dict(self) -> dict:
        """JSON-ready: ``source``, ``model`` (its name), ``n_params``, ``metrics``,
        ``by_quantity``, ``regions`` (NaN and infinity become null)."""
        return json_safe({"source": self.data.source, "model": self.data.model, "n_params": self.n_params,
                          "metrics": self.metrics, "by_quantity": self.by_quantity, "regions": self.regions})

    def plot(self, path=None, title: Optional[str] = None):
        """The figure (measured with its std band, the model, residuals below); written to
        ``path`` when given. Returns the matplotlib Figure."""
        from jetcore.viz.fits import comparison_figure

        return comparison_figure([(title or "", self, None)], path)


def compare(model, data: Measurements, *, n_params: int = 0, zone_boundary_ms: Optional[float] = None,
            time_windows_ms: Optional[Sequence[float]] = None, **problem_options) -> Comparison:
    """Predict every measured row of ``data`` with ``model`` and compare.

    ``n_params``: parameters fitted to these data (enters dof and chi2_per_dof of the overall
    line). ``zone_boundary_ms``: the bounce / linear zone boundary of the injection time
    (default: the model's). ``time_windows_ms``: window edges for trace samples (default: four
    equal windows over the traces' time span, when the data hold traces). ``problem_options`` go
    to the model's prediction problem (``integrator``, ``rtol``, ``friction``, ``custom``).
    """
    kind = check_data(model, data)
    problem = kind.problem(model, data, **problem_options)
    return comparison(model, data, problem, problem.predict_at(), n_params, zone_boundary_ms, time_windows_ms)


def comparison(model, data, problem, predicted, n_params: int = 0, zone_boundary_ms: Optional[float] = None,
               time_windows_ms=None) -> Comparison:
    """A :class:`Comparison` of predictions already made by ``problem`` (at its own values: a
    fit's problem with the fitted values set, say)."""
    kind = registry.kind_of(model)
    frame = data.frame.iloc[problem.rows].reset_index(drop=True)
    predicted = np.asarray(predicted, dtype=float)
    if not np.all(np.isfinite(predicted)):
        bad = int(np.flatnonzero(~np.isfinite(predicted))[0])
        experiment = frame["experiment"].iat[bad]
        why = problem.first_error() or ""
        why = why.removeprefix(f"experiment {experiment}: ")  # named once is enough
        where = ", ".join(f"{k} = {v:g}" for k, v in data.conditions(experiment).items())
        raise ValueError(f"{data.source}: the model cannot run experiment {experiment} ({where})"
                         f"{': ' + why if why else ''}")
    frame["predicted"] = predicted
    frame["residual"] = predicted - frame["value"].to_numpy(dtype=float)
    windows = time_windows_ms if time_windows_ms is not None else _default_windows(frame)
    needs = {"pressure": "pressure_bar", "injection_zone": "injection_time_ms", "experiment": "experiment"}
    by = []
    for region in kind.region_kinds:
        if region == "time_window":
            if windows is not None:
                by.append(region)
        elif region == "experiment":
            if frame.loc[frame["time_ms"].notna(), "experiment"].nunique() > 1:
                by.append(region)
        elif needs[region] in frame.columns:
            by.append(region)
    boundary = zone_boundary_ms if zone_boundary_ms is not None else (kind.zone_boundary_ms or 4.0)
    regions = breakdown(frame, by=by, zone_boundary_ms=boundary, time_windows_ms=windows, n_params=n_params)
    by_quantity = {r["quantity"]: _strip(r) for r in regions if r["group"] == "quantity"}
    quantities = list(pd.unique(frame["quantity"]))
    units = {quantity_units()[q] for q in quantities}
    if len(quantities) > 1 and len(units) == 1:
        overall = {"unit": units.pop(), **metrics(frame["value"], frame["predicted"], frame["std"], n_params)}
    else:
        overall = {"unit": regions[0]["unit"], **_strip(regions[0])}
    return Comparison(model=model, data=data, frame=frame, metrics=overall, by_quantity=by_quantity,
                      regions=regions, n_params=n_params, problem=problem)


def _strip(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in ("label", "group", "region", "quantity")}


def _default_windows(frame: pd.DataFrame) -> Optional[list]:
    """About four windows over the traces' span, with round edges (a 1-2-2.5-5 step in ms)."""
    times = frame["time_ms"].to_numpy(dtype=float)
    times = times[np.isfinite(times)]
    if times.size < 2 or times.max() <= times.min():
        return None
    lo, hi = float(times.min()), float(times.max())
    raw = (hi - lo) / 4.0
    decade = 10.0 ** math.floor(math.log10(raw))
    step = next(m * decade for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * decade >= raw * (1 - 1e-12))
    start = math.floor(lo / step + 1e-9) * step
    edges = [start]
    while edges[-1] < hi - 1e-9 * step:
        edges.append(round(start + len(edges) * step, 12))
    return edges
