"""HTML from view data, through the package's jinja2 templates (``templates/``): a whole
self-contained page (:func:`page`: CSS inline, figures as data URIs, no script, no network)
and a fragment for a notebook cell (:func:`fragment`). A view is plain data:

- a *section*: ``{"id", "title", "paragraphs": [str], "tables": [table], "figures": [figure]}``;
- a *table*: ``{"caption", "columns": [str], "rows": [[cell]], "numeric": [bool], "prose": [bool]}``
  (numeric columns right-aligned on one line, prose columns wrapped no narrower than a phrase), a cell a
  string or ``{"text", "flag": reason}`` (flagged: drawn marked, the reason as its tooltip);
- a *figure*: ``{"src": data URI, "alt", "caption"}``;
- a *verdict*: ``{"title", "text", "tone"}`` with tone "ok", "found", "ambiguous", "fail" or "info".

This module imports nothing of jetcore, so that every layer (the models' ``_repr_html_``
included) can render without an import cycle.
"""

from __future__ import annotations

import os
from typing import Optional, Sequence

__all__ = ["page", "fragment", "TEMPLATES"]

#: Where the templates are (package data, shipped in the wheel like jetcore/data/bundled).
TEMPLATES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "templates")
_ENV = None


def _env():
    global _ENV
    if _ENV is None:
        import jinja2

        _ENV = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True,
                                  trim_blocks=True, lstrip_blocks=True, undefined=jinja2.StrictUndefined)
    return _ENV


def _flagged(sections: Sequence[dict]) -> bool:
    """Whether a table cell carries a flag (the footer then says what a flag means)."""
    return any(isinstance(cell, dict) and cell.get("flag") for s in sections for t in s["tables"]
               for row in t["rows"] for cell in row)


def page(title: str, verdict: Optional[dict], sections: Sequence[dict], meta: Sequence[str] = ()) -> str:
    """A whole HTML page (``report.html.j2``)."""
    return _env().get_template("report.html.j2").render(title=title, verdict=verdict, sections=list(sections),
                                                         meta=list(meta), flagged=_flagged(sections))


def fragment(title: str, verdict: Optional[dict], sections: Sequence[dict], meta: Sequence[str] = ()) -> str:
    """An HTML fragment for a notebook cell (``fragment.html.j2``: the same sections, CSS scoped
    to the fragment)."""
    return _env().get_template("fragment.html.j2").render(title=title, verdict=verdict, sections=list(sections),
                                                           meta=list(meta))
