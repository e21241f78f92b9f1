"""``jetcore tolerance``: the spread of a model's outputs over part-to-part variation of its
parameters (Monte Carlo) and its Sobol' indices, on Dask threads, local processes or a cluster
(:mod:`jetcore.tolerance`, docs/tolerance.md)."""

from __future__ import annotations

import argparse
import sys
from typing import Dict

from jetcore.cli.common import EXIT_FAILURE, EXIT_OK, finite_float, load_model, positive_int, publish, report_target

__all__ = ["add_tolerance", "CONDITION_FLAGS"]

#: The condition flags (argparse dest = the condition's name); each model takes its own.
CONDITION_FLAGS = (
    ("pressure_bar", "absolute rail pressure [bar] (gas; default 9)"),
    ("from_ms", "shortest pulse [ms] (gas; default 1)"),
    ("to_ms", "longest pulse [ms] (gas; default 6)"),
    ("step_ms", "pulse-length step [ms] (gas; default 0.05)"),
    ("voltage", "step voltage [V] (jet; default 304)"),
    ("duration_ms", "step duration [ms] (jet; default 25)"),
)


def _spread(text: str):
    from jetcore.tolerance.spreads import parse_spread

    try:
        return parse_spread(text)
    except (ValueError, TypeError) as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _scheduler(text: str) -> str:
    from jetcore.tolerance.engine import scheduler_name

    try:
        return scheduler_name(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not an integer") from None
    if not 0 <= value < 2 ** 63:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} must lie in [0, 2^63)")
    return value


def _cmd_tolerance(a: argparse.Namespace) -> int:
    from jetcore.models import registry
    from jetcore.tolerance import ChunkFailed, tolerance_study
    from jetcore.tolerance.text import tolerance_text

    kind = registry.kind(a.model)
    a.report = report_target(a)
    spreads: Dict[str, float] = {}
    for name, rel in a.spread:
        if name in spreads:
            raise ValueError(f"--spread names {name} twice")
        spreads[name] = rel
    model = load_model(a.params, kind)
    conditions = {name: getattr(a, name) for name, _ in CONDITION_FLAGS}
    try:
        out = tolerance_study(model, spreads, a.samples, seed=a.seed, method=a.method, scheduler=a.scheduler,
                              chunk=a.chunk, workers=a.workers, progress=not a.quiet, **conditions)
    except ChunkFailed as err:
        sys.stderr.write(f"jetcore: error: the tolerance study stopped, no result: {err}\n")
        return EXIT_FAILURE

    def draw(path: str) -> None:
        from jetcore.viz.tolerance import tolerance_figure

        tolerance_figure(out, path)

    publish(a, out, out, draw, tolerance_text)
    return EXIT_OK


def add_tolerance(sub) -> None:
    p = sub.add_parser("tolerance", help="tolerance study: output spread and Sobol indices over parameter spreads",
                       description="Monte Carlo or Saltelli/Sobol study of a model's outputs (gas: the injected-mass "
                                   "chart; jet: peak and steady jet speed, delivered volume) when parameters vary "
                                   "uniformly around their values, on Dask threads, local processes or a cluster "
                                   "(docs/tolerance.md). The same seed gives the same numbers on every scheduler "
                                   "and chunk size.")
    p.add_argument("--model", required=True, metavar="MODEL", help="gas or jet (or gas_injector, jet_injector)")
    p.add_argument("--params", metavar="FILE.json", default=None,
                   help="the model's parameters (a to_dict() JSON file; default: the paper / default set)")
    for name, text in CONDITION_FLAGS:
        p.add_argument(f"--{name.replace('_', '-')}", dest=name, type=finite_float, default=None, help=text)
    p.add_argument("--spread", action="append", type=_spread, required=True, metavar="NAME=REL",
                   help="vary NAME uniformly over value x (1 - REL) .. value x (1 + REL), clipped to its allowed "
                        "range; 0 < REL < 1; repeat for more parameters (names: jetcore params MODEL)")
    p.add_argument("--samples", type=positive_int, default=1000,
                   help="Monte Carlo samples, or Sobol base samples (a power of two; N (D + 2) runs) (default 1000)")
    p.add_argument("--seed", type=_seed, default=0, help="seed of the samples (default 0)")
    p.add_argument("--method", choices=["montecarlo", "sobol"], default="montecarlo",
                   help="plain Monte Carlo, or Saltelli sampling with first- and total-order Sobol indices")
    p.add_argument("--scheduler", type=_scheduler, default="threads",
                   help="threads (in process; default), processes (a local Dask cluster) or tcp://HOST:PORT "
                        "(a running dask scheduler)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="worker processes of --scheduler processes (default: one per core)")
    p.add_argument("--chunk", type=positive_int, default=None,
                   help="runs per task, each one parallel sweep of the core (default: about a second's worth)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="write the figure: the output band (quantiles) and the Sobol indices")
    p.add_argument("--report", metavar="FILE.html", default=None,
                   help="write a self-contained HTML report: the spread in words, the parameters varied, the "
                        "outputs' statistics, the Sobol' indices, the figure inline (no network)")
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=_cmd_tolerance)
