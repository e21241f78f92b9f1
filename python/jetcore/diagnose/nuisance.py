"""Released parameters as nuisances (docs/diagnosis.md, "Hypotheses"): a bench part's fixed
constants are rarely exactly the model's, and a diagnosis that tests one candidate at a time
then either names the release that soaks up part of the misfit ("no effect is missing") while an
effect is also there, or names an effect that only compensates a parameter.

So the releases that improve the fit significantly on their own are freed **together** (at most
:data:`MAX_NUISANCE`, best first), and every effect is refitted once more with them free. An
effect and a parameter change then compete as *hypotheses*: "effect E is missing (the released
parameters may differ too)" against "no effect is missing (the released parameters differ)",
each at its best fit.
"""

from __future__ import annotations

from typing import List, Mapping, Optional, Sequence

import numpy as np

from jetcore.diagnose.candidates import Candidate
from jetcore.diagnose.selection import Refit, fit_for_diagnosis

__all__ = ["MAX_NUISANCE", "MIMIC_CORRELATION", "significant_releases", "combined", "mimic", "fit_with_releases"]

#: At most this many releases are freed together: three constants a few percent off is what a
#: bench part's tolerances give; more free constants would let the base mimic any effect.
MAX_NUISANCE = 3

#: A release *mimics* an effect when their single refits change the prediction alike: the
#: correlation of the two changes (in units of the noise) is at least this.
MIMIC_CORRELATION = 0.9


def significant_releases(refits: Sequence[Refit], alpha: float, base_aic: float) -> List[Refit]:
    """The single releases whose refit beats the base (Holm-adjusted likelihood ratio below
    ``alpha`` and a lower AIC), best first, at most :data:`MAX_NUISANCE`."""
    out = [r for r in refits if r.candidate.is_release and r.lr_p_value_adjusted < alpha and r.aic < base_aic]
    return sorted(out, key=lambda r: r.aic)[:MAX_NUISANCE]


def combined(effect: Optional[Candidate], releases: Sequence[Candidate]) -> Candidate:
    """One candidate made of an effect (or none) and the releases freed with it."""
    parts = ([effect] if effect is not None else []) + list(releases)
    params = tuple(p for c in parts for p in c.params)
    description = "; ".join(c.description for c in parts)
    if effect is None:
        return Candidate("+".join(c.name for c in releases), "release", params, description)
    return Candidate("+".join(c.name for c in parts), "effect", params, description, effect.effect)


def mimic(effect: Refit, releases: Sequence[Refit], base_predicted, scale) -> Optional[Refit]:
    """The release of ``releases`` whose single refit moves the prediction most like ``effect``'s
    (changes from ``base_predicted`` divided by ``scale``, the noise), if the correlation of the
    two changes reaches :data:`MIMIC_CORRELATION`; else None.

    Freed together with the releases, such an effect adds little to them (the release already
    moves the prediction its way), so the effect hypothesis is also fitted with that release
    fixed: "the effect, and the other releases" against "the releases" is then a fair contest
    of two models of one size, which the data may leave undecided (docs/diagnosis.md)."""
    d_effect = (np.asarray(effect.fit.predicted) - base_predicted) / scale
    best, best_corr = None, MIMIC_CORRELATION
    for r in releases:
        d_release = (np.asarray(r.fit.predicted) - base_predicted) / scale
        norm = np.linalg.norm(d_effect) * np.linalg.norm(d_release)
        corr = abs(float(d_effect @ d_release)) / norm if norm > 0 else 0.0
        if corr >= best_corr:
            best, best_corr = r, corr
    return best


def fit_with_releases(problem, base_free, parts: Sequence[Refit], candidate: Candidate, own: Mapping[str, float],
                      joint: Optional[Refit] = None):
    """Fit ``candidate`` (a :func:`combined` one) with the base set free, from two starts; the
    lower cost counts. Returns (fit, start problem).

    - Near the fits made so far: at the best of ``parts`` (the single refits) and ``joint``
      (the releases' fit together, when there are several), the other parameters at their null
      values: the candidate nests that fit, so it can only improve on it. (A start at the
      joint fit with the effect at its single refit's size, which absorbed the releases' part
      too, measured worse than the releases alone: jet orifice_discharge seed 1.)
    - At the model's ``own`` values of the base set, the releases at their null values (the
      model's) and the effect at its single refit's size: the base fit and the refits started
      from it may have bent the base parameters far along a valley of the cost (the jet's
      friction constants trade against each other), while a bench part's constants lie near
      their nominal values.
    """
    names = {p.name for p in base_free}
    nulls = {p.name: p.null for p in candidate.params}
    effect = {n: v for n, v in parts[0].fit.params.items() if n in parts[0].candidate.param_names} \
        if not parts[0].candidate.is_release else {}
    # The best of the fits it nests, the releases' joint fit among them: an effect's single refit
    # can beat the releases together by far (measured: gas current_decay seed 2, cost 286 against
    # 644; started at the joint fit only, the effect with the releases ended at 592, above the
    # effect alone, and a rival was named).
    near = min(list(parts) + ([joint] if joint is not None else []), key=lambda r: r.fit.cost)
    # The parameters that fit did not free keep the values they had in its model, not their
    # nominal null: a "+"-branch constant (the gas's g1+) follows the fitted "-" groups there
    # (eqs. 18-21), and set to its nominal value the start would not be that fit's point (measured:
    # a start 19x the cost of the fit it should nest, on gas lift_saturated_flow seed 1).
    at_near = near.problem.with_values(near.fit.params)
    starts = [{n: at_near.value_of(n) for n in nulls} | {n: v for n, v in near.fit.params.items()
                                                         if n in names | set(near.candidate.param_names)},
              nulls | {n: v for n, v in own.items() if n in names} | effect]
    free = list(base_free) + candidate.free()
    best = None
    for start in starts:
        prob = problem.with_values(start)
        r = fit_for_diagnosis(prob, free, fine_only=True)
        if best is None or r.cost < best[0].cost:
            best = (r, prob)
    return best
