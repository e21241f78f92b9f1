"""Progress bars (tqdm) for the work that takes seconds: fits (``progress(calls, cost)``) and
diagnoses (``progress(message)``, one message per stage).

- **Python API**: silent by default. ``progress=True`` shows a bar on stderr (``tqdm.auto``: a
  widget in a notebook, text in a terminal); a callable receives the raw updates; ``None`` or
  ``False``: silent. :func:`with_progress` makes a function accept ``True``.
- **CLI**: on by default, off with ``--quiet``. When stderr is a terminal, a tqdm bar; when it
  is not (a log file, a pipe, CI), plain progress lines, which read better in a log.

A bar appears only once its work has run for :data:`DELAY_S` (short work stays silent), and it
is removed when the work ends (the result says the rest). tqdm loads only when a bar is made.
"""

from __future__ import annotations

import functools
import re
import sys
from typing import Callable, Optional, Union

__all__ = ["DELAY_S", "StageBar", "FitBar", "make", "resolve", "close", "with_progress"]

#: Seconds before a bar shows (work that ends sooner prints nothing).
DELAY_S = 1.0
_STEP = re.compile(r"^(?P<what>.*?)\s*\((?P<k>\d+)/(?P<n>\d+)\)\s*$")


def _tqdm(notebook: bool):
    if notebook:
        from tqdm.auto import tqdm
    else:
        from tqdm import tqdm
    return tqdm


class StageBar:
    """A ``progress(message)`` callable for a diagnosis or an improvement: the stage in words
    and the time so far; a message ending in "(k/N)" (the refits of the candidates) moves a bar
    of N steps."""

    def __init__(self, desc: str = "diagnose", notebook: bool = True, file=None) -> None:
        self.desc = desc
        self.bar = _tqdm(notebook)(total=None, desc=desc, delay=DELAY_S, leave=False, file=file or sys.stderr,
                                   bar_format="{desc} [{elapsed}]", dynamic_ncols=True)

    def __call__(self, message: str) -> None:
        step = _STEP.match(message)
        if step:
            k, n = int(step["k"]), int(step["n"])
            if self.bar.total != n:
                self.bar.reset(total=n)
                self.bar.bar_format = "{desc} |{bar:20}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}]"
            self.bar.n = k - 1
            message = step["what"]
        elif self.bar.total is not None:
            self.bar.n = self.bar.total
        self.bar.set_description_str(f"{self.desc}: {message}", refresh=False)
        if self.bar.format_dict["elapsed"] >= DELAY_S:  # short work stays silent
            self.bar.refresh()

    def close(self) -> None:
        self.bar.close()


class FitBar:
    """A ``progress(calls, cost)`` callable for a fit: model calls so far and the best cost."""

    def __init__(self, desc: str = "fit", notebook: bool = True, file=None) -> None:
        self.best = float("inf")
        self.bar = _tqdm(notebook)(total=None, desc=desc, unit=" model calls", delay=DELAY_S, leave=False,
                                   file=file or sys.stderr, dynamic_ncols=True)

    def __call__(self, calls: int, cost: float) -> None:
        self.best = min(self.best, cost)
        self.bar.update(max(calls - self.bar.n, 0))
        self.bar.set_postfix_str(f"cost {cost:.4g}, best {self.best:.4g}", refresh=False)

    def close(self) -> None:
        self.bar.close()


def make(kind: str, desc: Optional[str] = None, notebook: bool = True):
    """A bar: ``kind`` "fit" (calls, cost) or "stages" (message)."""
    if kind == "fit":
        return FitBar(desc or "fit", notebook)
    return StageBar(desc or "working", notebook)


def resolve(progress: Union[None, bool, Callable], kind: str, desc: Optional[str] = None):
    """What a function given ``progress=`` reports to: None (silent), a bar (True), or the callable."""
    if progress is None or progress is False:
        return None
    if progress is True:
        return make(kind, desc)
    if not callable(progress):
        raise TypeError(f"progress must be True, False, None or a callable; got {progress!r}")
    return progress


def close(progress) -> None:
    """Close a bar (anything else: nothing to do)."""
    if isinstance(progress, (StageBar, FitBar)):
        progress.close()


def with_progress(kind: str, desc: str):
    """Let the decorated function take ``progress=True`` (a bar of ``kind``, closed when the
    function returns or raises) besides a callable or None."""
    def decorate(f):
        @functools.wraps(f)
        def wrapper(*args, progress=None, **kwargs):
            report = resolve(progress, kind, desc)
            try:
                return f(*args, progress=report, **kwargs)
            finally:
                if report is not progress:
                    close(report)
        return wrapper
    return decorate
