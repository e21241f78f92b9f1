"""The model commands: ``jetcore ball`` (the event layer's bouncing-ball check), ``jetcore
chart`` (the gas injector's injected-mass chart with its non-monotonic zones and linear zone) and
``jetcore jet`` (one jet-injector shot). Library modules are imported when a command runs, so
that ``jetcore --help`` starts fast."""

from __future__ import annotations

import argparse
import time
from typing import Any, Dict

from jetcore.arguments import MAX_IMPACTS, short
from jetcore.cli.common import EXIT_OK, INTEGRATOR_NAMES, emit, finite_float, positive_int, write_plot

__all__ = ["add_ball", "add_chart", "add_jet", "run_jet", "JET_ROWS", "chart_text"]


# --- ball -----------------------------------------------------------------------------------------


def _cmd_ball(a: argparse.Namespace) -> int:
    from jetcore.models.oscillator import bouncing_ball, bouncing_ball_exact

    exact = bouncing_ball_exact(a.height_m, a.restitution, a.gravity, a.impacts)
    run = bouncing_ball(a.height_m, a.restitution, a.gravity, integrator=a.integrator, rtol=a.rtol, dt=a.dt)
    got = run.times_of("impact_lower")[: a.impacts]
    rest = run.times_of("rest_lower")
    n = min(len(got), len(exact["impact_times"]))
    out = {
        "integrator": a.integrator,
        "impact_times_s": got.tolist(),
        "exact_impact_times_s": exact["impact_times"][:n].tolist(),
        "max_abs_error_s": float(abs(got[:n] - exact["impact_times"][:n]).max()) if n else None,
        "rest_time_s": float(rest[0]) if len(rest) else None,
        "exact_rest_time_s": float(exact["rest_time"]),
        "n_events": run.stats["n_events"],
        "n_rhs": run.stats["n_rhs"],
    }

    def text(o: dict) -> str:
        lines = [f"bouncing ball h0 = {a.height_m:g} m, e = {a.restitution:g}, {a.integrator}",
                 " k   impact time [s]    exact [s]          error [s]"]
        for k, (t, te) in enumerate(zip(o["impact_times_s"], o["exact_impact_times_s"]), 1):
            lines.append(f"{k:2d}   {t:.12f}   {te:.12f}   {t - te:+.2e}")
        rest_t = "-" if o["rest_time_s"] is None else f"{o['rest_time_s']:.9f}"
        lines.append(f"rest at {rest_t} s (exact {o['exact_rest_time_s']:.9f} s), "
                     f"{o['n_events']} events, {o['n_rhs']} right-hand-side evaluations")
        return "\n".join(lines)

    def draw(path: str) -> None:
        import numpy as np

        from jetcore.viz.charts import ball_figure

        t_end = 1.2 * float(exact["rest_time"])  # the figure's own run, sampled densely (dense output)
        dense = bouncing_ball(a.height_m, a.restitution, a.gravity, t_end=t_end, integrator=a.integrator,
                              rtol=a.rtol, dt=a.dt, sample_times=np.linspace(0.0, t_end, 2000))
        ball_figure(dense, exact, path, title=f"Bouncing ball, e = {a.restitution:g}: rest at t1 (1+e)/(1-e)")

    write_plot(a, out, draw)
    emit(out, a.json, text)
    return EXIT_OK


def _impacts(text: str) -> int:
    n = positive_int(text)
    if n > MAX_IMPACTS:
        raise argparse.ArgumentTypeError(f"{short(n)} impacts: at most {MAX_IMPACTS} (the limit of one run)")
    return n


def add_ball(sub) -> None:
    p = sub.add_parser("ball", help="bouncing ball: impact times against the exact ones",
                       description="Drop a ball and compare its impact and rest times with the exact solution.")
    p.add_argument("--height-m", type=finite_float, default=10.0, help="drop height [m] (default 10)")
    p.add_argument("--restitution", type=finite_float, default=0.8, help="velocity restitution e in [0, 1) (default 0.8)")
    p.add_argument("--gravity", type=finite_float, default=9.81, help="g [m/s^2] (default 9.81)")
    p.add_argument("--impacts", type=_impacts, default=10, help=f"how many impacts to list (default 10, at most {MAX_IMPACTS})")
    p.add_argument("--integrator", choices=INTEGRATOR_NAMES, default="dopri5", help="integrator (default dopri5)")
    p.add_argument("--rtol", type=finite_float, default=1e-8, help="relative tolerance of dopri5 (default 1e-8)")
    p.add_argument("--dt", type=finite_float, default=1e-3, help="fixed step of rk4/euler [s] (default 1e-3)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write the height over time (dense output)")
    p.set_defaults(func=_cmd_ball)


