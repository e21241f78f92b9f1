"""``jetcore diagnose`` and ``jetcore improve``: where the model fails, which effect is missing,
add it and watch the error fall."""

from __future__ import annotations

import argparse

from jetcore.cli.common import EXIT_OK, names_list, progress_for, publish, save_model
from jetcore.cli.data import add_data_arguments, load_data_and_model
from jetcore.progress import close

__all__ = ["add_diagnose", "add_improve"]


def _arguments(p: argparse.ArgumentParser) -> None:
    add_data_arguments(p)
    p.add_argument("--with", dest="with_effects", metavar="NAME,...", help="effects already in the model")
    p.add_argument("--free", nargs="+", metavar="NAME[=LO:HI]", help="base free parameters (default: the model's set)")
    p.add_argument("--custom", metavar="FILE.json", help="user-defined effects (JSON list) to add to the candidates")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def _setup(a):
    from jetcore.fit.calibrate import parse_free
    from jetcore.models.effects import load_custom

    data, kind, model = load_data_and_model(a)
    custom = load_custom(a.custom, data.model) if a.custom else []
    free = [parse_free(s, model, custom) for s in a.free] if a.free else None
    return data, model, custom, free, progress_for(a, "stages", a.command)


def _cmd_diagnose(a) -> int:
    from jetcore.diagnose import diagnose
    from jetcore.diagnose.text import diagnosis_text

    data, model, custom, free, say = _setup(a)
    try:
        d = diagnose(model, data, with_effects=names_list(a.with_effects), candidates=names_list(a.candidates) or None,
                     free=free, custom=custom, top=a.top, progress=say)
    finally:
        close(say)
    out = d.to_dict()

    def draw(path: str) -> None:
        from jetcore.viz.fits import diagnosis_figure

        diagnosis_figure(d, path)

    publish(a, out, d, draw, diagnosis_text)
    return EXIT_OK


def _cmd_improve(a) -> int:
    from jetcore.diagnose import add_effect
    from jetcore.diagnose.text import improvement_text

    data, model, custom, free, say = _setup(a)
    try:
        imp = add_effect(model, data, a.add, with_effects=names_list(a.with_effects), free=free, custom=custom,
                         progress=say)
    finally:
        close(say)
    if a.out:
        save_model(imp.model_after, a.out, a.quiet)
    out = imp.to_dict()

    def draw(path: str) -> None:
        from jetcore.viz.fits import improvement_figure

        improvement_figure(imp, path)

    publish(a, out, imp, draw, improvement_text)
    return EXIT_OK


def add_diagnose(sub) -> None:
    p = sub.add_parser("diagnose", help="where the model fails and which physical effect is missing",
                       description="Fit the model, find where it departs from the data beyond the noise, rank every "
                                   "candidate effect by a score test and a screen of its sizes, refit the best and "
                                   "give a verdict (docs/effects.md).")
    _arguments(p)
    p.add_argument("--candidates", metavar="NAME,...", help="which effects to test (default: all for the model)")
    p.add_argument("--top", type=int, default=3, help="how many candidates to refit fully (default 3)")
    p.set_defaults(func=_cmd_diagnose)


def add_improve(sub) -> None:
    p = sub.add_parser("improve", help="add an effect, refit, and show the error fall",
                       description="Fit the model without and with one effect and compare them region by region.")
    _arguments(p)
    p.add_argument("--add", required=True, metavar="NAME", help="the effect to add")
    p.add_argument("--out", metavar="FITTED.json", help="write the improved model's parameters")
    p.set_defaults(func=_cmd_improve)
