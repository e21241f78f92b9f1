"""Choosing between the candidate explanations of a misfit (docs/diagnosis.md).

Every candidate (effect or released parameter) is refitted with the base set free, from the
screen's starts; the base model is refitted from the best candidate's point, so that nothing
wins merely by escaping a local minimum of the base fit; each refit is tested against the base
by a likelihood ratio (Holm-corrected over all candidates); and the verdict names a candidate
only when it also beats **every rival decisively**: by at least :data:`DECISIVE_AIC` in Akaike's
information criterion. Rivals within that margin are reported as ambiguous.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from jetcore.diagnose.candidates import Candidate, effect_candidate
from jetcore.diagnose.regions import residual_analysis
from jetcore.diagnose.screen import Screen, Start, linearisation_of_fit, linearise, screen
from jetcore.diagnose.statistics import holm, scipy_stats
from jetcore.fit.engine import FitResult, fit
from jetcore.fit.staged import best_of, staged_fit
from jetcore.models import registry

__all__ = ["Refit", "FIT_BUDGET", "FIT_TOL", "MIN_EXPLAINED_SHARE", "DECISIVE_AIC", "WALD_SIGMAS", "size_determined",
           "fit_for_diagnosis", "fit_base", "refit_candidate", "restart_base", "cross_refit", "CROSS_RIVALS",
           "evaluate", "adjust", "anchors", "start_effects_in_model", "verdict", "fmt"]

#: Budget of least-squares evaluations of each pass of a diagnosis fit: a start that wanders in
#: the gas chart's rugged landscape is cut off (another start, or the verdict's caution, covers it)
#: instead of costing minutes.
FIT_BUDGET = 40
#: Relative cost change at which a diagnosis fit stops: chi^2 to ~1e-4 of itself, far below the
#: chi^2 differences (several units) that any of its tests turns on.
FIT_TOL = 1e-4
#: A named candidate must explain at least this share of the excess chi^2 (chi^2 - dof) of the
#: base fit; below it the misfit is "not explained by the catalogue" even when the improvement is
#: significant (a catalogue term then only soaks up part of a foreign mechanism).
MIN_EXPLAINED_SHARE = 0.5
#: The decisive margin: a candidate is named only when every rival's AIC is at least this much
#: higher (an Akaike weight ratio of e^5 ~ 150 : 1). Chosen on the robustness benchmark of
#: independent data (benchmarks/diagnosis_robustness.py, docs/diagnosis.md).
DECISIVE_AIC = 10.0
#: A named effect's fitted size must lie at least this many standard errors from its null value
#: (a Wald check beside the likelihood ratio): a size the fit leaves undetermined is no finding,
#: however the chi^2 fell (an older code named "asymmetric_restitution 0.004 +- 0.007").
WALD_SIGMAS = 2.0
#: How many of the next-best hypotheses are refitted from the best one's point
#: (:func:`cross_refit`): the rivals that decide whether the best is named.
CROSS_RIVALS = 2


def fmt(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


@dataclass
class Refit:
    """A candidate's refit and its evidence against the model it extends (``against``)."""

    candidate: Candidate
    fit: FitResult
    problem: object  # the problem the refit started from (its model holds the start values)
    chi2: float  # chi^2 with the data's noise (stated, estimated, or the plug-in of unknown noise)
    n_params: int
    aic: float
    lr_statistic: float
    lr_p_value: float
    explained_share: Optional[float]
    residuals: dict = field(default_factory=dict)
    lr_p_value_adjusted: float = 1.0
    #: The model the tests compare it with: None for the base fit, else the name of the
    #: releases-only candidate that an effect was refitted on top of (diagnose.nuisance).
    against: Optional[str] = None

    @property
    def name(self) -> str:
        return self.candidate.name

    @property
    def params(self) -> dict:
        return {k: v for k, v in self.fit.params.items() if k in self.candidate.param_names}

    @property
    def stderr(self) -> dict:
        return {k: v for k, v in self.fit.stderrs.items() if k in self.candidate.param_names}

    @property
    def chi2_per_dof(self) -> Optional[float]:
        dof = len(self.fit.predicted) - self.n_params
        return self.chi2 / dof if dof > 0 else None

    @property
    def adequate(self) -> Optional[bool]:
        return self.residuals.get("adequate")


