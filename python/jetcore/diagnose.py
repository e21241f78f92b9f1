"""Diagnosis of missing physics: where the fitted model fails, which effect is missing, and
whether adding it brings the misfit down to the noise.

Statistics (model-agnostic; a problem is a :class:`jetcore.calibrate.Problem`):
- goodness of fit: chi^2 of the std-weighted residuals against chi^2(n - p);
- structure: a Wald-Wolfowitz runs test on the residual signs and the lag-1 autocorrelation,
  in the natural order of the data (injection time per pressure, sample time per trace);
- regions: contiguous runs where |normalised residual| > 2, named in the user's terms;
- candidates: a score (Lagrange-multiplier) test of each effect at its null value, with the base
  fit's own parameter directions projected out (an effect a base re-fit can mimic has no projected
  sensitivity and does not score); the null sits on the parameter's bound, so the test is
  one-sided (chi-bar-squared); p-values Holm-corrected over candidates;
- a screen of each effect at sizes up to eight times its typical one, each with a linearised base
  re-fit (:mod:`jetcore.screen`): it chooses which candidates to refit and where to start them;
- refits of the top candidates with their parameters free together with the base set, and a
  likelihood-ratio test (chi-bar-squared again) for each.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np
from scipy import stats

from jetcore.calibrate import FitResult, FreeParameter, fit
from jetcore.screen import Linearisation, ScoreResult, Screen, Start, linearisation_of_fit, linearise, score_test, screen

#: Significance level of every test in a diagnosis (after the multiple-testing correction).
ALPHA = 0.01
#: Budget of least-squares iterations (function evaluations) of each fit in a diagnosis: a
#: start that wanders in the bounce zone's rugged landscape is cut off (the other start of a
#: refit, or the verdict's caution, covers it) instead of costing minutes.
FIT_BUDGET = 40
#: Relative cost change at which a diagnosis fit stops: chi^2 to ~1e-4 of itself, far below the
#: chi^2 differences (several units) that any of its tests turns on.
FIT_TOL = 1e-4
#: A named effect must explain at least this share of the excess chi^2 (chi^2 - dof) of the base
#: fit; below it the misfit is "not explained by the catalogue" even when the improvement is
#: statistically significant (a catalogue term then only soaks up part of a foreign mechanism).
MIN_EXPLAINED_SHARE = 0.5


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
    lr_p_value_adjusted: float = 1.0
    residuals: dict = field(default_factory=dict)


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

    def to_dict(self) -> dict:
        """The JSON contract of ``jetcore diagnose --json``: baseline, ranking, verdict."""
        return _json_safe({"baseline": self.baseline, "ranking": self.ranking, "verdict": self.verdict})


# --- the diagnosis ----------------------------------------------------------------------------

def _structure(problem, z: np.ndarray):
    """Groups and coordinates in the data's natural order, their labels and units."""
    q = np.asarray(problem.quantity)
    if hasattr(problem, "pressure_bar"):
        is_mass = q == "injected_mass"
        coords = np.where(is_mass, problem.injection_time_ms, problem.time_ms)
        groups = np.array([f"{p:g} bar" if m else f"{p:g} bar, {qq} trace" for p, m, qq in
                           zip(problem.pressure_bar, is_mass, q)])
    else:
        coords = problem.time_ms
        groups = np.array([f"{e}, {qq}" for e, qq in zip(problem.experiment, q)])
    return groups, coords


_UNITS = {"injected_mass": "mg", "current": "A", "needle_lift": "mm", "coil_position": "mm",
          "piston_position": "mm", "jet_speed": "m/s"}


