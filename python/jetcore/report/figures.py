"""Figures for a report: a matplotlib figure as an SVG data URI, so the page holds it (no file
beside it, nothing fetched). The SVG keeps its text as paths (matplotlib's default), so it draws
the same without the fonts of the machine that wrote it."""

from __future__ import annotations

import base64
import io
from typing import Optional

__all__ = ["svg_uri", "figure"]


def svg_uri(fig) -> str:
    """``data:image/svg+xml;base64,...`` of ``fig``."""
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", metadata={"Date": None}, bbox_inches="tight")  # no date: a report says what, not when
    return "data:image/svg+xml;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def figure(fig, alt: str, caption: Optional[str] = None) -> dict:
    """A figure entry of a view (:mod:`jetcore.report.render`)."""
    return {"src": svg_uri(fig), "alt": alt, "caption": caption or ""}
