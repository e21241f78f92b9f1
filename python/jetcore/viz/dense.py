"""The model between the measured points: a prediction problem's data re-laid on a dense grid
(trace samples at dense times, chart points at a dense grid of the condition the chart runs
over, e.g. the injection time at each pressure), predicted by the same model and settings, so
that sparse data do not hide a curve's structure (the gas chart's bounces, a trace's ringing).

The dense rows keep the measured times and conditions too: the curve passes through the model's
value at every measured point.
"""

from __future__ import annotations

import warnings
from typing import Optional, Sequence

import numpy as np
import pandas as pd

from jetcore.data.schema import DefaultConditionWarning
from jetcore.data.table import Measurements
from jetcore.models import registry

__all__ = ["dense_data", "dense_frame", "coordinate_column", "DENSE_MIN", "DENSE_MAX"]

#: Points per dense series: at least DENSE_MIN, ten per measured point, at most DENSE_MAX.
DENSE_MIN, DENSE_MAX = 400, 1500


def _grid(x: np.ndarray) -> np.ndarray:
    n = int(np.clip(10 * len(x), DENSE_MIN, DENSE_MAX))
    return np.union1d(np.linspace(float(np.min(x)), float(np.max(x)), n), np.round(x, 12))


def coordinate_column(problem, rows: np.ndarray) -> Optional[str]:
    """The condition column along which the layout orders the scalar observations ``rows``
    (indices into the problem's observations): the one whose values are their coordinates."""
    coords = problem.layout().coords[rows]
    frame = problem.frame.iloc[problem.rows[rows]]
    for name in registry.kind(problem.data.model).conditions:
        if name in frame.columns:
            values = frame[name].to_numpy(dtype=float)
            if np.all(np.isfinite(values)) and np.allclose(values, coords, rtol=0, atol=1e-12):
                return name
    return None


def dense_data(problem) -> Optional[Measurements]:
    """The problem's data on a dense grid (see the module docstring); None when nothing to add."""
    kind = registry.kind(problem.data.model)
    frame = problem.data.frame
    spec = {q: kind.quantities[q] for q in pd.unique(frame["quantity"])}
    is_input = frame["quantity"].map(lambda q: spec[q].is_input).to_numpy(dtype=bool)
    is_trace = frame["quantity"].map(lambda q: spec[q].kind == "trace").to_numpy(dtype=bool)
    blocks = [frame[is_input]]

    def block(template: pd.Series, n: int, **columns) -> pd.DataFrame:
        out = pd.DataFrame([template] * n).reset_index(drop=True)
        out["value"], out["std"] = 0.0, np.nan
        for name, values in columns.items():
            out[name] = values
        return out

    traces = frame[is_trace & ~is_input]
    for _, g in traces.groupby(["experiment", "quantity"], sort=False):
        grid = _grid(g["time_ms"].to_numpy(dtype=float))
        blocks.append(block(g.iloc[0], len(grid), time_ms=grid))
    scalar = np.flatnonzero(~np.isin(problem.rows, np.flatnonzero(is_trace | is_input)))
    coordinate = coordinate_column(problem, scalar) if len(scalar) else None
    if coordinate is not None:
        rows = frame.iloc[problem.rows[scalar]]
        others = [c for c in kind.conditions if c in rows.columns and c != coordinate]
        keys = rows[others].astype(str).agg("|".join, axis=1) if others else pd.Series("", index=rows.index)
        for k, ((quantity, _), g) in enumerate(rows.groupby([rows["quantity"], keys], sort=False)):
            grid = _grid(g[coordinate].to_numpy(dtype=float))
            blocks.append(block(g.iloc[0], len(grid), **{coordinate: grid},
                                experiment=[f"dense-{k}-{i}" for i in range(len(grid))]))
    elif len(scalar):
        blocks.append(frame.iloc[problem.rows[scalar]])
    if len(blocks) == 1:
        return None
    dense = pd.concat(blocks, ignore_index=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DefaultConditionWarning)  # said once for the data already
        return Measurements.from_frame(dense, source=f"{problem.data.source} (dense grid)")


def dense_frame(problem, names: Sequence[str] = (), values: Sequence[float] = ()) -> Optional[pd.DataFrame]:
    """The model of ``problem`` (with ``names`` set to ``values``) on its data's dense grid: the
    dense rows with ``predicted``, and the layout's ``group`` and ``coord`` of each. None when
    the grid cannot be made or predicted (a figure then draws the model at the measured points)."""
    try:
        data = dense_data(problem)
        if data is None:
            return None
        dense = problem.with_data(data)
        predicted = dense.predict_at(list(names), list(values))
    except (ValueError, TypeError, RuntimeError, KeyError):
        return None
    layout = dense.layout()
    out = dense.frame.iloc[dense.rows].reset_index(drop=True)
    out["predicted"], out["group"], out["coord"] = predicted, layout.groups, layout.coords
    return out[np.isfinite(out["predicted"].to_numpy(dtype=float))]
