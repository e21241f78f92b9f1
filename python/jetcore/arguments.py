"""Checks of the arguments of public functions: one place for what "a number", "a time grid" or
"one of these names" means, and for the one-line messages that say what was wrong and what is
allowed. Every public entry point of jetcore checks its arguments here before they reach the
Rust core.

A number is a real, finite, non-bool value (numpy scalars included; an integer too large for a
float is refused, not overflowed). Ranges are closed unless the caller says otherwise.

The resource limits of every entry point are here too (:data:`MAX_TIME_MS`, :data:`MAX_POINTS`,
:data:`MAX_IMPACTS`, and the core's :data:`LIMITS`: steps of one run, the largest drive voltage),
so that an absurd request (a billion impacts, a chart step of 1e-9 ms) is refused at once with a
message that names the limit, instead of running for minutes.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Any, Iterable, Optional, Sequence

import numpy as np

from jetcore import _core

#: The integrators every model accepts, with the limits of their numbers (from the core).
INTEGRATORS = _core.integrators()
#: The core's resource limits: ``max_steps`` (accepted steps of one run), ``prediction_max_steps``
#: (of one adaptive run inside a fit or a diagnosis), ``max_abs_voltage_V`` (a jet drive's |V|).
LIMITS = _core.limits()
#: Longest pulse, run, drive or sample time of any model [ms] (a shot or an injection lasts tens
#: of ms; the core refuses longer pulses).
MAX_TIME_MS = 1e4
#: Most values in one array argument (pulse lengths of a chart, sample times, voltages of a sweep,
#: samples of a voltage trace): a 100 001-pulse chart takes about a second; more is a typo.
MAX_POINTS = 100_001
#: Most impacts of the bouncing ball that a run lists (``jetcore ball --impacts``).
MAX_IMPACTS = 10_000
#: Most starts of one fit, and most model calls per start and pass (a default fit makes ~30).
MAX_STARTS = 100
MAX_FIT_CALLS = 100_000
#: Most samples of one tolerance study (Monte Carlo rows or Sobol base samples), most workers of a
#: local cluster, and most values of a Sobol study's output matrix (N (D + 2) rows x outputs,
#: 8 bytes each: 800 MB), which its analysis needs whole (docs/tolerance.md).
MAX_SAMPLES = 100_000_000
MAX_WORKERS = 256
MAX_SOBOL_VALUES = 100_000_000

__all__ = ["short", "Range", "real", "integer", "choice", "flag", "array_1d", "times_ms", "in_range", "names",
           "integrator_options", "INTEGRATORS", "LIMITS", "MAX_TIME_MS", "MAX_POINTS", "MAX_IMPACTS", "MAX_STARTS",
           "MAX_FIT_CALLS", "MAX_SAMPLES", "MAX_WORKERS", "MAX_SOBOL_VALUES"]


def short(value: Any, width: int = 40) -> str:
    """``repr(value)`` cut to ``width`` characters (a 400-digit number prints as a few digits)."""
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        text = str(int(value))
        if len(text) > 15:
            return f"{text[0]}.{text[1:4]}e+{len(text) - 1}"
    elif isinstance(value, numbers.Real) and not isinstance(value, bool):
        return f"{float(value):.6g}"
    text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


@dataclass(frozen=True)
class Range:
    """An allowed range of finite numbers: from ``lo`` to ``hi`` (None: unbounded), an end
    excluded when it is open."""

    lo: Optional[float] = None
    hi: Optional[float] = None
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, values: Any) -> np.ndarray:
        """Which of ``values`` lie in the range (NaN and infinity never do)."""
        v = np.asarray(values, dtype=float)
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(v)
            if self.lo is not None:
                ok &= (v > self.lo) if self.lo_open else (v >= self.lo)
            if self.hi is not None:
                ok &= (v < self.hi) if self.hi_open else (v <= self.hi)
        return ok

    def text(self, unit: str = "") -> str:
        """"(0, 1000] bar", "[-inf, inf)"."""
        left = "(" if self.lo_open or self.lo is None else "["
        right = ")" if self.hi_open or self.hi is None else "]"
        lo = "-inf" if self.lo is None else f"{self.lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        return f"{left}{lo}, {hi}{right}{' ' + unit if unit else ''}"


def _float_in(v: float, lo: Optional[float], hi: Optional[float], lo_open: bool, hi_open: bool) -> bool:
    """:meth:`Range.contains` for one float, without numpy (a fit builds a model per evaluation
    and checks each of its parameters: 43 checks, 0.31 -> 0.10 ms for a gas model)."""
    if not math.isfinite(v):
        return False
    if lo is not None and not (v > lo if lo_open else v >= lo):
        return False
    return hi is None or (v < hi if hi_open else v <= hi)


def in_range(name: str, value: float, lo: Optional[float] = None, hi: Optional[float] = None, *,
             lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """``value`` if it lies in the range, else a ValueError naming the argument and the range."""
    if isinstance(value, float) and _float_in(value, lo, hi, lo_open, hi_open):
        return value
    allowed = Range(lo, hi, lo_open, hi_open)
    if not allowed.contains(value):
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} = {short(value)}{u} is outside the allowed range {allowed.text(unit)}")
    return value


def real(name: str, value: Any, lo: Optional[float] = None, hi: Optional[float] = None, *,
         lo_open: bool = False, hi_open: bool = False, unit: str = "") -> float:
    """A real, finite number (not a bool, not a string) within the optional range, as a float."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {short(value)} ({type(value).__name__})")
    try:
        v = float(value)
    except OverflowError:
        raise ValueError(f"{name} = {short(value)} is too large for a floating-point number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} = {'NaN' if math.isnan(v) else v} is not a finite number")
    return in_range(name, v, lo, hi, lo_open=lo_open, hi_open=hi_open, unit=unit)


