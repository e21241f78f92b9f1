"""Staged fits: first on the smooth part of the data, then on all of it.

The gas chart's bounce zone makes the least-squares objective rugged (a bounce that appears or
vanishes moves a mass by ~1e-3 mg): started a few percent away, a fit can end in one of its
local minima, while the pulses past the zone (their mass grows smoothly with the injection
time) pull the parameters into the right basin first. A model kind says which experiments form
the smooth part (:meth:`jetcore.models.base.ModelKind.smooth_experiments`); a kind without one
has no staged fit. Neither order is better everywhere (with physics missing, the smooth part
alone may pull the parameters away), so callers run both and keep the lower cost.
"""

from __future__ import annotations

from typing import Callable, Optional, Sequence

from jetcore.models import registry

__all__ = ["smooth_part", "staged_fit", "best_of"]


def smooth_part(problem):
    """``problem`` on the smooth part of its data, or None when its kind has none."""
    experiments = registry.kind(problem.kind).smooth_experiments(problem.data)
    return None if experiments is None else problem.restricted(experiments)


def staged_fit(problem, smooth, free: Sequence, start: dict, fit: Callable):
    """``fit(problem, free)`` started where ``fit(smooth, free)`` from ``start`` ended.
    Returns (the fit on all the data, the problem it started from, the smooth part's fit)."""
    first = fit(smooth.with_values(start), free)
    prob = problem.with_values(first.params)
    return fit(prob, free), prob, first


def best_of(*fits) -> Optional[object]:
    """The fit with the lowest cost (None entries skipped)."""
    fits = [f for f in fits if f is not None]
    return min(fits, key=lambda f: f.cost) if fits else None
