"""A result as a view for a reader (:mod:`jetcore.report.render`): the verdict in words, where the
model fails, the ranking, before / after per region, the fitted parameters with units,
uncertainties and identifiability flags, the experiment that would settle an ambiguous
diagnosis, and the figure (inline SVG). One builder per result kind (``REPORT_KIND`` of
:class:`jetcore.report.reader.ReaderViews`); the tables are :mod:`jetcore.report.frames`
formatted, so a report and ``to_frame()`` agree.

This module reads results by their attributes and ``to_dict()``, never by importing their
classes (those import this module's entry points: an import cycle).
"""

from __future__ import annotations

import math
import os
from typing import Callable, Optional, Sequence

from jetcore.diagnose.statistics import ALPHA, chi2_test
from jetcore.diagnose.text import chi2_text, diagnosis_text, improvement_text, rms_text
from jetcore.fit.text import (STRONG_CORRELATION_NOTE, calibration_text, comparison_text, dof_note, flag_lines, fmt,
                              with_unit)
from jetcore.report import frames
from jetcore.report.render import fragment, page
from jetcore.tolerance.text import tolerance_text

__all__ = ["view", "page_html", "notebook_html", "text_of", "TEXT", "BUILDERS"]

#: The text view of each kind (what the CLI prints), from the JSON form.
TEXT = {"comparison": comparison_text, "calibration": calibration_text, "diagnosis": diagnosis_text,
        "improvement": improvement_text, "tolerance": tolerance_text}


def text_of(result) -> str:
    return TEXT[result.REPORT_KIND](result.to_dict())


# --- pieces ----------------------------------------------------------------------------------------


def _section(sid: str, title: str, paragraphs: Sequence[str] = (), tables: Sequence[dict] = (),
             figures: Sequence[dict] = ()) -> dict:
    return {"id": sid, "title": title, "paragraphs": list(paragraphs), "tables": list(tables), "figures": list(figures)}


def _table(caption: str, columns: Sequence[str], rows: list, numeric: Sequence[bool], prose: Sequence[int] = ()) -> dict:
    """A table of the view; ``prose``: the indexes of the columns of running text."""
    return {"caption": caption, "columns": list(columns), "rows": rows, "numeric": list(numeric),
            "prose": [k in prose for k in range(len(columns))]}


def _opt(x, unit: str = "", digits: int = 4) -> str:
    """A number for a table cell ('-' when missing or NaN)."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return with_unit(x, unit, digits)


def _p(p) -> str:
    """A p-value; one below the smallest double shows as such, not as 0."""
    if p is None or (isinstance(p, float) and math.isnan(p)):
        return "-"
    return "< 1e-300" if p == 0 else fmt(p, 2)


def _unit(u) -> str:
    """A unit for a table's unit column ("1": dimensionless, shown as such)."""
    return "" if u is None else u


def _source(path: str) -> str:
    return os.path.basename(path) if path else "data"


def _beyond_noise(entry: dict) -> bool:
    """A region's chi2 (dof = n) beyond the noise at :data:`ALPHA` (False when std is unknown)."""
    p = chi2_test(entry.get("chi2"), entry.get("n") or 0)
    return p is not None and p < ALPHA


def _adequacy(chi2, dof) -> tuple:
    """(tone, words) of a chi^2 against chi^2(dof)."""
    p = chi2_test(chi2, dof or 0)
    if p is None:
        return "info", "the noise is not stated (no std column), so whether this is within the noise cannot be judged"
    if p >= ALPHA:
        return "ok", f"consistent with the noise (p = {_p(p)})"
    return "fail", f"beyond the noise (p {'' if p == 0 else '= '}{_p(p)}; below {ALPHA:g})"


def parameters_table(df, caption: str) -> dict:
    """Fitted parameters: value, +- stderr, unit, relative stderr, identified (why not)."""
    with_initial = "initial" in df.columns
    rows = []
    for name, r in df.iterrows():
        why = None if r["identified"] else r["reason"]
        row = [name, {"text": fmt(r["value"], 6), "flag": why},
               "not identifiable" if not math.isfinite(r["stderr"]) else fmt(r["stderr"], 2), _unit(r["unit"]),
               fmt(r["relative_stderr"], 2), {"text": "yes" if why is None else f"no: {why}", "flag": why}]
        if with_initial:
            row.append(fmt(r["initial"], 6))
        rows.append(row)
    columns = ["parameter", "value", "± std. error", "unit", "rel. error", "identified by these data"]
    numeric = [False, True, True, False, True, False]
    if with_initial:
        columns.append("start")
        numeric.append(True)
    return _table(caption, columns, rows, numeric)