def residual_analysis(problem, predicted: np.ndarray, n_params: int, alpha: float = ALPHA) -> dict:
    """Goodness of fit, structure tests and regions of one set of predictions."""
    obs = problem.observed
    raw = predicted - obs
    std_known = problem.std is not None
    z = raw / problem.std if std_known else raw / max(np.std(raw), 1e-300)
    n = len(obs)
    dof = n - n_params
    chi2 = float(z @ z) if std_known else None
    p = chi2_test(chi2, dof)
    groups, coords = _structure(problem, z)
    runs_p = runs_test(z, groups)
    rho, rho_p = lag1_autocorrelation(z, groups)
    regions = []
    for quantity in _ordered_unique(problem.quantity):
        sel = np.asarray(problem.quantity) == quantity
        coord_unit = "ms"
        regions += find_regions(z[sel], raw[sel], groups[sel], coords[sel], _UNITS.get(quantity, ""), coord_unit,
                                lambda g: g)
    regions.sort(key=lambda r: -r.max_abs_residual * r.n)
    if std_known:
        adequate = p is not None and p >= alpha
    else:  # no stated noise: judge by structure alone
        adequate = runs_p >= alpha and rho_p >= alpha
    return {
        "n": n, "dof": dof, "rms": float(np.sqrt(np.mean(raw ** 2))), "chi2": chi2,
        "chi2_per_dof": (chi2 / dof) if chi2 is not None and dof > 0 else None, "p_value": p,
        "runs_p_value": runs_p, "lag1_autocorrelation": rho, "autocorrelation_p_value": rho_p,
        "adequate": bool(adequate), "regions": regions, "normalized_residuals": z,
    }


def _region_dicts(regions: Sequence[Region], limit: int = 10) -> list:
    return [{"group": r.group, "range": r.label, "from": r.start, "to": r.end, "points": r.n,
             "sign": "high" if r.sign > 0 else "low", "max_abs_residual": r.max_abs_residual, "unit": r.unit,
             "description": r.describe()} for r in regions[:limit]]


def _refit_start(p) -> float:
    """A start for an effect parameter's refit: half its typical size into its acting side (the
    null value is often a bound, where the fit's first steps would be blocked)."""
    inward = 1.0 if p.upper > p.null else -1.0
    return float(np.clip(p.null + inward * 0.5 * p.scale, p.lower, p.upper))


