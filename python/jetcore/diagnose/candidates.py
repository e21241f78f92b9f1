"""The candidate explanations of a misfit: every effect of the catalogue (and the user's own),
and every **release**: one fixed parameter of the model freed, because a bench injector's
parameter may simply differ from the paper's (the jet's tip stiffness, the gas's natural
frequency). Both kinds go through the same screen, refits and tests; the verdict tells them
apart.

A candidate has parameters with a null value (an effect's "off", a release's current value),
bounds and a typical size, and the starting sizes a screen tries (:meth:`Candidate.trial_values`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import List, Optional, Sequence

import numpy as np

from jetcore.models.effects import Effect, EffectParam

__all__ = ["Candidate", "effect_candidate", "release_candidate", "candidates", "EFFECT_MULTIPLES",
           "RELEASE_STEPS"]

#: Effect sizes a screen tries, in multiples of the typical size: 1/16 to 8 in steps of sqrt(2)
#: (a refit started within ~30 % of the true size lands in its basin on the gas chart, the most
#: rugged case; a factor 2 misses it), on each side of the null value the bounds allow.
EFFECT_MULTIPLES = tuple(2.0 ** (k / 2) for k in range(-8, 7))
#: Relative changes a screen tries for a released parameter (both signs): a bench part within
#: a few percent of its nominal value up to a fifth off.
RELEASE_STEPS = (0.01, 0.02, 0.05, 0.1, 0.2)


@dataclass(frozen=True)
class Candidate:
    """One explanation to test: an effect (``effect`` set) or a release of a fixed parameter."""

    name: str
    kind: str  # "effect" or "release"
    params: tuple  # of EffectParam; a release has one, its null value = the model's current value
    description: str
    effect: Optional[Effect] = None

    @property
    def is_release(self) -> bool:
        return self.kind == "release"

    @property
    def param_names(self) -> list:
        return [p.name for p in self.params]

    @property
    def hypothesis(self) -> Optional[str]:
        """What the candidate claims: the name of the missing effect, or None ("no effect is
        missing", a fixed parameter differs)."""
        return None if self.effect is None else self.effect.name

    def released(self) -> tuple:
        """The released fixed parameters among its parameters (all of a release's; none of a
        plain effect's; those freed with an effect, see :mod:`jetcore.diagnose.nuisance`)."""
        own = set() if self.effect is None else {p.name for p in self.effect.params}
        return tuple(p for p in self.params if p.name not in own)

    def free(self) -> list:
        return [p.free() for p in self.params]

    def null_values(self) -> dict:
        return {p.name: p.null for p in self.params}

    def trial_values(self, p: EffectParam) -> List[float]:
        """The values of ``p`` a screen tries (each with the other parameters at null)."""
        if self.is_release:
            base = p.null if p.null != 0 else p.scale
            raw = [p.null + side * s * abs(base) for s in RELEASE_STEPS for side in (1.0, -1.0)]
        else:
            raw = [p.null + side * m * p.scale for side in (1.0, -1.0) for m in EFFECT_MULTIPLES]
        return [float(v) for v in raw if p.lower <= v <= p.upper and v != p.null]

    def to_dict(self) -> dict:
        return {"name": self.name, "kind": self.kind, "description": self.description,
                "params": [p.to_dict() for p in self.params]}


def effect_candidate(effect: Effect) -> Candidate:
    return Candidate(effect.name, "effect", tuple(effect.params), effect.description, effect)


def release_candidate(spec, current: float) -> Candidate:
    """A release of the fixed parameter ``spec`` (a :class:`jetcore.models.base.ParameterSpec`),
    now at ``current``: free over its plausible range (widened to hold the current value)."""
    lo, hi = min(spec.lower, current), max(spec.upper, current)
    p = EffectParam(spec.name, spec.unit, float(current), float(lo), float(hi), float(spec.scale))
    return Candidate(f"release:{spec.name}", "release", (p,),
                     f"{spec.name} ({spec.symbol}) differs from {current:.4g} {spec.unit}".replace(" 1", ""))


def candidates(kind, model, *, with_effects: Sequence[str] = (), custom: Sequence = (),
               names: Optional[Sequence[str]] = None, free_names: Sequence[str] = (),
               releases: bool = True) -> List[Candidate]:
    """Every candidate for ``model``: the catalogue's and ``custom`` effects not already in the
    model, then a release of each of the kind's suspects that is not free already. ``names``
    restricts the list (effect names, or ``release:PARAM``)."""
    with_set = set(with_effects)
    out = [effect_candidate(e) for e in list(kind.effects()) + list(custom) if e.name not in with_set]
    if releases:
        free_set = set(free_names)
        out += [release_candidate(s, model.value_of(s.name)) for s in kind.release_suspects()
                if s.name not in free_set]
    if names is not None:
        known = {c.name: c for c in out}
        missing = [n for n in names if n not in known]
        if missing:
            raise ValueError(f"unknown candidate {missing[0]!r}; known: {', '.join(known)}")
        out = [known[n] for n in names]
    return out


def relative_change(c: Candidate, fitted: dict) -> dict:
    """For a release: {name: fitted / null - 1} (None where the null is 0)."""
    out = {}
    for p in c.params:
        v = fitted.get(p.name, p.null)
        out[p.name] = None if p.null == 0 else float(v / p.null - 1.0)
    return out


def log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    """A value log-uniform in [lo, hi] (benchmarks draw effect sizes this way)."""
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
