"""Writing a report: one self-contained HTML file, all or nothing.

The page is rendered in memory, written to a temporary file beside the target and renamed over
it, so a failure (a full disk, a figure that cannot be drawn) leaves no half-written report and
an older report at the path intact. :func:`check_writable` lets a command refuse a bad path
before its work runs (a diagnosis takes a minute).
"""

from __future__ import annotations

import os
import secrets
from typing import Optional

__all__ = ["write", "check_writable", "report_path", "SUFFIXES"]

SUFFIXES = (".html", ".htm")


def report_path(path) -> str:
    """``path`` with ``.html`` added when it has no HTML suffix."""
    path = os.fspath(path)
    return path if os.path.splitext(path)[1].lower() in SUFFIXES else path + ".html"


def check_writable(path) -> str:
    """The report's path (:func:`report_path`) when a file can be written there; else an
    OSError whose message names the path and the reason."""
    given = os.fspath(path)
    path = report_path(given)
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(given) or os.path.isdir(path) or given.endswith(os.sep):
        raise IsADirectoryError(f"cannot write the report {given}: it is a directory")
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"cannot write the report {path}: no folder {folder}")
    if not os.access(folder, os.W_OK | os.X_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise PermissionError(f"cannot write the report {path}: permission denied")
    return path


def write(result, path, title: Optional[str] = None) -> str:
    """Render ``result``'s report (:func:`jetcore.report.views.page_html`) and write it to
    ``path`` (``.html`` added when missing); returns the path written."""
    from jetcore.report.views import page_html

    path = check_writable(path)
    html = page_html(result, title)
    # Beside the target (a rename does not cross file systems); opened as open() opens any file,
    # so the report gets the permissions of the user's umask.
    tmp = os.path.join(os.path.dirname(os.path.abspath(path)), f".{os.path.basename(path)}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp, "x", encoding="utf-8") as handle:
            handle.write(html)
        os.replace(tmp, path)
    except BaseException as err:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if isinstance(err, OSError):
            raise OSError(f"cannot write the report {path}: {err.strerror or err}") from None
        raise
    return path
