"""Calibration: fit free parameters of a model to a measurement table and report the fit
(values, standard errors, correlations, what the data cannot identify, the agreement before and
after, optionally on validation data): :func:`calibrate_model`, :class:`CalibrationReport`.

The free set defaults to the model's documented one (its kind's ``default_free``: for the gas
injector the seven groups paper 001 calibrated plus the flow area, for the jet injector paper
000's hand-set friction and damping parameters; docs/models/). Any physical parameter of the
model can be freed by name (its plausible range is known), as can effect parameters (their
catalogue ranges) and user-defined effect parameters; ``NAME=LO:HI`` sets other bounds. The fit
settings are the model's (its kind's ``fit_settings``, chosen from the model's numerics).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from collections.abc import Iterable
from typing import Any, Callable, ClassVar, Optional, Sequence, Union

import numpy as np

from jetcore import arguments as arg
from jetcore._json import json_safe
from jetcore.data.table import Measurements
from jetcore.fit.compare import Comparison, check_data, comparison
from jetcore.fit.engine import FitResult, fit
from jetcore.fit.parameters import Parameter
from jetcore.fit.staged import smooth_part, staged_fit
from jetcore.models import registry
from jetcore.progress import with_progress
from jetcore.report.reader import ReaderViews

__all__ = ["CalibrationReport", "calibrate_model", "free_parameters", "parse_free", "identifiability",
           "STRONG_CORRELATION", "LOOSE_RELATIVE_STDERR"]

#: A correlation beyond this (in absolute value) flags a pair the data hardly tell apart.
STRONG_CORRELATION = 0.99
#: A relative standard error beyond this flags a parameter the data do not pin down.
LOOSE_RELATIVE_STDERR = 1.0


def parse_free(spec: Union[str, Parameter], model, custom: Sequence = ()) -> Parameter:
    """One free parameter from ``NAME`` (plausible range from the model's kind, or the effect
    catalogue) or ``NAME=LO:HI`` (explicit bounds; the scale stays the known one, else the larger
    of |LO|, |HI| over 10). A :class:`Parameter` passes through."""
    if isinstance(spec, Parameter):
        return spec
    if not isinstance(spec, str):
        raise TypeError(f"a free parameter is a name, 'NAME=LO:HI' or a Parameter; got {arg.short(spec)}")
    kind = registry.kind_of(model)
    known = kind.known_free(custom)
    name, sep, bounds = (part.strip() for part in spec.partition("="))
    if not name:
        raise ValueError(f"free parameter {spec!r}: the name is empty")
    if not sep:
        if name not in known:
            raise ValueError(f"free parameter {name!r}: no plausible range is known for it; give it as {name}=LO:HI")
        return known[name]
    parts = bounds.split(":")
    try:
        lo, hi = (float(v) for v in parts)
    except (ValueError, OverflowError):
        raise ValueError(f"free parameter {spec!r}: bounds must be LO:HI numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"free parameter {spec!r}: need finite bounds with LO < HI")
    scale = known[name].scale if name in known else max(abs(lo), abs(hi)) / 10.0
    return Parameter(name, lo, hi, scale, unit=known[name].unit if name in known else "")


def free_parameters(model, free=None, custom: Sequence = ()) -> list:
    """The free set for ``model``: None = its default set; else each item a name, a
    ``NAME=LO:HI`` string or a :class:`Parameter`. Names are checked against the model."""
    kind = registry.kind_of(model)
    if free is None:
        items = kind.default_free()
    elif isinstance(free, (str, Parameter)):
        items = [free]
    elif isinstance(free, Iterable):
        items = list(free)
    else:
        raise TypeError(f"free must be None, a name, 'NAME=LO:HI' or a sequence of them; got {arg.short(free)}")
    if not items:
        raise ValueError("free is empty: name at least one free parameter (or None: the model's default set)")
    out = [parse_free(item, model, custom) for item in items]
    names = [p.name for p in out]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"free parameter {repeated[0]!r} is named twice")
    valid = set(model.parameter_names()) | {p.name for effect in custom for p in effect.params}
    for p in out:
        if p.name not in valid:
            raise ValueError(f"{p.name!r} is not a {kind.name} parameter; known: {', '.join(sorted(valid))}")
    return out


def identifiability(result: FitResult, free: Optional[Sequence[Parameter]] = None) -> dict:
    """The parameters of a fit the data cannot identify, name -> reason: a near-singular
    direction of the Jacobian (:func:`jetcore.fit.engine.uncertainty`), a standard error at least
    as wide as the parameter's bounds (when ``free`` gives them), a relative standard error above
    :data:`LOOSE_RELATIVE_STDERR`, or a correlation beyond :data:`STRONG_CORRELATION` with
    another free parameter."""
    r = result
    bounds = {p.name: (p.lower, p.upper) for p in (free or ())}
    out = {n: "near-singular direction of the Jacobian" for n in r.unidentifiable}
    for i, (name, s, v) in enumerate(zip(r.names, r.stderr, r.values)):
        if name in out or not np.isfinite(s):
            continue
        lo, hi = bounds.get(name, (-math.inf, math.inf))
        if s >= hi - lo:
            out[name] = "standard error exceeds the width of its bounds"
        elif s > LOOSE_RELATIVE_STDERR * abs(v):
            out[name] = f"relative standard error {s / abs(v) if v else math.inf:.2g} > {LOOSE_RELATIVE_STDERR:g}"
        else:
            partners = [(r.names[j], c) for j, c in enumerate(r.correlation[i])
                        if j != i and np.isfinite(c) and abs(c) > STRONG_CORRELATION]
            if partners:
                other, c = max(partners, key=lambda t: abs(t[1]))
                out[name] = f"correlation {c:+.3f} with {other}"
    return out


@dataclass
class CalibrationReport(ReaderViews):
    """A fit and its evaluation.

    ``result``: the :class:`jetcore.fit.engine.FitResult`; ``fitted_model``: ``model`` with the
    fitted values; ``before`` / ``after``: comparisons on the fitted data; ``validation`` /
    ``validation_before``: the fitted / initial model on the validation data (None without).
    """

    REPORT_KIND: ClassVar[str] = "calibration"

    model: Any
    fitted_model: Any
    free: list
    result: FitResult
    before: Comparison
    after: Comparison
    validation: Optional[Comparison] = None
    validation_before: Optional[Comparison] = None
    custom_values: dict = field(default_factory=dict)

    @property
    def params(self) -> dict:
        """Fitted values of the free parameters, by name."""
        return self.result.params

    @property
    def parameters(self) -> list:
        """The fitted :class:`Parameter` objects (value, stderr, correlations, bounds, unit)."""
        return self.result.parameters(self.free)

    @property
    def initial(self) -> dict:
        return {n: float(v) for n, v in zip(self.result.names, self.result.initial_values)}

    @property
    def stderr(self) -> dict:
        """Standard errors from the Jacobian (inf for a parameter the data cannot identify)."""
        return self.result.stderrs

    @property
    def correlation(self):
        import pandas as pd

        names = self.result.names
        return pd.DataFrame(self.result.correlation, index=names, columns=names)

    @property
    def unidentifiable(self) -> dict:
        """Parameters the data cannot identify, name -> reason (:func:`identifiability`)."""
        return identifiability(self.result, self.free)

    @property
    def metrics_before(self) -> dict:
        return self.before.metrics

    @property
    def metrics_after(self) -> dict:
        return self.after.metrics

    @property
    def validation_metrics(self) -> Optional[dict]:
        return None if self.validation is None else self.validation.metrics

    @property
    def interrupted(self) -> bool:
        return self.result.interrupted

    def to_dict(self) -> dict:
        """JSON-ready: ``params``, ``stderr`` (null where not identifiable), ``units``,
        ``metrics_before``, ``metrics_after``, ``validation`` (metrics or null), and the
        details: ``initial``, ``free`` (bounds), ``correlation`` (names, matrix),
        ``unidentifiable`` (name -> reason), ``regions_before``, ``regions_after``,
        ``validation_before``, ``validation_regions``, ``model`` (the fitted model's to_dict),
        ``method``, ``success``, ``message``, ``interrupted``, ``n_obs``, ``chi2``,
        ``n_model_calls``, ``seconds``, ``starts``."""
        r = self.result
        return json_safe({
            "params": self.params,
            "stderr": self.stderr,
            "units": {p.name: p.unit for p in self.free},
            "metrics_before": self.metrics_before,
            "metrics_after": self.metrics_after,
            "validation": self.validation_metrics,
            "initial": self.initial,
            "free": [{"name": p.name, "lower": p.lower, "upper": p.upper, "scale": p.scale, "unit": p.unit}
                     for p in self.free],
            "correlation": {"names": list(r.names), "matrix": np.asarray(r.correlation).tolist()},
            "unidentifiable": self.unidentifiable,
            "regions_before": self.before.regions,
            "regions_after": self.after.regions,
            "validation_before": None if self.validation_before is None else self.validation_before.metrics,
            "validation_regions": None if self.validation is None else self.validation.regions,
            "validation_source": None if self.validation is None else self.validation.data.source,
            "source": self.after.data.source,
            "model": self.fitted_model.to_dict(),
            "method": r.method,
            "success": r.success,
            "message": r.message,
            "interrupted": r.interrupted,
            "n_obs": r.n_obs,
            "chi2": r.chi2,
            "n_model_calls": r.n_model_calls,
            "seconds": r.seconds,
            "starts": r.starts,
        })

    def plot(self, path=None):
        """The figure: the fitted data (model before the fit dashed) and, if given, the
        validation data, each with residuals below; written to ``path`` when given."""
        from jetcore.viz.fits import comparison_figure

        sections = [("fit", self.after, self.before)]
        if self.validation is not None:
            sections.append(("validation", self.validation, self.validation_before))
        return comparison_figure(sections, path)


def _with_staged(problem, smooth, free, direct: FitResult, max_calls, progress, settings) -> FitResult:
    """The better of ``direct`` and a staged fit from the same start; the result keeps the
    start's values and predictions, and counts the model calls and time of both."""
    settings = {k: v for k, v in settings.items() if k != "start_spread"}
    done = [direct.n_model_calls]  # progress counts the calls of every fit in one sequence

    def one(prob, fr):
        report = None if progress is None else (lambda calls, cost: progress(done[0] + calls, cost))
        r = fit(prob, fr, max_calls=max_calls, progress=report, **settings)
        done[0] += r.n_model_calls
        return r

    staged, _, first = staged_fit(problem, smooth, free, {}, one)
    calls = direct.n_model_calls + first.n_model_calls + staged.n_model_calls
    seconds = direct.seconds + first.seconds + staged.seconds
    starts = direct.starts + [{"x0": "staged", "cost": staged.cost, "x": staged.values.tolist()}]
    best = staged if staged.cost < direct.cost else direct
    return dataclasses.replace(best, initial_values=direct.initial_values, initial_predicted=direct.initial_predicted,
                               n_model_calls=calls, seconds=seconds, starts=starts,
                               interrupted=first.interrupted or staged.interrupted)


@with_progress("fit", "fit")
def calibrate_model(
    model,
    data: Measurements,
    free=None,
    *,
    validate: Optional[Measurements] = None,
    method: str = "least_squares",
    starts: int = 1,
    start_spread: Union[None, float, str] = "default",
    seed: int = 0,
    max_calls: int = 400,
    fd_step: Union[None, float, Sequence[float]] = None,
    tol: Optional[float] = None,
    progress: Optional[Callable[[int, float], None]] = None,
    zone_boundary_ms: Optional[float] = None,
    time_windows_ms: Optional[Sequence[float]] = None,
    staged: bool = True,
    **problem_options,
) -> CalibrationReport:
    """Fit ``free`` parameters of ``model`` to ``data`` and evaluate the fit.

    ``free``: None (the model's default set), or names, ``"NAME=LO:HI"`` strings and
    :class:`Parameter` objects. The fit starts from the model's current values (they must lie
    inside the bounds). ``method``: ``"least_squares"`` (std-weighted) or ``"nelder-mead"``
    (paper 001 eq. 22). ``starts``: how many starts (the first is the model itself; at most
    :data:`jetcore.arguments.MAX_STARTS`), ``max_calls`` model calls per start and pass (at most
    :data:`jetcore.arguments.MAX_FIT_CALLS`), ``seed`` of the extra starts;
    ``start_spread``: ``"default"`` (the model's setting), None (uniform inside the bounds) or a
    fraction of each scale. ``fd_step``, ``tol``: override the model's fit settings.
    ``progress(calls, cost)`` is called after every model call (``progress=True``: a bar on
    stderr, :mod:`jetcore.progress`; default silent); Ctrl-C (KeyboardInterrupt) ends
    the fit with the best point so far (``report.interrupted``). ``validate``: other
    measurements of the same model to score the fitted model on (e.g. fit at 9 bar, validate at
    8 and 10 bar). ``staged``: where the model has a smooth part of the data (the gas chart past
    its bounce zone), also fit there first and then on all the data, and keep the better fit
    (:mod:`jetcore.fit.staged`). ``problem_options`` go to the model's prediction problem
    (``integrator``, ``rtol``, ``friction``, ``custom``).
    """
    kind = check_data(model, data)
    if validate is not None:
        check_data(model, validate, "validation data")
    method = arg.choice("method", method, ("least_squares", "nelder-mead"))
    starts = arg.integer("starts", starts, 1, arg.MAX_STARTS)
    max_calls = arg.integer("max_calls", max_calls, 1, arg.MAX_FIT_CALLS)
    seed = arg.integer("seed", seed, 0, 2 ** 63 - 1)
    if start_spread not in ("default", None):
        start_spread = arg.real("start_spread", start_spread, 0.0, lo_open=True)
    tol = None if tol is None else arg.real("tol", tol, 0.0, 1.0, lo_open=True)
    staged = arg.flag("staged", staged)
    custom = list(problem_options.get("custom", ()))
    free = free_parameters(model, free, custom)
    model = kind.prepare_for_fit(model, free)
    settings = dict(kind.fit_settings)
    if fd_step is not None:
        settings["fd_step"] = fd_step
    if tol is not None:
        settings["tol"] = tol
    if start_spread != "default":
        settings["start_spread"] = start_spread
    problem = kind.problem(model, data, **problem_options)
    names = [p.name for p in free]
    x0 = problem.initial(names)
    try:  # fail now, with the model's message, rather than as NaN predictions inside the fit
        problem.model_with(names, x0)
    except (ValueError, TypeError) as err:
        raise ValueError(f"cannot free {', '.join(names)} together: {err}") from None
    # The start as a comparison: an experiment the model cannot run is named now, as compare names it.
    before = comparison(model, data, problem, problem.predict_at(names, x0), 0, zone_boundary_ms, time_windows_ms)
    result = fit(problem, free, method=method, starts=starts, seed=seed, max_calls=max_calls,
                 progress=progress, **settings)
    smooth = smooth_part(problem) if staged and method == "least_squares" and not result.interrupted else None
    if smooth is not None:
        result = _with_staged(problem, smooth, free, result, max_calls, progress, settings)
    fitted = problem.model_with(names, result.values)
    custom_values = {n: v for n, v in result.params.items() if n in problem.custom_values}
    n_free = len(free)
    at_fit = dict(zip(names, result.values))
    after = comparison(fitted, data, problem.with_values(at_fit), result.predicted, n_free, zone_boundary_ms,
                       time_windows_ms)
    validation = validation_before = None
    if validate is not None:
        vproblem = kind.problem(model, validate, **problem_options)
        both = vproblem.predict(names, np.vstack([result.initial_values, result.values]))
        validation_before = comparison(model, validate, vproblem, both[0], 0, zone_boundary_ms, time_windows_ms)
        validation = comparison(fitted, validate, vproblem.with_values(at_fit), both[1], 0, zone_boundary_ms,
                                time_windows_ms)
    return CalibrationReport(model=model, fitted_model=fitted, free=free, result=result, before=before,
                             after=after, validation=validation, validation_before=validation_before,
                             custom_values=custom_values)
