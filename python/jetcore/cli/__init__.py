"""The ``jetcore`` command line: one module per command group (:mod:`.models`: ball, chart, jet;
:mod:`.data`: compare, fit; :mod:`.diagnose`: diagnose, improve; :mod:`.listings`: params,
effects, datasets; :mod:`.demo`), the shared helpers in :mod:`.common`.

Exit codes: 0 success; 2 a bad argument or input file (a row the model cannot run included: the
message names the file, line or experiment); 1 an integration failure or an internal error (a
bug: the message says so and asks for a report); 130 interrupted. Every error is one line on
stderr, never a traceback. Notes (a default the data did not set, say) are lines on stderr too.
"""

from __future__ import annotations

import sys
import warnings
from typing import Optional, Sequence

from jetcore.cli import data, demo, diagnose, listings, models
from jetcore.cli.common import EXIT_FAILURE, EXIT_OK, EXIT_USAGE, Parser

__all__ = ["main", "build_parser", "COMMANDS"]

#: Every command's registration, in the order of ``jetcore --help``.
COMMANDS = (demo.add_demo, models.add_ball, models.add_chart, models.add_jet, data.add_compare, data.add_fit,
            diagnose.add_diagnose, diagnose.add_improve, listings.add_params, listings.add_effects,
            listings.add_datasets)

EPILOG = ("exit codes: 0 ok, 2 bad argument or input (file, line or experiment named), 1 integration failure or "
          "internal error, 130 interrupted. Documentation: docs/ in the jetcore repository (README.md).")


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
    return " ".join(str(err).split()) or type(err).__name__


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
    except RuntimeError as e:
        sys.stderr.write(f"jetcore: integration failed: {_one_line(e)}\n")
        return EXIT_FAILURE
    except KeyboardInterrupt:
        sys.stderr.write("jetcore: interrupted\n")
        return 130
    except Exception as e:  # a bug: say so in one line
        sys.stderr.write(f"jetcore: internal error ({type(e).__name__}): {_one_line(e)}; please report it "
                         "with the command that caused it\n")
        return EXIT_FAILURE
    finally:
        warnings.showwarning = previous


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
