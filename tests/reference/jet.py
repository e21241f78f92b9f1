"""Independent pure-Python reference of the needle-free jet-injector model (paper 000) with the
effect catalogue's six effects.

Source: "A Computational Model of a Controllable Needle-Free Jet Injector" (paper 000) as this
project reads it (the project's jet-injector specification: default parameter set, regularised
friction (eq. 5, v_e = 0.01 m/s), C_BF = 1.1), plus the effect catalogue (the jet table:
mechanisms the paper leaves out or names as future work). The base model was written from the
paper and the specification only; the effects follow the catalogue's definitions. It uses
nothing from ``jetcore``.

State ``y = [I, y1, v1, y2, v2, P, vol]`` in SI units:
current [A], coil displacement from its start [m] and velocity [m/s], piston-tip advance into
the ampoule [m] and velocity [m/s], fluid pressure [Pa] (gauge, >= 0), delivered volume [m^3];
plus, only while the effect that needs them is on: the lagged motor force F [N]
(``eddy_current_lag``), the two ladder inductor currents i_1, i_2 [A] (``semi_inductance``) and
the integral of the jet speed [m] (either orifice effect: for the steady jet speed, which is then
no longer volume / (A_o t)). With every effect at its null value the state, the right-hand side
and the events are those of the base model, bit for bit.

Positions are displacements from the start. With y1(0) = y2(0) - L_p (spring relaxed) the tip
compression of eqs. 1-2, d = y1 + L_p - y2, equals (coil displacement - tip displacement), so
L_p drops out.

Equations (SI):

    L I'     = V(t) - R I - Bl(y1) v1 - u_semi             coil circuit (section II)
    m_c v1'  = F_m - D_C v1 - F_tip(d)                      eq. 1, F_m = Bl(y1) I (or lagged)
    m_p v2'  = -D_P v2 + F_tip(d) - F_fr(v2, P) - P A_p     eq. 2, friction eqs. 3-5
    P'       = [(B_af + P) v2 - B_af Q / A_p] / (L_f - y2)  eq. 7, Q = A(P) v_jet
    v_jet    = sqrt(2 P / rho)                              eq. 8
    vol'     = Q

Effects (the effect catalogue, jet table; each off at its null value 0):

=========================  ==============================  ======================================
effect                     parameter [unit], bounds        term
=========================  ==============================  ======================================
semi_inductance            ``semi_inductance_K`` K         u_semi = sum_k K a_k (I - i_k),
                           [ohm s^0.5], [0, 1]             tau_k i_k' = I - i_k
                                                           (constants: :data:`SEMI_LADDER`)
nonlinear_tip_stiffness    ``tip_cubic_stiffness`` K_3     F_tip = K_p d + K_3 d^3 (tension too)
                           [N/m^3], [0, 1e12]
bl_variation               ``bl_curvature`` b_2            Bl(y1) = Bl0 + b_2 (d1 - 10 mm)^2, d1 =
                           [N/A/mm^2], [-0.02, 0.02]       coil displacement [mm] held in [0, 20];
                                                           the same Bl in force and back-EMF
orifice_discharge          ``discharge_loss`` l [-],       Q = (1 - l) A_o v_jet
                           [0, 0.5]
orifice_distension         ``orifice_compliance`` c_o      A_o(P) = A_o (1 + c_o P[MPa])
                           [1/MPa], [0, 0.1]
eddy_current_lag           ``tau_eddy_ms`` [ms], [0, 10]   tau_e F' = Bl(y1) I - F, F(0) = 0;
                                                           F drives the coil (eq. 1)
=========================  ==============================  ======================================

Both orifice effects change the flow only: the reported jet speed stays eq. 8's
v_jet = sqrt(2 P / rho) (a vena contracta narrows the jet, it does not slow it).

The semi-inductance (a coil impedance rising like K (j omega)^n with n = 0.5 fixed; Wright's
empirical loudspeaker motor model, Leach's LR-2 is its one-section case) is realised as two
parallel R_k || L_k sections in series with the coil, Z_s(s) = K sum_k a_k s tau_k / (1 + s tau_k),
R_k = K a_k, L_k = R_k tau_k, with the constants of :data:`SEMI_LADDER` (a_k in s^-0.5, tau_k in
s): a least-squares fit of (j omega)^0.5 on omega in [200, 2e4] rad/s (32 Hz - 3.2 kHz, the
current rise of the first ~5 ms), where |Z_s| stays within -17 % / +9 % of K omega^0.5 and its
phase within 28-62 deg (ideal 45 deg). Everything scales with K at fixed tau_k, so K = 0 removes
the term exactly.

Pressure P >= 0 (eq. 7 is "solved with the orifice flow only while P > 0"; after the pulse
P = 0, no flow, no negative pressure) is the projection of eq. 7 onto P >= 0:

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

Public API: :class:`JetParams`, :func:`simulate`, :func:`steady_state`, :func:`friction_force`,
:func:`force_constant`, :func:`semi_ladder_impedance`, :data:`SEMI_LADDER`,
:data:`EFFECT_PARAMS`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

__all__ = ["JetParams", "JetEvent", "JetResult", "simulate", "steady_state", "friction_force",
           "force_constant", "semi_ladder_impedance", "SEMI_LADDER", "BL_STROKE_MM",
           "EFFECT_PARAMS", "DEFAULT"]

# Weight of the forward piston speed in the P = 0 event function (module docstring) [Pa s/m].
_CREEP_WEIGHT_PA_S_PER_M = 1e9

#: ``semi_inductance`` ladder: (a_k [s^-0.5], tau_k [s]) of the two R_k || L_k sections,
#: R_k = K a_k, L_k = R_k tau_k (module docstring). Fitted to (j omega)^0.5 on [200, 2e4] rad/s.
SEMI_LADDER = ((23.36, 3.201e-3), (149.6, 7.810e-5))

#: ``bl_variation``: the stroke [mm] over which Bl's quadratic holds (centred on its middle,
#: 10 mm); outside it Bl is held at its end value.
BL_STROKE_MM = 20.0

#: The effect parameters of the effect catalogue (jet table); null value 0.
EFFECT_PARAMS = ("semi_inductance_K", "tip_cubic_stiffness", "bl_curvature", "discharge_loss",
                 "orifice_compliance", "tau_eddy_ms")

_EFFECT_BOUNDS = {
    "semi_inductance_K": (0.0, 1.0),
    "tip_cubic_stiffness": (0.0, 1e12),
    "bl_curvature": (-0.02, 0.02),
    "discharge_loss": (0.0, 0.5),
    "orifice_compliance": (0.0, 0.1),
    "tau_eddy_ms": (0.0, 10.0),
}


@dataclass(frozen=True)
class JetParams:
    """The default set (SI), every effect off. Paper values: D_C, D_P, F_P, C_CFF, C_TA, C_VF,
    B_af, orifice radius, Bl. Lost with Table II, chosen by the project's specification: R, L,
    m_c, m_p, K_p, A_p, L_f, rho, C_BF. Every field may be changed (``dataclasses.replace``)."""

    R_ohm: float = 8.4
    L_H: float = 8.4e-3  # tau = L / R = 1 ms (paper section II)
    Bl_N_per_A: float = 8.98  # force factor Bl0 (constant unless bl_curvature != 0)
    m_c_kg: float = 0.06
    m_p_kg: float = 0.002
    K_p_N_per_m: float = 1.0e5
    D_C_Ns_per_m: float = 15.0
    D_P_Ns_per_m: float = 0.01
    F_P_N: float = 4.0  # friction preload, eq. 4
    C_CFF_m2: float = 9e-6  # pressure-dependent Coulomb friction, eq. 4
    C_BF: float = 1.1  # breakaway / Coulomb ratio (project default)
    C_TA_s_per_m: float = 5.0  # Stribeck transition, eq. 3
    C_VF_Ns_per_m: float = 9.36  # viscous friction, eq. 3
    v_e_m_per_s: float = 0.01  # eq. 5 regularisation band
    B_af_Pa: float = 6.4e8  # effective bulk modulus, eq. 6 text
    orifice_radius_m: float = 96e-6
    A_p_m2: float = 9.62e-6  # 3.5 mm bore
    L_f_m: float = 0.035  # fluid column length at y2 = 0 (eq. 7 denominator)
    rho_kg_per_m3: float = 1000.0
    # ---- effects (the effect catalogue, jet table); null = 0 = off ----
    semi_inductance_K: float = 0.0  # K [ohm s^0.5]: Z_s ~ K (j omega)^0.5 (SEMI_LADDER)
    tip_cubic_stiffness: float = 0.0  # K_3 [N/m^3]: F_tip = K_p d + K_3 d^3
    bl_curvature: float = 0.0  # b_2 [N/A/mm^2]: Bl = Bl0 + b_2 (d1 - 10 mm)^2
    discharge_loss: float = 0.0  # l [-]: Q = (1 - l) A_o v_jet
    orifice_compliance: float = 0.0  # c_o [1/MPa]: A_o(P) = A_o (1 + c_o P)
    tau_eddy_ms: float = 0.0  # tau_e [ms]: tau_e F' = Bl I - F

    @property
    def A_o_m2(self) -> float:
        return math.pi * self.orifice_radius_m ** 2

    @property
    def effects(self) -> Dict[str, float]:
        """The effect parameters that are on (not at their null value 0)."""
        return {k: getattr(self, k) for k in EFFECT_PARAMS if getattr(self, k) != 0.0}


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


def force_constant(y1_m: float, p: JetParams = DEFAULT) -> float:
    """Bl(y1) [N/A] (``bl_variation``): Bl0 + b_2 (d1 - 10 mm)^2 with d1 the coil displacement
    in mm held in [0, BL_STROKE_MM] (outside the measured stroke Bl keeps its end value)."""
    if p.bl_curvature == 0.0:
        return p.Bl_N_per_A
    d1_mm = min(max(y1_m * 1e3, 0.0), BL_STROKE_MM)
    return p.Bl_N_per_A + p.bl_curvature * (d1_mm - 0.5 * BL_STROKE_MM) ** 2


def semi_ladder_impedance(omega: float, K: float = 1.0) -> complex:
    """Impedance [ohm] of the ``semi_inductance`` ladder at angular frequency ``omega``
    [rad/s]: K sum_k a_k j omega tau_k / (1 + j omega tau_k) (ideal: K (j omega)^0.5)."""
    z = 0j
    for a, tau in SEMI_LADDER:
        jwt = 1j * omega * tau
        z += a * jwt / (1.0 + jwt)
    return K * z


@dataclass(frozen=True)
class JetEvent:
    t_ms: float
    kind: str


@dataclass
class JetResult:
    """Trajectory at every accepted solver step (plus event and breakpoint states), or at the
    requested sample times."""

    t_ms: np.ndarray
    current_A: np.ndarray
    coil_position_mm: np.ndarray  # displacement from the start
    coil_velocity_m_s: np.ndarray
    piston_position_mm: np.ndarray  # tip advance into the ampoule from the start
    piston_velocity_m_s: np.ndarray
    pressure_MPa: np.ndarray
    jet_speed_m_s: np.ndarray  # eq. 8
    volume_uL: np.ndarray  # delivered volume, integral of the orifice flow
    events: List[JetEvent]
    summary: Dict[str, float]
    nfev: int
    n_segments: int
    params: JetParams = field(repr=False)
    #: Motor force on the coil [N]: Bl(y1) I, or the lagged force with ``eddy_current_lag``.
    motor_force_N: Optional[np.ndarray] = None


class _Layout:
    """Which optional states a parameter set needs, and their indices (module docstring)."""

    def __init__(self, p: JetParams):
        self.eddy = p.tau_eddy_ms > 0.0
        self.semi = p.semi_inductance_K > 0.0
        self.orifice = p.discharge_loss != 0.0 or p.orifice_compliance != 0.0
        n = 7
        self.iF = n if self.eddy else None
        n += int(self.eddy)
        self.iS = n if self.semi else None
        n += 2 * int(self.semi)
        self.iJ = n if self.orifice else None
        n += int(self.orifice)
        self.n = n
        self.plain = n == 7 and p.tip_cubic_stiffness == 0.0 and p.bl_curvature == 0.0


def _rhs_factory(p: JetParams, volt: float, lay: _Layout):
    Bl, R, L = p.Bl_N_per_A, p.R_ohm, p.L_H
    mc, mp, Kp = p.m_c_kg, p.m_p_kg, p.K_p_N_per_m
    DC, DP, Ap = p.D_C_Ns_per_m, p.D_P_Ns_per_m, p.A_p_m2
    Baf, Lf, rho = p.B_af_Pa, p.L_f_m, p.rho_kg_per_m3
    Ao = p.A_o_m2
    ratio = Ao / Ap

    if lay.plain:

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

    K3 = p.tip_cubic_stiffness
    tau_e = p.tau_eddy_ms * 1e-3
    semi = [(p.semi_inductance_K * a, tau) for a, tau in SEMI_LADDER]  # (R_k, tau_k)
    area_loss = 1.0 - p.discharge_loss
    c_o = p.orifice_compliance * 1e-6  # 1/MPa -> 1/Pa
    iF, iS, iJ, n = lay.iF, lay.iS, lay.iJ, lay.n

    def rhs(_t, y):
        I, y1, v1, y2, v2, P_state, _vol = y[:7]
        out = [0.0] * n
        bl = force_constant(y1, p)  # bl_variation (Bl0 when off)
        u = 0.0
        if iS is not None:  # semi_inductance: section voltages R_k (I - i_k)
            for k, (Rk, tau) in enumerate(semi):
                ir = I - y[iS + k]
                u += Rk * ir
                out[iS + k] = ir / tau
        out[0] = (volt - R * I - bl * v1 - u) / L
        d = y1 - y2  # tip compression
        tip = Kp * d + K3 * d * d * d  # nonlinear_tip_stiffness
        force = y[iF] if iF is not None else bl * I  # eddy_current_lag
        out[1] = v1
        out[2] = (force - DC * v1 - tip) / mc  # eq. 1
        if P_state > 0.0:
            P = P_state
            vj = math.sqrt(2.0 * P / rho)  # eq. 8
            Q = Ao * area_loss * (1.0 + c_o * P) * vj  # orifice_discharge, orifice_distension
            dP = ((Baf + P) * v2 - Baf * Q / Ap) / (Lf - y2)  # eq. 7
        else:
            P = vj = Q = 0.0
            dP = max(0.0, Baf * v2 / (Lf - y2))
        Ffr = friction_force(v2, P, p)
        out[3] = v2
        out[4] = (-DP * v2 + tip - Ffr - P * Ap) / mp  # eq. 2
        out[5] = dP
        out[6] = Q
        if iF is not None:
            out[iF] = (bl * I - y[iF]) / tau_e
        if iJ is not None:
            out[iJ] = vj
        return out

    return rhs


class _JetStops:
    """Terminal event "the jet stops": P + k max(v2, 0) crosses 0 downwards (module docstring).

    Armed only once P exceeds ``p_floor`` (the absolute tolerance of P): every segment starts
    with P pinned at exactly 0 (t = 0, after a clamp), where scipy would read g = 0 -> g <= 0 as
    a crossing at the restart point, and below its tolerance the solver cannot tell P from 0
    (the projection keeps such a state at P >= -atol, acting as 0).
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


