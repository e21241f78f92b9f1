"""A diagnosis and an improvement as plain text (what ``jetcore diagnose`` / ``jetcore improve``
and the demo print, and ``.summary()`` returns), from their JSON forms
(:meth:`jetcore.diagnose.Diagnosis.to_dict`, :meth:`jetcore.diagnose.Improvement.to_dict`).

Every size carries its unit; a chi^2/dof is printed with 3 significant digits, as in the
verdict's message, and says its degrees of freedom (n minus the parameters fitted)."""

from __future__ import annotations

from typing import Optional

from jetcore.fit.text import fmt, with_unit

__all__ = ["diagnosis_text", "improvement_text", "rms_text", "chi2_text", "sizes_text"]


def _fmt(v, digits: int = 3) -> str:
    return "n/a" if v is None else f"{v:.{digits}g}"


def _adequacy(b: dict) -> str:
    if b["adequate"] is None:
        return "noise unknown: adequacy cannot be judged"
    return "consistent with the noise" if b["adequate"] else "misfit beyond the noise"


def rms_text(o: dict) -> str:
    """The RMS of a fit's JSON with its unit, or per quantity when the units differ."""
    if o.get("rms_unit") is not None or not o.get("rms_by_quantity"):
        return with_unit(o["rms"], o.get("rms_unit"))
    return ", ".join(f"{q} {with_unit(v['rms'], v['unit'])}" for q, v in o["rms_by_quantity"].items())


def chi2_text(o: dict) -> str:
    """chi2/dof with its dof ("5.8 (dof 92)")."""
    return f"{_fmt(o.get('chi2_per_dof'))} (dof {o['dof']})" if o.get("dof") is not None else _fmt(o.get("chi2_per_dof"))


def sizes_text(params: dict, units: dict, stderr: Optional[dict] = None, flags: Optional[dict] = None) -> str:
    """'name = value [+- stderr] unit', '(!)' after a parameter the data do not identify."""
    parts = []
    for k, v in params.items():
        text = f"{k} = {fmt(v)}"
        if stderr and stderr.get(k) is not None:
            text += f" +- {fmt(stderr[k], 2)}"
        unit = units.get(k)
        parts.append(text + ("" if unit in (None, "", "1", "-") else f" {unit}") + (" (!)" if flags and k in flags else ""))
    return ", ".join(parts)


def diagnosis_text(out: dict, top: Optional[int] = None) -> str:
    """The base fit, where it fails, the candidates best first (``top`` of them), the verdict."""
    b, v = out["baseline"], out["verdict"]
    lines = [b["noise"]["description"],
             f"base fit: RMS {rms_text(b)}, chi2/dof {chi2_text(b)}, p = {_fmt(b['p_value'])}: {_adequacy(b)}"]
    lines += [f"  not identified by these data: {name} ({why})" for name, why in b.get("unidentifiable", {}).items()]
    lines += [f"  where it fails: {r['description']}" for r in b["regions"][:6]]
    ranking = out["ranking"] if top is None else out["ranking"][:top]
    if ranking:
        lines.append("candidates, best first (each refitted with the base set; dAIC against the base fit; "
                     "dof = n - parameters fitted):")
        width = max(len(r["candidate"]) for r in ranking)
        for r in ranking:
            f = r["refit"]
            lines.append(f"  {r['candidate']:<{width}}  dAIC {f['delta_aic']:8.1f}  chi2/dof "
                         f"{_fmt(f['chi2_per_dof']):>6}  LR p {_fmt(f['lr_p_value'], 2):>7}  "
                         f"{sizes_text(f['params'], f.get('units', {}))}")
    lines.append(f"verdict: {v['message']}")
    for c in v.get("parameter_changes") or []:
        lines.append(f"  parameter change: {c['name']} {with_unit(c.get('default'), c.get('unit'))} -> "
                     f"{with_unit(c.get('fitted'), c.get('unit'))} +- {with_unit(c.get('stderr'), c.get('unit'), 2)}")
    exp = v.get("discriminating_experiment")
    if exp:
        lines.append(f"  to tell them apart: {exp['description']} "
                     f"({exp['separation_sigma']:.1f} sigma of {with_unit(exp['std'], exp['unit'], 3)})")
    return "\n".join(lines)


def improvement_text(o: dict) -> str:
    """The fitted sizes, the error before and after (overall and per region), the verdict."""
    b, f = o["before"], o["after"]
    units = o.get("units", {})
    lines = [f"adding {o['effect']}: {sizes_text(o['params'], units, o['stderr'], o.get('unidentifiable'))}"]
    lines += [f"  not identified by these data: {name} ({why})" for name, why in o.get("unidentifiable", {}).items()]
    unit = o.get("rms_unit")
    lines.append(f"  chi2/dof {chi2_text(b)} -> {chi2_text(f)}, RMS {with_unit(b['rms'], unit)} -> "
                 f"{with_unit(f['rms'], unit)}")
    lines.append("  per region (RMS before -> after):")
    for mb, ma in zip(o["metrics_before"], o["metrics_after"]):
        lines.append(f"    {mb['label']:<60} {with_unit(mb['rms'], mb.get('unit'))} -> {with_unit(ma['rms'], ma.get('unit'))}")
    lines.append("  consistent with noise after: " + {True: "yes", False: "no", None: "noise unknown"}[f["adequate"]])
    return "\n".join(lines)