def size_determined(r: Refit) -> bool:
    """Whether each parameter of ``r``'s effect lies :data:`WALD_SIGMAS` standard errors from its
    null value (True for a release, and where the fit gives no standard error: a singular
    Jacobian is judged by the likelihood ratio alone)."""
    effect = r.candidate.effect
    for p in () if effect is None else effect.params:
        se = r.fit.stderrs.get(p.name)
        if se is not None and np.isfinite(se) and abs(r.fit.params[p.name] - p.null) < WALD_SIGMAS * se:
            return False
    return True


def fit_for_diagnosis(problem, free, fine_only: bool = False) -> FitResult:
    """A diagnosis fit: the model's finite-difference passes (its kind's ``fit_settings``: a
    coarse pass first on the gas chart's rugged cost; ``fine_only`` skips it, for a start that is
    already in its basin), each within :data:`FIT_BUDGET` and :data:`FIT_TOL`."""
    steps = np.atleast_1d(registry.kind(problem.kind).fit_settings.get("fd_step", 1e-3)).tolist()
    if fine_only:
        steps = steps[-1:]
    # At least two passes: a trust region that shrank on a kink (the jet's stick-slip) ends a pass
    # by its step tolerance short of the minimum, and a fresh pass goes on.
    if len(steps) == 1:
        steps = steps * 2
    return fit(problem, free, fd_step=steps, max_calls=FIT_BUDGET, tol=FIT_TOL)


def fit_base(problem, base_free, smooth=None) -> FitResult:
    """The base fit of a diagnosis: directly, and with ``smooth`` (the problem on the smooth
    part of the data, :mod:`jetcore.fit.staged`) also staged; the lower cost counts."""
    base = fit_for_diagnosis(problem, base_free)
    if smooth is None:
        return base
    return best_of(base, staged_fit(problem, smooth, base_free, {}, fit_for_diagnosis)[0])


def anchors(problem, base: FitResult, base_free, start: Sequence[float]) -> list:
    """The base model linearised at its fit and, when the fit moved, at ``start``, the model's
    own values (the base fit may have bent its parameters to mimic the missing physics; the truth
    may lie nearer the start)."""
    out = [linearisation_of_fit(problem, base_free, base)]
    if any(abs(a - b) > 1e-12 * max(abs(a), 1.0) for a, b in zip(start, base.values)):
        out.append(linearise(problem, base_free, start))
    return [lin for lin in out if lin is not None]


def _start_of(p) -> float:
    """A start for a parameter at its null: half its typical size into its acting side."""
    inward = 1.0 if p.upper > p.null else -1.0
    return float(np.clip(p.null + inward * 0.5 * p.scale, p.lower, p.upper))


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
        sc = screen(problem, [lin], effect_candidate(e)) if lin is not None else None
        if sc is not None and sc.starts:
            start |= {p.name: sc.starts[0].values[p.name] for p in e.params}
        else:
            start |= {p.name: _start_of(p) for p in e.params}
    return problem.with_values(start)