def parameters_section(df, o: dict, caption: str, intro: str) -> dict:
    """The fitted parameters with their flags, and the strongly correlated pairs."""
    flagged = list(df.index[~df["identified"]]) if len(df) else []
    words = [intro]
    if flagged:
        words.append(f"Not identified by these data ({len(flagged)}): {', '.join(flagged)}: their values are not "
                     "pinned by the measurements (relative standard error above 1, a correlation beyond 0.99 with "
                     "another parameter, or a near-singular direction); measure where they act, or fix them.")
    else:
        words.append("Every fitted parameter is identified by these data (relative standard error at most 1, no "
                     "correlation beyond 0.99).")
    pairs = [line.strip().removeprefix("strongly correlated: ")
             for line in flag_lines({"correlation": o.get("correlation")})]
    if pairs:
        words.append(f"Strongly correlated (|correlation| >= {STRONG_CORRELATION_NOTE:g}): {', '.join(pairs)}.")
    return _section("parameters", "Fitted parameters", words, [parameters_table(df, caption)])


def regions_table(df, caption: str) -> dict:
    """Error metrics per region (chi2/n: dof = n in every region, one footing)."""
    rows = [[label, int(r["n"]), _unit(r["unit"]), _opt(r["rms"]), _opt(r["mae"]), _opt(r["max_abs"]),
             _opt(r["bias"]), _opt(r["r2"], digits=5),
             {"text": _opt(r["chi2_per_dof"]), "flag": "beyond the noise" if r["beyond"] else None}]
            for label, r in df.iterrows()]
    return _table(caption, ["region", "n", "unit", "RMS", "mean |error|", "max |error|", "bias", "R²", "chi²/n"],
                  rows, [False, True, False, True, True, True, True, True, True], (0,))


def before_after_section(df, beyond_after: dict, label_after: str, sid: str = "before-after",
                         title: str = "Before and after, per region", intro: str = "") -> dict:
    """RMS and chi2/n of every region before and after, the ratio; regions still beyond the
    noise afterwards marked."""
    rows = []
    for label, r in df.iterrows():
        still = beyond_after.get(label)
        rows.append([label, int(r["n"]), _unit(r["unit"]), _opt(r["rms_before"]), _opt(r["rms_after"]),
                     _opt(r["rms_ratio"], digits=3), _opt(r["chi2_per_dof_before"]),
                     {"text": _opt(r["chi2_per_dof_after"]), "flag": "still beyond the noise" if still else None}])
    table = _table(f"RMS and chi²/n (dof = n in every region) before and {label_after}",
                   ["region", "n", "unit", "RMS before", f"RMS {label_after}", "after / before", "chi²/n before",
                    f"chi²/n {label_after}"], rows, [False, True, False, True, True, True, True, True], (0,))
    paragraphs = [intro] if intro else []
    still = [k for k, v in beyond_after.items() if v]
    known = any(e is not None for e in df["chi2_per_dof_after"])
    paragraphs.append(f"Still beyond the noise {label_after}: {'; '.join(still)}." if still else
                      f"No region is beyond the noise {label_after}." if known else
                      "The noise is not stated, so no region can be called beyond it.")
    return _section(sid, title, paragraphs, [table])


def _beyond_by_label(entries: Sequence[dict]) -> dict:
    return {e["label"]: _beyond_noise(e) for e in entries}


def failing_table(df, caption: str) -> dict:
    rows = [[r["description"], int(r["points"]), "model " + r["sign"], _opt(r["max_abs_residual"], r["unit"])]
            for _, r in df.iterrows()]
    return _table(caption, ["where", "points", "sign", "largest |residual|"], rows, [False, True, False, True], (0,))


def figure_section(draw: Callable[[], object], alt: str, caption: str) -> dict:
    from jetcore.report.figures import figure

    return _section("figure", "Figure", [], [], [figure(draw(), alt, caption)])


def _meta(source: str, model: str, extra: str = "") -> list:
    from jetcore import __version__

    return [f"data: {source}", f"model: {model}{extra}", f"jetcore {__version__}"]


# --- builders --------------------------------------------------------------------------------------


def _comparison_regions(o: dict):
    df = frames.regions(o["regions"])
    df["beyond"] = [_beyond_noise(e) for e in o["regions"]]
    return df


