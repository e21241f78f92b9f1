"""Figures of a model against measurements: a comparison (measured values with error bars of
+- 2 std, the model, residuals below with the +- 2 std band), the panels of a diagnosis (where
the base model fails, shaded), and before / after adding an effect.

Model curves are drawn on a dense grid between the measured points (:mod:`jetcore.viz.dense`),
so sparse data do not hide their structure; a model "before" (the start of a fit, the model
without the effect) is dashed in black, on top. Axis labels are the quantities' names with
their units ("injected mass [mg]"); titles hold no file paths.
"""

from __future__ import annotations

from typing import Mapping, Optional, Sequence

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from jetcore.models import registry
from jetcore.viz.canvas import new_grid, save
from jetcore.viz.dense import dense_frame

__all__ = ["comparison_figure", "fit_panels_figure", "diagnosis_figure", "improvement_figure", "quantity_label",
           "BEFORE_STYLE"]

#: How a model "before" is drawn: dashed black, above the other lines.
BEFORE_STYLE = {"color": "k", "ls": "--", "lw": 1.1, "zorder": 6}
_COLORS = [f"C{k}" for k in range(10)]
_BAND = {"color": "0.82", "lw": 0, "zorder": 0}


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.3g}"


def quantity_label(model: str, quantity: str) -> str:
    """A quantity's axis label: its name in words and its unit ("injected mass [mg]")."""
    spec = registry.kind(model).quantities.get(quantity)
    return spec.axis_label if spec is not None and spec.label else f"{quantity.replace('_', ' ')} [{spec.unit if spec else ''}]"


def _measured(ax, x, y, s, color, label) -> None:
    """Measured points with error bars of +- 2 std (when the std is known)."""
    if np.all(np.isfinite(s)):
        ax.errorbar(x, y, yerr=2 * s, fmt=".", ms=3.5, color=color, ecolor=color, elinewidth=0.8, capsize=1.5,
                    alpha=0.85, label=label, zorder=3)
    else:
        ax.plot(x, y, ".", ms=3.5, color=color, label=label, zorder=3)


def _series(frame: pd.DataFrame, trace: bool):
    """(key, rows) per series: one per layout group, and per experiment within a trace group; the
    key is (group,) or (group, experiment)."""
    keys = ["group", "experiment"] if trace else ["group"]
    return list(frame.groupby(keys, sort=False))


def _curve(dense: Optional[pd.DataFrame], key, trace: bool, fallback_x, fallback_y):
    """The dense model curve of one series (else the model at the measured points)."""
    if dense is not None:
        sel = dense["group"] == key[0]
        if trace:
            sel &= dense["experiment"] == key[1]
        rows = dense[sel].sort_values("coord", kind="stable")
        if len(rows) > 1:
            return rows["coord"].to_numpy(dtype=float), rows["predicted"].to_numpy(dtype=float)
    return fallback_x, fallback_y


def _laid_out(comp) -> tuple:
    """The comparison's rows with the layout's ``group`` and ``coord``, its problem and axes."""
    problem = comp.problem if comp.problem is not None else registry.kind_of(comp.model).problem(comp.model, comp.data)
    layout = problem.layout()
    frame = comp.frame.copy()
    frame["group"], frame["coord"] = layout.groups, layout.coords
    return frame, problem, layout.axis


def _conditions_label(data, experiment: str) -> str:
    kind = registry.kind(data.model)
    c = data.conditions(experiment)
    shown = [(n, v) for n, v in c.items() if kind.conditions[n].default is None]
    return f"{experiment} ({', '.join(f'{v:g} {kind.conditions[n].unit}' for n, v in shown)})" if shown else experiment