def refit_candidate(problem, base_free, candidate: Candidate, sc: Screen, smooth=None):
    """Fit with the candidate free together with the base set, from the screen's best start at
    each anchor; the lowest cost counts. A second start runs only when its screened chi^2 could
    still beat this candidate's first fit (within a factor 2: the screen is a rough guide).
    With ``smooth`` (the problem on the smooth part of the data, :mod:`jetcore.fit.staged`) a
    staged start runs too. Returns (fit, the problem it started from)."""
    free = list(base_free) + candidate.free()
    starts = sc.best_starts(2) or [Start(float("inf"), {p.name: _start_of(p) for p in candidate.params}, 0)]
    best = None
    for st in starts:
        if best is not None and st.approx_chi2 >= 2.0 * best[0].cost:
            break
        prob = problem.with_values(st.values)
        r = fit_for_diagnosis(prob, free)
        if best is None or r.cost < best[0].cost:
            best = (r, prob)
    if smooth is not None:  # from the model's own values (the last anchor), not the bent base fit
        r, prob, _ = staged_fit(problem, smooth, free, max(starts, key=lambda st: st.anchor).values,
                                fit_for_diagnosis)
        if r.cost < best[0].cost:
            best = (r, prob)
    return best


def cross_refit(problem, base_free, rival: Refit, best: Refit):
    """``rival``'s model refitted from ``best``'s point: the base parameters and the releases both
    free at ``best``'s fitted values, ``rival``'s own other parameters at its fitted values.
    Rivals that mimic each other (the gas's lift saturation and rail pressure drop) bend the base
    parameters alike, and one fit can end in a basin the other's fit shows to be the wrong one
    (measured: gas lift_saturated_flow seed 2, the lift saturation with g1+ at chi^2 522 from its
    own starts, 322 from the rail pressure drop's point, which was named at 355). Returns (fit,
    start problem)."""
    names = {p.name for p in base_free} | set(rival.candidate.param_names)
    start = {n: v for n, v in rival.fit.params.items() if n in rival.candidate.param_names}
    start |= {n: v for n, v in best.fit.params.items() if n in names}
    prob = problem.with_values(start)
    return fit_for_diagnosis(prob, list(base_free) + rival.candidate.free(), fine_only=True), prob


def restart_base(problem, base: FitResult, base_free, fits: Sequence[FitResult]) -> FitResult:
    """The base model refitted from the base values of each of ``fits`` that beat it; the lowest
    cost counts. A candidate fit may win by escaping a local minimum of the base fit (the gas
    chart's bounce zone makes the objective multi-modal) rather than by its own parameter; the
    tests then compare both models at the best point found for each."""
    best = base
    names = {p.name for p in base_free}
    for r in fits:
        if r.cost >= base.cost:
            continue
        start = {n: v for n, v in zip(r.names, r.values) if n in names}
        b = fit_for_diagnosis(problem.with_values(start), base_free, fine_only=True)
        if b.cost < best.cost:
            best = b
    return best


def chi2_of(fit_result: FitResult, problem, sigma2: float) -> float:
    """chi^2 of a fit: with the stated (or estimated) std, else the RSS over the plug-in variance
    ``sigma2`` of unknown noise."""
    if problem.std is not None:
        return float(fit_result.chi2)
    return float(np.sum((fit_result.predicted - problem.observed) ** 2) / sigma2)


def evaluate(problem, c: Candidate, r: FitResult, prob, base_res: dict, sigma2: float, alpha: float,
             against: tuple) -> Refit:
    """The evidence of candidate ``c``'s refit ``r`` (started from ``prob``) against the model
    it extends, ``against`` = (its name or None for the base fit, its chi^2, its number of free
    parameters, the parameters ``c`` adds): a likelihood-ratio test of those (chi-bar-squared
    where a single null value is a bound), AIC, the share of that model's excess chi^2 it
    explains, and its residual analysis."""
    name, chi2_ref, k_ref, added = against
    n = base_res["n"]
    k_c = k_ref + len(added)
    chi2_c = chi2_of(r, problem, sigma2)
    lr = max(chi2_ref - chi2_c, 0.0)
    p_lr = float(scipy_stats().chi2.sf(lr, len(added)))
    if len(added) == 1 and added[0].one_sided:
        p_lr *= 0.5  # chi-bar-squared: the null value is on the boundary
    excess = chi2_ref - (n - k_ref)
    share = float(np.clip((chi2_ref - chi2_c) / excess, 0.0, 1.0)) if problem.std is not None and excess > 0 else None
    res = residual_analysis(prob, r.predicted, k_c, alpha)
    return Refit(candidate=c, fit=r, problem=prob, chi2=chi2_c, n_params=k_c, aic=chi2_c + 2 * k_c,
                 lr_statistic=float(lr), lr_p_value=p_lr, explained_share=share, residuals=res, against=name)


