"""A diagnosis as plain text (what ``jetcore diagnose`` and the demo print), from its JSON form
(:meth:`jetcore.diagnose.Diagnosis.to_dict`)."""

from __future__ import annotations

from typing import Optional

__all__ = ["diagnosis_text"]


def _fmt(v, digits: int = 3) -> str:
    return "n/a" if v is None else f"{v:.{digits}g}"


def _adequacy(b: dict) -> str:
    if b["adequate"] is None:
        return "noise unknown: adequacy cannot be judged"
    return "consistent with the noise" if b["adequate"] else "misfit beyond the noise"


def diagnosis_text(out: dict, top: Optional[int] = None) -> str:
    """The base fit, where it fails, the candidates best first (``top`` of them), the verdict."""
    b, v = out["baseline"], out["verdict"]
    lines = [b["noise"]["description"],
             f"base fit: RMS {b['rms']:.4g}, chi2/dof {_fmt(b['chi2_per_dof'])}, p = {_fmt(b['p_value'])}: "
             f"{_adequacy(b)}"]
    lines += [f"  where it fails: {r['description']}" for r in b["regions"][:6]]
    ranking = out["ranking"] if top is None else out["ranking"][:top]
    if ranking:
        lines.append("candidates, best first (each refitted with the base set; dAIC against the base fit):")
        width = max(len(r["candidate"]) for r in ranking)
        for r in ranking:
            f = r["refit"]
            sizes = ", ".join(f"{k} = {val:.4g}" for k, val in f["params"].items())
            lines.append(f"  {r['candidate']:<{width}}  dAIC {f['delta_aic']:8.1f}  chi2/dof "
                         f"{_fmt(f['chi2_per_dof']):>6}  LR p {_fmt(f['lr_p_value'], 2):>7}  {sizes}")
    lines.append(f"verdict: {v['message']}")
    exp = v.get("discriminating_experiment")
    if exp:
        lines.append(f"  to tell them apart: {exp['description']} "
                     f"({exp['separation_sigma']:.1f} sigma of {exp['std']:.3g} {exp['unit']})")
    return "\n".join(lines)
