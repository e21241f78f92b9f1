"""What a tolerance study of the jet injector computes (:mod:`jetcore.tolerance`): one step
shot per sampled parameter set, summarized by the peak and the steady jet speed and the
delivered volume; every chunk of sets is one parallel sweep of the core (:func:`sweep`: rayon,
the GIL released)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from jetcore import arguments as arg
from jetcore.models.jet.injector import JetInjector, sweep

__all__ = ["JetShotOutputs", "shot_outputs", "CONDITIONS", "QUANTITIES"]

#: The study's conditions and their defaults: the paper's 304 V step of 25 ms.
CONDITIONS = {"voltage": 304.0, "duration_ms": 25.0}
#: The summary quantities a study reports (one output column each).
QUANTITIES = ("peak_jet_speed_m_s", "steady_jet_speed_m_s", "delivered_volume_uL")


@dataclass(frozen=True)
class JetShotOutputs:
    """The shot summary of every sampled set: one output column per quantity."""

    model: Dict[str, Any]
    names: Tuple[str, ...]
    voltage: float
    duration_ms: float

    quantity = "value"
    #: ~3 ms per 35 ms shot and core: about a second per chunk on a few cores.
    chunk_hint = 128

    @property
    def axis(self) -> Tuple[str, List[str]]:
        return "quantity", list(QUANTITIES)

    def evaluate(self, rows: np.ndarray) -> Tuple[np.ndarray, List[Optional[str]]]:
        """The summary quantities (rows x :data:`QUANTITIES`) and each row's error (None where
        it ran; NaN also where a quantity is undefined, e.g. no jet)."""
        rows = np.asarray(rows, dtype=np.float64).reshape(-1, len(self.names))
        out = np.full((rows.shape[0], len(QUANTITIES)), np.nan)
        errors: List[Optional[str]] = [None] * rows.shape[0]
        base = JetInjector.from_dict(self.model)
        models, where = [], []
        for i, values in enumerate(rows):
            try:
                models.append(base.with_params(**{n: float(v) for n, v in zip(self.names, values)}))
                where.append(i)
            except (ValueError, TypeError) as err:
                errors[i] = str(err)
        if models:
            result = sweep(models, [self.voltage], duration_ms=self.duration_ms)
            out[where] = np.column_stack([result[q][:, 0] for q in QUANTITIES])
            for i, row_errors in zip(where, result.errors):
                errors[i] = row_errors[0]
        return out, errors


def shot_outputs(model: JetInjector, names: Sequence[str], *, voltage: Optional[float] = None,
                 duration_ms: Optional[float] = None) -> JetShotOutputs:
    """The study's outputs for ``model`` (None: a condition's default, :data:`CONDITIONS`)."""
    v = CONDITIONS["voltage"] if voltage is None else voltage
    d = CONDITIONS["duration_ms"] if duration_ms is None else duration_ms
    arg.names("names", list(names), model.parameter_names())
    return JetShotOutputs(model.to_dict(), tuple(names),
                          arg.in_range("voltage", arg.real("voltage", v, unit="V"), -arg.LIMITS["max_abs_voltage_V"],
                                       arg.LIMITS["max_abs_voltage_V"], unit="V"),
                          arg.real("duration_ms", d, 0.0, arg.MAX_TIME_MS, lo_open=True, unit="ms"))
