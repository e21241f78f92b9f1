"""Figures of the models' runs: the injected-mass chart with its non-monotonic zones, needle
lift and current of single gas-injector pulses, a jet-injector shot, and the bouncing ball of the
event layer's check. Units are in the argument names, as elsewhere in jetcore.
"""

from __future__ import annotations

from typing import Iterable, Mapping, Optional, Sequence, Tuple

import numpy as np
from matplotlib.figure import Figure

from jetcore.viz.canvas import new_figure, save

__all__ = ["shade_zones", "chart_figure", "gas_pulse_figure", "jet_shot_figure", "ball_figure"]

Zones = Sequence[Tuple[float, float]]


def shade_zones(ax, zones_ms: Zones, color: str = "tab:red", label: Optional[str] = None, alpha: float = 0.15,
                strip: Optional[Tuple[float, float]] = None) -> None:
    """Shade the spans ``[(start, end), ...]`` (the chart's negative-slope zones) on ``ax``: over
    the full height, or within ``strip`` = (bottom, top) in axes fractions."""
    lo, hi = strip if strip is not None else (0.0, 1.0)
    for k, (a, b) in enumerate(zones_ms):
        ax.axvspan(a, b, ymin=lo, ymax=hi, color=color, alpha=alpha, lw=0, label=label if k == 0 else None)


