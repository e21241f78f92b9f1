"""A model next to a measurement table: every measured row predicted for any number of parameter
vectors in one parallel Rust call.

:class:`Problem` is everything the fit engine, the comparison and the diagnosis ask of such a
pair; :class:`ModelProblem` implements it for every model, and each model's kind adds the part
that is its own (which rows it predicts, in which order the core returns them, how the core is
called: ``jetcore.models.gas.problem``, ``jetcore.models.jet.problem``).

Free parameters are named as the model names them (base parameters, effect parameters) or as a
user-defined effect's parameters (:class:`jetcore.models.effects.CustomEffect`), whose values
the problem keeps itself.
"""

from __future__ import annotations

import copy
import re
from dataclasses import dataclass
from typing import Any, Dict, List, Mapping, Optional, Protocol, Sequence

import numpy as np

__all__ = ["Layout", "FitProblem", "Problem", "ModelProblem", "FIT_RTOL", "FIT_INTEGRATOR"]

#: Tight default tolerance for fits: finite differences must see the parameters, not the steps.
FIT_RTOL = 1e-8

#: The integrator of every prediction behind a fit, a comparison or a diagnosis, for both models
#: (the one place it is chosen; a problem's ``integrator=`` overrides it). DOPRI5, not RODAS,
#: also for the jet injector whose regularised friction is stiff near rest: where that limits
#: DOPRI5's step (the piston creeping inside the regularisation band), RODAS's step is limited
#: as much by accuracy (the velocity there is a fast component held to atol, on which Rosenbrock
#: methods lose order), and elsewhere both follow the motion (a stick-slip oscillation at the
#: stiff set), so RODAS takes as many steps, at 17 right-hand sides each instead of 6. Measured with benchmarks/stiff_jet.py (3 step experiments, 1806 observations, 9 parameter
#: sets, serial): at rtol 1e-8 RODAS takes 3.7x DOPRI5's time at the spec defaults and 4.1x at the
#: stiff friction set of a diagnosis (preload 44.8 N), at rtol 1e-6 1.9x and 2.4x; DOPRI5 at 1e-8
#: (positions within 4e-7 mm of the reference) is even faster than RODAS at 1e-6 (within 1e-5 mm).
#: RODAS pays only for a stiff linear time constant (an eddy-current lag below ~2e-3 ms; 11-50x
#: faster at 1e-4 ms), where predictions interpolate to the model at 0 anyway (stiff_floors).
#: docs/numerics.md, "Stiffness".
FIT_INTEGRATOR = "dopri5"


@dataclass(frozen=True)
class Layout:
    """The data's natural order, for structure tests, regions and figures: each observation's
    group (one chart per pressure, one trace per experiment and quantity), its coordinate within
    the group, and each group's axis label."""

    groups: np.ndarray
    coords: np.ndarray
    axis: Mapping[str, str]


class FitProblem(Protocol):
    """What the fit engine needs (:func:`jetcore.fit.engine.fit`): observations, their std, and
    predictions of many parameter vectors. A ``first_error()`` method, where present, says why
    a prediction failed."""

    observed: np.ndarray
    std: Optional[np.ndarray]  # None when any std is unknown

    def predict(self, names: Sequence[str], thetas: np.ndarray) -> np.ndarray:
        """(k, n_free) parameter rows -> (k, n_obs) predictions; rows that fail are NaN."""

    def initial(self, names: Sequence[str]) -> np.ndarray:
        """The current values of the named parameters."""


class Problem(FitProblem, Protocol):
    """What a comparison and a diagnosis need from a model + data pair, besides a fit's needs."""

    kind: str
    data: Any
    frame: Any  # the data's frame (all rows)
    rows: np.ndarray  # the frame rows that are predicted (model inputs left out), in frame order
    quantity: np.ndarray
    custom: list
    custom_values: Dict[str, float]
    last_errors: List[Optional[str]]

    def value_of(self, name: str) -> float: ...

    def first_error(self) -> Optional[str]:
        """Why the last prediction failed (None when every row worked)."""

    def with_values(self, values: Mapping[str, float]) -> "Problem":
        """The same data with some parameters set (model ones through the model)."""

    def with_model(self, model) -> "Problem": ...

    def with_data(self, data) -> "Problem": ...

    def model_with(self, names: Sequence[str], values: Sequence[float]): ...

    def predict_at(self, names: Sequence[str] = (), values: Sequence[float] = ()) -> np.ndarray: ...

    def layout(self) -> Layout: ...