def _validate(voltage, duration_ms, t_end_ms, rtol, atol, p: JetParams):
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
    for name, (lo, hi) in _EFFECT_BOUNDS.items():
        v = getattr(p, name)
        if not (isinstance(v, numbers.Real) and math.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{name} = {v!r}: allowed range is [{lo}, {hi}] (null 0)")
    if p.Bl_N_per_A + 100.0 * min(p.bl_curvature, 0.0) <= 0.0:
        raise ValueError(f"bl_curvature = {p.bl_curvature}: Bl would reach 0 at the stroke ends")


def simulate(
    voltage: float = 304.0,
    duration_ms: float = 25.0,
    t_end_ms: Optional[float] = None,
    rtol: float = 1e-8,
    atol: Optional[np.ndarray] = None,
    params: Optional[JetParams] = None,
    method: str = "DOP853",
    sample_times_ms: Optional[Sequence[float]] = None,
) -> JetResult:
    """Step response from rest: ``voltage`` [V] for ``duration_ms``, then 0 V (the driver holds
    the coil at 0 V, so the current decays through R against the back-EMF).

    ``t_end_ms`` defaults to ``duration_ms + 10``. ``atol`` defaults to per-state absolute
    tolerances scaled to each state's size (1e-9 A, 1e-12 m, 1e-9 m/s, 1e-2 Pa, 1e-16 m^3;
    effect states 1e-9 N, 1e-9 A, 1e-12 m) times rtol/1e-8. ``sample_times_ms`` (increasing,
    within [0, t_end_ms]): return the trajectory at those times (dense output of each segment,
    right-continuous at events) instead of the solver steps; the summary is the same.

    ``summary``: ``steady_jet_speed_m_s`` = time mean of the jet speed over the last third of
    the (simulated part of the) pulse, computed exactly as the integral of v_jet over that
    window (delivered volume / (A_o * window) without orifice effects);
    ``peak_jet_speed_m_s`` and its time, ``peak_pressure_MPa``, ``peak_current_A`` (maxima
    located by non-terminal events on dP/dt = 0 and dI/dt = 0, so not limited to step
    points), ``delivered_volume_uL`` (at t_end), ``piston_stroke_mm`` / ``coil_stroke_mm`` at
    the end of the pulse (or at t_end if earlier), ``max_piston_position_mm``.
    """
    p = DEFAULT if params is None else params
    if t_end_ms is None:
        t_end_ms = duration_ms + 10.0
    _validate(voltage, duration_ms, t_end_ms, rtol, 1e-9, p)
    lay = _Layout(p)
    n = lay.n
    if atol is None:
        base_atol = [1e-9, 1e-12, 1e-9, 1e-12, 1e-9, 1e-2, 1e-16]
        extra = [1e-9] * int(lay.eddy) + [1e-9, 1e-9] * int(lay.semi) + [1e-12] * int(lay.orifice)
        atol = np.array(base_atol + extra) * (rtol / 1e-8)
    p_floor = float(np.broadcast_to(np.asarray(atol, dtype=float), (n,))[5])  # atol of P [Pa]
    samples = None
    if sample_times_ms is not None:
        samples = np.asarray(sample_times_ms, dtype=float) * 1e-3
        if samples.ndim != 1 or samples.size == 0 or not np.all(np.isfinite(samples)):
            raise ValueError("sample_times_ms must be a non-empty 1-D sequence of finite times")
        if np.any(np.diff(samples) < 0) or samples[0] < 0 or samples[-1] > t_end_ms * 1e-3:
            raise ValueError(f"sample_times_ms must be non-decreasing within [0, {t_end_ms}] ms")
        sample_out = np.full((n, samples.size), np.nan)

    T = duration_ms * 1e-3
    t_end = t_end_ms * 1e-3
    T_sim = min(T, t_end)  # part of the pulse that is simulated
    # Breakpoints: start of the last third of the simulated pulse (for the exact time mean),
    # pulse end (voltage step), end of the run.
    breakpoints = sorted({b for b in (2.0 * T_sim / 3.0, T_sim, t_end) if b > 0.0})
    bp_state: Dict[float, np.ndarray] = {}

    y = np.zeros(n)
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
        rhs = _rhs_factory(p, volt, lay)
        ev_stop = _JetStops(y, p_floor)
        ev_Ppeak = lambda _t, yy, rhs=rhs: rhs(_t, yy)[5]  # noqa: E731 - dP/dt = 0 (maxima)
        ev_Ppeak.terminal, ev_Ppeak.direction = False, -1.0
        ev_Ipeak = lambda _t, yy, rhs=rhs: rhs(_t, yy)[0]  # noqa: E731 - dI/dt = 0 (maxima)
        ev_Ipeak.terminal, ev_Ipeak.direction = False, -1.0
        evs = [ev_stop, ev_Ppeak, ev_Ipeak]

        sol = solve_ivp(rhs, (t, t_bp), y, method=method, rtol=rtol, atol=atol, events=evs,
                        dense_output=samples is not None)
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
        t_new = float(sol.t[-1])
        if samples is not None and t_new > t:
            sel = (samples >= t) & (samples < t_new)
            if sel.any():
                sample_out[:, sel] = sol.sol(samples[sel])
        t = t_new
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
    max_piston = float(yy[3].max() * 1e3)
    if samples is not None:
        sample_out[:, samples >= t] = y[:, None]  # the final state (samples at t_end)
        tt, yy = samples, sample_out

    rho, Ao = p.rho_kg_per_m3, p.A_o_m2
    yy[5] = np.maximum(yy[5], 0.0)  # module docstring: sub-Pa overshoots read as 0
    jet = np.sqrt(2.0 * yy[5] / rho)
    t_window = T_sim / 3.0
    y_a = bp_state.get(2.0 * T_sim / 3.0)
    y_b = bp_state.get(T_sim, np.zeros(n))  # no pulse (duration 0): the initial state
    if y_a is None or t_window <= 0:
        steady = 0.0
    elif lay.orifice:
        steady = (y_b[lay.iJ] - y_a[lay.iJ]) / t_window
    else:
        steady = (y_b[6] - y_a[6]) / (Ao * t_window)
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
        "max_piston_position_mm": max_piston,
    }
    if lay.eddy:
        motor = yy[lay.iF].copy()
    else:
        motor = np.array([force_constant(a, p) for a in yy[1]]) * yy[0]
    return JetResult(
        t_ms=tt * 1e3 if samples is None else np.asarray(sample_times_ms, dtype=float).copy(),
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
        motor_force_N=motor,
    )


