"""Add an effect and watch the error fall: the model fitted without and with one effect, compared
region by region (:func:`add_effect`, :class:`Improvement`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar, Optional, Sequence

from jetcore._json import json_safe
from jetcore.diagnose import selection as sel
from jetcore.diagnose.candidates import candidates
from jetcore.diagnose.fitinfo import fit_info
from jetcore.diagnose.noise import estimate_noise, with_std
from jetcore.diagnose.regions import region_dicts, residual_analysis
from jetcore.diagnose.screen import screen
from jetcore.diagnose.statistics import ALPHA
from jetcore.fit.compare import check_data
from jetcore.fit.engine import FitResult
from jetcore.fit.metrics import problem_breakdown
from jetcore.fit.staged import smooth_part
from jetcore.models import registry
from jetcore.progress import with_progress
from jetcore.report.reader import ReaderViews

__all__ = ["Improvement", "add_effect"]


@dataclass
class Improvement(ReaderViews):
    """Before/after of adding one effect: fits, metrics per region, and the improved model."""

    REPORT_KIND: ClassVar[str] = "improvement"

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
    #: The problem ``before`` was fitted on (``problem`` is the one with the effect).
    problem_before: object = None

    def to_dict(self) -> dict:
        def clean(res):
            return {k: v for k, v in res.items() if k not in ("regions", "normalized_residuals")} | {
                "regions": region_dicts(res["regions"])}
        info = fit_info(self.after, None, self.problem)
        return json_safe({"effect": self.effect, "params": self.after.params, "stderr": self.after.stderrs,
                "units": self.units, "unidentifiable": info["unidentifiable"], "correlation": info["correlation"],
                "rms_unit": info["rms_unit"], "before": clean(self.diagnosis_before),
                "after": clean(self.diagnosis_after), "metrics_before": self.metrics_before,
                "metrics_after": self.metrics_after})

    @property
    def units(self) -> dict:
        """The unit of each fitted parameter (the model's parameter table, the effect catalogue)."""
        known = registry.kind_of(self.model_after).known_free(self.problem.custom)
        return {n: known[n].unit if n in known else "" for n in self.after.names}


@with_progress("stages", "improve")
def add_effect(model, data, effect: str, *, with_effects: Sequence[str] = (), free=None, custom: Sequence = (),
               alpha: float = ALPHA, progress: Optional[Callable[[str], None]] = None,
               problem_kw: Optional[dict] = None, base_fit: Optional[FitResult] = None) -> Improvement:
    """Fit the model without and with ``effect`` (both with ``with_effects``) and compare them
    region by region. ``effect`` is an effect's name, or ``release:PARAM`` to free one of the
    model's fixed parameters (what a diagnosis reports as a parameter change). ``base_fit``: the
    fit without the effect already made (a diagnosis's ``base_fit`` of the same model, data and
    free set), so that "before" is the number the diagnosis reported; default: fitted here.
    ``progress``: a callable of a message, True (a bar on stderr, :mod:`jetcore.progress`) or
    None / False (silent)."""
    kind = check_data(model, data)
    say = progress or (lambda s: None)
    free = list(kind.default_free() if free is None else free)
    custom = list(custom)
    with_list = [kind.effect(n, custom) for n in with_effects]
    base_free = free + [p.free() for e in with_list for p in e.params]
    (new,) = candidates(kind, model, with_effects=with_effects, custom=custom, names=[effect],
                        free_names=[p.name for p in base_free])
    problem = kind.problem(model, data, custom=custom, **(problem_kw or {}))
    problem = sel.start_effects_in_model(with_std(problem, estimate_noise(problem)), free, with_list)
    smooth = smooth_part(problem)
    if base_fit is not None and list(base_fit.names) == [p.name for p in base_free]:
        before = base_fit
    else:
        say(f"fitting without {effect}")
        before = sel.fit_base(problem, base_free, smooth)
    say(f"fitting with {effect}")
    fitted = problem.with_values(dict(zip(before.names, before.values)))
    anchors = sel.anchors(fitted, before, base_free, problem.initial([p.name for p in base_free]))
    after, prob_with = sel.refit_candidate(fitted, base_free, new, screen(fitted, anchors, new), smooth)
    before = sel.restart_base(problem, before, base_free, [after])  # the error must fall by the effect alone
    res_b = residual_analysis(problem, before.predicted, len(base_free), alpha)
    res_a = residual_analysis(prob_with, after.predicted, len(base_free) + len(new.params), alpha)
    say(f"chi2/dof {sel.fmt(res_b['chi2_per_dof'])} -> {sel.fmt(res_a['chi2_per_dof'])}, "
        f"RMS {res_b['rms']:.4g} -> {res_a['rms']:.4g}")

    model_before = problem.model_with(before.names, before.values)
    model_after = prob_with.model_with(after.names, after.values)
    return Improvement(effect, before, after, model_before, model_after, prob_with,
                       problem_breakdown(problem, before.predicted), problem_breakdown(problem, after.predicted),
                       res_b, res_a, problem_before=problem)


