"""Bench-like measurement tables made by the independent references (no ``jetcore`` import).

The tables are pandas DataFrames in jetcore's tidy measurement format: one observation per
row, the conditions repeated on every row, columns

- gas injector: ``model, experiment, pressure_bar, injection_time_ms, supply_voltage_V,
  temperature_K, quantity, time_ms, value, std`` with ``quantity = "injected_mass"`` [mg] and an
  empty (NaN) ``time_ms`` (a scalar per experiment);
- jet injector: ``model, experiment, step_voltage_V, step_duration_ms, quantity, time_ms,
  value, std`` with ``coil_position`` / ``piston_position`` [mm, displacement from the start]
  and ``jet_speed`` [m/s] traces, ``time_ms`` from the start of the pulse.

Experiment ids and row order follow jetcore's synthetic tables (``p9_000, p9_001, ...``
pressure-major; ``test1, test2, ...``), so that a reference table can stand in for one. The
noise is ``value = clean + std * N(0, 1)`` drawn with ``numpy.random.default_rng(seed)``, one
draw per row in table order; the ``std`` column holds exactly the std it was drawn with. The
caller writes the CSV (``frame.to_csv(path, index=False)``).

The parameter sets are :class:`reference.gas.GasParams` / :class:`reference.jet.JetParams`,
effects included (``dataclasses.replace(gas.PAPER, tau_eddy_ms=0.15)``).
"""

from __future__ import annotations

import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from typing import Callable, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from . import gas, jet

__all__ = ["gas_chart_table", "jet_trace_table", "JET_PAPER_TIMES_MS", "StdSpec"]

#: One std for all rows, one per row (table order), or a function of the noiseless values.
StdSpec = Union[float, Sequence[float], np.ndarray, Callable[[np.ndarray], np.ndarray]]

#: The jet validation window of paper 000 (Fig. 2: 18 ms of the 304 V step), every 0.1 ms.
JET_PAPER_TIMES_MS = tuple(np.round(np.arange(0.0, 18.0 + 1e-9, 0.1), 10))

GAS_COLUMNS = ["model", "experiment", "pressure_bar", "injection_time_ms", "supply_voltage_V",
               "temperature_K", "quantity", "time_ms", "value", "std"]
JET_COLUMNS = ["model", "experiment", "step_voltage_V", "step_duration_ms", "quantity", "time_ms",
               "value", "std"]

# Jet trace quantity -> (JetResult attribute, unit).
_JET_QUANTITIES = {
    "coil_position": "coil_position_mm",
    "piston_position": "piston_position_mm",
    "jet_speed": "jet_speed_m_s",
}


def _gas_mass(task):
    """One pulse (a process-pool task): (params, pressure [bar], pulse [ms], rtol, atol)."""
    params, pressure_bar, t_ms, rtol, atol = task
    return gas.injected_mass_mg(t_ms, pressure_bar, rtol=rtol, atol=atol, params=params)


def _pool_context():
    # fork where the platform has it: workers inherit the imported references (and sys.path)
    # and start in milliseconds; elsewhere the platform's default.
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else None)


def gas_chart_table(
    params: Optional[gas.GasParams] = None,
    pressures_bar: Union[float, Sequence[float]] = 9.0,
    injection_times_ms: Sequence[float] = tuple(np.round(np.arange(1.0, 6.0 + 1e-9, 0.1), 10)),
    std_mg: StdSpec = 0.05,
    seed: Optional[int] = 0,
    max_workers: int = 2,
    rtol: float = 1e-8,
    atol: float = 1e-10,
) -> pd.DataFrame:
    """An injected-mass chart of the reference gas injector: one ``injected_mass`` row [mg] per
    (pressure, injection time), pressure-major, experiments ``p9_000, p9_001, ...``.

    ``params``: a :class:`reference.gas.GasParams` (default: the paper set, no effect); its
    ``supply_voltage_V`` and ``temperature_K`` fill those condition columns. For data at another
    supply voltage pass ``gas.at_supply_voltage(params, V)`` (the groups of that voltage):
    jetcore recomputes its groups from a ``supply_voltage_V`` condition the same way, whereas
    setting ``supply_voltage_V`` alone only changes the current scale. ``std_mg``: the
    scatter [mg], a number, one value per row, or a callable of the noiseless masses.
    ``max_workers``: processes that run the pulses in parallel (1 = in this process).
    ``rtol``, ``atol``: the reference's solver tolerances.
    """
    p = gas.PAPER if params is None else params
    pressures = _positive_1d("pressures_bar", pressures_bar)
    times = _positive_1d("injection_times_ms", injection_times_ms)
    if isinstance(max_workers, bool) or not isinstance(max_workers, (int, np.integer)) \
            or max_workers < 1:
        raise ValueError(f"max_workers = {max_workers!r} must be an integer >= 1")
    digits = len(str(len(times) - 1))
    rows, tasks = [], []
    for pr in pressures:
        for i, t in enumerate(times):
            rows.append(dict(model="gas_injector", experiment=f"p{pr:g}_{i:0{digits}d}",
                             pressure_bar=float(pr), injection_time_ms=float(t),
                             supply_voltage_V=float(p.supply_voltage_V),
                             temperature_K=float(p.temperature_K), quantity="injected_mass",
                             time_ms=np.nan))
            tasks.append((p, float(pr), float(t), rtol, atol))
    workers = min(int(max_workers), len(tasks))
    if workers == 1:
        clean = np.array([_gas_mass(task) for task in tasks])
    else:
        chunk = max(1, math.ceil(len(tasks) / (4 * workers)))
        with ProcessPoolExecutor(max_workers=workers, mp_context=_pool_context()) as pool:
            clean = np.array(list(pool.map(_gas_mass, tasks, chunksize=chunk)))
    frame = pd.DataFrame(rows, columns=GAS_COLUMNS[:-2])
    return _add_noise(frame, clean, {"injected_mass": std_mg}, seed, GAS_COLUMNS)


