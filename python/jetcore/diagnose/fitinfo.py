"""What a reader needs beside a diagnosis's or an improvement's fit statistics: the fitted
parameters' standard errors and units, the identifiability flags (relative standard error > 1,
|correlation| > 0.99, a near-singular Jacobian direction: :func:`jetcore.fit.calibrate.identifiability`)
and the RMS with its unit (per quantity when the quantities' units differ)."""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from jetcore.data.schema import units as quantity_units
from jetcore.fit.calibrate import identifiability

__all__ = ["fit_info", "rms_by_quantity"]


def rms_by_quantity(problem, predicted) -> dict:
    """quantity -> {"rms", "unit", "n"} of ``predicted`` - observed."""
    units = quantity_units()
    raw = np.asarray(predicted, dtype=float) - problem.observed
    quantity = np.asarray(problem.quantity)
    return {q: {"rms": float(np.sqrt(np.mean(raw[quantity == q] ** 2))), "unit": units.get(q, ""),
                "n": int(np.sum(quantity == q))} for q in dict.fromkeys(quantity)}


def fit_info(fit, free: Optional[Sequence] = None, problem=None) -> dict:
    """``stderr`` (name -> value), ``unidentifiable`` (name -> reason), ``correlation`` (names,
    matrix), and with ``problem`` ``rms_unit`` (the unit of the overall RMS; None when the
    quantities' units differ) and ``rms_by_quantity``. Empty for no fit."""
    if fit is None:
        return {}
    out = {"stderr": fit.stderrs, "unidentifiable": identifiability(fit, free),
           "correlation": {"names": list(fit.names), "matrix": np.asarray(fit.correlation).tolist()}}
    if problem is not None:
        by_q = rms_by_quantity(problem, fit.predicted)
        units = {v["unit"] for v in by_q.values()}
        out["rms_unit"] = units.pop() if len(units) == 1 else None
        out["rms_by_quantity"] = by_q
    return out