def _worst(entries: Sequence[dict], k: int = 3) -> list:
    """The regions (not the overall or per-quantity rows) with the largest chi2/n beyond the noise."""
    inner = [e for e in entries if e["group"] not in ("overall", "quantity") and _beyond_noise(e)]
    return sorted(inner, key=lambda e: -e["chi2_per_dof"])[:k]


def _where_text(entries: Sequence[dict], subject: str) -> str:
    worst = _worst(entries)
    if not worst:
        known = any(e.get("chi2_per_dof") is not None for e in entries)
        return (f"No region of {subject} is beyond the noise." if known else
                "The noise is not stated, so no region can be called beyond it; the table gives the errors.")
    return f"Worst regions of {subject} (chi²/n, dof = n): " + "; ".join(
        f"{e['label']} ({fmt(e['chi2_per_dof'], 3)}, RMS {with_unit(e['rms'], e.get('unit'))})" for e in worst) + "."


def comparison_view(c, figures: bool = True, title: Optional[str] = None) -> dict:
    o = c.to_dict()
    m = o["metrics"]
    tone, words = _adequacy(m.get("chi2"), m.get("dof"))
    verdict = {"title": "verdict", "tone": tone,
               "text": f"The model against {_source(o['source'])}: RMS {with_unit(m['rms'], m.get('unit'))}, "
                       f"chi²/dof {fmt(m.get('chi2_per_dof'), 3)} ({dof_note(m)}): {words}. "
                       + _where_text(o["regions"], "the model")}
    sections = [_section("where", "Where the model fails", [_where_text(o["regions"], "the model")],
                         [regions_table(_comparison_regions(o), "errors per region (marked: beyond the noise)")])]
    if figures:
        sections.append(figure_section(c.plot, "measured values with +-2 std and the model, residuals below",
                                       "Measured (error bars: ±2 std) and the model on a dense grid; residuals "
                                       "below with the ±2 std band."))
    return {"title": title or f"Comparison: {o['model']} against {_source(o['source'])}", "verdict": verdict,
            "sections": sections, "meta": _meta(o["source"], o["model"])}


def calibration_view(r, figures: bool = True, title: Optional[str] = None) -> dict:
    o = r.to_dict()
    before, after = o["metrics_before"], o["metrics_after"]
    tone, words = _adequacy(after.get("chi2"), after.get("dof"))
    df = frames.parameters(o["params"], o["stderr"], o["units"], o["unidentifiable"], o["initial"])
    flagged = list(o["unidentifiable"])
    text = (f"Fitted {len(o['params'])} parameters to {_source(o['source'])}: chi²/dof {fmt(before.get('chi2_per_dof'), 3)}"
            f" ({dof_note(before)}) -> {fmt(after.get('chi2_per_dof'), 3)} ({dof_note(after)}), RMS "
            f"{with_unit(before['rms'], before.get('unit'))} -> {with_unit(after['rms'], after.get('unit'))}: "
            f"the fitted model is {words}.")
    if flagged:
        text += f" Not identified by these data: {', '.join(flagged)}."
    if o["interrupted"]:
        tone, text = "info", "Interrupted: the best point so far. " + text
    run = (f"{o['method']}, {o['n_model_calls']} model calls, {o['seconds']:.1f} s: {o['message'].rstrip('.')}. Values "
           "in the parameters' own units; the standard errors are from the Jacobian at the fit.")
    sections = [parameters_section(df, o, "fitted parameters (marked: not identified by these data)", run),
                before_after_section(frames.before_after(o["regions_before"], o["regions_after"]),
                                     _beyond_by_label(o["regions_after"]), "after the fit"),
                _section("where", "Where the fitted model fails", [_where_text(o["regions_after"], "the fitted model")])]
    if o["validation"] is not None:
        sections.append(before_after_section(
            frames.before_after(r.validation_before.regions, o["validation_regions"]),
            _beyond_by_label(o["validation_regions"]), "after the fit", sid="validation",
            title=f"Validation on {_source(o['validation_source'])}",
            intro="The model before and after the fit, on measurements it was not fitted to."))
    if figures:
        sections.append(figure_section(r.plot, "the data, the model before (dashed) and after the fit, residuals",
                                       "Measured (±2 std) with the model before the fit (dashed black) and after "
                                       "it, on a dense grid; residuals below."))
    return {"title": title or f"Fit: {o['model']['model']} to {_source(o['source'])}",
            "verdict": {"title": "verdict", "tone": tone, "text": text}, "sections": sections,
            "meta": _meta(o["source"], o["model"]["model"])}