def chart_figure(charts: Iterable[Mapping], path: Optional[str] = None, title: Optional[str] = None) -> Figure:
    """Injected mass vs pulse length, one curve per chart, the falling segments drawn bold and
    each chart's non-monotonic zones shaded in the curve's colour within its own strip along the
    bottom of the axes (so the zones of several charts do not overlap).

    Each chart is a mapping with ``pressure_bar``, ``injection_time_ms``, ``injected_mass_mg``
    and optionally ``non_monotonic_zones_ms`` and ``linear_from_ms``.
    """
    fig, (ax,) = new_figure(1, height_per_row=4.5)
    charts = list(charts)
    strip = min(0.06, 0.24 / max(len(charts), 1))
    for k, c in enumerate(charts):
        color = f"C{k}"
        t = np.asarray(c["injection_time_ms"], dtype=float)
        m = np.asarray(c["injected_mass_mg"], dtype=float)
        ax.plot(t, m, "-", color=color, lw=1.4, marker=".", ms=3, label=f"{c['pressure_bar']:g} bar")
        falling = np.flatnonzero(np.diff(m) < 0)
        for i in falling:  # the negative-slope segments themselves
            ax.plot(t[i:i + 2], m[i:i + 2], "-", color=color, lw=3.5, solid_capstyle="butt")
        zones = c.get("non_monotonic_zones_ms") or []
        shade_zones(ax, zones, color=color, alpha=0.45, strip=(k * strip, (k + 1) * strip),
                    label=f"{c['pressure_bar']:g} bar: slope < 0" if zones else None)
        lin = c.get("linear_from_ms")
        if lin is not None:
            ax.axvline(lin, color=color, ls=":", lw=1)
    if charts:  # room below the curves for the strips
        lowest = min(float(np.min(c["injected_mass_mg"])) for c in charts)
        top, band = ax.get_ylim()[1], strip * len(charts) + 0.02
        ax.set_ylim((lowest - band * top) / (1.0 - band), top)
        ax.set_yticks([t for t in ax.get_yticks() if lowest - 1e-9 <= t <= top])
    ax.set_xlabel("injection time [ms]")
    ax.set_ylabel("injected mass [mg]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(title or "Injected-mass chart (bold and strips: negative slope; dotted: linear from)", fontsize=10)
    fig.tight_layout()
    save(fig, path)
    return fig


def gas_pulse_figure(runs: Iterable[Tuple[float, object]], path: Optional[str] = None,
                     title: Optional[str] = None) -> Figure:
    """Needle lift and coil current of gas-injector pulses: ``runs`` is ``[(injection_time_ms,
    GasInjection), ...]`` (dense ``samples`` are used when present, else the step ends).
    Impacts are marked on the lift, pulse ends drawn dotted."""
    fig, (ax_x, ax_i) = new_figure(2, height_per_row=2.8)
    for k, (t_inj, run) in enumerate(runs):
        color = f"C{k}"
        s = run.samples if len(run.samples.get("t_ms", ())) else None
        t = s["t_ms"] if s is not None else run.t_ms
        lift = s["lift_mm"] if s is not None else run.lift_mm
        cur = s["current_a"] if s is not None else run.current_a
        ax_x.plot(t, lift, color=color, lw=1.1, label=f"{t_inj:g} ms pulse")
        ax_i.plot(t, cur, color=color, lw=1.1)
        x_max = float(np.max(run.lift_mm)) if len(run.lift_mm) else 0.0
        for label, y in (("impact_stop", x_max), ("impact_seat", 0.0)):
            te = run.event_times_ms(label)
            ax_x.plot(te, np.full(te.shape, y), "|", color=color, ms=8, mew=1)
        for ax in (ax_x, ax_i):
            ax.axvline(t_inj, color=color, ls=":", lw=1)
    ax_x.set_ylabel("needle lift [mm]")
    ax_i.set_ylabel("coil current [A]")
    ax_i.set_xlabel("time from the start of the pulse [ms]")
    for ax in (ax_x, ax_i):
        ax.grid(alpha=0.3)
    ax_x.legend(fontsize=8, loc="upper right")
    ax_x.set_title(title or "Gas injector: needle lift and current (ticks: impacts; dotted: pulse end)")
    fig.tight_layout()
    save(fig, path)
    return fig


def jet_shot_figure(shot, path: Optional[str] = None, title: Optional[str] = None,
                    duration_ms: Optional[float] = None) -> Figure:
    """A jet-injector shot (``JetResult``): coil and piston-tip positions, current, pressure and
    jet speed vs time, with the steady and peak jet speed of the summary marked."""
    fig, axes = new_figure(4, height_per_row=2.1)
    t = shot.t_ms
    ax_pos, ax_i, ax_p, ax_v = axes
    ax_pos.plot(t, shot.coil_position_mm, lw=1.1, label="coil")
    ax_pos.plot(t, shot.tip_position_mm, lw=1.1, label="piston tip")
    ax_pos.set_ylabel("position [mm]")
    ax_pos.legend(fontsize=8, loc="upper left")
    ax_i.plot(t, shot.current_A, lw=1.1, color="C2")
    ax_i.set_ylabel("current [A]")
    ax_p.plot(t, shot.pressure_MPa, lw=1.1, color="C3")
    ax_p.set_ylabel("pressure [MPa]")
    ax_v.plot(t, shot.jet_speed_m_s, lw=1.1, color="C4")
    ax_v.set_ylabel("jet speed [m/s]")
    ax_v.set_xlabel("time [ms]")
    s = shot.summary()
    if s.get("steady_jet_speed_m_s") is not None:
        ax_v.axhline(s["steady_jet_speed_m_s"], color="k", ls="--", lw=0.8,
                     label=f"steady {s['steady_jet_speed_m_s']:.1f} m/s")
    if s.get("peak_jet_speed_m_s") is not None and s.get("time_of_peak_jet_ms") is not None:
        ax_v.plot([s["time_of_peak_jet_ms"]], [s["peak_jet_speed_m_s"]], "kv", ms=5,
                  label=f"peak {s['peak_jet_speed_m_s']:.1f} m/s")
    if ax_v.get_legend_handles_labels()[0]:
        ax_v.legend(fontsize=8, loc="lower center")
    for ax in axes:
        ax.grid(alpha=0.3)
        if duration_ms is not None:
            ax.axvline(duration_ms, color="grey", ls=":", lw=1)
    ax_pos.set_title(title or "Jet injector shot")
    fig.tight_layout()
    save(fig, path)
    return fig


def ball_figure(run, exact: Mapping, path: Optional[str] = None, title: Optional[str] = None) -> Figure:
    """The bouncing ball's height over time (``run`` from :func:`jetcore.models.oscillator.bouncing_ball`,
    dense samples when it has them) with the exact impact times marked."""
    fig, (ax,) = new_figure(1, height_per_row=3.5, width=7.0)
    if len(run.sample_x):
        ax.plot(run.sample_t, run.sample_x, lw=1, label="height (dense output)")
    else:
        ax.plot(run.t, run.x, lw=1, label="height")
    ax.plot(exact["impact_times"], np.zeros_like(exact["impact_times"]), "rx", label="exact impact times")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("height [m]")
    ax.set_title(title or "Bouncing ball: rest at t1 (1+e)/(1-e)")
    ax.legend()
    fig.tight_layout()
    save(fig, path)
    return fig