def diagnose(model, data, *, with_effects: Sequence[str] = (), candidates: Optional[Sequence[str]] = None,
             free: Optional[Sequence[FreeParameter]] = None, custom: Sequence = (), top: int = 3,
             alpha: float = ALPHA, progress: Optional[Callable[[str], None]] = None,
             problem_kw: Optional[dict] = None) -> Diagnosis:
    """Fit the model (with ``with_effects`` already in it), find where it fails, rank every
    candidate effect by a score test, refit the ``top`` candidates, and give a verdict.

    ``free``: the base free set (default: the model's documented default set); ``custom``: the
    user's :class:`jetcore.effects.CustomEffect` candidates.
    """
    from jetcore import effects as fx
    from jetcore.problems import problem_for

    say = progress or (lambda s: None)
    kind = data.model
    custom = list(custom)
    if free is None:
        free = default_free(kind)
    free = list(free)
    with_list = [fx.get(kind, n, custom) for n in with_effects]
    base_free = free + [p.free() for e in with_list for p in e.params if p.name not in {f.name for f in free}]
    cands = [e for e in (fx.catalogue(kind) + custom) if e.name not in {w.name for w in with_list}]
    if candidates is not None:
        cands = [fx.get(kind, n, custom) for n in candidates]
        cands = [e for e in cands if e.name not in {w.name for w in with_list}]
    problem = _start_effects_in_model(problem_for(model, data, custom=custom, **(problem_kw or {})), free, with_list)

    say(f"fitting the base model ({len(base_free)} free parameters) to {len(problem.observed)} observations")
    base = _fit(problem, base_free)
    res = residual_analysis(problem, base.predicted, len(base_free), alpha)
    say(f"base fit: chi2/dof = {_fmt(res['chi2_per_dof'])}, p = {_fmt(res['p_value'])}, "
        f"{'consistent with noise' if res['adequate'] else 'misfit beyond the noise'}")
    base_problem = _with_values(problem, dict(zip(base.names, base.values)))
    anchors = _anchors(base_problem, base, base_free)

    say(f"ranking {len(cands)} candidate effects by a score test and a screen of their sizes")
    scores = [score_test(base_problem, anchors[0], e) if anchors else ScoreResult.nothing(e.name) for e in cands]
    screens = [screen(base_problem, anchors, e) for e in cands]
    adj = holm([s.p_value for s in scores]) if scores else []
    # The screen's drop of chi^2 orders the refits (the score test only sees an effect's first-order
    # part, which a base re-fit may mimic); the score test breaks ties.
    chi2_base = anchors[0].chi2 if anchors else float("inf")
    drop = [max(chi2_base - sc.approx_chi2, 0.0) if np.isfinite(sc.approx_chi2) else 0.0 for sc in screens]
    order = sorted(range(len(cands)), key=lambda i: (-drop[i], scores[i].p_value, -scores[i].statistic))

    effect_fits = {}
    for i in order[:top]:
        e = cands[i]
        say(f"refitting with {e.name}")
        beat = min((2.0 * f.cost for _, f, _ in effect_fits.values()), default=float("inf"))
        effect_fits[e.name] = (e, *_fit_with_effect(base_problem, base_free, e, screens[i], alpha, beat))
    # Only the best effect fit can be named, so only its point is worth a base restart (a better
    # base found elsewhere would only lower the other candidates' evidence).
    best_fit = min((f for _, f, _ in effect_fits.values()), key=lambda f: f.cost, default=None)
    better = _restart_base(problem, base, base_free, [best_fit] if best_fit is not None else [])
    if better is not base:
        say(f"the base model refitted from an effect fit's point: chi2 {_fmt(base.chi2)} -> {_fmt(better.chi2)} "
            f"(the first base fit was a local minimum)")
        base = better
        res = residual_analysis(problem, base.predicted, len(base_free), alpha)
        base_problem = _with_values(problem, dict(zip(base.names, base.values)))
    refits = {name: _refit(base_problem, base, base_free, e, r, prob, res, alpha)
              for name, (e, r, prob) in effect_fits.items()}
    lr_adj = holm([r.lr_p_value for r in refits.values()] + [1.0] * (len(cands) - len(refits))) if refits else []
    for (name, r), pa in zip(list(refits.items()), lr_adj):
        r.lr_p_value_adjusted = pa

    # Final ranking: the refitted candidates by their likelihood-ratio evidence (the nonlinear
    # refit outranks its linear forecast), then the others by score.
    refit_rank = sorted([i for i in order if cands[i].name in refits],
                        key=lambda i: (refits[cands[i].name].lr_p_value_adjusted, -refits[cands[i].name].lr_statistic))
    order = refit_rank + [i for i in order if cands[i].name not in refits]
    ranking = []
    for i in order:
        e = cands[i]
        r = refits.get(e.name)
        ranking.append({
            "effect": e.name, "description": e.description, "score": scores[i].statistic,
            "p_value": adj[i], "p_value_raw": scores[i].p_value, "screen_chi2_drop": drop[i],
            "refit": None if r is None else {
                "rms": r.rms, "chi2_per_dof": (r.chi2 / (res["n"] - len(r.fit.names))) if r.chi2 is not None else None,
                "delta_aic": r.delta_aic, "delta_bic": r.delta_bic, "lr_p_value": r.lr_p_value_adjusted,
                "params": r.params, "stderr": r.stderr, "adequate": r.adequate,
                "explained_share": r.explained_share,
            },
        })
    verdict = _verdict(res, refits, alpha)
    say(verdict["message"])
    baseline = {k: res[k] for k in ("rms", "chi2_per_dof", "p_value", "adequate", "runs_p_value",
                                     "lag1_autocorrelation", "autocorrelation_p_value", "chi2", "dof", "n")}
    baseline["regions"] = _region_dicts(res["regions"])
    baseline["params"] = base.params
    baseline["with"] = [e.name for e in with_list]
    d = Diagnosis(baseline=baseline, ranking=ranking, verdict=verdict, base_fit=base, refits=refits,
                  regions=res["regions"])
    d.problem, d.base_free, d.residuals = base_problem, base_free, res
    return d


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def _with_values(problem, values: dict):
    """The problem with some parameters set (model parameters through the model, custom ones in
    the problem's own table)."""
    own = {k: v for k, v in values.items() if k not in problem.custom_values}
    p = problem.with_model(problem.model.with_params(**own)) if own else problem.with_model(problem.model)
    p.custom_values.update({k: v for k, v in values.items() if k in problem.custom_values})
    p.custom_values.update({k: v for k, v in problem.custom_values.items() if k not in values})
    return p