def _diagnosis_tone(v: dict) -> str:
    if v.get("ambiguous"):
        return "ambiguous"
    if v.get("missing_effect") or v.get("parameter_changes"):
        return "found"
    return {True: "ok", False: "fail", None: "info"}[v.get("adequate_after")]


def ranking_table(df) -> dict:
    rows = []
    for k, (name, r) in enumerate(df.iterrows(), 1):
        sizes = ", ".join(f"{p} = {_opt(v, r['units'].get(p))} ± {_opt(r['stderr'].get(p), r['units'].get(p), 2)}"
                          for p, v in r["params"].items())
        rows.append([str(k), name, r["kind"], _opt(r["delta_aic"], digits=4), _opt(r["chi2_per_dof"], digits=3),
                     _p(r["lr_p_value"]), _opt(r["screen_chi2_drop"], digits=3), sizes, r["description"]])
    return _table("every candidate refitted with the base set free, best (lowest AIC) first",
                  ["#", "candidate", "kind", "ΔAIC", "chi²/dof", "LR p", "screen χ² drop", "fitted sizes", "mechanism"],
                  rows, [True, False, False, True, True, True, True, False, False], (7, 8))


def _experiment_section(v: dict) -> dict:
    exp, rivals = v.get("discriminating_experiment"), v.get("ambiguous") or []
    tables = []
    if rivals:
        tables.append(_table("hypotheses the data cannot tell apart (AIC within "
                             f"{v.get('decisive_aic', 10):g})", ["hypothesis", "chi²/dof", "AIC", "fitted sizes"],
                             [[e["name"], _opt(e["chi2_per_dof"], digits=3), _opt(e["aic"], digits=6), e["description"]]
                              for e in rivals], [False, True, True, False], (3,)))
    if exp:
        words = [f"Measure {exp['description']}: the rivals' fitted models differ there by "
                 f"{exp['separation_sigma']:.1f} sigma of the noise ({with_unit(exp['std'], exp['unit'], 3)})."]
        tables.append(_table("what each rival predicts there", ["hypothesis", f"predicted {exp['quantity']}"],
                             [[n, with_unit(p, exp["unit"])] for n, p in exp["predictions"].items()], [False, True]))
    elif rivals:
        words = ["No measurement in the model's plan separates the rivals beyond the noise."]
    else:
        words = ["None needed: the verdict is not ambiguous (a discriminating experiment is proposed only when "
                 "rival hypotheses fit the data about equally well)."]
    return _section("experiment", "The experiment that would tell the rivals apart", words, tables)


def _diagnosis_before_after(d, o: dict) -> Optional[dict]:
    """The base fit against the best-ranked candidate's refit, region by region."""
    from jetcore.fit.metrics import problem_breakdown

    if not o["ranking"]:
        return None
    best = o["ranking"][0]["candidate"]
    refit = d.refits.get(best)
    if refit is None or len(refit.fit.predicted) != len(d.base_fit.predicted):
        return None
    before = problem_breakdown(d.problem, d.base_fit.predicted)
    after = problem_breakdown(d.problem, refit.fit.predicted)
    return before_after_section(frames.before_after(before, after), _beyond_by_label(after), f"with {best}",
                                intro=f"The base fit and the refit of the best-ranked candidate, {best}.")


