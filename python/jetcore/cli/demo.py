"""``jetcore demo``, the README's main job: each stage prints what it found and writes a figure.

1. the event layer: a bouncing ball against the exact impact times;
2. the gas injector: the 8/9/10 bar injected-mass charts and two pulses' lift and current;
3. the jet injector: the 304 V / 25 ms shot;
4. the reason jetcore exists: a bundled bench-like dataset with a hidden effect is diagnosed, the
   missing effect added, and the error falls.
"""

from __future__ import annotations

import argparse
import os
import sys
import textwrap
from typing import Any, Dict

import numpy as np

from jetcore.cli.common import EXIT_OK
from jetcore.cli.models import JET_ROWS, run_jet
from jetcore.progress import close

__all__ = ["add_demo", "run", "ball_stage", "charts_stage", "jet_stage", "diagnosis_stage"]

#: The paper's pressures for the chart figure (fit at 9 bar, validation at 8, 10).
DEMO_PRESSURES_BAR = (8.0, 9.0, 10.0)
#: Pulses of the lift / current figure (inside and past the non-monotonic zone).
DEMO_PULSES_MS = (2.0, 5.0)


def _progress(msg: str, show: bool) -> None:
    if show:
        sys.stderr.write(f"[jetcore demo] {msg}\n")
        sys.stderr.flush()


def _stages(show: bool, desc: str):
    """A diagnosis's progress: a bar when stderr is a terminal, else '[jetcore demo]' lines."""
    if not show:
        return None
    if sys.stderr.isatty():
        from jetcore.progress import make

        return make("stages", desc, notebook=False)
    return lambda s: _progress(s, True)


def ball_stage(out_dir: str, show_progress: bool) -> None:
    """Event layer check: impact times of a bouncing ball against the exact ones."""
    from jetcore.models.oscillator import bouncing_ball, bouncing_ball_exact
    from jetcore.viz.charts import ball_figure

    _progress("bouncing ball: DOPRI5 with exact event location vs the exact solution", show_progress)
    h0, e = 10.0, 0.8
    exact = bouncing_ball_exact(h0, e, 9.81, 8)
    run = bouncing_ball(h0, e, sample_times=np.linspace(0.0, 1.2 * exact["rest_time"], 1500))
    got = run.times_of("impact_lower")[:8]
    print("Bouncing ball (h0 = 10 m, e = 0.8): impact times [s]")
    for k, (t, te) in enumerate(zip(got, exact["impact_times"]), 1):
        print(f"  {k}: {t:.12f}   exact {te:.12f}   error {t - te:+.1e}")
    print(f"  rest at {run.times_of('rest_lower')[0]:.9f} s, exact {exact['rest_time']:.9f} s")
    path = os.path.join(out_dir, "bouncing_ball.png")
    ball_figure(run, exact, path, title="Bouncing ball, e = 0.8: rest at t1 (1+e)/(1-e)")
    _progress(f"wrote {path}", show_progress)


def charts_stage(out_dir: str, show_progress: bool) -> Dict[str, Any]:
    """The gas injector: the 8 / 9 / 10 bar charts (a compact table, one figure with the
    non-monotonic zones), and the 9 bar lift / current of a 2 ms and a 5 ms pulse (bounces).
    Writes ``gas_charts.png`` and ``gas_pulses.png`` into ``out_dir``; returns the charts."""
    from jetcore.models.gas import GasInjector
    from jetcore.models.gas.chart import chart_report
    from jetcore.viz.charts import chart_figure, gas_pulse_figure

    os.makedirs(out_dir, exist_ok=True)
    inj = GasInjector.paper()
    charts = []
    for p in DEMO_PRESSURES_BAR:
        _progress(f"gas injector: injected-mass chart at {p:g} bar (101 pulses, DOPRI5 rtol 1e-8)", show_progress)
        charts.append(chart_report(inj, p))
    t = charts[0]["injection_time_ms"]
    print("Gas injector (paper 001, paper set, A_FO = 2 mm^2): injected mass [mg]")
    print("  t_inj [ms] " + "".join(f"{c['pressure_bar']:>9g} bar" for c in charts))
    for k in range(0, len(t), 5):
        print(f"  {t[k]:10.2f} " + "".join(f"{c['injected_mass_mg'][k]:13.3f}" for c in charts))
    for c in charts:
        zones = ", ".join(f"{a:g}-{b:g}" for a, b in c["non_monotonic_zones_ms"]) or "none"
        lin = "-" if c["linear_from_ms"] is None else f"{c['linear_from_ms']:g} ms"
        print(f"  {c['pressure_bar']:g} bar: negative slope over {zones} ms; linear from {lin}; "
              f"chart in {c['seconds'] * 1e3:.1f} ms")
    path = os.path.join(out_dir, "gas_charts.png")
    chart_figure(charts, path, title="Injected-mass charts at 8, 9, 10 bar (bold and strips: negative slope)")
    _progress(f"wrote {path}", show_progress)

    _progress("gas injector: needle lift and current of a 2 ms and a 5 ms pulse at 9 bar", show_progress)
    grid = np.round(np.arange(0.0, 10.0 + 1e-9, 0.002), 9)
    runs = [(tp, inj.simulate(tp, 9.0, sample_times_ms=grid)) for tp in DEMO_PULSES_MS]
    for tp, r in runs:
        n_imp = len(r.event_times_ms("impact_stop")) + len(r.event_times_ms("impact_seat"))
        release = r.event_times_ms("release_seat")
        print(f"  {tp:g} ms pulse at 9 bar: needle leaves the seat at "
              f"{release[0]:.3f} ms, {n_imp} impacts, closed at {r.end_ms:.3f} ms, {r.injected_mass_mg:.3f} mg"
              if len(release) else f"  {tp:g} ms pulse: the needle does not open")
    path = os.path.join(out_dir, "gas_pulses.png")
    gas_pulse_figure(runs, path, title="Gas injector at 9 bar: lift and current (ticks: impacts)")
    _progress(f"wrote {path}", show_progress)
    return {"charts": charts, "pulses": runs}


