"""What every command of the ``jetcore`` CLI shares: the argument parser that reports a usage
error in one line, exit codes, JSON or text output, model files, number formatting, progress.

Conventions: ``--help`` on every command; ``--json`` prints one JSON object on stdout; figures
with ``--plot FILE.png`` and reports with ``--report FILE.html`` (the suffix is added when
missing, and every written file is announced on stderr); progress on stderr unless ``--quiet``; a bad argument or file is one line on stderr
and exit code 2; an internal error one line and exit code 1; never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from typing import Callable, Optional

from jetcore.arguments import INTEGRATORS
from jetcore.fit.text import fmt, metrics_line, region_lines  # noqa: F401 (the commands' number and metric lines)

__all__ = ["EXIT_OK", "EXIT_FAILURE", "EXIT_USAGE", "EXIT_INTERRUPTED", "Parser", "emit", "say", "wrote",
           "plot_path", "write_plot", "report_target", "write_report", "publish", "load_model", "save_model", "fmt", "metrics_line", "region_lines", "FitProgress",
           "positive_int", "finite_float", "names_list", "INTEGRATOR_NAMES", "progress_for"]

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
#: The integrators every model accepts (from the core).
INTEGRATOR_NAMES = tuple(INTEGRATORS["names"])


class Parser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line (it exits 2, as argparse does)."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised through main()
        sys.stderr.write(f"{self.prog}: error: {' '.join(message.split())}\n")
        raise SystemExit(EXIT_USAGE)


def emit(obj: dict, as_json: bool, text: Callable[[dict], str]) -> None:
    """The command's result on stdout: one JSON object, or the text view of it."""
    if as_json:
        json.dump(obj, sys.stdout, indent=None, allow_nan=False, default=float)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text(obj).rstrip("\n") + "\n")


def say(message: str, quiet: bool = False) -> None:
    """A progress or note line on stderr."""
    if not quiet:
        sys.stderr.write(f"{message}\n")
        sys.stderr.flush()


def wrote(path: str, quiet: bool = False) -> None:
    """Announce a written file on stderr (unless ``quiet``)."""
    if not quiet:
        sys.stderr.write(f"wrote {path}\n")
        sys.stderr.flush()


def plot_path(path: str, suffix: str = ".png") -> str:
    """``path`` with ``suffix`` added when it has no known figure suffix."""
    return path if os.path.splitext(path)[1].lower() in (".png", ".svg", ".pdf") else path + suffix


def write_plot(a, out: dict, draw: Callable[[str], object]) -> None:
    """``--plot FILE``: draw the figure into FILE (suffix added when missing), record it in the
    JSON result and announce it (unless ``--quiet``)."""
    if getattr(a, "plot", None):
        path = plot_path(a.plot)
        draw(path)
        out["plot"] = path
        wrote(path, getattr(a, "quiet", False))


def report_target(a) -> Optional[str]:
    """``--report FILE``: the path to write (``.html`` added when missing), checked now, so that a
    path that cannot be written fails before the command's work (a diagnosis takes a minute)."""
    if not getattr(a, "report", None):
        return None
    from jetcore.report.file import check_writable

    return check_writable(a.report)


def write_report(a, out: dict, result) -> None:
    """``--report FILE``: write ``result``'s self-contained HTML report (:mod:`jetcore.report`),
    record it in the JSON result and announce it (unless ``--quiet``)."""
    if getattr(a, "report", None):
        from jetcore.report import write

        path = write(result, a.report)
        out["report"] = path
        wrote(path, getattr(a, "quiet", False))


def publish(a, out: dict, result, draw: Callable[[str], None], text: Callable[[dict], str]) -> None:
    """The end of a command: ``--plot`` (``draw(path)``), ``--report`` (``result``'s page), then
    ``out`` on stdout as ``text(out)`` or, with ``--json``, as JSON."""
    write_plot(a, out, draw)
    write_report(a, out, result)
    emit(out, a.json, text)


def load_model(path: Optional[str], kind):
    """The model for a table of ``kind``: from a ``to_dict()`` JSON file, or the kind's default.
    A file may also hold ``{"model": {...}}`` (what ``jetcore improve --out`` writes)."""
    if path is None:
        return kind.default_model()
    with open(path, encoding="utf-8") as handle:
        try:
            d = json.load(handle)
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}:{err.lineno}: not valid JSON: {err.msg}") from None
        except (ValueError, RecursionError) as err:  # e.g. a number with thousands of digits
            raise ValueError(f"{path}: not valid JSON: {' '.join(str(err).split())[:120]}") from None
    if isinstance(d, dict) and isinstance(d.get("model"), dict):
        d = d["model"]
    if not isinstance(d, dict):
        raise ValueError(f"{path}: expected a JSON object with the model's parameters")
    declared = d.get("model")
    if declared is not None and declared not in (kind.name, kind.short):
        raise ValueError(f"{path}: holds a {declared!r} model, but the data are {kind.name} data")
    try:
        return kind.model_from_dict(d)
    except (ValueError, TypeError, OverflowError) as err:
        raise ValueError(f"{path}: {err}") from None


def save_model(model, path: str, quiet: bool = False) -> None:
    """Write ``model.to_dict()`` as JSON (readable by ``--params``)."""
    with open(path, "w", encoding="utf-8") as handle:
        json.dump(model.to_dict(), handle, indent=1, sort_keys=True, allow_nan=False)
        handle.write("\n")
    wrote(path, quiet)


class FitProgress:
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


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text[:40]!r} is not a finite number")
    return value


def names_list(text: Optional[str]) -> list:
    """'a,b, c' -> ['a', 'b', 'c'] (None or empty -> [])."""
    return [n.strip() for n in text.split(",") if n.strip()] if text else []


def progress_for(a, kind: str, desc: str, plain: Optional[Callable] = None):
    """A long command's progress (:mod:`jetcore.progress`): None with ``--quiet``; a tqdm bar on
    stderr when stderr is a terminal; else plain lines (``plain()``; default :class:`FitProgress`
    for a fit, one line per stage otherwise). Close it with :func:`jetcore.progress.close`."""
    if getattr(a, "quiet", False):
        return None
    if sys.stderr.isatty():
        from jetcore.progress import make

        return make(kind, desc, notebook=False)
    if plain is not None:
        return plain()
    return FitProgress() if kind == "fit" else (lambda s: say(f"  {s}"))
