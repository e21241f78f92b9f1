"""The ``jetcore`` command line: one module per command group (:mod:`.models`: ball, chart, jet;
:mod:`.data`: compare, fit; :mod:`.diagnose`: diagnose, improve; :mod:`.listings`: params,
effects, datasets; :mod:`.tolerance`; :mod:`.demo`), the shared helpers in :mod:`.common`.

Exit codes (:data:`EPILOG`, README.md): 0 success; 2 a bad argument or input file (a row outside
the model's documented ranges included: the message names the file, line and experiment; inputs
are checked before anything runs); 1 an internal error, a bug: an integration that fails on
inputs within the documented ranges is one too (the message says so and asks for a report); 130
interrupted. Every error is one line on stderr, never a traceback. Notes (a default the data did
not set, say) are lines on stderr too.
"""

from __future__ import annotations

import sys
import warnings
from typing import Optional, Sequence

from jetcore.cli import data, demo, diagnose, listings, models, tolerance
from jetcore.cli.common import EXIT_FAILURE, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, Parser

__all__ = ["main", "build_parser", "COMMANDS", "EPILOG"]

#: Every command's registration, in the order of ``jetcore --help``.
COMMANDS = (demo.add_demo, models.add_ball, models.add_chart, models.add_jet, data.add_compare, data.add_fit,
            diagnose.add_diagnose, diagnose.add_improve, tolerance.add_tolerance, listings.add_params, listings.add_effects,
            listings.add_datasets)

EPILOG = ("exit codes: 0 success; 2 a bad argument or input file (one line naming the file, line and experiment); "
          "1 an internal error (a bug, an integration failure included: please report it); 130 interrupted. "
          "Documentation: docs/ in the jetcore repository (README.md).")
#: The end of an internal error's line.
REPORT_HINT = "this is a bug in jetcore: please report it with the command that caused it"


def build_parser() -> Parser:
    from jetcore import __version__

    parser = Parser(prog="jetcore", description="Injector dynamics: simulate, compare, fit, diagnose.",
                    epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"jetcore {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for add in COMMANDS:
        add(sub)
    return parser


def _note(message, category, filename, lineno, file=None, line=None) -> None:
    sys.stderr.write(f"jetcore: note: {' '.join(str(message).split())}\n")


def _one_line(err: BaseException) -> str:
    text = err.args[0] if isinstance(err, KeyError) and err.args else err  # str(KeyError) adds quotes
    return " ".join(str(text).split()) or type(err).__name__


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run one command; returns the exit code (see the module docstring)."""
    parser = build_parser()
    previous = warnings.showwarning
    warnings.showwarning = _note
    try:
        args = parser.parse_args(argv)
        return int(args.func(args) or EXIT_OK)
    except SystemExit as e:
        return int(e.code) if isinstance(e.code, int) else EXIT_USAGE
    except (ValueError, TypeError, OSError, KeyError, OverflowError) as e:
        sys.stderr.write(f"jetcore: error: {_one_line(e)}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write("jetcore: interrupted\n")
        return EXIT_INTERRUPTED
    except Exception as e:  # a bug (inputs are checked before anything runs): say so in one line
        what = "integration failed" if isinstance(e, RuntimeError) else type(e).__name__
        sys.stderr.write(f"jetcore: internal error ({what}): {_one_line(e)}; {REPORT_HINT}\n")
        return EXIT_FAILURE
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
