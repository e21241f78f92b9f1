"""A figure on the Agg canvas (no pyplot, no backend switch) and writing it to a file."""

from __future__ import annotations

import os
from typing import Optional

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

__all__ = ["DPI", "new_figure", "new_grid", "save"]

DPI = 120


def new_figure(n_rows: int = 1, height_per_row: float = 3.0, width: float = 7.5, sharex: bool = True):
    """A figure with ``n_rows`` stacked axes on the Agg canvas: (fig, list of axes)."""
    fig = Figure(figsize=(width, max(2.5, height_per_row * n_rows)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(n_rows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, list(axes)


def new_grid(n_rows: int, n_cols: int, figsize, **subplots):
    """A figure with an ``n_rows`` x ``n_cols`` grid of axes on the Agg canvas: (fig, 2-D array)."""
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(n_rows, n_cols, squeeze=False, **subplots)


def save(fig: Figure, path: Optional[str], dpi: int = DPI) -> Optional[str]:
    """Write ``fig`` to ``path`` (its format from the suffix, PNG by default; the directory must
    exist); returns the path (None: not saved)."""
    if path is None:
        return None
    path = os.fspath(path)
    ext = os.path.splitext(path)[1].lower().lstrip(".")
    fig.savefig(path, dpi=dpi, format=ext if ext in ("png", "svg", "pdf") else "png")
    return path
