"""What the models know, listed: ``jetcore params MODEL`` (every parameter with its unit,
default, plausible range, whether the default fit frees it), ``jetcore effects [MODEL]`` (the
effect catalogue with each parameter's unit, null value, typical size and bounds) and ``jetcore
datasets`` (the bundled datasets, optionally exported as CSV files). ``--markdown`` prints the
tables of docs/models/*.md and docs/effects.md, which a test keeps in step with the code."""

from __future__ import annotations

import argparse
import os
from typing import List

from jetcore.cli.common import EXIT_OK, emit, wrote

__all__ = ["add_params", "add_effects", "add_datasets", "parameter_rows", "effect_rows", "markdown_table"]


def _model_names() -> List[str]:
    from jetcore.models import registry

    return [k.short for k in registry.kinds()] + registry.names()


def parameter_rows(model: str, form: str = "fit") -> List[dict]:
    """One dict per parameter: name, symbol, unit, default, lower, upper (plausible range),
    allowed (the core's range), free_by_default, suspect, description. ``form="physical"``: the
    gas injector's SI form (listing only)."""
    from jetcore.models import registry

    kind = registry.kind(model)
    specs = kind.parameters() if form == "fit" else kind.physical_parameters()
    return [s.to_dict() for s in specs]


def effect_rows(model: str) -> List[dict]:
    """One dict per effect: model, name, mechanism, source, term, params (each name, unit, null,
    typical, lower, upper)."""
    from jetcore.models import registry

    return [e.to_dict() for e in registry.kind(model).effects()]


def _num(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def markdown_table(header: List[str], rows: List[List[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
    return "\n".join(lines)


def parameters_markdown(model: str, form: str = "fit") -> str:
    rows = parameter_rows(model, form)
    if form == "fit":
        return markdown_table(
            ["name", "symbol", "unit", "default", "plausible range", "allowed", "fitted by default", "suspect",
             "meaning, source"],
            [[f"`{r['name']}`", r["symbol"], r["unit"], _num(r["default"]), f"{_num(r['lower'])} .. {_num(r['upper'])}",
              r["allowed"], "yes" if r["free_by_default"] else "", "yes" if r["suspect"] else "", r["description"]]
             for r in rows])
    return markdown_table(["name", "symbol", "unit", "default", "allowed", "meaning, source"],
                          [[f"`{r['name']}`", r["symbol"], r["unit"], _num(r["default"]), r["allowed"],
                            r["description"]] for r in rows])


def effects_markdown(model: str) -> str:
    rows = []
    for e in effect_rows(model):
        for k, p in enumerate(e["params"]):
            rows.append([f"`{e['name']}`" if k == 0 else "", e["mechanism"] if k == 0 else "", f"`{p['name']}`",
                         p["unit"], _num(p["null"]), _num(p["typical"]), f"[{_num(p['lower'])}, {_num(p['upper'])}]",
                         e["term"] if k == 0 else ""])
    return markdown_table(["effect", "mechanism", "parameter", "unit", "null", "typical", "bounds", "term"], rows)


# --- commands -------------------------------------------------------------------------------------


def _cmd_params(a: argparse.Namespace) -> int:
    rows = parameter_rows(a.model, a.form)
    if a.markdown:
        print(parameters_markdown(a.model, a.form))
        return EXIT_OK

    def text(o: dict) -> str:
        lines = [f"{'name':<26} {'unit':<10} {'default':>11} {'plausible range':>25}  free  meaning"]
        for r in o["parameters"]:
            rng = f"{_num(r['lower'])} .. {_num(r['upper'])}"
            lines.append(f"{r['name']:<26} {r['unit']:<10} {_num(r['default']):>11} {rng:>25}  "
                         f"{'yes ' if r['free_by_default'] else '    '}  {r['description']}")
        return "\n".join(lines)

    emit({"model": a.model, "form": a.form, "parameters": rows}, a.json, text)
    return EXIT_OK


def add_params(sub) -> None:
    p = sub.add_parser("params", help="list a model's parameters with units and plausible ranges",
                       description="Every physical parameter of a model: unit, default, the plausible range fits "
                                   "and releases use, whether the default fit frees it (docs/models/).")
    p.add_argument("model", choices=_model_names(), help="gas or jet (or the full model name)")
    p.add_argument("--form", choices=["fit", "physical"], default="fit",
                   help="fit: the parameters fits use (default); physical: the gas injector's SI form")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--markdown", action="store_true", help="print the table of the model's docs page")
    p.set_defaults(func=_cmd_params)


def _cmd_effects(a: argparse.Namespace) -> int:
    from jetcore.models import registry

    models = [registry.kind(a.model).name] if a.model else registry.names()
    if a.markdown:
        print("\n\n".join(effects_markdown(m) for m in models))
        return EXIT_OK
    rows = [e for m in models for e in effect_rows(m)]

    def text(o: dict) -> str:
        lines = []
        for e in o["effects"]:
            lines.append(f"{e['model']} {e['name']}: {e['mechanism']}")
            for p in e["params"]:
                lines.append(f"    {p['name']} [{p['unit']}]: null {_num(p['null'])}, typical {_num(p['typical'])}, "
                             f"bounds [{_num(p['lower'])}, {_num(p['upper'])}]")
        return "\n".join(lines)

    emit({"effects": rows}, a.json, text)
    return EXIT_OK


def add_effects(sub) -> None:
    p = sub.add_parser("effects", help="list the effect catalogue with units and sizes",
                       description="The effects the diagnosis can name: mechanism, parameters with unit, null value, "
                                   "typical size and bounds (docs/effects.md).")
    p.add_argument("model", nargs="?", choices=_model_names(), help="gas or jet (default: both)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--markdown", action="store_true", help="print the tables of docs/effects.md")
    p.set_defaults(func=_cmd_effects)


def _cmd_datasets(a: argparse.Namespace) -> int:
    from jetcore.data.bundled import BUNDLED, bundled_path

    rows = [{"name": name, "model": model, "hidden": hidden, "path": bundled_path(name)}
            for name, (model, hidden, _) in BUNDLED.items()]
    if a.export:
        import shutil

        os.makedirs(a.export, exist_ok=True)
        for r in rows:
            target = os.path.join(a.export, f"{r['name']}.csv")
            shutil.copyfile(r["path"], target)
            r["exported"] = target
            wrote(target)

    def text(o: dict) -> str:
        lines = ["bundled datasets (use the name wherever a CSV path goes, e.g. jetcore diagnose gas_eddy_lag):"]
        for r in o["datasets"]:
            truth = ", ".join(f"{k} = {v:g}" for k, v in r["hidden"].items()) or "no effect"
            lines.append(f"  {r['name']:<22} {r['model']:<14} hidden: {truth}")
        return "\n".join(lines)

    emit({"datasets": rows}, a.json, text)
    return EXIT_OK


def add_datasets(sub) -> None:
    p = sub.add_parser("datasets", help="list the bundled datasets (or export them as CSV)",
                       description="The bench-like datasets that ship with jetcore, with the effect hidden in each.")
    p.add_argument("--export", metavar="DIR", help="copy every dataset into DIR as NAME.csv")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_datasets)
