"""The measurement that would tell rival explanations apart: the fitted rivals are simulated over
the conditions the model supports (its kind's discrimination plan: the gas injector's charts at
2-20 bar, the jet injector's steps of 100-400 V and 5-25 ms with every trace), and the single
measurement where their predictions differ most, in units of the data's noise, is reported."""

from __future__ import annotations

from typing import Mapping, Optional

import numpy as np
import pandas as pd

from jetcore.data.table import Measurements

__all__ = ["discriminating_experiment"]


def _noise_by_quantity(problem, plan_std: Mapping[str, float]) -> dict:
    """The data's own noise per quantity (the median stated or estimated std), else the kind's
    bench std for the quantities the data do not hold."""
    out = dict(plan_std)
    if problem.std is not None:
        for q in dict.fromkeys(problem.quantity):
            out[q] = float(np.median(problem.std[problem.quantity == q]))
    return out


def discriminating_experiment(kind, problem, rivals: Mapping[str, object]) -> Optional[dict]:
    """Among the kind's candidate experiments, the measurement where the fitted models of
    ``rivals`` (name -> model) differ most in units of the noise; None when none can run.
    Returns {"conditions", "quantity", "time_ms", "separation_sigma", "std", "predictions",
    "description"}."""
    rows, plan_std = kind.discrimination_plan()
    frame = pd.DataFrame(rows)
    frame["value"] = 0.0
    frame["std"] = np.nan
    plan = Measurements.from_frame(frame, source="<discrimination plan>")
    names = list(rivals)
    predictions = {}
    for name in names:
        pr = kind.problem(rivals[name], plan, **getattr(problem, "options", {}))
        predictions[name] = pr.predict_at()
    rows_used = pr.rows
    pred = np.vstack([predictions[n] for n in names])
    ok = np.all(np.isfinite(pred), axis=0)
    if not ok.any():
        return None
    noise = _noise_by_quantity(problem, plan_std)
    sub = plan.frame.iloc[rows_used].reset_index(drop=True)
    sigma = sub["quantity"].map(noise).to_numpy(dtype=float)
    spread = (pred.max(axis=0) - pred.min(axis=0)) / sigma
    spread[~ok] = -np.inf
    k = int(np.argmax(spread))
    row = sub.iloc[k]
    conditions = {c: float(row[c]) for c in kind.conditions if c in sub.columns and np.isfinite(row[c])}
    time_ms = None if not np.isfinite(row["time_ms"]) else float(row["time_ms"])
    quantity = str(row["quantity"])
    unit = kind.quantities[quantity].unit
    return {"conditions": conditions, "quantity": quantity, "time_ms": time_ms,
            "separation_sigma": float(spread[k]), "std": float(sigma[k]), "unit": unit,
            "predictions": {n: float(pred[i, k]) for i, n in enumerate(names)},
            "description": kind.describe_measurement(conditions, quantity, time_ms)}