class ModelProblem:
    """The part of a :class:`Problem` every model shares: observed values, std, user-defined
    effects, and the prediction of many parameter vectors with per-row errors.

    A model's subclass sets ``kind`` and implements ``_build`` (sets ``rows``, the frame rows it
    predicts in frame order, ``_inverse``, where the core's output for each of those rows is, and
    ``item_labels``, what each item of the core call is in the data's words),
    ``_run(models, customs) -> (predictions, errors)`` and ``layout``."""

    kind: str = ""
    #: One label per item of the core call (an experiment, a group of experiments), in its order.
    item_labels: List[str] = []

    def __init__(self, model, data, *, custom: Sequence = (), integrator: str = FIT_INTEGRATOR,
                 rtol: float = FIT_RTOL, parallel: bool = True, **options):
        self.model = model
        self.data = data
        self.custom = list(custom)
        self.custom_values = {p.name: p.null for c in self.custom for p in c.params}
        self.integrator, self.rtol, self.parallel = integrator, float(rtol), bool(parallel)
        self.options = dict(options)
        self.frame = data.frame
        self.last_errors: List[Optional[str]] = []
        self._build()
        std = self.frame["std"].to_numpy(dtype=float)[self.rows]
        self.observed = self.frame["value"].to_numpy(dtype=float)[self.rows]
        self.std = std if np.all(np.isfinite(std) & (std > 0)) else None
        self._std_estimate = None  # an estimate that stands in for an unknown std (with_std_estimate)
        self.quantity = self.frame["quantity"].to_numpy()[self.rows]
        self._layout_made = self._layout()

    # -- what a model's subclass provides ------------------------------------------------------
    def _build(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def _run(self, models: list, customs: list):  # pragma: no cover - abstract
        raise NotImplementedError

    def _layout(self) -> Layout:  # pragma: no cover - abstract
        raise NotImplementedError

    def layout(self) -> Layout:
        """The data's natural order (:class:`Layout`), made once with the problem: it does not
        depend on the model, and every residual analysis of a diagnosis asks for it."""
        return self._layout_made

    # -- the Problem protocol ------------------------------------------------------------------
    def initial(self, names: Sequence[str]) -> np.ndarray:
        return np.array([self.value_of(n) for n in names], dtype=float)

    def value_of(self, name: str) -> float:
        if name in self.custom_values:
            return float(self.custom_values[name])
        return float(self.model.value_of(name))

    def predict(self, names: Sequence[str], thetas: np.ndarray) -> np.ndarray:
        """Predictions for each row of ``thetas``; a row whose parameters the model refuses, or
        whose run fails, is NaN and its message is in ``last_errors`` (one entry per row, None
        where it worked; refreshed by every call)."""
        thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
        if thetas.shape[1] != len(names):
            raise ValueError(f"{thetas.shape[1]} values per row for {len(names)} names")
        rows, blend = self._interpolated(list(names), thetas)
        errors: List[Optional[str]] = [None] * len(rows)
        models, customs = [], []
        for k, row in enumerate(rows):
            try:
                models.append(self._model_at(names, row))
            except (ValueError, TypeError) as err:  # out of the model's range: this row fails
                models.append(None)
                errors[k] = str(err)
            customs.append(self._custom_at(names, row))
        good = [i for i, m in enumerate(models) if m is not None]
        out = np.full((len(models), len(self.rows)), np.nan)
        if good:
            pred, run_errors = self._run([models[i] for i in good], [customs[i] for i in good])
            out[good] = pred[:, self._inverse]
            for i, e in zip(good, run_errors):
                errors[i] = self._in_data_terms(e)
        for k, (hi, w) in blend.items():  # row k ran at 0; blend it with its run at the floor
            out[k] = (1.0 - w) * out[k] + w * out[hi]
            errors[k] = errors[k] or errors[hi]
        self.last_errors = errors[: len(thetas)]
        return out[: len(thetas)]

    #: Parameters whose model gets stiff near their null value 0 (a time constant: the explicit
    #: integrator must resolve it): name -> floor. Between 0 and the floor, predictions are
    #: interpolated linearly between the model at 0 and at the floor (an effect is linear in a
    #: small time constant; docs/numerics.md), so a fit probing tiny values does not stall.
    stiff_floors: Mapping[str, float] = {}

    def _interpolated(self, names: list, thetas: np.ndarray):
        """The rows to run: ``thetas``, where a parameter strictly between 0 and its stiff floor is
        set to 0, then that row at the floor; and {row: (its row at the floor, weight)}."""
        rows, blend = [t.copy() for t in thetas], {}
        for name, floor in self.stiff_floors.items():
            if name not in names:
                continue
            j = names.index(name)
            for k in range(len(thetas)):
                v = thetas[k, j]
                if 0.0 < v < floor and k not in blend:
                    hi = thetas[k].copy()
                    rows[k][j], hi[j] = 0.0, floor
                    blend[k] = (len(rows), v / floor)
                    rows.append(hi)
        return np.array(rows), blend

    # The core names a failing item "experiment J: ..." (J its index in the call's list).
    _CORE_ITEM = re.compile(r"experiment (\d+): ")

    def _in_data_terms(self, error: Optional[str]) -> Optional[str]:
        """A core error with its item index replaced by what the item is in the data."""
        m = self._CORE_ITEM.match(error or "")
        if m is None or int(m.group(1)) >= len(self.item_labels):
            return error
        return f"{self.item_labels[int(m.group(1))]}: {error[m.end():]}"

    def first_error(self) -> Optional[str]:
        """The first error message of the last :meth:`predict` call, if any row failed."""
        return next((e for e in self.last_errors if e), None)

    def _like(self, model, data) -> "ModelProblem":
        """A problem of ``model`` on ``data`` with these settings and user-defined values."""
        p = type(self)(model, data, custom=self.custom, integrator=self.integrator, rtol=self.rtol,
                       parallel=self.parallel, **self.options)
        p.custom_values.update(self.custom_values)
        return p

    def with_data(self, data) -> "ModelProblem":
        """The same model and settings on other measurements of the model (e.g. a dense grid of
        conditions and times, to draw the model between the measured points)."""
        return self._like(self.model, data)

    def with_model(self, model) -> "ModelProblem":
        """The same data and settings with another model (user-defined values kept). The layout
        built from the data does not depend on the model, so it is shared, not built again (a
        diagnosis makes thousands of these: rebuilding took 15 % of a jet diagnosis's time)."""
        p = copy.copy(self)
        p.model = model
        p.custom_values = dict(self.custom_values)
        p.last_errors = []
        return p

    def with_std_estimate(self, std: np.ndarray) -> "ModelProblem":
        """The same problem with ``std`` (one per observation) standing in for an unknown std, in
        it and in every problem derived from it."""
        p = self.with_model(self.model)
        p.std = p._std_estimate = np.asarray(std, dtype=float)
        return p

    def restricted(self, experiments: Sequence[str]) -> "ModelProblem":
        """The same problem on some of its experiments only (an estimated std kept: it is one
        per quantity)."""
        p = self.with_data(self.data.subset(experiments=experiments))
        if self._std_estimate is not None:
            by_quantity = dict(zip(self.quantity, self._std_estimate))
            p.std = p._std_estimate = np.array([by_quantity[q] for q in p.quantity], dtype=float)
        return p

    def with_values(self, values: Mapping[str, float]) -> "ModelProblem":
        """The problem with some parameters set: model parameters through the model, the
        user-defined ones in the problem's own table."""
        own = {k: float(v) for k, v in values.items() if k not in self.custom_values}
        p = self.with_model(self.model.with_params(**own) if own else self.model)
        p.custom_values.update({k: float(v) for k, v in values.items() if k in self.custom_values})
        return p

    def model_with(self, names: Sequence[str], values: Sequence[float]):
        return self._model_at(names, values)

    def predict_at(self, names: Sequence[str] = (), values: Sequence[float] = ()) -> np.ndarray:
        return self.predict(list(names), np.array([list(values)], dtype=float).reshape(1, len(names)))[0]

    # -- helpers -------------------------------------------------------------------------------
    def _model_at(self, names: Sequence[str], values: Sequence[float]):
        own = {n: float(v) for n, v in zip(names, values) if n not in self.custom_values}
        return self.model.with_params(**own) if own else self.model

    def _custom_at(self, names: Sequence[str], values: Sequence[float]) -> dict:
        cv = dict(self.custom_values)
        cv.update({n: float(v) for n, v in zip(names, values) if n in self.custom_values})
        return cv

    def _custom_arg(self, customs: list):
        """The user-defined terms as the core takes them: (terms, names, values per set)."""
        if not self.custom:
            return None
        terms = [(c.slot, c.expression) for c in self.custom]
        names = [p.name for c in self.custom for p in c.params]
        return (terms, names, [[cv[n] for n in names] for cv in customs])

    def _order(self, order: Sequence[int]) -> None:
        """Set ``rows`` (frame order) and ``_inverse`` from the row order the core returns."""
        self.rows = np.array(sorted(order), dtype=int)
        pos = {r: i for i, r in enumerate(order)}
        self._inverse = np.array([pos[r] for r in self.rows], dtype=int)
