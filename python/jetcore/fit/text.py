"""Comparisons and calibrations as plain text (what ``jetcore compare`` / ``jetcore fit`` print and
``.summary()`` returns), from their JSON forms (``to_dict()``).

Every size carries its unit. A chi^2 per degree of freedom always says its dof: before a fit
(or on data nothing was fitted to) dof = n, after a fit of p parameters dof = n - p; the region
lines use dof = n for every region (their column is headed chi2/n), so before and after are on
one footing there.
"""

from __future__ import annotations

import math
from typing import Optional

__all__ = ["fmt", "with_unit", "dof_note", "metrics_line", "region_lines", "comparison_text", "calibration_text",
           "flag_lines", "STRONG_CORRELATION_NOTE"]

#: Correlations listed as "strongly correlated" in text (the identifiability flag is at 0.99).
STRONG_CORRELATION_NOTE = 0.9


def fmt(x, digits: int = 4) -> str:
    """A number in ``digits`` significant digits ('-' for None, 'inf' / 'nan')."""
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "inf" if x > 0 else "nan"
    return f"{x:.{digits}g}"


def with_unit(x, unit: Optional[str], digits: int = 4) -> str:
    """``x`` and its unit ("0.05 mm"; a dimensionless unit "1" or "" is left out)."""
    text = fmt(x, digits)
    return text if x is None or unit in (None, "", "1", "-") else f"{text} {unit}"


def dof_note(m: dict) -> str:
    """How many degrees of freedom a chi^2/dof counts: "dof = n = 100: nothing fitted" or
    "dof = n - 8 fitted = 92"."""
    n, dof = m.get("n"), m.get("dof", m.get("n"))
    if n is None or dof is None:
        return ""
    return f"dof = n = {n}: nothing fitted" if dof == n else f"dof = n - {n - dof} fitted = {dof}"


def metrics_line(m: Optional[dict]) -> str:
    if m is None:
        return "-"
    unit = m.get("unit", "")
    chi2 = "" if m.get("chi2_per_dof") is None else f", chi2/dof {fmt(m['chi2_per_dof'])} ({dof_note(m)})"
    return (f"RMS {with_unit(m['rms'], unit)}, mean |err| {with_unit(m['mae'], unit)}, max {with_unit(m['max_abs'], unit)}, "
            f"R^2 {fmt(m['r2'], 5)}{chi2}, n = {m['n']}")


def region_lines(regions: list) -> list:
    """The region table (errors in each region's unit; chi2/n: every region with dof = n)."""
    lines = [f"  {'region':<66} {'n':>5} {'unit':<4} {'RMS':>9} {'mean|err|':>9} {'max':>9} {'R^2':>8} {'chi2/n':>8}"]
    for r in regions:
        unit = "" if r.get("unit") in (None, "1") else r["unit"]
        lines.append(f"  {r['label'][:66]:<66} {r['n']:>5} {unit:<4} {fmt(r['rms']):>9} {fmt(r['mae']):>9} "
                     f"{fmt(r['max_abs']):>9} {fmt(r['r2'], 5):>8} {fmt(r['chi2_per_dof']):>8}")
    return lines


def comparison_text(o: dict) -> str:
    """A comparison (``Comparison.to_dict()``, optionally with ``params_source``)."""
    source = f"; model: {o['params_source']}" if o.get("params_source") else ""
    lines = [f"{o['source']}: {o['model']}, {o['metrics']['n']} points{source}",
             f"overall: {metrics_line(o['metrics'])}"]
    return "\n".join(lines + region_lines(o["regions"]))


def flag_lines(o: dict) -> list:
    """The identifiability flags of a fit's JSON (``unidentifiable``: name -> reason) and its
    strongly correlated pairs."""
    lines = [f"  not identified by these data: {name} ({why})" for name, why in o.get("unidentifiable", {}).items()]
    corr = o.get("correlation") or {}
    names, matrix = corr.get("names", []), corr.get("matrix", [])
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            c = matrix[i][j]
            if c is not None and abs(c) >= STRONG_CORRELATION_NOTE:
                lines.append(f"  strongly correlated: {names[i]} ~ {names[j]} ({c:+.3f})")
    return lines


def calibration_text(o: dict, out_path: Optional[str] = None) -> str:
    """A calibration (``CalibrationReport.to_dict()``)."""
    lines = [f"fit of {len(o['params'])} parameters to {o['source']} ({o['n_obs']} points), {o['method']}, "
             f"{o['n_model_calls']} model calls, {o['seconds']:.2f} s: {o['message']}",
             f"  {'parameter':<28} {'value':>12} {'stderr':>10} {'unit':<8} {'initial':>12}  flag"]
    flagged = o.get("unidentifiable", {})
    for name, value in o["params"].items():
        se = o["stderr"][name]
        lines.append(f"  {name:<28} {fmt(value, 6):>12} {fmt(se if se is not None else math.inf, 2):>10} "
                     f"{o['units'].get(name, ''):<8} {fmt(o['initial'][name], 6):>12}  {'!' if name in flagged else ''}")
    lines += flag_lines(o)
    lines.append(f"before: {metrics_line(o['metrics_before'])}")
    lines.append(f"after:  {metrics_line(o['metrics_after'])}")
    if o["validation"] is not None:
        lines.append(f"validation on {o['validation_source']}:")
        lines.append(f"  before: {metrics_line(o['validation_before'])}")
        lines.append(f"  after:  {metrics_line(o['validation'])}")
        lines += region_lines(o["validation_regions"])
    if out_path:
        lines.append(f"fitted model written to {out_path}")
    return "\n".join(lines)