def integer(name: str, value: Any, lo: Optional[int] = None, hi: Optional[int] = None) -> int:
    """An integer (not a bool, not a float) within the optional closed range."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {short(value)} ({type(value).__name__})")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{name} = {short(v)} is outside the allowed range "
                         f"[{'-inf' if lo is None else lo}, {'inf' if hi is None else hi}]")
    return v


def choice(name: str, value: Any, allowed: Iterable[str], aliases: Optional[dict] = None) -> str:
    """One of ``allowed`` (case-insensitive; ``aliases`` maps other spellings to a name)."""
    allowed = tuple(allowed)
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a str, one of {', '.join(map(repr, allowed))}; got {short(value)}")
    v = value.strip().lower()
    v = (aliases or {}).get(v, v)
    if v not in allowed:
        raise ValueError(f"{name} = {short(value)} is not allowed; allowed: {', '.join(map(repr, allowed))}")
    return v


def flag(name: str, value: Any) -> bool:
    """A bool (numpy bools included)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be True or False, got {short(value)}")
    return bool(value)


def array_1d(name: str, value: Any, *, allow_scalar: bool = False, min_size: int = 1,
             max_size: int = MAX_POINTS) -> np.ndarray:
    """A contiguous 1-D float64 array of finite real numbers (no bools, no strings), of at most
    ``max_size`` values."""
    if value is None or isinstance(value, (str, bytes, bool, np.bool_)):
        raise TypeError(f"{name} must be a 1-D sequence of real numbers, got {short(value)}")
    if isinstance(value, np.ndarray):
        arr = value
    else:
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError, OverflowError) as exc:
            raise TypeError(f"{name} must be a 1-D sequence of real numbers: {exc}") from None
    if arr.dtype.kind == "b" or arr.dtype.kind not in "fiu":
        if arr.dtype.kind == "O":
            for k, v in enumerate(arr.ravel()):
                real(f"{name}[{k}]", v)
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if arr.ndim == 0:
        if not allow_scalar:
            raise TypeError(f"{name} must be a 1-D sequence of numbers, got a scalar")
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise TypeError(f"{name} must be 1-D, got an array of shape {arr.shape}")
    if arr.size < min_size:
        raise ValueError(f"{name} is empty; give at least {min_size} value{'s' if min_size > 1 else ''}")
    if arr.size > max_size:
        raise ValueError(f"{name} has {arr.size} values; at most {max_size} (the limit of one array argument)")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] = {arr[bad[0]]} is not a finite number")
    return arr


def times_ms(name: str, value: Any, lo: float = 0.0, hi: float = MAX_TIME_MS, *, allow_scalar: bool = True,
             increasing: bool = False) -> np.ndarray:
    """Times in ms as a 1-D array (a scalar becomes one element), each within [lo, hi] ms."""
    arr = array_1d(name, value, allow_scalar=allow_scalar)
    out = np.flatnonzero((arr < lo) | (arr > hi))
    if out.size:
        k = out[0]
        raise ValueError(f"{name}[{k}] = {short(arr[k])} ms is outside the allowed range [{lo:g}, {hi:g}] ms")
    if increasing and arr.size > 1 and np.any(np.diff(arr) <= 0):
        k = int(np.flatnonzero(np.diff(arr) <= 0)[0]) + 1
        raise ValueError(f"{name} must be strictly increasing: {name}[{k}] = {short(arr[k])} after "
                         f"{short(arr[k - 1])} ms")
    return arr


def names(name: str, value: Any, known: Sequence[str]) -> list:
    """A list of names, each one of ``known`` (a single str is one name)."""
    items = [value] if isinstance(value, str) else value
    try:
        items = list(items)
    except TypeError:
        raise TypeError(f"{name} must be a name or a sequence of names, got {short(value)}") from None
    for item in items:
        if not isinstance(item, str):
            raise TypeError(f"{name} must hold names (str), got {short(item)}")
        if item not in known:
            raise ValueError(f"{name}: unknown name {item!r}; known: {', '.join(known)}")
    return items


def integrator_options(integrator: Any, rtol: Any, atol: Any, dt_ms: Any) -> dict:
    """The integrator options as the core takes them, each checked against the limits that hold
    for every model (:data:`INTEGRATORS`; ``atol`` None: the model's default)."""
    lim = INTEGRATORS
    return dict(integrator=choice("integrator", integrator, lim["names"], lim["aliases"]),
                rtol=real("rtol", rtol, *lim["rtol"]),
                atol=None if atol is None else real("atol", atol, *lim["atol"]),
                dt_ms=real("dt_ms", dt_ms, *lim["dt_ms"], unit="ms"))
