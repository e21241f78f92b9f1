"""Figures of a model against measurements: a comparison (measured values with their std band,
the model, residuals below), the panels of a diagnosis (where the base model fails, shaded), and
before / after adding an effect."""

from __future__ import annotations

from typing import Mapping, Optional, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from jetcore.data.schema import units as quantity_units
from jetcore.viz.canvas import new_grid, save

__all__ = ["comparison_figure", "fit_panels_figure", "diagnosis_figure", "improvement_figure"]


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def comparison_figure(sections: Sequence, path: Optional[str] = None) -> Figure:
    """One figure of several comparisons: ``sections`` = [(title, Comparison, baseline or None)].
    Each quantity of each comparison is a column: measured values with their std band and the
    model (the baseline model dashed) on top, residuals (model - measured) with the std band
    below. A chart (scalar quantity) is drawn against injection time, one series per pressure;
    a trace against time, one series per experiment."""
    columns = []
    for title, comp, base in sections:
        for quantity in pd.unique(comp.frame["quantity"]):
            columns.append((title, comp, base, quantity))
    fig, axes = new_grid(2, len(columns), (5.8 * len(columns), 6.4), gridspec_kw={"height_ratios": [3, 1.3]},
                         sharex="col")
    units = quantity_units()
    colors = [f"C{k}" for k in range(10)]
    for k, (title, comp, base, quantity) in enumerate(columns):
        top, bottom = axes[0, k], axes[1, k]
        rows = comp.frame[comp.frame["quantity"] == quantity]
        base_rows = None if base is None else base.frame[base.frame["quantity"] == quantity]
        scalar = rows["time_ms"].isna().all()
        xcol = "injection_time_ms" if scalar and "injection_time_ms" in rows else "time_ms"
        key = "pressure_bar" if scalar and "pressure_bar" in rows else "experiment"
        groups = list(rows.groupby(key, sort=True))
        for g, (value, group) in enumerate(groups):
            color = colors[g % len(colors)]
            order = np.argsort(group[xcol].to_numpy(dtype=float), kind="stable")
            x = group[xcol].to_numpy(dtype=float)[order]
            y = group["value"].to_numpy(dtype=float)[order]
            s = group["std"].to_numpy(dtype=float)[order]
            p = group["predicted"].to_numpy(dtype=float)[order]
            name = _series_label(key, value, group) if g < 10 else None
            top.plot(x, y, ".", ms=3.5, color=color, label=None if name is None else f"measured {name}")
            if np.all(np.isfinite(s)):
                top.fill_between(x, y - s, y + s, color=color, alpha=0.2, lw=0)
                bottom.fill_between(x, -s, s, color=color, alpha=0.15, lw=0)
            top.plot(x, p, "-", lw=1.3, color=color, label=None if name is None else f"model {name}")
            bottom.plot(x, p - y, ".-", ms=3, lw=0.6, color=color)
            if base_rows is not None:
                b = base_rows[base_rows[key] == value]
                bo = np.argsort(b[xcol].to_numpy(dtype=float), kind="stable")
                top.plot(b[xcol].to_numpy(dtype=float)[bo], b["predicted"].to_numpy(dtype=float)[bo], "--",
                         lw=0.9, color=color, alpha=0.7, label=None if name is None else f"before fit {name}")
        unit = units[quantity]
        single = comp.frame["quantity"].nunique() == 1
        m = comp.metrics if single else comp.by_quantity.get(quantity, {})
        stats = f"RMS {m.get('rms', float('nan')):.3g} {unit}"
        if m.get("r2") is not None:
            stats += f", R² {m['r2']:.4f}"
        if m.get("chi2_per_dof") is not None:
            stats += f", χ²/dof {m['chi2_per_dof']:.3g}"
        head = f"{title}: " if title else ""
        top.set_title(f"{head}{quantity} ({comp.data.source})\n{stats}", fontsize=9)
        top.set_ylabel(f"{quantity} [{unit}]")
        top.legend(fontsize=7, ncol=2 if len(groups) > 3 else 1)
        top.grid(alpha=0.3)
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_ylabel(f"model - measured [{unit}]")
        bottom.set_xlabel("injection time [ms]" if xcol == "injection_time_ms" else "time [ms]")
        bottom.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, path, dpi=110)
    return fig


