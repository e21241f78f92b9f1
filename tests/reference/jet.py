"""Independent pure-Python reference of the needle-free jet-injector base model (paper 000).

Source: "A Computational Model of a Controllable Needle-Free Jet Injector"
(``/work/shared/seeds/000_*.txt``) as this project reads it in
``/work/shared/spec/jet-injector.md`` ("spec" below), with the spec's default parameter set,
regularised friction (eq. 5, v_e = 0.01 m/s) and C_BF = 1.1. Written from the paper and the spec
only, without looking at the Rust model; it uses nothing from ``jetcore``.

State ``y = [I, y1, v1, y2, v2, P, vol]`` in SI units:
current [A], coil displacement from its start [m] and velocity [m/s], piston-tip advance into
the ampoule [m] and velocity [m/s], fluid pressure [Pa] (gauge, >= 0), delivered volume [m^3].

Positions are displacements from the start. With y1(0) = y2(0) - L_p (spring relaxed, spec) the
tip compression of eqs. 1-2, y1 + L_p - y2, equals (coil displacement - tip displacement), so
L_p drops out.

Pressure P >= 0 (spec: eq. 7 "solved with the orifice flow only while P > 0"; after the pulse
"P = 0, no flow, no negative pressure") is the projection of eq. 7 onto P >= 0:

    dP/dt = eq. 7                                 while P > 0
    dP/dt = max(0, B_af v2 / (L_f - y2))          at P <= 0 (no flow, no tension)

so at P = 0 the pressure stays *exactly* 0 while the piston retracts and rises as soon as it
advances again (eq. 7 at P = 0+). The downward crossing of P = 0 (the jet stops when the piston
retracts after the pulse, |dP/dt| ~ 1e10 Pa/s) is a terminal event: the state is stopped there
and P set to 0 exactly, so no step overshoots into P < 0. The event function is
P + k max(v2, 0) (k = 1e9 Pa s/m, a numerical weight, not physics): it equals P whenever the
piston retracts, and stays positive while the piston creeps forward at P ~ mPa (start of the
pulse, slow settling afterwards), where the orifice term sqrt(P) of eq. 7 is infinitely stiff
and explicit steps overshoot P below 0 by up to ~1 Pa. Such a sub-Pa state acts as P = 0
(max(0, P) in the right-hand side) and is reported as 0 (reported pressure and jet speed use
max(0, P)); with the defaults the steady and peak jet speeds, peak pressure and volume do not
change in their 7th significant digit when atol(P) is tightened from 1e-2 to 1e-6 Pa.

Public API: :class:`JetParams`, :func:`simulate`, :func:`steady_state`, :func:`friction_force`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Dict, List, Optional

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["JetParams", "JetEvent", "JetResult", "simulate", "steady_state", "friction_force",
           "DEFAULT"]

# Weight of the forward piston speed in the P = 0 event function (module docstring) [Pa s/m].
_CREEP_WEIGHT_PA_S_PER_M = 1e9


@dataclass(frozen=True)
class JetParams:
    """The spec's default set (SI). Paper values: D_C, D_P, F_P, C_CFF, C_TA, C_VF, B_af,
    orifice radius, Bl. Lost with Table II, chosen by the spec: R, L, m_c, m_p, K_p, A_p, L_f,
    rho, C_BF."""

    R_ohm: float = 8.4
    L_H: float = 8.4e-3  # tau = L / R = 1 ms (paper section II)
    Bl_N_per_A: float = 8.98  # constant force factor (spec: bl_variation is an effect)
    m_c_kg: float = 0.06
    m_p_kg: float = 0.002
    K_p_N_per_m: float = 1.0e5
    D_C_Ns_per_m: float = 15.0
    D_P_Ns_per_m: float = 0.01
    F_P_N: float = 4.0  # friction preload, eq. 4
    C_CFF_m2: float = 9e-6  # pressure-dependent Coulomb friction, eq. 4
    C_BF: float = 1.1  # breakaway / Coulomb ratio (spec default)
    C_TA_s_per_m: float = 5.0  # Stribeck transition, eq. 3
    C_VF_Ns_per_m: float = 9.36  # viscous friction, eq. 3
    v_e_m_per_s: float = 0.01  # eq. 5 regularisation band (spec)
    B_af_Pa: float = 6.4e8  # effective bulk modulus, eq. 6 text
    orifice_radius_m: float = 96e-6
    A_p_m2: float = 9.62e-6  # 3.5 mm bore
    L_f_m: float = 0.035  # fluid column length at y2 = 0 (eq. 7 denominator, spec reading)
    rho_kg_per_m3: float = 1000.0

    @property
    def A_o_m2(self) -> float:
        return math.pi * self.orifice_radius_m ** 2


DEFAULT = JetParams()


def friction_force(v: float, P: float, p: JetParams = DEFAULT) -> float:
    """Piston friction F_fr [N] (eqs. 3-5): Coulomb F_C = F_P + C_CFF P with a Stribeck hump
    (C_BF - 1) and viscous C_VF v; a straight line through zero for |v| <= v_e (eq. 5)."""
    F_C = p.F_P_N + p.C_CFF_m2 * P  # eq. 4
    av = abs(v)
    if av <= p.v_e_m_per_s:
        ve = p.v_e_m_per_s
        f_ve = F_C * (1.0 + (p.C_BF - 1.0) * math.exp(-p.C_TA_s_per_m * ve)) + p.C_VF_Ns_per_m * ve
        return f_ve * v / ve  # eq. 5
    stribeck = F_C * (1.0 + (p.C_BF - 1.0) * math.exp(-p.C_TA_s_per_m * av))
    return math.copysign(stribeck, v) + p.C_VF_Ns_per_m * v  # eq. 3


@dataclass(frozen=True)
class JetEvent:
    t_ms: float
    kind: str


@dataclass
class JetResult:
    """Trajectory at every accepted solver step (plus event and breakpoint states)."""

    t_ms: np.ndarray
    current_A: np.ndarray
    coil_position_mm: np.ndarray  # displacement from the start
    coil_velocity_m_s: np.ndarray
    piston_position_mm: np.ndarray  # tip advance into the ampoule from the start
    piston_velocity_m_s: np.ndarray
    pressure_MPa: np.ndarray
    jet_speed_m_s: np.ndarray  # eq. 8
    volume_uL: np.ndarray  # delivered volume, integral of A_o v_jet
    events: List[JetEvent]
    summary: Dict[str, float]
    nfev: int
    n_segments: int
    params: JetParams = field(repr=False)


def _rhs_factory(p: JetParams, volt: float):
    Bl, R, L = p.Bl_N_per_A, p.R_ohm, p.L_H
    mc, mp, Kp = p.m_c_kg, p.m_p_kg, p.K_p_N_per_m
    DC, DP, Ap = p.D_C_Ns_per_m, p.D_P_Ns_per_m, p.A_p_m2
    Baf, Lf, rho = p.B_af_Pa, p.L_f_m, p.rho_kg_per_m3
    Ao = p.A_o_m2
    ratio = Ao / Ap

    def rhs(_t, y):
        I, y1, v1, y2, v2, P_state, _vol = y
        dI = (volt - R * I - Bl * v1) / L  # coil circuit, L dI/dt = V - R I - Bl dy1/dt
        spring = Kp * (y2 - y1)  # K_p (y2 - y1 - L_p) in displacement coordinates
        dv1 = (Bl * I - DC * v1 + spring) / mc  # eq. 1
        if P_state > 0.0:
            P = P_state
            vj = math.sqrt(2.0 * P / rho)  # eq. 8
            dP = ((Baf + P) * v2 - Baf * ratio * vj) / (Lf - y2)  # eq. 7, column L_f - y2
        else:  # projection onto P >= 0 (module docstring)
            P = 0.0
            vj = 0.0
            dP = max(0.0, Baf * v2 / (Lf - y2))
        Ffr = friction_force(v2, P, p)
        dv2 = (-DP * v2 - spring - Ffr - P * Ap) / mp  # eq. 2
        return [dI, v1, dv1, v2, dv2, dP, Ao * vj]

    return rhs


class _JetStops:
    """Terminal event "the jet stops": P + k max(v2, 0) crosses 0 downwards (module docstring).

    Armed only once P exceeds ``p_floor`` (the absolute tolerance of P): every segment starts
    with P pinned at exactly 0 (t = 0, after a clamp), where scipy would read g = 0 -> g <= 0 as
    a crossing at the restart point (numerics.md, "Events", fix 3), and below its tolerance the
    solver cannot tell P from 0 (the projection keeps such a state at P >= -atol, acting as 0).
    """

    terminal = True
    direction = -1.0

    def __init__(self, y0, p_floor: float):
        self.p_floor = p_floor
        self.armed = y0[5] > p_floor

    def __call__(self, _t, y):
        if not self.armed:
            if y[5] > self.p_floor:
                self.armed = True
            else:
                return 1.0
        return y[5] + _CREEP_WEIGHT_PA_S_PER_M * max(y[4], 0.0)


def _validate(voltage, duration_ms, t_end_ms, rtol, atol):
    for name, val in (("voltage", voltage), ("duration_ms", duration_ms), ("t_end_ms", t_end_ms)):
        if not (isinstance(val, numbers.Real) and math.isfinite(val)):
            raise ValueError(f"{name} = {val!r}: must be a finite number")
    if not -1000.0 <= voltage <= 1000.0:
        raise ValueError(f"voltage = {voltage}: allowed range is [-1000, 1000] V")
    if not 0.0 <= duration_ms <= 1000.0:
        raise ValueError(f"duration_ms = {duration_ms}: allowed range is [0, 1000] ms")
    if not 0.0 < t_end_ms <= 2000.0:
        raise ValueError(f"t_end_ms = {t_end_ms}: allowed range is (0, 2000] ms")
    if not (0.0 < rtol < 1.0) or not (0.0 < atol < 1.0):
        raise ValueError(f"rtol = {rtol}, atol = {atol}: both must lie in (0, 1)")


def simulate(
    voltage: float = 304.0,
    duration_ms: float = 25.0,
    t_end_ms: Optional[float] = None,
    rtol: float = 1e-8,
    atol: Optional[np.ndarray] = None,
    params: Optional[JetParams] = None,
    method: str = "DOP853",
) -> JetResult:
    """Step response from rest: ``voltage`` [V] for ``duration_ms``, then 0 V (the driver holds
    the coil at 0 V, so the current decays through R against the back-EMF).

    ``t_end_ms`` defaults to ``duration_ms + 10``. ``atol`` defaults to per-state absolute
    tolerances scaled to each state's size (1e-9 A, 1e-12 m, 1e-9 m/s, 1e-2 Pa, 1e-16 m^3)
    times rtol/1e-8.

    ``summary``: ``steady_jet_speed_m_s`` = time mean of the jet speed over the last third of
    the (simulated part of the) pulse, computed exactly as delivered volume / (A_o * window);
    ``peak_jet_speed_m_s`` and its time, ``peak_pressure_MPa``, ``peak_current_A`` (maxima
    located by non-terminal events on dP/dt = 0 and dI/dt = 0, so not limited to step
    points), ``delivered_volume_uL`` (at t_end), ``piston_stroke_mm`` / ``coil_stroke_mm`` at
    the end of the pulse (or at t_end if earlier), ``max_piston_position_mm``.
    """
    p = DEFAULT if params is None else params
    if t_end_ms is None:
        t_end_ms = duration_ms + 10.0
    _validate(voltage, duration_ms, t_end_ms, rtol, 1e-9)
    if atol is None:
        atol = np.array([1e-9, 1e-12, 1e-9, 1e-12, 1e-9, 1e-2, 1e-16]) * (rtol / 1e-8)
    p_floor = float(np.broadcast_to(np.asarray(atol, dtype=float), (7,))[5])  # atol of P [Pa]

    T = duration_ms * 1e-3
    t_end = t_end_ms * 1e-3
    T_sim = min(T, t_end)  # part of the pulse that is simulated
    # Breakpoints: start of the last third of the simulated pulse (for the exact time mean),
    # pulse end (voltage step), end of the run.
    breakpoints = sorted({b for b in (2.0 * T_sim / 3.0, T_sim, t_end) if b > 0.0})
    bp_state: Dict[float, np.ndarray] = {}

    y = np.zeros(7)
    t = 0.0
    events: List[JetEvent] = []
    ts: List[np.ndarray] = []
    ys: List[np.ndarray] = []
    peak_P = (0.0, 0.0)
    peak_I = (0.0, 0.0)
    nfev = 0
    n_segments = 0

    bp_iter = iter(breakpoints)
    t_bp = next(bp_iter)
    while True:
        volt = voltage if t < T else 0.0
        rhs = _rhs_factory(p, volt)
        ev_stop = _JetStops(y, p_floor)
        ev_Ppeak = lambda _t, yy, rhs=rhs: rhs(_t, yy)[5]  # noqa: E731 - dP/dt = 0 (maxima)
        ev_Ppeak.terminal, ev_Ppeak.direction = False, -1.0
        ev_Ipeak = lambda _t, yy, rhs=rhs: rhs(_t, yy)[0]  # noqa: E731 - dI/dt = 0 (maxima)
        ev_Ipeak.terminal, ev_Ipeak.direction = False, -1.0
        evs = [ev_stop, ev_Ppeak, ev_Ipeak]

        sol = solve_ivp(rhs, (t, t_bp), y, method=method, rtol=rtol, atol=atol, events=evs)
        nfev += sol.nfev
        n_segments += 1
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {t} s: {sol.message}")
        ts.append(sol.t)
        ys.append(sol.y)
        for te, ye in zip(sol.t_events[1], sol.y_events[1]):
            if ye[5] > peak_P[1]:
                peak_P = (te, ye[5])
        for te, ye in zip(sol.t_events[2], sol.y_events[2]):
            if ye[0] > peak_I[1]:
                peak_I = (te, ye[0])
        t = float(sol.t[-1])
        y = sol.y[:, -1].copy()

        if sol.status == 1:
            # The jet stops: clamp P at 0 exactly (the root leaves |P| at round-off level).
            y[5] = 0.0
            ys[-1][5, -1] = 0.0
            events.append(JetEvent(t * 1e3, "jet_stops"))
            continue

        bp_state[t_bp] = y.copy()
        if t_bp == T_sim and T_sim == T and T < t_end:
            events.append(JetEvent(t * 1e3, "pulse_end"))
        nxt = next(bp_iter, None)
        if nxt is None:
            break
        t_bp = nxt

    tt = np.concatenate(ts)
    yy = np.concatenate(ys, axis=1)
    iP, iI = int(np.argmax(yy[5])), int(np.argmax(yy[0]))  # step points count as well
    if yy[5, iP] > peak_P[1]:
        peak_P = (tt[iP], yy[5, iP])
    if yy[0, iI] > peak_I[1]:
        peak_I = (tt[iI], yy[0, iI])

    rho, Ao = p.rho_kg_per_m3, p.A_o_m2
    yy[5] = np.maximum(yy[5], 0.0)  # module docstring, layer 2
    jet = np.sqrt(2.0 * yy[5] / rho)
    t_window = T_sim / 3.0
    y_a = bp_state.get(2.0 * T_sim / 3.0)
    y_b = bp_state.get(T_sim, np.zeros(7))  # no pulse (duration 0): the initial state
    steady = (y_b[6] - y_a[6]) / (Ao * t_window) if (y_a is not None and t_window > 0) else 0.0
    summary = {
        "steady_jet_speed_m_s": float(steady),
        "peak_jet_speed_m_s": float(math.sqrt(2.0 * peak_P[1] / rho)),
        "peak_jet_speed_time_ms": float(peak_P[0] * 1e3),
        "peak_pressure_MPa": float(peak_P[1] * 1e-6),
        "peak_current_A": float(peak_I[1]),
        "peak_current_time_ms": float(peak_I[0] * 1e3),
        "delivered_volume_uL": float(y[6] * 1e9),
        "delivered_volume_at_pulse_end_uL": float(y_b[6] * 1e9),
        "piston_stroke_mm": float(y_b[3] * 1e3),
        "coil_stroke_mm": float(y_b[1] * 1e3),
        "max_piston_position_mm": float(yy[3].max() * 1e3),
    }
    return JetResult(
        t_ms=tt * 1e3,
        current_A=yy[0],
        coil_position_mm=yy[1] * 1e3,
        coil_velocity_m_s=yy[2],
        piston_position_mm=yy[3] * 1e3,
        piston_velocity_m_s=yy[4],
        pressure_MPa=yy[5] * 1e-6,
        jet_speed_m_s=jet,
        volume_uL=yy[6] * 1e9,
        events=events,
        summary=summary,
        nfev=nfev,
        n_segments=n_segments,
        params=p,
    )


def steady_state(voltage: float = 304.0, params: Optional[JetParams] = None) -> Dict[str, float]:
    """Closed-form sliding steady state (spec "Steady state in closed form"): with v the common
    coil/piston speed, P = rho v_jet^2 / 2, v = B_af / (B_af + P) (A_o / A_p) v_jet and
    Bl (V - Bl v) / R = P A_p + F_C (1 + (C_BF - 1) exp(-C_TA v)) + (D_C + D_P + C_VF) v."""
    p = DEFAULT if params is None else params
    rho, Baf = p.rho_kg_per_m3, p.B_af_Pa
    ratio = p.A_o_m2 / p.A_p_m2

    def parts(vj):
        P = 0.5 * rho * vj * vj
        v = Baf / (Baf + P) * ratio * vj
        drive = p.Bl_N_per_A * (voltage - p.Bl_N_per_A * v) / p.R_ohm
        F_C = p.F_P_N + p.C_CFF_m2 * P
        load = (
            P * p.A_p_m2
            + F_C * (1.0 + (p.C_BF - 1.0) * math.exp(-p.C_TA_s_per_m * v))
            + (p.D_C_Ns_per_m + p.D_P_Ns_per_m + p.C_VF_Ns_per_m) * v
        )
        return P, v, drive - load

    vj = brentq(lambda x: parts(x)[2], 1e-6, 2000.0, xtol=1e-12, rtol=1e-14)
    P, v, _ = parts(vj)
    return {
        "jet_speed_m_s": vj,
        "pressure_MPa": P * 1e-6,
        "piston_speed_m_s": v,
        "current_A": (voltage - p.Bl_N_per_A * v) / p.R_ohm,
    }
