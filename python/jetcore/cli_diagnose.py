"""``jetcore diagnose`` and ``jetcore improve``: where the model fails, which effect is missing,
add it and watch the error fall."""

from __future__ import annotations

import argparse
import sys

from jetcore.cli import EXIT_OK, _emit
from jetcore.diagnose import _fmt


def _names(s: str | None) -> list[str]:
    return [n.strip() for n in s.split(",") if n.strip()] if s else []


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", metavar="DATA.csv", help="measurement table (spec/measurements.md)")
    p.add_argument("--params", metavar="FILE.json", help="start from these model parameters (a model's to_dict JSON)")
    p.add_argument("--with", dest="with_effects", metavar="NAME,...", help="effects already in the model")
    p.add_argument("--free", nargs="+", metavar="NAME[=LO:HI]", help="base free parameters (default: the model's set)")
    p.add_argument("--custom", metavar="FILE.json", help="user-defined effects (JSON list) to add to the candidates")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="write the figure")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")


def _setup(a):
    from jetcore import effects as fx
    from jetcore.cli_data import load_model
    from jetcore.compare import parse_free
    from jetcore.measurements import load

    data = load(a.data)
    model = load_model(a.params, data.model)
    custom = fx.load_custom(a.custom, data.model) if a.custom else []
    free = [parse_free(s, data.model, custom) for s in a.free] if a.free else None
    say = None if a.quiet else (lambda s: sys.stderr.write(f"  {s}\n"))
    return data, model, custom, free, say


def _cmd_diagnose(a) -> int:
    from jetcore.diagnose import diagnose, plot_diagnosis

    data, model, custom, free, say = _setup(a)
    d = diagnose(model, data, with_effects=_names(a.with_effects), candidates=_names(a.candidates) or None,
                 free=free, custom=custom, top=a.top, progress=say)
    if a.plot:
        plot_diagnosis(d, a.plot)
    out = d.to_dict()

    def text(o: dict) -> str:
        b = o["baseline"]
        verdict = "consistent with noise" if b["adequate"] else "misfit beyond the noise"
        lines = [f"base fit: RMS {b['rms']:.4g}, chi2/dof {_fmt(b['chi2_per_dof'])}, p = {_fmt(b['p_value'])}"
                 f" -> {verdict}"]
        for r in b["regions"][:6]:
            lines.append(f"  where it fails: {r['description']}")
        lines.append("candidate effects (score test with Holm-corrected p; chi2 drop a screen of sizes promises):")
        for r in o["ranking"]:
            extra = ""
            if r["refit"]:
                f = r["refit"]
                extra = f"  refit: chi2/dof {f['chi2_per_dof']:.3g}, dAIC {f['delta_aic']:.1f}, " + ", ".join(
                    f"{k} = {v:.4g}" for k, v in f["params"].items())
            lines.append(f"  {r['effect']:<24} score {r['score']:10.3g}  p {r['p_value']:.3g}  "
                         f"screen drop {r['screen_chi2_drop']:9.3g}{extra}")
        lines.append(f"verdict: {o['verdict']['message']}")
        return "\n".join(lines)

    _emit(out, a.json, text)
    return EXIT_OK


def _cmd_improve(a) -> int:
    from jetcore.diagnose import add_effect, plot_improvement

    data, model, custom, free, say = _setup(a)
    imp = add_effect(model, data, a.add, with_effects=_names(a.with_effects), free=free, custom=custom, progress=say)
    if a.plot:
        plot_improvement(imp, a.plot)
    if a.out:
        from jetcore.cli_data import save_model

        save_model(imp.model_after, a.out)
    out = imp.to_dict()

    def text(o: dict) -> str:
        b, f = o["before"], o["after"]
        lines = [f"adding {o['effect']}: " + ", ".join(f"{k} = {v:.4g} +- {o['stderr'][k]:.2g}"
                                                     for k, v in o["params"].items() if k in o["stderr"]),
                 f"  chi2/dof {_fmt(b['chi2_per_dof'])} -> {_fmt(f['chi2_per_dof'])}, RMS {b['rms']:.4g} -> {f['rms']:.4g}",
                 "  per region (RMS before -> after):"]
        for mb, ma in zip(o["metrics_before"], o["metrics_after"]):
            lines.append(f"    {mb['label']:<60} {mb['rms']:.4g} -> {ma['rms']:.4g}")
        lines.append("  consistent with noise after: " + ("yes" if f["adequate"] else "no"))
        return "\n".join(lines)

    _emit(out, a.json, text)
    return EXIT_OK


def add_diagnose(sub) -> None:
    p = sub.add_parser("diagnose", help="where the model fails and which physical effect is missing",
                       description="Fit the model, find where it departs from the data beyond the noise, rank every "
                                   "candidate effect by a score test and a screen of its sizes, refit the best and "
                                   "give a verdict.")
    _common(p)
    p.add_argument("--candidates", metavar="NAME,...", help="which effects to test (default: all for the model)")
    p.add_argument("--top", type=int, default=3, help="how many candidates to refit fully (default 3)")
    p.set_defaults(func=_cmd_diagnose)


def add_improve(sub) -> None:
    p = sub.add_parser("improve", help="add an effect, refit, and show the error fall",
                       description="Fit the model without and with one effect and compare them region by region.")
    _common(p)
    p.add_argument("--add", required=True, metavar="NAME", help="the effect to add")
    p.add_argument("--out", metavar="FITTED.json", help="write the improved model's parameters")
    p.set_defaults(func=_cmd_improve)
