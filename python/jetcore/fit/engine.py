"""The fit engine: named model parameters fitted to measurements, with honest uncertainties.

The optimiser is scipy's (``least_squares`` with std-weighted residuals, or Nelder-Mead on the
paper 001 eq. 22 absolute-error sum); this module only states the problem. A problem is anything
with a vectorised ``predict``: one call evaluates many parameter vectors, which the models do as
one parallel Rust sweep, so a finite-difference Jacobian costs one call.

Finite differences on adaptive-step solutions are noisy at the level of the integrator
tolerance (docs/numerics.md, "Calibration"): the model problems run DOPRI5 at a tight tolerance
during fits, and the relative difference step here (``fd_step``) is chosen well above it.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence, Union

import numpy as np

from jetcore.fit.blas import one_blas_thread
from jetcore.fit.metrics import metrics as compute_metrics
from jetcore.fit.parameters import FreeParameter, Parameter
from jetcore.fit.problem import FitProblem as Problem

__all__ = ["FitResult", "fit", "fd_jacobian", "jacobian_at", "uncertainty", "weights", "print_progress", "COARSE_TOL"]


@dataclass
class FitResult:
    """Fitted values, their standard errors and correlations, identifiability, and metrics."""

    names: list[str]
    values: np.ndarray
    stderr: np.ndarray
    correlation: np.ndarray
    cost: float
    chi2: Optional[float]
    n_obs: int
    predicted: np.ndarray
    initial_values: np.ndarray
    initial_predicted: np.ndarray
    unidentifiable: list[str]
    singular_values: np.ndarray
    n_model_calls: int
    seconds: float
    method: str
    success: bool
    message: str
    interrupted: bool = False
    starts: list[dict] = field(default_factory=list)
    #: The weighted residuals' Jacobian at ``values`` (the one the uncertainty comes from).
    jacobian: Optional[np.ndarray] = None
    #: Its relative finite-difference step.
    jacobian_fd_step: Optional[float] = None

    @property
    def params(self) -> dict:
        return {n: float(v) for n, v in zip(self.names, self.values)}

    @property
    def stderrs(self) -> dict:
        return {n: float(s) for n, s in zip(self.names, self.stderr)}

    def parameters(self, free: Sequence[Parameter]) -> list:
        """The fitted parameters: ``free`` with value, stderr and correlations filled in."""
        by_name = {p.name: p for p in free}
        out = []
        for i, name in enumerate(self.names):
            corr = {other: float(self.correlation[i, j]) for j, other in enumerate(self.names) if j != i}
            out.append(by_name[name].with_value(self.values[i], self.stderr[i], corr))
        return out

    def metrics_before(self, observed, std=None) -> dict:
        return compute_metrics(observed, self.initial_predicted, std, n_params=0)

    def metrics_after(self, observed, std=None) -> dict:
        return compute_metrics(observed, self.predicted, std, n_params=len(self.names))


class _Evaluator:
    """Counts model calls, keeps the best point seen (for a clean interrupt) and reports progress."""

    def __init__(self, problem: Problem, names: list[str], weights: np.ndarray, progress: Optional[Callable]):
        self.problem, self.names, self.w = problem, names, weights
        self.calls, self.best_cost, self.best_x = 0, np.inf, None
        self.progress = progress
        self._cache_x, self._cache_r, self._cache_failed = None, None, False
        self._best_r = None

    def predict(self, thetas: np.ndarray) -> np.ndarray:
        self.calls += 1
        return np.asarray(self.problem.predict(self.names, np.atleast_2d(thetas)), dtype=float)

    def residuals(self, x: np.ndarray) -> np.ndarray:
        if self._cache_x is not None and np.array_equal(x, self._cache_x):
            return self._cache_r
        if self.best_x is not None and np.array_equal(x, self.best_x):
            return self._best_r
        pred = self.predict(x)[0]
        r = (pred - self.problem.observed) * self.w
        failed = not np.all(np.isfinite(r))
        if failed:
            # A failed simulation: a large, finite residual keeps the optimiser away from here.
            r = np.where(np.isfinite(r), r, 1e6)
        self._note(x, r, failed)
        return r

    def start(self, x: np.ndarray) -> np.ndarray:
        """The raw predictions at the starting point; its residuals are kept for the optimiser."""
        pred = self.predict(x)[0]
        r = (pred - self.problem.observed) * self.w
        failed = not np.all(np.isfinite(r))
        self._note(x, np.where(np.isfinite(r), r, 1e6) if failed else r, failed)
        return pred

    def cached(self, x: np.ndarray) -> Optional[np.ndarray]:
        """The residuals at ``x`` if it is the last evaluated point or the best one so far (where
        the model succeeded): the model is deterministic, so they need no new run."""
        if self._cache_x is not None and not self._cache_failed and np.array_equal(x, self._cache_x):
            return self._cache_r
        if self.best_x is not None and np.array_equal(x, self.best_x):
            return self._best_r
        return None

    def _note(self, x: np.ndarray, r: np.ndarray, failed: bool = False) -> None:
        self._cache_x, self._cache_r, self._cache_failed = np.array(x, copy=True), r, failed
        cost = 0.5 * float(r @ r)
        if cost < self.best_cost and not failed:
            self.best_cost, self.best_x, self._best_r = cost, np.array(x, copy=True), r
        if self.progress:
            self.progress(self.calls, cost)


def weights(problem: Problem) -> np.ndarray:
    """1 / std of every observation (ones when the std is unknown, for an unweighted fit)."""
    if problem.std is None:
        return np.ones_like(problem.observed, dtype=float)
    std = np.asarray(problem.std, dtype=float)
    if np.any(~np.isfinite(std)) or np.any(std <= 0):
        raise ValueError("std must be finite and > 0 for every observation to weight the fit")
    return 1.0 / std


def fd_jacobian(ev: _Evaluator, x: np.ndarray, free: Sequence[FreeParameter], fd_step: float) -> np.ndarray:
    """Forward-difference Jacobian of the weighted residuals, all columns in one model call.
    Steps go inwards at an upper bound. The base point is taken from the evaluator's last
    evaluation when that was ``x`` (least squares asks for the Jacobian where it has just
    evaluated the residuals; the model is deterministic, so this is the same number)."""
    n = len(x)
    steps = np.array([fd_step * max(abs(xi), p.scale) for xi, p in zip(x, free)])
    for j, p in enumerate(free):
        if x[j] + steps[j] > p.upper:
            steps[j] = -steps[j]
    thetas = np.repeat(x[None, :], n + 1, axis=0)
    thetas[1:][np.arange(n), np.arange(n)] += steps
    base = ev.cached(x)
    if base is None:
        pred = ev.predict(thetas)
    else:
        pred = np.vstack([np.full(len(base), np.nan), ev.predict(thetas[1:])])
    r = (pred - ev.problem.observed[None, :]) * ev.w[None, :]
    if base is not None:
        r[0] = base
    if not np.all(np.isfinite(r[0])):
        why = getattr(ev.problem, "first_error", lambda: None)()
        raise RuntimeError("the model failed at the current parameters" + (f": {why}" if why else ""))
    ev._note(x, r[0])
    bad = ~np.all(np.isfinite(r[1:]), axis=1)
    jac = (r[1:] - r[0][None, :]) / steps[:, None]
    jac[bad] = 0.0
    return jac.T


def jacobian_at(problem: Problem, free: Sequence[FreeParameter], values: Sequence[float],
                fd_step: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """The weighted residuals at ``values`` and their forward-difference Jacobian (:func:`fd_jacobian`,
    one model call). Raises RuntimeError when the model fails at ``values``."""
    x = np.asarray(values, dtype=float)
    ev = _Evaluator(problem, [p.name for p in free], weights(problem), None)
    jac = fd_jacobian(ev, x, free, fd_step)
    return ev.cached(x), jac


def uncertainty(jac: np.ndarray, residuals: np.ndarray, names: Sequence[str], std_known: bool,
                n_obs: int, rel_tol: float = 1e-8):
    """Covariance from the Jacobian of the weighted residuals, (J^T J)^-1 (scaled by the residual
    variance when std is unknown), and the parameters the data cannot identify.

    Identifiability is judged on the column-normalised Jacobian, so that units do not matter:
    a singular value below sqrt(rel_tol) of the largest is a direction the data do not see, and
    every parameter that loads on it (|component| > 0.3) is flagged, its standard error infinite.
    """
    p = jac.shape[1]
    norms = np.linalg.norm(jac, axis=0)
    dead = norms <= 0
    jn = jac / np.where(dead, 1.0, norms)[None, :]
    u, s, vt = np.linalg.svd(jn, full_matrices=False)
    smax = s[0] if s.size else 0.0
    keep = s > np.sqrt(rel_tol) * smax if smax > 0 else np.zeros_like(s, dtype=bool)
    inv_s2 = np.where(keep, 1.0 / np.where(keep, s, 1.0) ** 2, 0.0)
    cov_n = (vt.T * inv_s2) @ vt
    d = np.where(dead, np.inf, norms)
    cov = cov_n / np.outer(d, d)
    if not std_known:
        dof = max(n_obs - p, 1)
        cov = cov * float(residuals @ residuals) / dof
    flagged = {names[j] for j in np.where(dead)[0]}
    for k in np.where(~keep)[0]:
        for j in np.where(np.abs(vt[k]) > 0.3)[0]:
            flagged.add(names[j])
    stderr = np.sqrt(np.clip(np.diag(cov), 0, None))
    for j in range(p):
        if names[j] in flagged:
            stderr[j] = np.inf
    with np.errstate(invalid="ignore", divide="ignore"):
        sd = np.sqrt(np.diag(cov_n))
        corr = cov_n / np.outer(sd, sd)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, 1.0)
    return stderr, corr, sorted(flagged, key=list(names).index), s


@one_blas_thread
def fit(
    problem: Problem,
    free: Sequence[FreeParameter],
    *,
    method: str = "least_squares",
    starts: int = 1,
    seed: int = 0,
    fd_step: Union[float, Sequence[float]] = 1e-3,
    max_calls: int = 400,
    tol: float = 1e-8,
    progress: Optional[Callable[[int, float], None]] = None,
    start_spread: Optional[float] = None,
) -> FitResult:
    """Fit the ``free`` parameters of ``problem``.

    ``method``: ``"least_squares"`` (scipy trust-region reflective on std-weighted residuals,
    Jacobian by forward differences in one parallel model call) or ``"nelder-mead"`` (the
    paper's eq. 22: sum of absolute errors). ``starts`` > 1 adds random starts inside the bounds
    (seeded); the best is returned and all are listed in ``starts``. ``tol``: the relative
    change of cost and parameters at which least squares stops (1e-8 resolves chi^2 far below
    what any test on it needs). Ctrl-C returns the best point so far with ``interrupted=True``.

    ``fd_step`` may be a decreasing sequence of relative steps: least squares then runs once per
    step, each pass starting where the previous one stopped (the coarse passes stop at a relative
    change of ``COARSE_TOL``), and the last step gives the Jacobian of the reported uncertainty.
    A piecewise-smooth model (the gas chart's bounce zone jumps by ~1e-3 mg when a bounce
    appears or vanishes) has a rugged cost at small scales: a coarse step follows the smoothed
    valley, the fine step then settles in it. ``start_spread``: None draws the extra starts
    uniformly inside the bounds; a number s draws them as x0 + s * scale * U(-1, 1), clipped to
    the bounds (restarts near the initial guess, for a landscape with many nearby minima).
    Nelder-Mead minimises eq. 22 as the paper wrote it, the sum of |predicted - measured| in the
    data's unit (unweighted), and uses only the last step (for the uncertainty).
    """
    free = list(free)
    if not free:
        raise ValueError("name at least one free parameter")
    names = [p.name for p in free]
    if len(set(names)) != len(names):
        raise ValueError(f"free parameters repeat a name: {names}")
    if method not in ("least_squares", "nelder-mead"):
        raise ValueError(f"unknown fit method {method!r}; allowed: 'least_squares', 'nelder-mead'")
    if not isinstance(starts, int) or starts < 1:
        raise ValueError(f"starts = {starts!r} must be an integer >= 1")
    fd_steps = _fd_steps(fd_step)
    if start_spread is not None and not (np.isfinite(start_spread) and start_spread > 0):
        raise ValueError(f"start_spread = {start_spread!r} must be a number > 0 (or None)")
    lo = np.array([p.lower for p in free], dtype=float)
    hi = np.array([p.upper for p in free], dtype=float)
    x0 = np.asarray(problem.initial(names), dtype=float)
    if np.any(x0 < lo) or np.any(x0 > hi):
        bad = [f"{n} = {v:g} not in [{a:g}, {b:g}]" for n, v, a, b in zip(names, x0, lo, hi) if not a <= v <= b]
        raise ValueError("initial values outside their bounds: " + "; ".join(bad))
    w = weights(problem)
    ev = _Evaluator(problem, names, w, progress)
    t_start = time.perf_counter()
    initial_pred = ev.start(x0)
    rng = np.random.default_rng(seed)
    start_points = [x0] + [_start_point(x0, free, lo, hi, rng, start_spread) for _ in range(starts - 1)]
    runs, interrupted = [], False
    try:
        for xs in start_points:
            runs.append(_one_start(ev, free, xs, lo, hi, method, fd_steps, max_calls, tol))
    except KeyboardInterrupt:
        interrupted = True
    if interrupted and ev.best_x is None:
        raise KeyboardInterrupt
    if runs and not interrupted:
        best = min(runs, key=lambda r: r["cost"])
        x_best, success, message = best["x"], best["success"], best["message"]
    else:
        x_best, success, message = ev.best_x, False, "interrupted: best point so far"
    jac = fd_jacobian(ev, x_best, free, fd_steps[-1])
    r = ev.residuals(x_best)
    pred = r / w + problem.observed
    stderr, corr, flagged, sv = uncertainty(jac, r, names, problem.std is not None, len(r))
    return FitResult(
        names=names, values=x_best, stderr=stderr, correlation=corr, cost=0.5 * float(r @ r),
        chi2=float(r @ r) if problem.std is not None else None, n_obs=len(r), predicted=pred,
        initial_values=x0, initial_predicted=initial_pred, unidentifiable=flagged, singular_values=sv,
        n_model_calls=ev.calls, seconds=time.perf_counter() - t_start, method=method, success=success,
        message=message, interrupted=interrupted,
        starts=[{"x0": s.tolist(), "cost": r_["cost"], "x": r_["x"].tolist()} for s, r_ in zip(start_points, runs)],
        jacobian=jac, jacobian_fd_step=fd_steps[-1],
    )


#: Relative change of cost and parameters at which a coarse-step pass of least squares stops
#: (it only has to bring the fine pass into the right valley).
COARSE_TOL = 1e-3


def _fd_steps(fd_step) -> list[float]:
    steps = [float(fd_step)] if np.isscalar(fd_step) else [float(s) for s in fd_step]
    if not steps or any(not (np.isfinite(s) and 0 < s < 1) for s in steps):
        raise ValueError(f"fd_step = {fd_step!r}: relative steps must be in (0, 1)")
    return steps


def _start_point(x0, free, lo, hi, rng, spread) -> np.ndarray:
    if spread is None:
        if not np.all(np.isfinite(hi - lo)):
            raise ValueError("random starts inside the bounds need finite bounds; give start_spread")
        return lo + (hi - lo) * rng.random(len(free))
    scale = np.array([p.scale for p in free])
    return np.clip(x0 + spread * scale * rng.uniform(-1.0, 1.0, len(free)), lo, hi)


def _one_start(ev, free, x0, lo, hi, method, fd_steps, max_calls, tol) -> dict:
    if method == "least_squares":
        scale = np.array([p.scale for p in free])
        x = np.asarray(x0, dtype=float)
        for k, step in enumerate(fd_steps):
            jac_cache = {}

            def jac(x, step=step, jac_cache=jac_cache):
                key = x.tobytes()
                if key not in jac_cache:
                    jac_cache.clear()
                    jac_cache[key] = fd_jacobian(ev, x, free, step)
                return jac_cache[key]

            t = tol if k == len(fd_steps) - 1 else max(tol, COARSE_TOL)
            res = _optimize().least_squares(ev.residuals, x, jac=jac, bounds=(lo, hi), x_scale=scale,
                                         method="trf", max_nfev=max_calls, xtol=t, ftol=t, gtol=t)
            x = res.x
        return {"x": res.x, "cost": float(res.cost), "success": bool(res.success), "message": res.message}

    # The simplex works on x / scale, so that its first steps (5 % of each coordinate, or 5 % of
    # the scale for a zero one; inwards at a bound) are sized like the parameters, whatever their
    # unit: scipy's own rule steps a zero coordinate by 0.00025 in the parameter's unit.
    scale = np.array([p.scale for p in free])

    def abs_error(u):
        # Paper 001 eq. 22: E = sum |m_exp - m_calc|, in the data's unit (not std-weighted).
        r = ev.residuals(np.clip(u * scale, lo, hi))
        return float(np.sum(np.abs(r / ev.w)))

    u0 = np.asarray(x0, dtype=float) / scale
    d = np.where(u0 != 0, 0.05 * np.abs(u0), 0.05)
    d = np.where(u0 + d > hi / scale, -d, d)
    simplex = np.clip(np.vstack([u0, u0 + np.diag(d)]), lo / scale, hi / scale)
    res = _optimize().minimize(abs_error, u0, method="Nelder-Mead", bounds=list(zip(lo / scale, hi / scale)),
                            options={"maxfev": max_calls, "xatol": tol, "fatol": tol, "initial_simplex": simplex})
    x = np.clip(res.x * scale, lo, hi)
    r = ev.residuals(x)
    return {"x": x, "cost": 0.5 * float(r @ r), "success": bool(res.success), "message": str(res.message)}


def _optimize():
    """scipy.optimize, imported when a fit runs (it is slow to import)."""
    from scipy import optimize

    return optimize


def print_progress(every: int = 1):
    """A progress callback that writes 'call N  cost C' lines to stderr."""

    def cb(calls: int, cost: float) -> None:
        if calls % every == 0:
            sys.stderr.write(f"  fit: model call {calls:4d}  cost {cost:.6g}\n")
            sys.stderr.flush()

    return cb