def adjust(refits: Sequence[Refit]) -> None:
    """Holm-correct the likelihood-ratio p-values over every candidate."""
    for r, p in zip(refits, holm([r.lr_p_value for r in refits])):
        r.lr_p_value_adjusted = p


def _value_text(name: str, value: float, stderr, unit: str) -> str:
    unit = "" if unit in ("1", "-", "") else f" {unit}"
    se = "" if stderr is None or not np.isfinite(stderr) else f" +- {stderr:.2g}{unit}"
    return f"{name} = {value:.4g}{unit}{se}"


def _size_text(r: Refit, units: dict, names: Optional[Sequence[str]] = None) -> str:
    """``name = value +- stderr unit`` of ``names`` (default: the candidate's parameters)."""
    names = r.candidate.param_names if names is None else names
    return ", ".join(_value_text(k, r.fit.params[k], r.fit.stderrs.get(k), units.get(k, "")) for k in names)


def _changes(r: Refit, units: dict) -> list:
    """The released fixed parameters of ``r``'s model: {name, unit, default, fitted, stderr}."""
    return [{"name": p.name, "unit": units.get(p.name, p.unit), "default": p.null,
             "fitted": r.fit.params[p.name], "stderr": r.fit.stderrs.get(p.name)} for p in r.candidate.released()]


def _changes_text(changes: list) -> str:
    return ", ".join(f"{_value_text(c['name'], c['fitted'], c['stderr'], c['unit'])} (model: {c['default']:.4g})"
                     for c in changes)


def rival_entry(r: Refit, units: dict) -> dict:
    """A hypothesis as the verdict lists it: its name (the effect, or the released parameters),
    the candidate model behind it, chi2_per_dof, AIC, fitted sizes with units."""
    return {"name": r.candidate.hypothesis or r.name, "model": r.name, "kind": r.candidate.kind,
            "chi2_per_dof": r.chi2_per_dof, "aic": r.aic,
            "params": {k: {"value": v, "unit": units.get(k, ""), "stderr": r.fit.stderrs.get(k)}
                       for k, v in r.fit.params.items() if k in r.candidate.param_names},
            "description": _size_text(r, units)}


def best_per_hypothesis(refits: Sequence[Refit]) -> dict:
    """{hypothesis: its lowest-AIC refit}; the hypothesis None ("no effect is missing") holds
    the releases."""
    out = {}
    for r in refits:
        h = r.candidate.hypothesis
        if h not in out or r.aic < out[h].aic:
            out[h] = r
    return out


