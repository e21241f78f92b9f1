"""``jetcore tolerance``: the spread of a model's outputs over part-to-part variation of its
parameters (Monte Carlo) and its Sobol' indices, on Dask threads, local processes or a cluster
(:mod:`jetcore.tolerance`, docs/tolerance.md)."""

from __future__ import annotations

import argparse
import sys
from typing import Any, Dict

from jetcore.cli.common import EXIT_FAILURE, EXIT_OK, emit, finite_float, fmt, load_model, positive_int, write_plot

__all__ = ["add_tolerance", "tolerance_text", "CONDITION_FLAGS"]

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


def tolerance_text(o: Dict[str, Any]) -> str:
    """The text view of a study's report: per output nominal, mean, std and quantiles, and the
    Sobol' indices of every parameter."""
    axis_key = "injection_time_ms" if "injection_time_ms" in o else "quantity"
    spreads = ", ".join(f"{n} {p['low']:.4g}..{p['high']:.4g}" for n, p in o["parameters"].items())
    lines = [f"Tolerance study of the {o['model']} ({o['method']}): {o['n_samples']} runs in {o['seconds']:.2f} s on "
             f"{o['scheduler']}, {o['n_chunks']} chunks of {o['chunk']}; seed {o['seed']}",
             f"  varied (uniform): {spreads}",
             f"  {axis_key:>22} {'nominal':>10} {'mean':>10} {'std':>10} " +
             " ".join(f"{'q' + k:>10}" for k in o["quantiles"])]
    for k, x in enumerate(o[axis_key]):
        label = f"{x:g}" if isinstance(x, float) else str(x)
        lines.append(f"  {label:>22} {fmt(o['nominal'][k]):>10} {fmt(o['mean'][k]):>10} {fmt(o['std'][k]):>10} " +
                     " ".join(f"{fmt(q[k]):>10}" for q in o["quantiles"].values()))
    sobol = o.get("sobol")
    if sobol:
        lines.append(f"  Sobol' indices (first / total) per {axis_key}:")
        for name in sobol["first"]:
            pairs = [f"{fmt(a, 2)}/{fmt(b, 2)}" for a, b in zip(sobol["first"][name], sobol["total"][name])]
            lines.append(f"  {name:>22} " + " ".join(f"{p:>10}" for p in pairs))
    notes = []
    if o["failed_samples"]:
        notes.append(f"{o['failed_samples']} runs failed and are left out ({'; '.join(o['sample_errors'])})")
    if o["retried_chunks"]:
        notes.append(f"chunks {', '.join(map(str, o['retried_chunks']))} failed once and ran on their retry")
    lines += [f"note: {n}" for n in notes]
    lines.append(f"quantiles within a relative {o['quantile_rel_resolution']:.2g} of the exact order statistics")
    return "\n".join(lines)


def _cmd_tolerance(a: argparse.Namespace) -> int:
    from jetcore.models import registry
    from jetcore.tolerance import ChunkFailed, tolerance_study

    kind = registry.kind(a.model)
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

    write_plot(a, out, draw)
    emit(out, a.json, tolerance_text)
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
    p.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=_cmd_tolerance)