def jet_stage(out_dir: str, show_progress: bool) -> Dict[str, Any]:
    """The jet injector: the 304 V / 25 ms shot, its summary and figure (``jet_shot.png``)."""
    from jetcore.viz.charts import jet_shot_figure

    os.makedirs(out_dir, exist_ok=True)
    _progress("jet injector: 304 V step for 25 ms (DOPRI5 rtol 1e-8, regularized friction)", show_progress)
    out, shot = run_jet(304.0, 25.0)
    print("Jet injector (paper 000, default set): 304 V for 25 ms")
    for key, label, unit in JET_ROWS[:7]:
        v = out.get(key)
        print(f"  {label:48s} {'-' if v is None else f'{v:8.2f}'} {unit}")
    print(f"  (paper: steady ~180 m/s, peak ~205 m/s; the shot took {out['seconds'] * 1e3:.2f} ms, "
          "the paper's model 10-20 s for 18 ms)")
    path = os.path.join(out_dir, "jet_shot.png")
    jet_shot_figure(shot, path, duration_ms=25.0, title="Jet injector: 304 V for 25 ms")
    _progress(f"wrote {path}", show_progress)
    return {"summary": out, "shot": shot}


def diagnosis_stage(out_dir: str, show_progress: bool, dataset: str = "gas_eddy_lag") -> None:
    """On bench-like data with a hidden effect, fit the base model, show where it fails, rank
    the candidate effects, add the winner and watch the error fall."""
    from jetcore.data.bundled import BUNDLED, bundled
    from jetcore.diagnose import add_effect, diagnose
    from jetcore.diagnose.text import diagnosis_text, improvement_text
    from jetcore.models import registry
    from jetcore.viz.fits import diagnosis_figure, improvement_figure

    data = bundled(dataset)
    model = registry.kind(data.model).default_model()
    _progress(f"diagnosis of the bundled dataset {dataset!r} ({len(data)} rows, "
              f"{len(data.experiments())} injections at 8/9/10 bar, std 0.05 mg)", show_progress)
    say = _stages(show_progress, "diagnose")
    try:
        d = diagnose(model, data, progress=say)
    finally:
        close(say)
    print(f"\nDiagnosis of {dataset}: the paper's model fitted to the chart")
    print(textwrap.indent(diagnosis_text(d.to_dict(), top=4), "  "))
    path = os.path.join(out_dir, "diagnosis_base_fit.png")
    diagnosis_figure(d, path)
    _progress(f"wrote {path}", show_progress)
    path = os.path.join(out_dir, "diagnosis.html")
    d.report(path)
    _progress(f"wrote {path} (the diagnosis as one page: open it in a browser)", show_progress)
    winner = d.verdict["missing_effect"]
    if winner:
        say = _stages(show_progress, "improve")
        try:  # "before" is the diagnosis's base fit: one quantity, one number
            imp = add_effect(model, data, winner, progress=say, base_fit=d.base_fit)
        finally:
            close(say)
        truth = ", ".join(f"{k} = {v:g} {imp.units.get(k, '')}".rstrip() for k, v in BUNDLED[dataset][1].items())
        print(f"\nAdding {winner} (the truth of this dataset: {truth})")
        print(textwrap.indent(improvement_text(imp.to_dict()), "  "))
        path = os.path.join(out_dir, "diagnosis_error_falls.png")
        improvement_figure(imp, path)
        _progress(f"wrote {path}", show_progress)


def run(out_dir: str = "jetcore-demo", show_progress: bool = True) -> int:
    """Every stage, figures into ``out_dir``."""
    os.makedirs(out_dir, exist_ok=True)
    ball_stage(out_dir, show_progress)
    charts_stage(out_dir, show_progress)
    jet_stage(out_dir, show_progress)
    diagnosis_stage(out_dir, show_progress)
    _progress(f"figures are in {os.path.abspath(out_dir)}", show_progress)
    return EXIT_OK


def _cmd_demo(a: argparse.Namespace) -> int:
    return run(out_dir=a.out_dir, show_progress=not a.quiet)


def add_demo(sub) -> None:
    p = sub.add_parser("demo", help="the main job: run the showcase and write its figures",
                       description="Run jetcore's showcase and write its figures into --out-dir.")
    p.add_argument("--out-dir", default="jetcore-demo", help="where figures go (default ./jetcore-demo)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_demo)