def steady_state(voltage: float = 304.0, params: Optional[JetParams] = None) -> Dict[str, float]:
    """Closed-form sliding steady state: with v the common coil/piston speed, P = rho v_jet^2 / 2,
    v = B_af / (B_af + P) (A(P) / A_p) v_jet and
    Bl (V - Bl v) / R = P A_p + F_C (1 + (C_BF - 1) exp(-C_TA v)) + (D_C + D_P + C_VF) v,
    with the orifice effects' flow area A(P) = (1 - l) A_o (1 + c_o P) (A_o without them).
    Semi-inductance, eddy lag and the cubic tip do not change it (their states settle);
    ``bl_variation`` has no steady state (Bl changes along the stroke): refused."""
    p = DEFAULT if params is None else params
    if p.bl_curvature != 0.0:
        raise ValueError("steady_state: with bl_curvature != 0 Bl changes along the stroke, "
                         "so there is no sliding steady state")
    rho, Baf = p.rho_kg_per_m3, p.B_af_Pa
    c_o = p.orifice_compliance * 1e-6

    def parts(vj):
        P = 0.5 * rho * vj * vj
        area = p.A_o_m2 * (1.0 - p.discharge_loss) * (1.0 + c_o * P)
        v = Baf / (Baf + P) * (area / p.A_p_m2) * vj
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
