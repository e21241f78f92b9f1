"""The diagnosis, as one pipeline that reads in one direction: fit the base model, analyse where
it fails, screen every candidate, refit the promising ones, restart the base where an effect fit
found a better basin, test, rank, and give the verdict (:func:`diagnose`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence

import numpy as np

from jetcore._json import json_safe
from jetcore.diagnose import selection as sel
from jetcore.diagnose.regions import region_dicts, residual_analysis
from jetcore.diagnose.screen import ScoreResult, score_test, screen
from jetcore.diagnose.statistics import ALPHA, holm
from jetcore.fit.compare import check_data
from jetcore.fit.engine import FitResult
from jetcore.fit.parameters import Parameter

__all__ = ["Diagnosis", "diagnose"]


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
        return json_safe({"baseline": self.baseline, "ranking": self.ranking, "verdict": self.verdict})




def diagnose(model, data, *, with_effects: Sequence[str] = (), candidates: Optional[Sequence[str]] = None,
             free: Optional[Sequence[Parameter]] = None, custom: Sequence = (), top: int = 3,
             alpha: float = ALPHA, progress: Optional[Callable[[str], None]] = None,
             problem_kw: Optional[dict] = None) -> Diagnosis:
    """Fit the model (with ``with_effects`` already in it), find where it fails, rank every
    candidate effect by a score test, refit the ``top`` candidates, and give a verdict.

    ``free``: the base free set (default: the model's documented default set); ``custom``: the
    user's :class:`jetcore.models.effects.CustomEffect` candidates.
    """
    kind = check_data(model, data)
    say = progress or (lambda s: None)
    custom = list(custom)
    free = list(kind.default_free() if free is None else free)
    with_list = [kind.effect(n, custom) for n in with_effects]
    base_free = free + [p.free() for e in with_list for p in e.params if p.name not in {f.name for f in free}]
    cands = [e for e in (kind.effects() + custom) if e.name not in {w.name for w in with_list}]
    if candidates is not None:
        cands = [kind.effect(n, custom) for n in candidates]
        cands = [e for e in cands if e.name not in {w.name for w in with_list}]
    problem = sel.start_effects_in_model(kind.problem(model, data, custom=custom, **(problem_kw or {})), free, with_list)

    say(f"fitting the base model ({len(base_free)} free parameters) to {len(problem.observed)} observations")
    base = sel.fit_for_diagnosis(problem, base_free)
    res = residual_analysis(problem, base.predicted, len(base_free), alpha)
    say(f"base fit: chi2/dof = {sel.fmt(res['chi2_per_dof'])}, p = {sel.fmt(res['p_value'])}, "
        f"{'consistent with noise' if res['adequate'] else 'misfit beyond the noise'}")
    base_problem = problem.with_values(dict(zip(base.names, base.values)))
    anchors = sel.anchors(base_problem, base, base_free)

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
        effect_fits[e.name] = (e, *sel.fit_with_effect(base_problem, base_free, e, screens[i], alpha, beat))
    # Only the best effect fit can be named, so only its point is worth a base restart (a better
    # base found elsewhere would only lower the other candidates' evidence).
    best_fit = min((f for _, f, _ in effect_fits.values()), key=lambda f: f.cost, default=None)
    better = sel.restart_base(problem, base, base_free, [best_fit] if best_fit is not None else [])
    if better is not base:
        say(f"the base model refitted from an effect fit's point: chi2 {sel.fmt(base.chi2)} -> {sel.fmt(better.chi2)} "
            f"(the first base fit was a local minimum)")
        base = better
        res = residual_analysis(problem, base.predicted, len(base_free), alpha)
        base_problem = problem.with_values(dict(zip(base.names, base.values)))
    refits = {name: sel.refit_test(base_problem, base, base_free, e, r, prob, res, alpha)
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
    verdict = sel.verdict(res, refits, alpha)
    say(verdict["message"])
    baseline = {k: res[k] for k in ("rms", "chi2_per_dof", "p_value", "adequate", "runs_p_value",
                                     "lag1_autocorrelation", "autocorrelation_p_value", "chi2", "dof", "n")}
    baseline["regions"] = region_dicts(res["regions"])
    baseline["params"] = base.params
    baseline["with"] = [e.name for e in with_list]
    d = Diagnosis(baseline=baseline, ranking=ranking, verdict=verdict, base_fit=base, refits=refits,
                  regions=res["regions"])
    d.problem, d.base_free, d.residuals = base_problem, base_free, res
    return d


