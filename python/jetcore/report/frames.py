"""DataFrames of a result's JSON form (``to_dict()``): the numbers behind ``.to_frame()`` and the
report's tables (:mod:`jetcore.report.views` formats these frames, so a table in a report and
its DataFrame cannot disagree).

:data:`TABLES` maps a result kind ("comparison", "calibration", "diagnosis", "improvement",
"tolerance") to
its tables by name; the first is the default of ``to_frame()``.
"""

from __future__ import annotations

import math
from typing import Mapping, Optional, Sequence

import pandas as pd

__all__ = ["parameters", "regions", "before_after", "failing", "ranking", "metrics", "tolerance_outputs",
           "tolerance_parameters", "tolerance_sobol", "TABLES", "frame"]

#: The metric columns of a region or an overall fit, in the order tables show them.
METRIC_COLUMNS = ("n", "unit", "rms", "mae", "max_abs", "bias", "r2", "chi2_per_dof")


def _relative(se: Optional[float], value: float) -> float:
    if se is None:
        return math.inf
    return se / abs(value) if value else math.inf


def parameters(params: Mapping[str, float], stderr: Mapping[str, Optional[float]], units: Mapping[str, str],
               flags: Mapping[str, str], initial: Optional[Mapping[str, float]] = None) -> pd.DataFrame:
    """One row per fitted parameter: value, stderr (inf: not identifiable), unit,
    relative_stderr, identified, reason (why not), and ``initial`` when given."""
    rows = []
    for name, value in params.items():
        se = stderr.get(name)
        row = {"parameter": name, "value": value, "stderr": math.inf if se is None else se,
               "unit": units.get(name, ""), "relative_stderr": _relative(se, value),
               "identified": name not in flags, "reason": flags.get(name, "")}
        if initial is not None:
            row["initial"] = initial.get(name, math.nan)
        rows.append(row)
    return pd.DataFrame(rows).set_index("parameter") if rows else pd.DataFrame()


def regions(entries: Sequence[Mapping]) -> pd.DataFrame:
    """The error metrics per region (``label`` as the index; chi2_per_dof with dof = n)."""
    return pd.DataFrame([{"region": e["label"], "group": e["group"], **{k: e.get(k) for k in METRIC_COLUMNS}}
                         for e in entries]).set_index("region")


def before_after(before: Sequence[Mapping], after: Sequence[Mapping]) -> pd.DataFrame:
    """RMS and chi2/n of each region before and after, and the RMS ratio after / before."""
    by_label = {e["label"]: e for e in after}
    rows = []
    for b in before:
        a = by_label.get(b["label"], {})
        rows.append({"region": b["label"], "n": b["n"], "unit": b.get("unit"), "rms_before": b["rms"],
                     "rms_after": a.get("rms"), "chi2_per_dof_before": b.get("chi2_per_dof"),
                     "chi2_per_dof_after": a.get("chi2_per_dof"),
                     "rms_ratio": a["rms"] / b["rms"] if a.get("rms") is not None and b["rms"] else math.nan})
    return pd.DataFrame(rows).set_index("region")


def failing(entries: Sequence[Mapping]) -> pd.DataFrame:
    """Where a fit departs from the data beyond the noise: one row per run of residuals of one
    sign (:func:`jetcore.diagnose.regions.region_dicts`)."""
    cols = ("group", "range", "from", "to", "points", "sign", "max_abs_residual", "unit", "description")
    return pd.DataFrame([{k: e.get(k) for k in cols} for e in entries], columns=list(cols))


def ranking(entries: Sequence[Mapping]) -> pd.DataFrame:
    """The candidates, best first: their refit (dAIC against the base fit, chi2/dof, LR p) and
    screen, and the fitted sizes as "name = value unit" text."""
    rows = []
    for r in entries:
        f = r["refit"]
        rows.append({"candidate": r["candidate"], "kind": r["kind"], "delta_aic": f["delta_aic"],
                     "chi2_per_dof": f["chi2_per_dof"], "rms": f["rms"], "lr_p_value": f["lr_p_value"],
                     "score_p_value": r["p_value"], "screen_chi2_drop": r["screen_chi2_drop"],
                     "adequate": f["adequate"], "explained_share": f["explained_share"],
                     "params": dict(f["params"]), "stderr": dict(f["stderr"]), "units": dict(f.get("units", {})),
                     "description": r["description"]})
    return pd.DataFrame(rows).set_index("candidate") if rows else pd.DataFrame()


def metrics(named: Mapping[str, Optional[Mapping]]) -> pd.DataFrame:
    """One row per named fit statistics dict (None entries left out)."""
    keys = ("n", "dof", "unit", "rms", "mae", "max_abs", "r2", "chi2", "chi2_per_dof", "p_value", "adequate")
    rows = [{"fit": name, **{k: m.get(k) for k in keys if k in m}} for name, m in named.items() if m is not None]
    return pd.DataFrame(rows).set_index("fit")


