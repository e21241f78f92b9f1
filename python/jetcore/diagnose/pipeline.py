"""The diagnosis, as one pipeline that reads in one direction (docs/diagnosis.md): the noise, the
base fit, where it fails, a screen of every candidate (effects and released fixed parameters),
a refit of every candidate, the base restarted from the best candidate's point, the effects
refitted on top of the significant releases, the leading rivals refitted from the best one's
point, the tests, the verdict, and for an ambiguous verdict the measurement that would tell the
rivals apart."""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Callable, ClassVar, Optional, Sequence

import numpy as np

from jetcore._json import json_safe
from jetcore.diagnose import nuisance as nz
from jetcore.diagnose import selection as sel
from jetcore.diagnose.candidates import candidates as list_candidates
from jetcore.diagnose.discriminate import discriminating_experiment
from jetcore.diagnose.fitinfo import fit_info
from jetcore.diagnose.noise import estimate_noise, with_std
from jetcore.diagnose.regions import region_dicts, residual_analysis
from jetcore.diagnose.screen import ScoreResult, score_test, screen_all
from jetcore.diagnose.statistics import ALPHA, holm
from jetcore.fit.compare import check_data
from jetcore.fit.blas import one_blas_thread
from jetcore.fit.engine import FitResult
from jetcore.fit.staged import smooth_part
from jetcore.fit.parameters import Parameter
from jetcore.progress import with_progress
from jetcore.report.reader import ReaderViews

__all__ = ["Diagnosis", "diagnose"]