# --- chart ----------------------------------------------------------------------------------------


def chart_text(o: Dict[str, Any]) -> str:
    """The text view of a chart report (:func:`jetcore.models.gas.chart.chart_report`)."""
    from jetcore.models.gas.chart import LINEAR_REL_TOL

    how = f"rtol {o['rtol']:g}" if "rtol" in o else f"dt {o['dt_ms']:g} ms"
    lines = [f"Injected-mass chart, paper set, {o['pressure_bar']:g} bar (absolute), {o['integrator']} {how}: "
             f"{len(o['injection_time_ms'])} pulses in {o['seconds'] * 1e3:.2f} ms",
             "  t_inj [ms]   mass [mg]   slope [mg/ms]"]
    t, m = o["injection_time_ms"], o["injected_mass_mg"]
    for k in range(len(t)):
        if k == 0:
            lines.append(f"  {t[k]:10.3f}  {m[k]:10.4f}")
            continue
        slope = (m[k] - m[k - 1]) / (t[k] - t[k - 1])
        flag = "   < 0: non-monotonic" if m[k] < m[k - 1] else ""
        lines.append(f"  {t[k]:10.3f}  {m[k]:10.4f}  {slope:12.4f}{flag}")
    zones = o["non_monotonic_zones_ms"]
    lines.append("non-monotonic (negative slope): " +
                 (", ".join(f"{a:g}-{b:g} ms" for a, b in zones) if zones else "none in this range"))
    lin = o["linear_from_ms"]
    rate = o["full_open_rate_mg_per_ms"]
    lines.append(f"linear from {lin:g} ms (slope = full-open rate {rate:.4f} mg/ms within {LINEAR_REL_TOL:.0%})"
                 if lin is not None else f"not linear at the full-open rate {rate:.4f} mg/ms within this range")
    if not o["choked"]:
        lines.append("note: below the critical pressure ratio the nozzle is not choked; eq. 15 does not hold")
    return "\n".join(lines)


def _cmd_chart(a: argparse.Namespace) -> int:
    from jetcore.models.gas.chart import chart_report, pulse_grid_ms

    ts = pulse_grid_ms(a.from_ms, a.to_ms, a.step_ms)
    out = chart_report(None, a.pressure_bar, ts, integrator=a.integrator, rtol=a.rtol, dt_ms=a.dt_ms)

    def draw(path: str) -> None:
        from jetcore.viz.charts import chart_figure

        chart_figure([out], path, title=f"Injected-mass chart at {a.pressure_bar:g} bar, {a.integrator} "
                                        "(bold and strips: negative slope; dotted: linear from)")

    write_plot(a, out, draw)
    emit(out, a.json, chart_text)
    return EXIT_OK


def add_chart(sub) -> None:
    p = sub.add_parser("chart", help="gas injector: injected-mass chart with its non-monotonic zones",
                       description="The injected-mass chart of the paper-001 gas injector (paper set) at one "
                                   "rail pressure: mass per pulse length, negative-slope zones, linear zone "
                                   "(docs/models/gas.md).")
    p.add_argument("--pressure-bar", type=finite_float, default=9.0, help="absolute rail pressure [bar] (default 9)")
    p.add_argument("--from-ms", type=finite_float, default=1.0, help="shortest pulse [ms] (default 1)")
    p.add_argument("--to-ms", type=finite_float, default=6.0, help="longest pulse [ms] (default 6)")
    p.add_argument("--step-ms", type=finite_float, default=0.05, help="pulse-length step [ms] (default 0.05)")
    p.add_argument("--integrator", choices=INTEGRATOR_NAMES, default="dopri5",
                   help="integrator (default dopri5; the paper used euler at 1/3200 ms)")
    p.add_argument("--rtol", type=finite_float, default=1e-8, help="relative (= absolute) tolerance of dopri5 (default 1e-8)")
    p.add_argument("--dt-ms", type=finite_float, default=None, help="fixed step of rk4/euler [ms] (default 1/3200)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write the chart figure")
    p.set_defaults(func=_cmd_chart)


# --- jet shot -------------------------------------------------------------------------------------