def _fit(problem, free, fine_only: bool = False) -> FitResult:
    """A diagnosis fit: the model's finite-difference passes (:data:`jetcore.compare.FIT_SETTINGS`:
    a coarse pass first on the gas chart's rugged cost; ``fine_only`` skips it, for a start that is
    already in its basin), each within :data:`FIT_BUDGET` and :data:`FIT_TOL`."""
    from jetcore.compare import FIT_SETTINGS

    kind = getattr(getattr(problem, "data", None), "model", None)
    steps = np.atleast_1d(FIT_SETTINGS.get(kind, {}).get("fd_step", 1e-3)).tolist()
    if fine_only:
        steps = steps[-1:]
    # At least two passes: a trust region that shrank on a kink (the jet's stick-slip) ends a pass
    # by its step tolerance short of the minimum, and a fresh pass goes on (the gas chart already
    # runs a coarse and a fine pass).
    if len(steps) == 1:
        steps = steps * 2
    return fit(problem, free, fd_step=steps, max_calls=FIT_BUDGET, tol=FIT_TOL)


def _anchors(problem, base: FitResult, base_free) -> list[Linearisation]:
    """The base model linearised at its fit and, when the fit moved, at its start (the base fit
    may have bent its parameters to mimic the missing effect; the truth may lie nearer the start)."""
    out = [linearisation_of_fit(problem, base_free, base)]
    if any(abs(a - b) > 1e-12 * max(abs(a), 1.0) for a, b in zip(base.initial_values, base.values)):
        out.append(linearise(problem, base_free, base.initial_values))
    return [lin for lin in out if lin is not None]


def _start_effects_in_model(problem, free, with_list):
    """Effects already in the model but at their null value start at the size the screen finds
    best at the model's own values (a start at null sits on a bound, where the fit's first steps
    would be blocked, and the objective may be rugged in the effect)."""
    at_null = [e for e in with_list if all(problem.value_of(p.name) == p.null for p in e.params)]
    if not at_null:
        return problem
    own = [f for f in free if f.name not in {p.name for e in at_null for p in e.params}]
    lin = linearise(problem, own, problem.initial([f.name for f in own]))
    start = {}
    for e in at_null:
        sc = screen(problem, [lin], e) if lin is not None else None
        if sc is not None and sc.starts:
            start |= {p.name: sc.starts[0].values[p.name] for p in e.params}
        else:
            start |= {p.name: _refit_start(p) for p in e.params}
    return _with_values(problem, start)


def _fit_with_effect(problem, base_free, effect, sc: Screen, alpha: float, beat: float = float("inf")):
    """Fit with the effect free together with the base set, from the screen's best start at each
    anchor; the lowest cost counts. A later start runs only while no fit has reached the noise and
    its screened chi^2 promises to beat both this effect's first fit and ``beat`` (the best any
    other candidate reached). Returns the fit and the problem it started from."""
    free = list(base_free) + effect.free()
    starts = sc.best_starts(2) or [Start(float("inf"), {p.name: _refit_start(p) for p in effect.params}, 0)]
    best = None
    for st in starts:
        if best is not None and st.approx_chi2 >= min(beat, 2.0 * best[0].cost):
            break
        prob = _with_values(problem, st.values)
        r = _fit(prob, free)
        if best is None or r.cost < best[0].cost:
            best = (r, prob)
        p = chi2_test(r.chi2, len(r.predicted) - len(free))
        if p is not None and p >= alpha:
            break
    return best


