"""The text view of a tolerance study (what ``jetcore tolerance`` prints): per output the
nominal value, mean, std and quantiles, and the Sobol' indices of every parameter."""

from __future__ import annotations

from typing import Any, Dict

from jetcore.fit.text import fmt
from jetcore.tolerance.outputs import axis_key as axis_key_of

__all__ = ["tolerance_text"]


def tolerance_text(o: Dict[str, Any]) -> str:
    """The text view of a study's report: per output nominal, mean, std and quantiles, and the
    Sobol' indices of every parameter."""
    axis_key = axis_key_of(o)
    spreads = ", ".join(f"{n} {p['low']:.4g}..{p['high']:.4g}" for n, p in o["parameters"].items())
    lines = [f"Tolerance study of the {o['model']} ({o['method']}): {o['n_samples']} runs in {o['seconds']:.2f} s on "
             f"{o['scheduler']}, {o['n_chunks']} chunks of {o['chunk']}; seed {o['seed']}",
             f"  varied (uniform): {spreads}",
             f"  {axis_key:>22} {'nominal':>10} {'mean':>10} {'std':>10} " +
             " ".join(f"{'q' + k:>10}" for k in o["quantiles"])]
    for k, x in enumerate(o[axis_key]):
        label = f"{x:g}" if isinstance(x, float) else str(x)
        lines.append(f"  {label:>22} {fmt(o['nominal'][k]):>10} {fmt(o['mean'][k]):>10} {fmt(o['std'][k]):>10} " +
                     " ".join(f"{fmt(q[k]):>10}" for q in o["quantiles"].values()))
    sobol = o.get("sobol")
    if sobol:
        lines.append(f"  Sobol' indices (first / total) per {axis_key}:")
        for name in sobol["first"]:
            pairs = [f"{fmt(a, 2)}/{fmt(b, 2)}" for a, b in zip(sobol["first"][name], sobol["total"][name])]
            lines.append(f"  {name:>22} " + " ".join(f"{p:>10}" for p in pairs))
    notes = []
    if o["failed_samples"]:
        notes.append(f"{o['failed_samples']} runs failed and are left out ({'; '.join(o['sample_errors'])})")
    if o["retried_chunks"]:
        notes.append(f"chunks {', '.join(map(str, o['retried_chunks']))} failed once and ran on their retry")
    lines += [f"note: {n}" for n in notes]
    lines.append(f"quantiles within a relative {o['quantile_rel_resolution']:.2g} of the exact order statistics")
    return "\n".join(lines)