#: The summary lines of a shot: key, label, unit.
JET_ROWS = (
    ("steady_jet_speed_m_s", "steady jet speed (mean, last third of the pulse)", "m/s"),
    ("peak_jet_speed_m_s", "peak jet speed", "m/s"),
    ("time_of_peak_jet_ms", "time of the peak", "ms"),
    ("time_to_first_jet_ms", "first jet (>= 1 m/s)", "ms"),
    ("peak_pressure_MPa", "peak pressure", "MPa"),
    ("peak_current_A", "peak current", "A"),
    ("delivered_volume_uL", "delivered volume", "uL"),
    ("max_tip_advance_mm", "largest piston-tip advance", "mm"),
    ("tip_advance_at_pulse_end_mm", "tip advance at the pulse end", "mm"),
    ("refill_volume_uL", "refill (tip pulled back)", "uL"),
)


def run_jet(voltage: float = 304.0, duration_ms: float = 25.0, friction: str = "regularized", t_end_ms=None,
            rtol: float = 1e-8, model=None):
    """One shot from rest: (JSON-ready dict, JetResult). The dict is the contract of
    ``jetcore jet --json``: the shot summary (units in the names) plus the run's settings."""
    from jetcore.models.jet import JetInjector

    m = JetInjector() if model is None else model
    t0 = time.perf_counter()
    shot = m.simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=t_end_ms, friction=friction, rtol=rtol)
    seconds = time.perf_counter() - t0
    out: Dict[str, Any] = {"model": m.KIND, "voltage_V": float(voltage), "duration_ms": float(duration_ms),
                           "t_end_ms": float(duration_ms + 10.0 if t_end_ms is None else t_end_ms),
                           "friction": friction, "rtol": float(rtol)}
    out.update(shot.summary())
    out["events"] = [[t, label] for t, label in shot.events]
    out["stopped_early"] = shot.stopped_early
    out["n_rhs"] = shot.stats.get("n_rhs")
    out["seconds"] = seconds
    return out, shot


def jet_text(o: Dict[str, Any]) -> str:
    lines = [f"Jet injector shot: {o['voltage_V']:g} V for {o['duration_ms']:g} ms, {o['friction']} friction, "
             f"run to {o['t_end_ms']:g} ms in {o['seconds'] * 1e3:.2f} ms"]
    for key, label, unit in JET_ROWS:
        v = o.get(key)
        lines.append(f"  {label:48s} {'-' if v is None else f'{v:10.3f}'} {unit}")
    ev = ", ".join(f"{label} {t:.3f} ms" for t, label in o["events"])
    lines.append(f"  events: {ev or 'none'}")
    if o["stopped_early"]:
        lines.append("  note: the run stopped early")
    return "\n".join(lines)


def _cmd_jet(a: argparse.Namespace) -> int:
    out, shot = run_jet(a.voltage, a.duration_ms, a.friction, a.t_end_ms, a.rtol)

    def draw(path: str) -> None:
        from jetcore.viz.charts import jet_shot_figure

        jet_shot_figure(shot, path, duration_ms=a.duration_ms,
                        title=f"Jet injector: {a.voltage:g} V for {a.duration_ms:g} ms, {a.friction} friction")

    write_plot(a, out, draw)
    emit(out, a.json, jet_text)
    return EXIT_OK


def add_jet(sub) -> None:
    p = sub.add_parser("jet", help="jet injector: one shot, its summary and figure",
                       description="Simulate one shot of the paper-000 needle-free jet injector (default set, "
                                   "docs/models/jet.md) from rest under a voltage step.")
    p.add_argument("--voltage", type=finite_float, default=304.0, help="step voltage [V] (default 304)")
    p.add_argument("--duration-ms", type=finite_float, default=25.0, help="step duration [ms] (default 25)")
    p.add_argument("--friction", choices=["regularized", "regularized-full", "stick-slip"], default="regularized",
                   help="piston friction: the paper's regularized law (eq. 5; a creeping piston on its slow "
                        "manifold where the band is stiff), the same with the band integrated in full, or "
                        "exact stick-slip")
    p.add_argument("--t-end-ms", type=finite_float, default=None, help="end of the run [ms] (default: pulse end + 10)")
    p.add_argument("--rtol", type=finite_float, default=1e-8, help="relative tolerance of dopri5 (default 1e-8)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="write the figure: positions, current, pressure, jet speed vs time")
    p.set_defaults(func=_cmd_jet)