def verdict(base_res: dict, base_chi2: float, base_aic: float, refits: Sequence[Refit], noise, units: dict,
            alpha: float) -> dict:
    """The verdict (docs/diagnosis.md, "The verdict"): the hypotheses (each effect, and "no
    effect, a fixed parameter differs") compete at their best fits; one is named only when it
    beats every other by :data:`DECISIVE_AIC`. The pipeline adds the discriminating experiment
    of an ambiguous one."""
    known = noise.known
    before = fmt(base_res["chi2_per_dof"]) if known else "n/a"
    out = {"missing_effect": None, "adequate_after": None, "parameter_changes": [], "ambiguous": [],
           "discriminating_experiment": None, "noise": noise.to_dict(), "decisive_aic": DECISIVE_AIC}
    # A refit counts when what it adds is significant over the model it extends (an effect on
    # top of released parameters over those releases alone), its effect's size is determined,
    # and it beats the base fit decisively: "nothing differs" is a rival hypothesis too
    # (measured: gas, rail_pressure_drop seed 1, base adequate at chi2/dof 0.91; a lift saturation
    # 9.7 below it in AIC, an asymmetric restitution 7 behind that, was named).
    counted = [r for r in refits if r.lr_p_value_adjusted < alpha and r.aic <= base_aic - DECISIVE_AIC
               and size_determined(r)]
    best = min(counted, key=lambda r: r.aic) if counted else None
    explains = best is not None and (best.explained_share is None or best.explained_share >= MIN_EXPLAINED_SHARE)
    if best is None:
        closest = min(refits, key=lambda r: r.aic, default=None)
        weak = "" if closest is None or closest.aic >= base_aic else \
            f" (the best, {closest.name}, lowers AIC by {base_aic - closest.aic:.1f}; decisive: {DECISIVE_AIC:g})"
        if not known:
            out["message"] = ("no candidate improves the fit decisively; the noise is unknown, so whether the "
                              f"model is adequate cannot be judged (give a std column or replicates){weak}")
        elif base_res["adequate"]:
            out["adequate_after"] = True
            out["message"] = ("the model is adequate: its misfit is consistent with the noise and no candidate "
                              f"improves it decisively{weak}")
        else:
            out["adequate_after"] = False
            out["message"] = f"misfit not explained by the catalogue: no candidate improves the fit decisively{weak}"
        return out
    if not explains:
        out["adequate_after"] = False
        of = "the excess chi2" if best.against is None else f"the excess chi2 left with {best.against}"
        out["message"] = (f"misfit not explained by the catalogue: the best candidate ({best.name}) improves the fit "
                          f"significantly but explains only {100 * (best.explained_share or 0):.0f}% of {of}")
        return out
    # The rivals are the hypotheses that count on their own: one that is not significant over the
    # model it extends is that model fitting the noise (measured: jet, with such rivals the
    # orifice discharge loss came out ambiguous with an insignificant eddy-current lag, 2 of 5).
    rivals = sorted([r for h, r in best_per_hypothesis(counted).items()
                     if h != best.candidate.hypothesis and r.aic - best.aic < DECISIVE_AIC], key=lambda r: r.aic)
    after = fmt(best.chi2_per_dof) if known else "n/a"
    out["adequate_after"] = bool(best.adequate) if known else None
    if rivals:
        out["ambiguous"] = [rival_entry(r, units) for r in [best] + rivals]
        names = " or ".join(e["name"] for e in out["ambiguous"][:3]) + (" (or others)" if len(rivals) > 2 else "")
        out["message"] = (f"ambiguous: {names} fit about equally well (AIC within {DECISIVE_AIC:g}; chi2/dof "
                          f"{before} -> {after}); these data cannot tell them apart")
        return out
    state = ("with it the model is consistent with the noise" if best.adequate else
             "it removes only part of the misfit; diagnose again with it in the model") if known else \
        "the noise is unknown, so adequacy cannot be judged"
    out["parameter_changes"] = _changes(best, units)
    changed = _changes_text(out["parameter_changes"])
    if best.candidate.hypothesis is None:
        if known and not best.adequate:  # the releases are not the whole answer
            out["message"] = (f"misfit not explained by the catalogue: fixed parameters differ from the model's: "
                              f"{changed} (chi2/dof {before} -> {after}), but a misfit remains that no catalogued "
                              "effect explains")
        else:
            out["message"] = (f"no effect is missing: fixed parameters differ from the model's: {changed} "
                              f"(chi2/dof {before} -> {after}); {state}")
        return out
    out["missing_effect"] = best.candidate.hypothesis
    sizes = _size_text(best, units, [p.name for p in best.candidate.effect.params])
    also = f"; fixed parameters differ too: {changed}" if changed else ""
    out["message"] = (f"missing effect: {best.candidate.hypothesis} ({sizes}){also}; {state} "
                      f"(chi2/dof {before} -> {after})")
    return out
