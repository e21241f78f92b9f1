"""Model against measurements: comparison metrics per region, calibration of named parameters,
validation on other data, and the figures.

- :func:`compare` predicts every measured row (:mod:`jetcore.problems`, one parallel Rust call)
  and reports :mod:`jetcore.metrics` overall, per quantity and per region (pressure, bounce vs
  linear injection-time zone, trace time window).
- :func:`calibrate_model` fits free parameters (:func:`jetcore.calibrate.fit`), reports values,
  standard errors, correlations and the parameters the data cannot identify, with the metrics
  before and after and on validation data.

Default free sets (what ``jetcore fit`` frees when no ``--free`` is given):

- :data:`DEFAULT_FREE_GAS`: the seven parameters paper 001 calibrated on its 9 bar chart (section
  3.2: zeta, gamma2-, gamma3, gamma4, xi, Theta-, lambda2-), plus the flow area A_FO, which the
  paper does not give (spec gas-injector.md: the 2.0 mm^2 default only reproduces the paper's
  error level). Freeing gamma2-, Theta- or lambda2- moves the "+" set with them through eqs.
  18-21 (:meth:`jetcore.gas.GasInjector.with_params`), as in the paper.
- :data:`DEFAULT_FREE_JET`: the parameters paper 000 set by hand (its Table I: F_P, C_CFF, C_BF,
  C_TA, D_C, D_P, C_VF) except D_P: the piston damping enters the piston equation (eq. 2) exactly
  as the viscous friction does (both multiply dy2/dt, eq. 3 and the regularised eq. 5 alike), so
  no data can separate them; D_P stays at the paper's 0.01 N s/m and C_VF carries the sum.

Bounds are physical ranges (a ratio of energies in [0, 1], damping >= 0, ...), not tuned to any
data; each ``scale`` is the paper's value (the size of a finite-difference step and of a
trust-region unit). Any other model or effect parameter can be freed by name: effect parameters
take their catalogue bounds (:mod:`jetcore.effects`), other parameters need explicit bounds.

Fit settings per model (:data:`FIT_SETTINGS`), chosen from the models' numerics, not from data:
the gas chart's bounce zone is piecewise smooth (a bounce that appears or vanishes moves a mass by
~1e-3 mg within a 1e-5 relative parameter change), so its least squares runs a coarse pass with
1 % difference steps (it follows the smoothed valley) and then a 0.1 % pass; it stops at a
relative cost change of 1e-4, a chi^2 change of ~0.01 on a 100-point chart. Its extra starts are
drawn near the initial guess (5 % of each scale): far starts end in the rugged zone's local
minima. The jet traces are smooth: one pass at 0.1 % steps, extra starts within half of each
scale around the initial guess.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional, Sequence, Union

import numpy as np
import pandas as pd

from jetcore.calibrate import FitResult, FreeParameter, fit
from jetcore.measurements import QUANTITIES, Measurements
from jetcore.metrics import breakdown, metrics

__all__ = [
    "DEFAULT_FREE_GAS",
    "DEFAULT_FREE_JET",
    "FIT_SETTINGS",
    "CalibrationReport",
    "Comparison",
    "calibrate_model",
    "compare",
    "default_free",
    "default_model",
    "free_parameters",
    "model_kind",
    "parse_free",
    "plot_comparisons",
]

#: Paper 001's seven calibrated groups (Table 4 values as scales) plus the flow area A_FO.
DEFAULT_FREE_GAS: tuple[FreeParameter, ...] = (
    FreeParameter("zeta", 0.0, 1.0, 0.05),  # damping ratio: >= 0, at most critical
    FreeParameter("g2_minus", 0.0, 50.0, 10.5),  # magnetic force coefficient: >= 0
    FreeParameter("g3", 0.0, 10.0, 1.3),  # gas force on S_eq per unit pressure: >= 0
    FreeParameter("g4", 0.0, 10.0, 1.7),  # Coulomb friction: >= 0
    FreeParameter("xi", 0.0, 1.0, 0.55),  # kinetic-energy ratio of an impact: in [0, 1]
    FreeParameter("theta_minus", 0.05, 20.0, 1.4),  # L/R in theta units: > 0
    FreeParameter("l2_minus", 0.0, 10.0, 0.5),  # back-EMF coefficient: >= 0 (opposes motion)
    FreeParameter("a_fo_m2", 1e-8, 2e-5, 2e-6),  # flow area: > 0, at most ~7 seat areas
)

#: Paper 000's Table I (manually set), without D_P (see the module docstring).
DEFAULT_FREE_JET: tuple[FreeParameter, ...] = (
    FreeParameter("preload_force_N", 0.0, 50.0, 4.0),
    FreeParameter("coulomb_pressure_coeff_m2", 0.0, 5e-5, 9e-6),
    # C_BF >= 1 by its meaning; above ~1.17 steady sliding becomes a stick-slip limit cycle
    # (spec jet-injector.md) that the paper's steady ~180 m/s jet rules out: free it wider with
    # explicit bounds to explore a drier ampoule.
    FreeParameter("breakaway_ratio", 1.0, 1.15, 0.1),
    FreeParameter("stribeck_coeff_s_m", 0.0, 100.0, 5.0),
    FreeParameter("coil_damping_N_s_m", 0.0, 200.0, 15.0),
    FreeParameter("viscous_friction_N_s_m", 0.0, 100.0, 9.36),
)

#: Per-model options of :func:`jetcore.calibrate.fit` (see the module docstring for why).
FIT_SETTINGS: dict[str, dict[str, Any]] = {
    "gas_injector": {"fd_step": (1e-2, 1e-3), "tol": 1e-4, "start_spread": 0.05},
    "jet_injector": {"fd_step": 1e-3, "tol": 1e-8, "start_spread": 0.5},
}

_UNITS = {name: q.unit for model in QUANTITIES.values() for name, q in model.items()}


# --------------------------------------------------------------------------------------------
# Models and free parameters


def model_kind(model) -> str:
    """``'gas_injector'`` or ``'jet_injector'`` for a model object."""
    from jetcore.gas import GasInjector
    from jetcore.jet import JetInjector

    if isinstance(model, GasInjector):
        return "gas_injector"
    if isinstance(model, JetInjector):
        return "jet_injector"
    raise TypeError(f"expected a GasInjector or JetInjector, got {type(model).__name__}")


def default_model(kind: str):
    """The paper set of a model kind: ``GasInjector.paper()`` or ``JetInjector.default()``."""
    from jetcore.gas import GasInjector
    from jetcore.jet import JetInjector

    if kind == "gas_injector":
        return GasInjector.paper()
    if kind == "jet_injector":
        return JetInjector.default()
    raise ValueError(f"unknown model {kind!r}; allowed: gas_injector, jet_injector")


def default_free(kind: str) -> list[FreeParameter]:
    """The documented default free set of a model kind."""
    if kind == "gas_injector":
        return list(DEFAULT_FREE_GAS)
    if kind == "jet_injector":
        return list(DEFAULT_FREE_JET)
    raise ValueError(f"unknown model {kind!r}; allowed: gas_injector, jet_injector")


def _known_free(kind: str, custom: Sequence = ()) -> dict[str, FreeParameter]:
    """Parameters with known bounds: the default set, then effect and custom-effect parameters."""
    from jetcore import effects

    known = {p.name: p for p in default_free(kind)}
    for effect in list(effects.catalogue(kind)) + list(custom):
        for p in effect.params:
            known.setdefault(p.name, p.free())
    return known


def parse_free(spec: Union[str, FreeParameter], kind: str, custom: Sequence = ()) -> FreeParameter:
    """One free parameter from ``NAME`` (bounds from the default set or the effect catalogue)
    or ``NAME=LO:HI`` (explicit bounds; the scale stays the known one, else the larger of
    |LO|, |HI| over 10). A :class:`FreeParameter` passes through."""
    if isinstance(spec, FreeParameter):
        return spec
    if not isinstance(spec, str):
        raise TypeError(f"a free parameter is a name, 'NAME=LO:HI' or a FreeParameter; got {spec!r}")
    known = _known_free(kind, custom)
    name, sep, bounds = (part.strip() for part in spec.partition("="))
    if not name:
        raise ValueError(f"free parameter {spec!r}: the name is empty")
    if not sep:
        if name not in known:
            raise ValueError(f"free parameter {name!r}: no default bounds are known for it; "
                             f"give them as {name}=LO:HI")
        return known[name]
    parts = bounds.split(":")
    try:
        lo, hi = (float(v) for v in parts)
    except ValueError:
        raise ValueError(f"free parameter {spec!r}: bounds must be LO:HI numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"free parameter {spec!r}: need finite bounds with LO < HI")
    scale = known[name].scale if name in known else max(abs(lo), abs(hi)) / 10.0
    return FreeParameter(name, lo, hi, scale)


def free_parameters(model, free=None, custom: Sequence = ()) -> list[FreeParameter]:
    """The free set for ``model``: None = its default set; else each item a name, a
    ``NAME=LO:HI`` string or a :class:`FreeParameter`. Names are checked against the model."""
    kind = model_kind(model)
    if free is None:
        items = default_free(kind)
    elif isinstance(free, (str, FreeParameter)):
        items = [free]
    else:
        items = list(free)
    out = [parse_free(item, kind, custom) for item in items]
    names = [p.name for p in out]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise ValueError(f"free parameter {repeated[0]!r} is named twice")
    valid = _parameter_names(model, custom)
    for p in out:
        if p.name not in valid:
            raise ValueError(f"{p.name!r} is not a {kind} parameter; known: {', '.join(sorted(valid))}")
    return out


def _parameter_names(model, custom: Sequence = ()) -> set[str]:
    names = {p.name for effect in custom for p in effect.params}
    if model_kind(model) == "jet_injector":
        return names | set(model.params)
    from jetcore.gas import EFFECTS

    return names | set(model.dimensionless()) | set(model.physical()) | set(EFFECTS.values())


def _fit_ready(model, free: Sequence[FreeParameter]):
    """A physical-form gas model with dimensionless free groups becomes the same model in the
    dimensionless form, where freeing gamma2-, Theta-, lambda2- ties the "+" set (eqs. 18-21)."""
    if model_kind(model) != "gas_injector" or model.form == "dimensionless":
        return model
    from jetcore.gas import GasInjector

    physical_names = set(model.physical())
    if any(p.name in set(model.dimensionless()) - physical_names for p in free):
        return GasInjector(model.dimensionless(), form="dimensionless", effects=model.effects)
    return model


# --------------------------------------------------------------------------------------------
# Comparison


@dataclass
class Comparison:
    """A model's predictions next to the measured rows.

    ``frame``: the compared rows of the measurement frame (model inputs such as the jet's
    voltage trace left out) plus ``predicted`` and ``residual`` (predicted - measured), in the
    quantity's unit. ``metrics``: overall agreement (:func:`jetcore.metrics.metrics` keys plus
    ``unit``; when the quantities have different units, the dimensionless overall line of
    :func:`jetcore.metrics.breakdown`). ``by_quantity``: quantity -> metrics. ``regions``: the
    breakdown lines (overall, per quantity, per pressure, per injection zone, per time window,
    per experiment).
    """

    model: Any
    data: Measurements
    frame: pd.DataFrame
    metrics: dict
    by_quantity: dict
    regions: list
    n_params: int = 0

    def to_dict(self) -> dict:
        """JSON-ready: ``source``, ``model`` (kind), ``n_params``, ``metrics``, ``by_quantity``,
        ``regions`` (NaN and infinity become null)."""
        return _json_safe({
            "source": self.data.source,
            "model": self.data.model,
            "n_params": self.n_params,
            "metrics": self.metrics,
            "by_quantity": self.by_quantity,
            "regions": self.regions,
        })

    def plot(self, path, title: Optional[str] = None) -> None:
        """Write the figure: measured (with its std band) and model per quantity, residuals below."""
        plot_comparisons(path, [(title or "", self, None)])


def compare(model, data: Measurements, *, n_params: int = 0, zone_boundary_ms: float = 4.0,
            time_windows_ms: Optional[Sequence[float]] = None, **problem_kw) -> Comparison:
    """Predict every measured row of ``data`` with ``model`` and compare.

    ``n_params``: parameters fitted to these data (enters dof and chi2_per_dof of the overall
    line). ``zone_boundary_ms``: the bounce / linear zone boundary of the injection time (spec:
    ~4 ms at 9 bar). ``time_windows_ms``: window edges for trace samples (default: four equal
    windows over the traces' time span, when the data hold traces). ``problem_kw`` go to
    :func:`jetcore.problems.problem_for` (``integrator``, ``rtol``, ``friction``, ``custom``).
    """
    from jetcore.problems import problem_for

    if not isinstance(data, Measurements):
        raise TypeError(f"data must be a Measurements, got {type(data).__name__}")
    kind = model_kind(model)
    if data.model != kind:
        raise ValueError(f"{data.source} holds {data.model} data; the model is a {kind}")
    problem = problem_for(model, data, **problem_kw)
    predicted = problem.predict_at()
    return _comparison(model, data, problem, predicted, n_params, zone_boundary_ms, time_windows_ms)


def _comparison(model, data, problem, predicted, n_params, zone_boundary_ms=4.0, time_windows_ms=None) -> Comparison:
    frame = data.frame.iloc[problem.rows].reset_index(drop=True)
    predicted = np.asarray(predicted, dtype=float)
    if not np.all(np.isfinite(predicted)):
        bad = int(np.flatnonzero(~np.isfinite(predicted))[0])
        errors = [e for e in (getattr(problem, "last_errors", None) or []) if e]
        why = f": {errors[0]}" if errors else ""
        raise RuntimeError(f"the model failed on experiment {frame['experiment'].iat[bad]} "
                           f"({frame['quantity'].iat[bad]}){why}")
    frame["predicted"] = predicted
    frame["residual"] = predicted - frame["value"].to_numpy(dtype=float)
    windows = time_windows_ms
    if windows is None:
        windows = _default_windows(frame)
    by = [k for k, col in (("pressure", "pressure_bar"), ("injection_zone", "injection_time_ms"))
          if col in frame.columns]
    if windows is not None:
        by.append("time_window")
    traces = frame[frame["time_ms"].notna()]
    if traces["experiment"].nunique() > 1 and data.model == "jet_injector":
        by.append("experiment")
    regions = breakdown(frame, by=by, zone_boundary_ms=zone_boundary_ms, time_windows_ms=windows,
                        n_params=n_params)
    by_quantity = {r["quantity"]: _strip(r) for r in regions if r["group"] == "quantity"}
    quantities = list(pd.unique(frame["quantity"]))
    units = {_UNITS[q] for q in quantities}
    if len(quantities) > 1 and len(units) == 1:
        overall = metrics(frame["value"], frame["predicted"], frame["std"], n_params)
        overall = {"unit": units.pop(), **overall}
    else:
        overall = {"unit": regions[0]["unit"], **_strip(regions[0])}
    return Comparison(model=model, data=data, frame=frame, metrics=overall, by_quantity=by_quantity,
                      regions=regions, n_params=n_params)


def _strip(entry: dict) -> dict:
    return {k: v for k, v in entry.items() if k not in ("label", "group", "region", "quantity")}


def _default_windows(frame: pd.DataFrame) -> Optional[list[float]]:
    """About four windows over the traces' span, with round edges (a 1-2-2.5-5 step in ms)."""
    times = frame["time_ms"].to_numpy(dtype=float)
    times = times[np.isfinite(times)]
    if times.size < 2 or times.max() <= times.min():
        return None
    lo, hi = float(times.min()), float(times.max())
    raw = (hi - lo) / 4.0
    decade = 10.0 ** math.floor(math.log10(raw))
    step = next(m * decade for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * decade >= raw * (1 - 1e-12))
    start = math.floor(lo / step + 1e-9) * step
    edges = [start]
    while edges[-1] < hi - 1e-9 * step:
        edges.append(round(start + len(edges) * step, 12))
    return edges


# --------------------------------------------------------------------------------------------
# Calibration


@dataclass
class CalibrationReport:
    """A fit and its evaluation.

    ``result``: the :class:`jetcore.calibrate.FitResult`; ``fitted_model``: ``model`` with the
    fitted values; ``before`` / ``after``: comparisons on the fitted data; ``validation`` /
    ``validation_before``: the fitted / initial model on the validation data (None without).
    """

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
    def initial(self) -> dict:
        return {n: float(v) for n, v in zip(self.result.names, self.result.initial_values)}

    @property
    def stderr(self) -> dict:
        """Standard errors from the Jacobian (inf for a parameter the data cannot identify)."""
        return self.result.stderrs

    @property
    def correlation(self) -> pd.DataFrame:
        names = self.result.names
        return pd.DataFrame(self.result.correlation, index=names, columns=names)

    @property
    def unidentifiable(self) -> dict:
        """Parameters the data cannot identify, with the reason: a near-singular direction of the
        Jacobian (:func:`jetcore.calibrate.uncertainty`), or a standard error at least as wide
        as the parameter's bounds (the data narrow it no more than its allowed range does)."""
        out = {n: "near-singular direction of the Jacobian" for n in self.result.unidentifiable}
        for p, s in zip(self.free, self.result.stderr):
            if p.name not in out and np.isfinite(s) and s >= p.upper - p.lower:
                out[p.name] = "standard error exceeds the width of its bounds"
        return out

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
        """JSON-ready: ``params``, ``stderr`` (null where not identifiable), ``metrics_before``,
        ``metrics_after``, ``validation`` (metrics or null), and the details: ``initial``,
        ``free`` (bounds), ``correlation`` (names, matrix), ``unidentifiable`` (name -> reason),
        ``regions_before``, ``regions_after``, ``validation_before``, ``validation_regions``,
        ``model`` (the fitted model's to_dict), ``method``, ``success``, ``message``,
        ``interrupted``, ``n_obs``, ``chi2``, ``n_model_calls``, ``seconds``, ``starts``."""
        r = self.result
        return _json_safe({
            "params": self.params,
            "stderr": self.stderr,
            "metrics_before": self.metrics_before,
            "metrics_after": self.metrics_after,
            "validation": self.validation_metrics,
            "initial": self.initial,
            "free": [{"name": p.name, "lower": p.lower, "upper": p.upper, "scale": p.scale} for p in self.free],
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

    def plot(self, path) -> None:
        """Write the figure: the fitted data (model before the fit dashed) and, if given, the
        validation data, each with residuals below."""
        sections = [("fit", self.after, self.before)]
        if self.validation is not None:
            sections.append(("validation", self.validation, self.validation_before))
        plot_comparisons(path, sections)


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
    zone_boundary_ms: float = 4.0,
    time_windows_ms: Optional[Sequence[float]] = None,
    **problem_kw,
) -> CalibrationReport:
    """Fit ``free`` parameters of ``model`` to ``data`` and evaluate the fit.

    ``free``: None (the model's default set, see the module docstring), or names,
    ``"NAME=LO:HI"`` strings and :class:`FreeParameter` objects. The fit starts from the model's
    current values (they must lie inside the bounds). ``method``: ``"least_squares"``
    (std-weighted) or ``"nelder-mead"`` (paper 001 eq. 22). ``starts``: how many starts (the
    first is the model itself); ``start_spread``: ``"default"`` (the model's setting in
    :data:`FIT_SETTINGS`), None (uniform inside the bounds) or a fraction of each scale.
    ``fd_step``, ``tol``: override :data:`FIT_SETTINGS`. ``progress(calls, cost)`` is called
    after every model call; Ctrl-C (KeyboardInterrupt) ends the fit with the best point so far
    (``report.interrupted``). ``validate``: other measurements of the same model to score the
    fitted model on (e.g. fit at 9 bar, validate at 8 and 10 bar). ``problem_kw`` go to
    :func:`jetcore.problems.problem_for` (``integrator``, ``rtol``, ``friction``, ``custom``).
    """
    from jetcore.problems import problem_for

    kind = model_kind(model)
    if data.model != kind:
        raise ValueError(f"{data.source} holds {data.model} data; the model is a {kind}")
    if validate is not None:
        if not isinstance(validate, Measurements):
            raise TypeError(f"validate must be a Measurements, got {type(validate).__name__}")
        if validate.model != kind:
            raise ValueError(f"validation data {validate.source} hold {validate.model} data; the model is a {kind}")
    custom = list(problem_kw.get("custom", ()))
    free = free_parameters(model, free, custom)
    model = _fit_ready(model, free)
    settings = dict(FIT_SETTINGS[kind])
    if fd_step is not None:
        settings["fd_step"] = fd_step
    if tol is not None:
        settings["tol"] = tol
    if start_spread != "default":
        settings["start_spread"] = start_spread
    problem = problem_for(model, data, **problem_kw)
    names = [p.name for p in free]
    x0 = problem.initial(names)
    try:  # fail now, with the model's message, rather than as NaN predictions inside the fit
        problem.model_with(names, x0)
    except (ValueError, TypeError) as err:
        raise ValueError(f"cannot free {', '.join(names)} together: {err}") from None
    result = fit(problem, free, method=method, starts=starts, seed=seed, max_calls=max_calls,
                 progress=progress, **settings)
    fitted = problem.model_with(names, result.values)
    custom_values = {n: v for n, v in result.params.items() if n in problem.custom_values}
    n_free = len(free)
    before = _comparison(model, data, problem, result.initial_predicted, 0, zone_boundary_ms, time_windows_ms)
    after = _comparison(fitted, data, problem, result.predicted, n_free, zone_boundary_ms, time_windows_ms)
    validation = validation_before = None
    if validate is not None:
        vproblem = problem_for(model, validate, **problem_kw)
        both = vproblem.predict(names, np.vstack([result.initial_values, result.values]))
        validation_before = _comparison(model, validate, vproblem, both[0], 0, zone_boundary_ms, time_windows_ms)
        validation = _comparison(fitted, validate, vproblem, both[1], 0, zone_boundary_ms, time_windows_ms)
    return CalibrationReport(model=model, fitted_model=fitted, free=free, result=result, before=before,
                             after=after, validation=validation, validation_before=validation_before,
                             custom_values=custom_values)


# --------------------------------------------------------------------------------------------
# Figures


def plot_comparisons(path, sections: Sequence) -> None:
    """One figure of several comparisons: ``sections`` = [(title, Comparison, baseline or None)].
    Each quantity of each comparison is a column: measured values with their std band and the
    model (the baseline model dashed) on top, residuals (model - measured) with the std band
    below. A chart (scalar quantity) is drawn against injection time, one series per pressure;
    a trace against time, one series per experiment."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns = []
    for title, comp, base in sections:
        for quantity in pd.unique(comp.frame["quantity"]):
            columns.append((title, comp, base, quantity))
    fig, axes = plt.subplots(2, len(columns), figsize=(5.8 * len(columns), 6.4), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1.3]}, sharex="col")
    for k, (title, comp, base, quantity) in enumerate(columns):
        top, bottom = axes[0, k], axes[1, k]
        rows = comp.frame[comp.frame["quantity"] == quantity]
        base_rows = None if base is None else base.frame[base.frame["quantity"] == quantity]
        scalar = rows["time_ms"].isna().all()
        xcol = "injection_time_ms" if scalar and "injection_time_ms" in rows else "time_ms"
        if scalar and "pressure_bar" in rows:
            key = "pressure_bar"
        else:
            key = "experiment"
        groups = list(rows.groupby(key, sort=True))
        colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
        for g, (value, group) in enumerate(groups):
            color = colors[g % len(colors)]
            order = np.argsort(group[xcol].to_numpy(dtype=float), kind="stable")
            x = group[xcol].to_numpy(dtype=float)[order]
            y = group["value"].to_numpy(dtype=float)[order]
            s = group["std"].to_numpy(dtype=float)[order]
            p = group["predicted"].to_numpy(dtype=float)[order]
            name = _series_label(key, value, group) if g < 10 else None
            top.plot(x, y, ".", ms=3.5, color=color, label=None if name is None else f"measured {name}")
            if np.all(np.isfinite(s)):
                top.fill_between(x, y - s, y + s, color=color, alpha=0.2, lw=0)
                bottom.fill_between(x, -s, s, color=color, alpha=0.15, lw=0)
            top.plot(x, p, "-", lw=1.3, color=color, label=None if name is None else f"model {name}")
            bottom.plot(x, p - y, ".-", ms=3, lw=0.6, color=color)
            if base_rows is not None:
                b = base_rows[base_rows[key] == value]
                bo = np.argsort(b[xcol].to_numpy(dtype=float), kind="stable")
                top.plot(b[xcol].to_numpy(dtype=float)[bo], b["predicted"].to_numpy(dtype=float)[bo], "--",
                         lw=0.9, color=color, alpha=0.7, label=None if name is None else f"before fit {name}")
        unit = _UNITS[quantity]
        single = comp.frame["quantity"].nunique() == 1
        m = comp.metrics if single else comp.by_quantity.get(quantity, {})
        stats = f"RMS {m.get('rms', float('nan')):.3g} {unit}"
        if m.get("r2") is not None:
            stats += f", R² {m['r2']:.4f}"
        if m.get("chi2_per_dof") is not None:
            stats += f", χ²/dof {m['chi2_per_dof']:.3g}"
        head = f"{title}: " if title else ""
        top.set_title(f"{head}{quantity} ({comp.data.source})\n{stats}", fontsize=9)
        top.set_ylabel(f"{quantity} [{unit}]")
        top.legend(fontsize=7, ncol=2 if len(groups) > 3 else 1)
        top.grid(alpha=0.3)
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_ylabel(f"model - measured [{unit}]")
        bottom.set_xlabel("injection time [ms]" if xcol == "injection_time_ms" else "time [ms]")
        bottom.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _series_label(key: str, value, group: pd.DataFrame) -> str:
    if key == "pressure_bar":
        return f"{value:g} bar"
    if "pressure_bar" in group and "injection_time_ms" in group:  # a gas trace: say which shot
        return f"{value} ({group['pressure_bar'].iat[0]:g} bar, {group['injection_time_ms'].iat[0]:g} ms)"
    return str(value)


# --------------------------------------------------------------------------------------------


def _json_safe(obj):
    """Plain JSON types: numpy scalars and arrays converted, tuples as lists, NaN/inf as None."""
    if isinstance(obj, Mapping):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [_json_safe(v) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if obj is None or isinstance(obj, str):
        return obj
    return str(obj)
