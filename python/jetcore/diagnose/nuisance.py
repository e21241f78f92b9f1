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

from typing import List, Optional, Sequence

from jetcore.diagnose.candidates import Candidate
from jetcore.diagnose.selection import Refit, fit_for_diagnosis

__all__ = ["MAX_NUISANCE", "significant_releases", "combined", "fit_with_releases"]

#: At most this many releases are freed together: three constants a few percent off is what a
#: bench part's tolerances give; more free constants would let the base mimic any effect.
MAX_NUISANCE = 3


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


def fit_with_releases(problem, base_free, parts: Sequence[Refit], candidate: Candidate):
    """Fit ``candidate`` (a :func:`combined` one) with the base set free, started at the best of
    ``parts`` (the single refits of its parts) with the other parts at their null values: the
    model nests each part, so its fit can only improve on the best of them. Returns (fit, start
    problem)."""
    best = min(parts, key=lambda r: r.fit.cost)
    names = {p.name for p in base_free} | set(best.candidate.param_names)
    start = {p.name: p.null for p in candidate.params} | {n: v for n, v in best.fit.params.items() if n in names}
    prob = problem.with_values(start)
    return fit_for_diagnosis(prob, list(base_free) + candidate.free(), fine_only=True), prob