def jet_trace_table(
    params: Optional[jet.JetParams] = None,
    step_voltage_V: float = 304.0,
    duration_ms: float = 25.0,
    times_ms: Sequence[float] = JET_PAPER_TIMES_MS,
    quantities: Sequence[str] = ("coil_position", "piston_position"),
    std: Union[StdSpec, Mapping[str, StdSpec]] = 0.05,
    seed: Optional[int] = 0,
    repeats: int = 1,
    rtol: float = 1e-8,
) -> pd.DataFrame:
    """Step-response traces of the reference jet injector: a ``step_voltage_V`` step of
    ``duration_ms`` from rest, the ``quantities`` (``coil_position``, ``piston_position`` [mm,
    displacement from the start], ``jet_speed`` [m/s]) sampled at ``times_ms`` [ms from the
    pulse start, increasing], ``repeats`` experiments ``test1, test2, ...`` of the same clean
    run with independent noise. The run ends at the last sample time.

    ``std``: in the quantity's unit; one spec for all quantities or a mapping quantity -> spec
    (a number, one value per row of that quantity, or a callable of its noiseless values).
    """
    p = jet.DEFAULT if params is None else params
    times = np.atleast_1d(np.asarray(times_ms, dtype=float))
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)):
        raise ValueError("times_ms must be a non-empty 1-D sequence of finite times [ms]")
    if np.any(np.diff(times) <= 0):
        raise ValueError("times_ms must be strictly increasing")
    if times[0] < 0:
        raise ValueError(f"times_ms[0] = {times[0]} ms is negative; times start at the pulse start")
    quantities = list(quantities)
    if not quantities:
        raise ValueError(f"quantities is empty; name at least one of {', '.join(_JET_QUANTITIES)}")
    for q in quantities:
        if q not in _JET_QUANTITIES:
            raise ValueError(f"{q!r} is not a jet-injector trace quantity "
                             f"(known: {', '.join(_JET_QUANTITIES)})")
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

    t_end = float(times[-1]) if times[-1] > 0 else 1e-6
    run = jet.simulate(step_voltage_V, duration_ms, t_end_ms=t_end, rtol=rtol, params=p,
                       sample_times_ms=times)
    rows, clean = [], []
    for k in range(int(repeats)):
        for q in quantities:
            values = getattr(run, _JET_QUANTITIES[q])
            rows.extend(dict(model="jet_injector", experiment=f"test{k + 1}",
                             step_voltage_V=float(step_voltage_V),
                             step_duration_ms=float(duration_ms), quantity=q, time_ms=float(t))
                        for t in times)
            clean.append(values)
    frame = pd.DataFrame(rows, columns=JET_COLUMNS[:-2])
    return _add_noise(frame, np.concatenate(clean), std_by_quantity, seed, JET_COLUMNS)


# --------------------------------------------------------------------------------------------


def _add_noise(frame: pd.DataFrame, clean: np.ndarray, std_by_quantity: Mapping[str, StdSpec],
               seed, columns) -> pd.DataFrame:
    if not np.all(np.isfinite(clean)):
        bad = int(np.flatnonzero(~np.isfinite(clean))[0])
        raise RuntimeError(f"the reference gave no finite value for experiment "
                           f"{frame['experiment'].iat[bad]} ({frame['quantity'].iat[bad]})")
    std = np.empty(len(frame))
    quantity = frame["quantity"].to_numpy()
    for name, spec in std_by_quantity.items():
        rows_q = np.flatnonzero(quantity == name)
        std[rows_q] = _std_values(name, spec, clean[rows_q])
    rng = np.random.default_rng(seed)
    frame["value"] = clean + std * rng.standard_normal(len(frame))
    frame["std"] = std
    return frame[columns]


def _std_values(quantity: str, spec: StdSpec, clean: np.ndarray) -> np.ndarray:
    what = f"std of {quantity}"
    values = spec(clean.copy()) if callable(spec) else spec
    try:
        std = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be a number, an array or a callable returning numbers; "
                        f"got {values!r}") from None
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
