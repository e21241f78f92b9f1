"""Diagnosis of missing physics: where the fitted model fails, which effect is missing, and
whether adding it brings the misfit down to the noise.

Statistics (model-agnostic; a problem is a :class:`jetcore.calibrate.Problem`):
- goodness of fit: chi^2 of the std-weighted residuals against chi^2(n - p);
- structure: a Wald-Wolfowitz runs test on the residual signs and the lag-1 autocorrelation,
  in the natural order of the data (injection time per pressure, sample time per trace);
- regions: contiguous runs where |normalised residual| > 2, named in the user's terms;
- candidates: a score (Lagrange-multiplier) test of each effect at its null value, with the base
  fit's own parameter directions projected out of the effect's sensitivity (an effect a base
  re-fit can mimic has no projected sensitivity and does not score); the null sits on the
  parameter's bound, so the test is one-sided (chi-bar-squared: p = P(chi2_1 > z^2) / 2 for a
  score pointing into the allowed side, 1 otherwise); p-values Holm-corrected over candidates;
- refits of the top candidates with their parameters free together with the base set, and a
  likelihood-ratio test (chi-bar-squared again) for each.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np
from scipy import stats

from jetcore.calibrate import FitResult, FreeParameter, fit

#: Significance level of every test in a diagnosis (after the multiple-testing correction).
ALPHA = 0.01
#: A named effect must explain at least this share of the excess chi^2 (chi^2 - dof) of the base
#: fit; below it the misfit is "not explained by the catalogue" even when the improvement is
#: statistically significant (a catalogue term then only soaks up part of a foreign mechanism).
MIN_EXPLAINED_SHARE = 0.5


@dataclass(frozen=True)
class EffectSpec:
    """What diagnosis needs to know of a candidate effect: its name and its parameters
    (as free parameters whose lower or upper bound is the null value)."""

    name: str
    params: tuple  # of (FreeParameter, null value)
    description: str = ""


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


def chi2_test(chi2: Optional[float], dof: int) -> Optional[float]:
    """p-value of chi^2 against chi^2(dof), or None when std is unknown."""
    if chi2 is None or dof <= 0:
        return None
    return float(stats.chi2.sf(chi2, dof))


def runs_test(residuals: np.ndarray, groups: Sequence) -> float:
    """Wald-Wolfowitz runs test on the signs of the residuals, runs counted within groups (the
    data's natural order inside each pressure or trace); the per-group means and variances of the
    run count add up (groups independent). Too few runs = structure: one-sided p-value (normal
    approximation); 1.0 when there are too few points to judge."""
    groups = np.asarray(groups)
    runs, mu, var, n_total = 0, 0.0, 0.0, 0
    for g in _ordered_unique(groups):
        s = np.sign(residuals[groups == g])
        s = s[s != 0]
        n_pos, n_neg = int(np.sum(s > 0)), int(np.sum(s < 0))
        n = n_pos + n_neg
        if n == 0:
            continue
        n_total += n
        runs += 1 + int(np.sum(s[1:] != s[:-1]))
        mu += 1.0 + 2.0 * n_pos * n_neg / n
        if n > 1:
            var += 2.0 * n_pos * n_neg * (2.0 * n_pos * n_neg - n) / (n * n * (n - 1.0))
    if n_total < 10 or var <= 0:
        return 1.0
    return float(stats.norm.cdf((runs - mu) / np.sqrt(var)))


def lag1_autocorrelation(residuals: np.ndarray, groups: Sequence) -> tuple[float, float]:
    """Lag-1 autocorrelation of the normalised residuals within groups and its one-sided p-value
    (positive correlation = structure; under white noise r ~ N(0, 1/n))."""
    groups = np.asarray(groups)
    num, den, n = 0.0, 0.0, 0
    for g in _ordered_unique(groups):
        r = residuals[groups == g]
        if len(r) > 1:
            num += float(np.sum(r[1:] * r[:-1]))
            n += len(r) - 1
        den += float(np.sum(r * r))
    if n < 5 or den <= 0:
        return 0.0, 1.0
    rho = num / den
    return rho, float(stats.norm.sf(rho * np.sqrt(n)))


def _ordered_unique(a) -> list:
    seen, out = set(), []
    for v in a:
        if v not in seen:
            seen.add(v)
            out.append(v)
    return out


def find_regions(z: np.ndarray, raw: np.ndarray, groups: Sequence, coords: np.ndarray, unit: str,
                 coord_unit: str, group_label: Callable[[object], str], threshold: float = 2.0,
                 min_points: int = 2) -> list[Region]:
    """Contiguous runs (along ``coords`` within each group) where the normalised residual ``z``
    stays beyond ``threshold`` with one sign; ``raw`` are the residuals in the data's unit."""
    out = []
    groups = np.asarray(groups)
    for g in _ordered_unique(groups):
        idx = np.where(groups == g)[0]
        idx = idx[np.argsort(coords[idx], kind="stable")]
        k = 0
        while k < len(idx):
            s = np.sign(z[idx[k]]) if abs(z[idx[k]]) > threshold else 0
            if s == 0:
                k += 1
                continue
            j = k
            while j + 1 < len(idx) and abs(z[idx[j + 1]]) > threshold and np.sign(z[idx[j + 1]]) == s:
                j += 1
            run = idx[k:j + 1]
            if len(run) >= min_points:
                a, b = coords[run[0]], coords[run[-1]]
                out.append(Region(group_label(g), f"{a:.2f}-{b:.2f} {coord_unit}", float(a), float(b), len(run),
                                  int(s), float(np.max(np.abs(raw[run]))), unit))
            k = j + 1
    out.sort(key=lambda r: -r.max_abs_residual * r.n)
    return out


@dataclass
class ScoreResult:
    effect: str
    statistic: float
    p_value: float
    direction: float


def score_test(problem, base: FitResult, base_free: Sequence[FreeParameter], effect: EffectSpec,
               fd_step: float = 1e-3) -> ScoreResult:
    """Score test of one effect at its null value, with the base parameters' directions projected
    out. Sensitivities by one-sided finite differences into the allowed side (one model call)."""
    names = [p.name for p in base_free] + [p.name for p, _ in effect.params]
    theta0 = np.concatenate([base.values, [null for _, null in effect.params]])
    w = 1.0 / np.asarray(problem.std) if problem.std is not None else np.ones_like(problem.observed)
    n_b, n_e = len(base_free), len(effect.params)
    steps = []
    for (p, null) in effect.params:
        inward = 1.0 if p.upper > null else -1.0
        steps.append(inward * fd_step * max(p.scale, abs(null)))
    # one call: base point, base columns (for the projection at the same point), effect columns
    base_steps = np.array([1e-5 * max(abs(v), p.scale) for v, p in zip(base.values, base_free)])
    for j, p in enumerate(base_free):
        if base.values[j] + base_steps[j] > p.upper:
            base_steps[j] = -base_steps[j]
    all_steps = np.concatenate([base_steps, steps])
    thetas = np.repeat(theta0[None, :], 1 + n_b + n_e, axis=0)
    thetas[1:][np.arange(n_b + n_e), np.arange(n_b + n_e)] += all_steps
    pred = np.asarray(problem.predict(names, thetas), dtype=float)
    if not np.all(np.isfinite(pred)):
        return ScoreResult(effect.name, 0.0, 1.0, 0.0)
    r = (pred[0] - problem.observed) * w
    cols = ((pred[1:] - pred[0][None, :]) * w[None, :] / all_steps[:, None]).T
    jb, je = cols[:, :n_b], cols[:, n_b:]
    # project out the base directions: je_perp = (I - P_b) je
    q, _ = np.linalg.qr(jb) if n_b else (np.zeros((len(r), 0)), None)
    je_perp = je - q @ (q.T @ je)
    sigma2 = 1.0 if problem.std is not None else float(r @ r) / max(len(r) - n_b, 1)
    g = je_perp.T @ (-r)  # direction that lowers the residuals
    h = je_perp.T @ je_perp
    scale = np.sqrt(np.clip(np.diag(h), 0, None))
    if n_e == 1:
        if scale[0] <= 1e-12 * max(1.0, np.linalg.norm(je)):
            return ScoreResult(effect.name, 0.0, 1.0, 0.0)
        z = float(g[0] / (scale[0] * np.sqrt(sigma2)))
        # the step was taken into the allowed side, so z > 0 means the fit improves inside bounds
        p = 0.5 * float(stats.chi2.sf(z * z, 1)) if z > 0 else 1.0
        return ScoreResult(effect.name, z * z if z > 0 else 0.0, p, z)
    stat = float(g @ np.linalg.pinv(h) @ g / sigma2)
    return ScoreResult(effect.name, stat, float(stats.chi2.sf(stat, n_e)), float(np.sign(g.sum())))


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm-Bonferroni adjusted p-values (family-wise error control)."""
    p = np.asarray(pvalues, dtype=float)
    m = len(p)
    order = np.argsort(p)
    adj = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * p[i]))
        adj[i] = running
    return adj.tolist()


@dataclass
class Refit:
    effect: str
    fit: FitResult
    chi2: Optional[float]
    rms: float
    delta_aic: float
    delta_bic: float
    lr_statistic: float
    lr_p_value: float
    params: dict
    stderr: dict
    p_value_fit: Optional[float]
    adequate: bool
    explained_share: Optional[float]


def information_criteria(chi2_or_rss: float, n: int, k: int, std_known: bool) -> tuple[float, float]:
    """AIC and BIC up to a constant: -2 log L = chi^2 (known std) or n log(RSS / n)."""
    m2ll = chi2_or_rss if std_known else n * np.log(max(chi2_or_rss, 1e-300) / n)
    return m2ll + 2 * k, m2ll + k * np.log(n)


@dataclass
class Diagnosis:
    baseline: dict
    ranking: list = field(default_factory=list)
    verdict: dict = field(default_factory=dict)
    base_fit: Optional[FitResult] = None
    refits: dict = field(default_factory=dict)
    regions: list = field(default_factory=list)
