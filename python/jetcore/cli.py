"""The ``jetcore`` command line.

Conventions: ``--help`` on every command, ``--json`` prints one JSON object on stdout, figures
with ``--plot FILE.png``; a bad argument or file is one line on stderr and exit code 2; an
integration failure exit code 1; never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Callable, Optional, Sequence

EXIT_OK, EXIT_FAILURE, EXIT_USAGE = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line (it exits 2, as argparse does)."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised through main()
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_USAGE)


def _emit(obj: dict, as_json: bool, text: Callable[[dict], str]) -> None:
    if as_json:
        json.dump(obj, sys.stdout, indent=None, allow_nan=False, default=float)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text(obj).rstrip("\n") + "\n")


# --- ball: the bouncing-ball check of the event layer ---------------------------------------------

def _cmd_ball(a: argparse.Namespace) -> int:
    from jetcore.oscillator import bouncing_ball, bouncing_ball_exact

    exact = bouncing_ball_exact(a.height_m, a.restitution, a.gravity, a.impacts)
    run = bouncing_ball(a.height_m, a.restitution, a.gravity, integrator=a.integrator, rtol=a.rtol, dt=a.dt)
    got = run.times_of("impact_lower")[: a.impacts]
    rest = run.times_of("rest_lower")
    n = min(len(got), len(exact["impact_times"]))
    out = {
        "integrator": a.integrator,
        "impact_times_s": got.tolist(),
        "exact_impact_times_s": exact["impact_times"][:n].tolist(),
        "max_abs_error_s": float(abs(got[:n] - exact["impact_times"][:n]).max()) if n else None,
        "rest_time_s": float(rest[0]) if len(rest) else None,
        "exact_rest_time_s": float(exact["rest_time"]),
        "n_events": run.stats["n_events"],
        "n_rhs": run.stats["n_rhs"],
    }

    def text(o: dict) -> str:
        lines = [f"bouncing ball h0 = {a.height_m} m, e = {a.restitution}, {a.integrator}",
                 " k   impact time [s]    exact [s]          error [s]"]
        for k, (t, te) in enumerate(zip(o["impact_times_s"], o["exact_impact_times_s"]), 1):
            lines.append(f"{k:2d}   {t:.12f}   {te:.12f}   {t - te:+.2e}")
        lines.append(f"rest at {o['rest_time_s']:.9f} s (exact {o['exact_rest_time_s']:.9f} s), "
                     f"{o['n_events']} events, {o['n_rhs']} right-hand-side evaluations")
        return "\n".join(lines)

    _emit(out, a.json, text)
    return EXIT_OK


def _add_ball(sub) -> None:
    p = sub.add_parser("ball", help="bouncing ball: impact times against the exact ones",
                       description="Drop a ball and compare its impact and rest times with the exact solution.")
    p.add_argument("--height-m", type=float, default=10.0, help="drop height [m] (default 10)")
    p.add_argument("--restitution", type=float, default=0.8, help="velocity restitution e in [0, 1) (default 0.8)")
    p.add_argument("--gravity", type=float, default=9.81, help="g [m/s^2] (default 9.81)")
    p.add_argument("--impacts", type=int, default=10, help="how many impacts to list (default 10)")
    _add_integrator(p, dt_default=1e-3, dt_unit="s")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_ball)


def _add_integrator(p: argparse.ArgumentParser, dt_default: float, dt_unit: str) -> None:
    p.add_argument("--integrator", choices=["dopri5", "rk4", "euler"], default="dopri5",
                   help="integrator (default dopri5)")
    p.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance for dopri5 (default 1e-8)")
    p.add_argument("--dt", type=float, default=dt_default, help=f"fixed step [{dt_unit}] for rk4/euler")


# --- demo ---------------------------------------------------------------------------------------

def _cmd_demo(a: argparse.Namespace) -> int:
    from jetcore import demo

    return demo.run(out_dir=a.out_dir, show_progress=not a.quiet)


def _add_demo(sub) -> None:
    p = sub.add_parser("demo", help="the main job: run the showcase and write its figures",
                       description="Run jetcore's showcase and write its figures into --out-dir.")
    p.add_argument("--out-dir", default="jetcore-demo", help="where figures go (default ./jetcore-demo)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_demo)


# Every command: (module, function) adding its subparser; imported when the parser is built.
COMMANDS: list[tuple[str, str]] = [
    ("jetcore.cli", "_add_demo"),
    ("jetcore.cli", "_add_ball"),
    ("jetcore.cli_models", "add_chart"),
    ("jetcore.cli_models", "add_jet"),
    ("jetcore.cli_data", "add_compare"),
    ("jetcore.cli_data", "add_fit"),
    ("jetcore.cli_diagnose", "add_diagnose"),
    ("jetcore.cli_diagnose", "add_improve"),
]


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="jetcore", description="Injector dynamics: simulate, compare, fit, diagnose.")
    from jetcore import __version__

    parser.add_argument("--version", action="version", version=f"jetcore {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    import importlib

    for module, name in COMMANDS:
        getattr(importlib.import_module(module), name)(sub)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return int(args.func(args) or EXIT_OK)
    except SystemExit as e:
        return int(e.code) if isinstance(e.code, int) else EXIT_USAGE
    except (ValueError, TypeError, OSError, KeyError) as e:
        sys.stderr.write(f"jetcore: error: {e}\n")
        return EXIT_USAGE
    except RuntimeError as e:
        sys.stderr.write(f"jetcore: integration failed: {e}\n")
        return EXIT_FAILURE
    except KeyboardInterrupt:
        sys.stderr.write("jetcore: interrupted\n")
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
