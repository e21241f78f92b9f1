"""The injected-mass chart and what it shows (paper 001, Figs. 5 and 11): the grid of pulse
lengths, the non-monotonic zones (negative slopes, from the needle's bounces) and where the chart
turns linear at the full-open rate (the needle rests on its stop).
"""

from __future__ import annotations

import math
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from jetcore import arguments as arg
from jetcore.models.gas.injector import PAPER_EULER_DT_MS, GasInjector

__all__ = ["pulse_grid_ms", "non_monotonic_zones_ms", "linear_from_ms", "chart_report",
           "LINEAR_REL_TOL", "PAPER_GRID_MS"]
#: A chart is "linear" where every slope is within this fraction of the full-open rate.
LINEAR_REL_TOL = 0.01
#: The paper's calibration grid: 1.00 to 6.00 ms every 0.05 ms.
PAPER_GRID_MS = (1.0, 6.0, 0.05)


def pulse_grid_ms(from_ms: float, to_ms: float, step_ms: float) -> np.ndarray:
    """Pulse lengths from ``from_ms`` to ``to_ms`` (inclusive when it lies on the grid) every
    ``step_ms``; each value rounded to 1e-9 ms so that 1 + 0.05 k prints as it should."""
    from_ms = arg.real("from_ms", from_ms, 0.0, arg.MAX_TIME_MS, unit="ms")
    to_ms = arg.real("to_ms", to_ms, 0.0, arg.MAX_TIME_MS, unit="ms")
    step_ms = arg.real("step_ms", step_ms, 0.0, arg.MAX_TIME_MS, lo_open=True, unit="ms")
    if from_ms > to_ms:
        raise ValueError(f"from_ms = {from_ms:g} ms is larger than to_ms = {to_ms:g} ms")
    n = int(math.floor((to_ms - from_ms) / step_ms + 1e-9)) + 1
    if n > arg.MAX_POINTS:  # refused before the grid eats the memory
        raise ValueError(f"{n} pulse lengths from {from_ms:g} to {to_ms:g} ms every {step_ms:g} ms; "
                         f"at most {arg.MAX_POINTS} (take a larger step)")
    return np.round(from_ms + step_ms * np.arange(n), 9)


def non_monotonic_zones_ms(t_ms: Sequence[float], mass_mg: Sequence[float]) -> List[Tuple[float, float]]:
    """The spans ``(start, end)`` of pulse lengths over which the chart falls: maximal runs of
    consecutive grid intervals with m[k] < m[k-1] (paper 001: negative slopes below ~4 ms)."""
    t = np.asarray(t_ms, dtype=float)
    m = np.asarray(mass_mg, dtype=float)
    falling = np.diff(m) < 0
    zones: List[Tuple[float, float]] = []
    k = 0
    while k < len(falling):
        if falling[k]:
            j = k
            while j + 1 < len(falling) and falling[j + 1]:
                j += 1
            zones.append((float(t[k]), float(t[j + 1])))
            k = j + 1
        else:
            k += 1
    return zones


def linear_from_ms(t_ms: Sequence[float], mass_mg: Sequence[float], rate_mg_per_ms: float,
                   rel_tol: float = LINEAR_REL_TOL) -> Optional[float]:
    """The shortest pulse from which on every slope of the chart equals the full-open rate within
    ``rel_tol`` (the needle rests at its stop: the paper's linear zone); None if the chart never
    gets there within its range (or the rate is not positive)."""
    t = np.asarray(t_ms, dtype=float)
    m = np.asarray(mass_mg, dtype=float)
    if len(t) < 2 or not rate_mg_per_ms > 0:
        return None
    slope = np.diff(m) / np.diff(t)
    ok = np.abs(slope - rate_mg_per_ms) <= rel_tol * rate_mg_per_ms
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1])


def chart_report(injector: Optional[GasInjector] = None, pressure_bar: float = 9.0,
                 injection_time_ms: Optional[Sequence[float]] = None, integrator: str = "dopri5",
                 rtol: float = 1e-8, dt_ms: Optional[float] = None) -> Dict[str, Any]:
    """The chart of ``injector`` (default: the paper set) with its features, as a JSON-ready
    dict (the contract of ``jetcore chart --json``): ``pressure_bar``, ``injection_time_ms``,
    ``injected_mass_mg``, ``non_monotonic_zones_ms``, ``linear_from_ms``,
    ``full_open_rate_mg_per_ms``, ``choked``, ``seconds`` and the integrator settings."""
    inj = GasInjector.paper() if injector is None else injector
    dt = PAPER_EULER_DT_MS if dt_ms is None else dt_ms
    ts = pulse_grid_ms(*PAPER_GRID_MS) if injection_time_ms is None else np.asarray(injection_time_ms, dtype=float)
    t0 = time.perf_counter()
    masses = inj.chart(ts, pressure_bar, integrator=integrator, rtol=rtol, dt_ms=dt)
    seconds = time.perf_counter() - t0
    rate = inj.full_open_rate_mg_per_ms(pressure_bar)
    out: Dict[str, Any] = {
        "model": inj.KIND,
        "pressure_bar": float(pressure_bar),
        "integrator": integrator,
        "injection_time_ms": [float(t) for t in ts],
        "injected_mass_mg": [float(m) for m in masses],
        "non_monotonic_zones_ms": [list(z) for z in non_monotonic_zones_ms(ts, masses)],
        "linear_from_ms": linear_from_ms(ts, masses, rate),
        "full_open_rate_mg_per_ms": rate,
        "choked": inj.is_choked(pressure_bar),
        "seconds": seconds,
    }
    if integrator == "dopri5":
        out["rtol"] = float(rtol)
    else:
        out["dt_ms"] = float(dt)
    return out
