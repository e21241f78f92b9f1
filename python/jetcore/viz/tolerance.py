"""The figure of a tolerance study (:func:`jetcore.tolerance.tolerance_study`'s report): the band
of the outputs (quantiles 1-99 % and 5-95 %, the median, the nominal design) and, for a Sobol
study, the first-order (solid) and total (dashed) indices of every parameter per output.

An output axis of numbers (injection times) is drawn as curves over it; an axis of named
quantities (each in its own unit) as the deviation from the nominal design in percent.
"""

from __future__ import annotations

from typing import Mapping, Optional

import numpy as np
from matplotlib.figure import Figure

from jetcore.tolerance.outputs import axis_key as axis_key_of
from jetcore.tolerance.outputs import output_label
from jetcore.viz.canvas import new_figure, save

__all__ = ["tolerance_figure", "AXIS_LABELS"]

#: The x label of a numeric output axis (an axis of named quantities has none).
AXIS_LABELS = {"injection_time_ms": "injection time [ms]", "quantity": None}


def _column(values) -> np.ndarray:
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def tolerance_figure(report: Mapping, path: Optional[str] = None, title: Optional[str] = None) -> Figure:
    """Band and (for a Sobol study) indices of ``report``; written to ``path`` when given."""
    axis_key = axis_key_of(report)
    axis = report[axis_key]
    sobol = report.get("sobol")
    fig, axes = new_figure(2 if sobol else 1, height_per_row=3.4, sharex=True)
    q = {k: _column(v) for k, v in report["quantiles"].items()}
    nominal, median = _column(report["nominal"]), q["0.5"]
    numeric = AXIS_LABELS[axis_key] is not None
    if numeric:
        x = np.asarray(axis, dtype=float)
        ax = axes[0]
        ax.fill_between(x, q["0.01"], q["0.99"], color="C0", alpha=0.18, lw=0, label="1-99 %")
        ax.fill_between(x, q["0.05"], q["0.95"], color="C0", alpha=0.35, lw=0, label="5-95 %")
        ax.plot(x, median, "-", color="C0", lw=1.2, label="median")
        ax.plot(x, nominal, ":", color="k", lw=1, label="nominal")
        ax.set_ylabel(output_label(report["quantity"]))
    else:
        x = np.arange(len(axis))
        ax = axes[0]
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = {k: 100 * (v / nominal - 1) for k, v in q.items()}
        ax.vlines(x, rel["0.01"], rel["0.99"], color="C0", lw=3, alpha=0.4, label="1-99 %")
        ax.vlines(x, rel["0.05"], rel["0.95"], color="C0", lw=7, alpha=0.7, label="5-95 %")
        ax.plot(x, rel["0.5"], "o", color="C0", label="median")
        ax.axhline(0.0, color="k", ls=":", lw=1, label="nominal")
        ax.set_ylabel("deviation from nominal [%]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title or f"Tolerance study: {report['n_samples']} runs ({report['method']})")
    if sobol:
        ax = axes[1]
        names = list(sobol["first"])
        for k, name in enumerate(names):
            first, total = _column(sobol["first"][name]), _column(sobol["total"][name])
            if numeric:
                ax.plot(x, first, "-", color=f"C{k}", lw=1.4, label=f"{name} first")
                ax.plot(x, total, "--", color=f"C{k}", lw=1, label=f"{name} total")
            else:
                width = 0.8 / len(names)
                ax.bar(x + (k - (len(names) - 1) / 2) * width, total, width, color=f"C{k}", alpha=0.35)
                ax.bar(x + (k - (len(names) - 1) / 2) * width, first, width, color=f"C{k}", label=name)
        ax.set_ylabel("Sobol index")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best", ncol=2)
        ax.set_title("first order (solid) and total (dashed / light)" if numeric else "first order (dark), total (light)",
                     fontsize=9)
    last = axes[-1]
    if numeric:
        last.set_xlabel(AXIS_LABELS[axis_key])
    else:
        last.set_xticks(x)
        last.set_xticklabels([output_label(a) for a in axis], fontsize=8)
    fig.tight_layout()
    save(fig, path)
    return fig