def _restart_base(problem, base: FitResult, base_free, effect_fits: Sequence[FitResult]) -> FitResult:
    """The base model refitted from the base values of each of ``effect_fits`` that beat it; the
    lowest cost counts. An effect fit may win by escaping a local minimum of the base fit (the gas
    chart's bounce zone makes the objective multi-modal) rather than by its effect; the tests then
    compare both models at the best point found for each."""
    best = base
    names = {p.name for p in base_free}
    for r in effect_fits:
        if r.cost >= base.cost:
            continue
        start = {n: v for n, v in zip(r.names, r.values) if n in names}
        # The question is only whether the base model does as well in the effect fit's basin.
        b = _fit(_with_values(problem, start), base_free, fine_only=True)
        if b.cost < best.cost:
            best = b
    return best


def _refit(problem, base: FitResult, base_free, effect, r: FitResult, prob, base_res: dict, alpha: float) -> Refit:
    """Test the fit ``r`` with the effect free (:func:`_fit_with_effect`, started from ``prob``)
    against the base fit."""
    free = list(base_free) + effect.free()
    n = base_res["n"]
    std_known = problem.std is not None
    chi2_b = base.chi2 if std_known else float(np.sum((base.predicted - problem.observed) ** 2))
    chi2_e = r.chi2 if std_known else float(np.sum((r.predicted - problem.observed) ** 2))
    k_b, k_e = len(base_free), len(free)
    aic_b, bic_b = information_criteria(chi2_b, n, k_b, std_known)
    aic_e, bic_e = information_criteria(chi2_e, n, k_e, std_known)
    if std_known:
        lr = max(chi2_b - chi2_e, 0.0)
    else:
        lr = max(n * np.log(max(chi2_b, 1e-300) / max(chi2_e, 1e-300)), 0.0)
    n_eff = len(effect.params)
    one_sided = all(p.one_sided for p in effect.params)
    p_lr = float(stats.chi2.sf(lr, n_eff))
    if one_sided and n_eff == 1:
        p_lr *= 0.5  # chi-bar-squared: the null value is on the boundary
    res = residual_analysis(prob, r.predicted, k_e, alpha)
    excess = chi2_b - (n - k_b)
    share = float(np.clip((chi2_b - chi2_e) / excess, 0.0, 1.0)) if std_known and excess > 0 else None
    eff_names = effect.param_names
    out = Refit(
        effect=effect.name, fit=r, chi2=chi2_e if std_known else None, rms=res["rms"],
        delta_aic=float(aic_e - aic_b), delta_bic=float(bic_e - bic_b), lr_statistic=float(lr), lr_p_value=p_lr,
        params={k: v for k, v in r.params.items() if k in eff_names},
        stderr={k: v for k, v in r.stderrs.items() if k in eff_names},
        p_value_fit=res["p_value"], adequate=res["adequate"], explained_share=share,
    )
    out.residuals = res
    return out


