"""What a tolerance study of the gas injector computes (:mod:`jetcore.tolerance`): the injected-
mass chart at one rail pressure for each sampled parameter set, every chunk of sets in one
parallel sweep of the core (:meth:`GasInjector.sweep`: rayon, the GIL released).

A sampled set is the study's model with the sampled values, through
:meth:`GasInjector.with_params`: the physical scales and conditions first (``stiffness_n_per_m``,
``x_max_m``, ``temperature_k``, ...: the groups follow the physics), then the groups (``g4``,
``xi``, ...; a sampled gamma2-, Theta- or lambda2- moves the "+" set with it, eqs. 18-21).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from jetcore import arguments as arg
from jetcore.models.gas.chart import PAPER_GRID_MS, pulse_grid_ms
from jetcore.models.gas.injector import _PHYSICAL_SCALES, GasInjector, _pressure

__all__ = ["GasChartOutputs", "chart_outputs", "CONDITIONS"]

#: The study's conditions and their defaults: the paper's 9 bar chart, 1 to 6 ms every 0.05 ms.
CONDITIONS = {"pressure_bar": 9.0, "from_ms": PAPER_GRID_MS[0], "to_ms": PAPER_GRID_MS[1], "step_ms": PAPER_GRID_MS[2]}


@dataclass(frozen=True)
class GasChartOutputs:
    """The chart of every sampled set: one output column per injection time [mg]."""

    model: Dict[str, Any]
    names: Tuple[str, ...]
    pressure_bar: float
    injection_time_ms: Tuple[float, ...]

    quantity = "injected_mass_mg"
    #: ~2 ms per 101-pulse chart and core: about a second per chunk on a few cores.
    chunk_hint = 256

    @property
    def axis(self) -> Tuple[str, List[float]]:
        return "injection_time_ms", list(self.injection_time_ms)

    def _injector(self, base: GasInjector, values: Sequence[float]) -> GasInjector:
        scales = {n: float(v) for n, v in zip(self.names, values) if n in _PHYSICAL_SCALES}
        groups = {n: float(v) for n, v in zip(self.names, values) if n not in _PHYSICAL_SCALES}
        inj = base.with_params(**scales) if scales else base
        return inj.with_params(**groups) if groups else inj

    def evaluate(self, rows: np.ndarray) -> Tuple[np.ndarray, List[Optional[str]]]:
        """Masses [mg] (rows x injection times) and each row's error (None where it ran)."""
        rows = np.asarray(rows, dtype=np.float64).reshape(-1, len(self.names))
        out = np.full((rows.shape[0], len(self.injection_time_ms)), np.nan)
        errors: List[Optional[str]] = [None] * rows.shape[0]
        sets, where = [], []
        base = GasInjector.from_dict(self.model)
        for i, values in enumerate(rows):
            try:
                sets.append(self._injector(base, values))
                where.append(i)
            except (ValueError, TypeError) as err:
                errors[i] = str(err)
        if sets:
            sweep = sets[0].sweep(np.asarray(self.injection_time_ms), self.pressure_bar, param_sets=sets)
            out[where] = sweep.masses_mg
            for i, e in zip(where, sweep.errors):
                errors[i] = e
        return out, errors


def chart_outputs(model: GasInjector, names: Sequence[str], *, pressure_bar: Optional[float] = None,
                  from_ms: Optional[float] = None, to_ms: Optional[float] = None,
                  step_ms: Optional[float] = None) -> GasChartOutputs:
    """The study's outputs for ``model`` (None: a condition's default, :data:`CONDITIONS`)."""
    given = dict(pressure_bar=pressure_bar, from_ms=from_ms, to_ms=to_ms, step_ms=step_ms)
    c = {k: CONDITIONS[k] if v is None else v for k, v in given.items()}
    ts = pulse_grid_ms(c["from_ms"], c["to_ms"], c["step_ms"])
    arg.names("names", list(names), model.parameter_names())
    return GasChartOutputs(model.in_dimensionless_form().to_dict(), tuple(names), _pressure(c["pressure_bar"]),
                           tuple(float(t) for t in ts))
