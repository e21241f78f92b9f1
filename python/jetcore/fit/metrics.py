"""How well a prediction matches measurements.

Conventions used throughout:

- residual = predicted - measured, so a positive ``bias`` means the model over-predicts;
- every error metric is in the unit of the quantity compared (the model's vocabulary,
  docs/measurements.md: mg, A, mm, m/s), ``r2`` and ``chi2`` are dimensionless;
- a metric that is not defined for the data is ``None``, never a made-up number: ``r2`` when the
  measured values are all equal (n = 1 included: no variance to explain), ``chi2`` when any std
  is unknown (NaN / absent) or zero, ``chi2_per_dof`` also when dof = n - n_params <= 0.

:func:`breakdown` takes the measurement frame (``Measurements.frame``) with one added column
``predicted`` (same unit as ``value``) and reports the metrics per quantity, per pressure, per
injection-time zone and per trace time window, plus an overall line.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence, Union

import numpy as np
import pandas as pd

from jetcore.data import schema

__all__ = ["BREAKDOWNS", "breakdown", "problem_breakdown", "metrics", "normalized_residuals"]

ArrayLike = Union[Sequence[float], np.ndarray, pd.Series]

#: Region kinds :func:`breakdown` knows, besides the per-quantity and overall lines.
BREAKDOWNS: tuple[str, ...] = ("pressure", "injection_zone", "time_window", "experiment")

def _units() -> dict:
    return schema.units()


def _inputs() -> frozenset:
    return frozenset(q for m in schema.models() for q in schema.input_quantities(m))


def metrics(
    measured: ArrayLike,
    predicted: ArrayLike,
    std: Union[None, float, ArrayLike] = None,
    n_params: int = 0,
) -> dict[str, Any]:
    """Agreement of ``predicted`` with ``measured`` (same unit, same length n >= 1).

    Returns a dict:

    - ``n``: number of points; ``dof``: n - n_params;
    - ``rms``: sqrt(mean(r^2)); ``mae``: mean(|r|); ``max_abs``: max(|r|); ``bias``: mean(r),
      with r = predicted - measured, all in the data's unit;
    - ``r2``: 1 - sum(r^2) / sum((measured - mean(measured))^2), None if measured is constant;
    - ``chi2``: sum((r / std)^2) when every std is known and > 0, else None;
    - ``chi2_per_dof``: chi2 / dof, None when chi2 is None or dof <= 0.

    ``std`` is one standard deviation per point (or one number for all), NaN = unknown.
    ``n_params`` is the number of parameters fitted to these data. Raises ValueError for
    mismatched lengths, no points, non-finite measured/predicted, negative or infinite std.
    """
    y, p = _paired(measured, predicted)
    n = y.size
    if isinstance(n_params, bool) or not isinstance(n_params, (int, np.integer)) or n_params < 0:
        raise ValueError(f"n_params = {n_params!r}: must be an integer >= 0")
    sigma = _std_array(std, n)
    r = p - y
    abs_r = np.abs(r)
    max_abs = float(abs_r.max())
    # Sums of squares of values scaled to <= 1, so that tiny or huge data neither underflow nor
    # overflow (the rms of 1e-200 residuals is 1e-200, not 0).
    rms = 0.0 if max_abs == 0 else max_abs * float(np.sqrt(np.mean((r / max_abs) ** 2)))
    r2 = None
    if np.ptp(y) > 0:
        deviation = y - y.mean()
        spread = float(np.abs(deviation).max())
        ratio = 0.0
        if max_abs > 0:
            ratio = float(np.sum((r / max_abs) ** 2)) / float(np.sum((deviation / spread) ** 2))
        r2 = 1.0 - ratio * (max_abs / spread) * (max_abs / spread)
    chi2 = None
    if sigma is not None and np.all(sigma > 0):  # NaN (unknown) compares False
        chi2 = float(np.sum((r / sigma) ** 2))
    dof = n - int(n_params)
    return {
        "n": n,
        "dof": dof,
        "rms": rms,
        "mae": float(abs_r.mean()),
        "max_abs": max_abs,
        "bias": float(r.mean()),
        "r2": r2,
        "chi2": chi2,
        "chi2_per_dof": None if chi2 is None or dof <= 0 else chi2 / dof,
    }


def normalized_residuals(
    measured: ArrayLike, predicted: ArrayLike, std: Union[float, ArrayLike]
) -> np.ndarray:
    """(predicted - measured) / std, dimensionless; sum of squares = ``metrics(...)['chi2']``.

    Every std must be known and > 0 (ValueError otherwise): a residual cannot be normalised by
    an unknown scatter.
    """
    y, p = _paired(measured, predicted)
    sigma = _std_array(std, y.size)
    if sigma is None or not np.all(sigma > 0):
        raise ValueError("normalized residuals need every std known and > 0")
    return (p - y) / sigma


def breakdown(
    frame: pd.DataFrame,
    by: Optional[Sequence[str]] = None,
    *,
    zone_boundary_ms: float = 4.0,
    time_windows_ms: Optional[Sequence[float]] = None,
    n_params: int = 0,
) -> list[dict[str, Any]]:
    """Metrics per quantity and per region, as a list of flat dicts (``pd.DataFrame(result)``).

    ``frame``: a measurement frame (``Measurements.frame``: columns ``quantity``, ``value``,
    optional ``std``, ``time_ms``, ``pressure_bar``, ``injection_time_ms``, ``experiment``) with
    an added ``predicted`` column in the unit of ``value``. Rows of input quantities (the jet
    ``voltage`` trace) are ignored; every other row needs a finite ``predicted``.

    ``by`` picks the regions from ``BREAKDOWNS``:

    - ``"pressure"``: per ``pressure_bar`` value ("current, 9 bar");
    - ``"injection_zone"``: ``injection_time_ms < zone_boundary_ms`` (the bounce zone: at 9 bar
      the opening bounces last ~4 ms and the chart is non-monotonic below it,
      docs/models/gas.md) vs ``>=`` (the linear zone), labelled with the injection
      times actually present ("injected_mass, injection time 1.00-3.95 ms (bounce zone, < 4 ms)");
    - ``"time_window"``: trace samples per window of ``time_windows_ms`` edges (ms, increasing;
      windows [e0, e1), [e1, e2), ..., the last one closed), scalars excluded ("current, 0-2 ms");
    - ``"experiment"``: per experiment id.

    Default (None): pressure and injection_zone when the frame has those columns, time_window
    when edges are given. Empty regions are left out.

    Each dict has ``label``, ``group`` ("overall", "quantity" or a region kind), ``region`` (the
    pressure in bar, "bounce"/"linear", the (start, end) window in ms, the experiment id, or
    None), ``quantity`` (None for the overall line), ``unit``, and the keys of :func:`metrics`.
    The first dict is the overall line: with one quantity it is that quantity in its unit; with
    several, errors in different units cannot be added, so each residual is divided by its
    quantity's scale (RMS of the measured values in ``frame``; of the predictions if those are
    all zero; else 1) and the overall metrics are of those dimensionless values (``unit`` "1";
    chi2 is unchanged by this scaling). ``n_params`` (parameters fitted to the whole frame)
    enters the overall line's dof only; per-quantity and region lines use dof = n.
    """
    data = _comparison_frame(frame)
    regions = _regions(data, by, time_windows_ms)
    quantities = list(pd.unique(data["quantity"]))
    out: list[dict[str, Any]] = [_overall(data, quantities, n_params)]
    for quantity in quantities:
        rows = data[data["quantity"] == quantity]
        unit = _units()[quantity]
        out.append(_entry(rows, quantity, "quantity", None, quantity, unit))
        for kind in regions:
            if kind == "pressure":
                for pressure, group in rows.groupby("pressure_bar", sort=True):
                    label = f"{quantity}, {_g(pressure)} bar"
                    out.append(_entry(group, label, kind, float(pressure), quantity, unit))
            elif kind == "injection_zone":
                out.extend(_zone_entries(rows, quantity, unit, zone_boundary_ms))
            elif kind == "time_window":
                out.extend(_window_entries(rows, quantity, unit, time_windows_ms))
            else:
                for experiment, group in rows.groupby("experiment", sort=False):
                    label = f"{quantity}, experiment {experiment}"
                    out.append(_entry(group, label, kind, experiment, quantity, unit))
    return out


# --------------------------------------------------------------------------------------------


def problem_breakdown(problem, predicted) -> list[dict[str, Any]]:
    """:func:`breakdown` of ``predicted`` at the measured rows of a prediction problem
    (:mod:`jetcore.fit.problem`): the regions of a fit's or a refit's predictions."""
    frame = problem.frame.iloc[problem.rows].copy()
    frame["predicted"] = predicted
    return breakdown(frame)


def _paired(measured: ArrayLike, predicted: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    y = np.asarray(measured, dtype=float).ravel()
    p = np.asarray(predicted, dtype=float).ravel()
    if y.size != p.size:
        raise ValueError(f"measured has {y.size} values, predicted {p.size}")
    if y.size == 0:
        raise ValueError("no values to compare")
    for name, values in (("measured", y), ("predicted", p)):
        if not np.all(np.isfinite(values)):
            bad = int(np.flatnonzero(~np.isfinite(values))[0])
            raise ValueError(f"{name}[{bad}] = {values[bad]} is not finite")
    return y, p


def _std_array(std: Union[None, float, ArrayLike], n: int) -> Optional[np.ndarray]:
    if std is None:
        return None
    sigma = np.asarray(std, dtype=float).ravel()
    if sigma.size == 1:
        sigma = np.full(n, sigma[0])
    if sigma.size != n:
        raise ValueError(f"std has {sigma.size} values, expected 1 or {n}")
    if np.any(sigma < 0) or np.any(np.isinf(sigma)):
        bad = int(np.flatnonzero((sigma < 0) | np.isinf(sigma))[0])
        raise ValueError(f"std[{bad}] = {sigma[bad]}: must be >= 0 and finite (NaN = unknown)")
    return sigma


def _g(x: float) -> str:
    return f"{float(x):g}"


def _comparison_frame(frame: pd.DataFrame) -> pd.DataFrame:
    if hasattr(frame, "frame") and not isinstance(frame, pd.DataFrame):
        frame = frame.frame  # a Measurements with a predicted column among its extra columns
    for name in ("quantity", "value", "predicted"):
        if name not in frame.columns:
            raise ValueError(f"breakdown needs a {name!r} column (measurement frame + predicted)")
    data = frame[~frame["quantity"].isin(_inputs())].copy()
    if data.empty:
        raise ValueError("no predicted quantity to compare (only model inputs in the frame)")
    unknown = sorted(set(data["quantity"]) - set(_units()))
    if unknown:
        raise ValueError(f"unknown quantity {unknown[0]!r} (known: {', '.join(_units())})")
    for name in ("value", "predicted"):
        data[name] = pd.to_numeric(data[name], errors="coerce").astype(float)
        bad = ~np.isfinite(data[name].to_numpy())
        if bad.any():
            row = data[bad].iloc[0]
            where = ", ".join(
                f"{k} {row[k]}" for k in ("experiment", "quantity", "time_ms") if k in row.index
            )
            raise ValueError(
                f"{name} is missing or not finite on {int(bad.sum())} rows (first: {where}); "
                "drop the rows you do not compare"
            )
    data["std"] = (
        pd.to_numeric(data["std"], errors="coerce").astype(float) if "std" in data else np.nan
    )
    return data


def _regions(data: pd.DataFrame, by: Optional[Sequence[str]], windows) -> list[str]:
    needs = {"pressure": "pressure_bar", "injection_zone": "injection_time_ms",
             "time_window": "time_ms", "experiment": "experiment"}
    if by is None:
        kinds = [k for k in ("pressure", "injection_zone") if needs[k] in data.columns]
        kinds += ["time_window"] if windows is not None else []
    else:
        kinds = [by] if isinstance(by, str) else list(by)
    for kind in kinds:
        if kind not in BREAKDOWNS:
            raise ValueError(f"unknown breakdown {kind!r} (known: {', '.join(BREAKDOWNS)})")
        if needs[kind] not in data.columns:
            raise ValueError(f"breakdown by {kind} needs a {needs[kind]!r} column")
    if "time_window" in kinds and windows is None:
        raise ValueError("breakdown by time_window needs time_windows_ms (window edges in ms)")
    if windows is not None:
        edges = np.asarray(windows, dtype=float).ravel()
        if edges.size < 2 or not np.all(np.isfinite(edges)) or np.any(np.diff(edges) <= 0):
            raise ValueError(f"time_windows_ms = {list(windows)!r}: need >= 2 increasing edges")
    return kinds


def _entry(rows: pd.DataFrame, label: str, group: str, region: Any, quantity: Optional[str],
           unit: str, n_params: int = 0, scale: Optional[np.ndarray] = None) -> dict[str, Any]:
    measured = rows["value"].to_numpy(dtype=float)
    predicted = rows["predicted"].to_numpy(dtype=float)
    std = rows["std"].to_numpy(dtype=float)
    if scale is not None:
        measured, predicted, std = measured / scale, predicted / scale, std / scale
    head = {"label": label, "group": group, "region": region, "quantity": quantity, "unit": unit}
    return {**head, **metrics(measured, predicted, std, n_params)}


def _overall(data: pd.DataFrame, quantities: list[str], n_params: int) -> dict[str, Any]:
    if len(quantities) == 1:
        return _entry(data, "overall", "overall", None, None, _units()[quantities[0]], n_params)
    scales = {}
    for quantity in quantities:
        rows = data[data["quantity"] == quantity]
        scale = 1.0
        for column in ("value", "predicted"):
            rms = float(np.sqrt(np.mean(rows[column].to_numpy(dtype=float) ** 2)))
            if rms > 0:
                scale = rms
                break
        scales[quantity] = scale
    scale = data["quantity"].map(scales).to_numpy(dtype=float)
    label = "overall (each quantity divided by the RMS of its measured values)"
    return _entry(data, label, "overall", None, None, "1", n_params, scale)


def _zone_entries(rows, quantity, unit, boundary_ms) -> list[dict[str, Any]]:
    out = []
    times = rows["injection_time_ms"]
    for region, mask, rule in (
        ("bounce", times < boundary_ms, f"< {_g(boundary_ms)} ms"),
        ("linear", times >= boundary_ms, f">= {_g(boundary_ms)} ms"),
    ):
        group = rows[mask.to_numpy()]
        if group.empty:
            continue
        low, high = group["injection_time_ms"].min(), group["injection_time_ms"].max()
        span = f"{low:.2f}" if low == high else f"{low:.2f}-{high:.2f}"
        label = f"{quantity}, injection time {span} ms ({region} zone, {rule})"
        out.append(_entry(group, label, "injection_zone", region, quantity, unit))
    return out


def _window_entries(rows, quantity, unit, edges_ms) -> list[dict[str, Any]]:
    edges = np.asarray(edges_ms, dtype=float).ravel()  # checked by _regions
    times = rows["time_ms"].to_numpy(dtype=float)  # NaN for scalars: in no window
    out = []
    for i, (start, end) in enumerate(zip(edges[:-1], edges[1:])):
        last = i == edges.size - 2
        mask = (times >= start) & ((times <= end) if last else (times < end))
        if mask.any():
            label = f"{quantity}, {_g(start)}-{_g(end)} ms"
            out.append(_entry(rows[mask], label, "time_window", (float(start), float(end)),
                              quantity, unit))
    return out