def _verdict(base_res: dict, refits: dict, alpha: float) -> dict:
    """Name the missing effect only when its refit improves the fit significantly after the
    multiple-testing correction and explains most of the misfit."""
    best = min(refits.values(), key=lambda r: (r.lr_p_value_adjusted, -r.lr_statistic)) if refits else None
    significant = best is not None and best.lr_p_value_adjusted < alpha
    explains = best is not None and (best.explained_share is None or best.explained_share >= MIN_EXPLAINED_SHARE)
    if significant and explains:
        fitted = ", ".join(f"{k} = {v:.4g} +- {best.stderr[k]:.2g}" for k, v in best.params.items())
        if best.adequate:
            msg = (f"missing effect: {best.effect} ({fitted}); with it the model is consistent with the noise "
                   f"(chi2/dof {_fmt(base_res['chi2_per_dof'])} -> {_fmt(best.residuals['chi2_per_dof'])})")
        else:
            msg = (f"missing effect: {best.effect} ({fitted}) removes only part of the misfit "
                   f"(chi2/dof {_fmt(base_res['chi2_per_dof'])} -> {_fmt(best.residuals['chi2_per_dof'])}); "
                   f"diagnose again with {best.effect} added (--with {best.effect})")
        return {"missing_effect": best.effect, "adequate_after": bool(best.adequate), "message": msg}
    if base_res["adequate"] and not significant:
        return {"missing_effect": None, "adequate_after": True,
                "message": "the model is adequate: its misfit is consistent with the noise and no candidate effect "
                           "improves it significantly"}
    if significant:
        msg = (f"misfit not explained by the catalogue: the best candidate ({best.effect}) improves the fit "
               f"significantly but explains only {100 * (best.explained_share or 0):.0f}% of the excess chi2")
    else:
        msg = "misfit not explained by the catalogue: no candidate effect improves the fit significantly"
    return {"missing_effect": None, "adequate_after": bool(base_res["adequate"]), "message": msg}


def default_free(kind: str) -> list[FreeParameter]:
    """The documented default free set of a model (:func:`jetcore.compare.default_free`)."""
    from jetcore import compare

    return compare.default_free(kind)


# --- add the effect and watch the error fall --------------------------------------------------

@dataclass
class Improvement:
    """Before/after of adding one effect: fits, metrics per region, and the improved model."""

    effect: str
    before: FitResult
    after: FitResult
    model_before: object
    model_after: object
    problem: object
    metrics_before: list
    metrics_after: list
    diagnosis_before: dict
    diagnosis_after: dict

    def to_dict(self) -> dict:
        def clean(res):
            return {k: v for k, v in res.items() if k not in ("regions", "normalized_residuals")} | {
                "regions": _region_dicts(res["regions"])}
        return _json_safe({"effect": self.effect, "params": self.after.params, "stderr": self.after.stderrs,
                "before": clean(self.diagnosis_before), "after": clean(self.diagnosis_after),
                "metrics_before": self.metrics_before, "metrics_after": self.metrics_after})


def add_effect(model, data, effect: str, *, with_effects: Sequence[str] = (), free=None, custom: Sequence = (),
               alpha: float = ALPHA, progress: Optional[Callable[[str], None]] = None,
               problem_kw: Optional[dict] = None) -> Improvement:
    """Fit the model without and with ``effect`` (both with ``with_effects``) and compare them
    region by region."""
    from jetcore import effects as fx
    from jetcore.metrics import breakdown
    from jetcore.problems import problem_for

    say = progress or (lambda s: None)
    kind = data.model
    free = list(default_free(kind) if free is None else free)
    custom = list(custom)
    with_list = [fx.get(kind, n, custom) for n in with_effects]
    new = fx.get(kind, effect, custom)
    base_free = free + [p.free() for e in with_list for p in e.params]
    problem = _start_effects_in_model(problem_for(model, data, custom=custom, **(problem_kw or {})), free, with_list)
    say(f"fitting without {effect}")
    before = _fit(problem, base_free)
    say(f"fitting with {effect}")
    fitted = _with_values(problem, dict(zip(before.names, before.values)))
    after, prob_with = _fit_with_effect(fitted, base_free, new, screen(fitted, _anchors(fitted, before, base_free), new),
                                        alpha)
    before = _restart_base(problem, before, base_free, [after])  # the error must fall by the effect alone
    res_b = residual_analysis(problem, before.predicted, len(base_free), alpha)
    res_a = residual_analysis(prob_with, after.predicted, len(base_free) + len(new.params), alpha)
    say(f"chi2/dof {_fmt(res_b['chi2_per_dof'])} -> {_fmt(res_a['chi2_per_dof'])}, "
        f"RMS {res_b['rms']:.4g} -> {res_a['rms']:.4g}")

    def regions(pred):
        frame = problem.frame.iloc[problem.rows].copy()
        frame["predicted"] = pred
        return breakdown(frame)

    model_before = problem.model_with(before.names, before.values)
    model_after = prob_with.model_with(after.names, after.values)
    return Improvement(effect, before, after, model_before, model_after, prob_with, regions(before.predicted),
                       regions(after.predicted), res_b, res_a)