def _series_label(key: str, value, group: pd.DataFrame) -> str:
    if key == "pressure_bar":
        return f"{value:g} bar"
    if "pressure_bar" in group and "injection_time_ms" in group:  # a gas trace: say which shot
        return f"{value} ({group['pressure_bar'].iat[0]:g} bar, {group['injection_time_ms'].iat[0]:g} ms)"
    return str(value)


def fit_panels_figure(problem, predictions: Mapping[str, np.ndarray], path: Optional[str] = None, title: str = "",
                      regions: Sequence = ()) -> Figure:
    """Measurement (with its std band) and model lines per panel (one per group of the data's
    layout), normalised residuals below, ``regions`` (where the model fails) shaded.
    ``predictions``: label -> predicted array (the order of the problem's observations)."""
    layout = problem.layout()
    groups, coords = layout.groups, layout.coords
    panels = list(dict.fromkeys(groups))[:6]
    fig, axes = new_grid(2, len(panels), (4.2 * len(panels), 6.2), gridspec_kw={"height_ratios": [3, 1.4]},
                         sharex="col")
    std = problem.std if problem.std is not None else np.zeros_like(problem.observed)
    units = quantity_units()
    colors = ["tab:red", "tab:green", "tab:purple", "tab:orange"]
    for j, g in enumerate(panels):
        sel = np.where(groups == g)[0]
        sel = sel[np.argsort(coords[sel], kind="stable")]
        x, y, s = coords[sel], problem.observed[sel], std[sel]
        ax, axr = axes[0, j], axes[1, j]
        ax.fill_between(x, y - 2 * s, y + 2 * s, color="0.8", label="measured +- 2 std")
        ax.plot(x, y, ".", color="k", ms=3, label="measured")
        for k, (label, pred) in enumerate(predictions.items()):
            ax.plot(x, pred[sel], "-", color=colors[k % 4], lw=1.2, label=label)
            r = (pred[sel] - y) / np.where(s > 0, s, 1.0)
            axr.plot(x, r, ".-", color=colors[k % 4], ms=2, lw=0.6, label=label)
        for r in regions:
            if r.group == str(g):
                for a in (ax, axr):
                    a.axvspan(r.start, r.end, color="tab:red" if r.sign > 0 else "tab:blue", alpha=0.12, lw=0)
        axr.axhspan(-2, 2, color="0.9")
        axr.axhline(0, color="k", lw=0.5)
        ax.set_title(str(g), fontsize=10)
        axr.set_xlabel(layout.axis.get(g, "time [ms]"))
        if j == 0:
            q = problem.quantity[sel[0]]
            ax.set_ylabel(f"{q} [{units.get(q, '')}]")
            axr.set_ylabel("residual / std")
            ax.legend(fontsize=7, loc="upper left")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save(fig, path, dpi=110)
    return fig


def diagnosis_figure(d, path: Optional[str] = None) -> Figure:
    """The base fit of a diagnosis with the regions where it fails shaded."""
    return fit_panels_figure(
        d.problem, {"fitted base model": d.base_fit.predicted}, path,
        title=f"where the base model fails (shaded: red = model high, blue = model low)\nchi2/dof = "
              f"{_fmt(d.baseline['chi2_per_dof'])}; verdict: {d.verdict['missing_effect'] or 'no effect named'}",
        regions=d.regions)


def improvement_figure(imp, path: Optional[str] = None) -> Figure:
    """Before and after adding the effect, side by side in each panel."""
    b = imp.diagnosis_before["chi2_per_dof"]
    a = imp.diagnosis_after["chi2_per_dof"]
    return fit_panels_figure(imp.problem, {"base model": imp.before.predicted, f"with {imp.effect}": imp.after.predicted},
                             path, title=f"adding {imp.effect}: chi2/dof {_fmt(b)} -> {_fmt(a)}")
