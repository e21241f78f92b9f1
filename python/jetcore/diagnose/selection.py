"""Choosing between candidate explanations of a misfit: refits of the base model with a
candidate free, the base restart that keeps an effect from winning by escaping a local minimum,
the likelihood-ratio test of each refit, and the verdict."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from jetcore.diagnose.regions import residual_analysis
from jetcore.diagnose.screen import Linearisation, Screen, Start, linearisation_of_fit, linearise, screen
from jetcore.diagnose.statistics import chi2_test, information_criteria, scipy_stats
from jetcore.fit.engine import FitResult, fit
from jetcore.models import registry

__all__ = ["Refit", "FIT_BUDGET", "FIT_TOL", "MIN_EXPLAINED_SHARE", "fit_for_diagnosis", "fit_with_effect",
           "restart_base", "refit_test", "anchors", "start_effects_in_model", "verdict", "fmt"]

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



def refit_start(p) -> float:
    """A start for an effect parameter's refit: half its typical size into its acting side (the
    null value is often a bound, where the fit's first steps would be blocked)."""
    inward = 1.0 if p.upper > p.null else -1.0
    return float(np.clip(p.null + inward * 0.5 * p.scale, p.lower, p.upper))



def fmt(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def fit_for_diagnosis(problem, free, fine_only: bool = False) -> FitResult:
    """A diagnosis fit: the model's finite-difference passes (its kind's ``fit_settings``: a
    coarse pass first on the gas chart's rugged cost; ``fine_only`` skips it, for a start that is
    already in its basin), each within :data:`FIT_BUDGET` and :data:`FIT_TOL`."""
    steps = np.atleast_1d(registry.kind(problem.kind).fit_settings.get("fd_step", 1e-3)).tolist()
    if fine_only:
        steps = steps[-1:]
    # At least two passes: a trust region that shrank on a kink (the jet's stick-slip) ends a pass
    # by its step tolerance short of the minimum, and a fresh pass goes on (the gas chart already
    # runs a coarse and a fine pass).
    if len(steps) == 1:
        steps = steps * 2
    return fit(problem, free, fd_step=steps, max_calls=FIT_BUDGET, tol=FIT_TOL)


def anchors(problem, base: FitResult, base_free) -> list[Linearisation]:
    """The base model linearised at its fit and, when the fit moved, at its start (the base fit
    may have bent its parameters to mimic the missing effect; the truth may lie nearer the start)."""
    out = [linearisation_of_fit(problem, base_free, base)]
    if any(abs(a - b) > 1e-12 * max(abs(a), 1.0) for a, b in zip(base.initial_values, base.values)):
        out.append(linearise(problem, base_free, base.initial_values))
    return [lin for lin in out if lin is not None]


def start_effects_in_model(problem, free, with_list):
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
            start |= {p.name: refit_start(p) for p in e.params}
    return problem.with_values(start)


def fit_with_effect(problem, base_free, effect, sc: Screen, alpha: float, beat: float = float("inf")):
    """Fit with the effect free together with the base set, from the screen's best start at each
    anchor; the lowest cost counts. A later start runs only while no fit has reached the noise and
    its screened chi^2 promises to beat both this effect's first fit and ``beat`` (the best any
    other candidate reached). Returns the fit and the problem it started from."""
    free = list(base_free) + effect.free()
    starts = sc.best_starts(2) or [Start(float("inf"), {p.name: refit_start(p) for p in effect.params}, 0)]
    best = None
    for st in starts:
        if best is not None and st.approx_chi2 >= min(beat, 2.0 * best[0].cost):
            break
        prob = problem.with_values(st.values)
        r = fit_for_diagnosis(prob, free)
        if best is None or r.cost < best[0].cost:
            best = (r, prob)
        p = chi2_test(r.chi2, len(r.predicted) - len(free))
        if p is not None and p >= alpha:
            break
    return best


def restart_base(problem, base: FitResult, base_free, effect_fits: Sequence[FitResult]) -> FitResult:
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
        b = fit_for_diagnosis(problem.with_values(start), base_free, fine_only=True)
        if b.cost < best.cost:
            best = b
    return best


def refit_test(problem, base: FitResult, base_free, effect, r: FitResult, prob, base_res: dict, alpha: float) -> Refit:
    """Test the fit ``r`` with the effect free (:func:`fit_with_effect`, started from ``prob``)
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
    p_lr = float(scipy_stats().chi2.sf(lr, n_eff))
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


def verdict(base_res: dict, refits: dict, alpha: float) -> dict:
    """Name the missing effect only when its refit improves the fit significantly after the
    multiple-testing correction and explains most of the misfit."""
    best = min(refits.values(), key=lambda r: (r.lr_p_value_adjusted, -r.lr_statistic)) if refits else None
    significant = best is not None and best.lr_p_value_adjusted < alpha
    explains = best is not None and (best.explained_share is None or best.explained_share >= MIN_EXPLAINED_SHARE)
    if significant and explains:
        fitted = ", ".join(f"{k} = {v:.4g} +- {best.stderr[k]:.2g}" for k, v in best.params.items())
        if best.adequate:
            msg = (f"missing effect: {best.effect} ({fitted}); with it the model is consistent with the noise "
                   f"(chi2/dof {fmt(base_res['chi2_per_dof'])} -> {fmt(best.residuals['chi2_per_dof'])})")
        else:
            msg = (f"missing effect: {best.effect} ({fitted}) removes only part of the misfit "
                   f"(chi2/dof {fmt(base_res['chi2_per_dof'])} -> {fmt(best.residuals['chi2_per_dof'])}); "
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


