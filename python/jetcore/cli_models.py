"""The model commands of the ``jetcore`` CLI and their demo stages.

- ``jetcore chart``: the gas injector's injected-mass chart (paper 001, Figs. 5/11) at one rail
  pressure, with its non-monotonic zones (negative slope) and where it turns linear;
- ``jetcore jet``: one jet-injector shot (paper 000), its summary and figure;
- :func:`charts_stage` and :func:`jet_stage`: the same for ``jetcore demo``.

``add_chart(sub)`` / ``add_jet(sub)`` register the subcommands (``jetcore.cli.COMMANDS``).
Conventions are those of :mod:`jetcore.cli`: ``--json`` prints one object, ``--plot FILE.png``
writes a figure, a bad argument raises ``ValueError`` (one line on stderr, exit code 2).

This module does not import :mod:`jetcore.cli` at import time, so ``cli`` may import it anywhere.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

__all__ = [
    "add_chart",
    "add_jet",
    "charts_stage",
    "jet_stage",
    "pulse_grid_ms",
    "non_monotonic_zones_ms",
    "linear_from_ms",
    "full_open_rate_mg_per_ms",
    "run_chart",
    "run_jet",
]

EXIT_OK = 0
#: Most pulse lengths one chart may have (a typo in --step-ms should not eat the memory).
MAX_CHART_POINTS = 100_001
#: A chart is "linear" where every slope is within this fraction of the full-open rate.
LINEAR_REL_TOL = 0.01
#: The paper's pressures for the chart figure of the demo (fit at 9 bar, validation at 8, 10).
DEMO_PRESSURES_BAR = (8.0, 9.0, 10.0)
#: Pulses of the demo's lift / current figure (inside and past the non-monotonic zone).
DEMO_PULSES_MS = (2.0, 5.0)


def _emit(obj: dict, as_json: bool, text) -> None:
    from jetcore.cli import _emit as emit  # late: cli may import this module at its top

    emit(obj, as_json, text)


def _finite(name: str, value: float) -> float:
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value} is not a finite number")
    return value


# --- chart analysis -------------------------------------------------------------------------------

def pulse_grid_ms(from_ms: float, to_ms: float, step_ms: float) -> np.ndarray:
    """Pulse lengths from ``from_ms`` to ``to_ms`` (inclusive when it lies on the grid) every
    ``step_ms``; each value rounded to 1e-9 ms so that 1 + 0.05 k prints as it should."""
    for name, v in (("--from-ms", from_ms), ("--to-ms", to_ms), ("--step-ms", step_ms)):
        _finite(name, v)
    if from_ms < 0:
        raise ValueError(f"--from-ms = {from_ms} ms is negative; pulse lengths are >= 0 ms")
    if step_ms <= 0:
        raise ValueError(f"--step-ms = {step_ms} ms must be > 0")
    if from_ms > to_ms:
        raise ValueError(f"--from-ms = {from_ms} ms is larger than --to-ms = {to_ms} ms")
    n = int(math.floor((to_ms - from_ms) / step_ms + 1e-9)) + 1
    if n > MAX_CHART_POINTS:
        raise ValueError(f"{n} pulse lengths from {from_ms} to {to_ms} ms every {step_ms} ms; "
                         f"at most {MAX_CHART_POINTS} (raise --step-ms)")
    return np.round(from_ms + step_ms * np.arange(n), 9)


def non_monotonic_zones_ms(t_ms: Sequence[float], mass_mg: Sequence[float]) -> List[Tuple[float, float]]:
    """The spans ``(start, end)`` of pulse lengths over which the chart falls: maximal runs of
    consecutive grid intervals with m[k] < m[k-1] (paper 001: negative slopes below ~4 ms)."""
    t = np.asarray(t_ms, dtype=float)
    m = np.asarray(mass_mg, dtype=float)
    falling = np.diff(m) < 0
    zones: List[Tuple[float, float]] = []
    k = 0
    while k < len(falling):
        if falling[k]:
            j = k
            while j + 1 < len(falling) and falling[j + 1]:
                j += 1
            zones.append((float(t[k]), float(t[j + 1])))
            k = j + 1
        else:
            k += 1
    return zones


def linear_from_ms(t_ms: Sequence[float], mass_mg: Sequence[float], rate_mg_per_ms: float,
                   rel_tol: float = LINEAR_REL_TOL) -> Optional[float]:
    """The shortest pulse from which on every slope of the chart equals the full-open rate within
    ``rel_tol`` (the needle rests at its stop: the paper's linear zone); None if the chart never
    gets there within its range (or the rate is not positive)."""
    t = np.asarray(t_ms, dtype=float)
    m = np.asarray(mass_mg, dtype=float)
    if len(t) < 2 or not rate_mg_per_ms > 0:
        return None
    slope = np.diff(m) / np.diff(t)
    ok = np.abs(slope - rate_mg_per_ms) <= rel_tol * rate_mg_per_ms
    if not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    return float(t[0] if bad.size == 0 else t[bad[-1] + 1])


def full_open_rate_mg_per_ms(injector, pressure_bar: float) -> float:
    """The mass flow with the needle at its stop, eq. 15 with X = 1 (choked flow):
    A_FO p f(nu) / sqrt(R' T), f(nu) = sqrt(nu (2 / (nu + 1))^((nu + 1) / (nu - 1))), in mg/ms."""
    ph = injector.physical()
    nu = ph["gas_nu"]
    f_nu = math.sqrt(nu * (2.0 / (nu + 1.0)) ** ((nu + 1.0) / (nu - 1.0)))
    kg_per_s = ph["a_fo_m2"] * pressure_bar * 1e5 * f_nu / math.sqrt(ph["gas_r_j_per_kg_k"] * ph["temperature_k"])
    return kg_per_s * 1e3  # 1 kg/s = 1000 mg/ms


def _choked(injector, pressure_bar: float) -> bool:
    """Eq. 15 holds (the nozzle is choked): p / p_amb >= ((nu + 1) / 2)^(nu / (nu - 1))."""
    ph = injector.physical()
    nu = ph["gas_nu"]
    return pressure_bar * 1e5 / ph["ambient_pressure_pa"] >= ((nu + 1.0) / 2.0) ** (nu / (nu - 1.0))


def run_chart(pressure_bar: float = 9.0, injection_time_ms: Optional[Sequence[float]] = None,
              integrator: str = "dopri5", rtol: float = 1e-8, dt_ms: Optional[float] = None,
              injector=None) -> Dict[str, Any]:
    """The chart of ``injector`` (default: the paper set) as a JSON-ready dict: the contract of
    ``jetcore chart --json``."""
    from jetcore.gas import PAPER_EULER_DT_MS, GasInjector

    _finite("--pressure-bar", pressure_bar)
    if pressure_bar <= 0:
        raise ValueError(f"--pressure-bar = {pressure_bar} bar must be > 0 (absolute rail pressure)")
    _finite("--rtol", rtol)
    dt = PAPER_EULER_DT_MS if dt_ms is None else _finite("--dt-ms", dt_ms)
    inj = GasInjector.paper() if injector is None else injector
    ts = pulse_grid_ms(1.0, 6.0, 0.05) if injection_time_ms is None else np.asarray(injection_time_ms, dtype=float)
    t0 = time.perf_counter()
    masses = inj.chart(ts, pressure_bar, integrator=integrator, rtol=rtol, dt_ms=dt)
    seconds = time.perf_counter() - t0
    rate = full_open_rate_mg_per_ms(inj, pressure_bar)
    out: Dict[str, Any] = {
        "model": "gas",
        "pressure_bar": float(pressure_bar),
        "integrator": integrator,
        "injection_time_ms": [float(t) for t in ts],
        "injected_mass_mg": [float(m) for m in masses],
        "non_monotonic_zones_ms": [list(z) for z in non_monotonic_zones_ms(ts, masses)],
        "linear_from_ms": linear_from_ms(ts, masses, rate),
        "full_open_rate_mg_per_ms": rate,
        "choked": _choked(inj, pressure_bar),
        "seconds": seconds,
    }
    if integrator == "dopri5":
        out["rtol"] = float(rtol)
    else:
        out["dt_ms"] = float(dt)
    return out


def _chart_text(o: Dict[str, Any]) -> str:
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
    ts = pulse_grid_ms(a.from_ms, a.to_ms, a.step_ms)
    out = run_chart(a.pressure_bar, ts, integrator=a.integrator, rtol=a.rtol, dt_ms=a.dt_ms)
    if a.plot:
        from jetcore import plots

        plots.chart_figure([out], a.plot, title=f"Injected-mass chart at {a.pressure_bar:g} bar, {a.integrator} "
                                                 "(shaded: negative slope; dotted: linear from)")
        out["plot"] = a.plot
    _emit(out, a.json, _chart_text)
    return EXIT_OK


def add_chart(sub) -> None:
    """Register ``jetcore chart``."""
    p = sub.add_parser("chart", help="gas injector: injected-mass chart with its non-monotonic zones",
                       description="The injected-mass chart of the paper-001 gas injector (paper set) at one "
                                   "rail pressure: mass per pulse length, negative-slope zones, linear zone.")
    p.add_argument("--pressure-bar", type=float, default=9.0, help="absolute rail pressure [bar] (default 9)")
    p.add_argument("--from-ms", type=float, default=1.0, help="shortest pulse [ms] (default 1)")
    p.add_argument("--to-ms", type=float, default=6.0, help="longest pulse [ms] (default 6)")
    p.add_argument("--step-ms", type=float, default=0.05, help="pulse-length step [ms] (default 0.05)")
    p.add_argument("--integrator", choices=["dopri5", "rk4", "euler"], default="dopri5",
                   help="integrator (default dopri5; the paper used euler at 1/3200 ms)")
    p.add_argument("--rtol", type=float, default=1e-8, help="relative (= absolute) tolerance of dopri5 (default 1e-8)")
    p.add_argument("--dt-ms", type=float, default=None, help="fixed step of rk4/euler [ms] (default 1/3200)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None, help="write the chart figure")
    p.set_defaults(func=_cmd_chart)


# --- jet shot -------------------------------------------------------------------------------------

def run_jet(voltage: float = 304.0, duration_ms: float = 25.0, friction: str = "regularized",
            t_end_ms: Optional[float] = None, rtol: float = 1e-8, model=None):
    """One shot from rest: (JSON-ready dict, JetResult). The dict is the contract of
    ``jetcore jet --json``: the shot summary (units in the names) plus the run's settings."""
    from jetcore.jet import JetInjector

    _finite("--voltage", voltage)
    _finite("--duration-ms", duration_ms)
    if duration_ms < 0:
        raise ValueError(f"--duration-ms = {duration_ms} ms is negative; the pulse lasts >= 0 ms")
    if t_end_ms is not None and not (math.isfinite(t_end_ms) and t_end_ms > 0):
        raise ValueError(f"--t-end-ms = {t_end_ms} ms must be a finite number > 0")
    m = JetInjector() if model is None else model
    t0 = time.perf_counter()
    shot = m.simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=t_end_ms, friction=friction, rtol=rtol)
    seconds = time.perf_counter() - t0
    out: Dict[str, Any] = {"model": "jet", "voltage_V": float(voltage), "duration_ms": float(duration_ms),
                           "t_end_ms": float(duration_ms + 10.0 if t_end_ms is None else t_end_ms),
                           "friction": friction, "rtol": float(rtol)}
    out.update(shot.summary())
    out["events"] = [[t, label] for t, label in shot.events]
    out["stopped_early"] = shot.stopped_early
    out["n_rhs"] = shot.stats.get("n_rhs")
    out["seconds"] = seconds
    return out, shot


_JET_ROWS = (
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


def _jet_text(o: Dict[str, Any]) -> str:
    lines = [f"Jet injector shot: {o['voltage_V']:g} V for {o['duration_ms']:g} ms, {o['friction']} friction, "
             f"run to {o['t_end_ms']:g} ms in {o['seconds'] * 1e3:.2f} ms"]
    for key, label, unit in _JET_ROWS:
        v = o.get(key)
        lines.append(f"  {label:48s} {'-' if v is None else f'{v:10.3f}'} {unit}")
    ev = ", ".join(f"{label} {t:.3f} ms" for t, label in o["events"])
    lines.append(f"  events: {ev or 'none'}")
    if o["stopped_early"]:
        lines.append("  note: the run stopped early")
    return "\n".join(lines)


def _cmd_jet(a: argparse.Namespace) -> int:
    out, shot = run_jet(a.voltage, a.duration_ms, a.friction, a.t_end_ms, a.rtol)
    if a.plot:
        from jetcore import plots

        plots.jet_shot_figure(shot, a.plot, duration_ms=a.duration_ms,
                              title=f"Jet injector: {a.voltage:g} V for {a.duration_ms:g} ms, {a.friction} friction")
        out["plot"] = a.plot
    _emit(out, a.json, _jet_text)
    return EXIT_OK


def add_jet(sub) -> None:
    """Register ``jetcore jet``."""
    p = sub.add_parser("jet", help="jet injector: one shot, its summary and figure",
                       description="Simulate one shot of the paper-000 needle-free jet injector (spec defaults) "
                                   "from rest under a voltage step.")
    p.add_argument("--voltage", type=float, default=304.0, help="step voltage [V] (default 304)")
    p.add_argument("--duration-ms", type=float, default=25.0, help="step duration [ms] (default 25)")
    p.add_argument("--friction", choices=["regularized", "stick-slip"], default="regularized",
                   help="piston friction: the paper's regularized law (eq. 5) or exact stick-slip")
    p.add_argument("--t-end-ms", type=float, default=None, help="end of the run [ms] (default: pulse end + 10)")
    p.add_argument("--rtol", type=float, default=1e-8, help="relative tolerance of dopri5 (default 1e-8)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--plot", metavar="FILE.png", default=None,
                   help="write the figure: positions, current, pressure, jet speed vs time")
    p.set_defaults(func=_cmd_jet)


# --- demo stages ----------------------------------------------------------------------------------

def _progress(msg: str, show: bool) -> None:
    if show:
        sys.stderr.write(f"[jetcore demo] {msg}\n")
        sys.stderr.flush()


def charts_stage(out_dir: str, show_progress: bool) -> Dict[str, Any]:
    """The gas injector: the 8 / 9 / 10 bar charts (a compact table, one figure with the
    non-monotonic zones), and the 9 bar lift / current of a 2 ms and a 5 ms pulse (bounces).
    Writes ``gas_charts.png`` and ``gas_pulses.png`` into ``out_dir``; returns the charts."""
    from jetcore import plots
    from jetcore.gas import GasInjector

    os.makedirs(out_dir, exist_ok=True)
    inj = GasInjector.paper()
    charts = []
    for p in DEMO_PRESSURES_BAR:
        _progress(f"gas injector: injected-mass chart at {p:g} bar (101 pulses, DOPRI5 rtol 1e-8)", show_progress)
        charts.append(run_chart(p, injector=inj))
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
    plots.chart_figure(charts, path, title="Injected-mass charts at 8, 9, 10 bar (shaded: negative slope)")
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
    plots.gas_pulse_figure(runs, path, title="Gas injector at 9 bar: lift and current (ticks: impacts)")
    _progress(f"wrote {path}", show_progress)
    return {"charts": charts, "pulses": runs}


def jet_stage(out_dir: str, show_progress: bool) -> Dict[str, Any]:
    """The jet injector: the 304 V / 25 ms shot, its summary and figure (``jet_shot.png``)."""
    from jetcore import plots

    os.makedirs(out_dir, exist_ok=True)
    _progress("jet injector: 304 V step for 25 ms (DOPRI5 rtol 1e-8, regularized friction)", show_progress)
    out, shot = run_jet(304.0, 25.0)
    print("Jet injector (paper 000, spec defaults): 304 V for 25 ms")
    for key, label, unit in _JET_ROWS[:7]:
        v = out.get(key)
        print(f"  {label:48s} {'-' if v is None else f'{v:8.2f}'} {unit}")
    print(f"  (paper: steady ~180 m/s, peak ~205 m/s; the shot took {out['seconds'] * 1e3:.2f} ms, "
          "the paper's model 10-20 s for 18 ms)")
    path = os.path.join(out_dir, "jet_shot.png")
    plots.jet_shot_figure(shot, path, duration_ms=25.0, title="Jet injector: 304 V for 25 ms")
    _progress(f"wrote {path}", show_progress)
    return {"summary": out, "shot": shot}
