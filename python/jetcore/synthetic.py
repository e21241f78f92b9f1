"""Synthetic measurement tables: what a model predicts for an experiment plan, plus seeded
Gaussian noise, in the tidy format of spec/measurements.md, so that every workflow (compare,
fit, validate, diagnose) can be tested on known truth.

One path for both models: the plan is laid out as a noiseless table (value 0, std filled), the
model predicts every row through :mod:`jetcore.problems` (the same code the fits use, one
parallel Rust call), then ``value = prediction + std * N(0, 1)`` with
``numpy.random.default_rng(seed)``, one draw per row in table order. The model is used as
given, effects included (``GasInjector.paper().with_params(tau_eddy_ms=0.3)`` makes data with an
eddy-current lag).

``std`` (and ``std_mg``) may be one number for every row, an array with one value per row of
that quantity (table order), or a callable taking the noiseless values and returning the std
(``lambda m: 0.02 * m + 0.03`` for 2 % plus 0.03 mg). The std column holds exactly the std the
noise was drawn with; a std of 0 gives noiseless rows (their std cell is 0, so chi^2 is not
defined for them, see :mod:`jetcore.metrics`). Noise is not clipped: a closed-valve point (0 mg)
may come out slightly negative, as a real scale's reading can.
"""

from __future__ import annotations

from typing import Callable, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from jetcore.measurements import QUANTITIES, Measurements

__all__ = ["StdSpec", "gas_chart_table", "jet_trace_table", "JET_PAPER_TIMES_MS"]

#: One std for all rows, one per row, or a function of the noiseless values.
StdSpec = Union[float, Sequence[float], np.ndarray, Callable[[np.ndarray], np.ndarray]]

#: The jet validation window of paper 000 (Fig. 2: 18 ms of the 304 V step), every 0.1 ms.
JET_PAPER_TIMES_MS = tuple(np.round(np.arange(0.0, 18.0 + 1e-9, 0.1), 10))


def gas_chart_table(
    model,
    pressures_bar: Union[float, Sequence[float]],
    injection_times_ms: Sequence[float],
    std_mg: StdSpec = 0.05,
    seed: Optional[int] = 0,
    supply_voltage_V: float = 13.0,
    temperature_K: float = 293.0,
    traces: Optional[Mapping[str, Sequence[float]]] = None,
    trace_std: Optional[Mapping[str, StdSpec]] = None,
    traces_at_ms: Optional[Sequence[float]] = None,
    **problem_kw,
) -> Measurements:
    """An injected-mass chart of a gas-injector ``model``: one experiment per (pressure,
    injection time), pressure-major, ids ``p9_000, p9_001, ...``.

    ``std_mg``: the scatter of each mass [mg] (see the module docstring for the forms).
    ``traces``: optional sampled traces per experiment, quantity (``current`` [A],
    ``needle_lift`` [mm]) -> sample times [ms from the pulse start, increasing]; ``trace_std``
    gives each trace quantity's std (required: a trace's noise is not guessed);
    ``traces_at_ms``: the injection times whose experiments carry the traces (default: all).
    ``problem_kw`` go to :class:`jetcore.problems.GasProblem` (``integrator``, ``rtol``).
    """
    pressures = _positive_1d("pressures_bar", pressures_bar)
    times = _positive_1d("injection_times_ms", injection_times_ms)
    traces = dict(traces or {})
    trace_std = dict(trace_std or {})
    for quantity in traces:
        spec = QUANTITIES["gas_injector"].get(quantity)
        if spec is None or spec.kind != "trace":
            known = [q for q, s in QUANTITIES["gas_injector"].items() if s.kind == "trace"]
            raise ValueError(f"traces: {quantity!r} is not a gas-injector trace quantity (known: {', '.join(known)})")
        if quantity not in trace_std:
            raise ValueError(f"trace_std has no std for {quantity!r}; give trace_std={{{quantity!r}: ...}}")
    unknown = sorted(set(trace_std) - set(traces))
    if unknown:
        raise ValueError(f"trace_std names {unknown[0]!r}, which is not among traces")
    sample_times = {q: _increasing("traces[" + q + "]", t) for q, t in traces.items()}
    with_traces = None if traces_at_ms is None else set(np.round(_positive_1d("traces_at_ms", traces_at_ms), 12))
    digits = len(str(len(times) - 1))
    rows = []
    for p in pressures:
        for i, t in enumerate(times):
            experiment = f"p{p:g}_{i:0{digits}d}"
            base = dict(model="gas_injector", experiment=experiment, pressure_bar=float(p),
                        injection_time_ms=float(t), supply_voltage_V=float(supply_voltage_V),
                        temperature_K=float(temperature_K))
            rows.append(dict(base, quantity="injected_mass", time_ms=np.nan))
            if with_traces is None or round(float(t), 12) in with_traces:
                for quantity, ts in sample_times.items():
                    rows.extend(dict(base, quantity=quantity, time_ms=float(s)) for s in ts)
    std = {"injected_mass": std_mg, **trace_std}
    return _noisy_table(model, rows, std, seed, problem_kw)


