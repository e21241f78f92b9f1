"""``jetcore compare`` and ``jetcore fit``: a model against a measurement table, and its
calibration.

Parameters go in and out as JSON files holding a model's ``to_dict()`` (``--params``,
``--out``); without ``--params`` the model is the paper set. Progress lines go to stderr (also
with ``--json``, whose one object goes to stdout), unless ``--quiet``. A bad data or parameter
file is one line ``jetcore: error: FILE:LINE: column C: ...`` and exit code 2; Ctrl-C during a
fit reports the best point so far and exits with 130.
"""

from __future__ import annotations

import argparse
import math
import sys

from jetcore.cli.common import (EXIT_INTERRUPTED, EXIT_OK, FitProgress, load_model, positive_int, progress_for,
                                publish, report_target, save_model)
from jetcore.fit.text import calibration_text, comparison_text
from jetcore.progress import close

__all__ = ["add_compare", "add_fit", "add_data_arguments"]


def add_data_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments every data command shares: the table, the model file, --json, --plot, --report."""
    p.add_argument("data", metavar="DATA.csv", help="measurement table (tidy CSV, docs/measurements.md), or the name "
                   "of a bundled dataset (jetcore datasets)")
    p.add_argument("--params", metavar="FILE.json", help="model parameters: a model's to_dict() JSON "
                   "(default: the paper set)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--plot", metavar="FILE.png", help="write the figure (measured with std band, model, residuals)")
    p.add_argument("--report", metavar="FILE.html", help="write a self-contained HTML report: the verdict in words, "
                   "where the model fails, the tables with units and flags, the figure inline (no network)")


def load_data_and_model(a: argparse.Namespace):
    """The table of ``a.data`` and the model for it (``a.params`` or its kind's default);
    ``a.report`` becomes the checked report path (:func:`report_target`), before any work."""
    from jetcore.data import load
    from jetcore.models import registry

    a.report = report_target(a)
    data = load(a.data)
    kind = registry.kind(data.model)
    return data, kind, load_model(a.params, kind)


# --- compare ------------------------------------------------------------------------------------


def _cmd_compare(a: argparse.Namespace) -> int:
    from jetcore.fit.compare import compare

    data, kind, model = load_data_and_model(a)
    comparison = compare(model, data)
    out = comparison.to_dict()
    out["params_source"] = a.params or "paper set"
    publish(a, out, comparison, comparison.plot, comparison_text)
    return EXIT_OK


def add_compare(sub) -> None:
    p = sub.add_parser("compare", help="a model against measurements: errors overall and per region",
                       description="Predict every measured row and report RMS, mean and max absolute error, R^2 and "
                                   "chi^2 per degree of freedom (where std is known), overall, per quantity and per "
                                   "region (gas: pressure, injection-time zone, trace time window; jet: time window, "
                                   "experiment).")
    add_data_arguments(p)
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
        raise argparse.ArgumentTypeError(f"--spread {text[:40]!r}: a number > 0 or 'bounds'") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"--spread {text[:40]!r}: a number > 0 or 'bounds'")
    return value


def _cmd_fit(a: argparse.Namespace) -> int:
    from jetcore.data import load
    from jetcore.fit.calibrate import calibrate_model

    data, kind, model = load_data_and_model(a)
    validate = load(a.validate) if a.validate else None
    if validate is not None and validate.model != data.model:
        raise ValueError(f"{a.validate} holds {validate.model} data, {a.data} holds {data.model} data")
    progress = progress_for(a, "fit", "fit", plain=FitProgress)
    kw = {} if a.spread == "default" else {"start_spread": a.spread}
    try:
        report = calibrate_model(model, data, a.free, validate=validate, method=a.method, starts=a.starts,
                                 seed=a.seed, max_calls=a.max_calls, progress=progress, **kw)
    finally:
        close(progress)
    if a.out:
        save_model(report.fitted_model, a.out, a.quiet)
    out = report.to_dict()
    publish(a, out, report, report.plot, lambda o: calibration_text(o, a.out))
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
    add_data_arguments(p)
    p.add_argument("--free", nargs="+", action="extend", metavar="NAME[=LO:HI]",
                   help="free parameters (default: the model's documented set); every physical parameter and "
                        "effect parameter has a plausible range (jetcore params MODEL), or give LO:HI")
    p.add_argument("--method", choices=["least_squares", "nelder-mead"], default="least_squares",
                   help="optimiser (default least_squares)")
    p.add_argument("--starts", type=positive_int, default=1, help="number of starts, the first from the given "
                   "parameters (default 1)")
    p.add_argument("--spread", type=_spread, default="default", metavar="S|bounds",
                   help="where extra starts are drawn: within S times each parameter's scale of the start, or "
                        "'bounds' (uniform inside the bounds); default: the model's setting")
    p.add_argument("--seed", type=int, default=0, help="seed of the extra starts (default 0)")
    p.add_argument("--max-calls", type=positive_int, default=400, help="model evaluations per start and pass "
                   "(default 400)")
    p.add_argument("--validate", metavar="OTHER.csv", help="score the fitted model on these measurements")
    p.add_argument("--out", metavar="FITTED.json", help="write the fitted model (a to_dict() JSON, for --params)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(func=_cmd_fit)
