"""How noisy the data are: the stated std, or an estimate from replicates, or "unknown".

A diagnosis needs a noise figure to say whether a model is consistent with the data. Where the
table states every std, that is the noise. Where it does not, replicates (rows of one quantity
measured twice or more under the same conditions: a repeated injection time at one pressure,
a trace repeated at the same sample times) give a pooled estimate per quantity, and the output
says so. Without replicates the noise is unknown: the diagnosis then ranks the candidates by
their relative evidence and says that adequacy cannot be judged; it never says "consistent with
the noise" without a noise figure.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict

import numpy as np

__all__ = ["Noise", "estimate_noise", "with_std"]


@dataclass
class Noise:
    """``source``: "stated", "replicates" or "unknown"; ``std_by_quantity``: the estimated std
    per quantity (replicates), with the degrees of freedom behind each."""

    source: str
    std_by_quantity: Dict[str, float] = field(default_factory=dict)
    dof_by_quantity: Dict[str, int] = field(default_factory=dict)

    @property
    def known(self) -> bool:
        return self.source != "unknown"

    def describe(self) -> str:
        if self.source == "stated":
            return "noise: the std stated in the table"
        if self.source == "replicates":
            parts = ", ".join(f"{q} {s:.3g} (from {self.dof_by_quantity[q]} replicate dof)"
                              for q, s in self.std_by_quantity.items())
            return f"noise estimated from replicates: {parts}"
        return "noise unknown (no std column, no replicates): adequacy cannot be judged"

    def to_dict(self) -> dict:
        return {"source": self.source, "std_by_quantity": dict(self.std_by_quantity),
                "dof_by_quantity": dict(self.dof_by_quantity), "description": self.describe()}


def estimate_noise(problem) -> Noise:
    """The noise of ``problem``'s observations (see the module docstring)."""
    if problem.std is not None:
        return Noise("stated")
    frame = problem.frame.iloc[problem.rows]
    conditions = [c for c in frame.columns
                  if c not in ("model", "experiment", "value", "std") and not c.startswith("x_")]
    std, dof = {}, {}
    for quantity in dict.fromkeys(problem.quantity):
        rows = frame[frame["quantity"] == quantity]
        # Missing conditions (a chart's time_ms) group together: dropna=False.
        groups = rows.groupby(conditions, dropna=False, sort=False)["value"]
        n, mean_sq, k = 0, 0.0, 0
        for _, values in groups:
            v = values.to_numpy(dtype=float)
            if len(v) > 1:
                mean_sq += float(np.sum((v - v.mean()) ** 2))
                n += len(v) - 1
                k += 1
        if n >= 3:
            std[quantity], dof[quantity] = float(np.sqrt(mean_sq / n)), n
    if std and set(std) == set(problem.quantity):
        return Noise("replicates", std, dof)
    return Noise("unknown")


def with_std(problem, noise: Noise):
    """``problem`` with the estimated std of ``noise`` standing in for its unknown std (the same
    problem where the std is stated or unknown)."""
    if noise.source != "replicates":
        return problem
    return problem.with_std_estimate([noise.std_by_quantity[q] for q in problem.quantity])
