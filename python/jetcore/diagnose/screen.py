"""Cheap looks at every candidate before refitting it, with the base model linearised at a fitted
point (one model call: the point and one finite-difference column per base parameter):

- the **score test** (Lagrange multiplier) at the candidate's null value: the slope of chi^2
  along it with the base parameters' directions projected out, so that a candidate a base re-fit
  can mimic does not score;
- the **screen**: the candidate at each of its trial sizes (an effect from 1/16 to 8 times its
  typical size, a released parameter 1 % to 20 % off), evaluated by the model itself and followed
  by a linearised (Gauss-Newton) re-fit of the base parameters; every candidate of a diagnosis in
  one parallel model call per anchor. It sees what a small size hides (the gas chart's bounce
  zone makes the objective rugged, and a base re-fit mimics the first-order part of several
  effects), and its best points are the **starts** of the nonlinear refits: a refit started in
  the wrong basin stays there. On the gas chart the linearisation is a rough guide only, so the
  screen ranks nothing: every candidate is refitted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from jetcore.diagnose.statistics import scipy_stats
from jetcore.fit.engine import jacobian_at, weights

#: A screened point's linearised base re-fit counts only when it moves no base parameter by more
#: than this many of its scales (beyond it the linearisation says nothing about the model, and the
#: point counts with its RSS before the re-fit, an upper bound of what a refit can reach).
SCREEN_TRUST = 1.0
#: Relative finite-difference step of the base parameters' columns (times max(|value|, scale)),
#: the last step of every diagnosis fit, so a fit's own Jacobian serves.
BASE_FD_STEP = 1e-3


@dataclass
class Linearisation:
    """The base model at one point: its predictions and the weighted Jacobian of its free
    parameters (finite differences)."""

    names: list
    values: np.ndarray
    scales: np.ndarray
    predicted: np.ndarray
    residual: np.ndarray  # weighted: (predicted - observed) / std
    jacobian: np.ndarray  # (n_obs, n_free), weighted
    q: np.ndarray = field(repr=False)  # orthonormal basis of the Jacobian's columns

    @property
    def chi2(self) -> float:
        return float(self.residual @ self.residual)

    def projected(self, r: np.ndarray) -> np.ndarray:
        """``r`` with the base directions taken out: (I - P_base) r."""
        return r - self.q @ (self.q.T @ r)

    def gauss_newton(self, r: np.ndarray) -> tuple[float, np.ndarray]:
        """The weighted RSS after one linearised base re-fit from residual ``r``, and that step."""
        step, *_ = np.linalg.lstsq(self.jacobian, -r, rcond=None)
        after = r + self.jacobian @ step
        return float(after @ after), step


def linearise(problem, free: Sequence, values: Sequence[float]) -> Optional[Linearisation]:
    """Linearise the problem's model in the ``free`` parameters at ``values`` (one call); None
    when the model fails there."""
    try:
        residual, jac = jacobian_at(problem, free, values, BASE_FD_STEP)
    except RuntimeError:
        return None
    return _linearisation(problem, free, values, residual, jac)


def linearisation_of_fit(problem, free: Sequence, fitted) -> Optional[Linearisation]:
    """The linearisation at a :class:`jetcore.fit.engine.FitResult`'s values: the fit's own
    Jacobian when it was taken with :data:`BASE_FD_STEP` (no model call), else a new one."""
    if fitted.jacobian is None or fitted.jacobian_fd_step != BASE_FD_STEP:
        return linearise(problem, free, fitted.values)
    residual = (fitted.predicted - np.asarray(problem.observed, dtype=float)) * weights(problem)
    return _linearisation(problem, free, fitted.values, residual, fitted.jacobian)


def _linearisation(problem, free, values, residual, jac) -> Linearisation:
    values = np.asarray(values, dtype=float)
    predicted = np.asarray(problem.observed, dtype=float) + residual / weights(problem)
    q = np.linalg.qr(jac)[0] if len(free) else np.zeros((len(residual), 0))
    return Linearisation([p.name for p in free], values, np.array([p.scale for p in free], dtype=float),
                         predicted, residual, jac, q)


@dataclass
class ScoreResult:
    effect: str
    statistic: float
    p_value: float
    direction: float

    @classmethod
    def nothing(cls, effect: str) -> "ScoreResult":
        """No evidence: the effect's sensitivity is zero or could not be computed."""
        return cls(effect, 0.0, 1.0, 0.0)