# --- figures ----------------------------------------------------------------------------------

def plot_fit_panels(problem, predictions: dict, path: str, title: str = "", regions: Sequence[Region] = ()) -> str:
    """Measurement (with its std band) and model lines per panel, normalised residuals below,
    ``regions`` (where the model fails) shaded. ``predictions``: label -> predicted array (same
    order as the problem's observations)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups, coords = _structure(problem, np.zeros(len(problem.observed)))
    panels = _ordered_unique(groups)[:6]
    fig, axes = plt.subplots(2, len(panels), figsize=(4.2 * len(panels), 6.2), squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1.4]}, sharex="col")
    std = problem.std if problem.std is not None else np.zeros_like(problem.observed)
    colors = ["tab:red", "tab:green", "tab:purple", "tab:orange"]
    for j, g in enumerate(panels):
        sel = np.where(groups == g)[0]
        sel = sel[np.argsort(coords[sel], kind="stable")]
        x, y, s = coords[sel], problem.observed[sel], std[sel]
        ax, axr = axes[0, j], axes[1, j]
        ax.fill_between(x, y - 2 * s, y + 2 * s, color="0.8", label="measured +- 2 std")
        ax.plot(x, y, ".", color="k", ms=3, label="measured")
        for k, (label, pred) in enumerate(predictions.items()):
            ax.plot(x, pred[sel], "-", color=colors[k % 4], lw=1.2, label=label)
            r = (pred[sel] - y) / np.where(s > 0, s, 1.0)
            axr.plot(x, r, ".-", color=colors[k % 4], ms=2, lw=0.6, label=label)
        for r in regions:
            if r.group == str(g):
                for a in (ax, axr):
                    a.axvspan(r.start, r.end, color="tab:red" if r.sign > 0 else "tab:blue", alpha=0.12, lw=0)
        axr.axhspan(-2, 2, color="0.9")
        axr.axhline(0, color="k", lw=0.5)
        ax.set_title(str(g), fontsize=10)
        axr.set_xlabel("injection time [ms]" if "trace" not in str(g) and hasattr(problem, "pressure_bar")
                       else "time [ms]")
        if j == 0:
            q = problem.quantity[sel[0]]
            ax.set_ylabel(f"{q} [{_UNITS.get(q, '')}]")
            axr.set_ylabel("residual / std")
            ax.legend(fontsize=7, loc="upper left")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_diagnosis(d: Diagnosis, path: str) -> str:
    """The base fit with the regions where it fails shaded."""
    import matplotlib

    matplotlib.use("Agg")
    plot_fit_panels(d.problem, {"fitted base model": d.base_fit.predicted}, path,
                    title=f"where the base model fails (shaded: red = model high, blue = model low)\nchi2/dof = "
                          f"{_fmt(d.baseline['chi2_per_dof'])}; verdict: {d.verdict['missing_effect'] or 'no effect named'}",
                    regions=d.regions)
    return path


def plot_improvement(imp: Improvement, path: str) -> str:
    """Before and after adding the effect, side by side in each panel."""
    b = imp.diagnosis_before["chi2_per_dof"]
    a = imp.diagnosis_after["chi2_per_dof"]
    return plot_fit_panels(imp.problem, {"base model": imp.before.predicted, f"with {imp.effect}": imp.after.predicted},
                           path, title=f"adding {imp.effect}: chi2/dof {_fmt(b)} -> {_fmt(a)}")


def _json_safe(v):
    if isinstance(v, float):
        return v if np.isfinite(v) else None
    if isinstance(v, (np.floating,)):
        return _json_safe(float(v))
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    return v
