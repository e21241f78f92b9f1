"""``jetcore compare`` and ``jetcore fit``: a model against a measurement table, and its
calibration (see :mod:`jetcore.compare`).

Parameters go in and out as JSON files holding a model's ``to_dict()`` (``--params``,
``--out``); without ``--params`` the model is the paper set. Progress lines go to stderr (also
with ``--json``, whose one object goes to stdout), unless ``--quiet``. A bad data or parameter
file is one line ``jetcore: error: FILE:LINE: column C: ...`` and exit code 2 (cli.main reports
the ValueError / OSError); Ctrl-C during a fit reports the best point so far and exits with 130.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Optional

from jetcore.cli import EXIT_OK, _emit

EXIT_INTERRUPTED = 130


# --- shared ---------------------------------------------------------------------------------------


def load_model(path: Optional[str], kind: str):
    """The model for ``kind`` data: from a ``to_dict()`` JSON file, or the paper set.

    A file may also hold ``{"model": {...}}`` (what ``jetcore improve --out`` writes)."""
    from jetcore.compare import default_model
    from jetcore.gas import GasInjector
    from jetcore.jet import JetInjector

    if path is None:
        return default_model(kind)
    with open(path, encoding="utf-8") as handle:
        try:
            d = json.load(handle)
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}:{err.lineno}: not valid JSON: {err.msg}") from None
    if isinstance(d, dict) and isinstance(d.get("model"), dict):
        d = d["model"]
    if not isinstance(d, dict):
        raise ValueError(f"{path}: expected a JSON object with the model's parameters")
    cls = GasInjector if kind == "gas_injector" else JetInjector
    declared = d.get("model")
    allowed = {"gas_injector": ("gas", "gas_injector"), "jet_injector": ("jet_injector", "jet")}[kind]
    if declared is not None and declared not in allowed:
        raise ValueError(f"{path}: holds a {declared!r} model, but the data are {kind} data")
    if declared == "gas_injector":
        d = dict(d, model="gas")
    if declared == "jet":
        d = dict(d, model="jet_injector")
    try:
        return cls.from_dict(d)
    except (ValueError, TypeError) as err:
        raise ValueError(f"{path}: {err}") from None


def save_model(model, path: str) -> None:
    """Write ``model.to_dict()`` as JSON (readable by ``--params``)."""
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(model.to_dict(), handle, indent=1, sort_keys=True, allow_nan=False)
        handle.write("\n")


def _fmt(x, digits: int = 4) -> str:
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "inf" if x > 0 else "nan"
    return f"{x:.{digits}g}"


def _metrics_line(m: Optional[dict]) -> str:
    if m is None:
        return "-"
    unit = m.get("unit", "")
    return (f"RMS {_fmt(m['rms'])} {unit}, mean |err| {_fmt(m['mae'])} {unit}, max {_fmt(m['max_abs'])} {unit}, "
            f"R^2 {_fmt(m['r2'], 5)}, chi2/dof {_fmt(m['chi2_per_dof'])} (n = {m['n']})")


def _region_lines(regions: list) -> list:
    lines = [f"  {'region':<70} {'n':>5} {'RMS':>9} {'mean|err|':>9} {'max':>9} {'R^2':>8} {'chi2/dof':>8}"]
    for r in regions:
        lines.append(f"  {r['label'][:70]:<70} {r['n']:>5} {_fmt(r['rms']):>9} {_fmt(r['mae']):>9} "
                     f"{_fmt(r['max_abs']):>9} {_fmt(r['r2'], 5):>8} {_fmt(r['chi2_per_dof']):>8}")
    return lines


class _Progress:
    """'fit: call N  cost C  best B  T s' on stderr, at most every 0.5 s (and the first call)."""

    def __init__(self) -> None:
        self.start = time.perf_counter()
        self.last = -math.inf
        self.best = math.inf

    def __call__(self, calls: int, cost: float) -> None:
        self.best = min(self.best, cost)
        now = time.perf_counter()
        if now - self.last >= 0.5:
            self.last = now
            sys.stderr.write(f"  fit: model call {calls:4d}  cost {cost:.6g}  best {self.best:.6g}  "
                             f"{now - self.start:.1f} s\n")
            sys.stderr.flush()


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", metavar="DATA.csv", help="measurement table (tidy CSV, spec/measurements.md)")
    p.add_argument("--params", metavar="FILE.json", help="model parameters: a model's to_dict() JSON "
                   "(default: the paper set)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--plot", metavar="FILE.png", help="write the figure (measured with std band, model, residuals)")


# --- compare ------------------------------------------------------------------------------------


def _cmd_compare(a: argparse.Namespace) -> int:
    from jetcore.compare import compare
    from jetcore.measurements import load

    data = load(a.data)
    model = load_model(a.params, data.model)
    comparison = compare(model, data)
    if a.plot:
        comparison.plot(a.plot)
    out = comparison.to_dict()
    out["params_source"] = a.params or "paper set"

    def text(o: dict) -> str:
        lines = [f"{o['source']}: {o['model']}, {o['metrics']['n']} points; model: {o['params_source']}",
                 f"overall: {_metrics_line(o['metrics'])}"]
        lines += _region_lines(o["regions"])
        return "\n".join(lines)

    _emit(out, a.json, text)
    return EXIT_OK


def add_compare(sub) -> None:
    p = sub.add_parser("compare", help="a model against measurements: errors overall and per region",
                       description="Predict every measured row and report RMS, mean and max absolute error, R^2 and "
                                   "chi^2 per degree of freedom (where std is known), overall, per quantity, per "
                                   "pressure, per injection-time zone (bounce < 4 ms, linear) and per trace time "
                                   "window.")
    _common(p)
    p.set_defaults(func=_cmd_compare)


# --- fit ----------------------------------------------------------------------------------------


def _spread(text: str):
    if text == "default":  # argparse passes the string default through the type, too
        return text
    if text == "bounds":
        return None
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--spread {text!r}: a number > 0 or 'bounds'") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"--spread {text!r}: a number > 0 or 'bounds'")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def _cmd_fit(a: argparse.Namespace) -> int:
    from jetcore.compare import calibrate_model
    from jetcore.measurements import load

    data = load(a.data)
    validate = load(a.validate) if a.validate else None
    if validate is not None and validate.model != data.model:
        raise ValueError(f"{a.validate} holds {validate.model} data, {a.data} holds {data.model} data")
    model = load_model(a.params, data.model)
    progress = None if a.quiet else _Progress()
    kw = {} if a.spread == "default" else {"start_spread": a.spread}
    report = calibrate_model(model, data, a.free, validate=validate, method=a.method, starts=a.starts, seed=a.seed,
                             max_calls=a.max_calls, progress=progress, **kw)
    if a.out:
        save_model(report.fitted_model, a.out)
    if a.plot:
        report.plot(a.plot)
    out = report.to_dict()

    def text(o: dict) -> str:
        lines = [f"fit of {len(o['params'])} parameters to {o['source']} ({o['n_obs']} points), {o['method']}, "
                 f"{o['n_model_calls']} model calls, {o['seconds']:.2f} s: {o['message']}",
                 f"  {'parameter':<28} {'value':>12} {'stderr':>10} {'initial':>12}"]
        for name, value in o["params"].items():
            se = o["stderr"][name]
            lines.append(f"  {name:<28} {_fmt(value, 6):>12} {_fmt(se if se is not None else math.inf, 2):>10} "
                         f"{_fmt(o['initial'][name], 6):>12}")
        for name, why in o["unidentifiable"].items():
            lines.append(f"  not identified by these data: {name} ({why})")
        names, matrix = o["correlation"]["names"], o["correlation"]["matrix"]
        strong = [(names[i], names[j], matrix[i][j]) for i in range(len(names)) for j in range(i + 1, len(names))
                  if matrix[i][j] is not None and abs(matrix[i][j]) >= 0.9]
        for n1, n2, c in strong:
            lines.append(f"  strongly correlated: {n1} ~ {n2} ({c:+.3f})")
        lines.append(f"before: {_metrics_line(o['metrics_before'])}")
        lines.append(f"after:  {_metrics_line(o['metrics_after'])}")
        if o["validation"] is not None:
            lines.append(f"validation on {o['validation_source']}:")
            lines.append(f"  before: {_metrics_line(o['validation_before'])}")
            lines.append(f"  after:  {_metrics_line(o['validation'])}")
            lines += _region_lines(o["validation_regions"])
        if a.out:
            lines.append(f"fitted model written to {a.out}")
        return "\n".join(lines)

    _emit(out, a.json, text)
    if report.interrupted:
        sys.stderr.write("jetcore: interrupted: reported the best point so far\n")
        return EXIT_INTERRUPTED
    return EXIT_OK


def add_fit(sub) -> None:
    p = sub.add_parser("fit", help="calibrate model parameters to measurements",
                       description="Fit free parameters (least squares weighted by std, or Nelder-Mead on the "
                                   "absolute-error sum of paper 001 eq. 22); report values, standard errors, "
                                   "correlations, parameters the data cannot identify, and the errors before and "
                                   "after, optionally on validation data.")
    _common(p)
    p.add_argument("--free", nargs="+", action="extend", metavar="NAME[=LO:HI]",
                   help="free parameters (default: the model's documented set); bounds from the default set or "
                        "the effect catalogue unless given")
    p.add_argument("--method", choices=["least_squares", "nelder-mead"], default="least_squares",
                   help="optimiser (default least_squares)")
    p.add_argument("--starts", type=_positive_int, default=1, help="number of starts, the first from the given "
                   "parameters (default 1)")
    p.add_argument("--spread", type=_spread, default="default", metavar="S|bounds",
                   help="where extra starts are drawn: within S times each parameter's scale of the start, or "
                        "'bounds' (uniform inside the bounds); default: the model's setting")
    p.add_argument("--seed", type=int, default=0, help="seed of the extra starts (default 0)")
    p.add_argument("--max-calls", type=_positive_int, default=400, help="model evaluations per start and pass "
                   "(default 400)")
    p.add_argument("--validate", metavar="OTHER.csv", help="score the fitted model on these measurements")
    p.add_argument("--out", metavar="FITTED.json", help="write the fitted model (a to_dict() JSON, for --params)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_cmd_fit)
