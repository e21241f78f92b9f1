"""Where a fitted model fails: normalised residuals, goodness of fit and structure tests over
the data's natural order (one chart per pressure, one trace per experiment and quantity), and
the regions where the residuals stay beyond two standard deviations with one sign, named in the
user's terms ("9 bar, 1.75-2.20 ms: model high by up to 0.57 mg")."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from jetcore.data.schema import units as quantity_units
from jetcore.diagnose.statistics import ALPHA, chi2_test, lag1_autocorrelation, ordered_unique, runs_test

__all__ = ["Region", "find_regions", "residual_analysis", "region_dicts"]


@dataclass
class Region:
    group: str
    label: str
    start: float
    end: float
    n: int
    sign: int
    max_abs_residual: float
    unit: str

    def describe(self) -> str:
        side = "high" if self.sign > 0 else "low"
        return f"{self.group}, {self.label}: model {side} by up to {self.max_abs_residual:.3g} {self.unit}".strip()



def find_regions(z: np.ndarray, raw: np.ndarray, groups: Sequence, coords: np.ndarray, unit: str,
                 coord_unit: str, group_label: Callable[[object], str], threshold: float = 2.0,
                 min_points: int = 2) -> list[Region]:
    """Contiguous runs (along ``coords`` within each group) where the normalised residual ``z``
    stays beyond ``threshold`` with one sign; ``raw`` are the residuals in the data's unit."""
    out = []
    groups = np.asarray(groups)
    for g in ordered_unique(groups):
        idx = np.where(groups == g)[0]
        idx = idx[np.argsort(coords[idx], kind="stable")]
        # The side of each point beyond the threshold (0 within it); a run is a stretch of one side.
        side = np.where(np.abs(z[idx]) > threshold, np.sign(z[idx]), 0.0)
        cuts = np.flatnonzero(np.diff(side)) + 1
        for k, j in zip(np.r_[0, cuts], np.r_[cuts, len(side)]):
            if side[k] == 0 or j - k < min_points:
                continue
            run = idx[k:j]
            a, b = coords[run[0]], coords[run[-1]]
            out.append(Region(group_label(g), f"{a:.2f}-{b:.2f} {coord_unit}", float(a), float(b), len(run),
                              int(side[k]), float(np.max(np.abs(raw[run]))), unit))
    out.sort(key=lambda r: -r.max_abs_residual * r.n)
    return out



def residual_analysis(problem, predicted: np.ndarray, n_params: int, alpha: float = ALPHA) -> dict:
    """Goodness of fit, structure tests and regions of one set of predictions."""
    obs = problem.observed
    raw = predicted - obs
    std_known = problem.std is not None
    z = raw / problem.std if std_known else raw / max(np.std(raw), 1e-300)
    n = len(obs)
    dof = n - n_params
    chi2 = float(z @ z) if std_known else None
    p = chi2_test(chi2, dof)
    layout = problem.layout()
    groups, coords = layout.groups, layout.coords
    runs_p = runs_test(z, groups)
    rho, rho_p = lag1_autocorrelation(z, groups)
    regions = []
    units = quantity_units()
    for quantity in ordered_unique(problem.quantity):
        sel = np.asarray(problem.quantity) == quantity
        regions += find_regions(z[sel], raw[sel], groups[sel], coords[sel], units.get(quantity, ""), "ms",
                                lambda g: g)
    regions.sort(key=lambda r: -r.max_abs_residual * r.n)
    # Without a noise figure adequacy cannot be judged (None); the structure tests still report.
    adequate = (p is not None and p >= alpha) if std_known else None
    return {
        "n": n, "dof": dof, "rms": float(np.sqrt(np.mean(raw ** 2))), "chi2": chi2,
        "chi2_per_dof": (chi2 / dof) if chi2 is not None and dof > 0 else None, "p_value": p,
        "runs_p_value": runs_p, "lag1_autocorrelation": rho, "autocorrelation_p_value": rho_p,
        "structure": bool(runs_p < alpha or rho_p < alpha),
        "adequate": adequate, "regions": regions, "normalized_residuals": z,
    }


def region_dicts(regions: Sequence[Region], limit: int = 10) -> list:
    """The first ``limit`` regions as JSON-ready dicts."""
    return [{"group": r.group, "range": r.label, "from": r.start, "to": r.end, "points": r.n,
             "sign": "high" if r.sign > 0 else "low", "max_abs_residual": r.max_abs_residual, "unit": r.unit,
             "description": r.describe()} for r in regions[:limit]]