def comparison_figure(sections: Sequence, path: Optional[str] = None) -> Figure:
    """One figure of several comparisons: ``sections`` = [(title, Comparison, baseline or None)].
    Each quantity of each comparison is a column: measured values with +- 2 std error bars and
    the model on a dense grid on top (the baseline model dashed black), residuals (model -
    measured) at the measured points with the +- 2 std band below. A chart (scalar quantity) is
    drawn against its condition (injection time), one series per chart; a trace against time,
    one series per experiment."""
    columns = []
    for title, comp, base in sections:
        laid = _laid_out(comp)
        dense = dense_frame(laid[1])
        base_dense = None if base is None else dense_frame(_laid_out(base)[1])
        for quantity in pd.unique(comp.frame["quantity"]):
            columns.append((title, comp, base, quantity, laid, dense, base_dense))
    fig, axes = new_grid(2, len(columns), (5.4 * len(columns), 6.6), gridspec_kw={"height_ratios": [3, 1.3]},
                         sharex="col")
    kind = registry.kind(sections[0][1].data.model)
    for k, (title, comp, base, quantity, (frame, _, axis), dense, base_dense) in enumerate(columns):
        top, bottom = axes[0, k], axes[1, k]
        rows = frame[frame["quantity"] == quantity]
        trace = kind.quantities[quantity].kind == "trace"
        unit = kind.quantities[quantity].unit
        groups = _series(rows, trace)
        for g, (key, group) in enumerate(groups):
            color = _COLORS[g % len(_COLORS)]
            order = np.argsort(group["coord"].to_numpy(dtype=float), kind="stable")
            x = group["coord"].to_numpy(dtype=float)[order]
            y = group["value"].to_numpy(dtype=float)[order]
            s = group["std"].to_numpy(dtype=float)[order]
            p = group["predicted"].to_numpy(dtype=float)[order]
            name = (_conditions_label(comp.data, key[1]) if trace else str(key[0])) if g < 10 else None
            _measured(top, x, y, s, color, None if name is None else f"measured {name}")
            top.plot(*_curve(dense, key, trace, x, p), "-", lw=1.3, color=color,
                     label=None if name is None else f"model {name}", zorder=4)
            if base is not None:
                bx, by = _curve(base_dense, key, trace, x, _base_at(base, quantity, group))
                top.plot(bx, by, **BEFORE_STYLE, label="before fit" if g == 0 else None)
            if np.all(np.isfinite(s)):
                bottom.fill_between(x, -2 * s, 2 * s, **_BAND, label="measured +- 2 std" if g == 0 else None)
            bottom.plot(x, p - y, ".-", ms=3, lw=0.6, color=color)
        single = comp.frame["quantity"].nunique() == 1
        m = comp.metrics if single else comp.by_quantity.get(quantity, {})
        stats = f"RMS {m.get('rms', float('nan')):.3g} {unit}"
        if m.get("r2") is not None:
            stats += f", R² {m['r2']:.4f}"
        if m.get("chi2_per_dof") is not None:
            stats += f", χ²/dof {m['chi2_per_dof']:.3g} (dof {m['dof']})"
        head = f"{title}: " if title else ""
        label = quantity_label(comp.data.model, quantity)
        top.set_title(f"{head}{label.split(' [')[0]}\n{stats}", fontsize=9)
        top.set_ylabel(label)
        top.legend(fontsize=7, ncol=2 if len(groups) > 3 else 1)
        top.grid(alpha=0.3)
        bottom.axhline(0.0, color="k", lw=0.6)
        bottom.set_ylabel(f"model - measured [{unit}]", fontsize=8)
        bottom.set_xlabel(axis.get(rows["group"].iat[0], "time [ms]"))
        bottom.grid(alpha=0.3)
        if bottom.get_legend_handles_labels()[0]:
            bottom.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    save(fig, path, dpi=110)
    return fig


def _base_at(base, quantity: str, group: pd.DataFrame) -> np.ndarray:
    """The baseline's predictions at ``group``'s rows (the same measured rows, in coord order)."""
    if base is None:
        return np.full(len(group), np.nan)
    b = base.frame["predicted"].to_numpy(dtype=float)[group.index.to_numpy()]
    return b[np.argsort(group["coord"].to_numpy(dtype=float), kind="stable")]


