"""Reports and notebook views of a result (a comparison, a fit, a diagnosis, an improvement):
:func:`write` (one self-contained HTML file: figures inline as SVG, no network, readable on a
narrow screen), and the ``summary()``, ``to_frame()`` and ``_repr_html_()`` every result has
(:mod:`.reader`). The layers: :mod:`.frames` (the numbers as DataFrames), :mod:`.views` (the
view of each kind of result), :mod:`.render` (HTML through the jinja2 templates), :mod:`.figures`
(a figure as an SVG data URI), :mod:`.file` (writing, all or nothing)."""

from __future__ import annotations

from typing import Optional

__all__ = ["write", "html"]


def write(result, path, title: Optional[str] = None) -> str:
    """Write ``result``'s HTML report to ``path`` (``.html`` added when missing); returns the
    path. ``result``: what ``compare``, ``calibrate_model``, ``diagnose`` or ``add_effect``
    returned."""
    from jetcore.report.file import write as write_file

    return write_file(result, path, title)


def html(result, title: Optional[str] = None) -> str:
    """``result``'s report as one HTML string (what :func:`write` writes)."""
    from jetcore.report.views import page_html

    return page_html(result, title)