def jet_trace_table(
    model,
    step_voltage_V: float = 304.0,
    duration_ms: float = 25.0,
    times_ms: Sequence[float] = JET_PAPER_TIMES_MS,
    quantities: Sequence[str] = ("coil_position", "piston_position"),
    std: Union[StdSpec, Mapping[str, StdSpec]] = 0.05,
    seed: Optional[int] = 0,
    repeats: int = 1,
    **problem_kw,
) -> Measurements:
    """Step-response traces of a jet-injector ``model``: a ``step_voltage_V`` step of
    ``duration_ms`` (paper 000: 304 V for 25 ms), the ``quantities`` sampled at ``times_ms``
    [ms, increasing], ``repeats`` experiments ``test1, test2, ...`` with independent noise (the
    paper repeated its test once).

    ``std``: in the quantity's unit (mm for positions, m/s for ``jet_speed``); one spec for all
    quantities or a mapping quantity -> spec. ``problem_kw`` go to
    :class:`jetcore.problems.JetProblem` (``friction``, ``integrator``, ``rtol``).
    """
    times = _increasing("times_ms", times_ms)
    if times[0] < 0:
        raise ValueError(f"times_ms[0] = {times[0]} ms is negative; times start at the pulse start (0)")
    quantities = list(quantities)
    if not quantities:
        raise ValueError("quantities is empty; name at least one of coil_position, piston_position, jet_speed")
    for quantity in quantities:
        spec = QUANTITIES["jet_injector"].get(quantity)
        if spec is None or quantity == "voltage":
            known = [q for q in QUANTITIES["jet_injector"] if q != "voltage"]
            raise ValueError(f"{quantity!r} is not a predicted jet-injector quantity (known: {', '.join(known)})")
    if len(set(quantities)) != len(quantities):
        raise ValueError(f"quantities repeat a name: {quantities}")
    if isinstance(repeats, bool) or not isinstance(repeats, (int, np.integer)) or repeats < 1:
        raise ValueError(f"repeats = {repeats!r} must be an integer >= 1")
    if isinstance(std, Mapping):
        missing = [q for q in quantities if q not in std]
        if missing:
            raise ValueError(f"std has no entry for {missing[0]!r}")
        extra = sorted(set(std) - set(quantities))
        if extra:
            raise ValueError(f"std names {extra[0]!r}, which is not among quantities")
        std_by_quantity = dict(std)
    else:
        std_by_quantity = {q: std for q in quantities}
    rows = []
    for k in range(int(repeats)):
        base = dict(model="jet_injector", experiment=f"test{k + 1}", step_voltage_V=float(step_voltage_V),
                    step_duration_ms=float(duration_ms))
        for quantity in quantities:
            rows.extend(dict(base, quantity=quantity, time_ms=float(t)) for t in times)
    return _noisy_table(model, rows, std_by_quantity, seed, problem_kw)


# --------------------------------------------------------------------------------------------


def _noisy_table(model, rows: list, std_by_quantity: Mapping[str, StdSpec], seed, problem_kw) -> Measurements:
    from jetcore.problems import problem_for

    frame = pd.DataFrame(rows)
    frame["value"] = 0.0
    frame["std"] = 0.0
    plan = Measurements.from_frame(frame, source="<synthetic plan>")
    problem = problem_for(model, plan, **problem_kw)
    clean = np.full(len(frame), np.nan)
    clean[problem.rows] = problem.predict_at()
    if not np.all(np.isfinite(clean)):
        bad = int(np.flatnonzero(~np.isfinite(clean))[0])
        errors = [e for e in getattr(problem, "last_errors", []) or [] if e]
        why = f": {errors[0]}" if errors else ""
        raise RuntimeError(f"the model failed to predict experiment {frame['experiment'].iat[bad]} "
                           f"({frame['quantity'].iat[bad]}){why}")
    std = np.empty(len(frame))
    quantity = frame["quantity"].to_numpy()
    for name, spec in std_by_quantity.items():
        rows_q = np.flatnonzero(quantity == name)
        std[rows_q] = _std_values(name, spec, clean[rows_q])
    rng = np.random.default_rng(seed)
    frame["value"] = clean + std * rng.standard_normal(len(frame))
    frame["std"] = std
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


def _positive_1d(name: str, values) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a number or a non-empty 1-D sequence")
    bad = np.flatnonzero(~np.isfinite(arr) | (arr <= 0))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] = {arr[bad[0]]} must be finite and > 0")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} repeats a value; each condition is one experiment")
    return arr


def _increasing(name: str, values) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence of times [ms]")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} holds a non-finite time")
    if np.any(np.diff(arr) <= 0):
        raise ValueError(f"{name} must be strictly increasing")
    return arr
