"""The statistics of a diagnosis, model-agnostic: goodness of fit (chi^2 against chi^2(n - p)),
structure in the residuals (a Wald-Wolfowitz runs test on their signs and the lag-1
autocorrelation, within the data's natural groups), Holm's multiple-testing correction and
information criteria."""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

__all__ = ["ALPHA", "chi2_test", "runs_test", "lag1_autocorrelation", "holm", "information_criteria",
           "ordered_unique"]

#: Significance level of every test in a diagnosis (after the multiple-testing correction).
ALPHA = 0.01


def scipy_stats():
    """scipy.stats, imported when a test runs (it is slow to import)."""
    from scipy import stats

    return stats


def chi2_test(chi2: Optional[float], dof: int) -> Optional[float]:
    """p-value of chi^2 against chi^2(dof), or None when std is unknown."""
    if chi2 is None or dof <= 0:
        return None
    return float(scipy_stats().chi2.sf(chi2, dof))


def runs_test(residuals: np.ndarray, groups: Sequence) -> float:
    """Wald-Wolfowitz runs test on the signs of the residuals, runs counted within groups (the
    data's natural order inside each pressure or trace); the per-group means and variances of the
    run count add up (groups independent). Too few runs = structure: one-sided p-value (normal
    approximation); 1.0 when there are too few points to judge."""
    groups = np.asarray(groups)
    runs, mu, var, n_total = 0, 0.0, 0.0, 0
    for g in ordered_unique(groups):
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
    return float(scipy_stats().norm.cdf((runs - mu) / np.sqrt(var)))


def lag1_autocorrelation(residuals: np.ndarray, groups: Sequence) -> tuple[float, float]:
    """Lag-1 autocorrelation of the normalised residuals within groups and its one-sided p-value
    (positive correlation = structure; under white noise r ~ N(0, 1/n))."""
    groups = np.asarray(groups)
    num, den, n = 0.0, 0.0, 0
    for g in ordered_unique(groups):
        r = residuals[groups == g]
        if len(r) > 1:
            num += float(np.sum(r[1:] * r[:-1]))
            n += len(r) - 1
        den += float(np.sum(r * r))
    if n < 5 or den <= 0:
        return 0.0, 1.0
    rho = num / den
    return rho, float(scipy_stats().norm.sf(rho * np.sqrt(n)))


def ordered_unique(a) -> list:
    """The distinct values of ``a`` in the order they first appear."""
    if isinstance(a, np.ndarray) and a.dtype.kind in "iufUS":
        _, first = np.unique(a, return_index=True)
        return [a[i].item() for i in np.sort(first)]
    seen, out = set(), []
    for v in a:
        if v not in seen:
            seen.add(v)
            out.append(v)
    return out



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


def information_criteria(chi2_or_rss: float, n: int, k: int, std_known: bool) -> tuple[float, float]:
    """AIC and BIC up to a constant: -2 log L = chi^2 (known std) or n log(RSS / n)."""
    m2ll = chi2_or_rss if std_known else n * np.log(max(chi2_or_rss, 1e-300) / n)
    return m2ll + 2 * k, m2ll + k * np.log(n)