def diagnosis_view(d, figures: bool = True, title: Optional[str] = None) -> dict:
    o = d.to_dict()
    b, v = o["baseline"], o["verdict"]
    source = _source(d.problem.data.source)
    tone, words = _adequacy(b.get("chi2"), b.get("dof"))
    noise = b["noise"]["description"]
    base_words = [noise[:1].upper() + noise[1:] + ".",
                  f"The base model ({len(b['params'])} parameters fitted"
                  f"{', with ' + ', '.join(b['with']) if b['with'] else ''}): RMS {rms_text(b)}, chi²/dof "
                  f"{chi2_text(b)}: {words}."]
    sections = [_section("where", "Where the base model fails", base_words,
                         [failing_table(frames.failing(b["regions"]),
                                        "runs of residuals of one sign beyond 2 std (2 points or more), the "
                                        "largest (points x largest residual) first")]
                         if b["regions"] else [])]
    if o["ranking"]:
        sections.append(_section("ranking", "Candidates, ranked",
                                 ["Each candidate (an effect of the catalogue, or a fixed parameter released) is "
                                  "refitted with the base set free; ΔAIC is against the base fit (below "
                                  f"-{v.get('decisive_aic', 10):g}: decisive); LR p is the likelihood-ratio test, "
                                  "Holm-adjusted."], [ranking_table(frames.ranking(o["ranking"]))]))
    ba = _diagnosis_before_after(d, o)
    if ba is not None:
        sections.append(ba)
    changes = v.get("parameter_changes") or []
    if changes:
        sections.append(_section("changes", "Fixed parameters that differ", [], [_table(
            "released parameters of the verdict", ["parameter", "model's value", "fitted", "± std. error", "unit"],
            [[c["name"], fmt(c["default"], 6), fmt(c["fitted"], 6), _opt(c["stderr"], digits=2), _unit(c["unit"])]
             for c in changes], [False, True, True, True, False])]))
    sections.append(_experiment_section(v))
    sections.append(parameters_section(frames.parameters(b["params"], b["stderr"], b["units"], b["unidentifiable"]),
                                       b, "the base fit's parameters (marked: not identified by these data)",
                                       "The base model fitted to the data, before any candidate."))
    if figures:
        from jetcore.viz.fits import diagnosis_figure

        sections.append(figure_section(lambda: diagnosis_figure(d), "the base fit with the failing regions shaded",
                                       "The base fit on a dense grid; shaded where it fails (red: model high, blue: "
                                       "model low)."))
    model = d.problem.kind
    return {"title": title or f"Diagnosis: {model} on {source}",
            "verdict": {"title": "verdict", "tone": _diagnosis_tone(v), "text": v["message"]},
            "sections": sections, "meta": _meta(d.problem.data.source, model)}


def improvement_view(imp, figures: bool = True, title: Optional[str] = None) -> dict:
    o = imp.to_dict()
    b, a = o["before"], o["after"]
    unit = o.get("rms_unit")
    tone = {True: "ok", False: "fail", None: "info"}[a["adequate"]]
    after_words = {True: "consistent with the noise", False: "still beyond the noise",
                   None: "of unknown adequacy (the noise is not stated)"}[a["adequate"]]
    text = (f"Adding {o['effect']}: chi²/dof {chi2_text(b)} -> {chi2_text(a)}, RMS {with_unit(b['rms'], unit)} -> "
            f"{with_unit(a['rms'], unit)}; with it the model is {after_words}.")
    df = frames.parameters(o["params"], o["stderr"], o["units"], o["unidentifiable"])
    sections = [parameters_section(df, o, f"the model fitted with {o['effect']} (marked: not identified)",
                                   f"The base set and the parameters of {o['effect']}, fitted together."),
                before_after_section(frames.before_after(o["metrics_before"], o["metrics_after"]),
                                     _beyond_by_label(o["metrics_after"]), f"with {o['effect']}")]
    fails = [failing_table(frames.failing(res["regions"]), f"where the model fails {label}")
             for res, label in ((b, f"without {o['effect']}"), (a, f"with {o['effect']}")) if res["regions"]]
    sections.append(_section("where", "Where the model fails", [] if fails else
                             ["No run of residuals beyond the noise, before or after."], fails))
    if figures:
        from jetcore.viz.fits import improvement_figure

        sections.append(figure_section(lambda: improvement_figure(imp), "the model without (dashed) and with the effect",
                                       f"The model without {o['effect']} (dashed black) and with it, on a dense grid; "
                                       "residuals below."))
    source = imp.problem.data.source
    return {"title": title or f"Improvement: {imp.problem.kind} with {o['effect']} on {_source(source)}",
            "verdict": {"title": "verdict", "tone": tone, "text": text}, "sections": sections,
            "meta": _meta(source, imp.problem.kind)}


def _axis_label(key: str, x) -> str:
    return f"{x:g} ms" if key == "injection_time_ms" else str(x)


