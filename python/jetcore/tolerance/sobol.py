"""Sobol' indices of a Saltelli sample (SALib's ``sobol.analyze``: first order after Saltelli
2010, total order after Jansen 1999, 95 % bootstrap confidence half-widths), per output column.

The estimators need every row's output: the outputs of a Sobol study are kept in one matrix of
N (D + 2) rows (:class:`SobolOutputs`), written row by row as chunks arrive (the rows are the
sample's, so the matrix and the indices do not depend on the chunking). An output column that
does not vary (a pulse too short to open the needle) has no indices (None); a study with failed
rows has none either (the estimators need them all; the report names the failures).
"""

from __future__ import annotations

import math
import warnings
from typing import Dict, List, Optional

import numpy as np

__all__ = ["SobolOutputs", "BOOTSTRAP_RESAMPLES"]

#: Bootstrap resamples of SALib's confidence intervals.
BOOTSTRAP_RESAMPLES = 100


def _clean(x: float) -> Optional[float]:
    return float(x) if math.isfinite(x) else None


class SobolOutputs:
    """The outputs of every row of a Saltelli sample, and their Sobol' indices."""

    def __init__(self, sampler, n_columns: int) -> None:
        self.sampler = sampler
        self.values = np.full((sampler.n_rows, n_columns), np.nan)

    def add(self, start: int, values: np.ndarray) -> None:
        self.values[start:start + values.shape[0]] = values

    def indices(self) -> Dict[str, Dict[str, List[Optional[float]]]]:
        """``{"first", "total", "first_conf", "total_conf"}``, each parameter -> list over the
        output columns."""
        from SALib.analyze import sobol as salib_sobol

        space = self.sampler.space
        problem = space.salib_problem()
        out: Dict[str, Dict[str, List[Optional[float]]]] = {
            key: {n: [] for n in space.names} for key in ("first", "total", "first_conf", "total_conf")}
        complete = not np.isnan(self.values).any()
        for y in self.values.T:
            if not complete or not np.ptp(y) > 0:
                for table in out.values():
                    for n in space.names:
                        table[n].append(None)
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                s = salib_sobol.analyze(problem, np.ascontiguousarray(y), calc_second_order=False,
                                        num_resamples=BOOTSTRAP_RESAMPLES, seed=self.sampler.seed,
                                        print_to_console=False)
            for k, n in enumerate(space.names):
                out["first"][n].append(_clean(s["S1"][k]))
                out["total"][n].append(_clean(s["ST"][k]))
                out["first_conf"][n].append(_clean(s["S1_conf"][k]))
                out["total_conf"][n].append(_clean(s["ST_conf"][k]))
        return out