def _diagnosis_metrics(o: dict) -> pd.DataFrame:
    b = o["baseline"]
    return metrics({"base fit": {**b, "unit": b.get("rms_unit")}})


def _improvement_metrics(o: dict) -> pd.DataFrame:
    unit = o.get("rms_unit")
    return metrics({"before": {**o["before"], "unit": unit}, f"with {o['effect']}": {**o["after"], "unit": unit}})


def _axis(o: dict) -> tuple:
    from jetcore.tolerance.outputs import axis_key

    key = axis_key(o)
    return key, list(o[key])


def tolerance_outputs(o: dict) -> pd.DataFrame:
    """One row per output of a tolerance study (a pulse length of the chart, or a jet output):
    unit, nominal, mean, std, min, max, its quantiles q0.01 ... q0.99, n_valid."""
    from jetcore.tolerance.outputs import output_unit

    key, axis = _axis(o)
    units = [output_unit(o["quantity"])] * len(axis) if key == "injection_time_ms" else [output_unit(q) for q in axis]
    cols = {"unit": units, "nominal": o["nominal"], "mean": o["mean"], "std": o["std"], "min": o["min"],
            "max": o["max"]}
    cols |= {f"q{level}": values for level, values in o["quantiles"].items()}
    cols["n_valid"] = o["n_valid"]
    return pd.DataFrame(cols, index=pd.Index(axis, name=key)).astype({k: float for k in cols
                                                                       if k not in ("unit", "n_valid")})


def tolerance_parameters(o: dict) -> pd.DataFrame:
    """One row per varied parameter: nominal, low, high, unit, spread (relative)."""
    from jetcore.models import registry

    kind = registry.kind(o["model"])
    rows = [{"parameter": n, "nominal": p["nominal"], "low": p["low"], "high": p["high"],
             "unit": kind.parameter(n).unit, "spread": p.get("spread")} for n, p in o["parameters"].items()]
    return pd.DataFrame(rows, columns=["parameter", "nominal", "low", "high", "unit", "spread"]).set_index("parameter")


def tolerance_sobol(o: dict) -> pd.DataFrame:
    """One row per (parameter, output) of a Sobol study: first, first_conf, total, total_conf
    (no rows for a plain Monte Carlo study)."""
    key, axis = _axis(o)
    sobol = o.get("sobol") or {}
    rows = [{"parameter": n, key: x, "first": sobol["first"][n][k], "first_conf": sobol["first_conf"][n][k],
             "total": sobol["total"][n][k], "total_conf": sobol["total_conf"][n][k]}
            for n in sobol.get("first", {}) for k, x in enumerate(axis)]
    columns = ["parameter", key, "first", "first_conf", "total", "total_conf"]
    return pd.DataFrame(rows, columns=columns).set_index(["parameter", key]).astype(float)


TABLES = {
    "comparison": {
        "regions": lambda o: regions(o["regions"]),
        "metrics": lambda o: metrics({"model": o["metrics"]}),
    },
    "calibration": {
        "parameters": lambda o: parameters(o["params"], o["stderr"], o["units"], o["unidentifiable"], o["initial"]),
        "regions": lambda o: before_after(o["regions_before"], o["regions_after"]),
        "metrics": lambda o: metrics({"before": o["metrics_before"], "after": o["metrics_after"],
                                      "validation, before": o["validation_before"], "validation": o["validation"]}),
    },
    "diagnosis": {
        "ranking": lambda o: ranking(o["ranking"]),
        "regions": lambda o: failing(o["baseline"]["regions"]),
        "parameters": lambda o: parameters(o["baseline"]["params"], o["baseline"]["stderr"], o["baseline"]["units"],
                                           o["baseline"]["unidentifiable"]),
        "metrics": _diagnosis_metrics,
    },
    "improvement": {
        "regions": lambda o: before_after(o["metrics_before"], o["metrics_after"]),
        "parameters": lambda o: parameters(o["params"], o["stderr"], o["units"], o["unidentifiable"]),
        "metrics": _improvement_metrics,
    },
    "tolerance": {"outputs": tolerance_outputs, "parameters": tolerance_parameters, "sobol": tolerance_sobol},
}


def frame(kind: str, o: dict, table: Optional[str] = None) -> pd.DataFrame:
    """Table ``table`` (default: the kind's first) of the JSON form ``o`` of a ``kind`` result."""
    tables = TABLES[kind]
    name = next(iter(tables)) if table is None else table
    if name not in tables:
        raise ValueError(f"to_frame({name!r}): a {kind} has the tables {', '.join(map(repr, tables))}")
    return tables[name](o)