def fit_panels_figure(problem, predictions: Mapping[str, np.ndarray], path: Optional[str] = None, title: str = "",
                      regions: Sequence = (), dense: Optional[Mapping[str, Optional[pd.DataFrame]]] = None,
                      before: Optional[str] = None) -> Figure:
    """Measurement (+- 2 std error bars) and model lines per panel (one per group of the data's
    layout), normalised residuals below with the +- 2 band, ``regions`` (where the model fails)
    shaded. ``predictions``: label -> predicted array (the order of the problem's
    observations); ``dense``: label -> the model on a dense grid (:func:`dense_frame`) to draw
    instead of the predictions at the measured points; ``before``: the label drawn as a model
    "before" (dashed black, on top)."""
    layout = problem.layout()
    groups, coords = layout.groups, layout.coords
    panels = list(dict.fromkeys(groups))[:6]
    fig, axes = new_grid(2, len(panels), (4.2 * len(panels), 6.4), gridspec_kw={"height_ratios": [3, 1.4]},
                         sharex="col")
    std = problem.std if problem.std is not None else np.full_like(problem.observed, np.nan)
    colors = ["tab:red", "tab:green", "tab:purple", "tab:orange"]
    model = problem.data.model
    trace_kind = registry.kind(model).quantities
    experiment = problem.frame["experiment"].to_numpy()[problem.rows]
    for j, g in enumerate(panels):
        sel = np.where(groups == g)[0]
        sel = sel[np.argsort(coords[sel], kind="stable")]
        x, y, s = coords[sel], problem.observed[sel], std[sel]
        ax, axr = axes[0, j], axes[1, j]
        _measured(ax, x, y, s, "tab:blue", "measured +- 2 std" if np.all(np.isfinite(s)) else "measured")
        trace = trace_kind[problem.quantity[sel[0]]].kind == "trace"
        for k, (label, pred) in enumerate(predictions.items()):
            style = dict(BEFORE_STYLE) if label == before else {"color": colors[k % 4], "lw": 1.3, "zorder": 4}
            d = None if dense is None else dense.get(label)
            for exp in (dict.fromkeys(experiment[sel]) if trace else [None]):
                part = sel if exp is None else sel[experiment[sel] == exp]
                key = (str(g), exp)
                ax.plot(*_curve(d, key, trace, coords[part], pred[part]), label=label if exp in (None, experiment[sel][0])
                        else None, **style)
            r = (pred[sel] - y) / np.where(s > 0, s, 1.0)
            axr.plot(x, r, ".-", color=style["color"], ms=2, lw=0.6)
        for r in regions:
            if r.group == str(g):
                for a in (ax, axr):
                    a.axvspan(r.start, r.end, color="tab:red" if r.sign > 0 else "tab:blue", alpha=0.12, lw=0)
        axr.axhspan(-2, 2, color="0.9", zorder=0)
        axr.axhline(0, color="k", lw=0.5)
        ax.set_title(str(g), fontsize=10)
        axr.set_xlabel(layout.axis.get(g, "time [ms]"))
        ax.set_ylabel(quantity_label(model, problem.quantity[sel[0]]))
        if j == 0:
            axr.set_ylabel("residual / std")
            ax.legend(fontsize=7, loc="upper left")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save(fig, path, dpi=110)
    return fig


def diagnosis_figure(d, path: Optional[str] = None) -> Figure:
    """The base fit of a diagnosis with the regions where it fails shaded."""
    label = "fitted base model"
    return fit_panels_figure(
        d.problem, {label: d.base_fit.predicted}, path,
        title=f"where the base model fails (shaded: red = model high, blue = model low)\nchi2/dof = "
              f"{_fmt(d.baseline['chi2_per_dof'])}; verdict: {d.verdict['missing_effect'] or 'no effect named'}",
        regions=d.regions, dense={label: dense_frame(d.problem)})


def improvement_figure(imp, path: Optional[str] = None) -> Figure:
    """Before and after adding the effect, in each panel (before dashed)."""
    b = imp.diagnosis_before["chi2_per_dof"]
    a = imp.diagnosis_after["chi2_per_dof"]
    labels = ("base model", f"with {imp.effect}")
    dense = {labels[1]: dense_frame(imp.problem, imp.after.names, imp.after.values)}
    if imp.problem_before is not None:
        dense[labels[0]] = dense_frame(imp.problem_before, imp.before.names, imp.before.values)
    return fit_panels_figure(imp.problem, {labels[0]: imp.before.predicted, labels[1]: imp.after.predicted},
                             path, title=f"adding {imp.effect}: chi2/dof {_fmt(b)} -> {_fmt(a)}", dense=dense,
                             before=labels[0])