def score_test(problem, lin: Linearisation, effect, fd_step: float = 0.1) -> ScoreResult:
    """Score test of ``effect`` (a candidate or an effect: anything with ``params``) at its null
    value, at the fitted point ``lin``, with the base directions projected out. Sensitivities by
    one-sided finite differences (``fd_step`` times the typical size) into the allowed side (one
    call).

    An effect's null value is usually on a bound, so its test is one-sided (chi-bar-squared:
    p = P(chi2_1 > z^2) / 2 for a score pointing into the allowed side, 1 otherwise); a released
    parameter may move either way (two-sided: p = P(chi2_1 > z^2))."""
    params = effect.params
    names = lin.names + [p.name for p in params]
    theta0 = np.concatenate([lin.values, [p.null for p in params]])
    steps = np.array([(1.0 if p.upper > p.null else -1.0) * fd_step * max(p.scale, abs(p.null)) for p in params])
    thetas = np.repeat(theta0[None, :], len(params), axis=0)
    thetas[np.arange(len(params)), len(lin.names) + np.arange(len(params))] += steps
    pred = np.asarray(problem.predict(names, thetas), dtype=float)
    if not np.all(np.isfinite(pred)):
        return ScoreResult.nothing(effect.name)
    je = ((pred - lin.predicted[None, :]) * weights(problem)[None, :] / steps[:, None]).T
    je_perp = lin.projected(je)
    n, n_b = len(lin.residual), len(lin.names)
    sigma2 = 1.0 if problem.std is not None else lin.chi2 / max(n - n_b, 1)
    g = je_perp.T @ (-lin.residual)  # the direction that lowers the residuals
    h = je_perp.T @ je_perp
    if len(params) == 1:
        scale = float(np.sqrt(max(h[0, 0], 0.0)))
        if scale <= 1e-12 * max(1.0, float(np.linalg.norm(je))):
            return ScoreResult.nothing(effect.name)
        z = float(g[0] / (scale * np.sqrt(sigma2)))
        if not params[0].one_sided:
            return ScoreResult(effect.name, z * z, float(scipy_stats().chi2.sf(z * z, 1)), z)
        # the step was taken into the allowed side, so z > 0 means the fit improves inside bounds
        p = 0.5 * float(scipy_stats().chi2.sf(z * z, 1)) if z > 0 else 1.0
        return ScoreResult(effect.name, z * z if z > 0 else 0.0, p, z)
    stat = float(g @ np.linalg.pinv(h) @ g / sigma2)
    return ScoreResult(effect.name, stat, float(scipy_stats().chi2.sf(stat, len(params))), float(np.sign(g.sum())))


@dataclass
class Start:
    """A point to start a refit from: base values and effect values, and its screened RSS."""

    approx_chi2: float
    values: dict
    anchor: int  # which linearisation it came from


@dataclass
class Screen:
    effect: str
    approx_chi2: float  # the lowest weighted RSS over the screened sizes (inf when all failed)
    starts: list  # of Start, best first

    def best_starts(self, k: int = 2) -> list:
        """The best start of each of the first ``k`` anchors that gave one (a refit from two
        different base points guards against a base fit that bent itself to mimic the effect)."""
        out, seen = [], set()
        for s in self.starts:
            if s.anchor not in seen:
                out.append(s)
                seen.add(s.anchor)
            if len(out) == k:
                break
        return out


def screen_all(problem, anchors: Sequence[Linearisation], candidates: Sequence) -> dict:
    """Every candidate at its trial values (one parameter at a time, the others at null) at every
    anchor, each followed by a linearised base re-fit: one model call per anchor for all of them.
    Returns candidate name -> :class:`Screen`."""
    w = weights(problem)
    extra = list(dict.fromkeys(p.name for c in candidates for p in c.params))
    nulls = {p.name: p.null for c in candidates for p in c.params}
    trials = [(c.name, p.name, v) for c in candidates for p in c.params for v in c.trial_values(p)]
    starts: dict = {c.name: [] for c in candidates}
    for k, lin in enumerate(anchors):
        if not trials:
            break
        names = lin.names + extra
        base = np.concatenate([lin.values, [nulls[n] for n in extra]])
        thetas = np.repeat(base[None, :], len(trials), axis=0)
        for row, (_, name, v) in enumerate(trials):
            thetas[row, len(lin.names) + extra.index(name)] = v
        pred = np.asarray(problem.predict(names, thetas), dtype=float)
        for (cname, name, v), row in zip(trials, pred):
            r = (row - problem.observed) * w
            if not np.all(np.isfinite(r)):
                continue
            rss, step = lin.gauss_newton(r)
            if np.max(np.abs(step) / lin.scales, initial=0.0) > SCREEN_TRUST:
                rss = float(r @ r)
            own = {p.name: p.null for c in candidates if c.name == cname for p in c.params}
            starts[cname].append(Start(rss, dict(zip(lin.names, lin.values.tolist())) | own | {name: v}, k))
    out = {}
    for c in candidates:
        found = sorted(starts[c.name], key=lambda s: s.approx_chi2)
        out[c.name] = Screen(c.name, found[0].approx_chi2 if found else float("inf"), found)
    return out


def screen(problem, anchors: Sequence[Linearisation], candidate) -> Screen:
    """:func:`screen_all` of one candidate."""
    return screen_all(problem, anchors, [candidate])[candidate.name]