@dataclass
class Diagnosis(ReaderViews):
    """A diagnosis: ``baseline`` (the base fit's statistics, regions, parameters), ``ranking``
    (every candidate with its screen, score test and refit, best first), ``verdict`` (see
    docs/diagnosis.md), and the objects behind them (``base_fit``, ``refits``, ``problem``)."""

    REPORT_KIND: ClassVar[str] = "diagnosis"

    baseline: dict
    ranking: list = field(default_factory=list)
    verdict: dict = field(default_factory=dict)
    base_fit: Optional[FitResult] = None
    refits: dict = field(default_factory=dict)
    regions: list = field(default_factory=list)
    problem: object = None
    base_free: list = field(default_factory=list)
    residuals: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON contract of ``jetcore diagnose --json``: baseline (with the base fit's
        ``stderr``, ``unidentifiable``, ``correlation``, ``rms_unit``: :mod:`.fitinfo`), ranking,
        verdict."""
        baseline = self.baseline | fit_info(self.base_fit, self.base_free, self.problem)
        return json_safe({"baseline": baseline, "ranking": self.ranking, "verdict": self.verdict})


def in_parallel(tasks: Sequence[Callable], progress: Callable[[int, int], None]) -> list:
    """Run independent fits on threads (the model releases the GIL, so single-set calls of two
    fits overlap on two cores); results in the order of ``tasks``, so the same as serial."""
    workers = max(1, min(len(tasks), os.cpu_count() or 1))
    out = [None] * len(tasks)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(t): i for i, t in enumerate(tasks)}
        for k, f in enumerate(as_completed(futures), 1):
            out[futures[f]] = f.result()
            progress(k, len(tasks))
    return out


def cross_round(refits: dict, base_problem, base_free, on_base: tuple, res: dict, sigma2: float, alpha: float,
                say: Callable[[str], None]) -> None:
    """The hypotheses that decide the verdict, each refitted from the best one's point, and the
    best from the point of a rival that overtakes it (docs/diagnosis.md, step 8;
    sel.cross_refit). ``refits`` is updated where a refit improves; the p-values are adjusted
    again within each group of refits tested against the same model."""
    def against_of(r: sel.Refit) -> tuple:
        if r.against is None:
            return (*on_base, r.candidate.params)
        a = refits[r.against]
        return a.name, a.chi2, a.n_params, tuple(p for p in r.candidate.params if p.name not in a.candidate.param_names)

    def cross(pairs) -> None:
        done = in_parallel([lambda r=r, b=b: sel.cross_refit(base_problem, base_free, r, b) for r, b in pairs],
                           lambda k, n: None)
        for (r, _), (f, prob) in zip(pairs, done):
            if f.cost < r.fit.cost:
                refits[r.name] = sel.evaluate(base_problem, r.candidate, f, prob, res, sigma2, alpha, against_of(r))

    def ranked() -> list:
        return sorted(sel.best_per_hypothesis(list(refits.values())).values(), key=lambda r: r.aic)

    lead = ranked()
    if len(lead) < 2:
        return
    rivals = lead[1:1 + sel.CROSS_RIVALS]
    say(f"refitting {', '.join(r.name for r in rivals)} from the point of {lead[0].name}")
    cross([(r, lead[0]) for r in rivals])
    now = ranked()[0]
    if now.candidate.hypothesis != lead[0].candidate.hypothesis:
        say(f"refitting {lead[0].name} from the point of {now.name}")
        cross([(refits[lead[0].name], now)])
    for group in {r.against for r in refits.values()}:
        sel.adjust([r for r in refits.values() if r.against == group])


@with_progress("stages", "diagnose")
@one_blas_thread
def diagnose(model, data, *, with_effects: Sequence[str] = (), candidates: Optional[Sequence[str]] = None,
             free: Optional[Sequence[Parameter]] = None, custom: Sequence = (), releases: bool = True,
             alpha: float = ALPHA, progress: Optional[Callable[[str], None]] = None,
             problem_kw: Optional[dict] = None, top: Optional[int] = None) -> Diagnosis:
    """Fit the model (with ``with_effects`` already in it), find where it fails, test every
    candidate explanation (each catalogued or ``custom`` effect, and with ``releases`` each of the
    model's suspect fixed parameters freed alone), and give a verdict.

    ``free``: the base free set (default: the model's documented set); ``candidates``: restrict
    the candidates by name (effects, or ``release:PARAM``). ``top`` is accepted for older callers
    and ignored: every candidate is refitted.
    """
    kind = check_data(model, data)
    say = progress or (lambda s: None)
    custom = list(custom)
    free = list(kind.default_free() if free is None else free)
    with_list = [kind.effect(n, custom) for n in with_effects]
    base_free = free + [p.free() for e in with_list for p in e.params if p.name not in {f.name for f in free}]
    cands = list_candidates(kind, model, with_effects=with_effects, custom=custom, names=candidates,
                            free_names=[p.name for p in base_free], releases=releases)
    problem = kind.problem(model, data, custom=custom, **(problem_kw or {}))
    noise = estimate_noise(problem)
    problem = sel.start_effects_in_model(with_std(problem, noise), free, with_list)
    units = {p.name: p.unit for c in cands for p in c.params} | {p.name: p.unit for p in base_free}

    say(f"{noise.describe()}")
    say(f"fitting the base model ({len(base_free)} free parameters) to {len(problem.observed)} observations")
    smooth = smooth_part(problem)
    if smooth is not None:
        say(f"  and staged: first on the smooth part of the data ({len(smooth.observed)} observations)")
    base = sel.fit_base(problem, base_free, smooth)
    base_problem = problem.with_values(dict(zip(base.names, base.values)))
    own = dict(zip([p.name for p in base_free], problem.initial([p.name for p in base_free])))
    anchors = sel.anchors(base_problem, base, base_free, list(own.values()))

    say(f"screening {len(cands)} candidates ({sum(c.is_release for c in cands)} released parameters) "
        "at their trial sizes")
    screens = screen_all(base_problem, anchors, cands)
    scores = [score_test(base_problem, anchors[0], c) if anchors else ScoreResult.nothing(c.name) for c in cands]
    chi2_anchor = anchors[0].chi2 if anchors else float("inf")
    drop = {c.name: max(chi2_anchor - screens[c.name].approx_chi2, 0.0) if np.isfinite(screens[c.name].approx_chi2)
            else 0.0 for c in cands}
    order = sorted(cands, key=lambda c: screens[c.name].approx_chi2)

    say(f"refitting every candidate ({len(order)}) with the base set free")
    fits = dict(zip([c.name for c in order], in_parallel(
        [lambda c=c: sel.refit_candidate(base_problem, base_free, c, screens[c.name], smooth) for c in order],
        lambda k, n: say(f"refitted {k}/{n}"))))
    best_fit = min((f for f, _ in fits.values()), key=lambda f: f.cost, default=None)
    better = sel.restart_base(problem, base, base_free, [best_fit] if best_fit is not None else [])
    if better is not base:
        say(f"the base model refitted from the best candidate's point: cost {base.cost:.4g} -> {better.cost:.4g}")
        base = better
        base_problem = problem.with_values(dict(zip(base.names, base.values)))
    # Every candidate nests the base model (its parameters at their null values), so its best fit
    # is never worse; a refit that ended above the base fit started in a worse basin of a rugged
    # cost (measured: gas, 114 in chi^2 above the base restarted from the best candidate) and
    # starts again at the base fit's point.
    stuck = [c for c in order if fits[c.name][0].cost > base.cost]
    if stuck:
        say(f"refitting {', '.join(c.name for c in stuck)} from the base fit's point (they ended above it)")
        again = in_parallel([lambda c=c: sel.fit_for_diagnosis(base_problem, base_free + c.free(), fine_only=True)
                             for c in stuck], lambda k, n: None)
        fits |= {c.name: (r, base_problem) for c, r in zip(stuck, again) if r.cost < fits[c.name][0].cost}
    res = residual_analysis(problem, base.predicted, len(base_free), alpha)
    # Unknown noise: the best model's residual variance stands in for it (relative evidence only).
    if problem.std is None:
        rss = [float(np.sum((f.predicted - problem.observed) ** 2)) / max(len(problem.observed) - len(f.names), 1)
               for f in [base] + [f for f, _ in fits.values()]]
        sigma2 = max(min(rss), 1e-300)
    else:
        sigma2 = 1.0
    base_chi2 = sel.chi2_of(base, problem, sigma2)
    base_aic = base_chi2 + 2 * len(base_free)
    on_base = (None, base_chi2, len(base_free))
    refits = {c.name: sel.evaluate(base_problem, c, *fits[c.name], res, sigma2, alpha, (*on_base, c.params))
              for c in order}
    sel.adjust(list(refits.values()))
    nuisance = nz.significant_releases(list(refits.values()), alpha, base_aic)
    if nuisance:
        released = [r.candidate for r in nuisance]
        say(f"refitting every effect with {', '.join(c.name for c in released)} free too")
        together = nuisance[0]
        if len(released) > 1:
            c = nz.combined(None, released)
            r, prob = nz.fit_with_releases(base_problem, base_free, nuisance, c, own)
            together = refits[c.name] = sel.evaluate(base_problem, c, r, prob, res, sigma2, alpha, (*on_base, c.params))
            sel.adjust([r for r in refits.values() if r.against is None])
        on_releases = (together.name, together.chi2, together.n_params)
        effects = [c for c in order if not c.is_release]
        combined = [nz.combined(e, released) for e in effects]
        joint = together if len(released) > 1 else None

        def with_releases(jobs, joint=None, progress=lambda k, n: None) -> list:
            """Fit each (combined candidate, the refits it nests) with the base set free, in
            parallel (nuisance.fit_with_releases); [(fit, start problem)] in their order."""
            return in_parallel([lambda c=c, parts=parts: nz.fit_with_releases(base_problem, base_free, parts, c, own,
                                                                              joint)
                                for c, parts in jobs], progress)

        done = with_releases([(c, [refits[e.name]] + nuisance) for e, c in zip(effects, combined)], joint,
                             lambda k, n: say(f"refitted {k}/{n}"))
        combos = [sel.evaluate(base_problem, c, r, prob, res, sigma2, alpha, (*on_releases, e.params))
                  for e, c, (r, prob) in zip(effects, combined, done)]
        sel.adjust(combos)
        refits |= {r.name: r for r in combos}
        # An effect that a release mimics, fitted with the other releases (with one release, its
        # single refit is that already): tested against the base, a rival of the releases alone.
        scale = problem.std if problem.std is not None else np.sqrt(sigma2)
        mimicked = [(e, nz.mimic(refits[e.name], nuisance, base.predicted, scale)) for e in effects]
        swaps = [(e, m) for e, m in mimicked if m is not None] if len(released) > 1 else []
        if swaps:
            say(f"refitting {', '.join(e.name for e, _ in swaps)} with the releases that do not mimic it")
            others = [[n for n in nuisance if n is not m] for _, m in swaps]
            swapped = [nz.combined(e, [n.candidate for n in rest]) for (e, _), rest in zip(swaps, others)]
            done = with_releases([(c, [refits[e.name]] + rest) for (e, _), c, rest in zip(swaps, swapped, others)])
            refits |= {c.name: sel.evaluate(base_problem, c, r, prob, res, sigma2, alpha, (*on_base, c.params))
                       for c, (r, prob) in zip(swapped, done)}
            sel.adjust([r for r in refits.values() if r.against is None])
        # "An effect on top of the releases" has one parameter more than "the releases": each
        # release beyond those freed together is freed with them too, a rival of that size for
        # "no effect is missing" (measured: jet, one 304 V step without any effect, B_af 3.5 %
        # off; with L, R and m_c freed the orifice discharge loss stood in for B_af and was named).
        freed = {n.name for n in nuisance}
        extra = [r for r in refits.values() if r.candidate.is_release and r.against is None
                 and len(r.candidate.params) == 1 and r.name not in freed]
        if extra:
            say(f"refitting the releases with each of {', '.join(m.name for m in extra)} free too")
            widened = [nz.combined(None, released + [m.candidate]) for m in extra]
            done = with_releases([(c, [m] + nuisance) for m, c in zip(extra, widened)], joint)
            refits |= {c.name: sel.evaluate(base_problem, c, r, prob, res, sigma2, alpha, (*on_base, c.params))
                       for c, (r, prob) in zip(widened, done)}
            sel.adjust([r for r in refits.values() if r.against is None])
    cross_round(refits, base_problem, base_free, on_base, res, sigma2, alpha, say)
    verdict = sel.verdict(res, base_chi2, base_aic, list(refits.values()), noise, units, alpha)
    if verdict["ambiguous"]:
        rivals = {e["name"]: refits[e["model"]] for e in verdict["ambiguous"][:2]}
        say(f"looking for the measurement that tells {' and '.join(rivals)} apart")
        exp = discriminating_experiment(kind, problem, {n: r.problem.model_with(r.fit.names, r.fit.values)
                                                        for n, r in rivals.items() if not r.problem.custom_values})
        verdict["discriminating_experiment"] = exp
        if exp is not None:
            verdict["message"] += (f"; {exp['description']} separates them by {exp['separation_sigma']:.1f} sigma "
                                   f"({' vs '.join(f'{v:.4g}' for v in exp['predictions'].values())} {exp['unit']})")
    say(verdict["message"])

    adj = dict(zip([c.name for c in cands], holm([s.p_value for s in scores]))) if scores else {}
    raw = {c.name: s for c, s in zip(cands, scores)}
    ranking = []
    for r in sorted(refits.values(), key=lambda r: r.aic):
        c, score = r.candidate, raw.get(r.name)
        ranking.append({
            "candidate": c.name, "kind": c.kind, "effect": c.hypothesis, "hypothesis": c.hypothesis,
            "released": [p.name for p in c.released()], "description": c.description,
            "score": None if score is None else score.statistic, "p_value": adj.get(c.name),
            "p_value_raw": None if score is None else score.p_value, "screen_chi2_drop": drop.get(c.name),
            "refit": {"rms": r.residuals["rms"], "chi2_per_dof": r.chi2_per_dof if noise.known else None,
                      "delta_aic": r.aic - base_aic, "lr_p_value": r.lr_p_value_adjusted,
                      "params": r.params, "stderr": r.stderr, "units": {k: units.get(k, "") for k in r.params},
                      "adequate": r.adequate, "explained_share": r.explained_share, "against": r.against},
        })
    baseline = {k: res[k] for k in ("rms", "chi2_per_dof", "p_value", "adequate", "runs_p_value",
                                     "lag1_autocorrelation", "autocorrelation_p_value", "chi2", "dof", "n")}
    baseline["regions"] = region_dicts(res["regions"])
    baseline["params"] = base.params
    baseline["units"] = {p.name: p.unit for p in base_free}
    baseline["with"] = [e.name for e in with_list]
    baseline["noise"] = noise.to_dict()
    return Diagnosis(baseline=baseline, ranking=ranking, verdict=verdict, base_fit=base, refits=refits,
                     regions=res["regions"], problem=base_problem, base_free=base_free, residuals=res)