def tolerance_view(study, figures: bool = True, title: Optional[str] = None) -> dict:
    """A tolerance study: the widest spread in words, the parameters varied, the outputs'
    statistics, the Sobol' indices (a Sobol study), failures, and the band figure."""
    o = study.to_dict()
    out_df, par_df, sob_df = (frames.tolerance_outputs(o), frames.tolerance_parameters(o),
                              frames.tolerance_sobol(o))
    key = out_df.index.name
    rel = (out_df["std"] / out_df["nominal"].abs()).where(out_df["nominal"] != 0)
    widest = rel.idxmax() if rel.notna().any() else None
    n = len(par_df)
    text = (f"{o['n_samples']} runs of the {o['model']} with {n} parameter{'s' if n != 1 else ''} varied uniformly "
            f"({o['method']}, seed {o['seed']})")
    if widest is not None:
        w = out_df.loc[widest]
        text += (f"; the widest relative spread is at {_axis_label(key, widest)}: std {with_unit(w['std'], w['unit'])}"
                 f" = {100 * rel[widest]:.3g} % of the nominal {with_unit(w['nominal'], w['unit'])}")
    if o["failed_samples"]:
        text += f"; {o['failed_samples']} runs failed and are left out"
    levels = [c for c in out_df.columns if c.startswith("q")]
    sections = [
        _section("parameters", "Parameters varied", ["Each uniform over its range, clipped to its allowed values."],
                 [_table("the varied parameters", ["parameter", "nominal", "low", "high", "unit", "spread"],
                         [[name, fmt(r["nominal"], 6), fmt(r["low"], 6), fmt(r["high"], 6), _unit(r["unit"]),
                           "-" if r["spread"] is None else f"± {100 * r['spread']:.3g} %"]
                          for name, r in par_df.iterrows()], [False, True, True, True, False, True])]),
        _section("outputs", "Outputs", [f"Quantiles within a relative {o['quantile_rel_resolution']:.2g} of the exact "
                                        "order statistics; runs that failed are left out (n valid)."],
                 [_table(f"per {key.replace('_', ' ')}", [key, "unit", "nominal", "mean", "std", *levels, "n valid"],
                         [[_axis_label(key, x), _unit(r["unit"]), _opt(r["nominal"]), _opt(r["mean"]),
                           _opt(r["std"], digits=3), *[_opt(r[q]) for q in levels], int(r["n_valid"])]
                          for x, r in out_df.iterrows()],
                         [False, False, True, True, True, *[True] * len(levels), True])]),
    ]
    if len(sob_df):
        by = sob_df.groupby(level="parameter", sort=False)
        sections.append(_section("sobol", "Sobol' indices", [
            "Which parameter causes how much of the variance: first order (alone) and total (with its "
            "interactions), Saltelli's estimator (SALib); to_frame(\"sobol\") holds every output."],
            [_table("per parameter, over the outputs", ["parameter", "first (mean)", "total (mean)", "total (max)",
                                                        "where the total is largest"],
                    [[n, _opt(g["first"].mean(), digits=2), _opt(g["total"].mean(), digits=2),
                      _opt(g["total"].max(), digits=2),
                      "-" if g["total"].isna().all() else _axis_label(key, g["total"].idxmax()[1])]
                     for n, g in by], [False, True, True, True, False])]))
    notes = ([f"{o['failed_samples']} runs failed: {'; '.join(o['sample_errors'])}"] if o["failed_samples"] else []) + \
        ([f"chunks {', '.join(map(str, o['retried_chunks']))} failed once and ran on their retry"]
         if o["retried_chunks"] else [])
    if notes:
        sections.append(_section("failures", "Failures", notes))
    if figures:
        from jetcore.viz.tolerance import tolerance_figure

        sections.append(figure_section(lambda: tolerance_figure(o), "the output band over the samples",
                                       "The outputs' band (quantiles 1-99 % and 5-95 %), the median and the nominal "
                                       "design" + ("; below, the Sobol' indices" if len(sob_df) else "") + "."))
    conditions = ", ".join(f"{k} {v:g}" for k, v in o.get("conditions", {}).items())
    return {"title": title or f"Tolerance study: {o['model']}",
            "verdict": {"title": "spread", "tone": "info", "text": text}, "sections": sections,
            "meta": [f"study: {o['n_samples']} runs, {o['n_chunks']} chunks on {o['scheduler']}, "
                     f"{o['seconds']:.2f} s" + (f"; {conditions}" if conditions else ""),
                     *_meta("no data (a model study)", o["model"])[1:]]}


BUILDERS = {"comparison": comparison_view, "calibration": calibration_view, "diagnosis": diagnosis_view,
            "improvement": improvement_view, "tolerance": tolerance_view}


def view(result, figures: bool = True, title: Optional[str] = None) -> dict:
    """The view of a result (its ``REPORT_KIND``): title, verdict, sections, meta."""
    return BUILDERS[result.REPORT_KIND](result, figures, title)


def page_html(result, title: Optional[str] = None) -> str:
    """The whole self-contained page, figures included."""
    return page(**view(result, True, title))


def notebook_html(result) -> str:
    """A notebook cell's HTML: the same view without figures (the notebook can plot)."""
    return fragment(**view(result, False))
