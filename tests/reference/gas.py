"""Independent pure-Python reference of the gas-injector model (paper 001) with the effect
catalogue's seven effects.

Source: Cammalleri, Pipitone, Beccari, Genchi, "A mathematical model for the prediction of the
injected mass diagram of a S.I. engine gas injector" (paper 001), as this project reads it (the
project's gas-injector specification: dimensionless form, closed-seat hold, A_FO = 2.0 mm^2),
plus the effect catalogue (the gas table: mechanisms the paper leaves out). The base model was
written from the paper and the specification only; the effects follow the catalogue's
definitions. The code uses nothing from ``jetcore``, so that it can serve as an independent
cross-check of ``jetcore`` and as a data source for benchmarks that must not rely on data made
by ``jetcore``'s own code.

Dimensionless form (paper eqs. 9-16; theta = omega_n t, X = x / x_max, I = i / (V/R)).
State ``y = [X, X', I, J]`` with ``J = integral of a(X) Pi dtheta`` (eq. 16; a(X) = X and
Pi = 1 without effects), plus, only while the effect that needs it is on, the lagged force
``F`` (``eddy_current_lag``) and the rail pressure ratio ``Pi = p / p_set``
(``rail_pressure_drop``). With every effect at its null value the state, the right-hand side
and the events are those of the base model, so results are bit for bit the base model's.

The hybrid model is a loop of ``scipy.integrate.solve_ivp`` segments. Each segment runs in one
*mode* with a smooth right-hand side and ends at the first terminal event; the event is applied
(impact, branch switch, stick, release, ...) and a fresh segment starts. Modes:

- ``FLIGHT``: eq. 10 with the discrete direction ``s`` (+1 up, -1 down; sign(0) never appears)
  and eq. 13 for the current.
- ``STICK``: Coulomb stick at X' = 0 between the stops while |F_net| <= g4.
- ``SEAT``: resting closed at X = 0; leaves only under the closed-seat hold rule (section 3.1,
  eq. 17): the EM force must reach F_em(I0) AND the free-flight net force must exceed g4.
- ``STOP``: resting at the lift stop X = 1 while F_net >= -g4.

Effects (the effect catalogue, gas table; every one is off at its null value 0):

=========================  ==========================  =============================================
effect                     parameter [unit]            term (dimensionless, theta = omega_n t)
=========================  ==========================  =============================================
lift_saturated_flow        ``lift_saturation`` s [-]   flow-area factor a(X) = min(1, X / (1 - s))
                           in [0, 0.9]                 instead of X (eq. 16)
eddy_current_lag           ``tau_eddy_ms`` [ms]        tau dF/dt = F_static(I) - F; F replaces
                           in [0, 10]                  (g1 + g2 I)^2 in eq. 10 and in the seat
                                                       release rule; F(0) = F_static(0) = (g1-)^2
supply_droop               ``source_resistance_ohm``   V_eff = V - R_s i: eq. 13 becomes
                           R_s [ohm] in [0, 1000]      Theta I' = 1 - (R_s/R) I - I - (l1 + l2 I) X'
current_decay              ``tau_off_ms`` [ms]         after the pulse tau_off di/dt = -i (back-EMF
                           in [0, 10]                  neglected in the flyback path) instead of
                                                       i = 0 at once; the branch switch at I_g
                                                       stays active while it decays
gap_dependent_force        ``gap_force_gain`` g [-]    F_em -> F_em (1 + g X) (static or lagged)
                           in [0, 10]
asymmetric_restitution     ``xi_seat_delta`` d [-]     xi_seat = xi + d, xi_stop = xi (eq. 12)
                           in (-xi, 1 - xi)
rail_pressure_drop         ``rail_compliance`` kappa   dp/dt = -kappa m_dot + (p_set - p) / tau_reg,
                           [bar/mg] in [0, 10]         tau_reg = :data:`RAIL_REGULATOR_TAU_MS`;
                                                       the sagging p drives the flow (eq. 15), the
                                                       gas force g3 P (eq. 10) and the release law
                                                       (eq. 17); every injection starts at p_set
=========================  ==========================  =============================================

After the pulse the run ends when the needle rests on the seat and nothing can lift it again:
with ``eddy_current_lag`` a lagged force that is still rising (towards a static force above
F_em(I0)) keeps the run going until it peaks or lifts the needle; a needle stuck open after the
pulse is an error only when no effect can still change the forces.

Also here: :func:`derived_plus` and :func:`with_fitted_minus`, the paper's eqs. 18-21 (the "+"
set follows the "-" set with L+/L- = 2.60 / 11.0 (Table 2) and I_g fixed).

Public API: :class:`GasParams`, :func:`simulate`, :func:`injected_mass_mg`, :func:`chart`,
:func:`full_open_rate_mg_per_ms`, :func:`release_current_A`, :func:`derived_plus`,
:func:`with_fitted_minus`, :func:`at_supply_voltage`, :data:`EFFECT_PARAMS`,
:data:`RAIL_REGULATOR_TAU_MS`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, replace
from typing import Callable, List, Optional, Sequence

import numpy as np
from scipy.integrate import solve_ivp

__all__ = [
    "Branch",
    "GasParams",
    "GasEvent",
    "GasResult",
    "simulate",
    "injected_mass_mg",
    "chart",
    "full_open_rate_mg_per_ms",
    "release_current_A",
    "derived_plus",
    "with_fitted_minus",
    "at_supply_voltage",
    "EFFECT_PARAMS",
    "RAIL_REGULATOR_TAU_MS",
    "PAPER_INDUCTANCE_RATIO",
    "PAPER",
]

FLIGHT, STICK, SEAT, STOP = "flight", "stick", "seat", "stop"

#: Regulator time constant of ``rail_pressure_drop`` [ms] (fixed, as the effect catalogue asks).
#: 5 ms: a pneumatic pressure regulator recovers within a few injections, slower than one
#: injection (1-6 ms), so the sag during a pulse shows.
RAIL_REGULATOR_TAU_MS = 5.0

#: L+ / L- of Table 2 (2.60 mH / 11.0 mH), the ratio of eqs. 18-21.
PAPER_INDUCTANCE_RATIO = 2.60 / 11.0

#: The effect parameters of the effect catalogue (gas table), in catalogue order; null value 0.
EFFECT_PARAMS = (
    "lift_saturation",
    "tau_eddy_ms",
    "source_resistance_ohm",
    "tau_off_ms",
    "gap_force_gain",
    "xi_seat_delta",
    "rail_compliance",
)

# Closed bounds of the effect parameters (xi_seat_delta: open bounds (-xi, 1 - xi), see below).
_EFFECT_BOUNDS = {
    "lift_saturation": (0.0, 0.9),
    "tau_eddy_ms": (0.0, 10.0),
    "source_resistance_ohm": (0.0, 1000.0),
    "tau_off_ms": (0.0, 10.0),
    "gap_force_gain": (0.0, 10.0),
    "rail_compliance": (0.0, 10.0),
}


@dataclass(frozen=True)
class Branch:
    """One magnetization branch of Fig. 7: eq. 10 force and eq. 13 circuit terms."""

    g1: float  # gamma_1, eq. 11
    g2: float  # gamma_2, eq. 11
    l1: float  # lambda_1, eq. 14
    l2: float  # lambda_2, eq. 14
    theta: float  # Theta = omega_n L / R, eq. 14


@dataclass(frozen=True)
class GasParams:
    """The paper set (Tables 2-5), air, 13 V, p_amb = 1 bar, every effect off.

    The dimensionless groups are those of the supply voltage ``supply_voltage_V``; that voltage
    and ``resistance_ohm`` only set the current scale V/R (I_g, I0 and the reported current in
    A, and R_s / R of ``supply_droop``): changing them alone does not recompute the groups
    (:func:`at_supply_voltage` does, for the same injector at another voltage). Every field
    may be changed (``dataclasses.replace``); :func:`with_fitted_minus` changes the fitted "-"
    groups with the "+" set following them.
    """

    f_n_Hz: float = 109.0  # Table 5 natural frequency -> omega_n = 2 pi f_n
    supply_voltage_V: float = 13.0  # section 3
    resistance_ohm: float = 5.40  # Table 2
    i_g_A: float = 1.00  # Table 2 current at the permeability change G (Fig. 7)
    x_max_mm: float = 0.300  # Table 2 needle lift (only for reporting lift in mm)
    minus: Branch = Branch(g1=0.0, g2=10.5, l1=0.0, l2=0.500, theta=1.40)  # "-" set, I < I_g
    plus: Branch = Branch(g1=3.34, g2=2.48, l1=0.0490, l2=0.0, theta=0.330)  # "+" set, I >= I_g
    zeta: float = 0.0500  # Table 4
    g3: float = 1.30  # Table 4, gamma_3 (S_eq)
    g4: float = 1.70  # Table 4, gamma_4 (friction F_fr)
    g5: float = -0.375  # Table 3, gamma_5 (S, spring preload)
    xi: float = 0.550  # Table 4, kinetic-energy ratio of eq. 12
    # Release current, eq. 17 with Table 1: i0 = sqrt(a + b (p - p_amb)[bar]) - c  [A]
    release_a_A2: float = 0.114
    release_b_A2_per_bar: float = 0.119
    release_c_A: float = 0.00
    p_amb_bar: float = 1.000  # pressures absolute, p_amb = 1 bar
    # Injected mass, eqs. 15-16: air, A_FO = 2.0 mm^2 (not in the paper; project default)
    a_fo_mm2: float = 2.0
    gas_constant_J_per_kgK: float = 287.0
    temperature_K: float = 293.0
    nu: float = 1.4
    # Zeno cut-off: a rebound slower than this (X' units) ends the cascade.
    rest_speed: float = 1e-6
    # ---- effects (the effect catalogue, gas table); null = 0 = off ----
    lift_saturation: float = 0.0  # s [-]: a(X) = min(1, X / (1 - s))
    tau_eddy_ms: float = 0.0  # [ms]: tau dF/dt = F_static(I) - F
    source_resistance_ohm: float = 0.0  # R_s [ohm]: V_eff = V - R_s i
    tau_off_ms: float = 0.0  # [ms]: after the pulse tau_off di/dt = -i
    gap_force_gain: float = 0.0  # g [-]: F_em (1 + g X)
    xi_seat_delta: float = 0.0  # d [-]: xi_seat = xi + d
    rail_compliance: float = 0.0  # kappa [bar/mg]: dp/dt = -kappa m_dot + (p_set - p)/tau_reg

    @property
    def omega_n(self) -> float:
        """Natural circular frequency [rad/s] (eq. 9)."""
        return 2.0 * math.pi * self.f_n_Hz

    @property
    def current_scale_A(self) -> float:
        """V / R [A], the current unit of eq. 9."""
        return self.supply_voltage_V / self.resistance_ohm

    @property
    def I_g(self) -> float:
        """Dimensionless switch current I_g = i_g / (V/R) (eq. 9)."""
        return self.i_g_A / self.current_scale_A

    @property
    def f_nu(self) -> float:
        """Choked-flow function f(nu) of eq. 15."""
        nu = self.nu
        return math.sqrt(nu * (2.0 / (nu + 1.0)) ** ((nu + 1.0) / (nu - 1.0)))

    @property
    def critical_pressure_ratio(self) -> float:
        """p / p_amb above which the nozzle flow is choked (validity of eq. 15)."""
        nu = self.nu
        return ((nu + 1.0) / 2.0) ** (nu / (nu - 1.0))

    @property
    def effects(self) -> dict:
        """The effect parameters that are on (not at their null value 0)."""
        return {k: getattr(self, k) for k in EFFECT_PARAMS if getattr(self, k) != 0.0}


PAPER = GasParams()


def derived_plus(params: GasParams = PAPER,
                 inductance_ratio: float = PAPER_INDUCTANCE_RATIO) -> GasParams:
    """The "+" set derived from the "-" set by eqs. 18-21 with r = L+/L-:

    g1+ = g2- (1 - r) I_g (eq. 18), l1+ = l2- I_g r (eq. 19), Theta+ = Theta- r (eq. 20),
    g2+ = g2- r (eq. 21), l2+ = 0 (eq. 18; the paper's c1- = 0 also gives g1- = l1- = 0).

    For the paper set this gives g1+ = 3.3306, g2+ = 2.4818, l1+ = 0.049091, Theta+ = 0.33091
    (Table 3 prints 3.34, 2.48, 0.0490, 0.330): the EM force is then continuous at I_g.
    """
    r = float(inductance_ratio)
    if not (math.isfinite(r) and 0.0 < r <= 1.0):
        raise ValueError(f"inductance_ratio = {inductance_ratio!r}: allowed range is (0, 1]")
    m = params.minus
    I_g = params.I_g
    plus = Branch(g1=m.g2 * (1.0 - r) * I_g, g2=m.g2 * r, l1=m.l2 * I_g * r, l2=0.0,
                  theta=m.theta * r)
    return replace(params, plus=plus)


def with_fitted_minus(params: GasParams, g2_minus: float, theta_minus: float, l2_minus: float,
                      plus: str = "scaled") -> GasParams:
    """Set the fitted "-" groups gamma2-, Theta-, lambda2- (Table 4; the paper's calibration
    freed them) and let the "+" set follow through eqs. 18-21 with L+/L- and I_g fixed.

    Eqs. 18-21 make g1+ and g2+ proportional to g2-, lambda1+ to lambda2- and Theta+ to
    Theta-, the factors depending on L+/L- and I_g only. ``plus`` chooses which factors:

    - ``"scaled"`` (default): the factors of ``params`` itself, i.e. each "+" group is
      multiplied by the ratio new/old of the "-" group it is proportional to. Exact eqs. 18-21
      for a set that satisfies them (:func:`derived_plus`), and for the paper set it keeps
      Table 3's printed "+" values at the paper's "-" values (continuous in the fitted groups,
      ``with_fitted_minus(PAPER, 10.5, 1.40, 0.500) == PAPER``). An old "-" value of 0 leaves
      its "+" groups unchanged (no ratio to follow).
    - ``"derived"``: the factors of eqs. 18-21 with Table 2's L+/L- = 2.60 / 11.0 and the set's
      I_g (:func:`derived_plus` of the new "-" set); for the paper set at the paper's "-"
      values this is not Table 3 (g1+ = 3.3306 instead of 3.34).
    """
    for name, v in (("g2_minus", g2_minus), ("theta_minus", theta_minus), ("l2_minus", l2_minus)):
        if not (isinstance(v, numbers.Real) and math.isfinite(v)):
            raise ValueError(f"{name} = {v!r}: must be a finite number")
    if theta_minus <= 0.0:
        raise ValueError(f"theta_minus = {theta_minus}: must be > 0")
    m_new = replace(params.minus, g2=float(g2_minus), theta=float(theta_minus), l2=float(l2_minus))
    if plus == "derived":
        return derived_plus(replace(params, minus=m_new))
    if plus != "scaled":
        raise ValueError(f"plus = {plus!r}; allowed: 'scaled', 'derived'")

    def follow(value: float, old: float, new: float) -> float:
        return value * (new / old) if old != 0.0 else value

    m, p = params.minus, params.plus
    p_new = replace(
        p,
        g1=follow(p.g1, m.g2, m_new.g2),
        g2=follow(p.g2, m.g2, m_new.g2),
        l1=follow(p.l1, m.l2, m_new.l2),
        theta=follow(p.theta, m.theta, m_new.theta),
    )
    return replace(params, minus=m_new, plus=p_new)


def at_supply_voltage(params: GasParams, supply_voltage_V: float) -> GasParams:
    """The same physical injector at another supply voltage V': the groups that contain V are
    recomputed, the others stay. From eq. 11, gamma2 = c2 (V/R) / sqrt(k x_max) grows with V;
    from eq. 13 written in SI (L di/dt = V - R i - (e1 + e2 i) dx/dt, divided by V with
    I = i R / V), lambda1 = e1 x_max omega_n / V falls with V and lambda2 = e2 x_max omega_n / R
    does not change; I_g = i_g R / V follows from ``i_g_A`` itself. The release law (eq. 17, in
    A) and everything else stay. Use it for data at another voltage: jetcore reads a
    ``supply_voltage_V`` condition the same way (its groups go through the physics)."""
    v = float(supply_voltage_V)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"supply_voltage_V = {supply_voltage_V!r}: must be > 0")
    k = v / params.supply_voltage_V

    def scale(b: Branch) -> Branch:
        return replace(b, g2=b.g2 * k, l1=b.l1 / k)

    return replace(params, supply_voltage_V=v, minus=scale(params.minus), plus=scale(params.plus))


@dataclass(frozen=True)
class GasEvent:
    """One discrete event of the hybrid run (times from the start of the electrical pulse)."""

    t_ms: float
    kind: str
    X: float
    Xp: float
    I: float


@dataclass
class GasResult:
    """Trajectory of one injection. Arrays hold every accepted solver step of every segment
    (both the pre- and post-event state at an event time), or the requested samples."""

    t_ms: np.ndarray
    X: np.ndarray  # dimensionless lift x / x_max
    Xp: np.ndarray  # dX/dtheta
    I: np.ndarray  # dimensionless current i / (V/R)
    mass_mg: np.ndarray  # injected mass so far (eq. 16)
    events: List[GasEvent]
    injected_mass_mg: float
    n_segments: int
    nfev: int
    params: GasParams = field(repr=False)
    #: The lagged EM force F (``eddy_current_lag``, dimensionless, before the gap factor);
    #: None while the effect is off.
    lagged_force: Optional[np.ndarray] = None
    #: Rail pressure [bar absolute] (``rail_pressure_drop``; the set pressure while it is off).
    rail_pressure_bar: Optional[np.ndarray] = None

    @property
    def current_A(self) -> np.ndarray:
        return self.I * self.params.current_scale_A

    @property
    def lift_mm(self) -> np.ndarray:
        return self.X * self.params.x_max_mm

    def event_kinds(self) -> List[str]:
        return [e.kind for e in self.events]


def release_current_A(pressure_bar: float, params: GasParams = PAPER) -> float:
    """Eq. 17 with Table 1 for every pressure (closed-seat hold): the largest current for which
    the needle stays closed, i0 = sqrt(a + b (p - p_amb)[bar]) - c."""
    dp = pressure_bar - params.p_amb_bar
    return math.sqrt(params.release_a_A2 + params.release_b_A2_per_bar * dp) - params.release_c_A


def mass_per_J_mg(pressure_bar: float, params: GasParams = PAPER) -> float:
    """Eq. 16 prefactor: mass [mg] per unit of integral X dtheta."""
    p_pa = pressure_bar * 1e5
    a_fo_m2 = params.a_fo_mm2 * 1e-6
    kg = a_fo_m2 * p_pa / math.sqrt(params.gas_constant_J_per_kgK * params.temperature_K)
    return kg * params.f_nu / params.omega_n * 1e6


def full_open_rate_mg_per_ms(pressure_bar: float, params: GasParams = PAPER) -> float:
    """Eq. 15 at X = 1: A_FO p f(nu) / sqrt(R' T), in mg/ms (1 kg/s = 1000 mg/ms)."""
    p_pa = pressure_bar * 1e5
    kg_per_s = (params.a_fo_mm2 * 1e-6) * p_pa * params.f_nu / math.sqrt(
        params.gas_constant_J_per_kgK * params.temperature_K
    )
    return kg_per_s * 1e3


def _validate(injection_time_ms: float, pressure_bar: float, params: GasParams, rtol, atol):
    if not (isinstance(injection_time_ms, numbers.Real) and math.isfinite(injection_time_ms)):
        raise ValueError(f"injection_time_ms = {injection_time_ms!r}: must be a finite number")
    if not 0.0 <= injection_time_ms <= 1000.0:
        raise ValueError(f"injection_time_ms = {injection_time_ms}: allowed range is [0, 1000] ms")
    if not (isinstance(pressure_bar, numbers.Real) and math.isfinite(pressure_bar)):
        raise ValueError(f"pressure_bar = {pressure_bar!r}: must be a finite number")
    p_min = params.critical_pressure_ratio * params.p_amb_bar
    if not p_min <= pressure_bar <= 1000.0:
        raise ValueError(
            f"pressure_bar = {pressure_bar}: allowed range is [{p_min:.4f}, 1000] bar absolute "
            "(eq. 15 assumes choked flow, p / p_amb >= ((nu+1)/2)^(nu/(nu-1)))"
        )
    if not (0.0 < rtol < 1.0) or not (0.0 < atol < 1.0):
        raise ValueError(f"rtol = {rtol}, atol = {atol}: both must lie in (0, 1)")
    for name, (lo, hi) in _EFFECT_BOUNDS.items():
        v = getattr(params, name)
        if not (isinstance(v, numbers.Real) and math.isfinite(v) and lo <= v <= hi):
            raise ValueError(f"{name} = {v!r}: allowed range is [{lo}, {hi}] (null 0)")
    d = params.xi_seat_delta
    if not (isinstance(d, numbers.Real) and math.isfinite(d)
            and (d == 0.0 or -params.xi < d < 1.0 - params.xi)):
        raise ValueError(
            f"xi_seat_delta = {d!r}: allowed range is ({-params.xi}, {1.0 - params.xi}) "
            "(xi_seat = xi + d must stay in (0, 1))"
        )


def _event(fn: Callable, direction: float, name: str) -> Callable:
    fn.terminal = True
    fn.direction = direction
    fn.__name__ = name
    return fn


def simulate(
    injection_time_ms: float,
    pressure_bar: float = 9.0,
    params: Optional[GasParams] = None,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    method: str = "DOP853",
    sample_ms: Optional[Sequence[float]] = None,
    max_closing_time_ms: float = 200.0,
) -> GasResult:
    """Simulate one injection from the needle resting closed with I = 0 at t = 0.

    The supply is on for ``injection_time_ms``; then I = 0 at once (paper section 1), or the
    decay of ``current_decay``. ``pressure_bar`` is the (set) rail pressure. The run ends when
    the needle rests closed after the pulse and nothing can lift it again. ``sample_ms``
    (optional, increasing) returns the trajectory on that grid (dense output of each segment,
    right-continuous at events) instead of the solver steps. Raises ``RuntimeError`` if the
    needle is still moving or stuck open ``max_closing_time_ms`` after the pulse.
    """
    p = PAPER if params is None else params
    _validate(injection_time_ms, pressure_bar, p, rtol, atol)

    P = pressure_bar / p.p_amb_bar
    sqrt_xi = math.sqrt(p.xi)
    sqrt_xi_seat = math.sqrt(p.xi + p.xi_seat_delta)  # asymmetric_restitution (= sqrt_xi at 0)
    g3P_g5 = p.g3 * P - p.g5  # gas + preload term of eq. 10 (positive = closing)
    I_g = p.I_g
    ms_per_theta = 1e3 / p.omega_n
    theta_off = injection_time_ms / ms_per_theta
    theta_max = theta_off + max_closing_time_ms / ms_per_theta

    # ----- effects: flags and their dimensionless constants -----
    saturating = p.lift_saturation > 0.0
    area_gain = 1.0 / (1.0 - p.lift_saturation)
    eddy = p.tau_eddy_ms > 0.0
    inv_tau_eddy = ms_per_theta / p.tau_eddy_ms if eddy else 0.0  # 1 / tau in theta units
    droop = p.source_resistance_ohm / p.resistance_ohm  # R_s / R
    decay = p.tau_off_ms > 0.0
    inv_tau_off = ms_per_theta / p.tau_off_ms if decay else 0.0
    gap = p.gap_force_gain
    rail = p.rail_compliance > 0.0
    # dPi/dtheta = -kappa m_dot_full(p_set) a Pi / p_set * (ms per theta) + (1 - Pi) / tau_reg:
    # kappa [bar/mg] * [mg/ms] / [bar] = 1/ms.
    rail_drain = p.rail_compliance * full_open_rate_mg_per_ms(pressure_bar, p) / pressure_bar \
        * ms_per_theta
    inv_tau_reg = ms_per_theta / RAIL_REGULATOR_TAU_MS
    iF = 4 if eddy else None  # index of the lagged force
    iPi = 4 + int(eddy) if rail else None  # index of the rail pressure ratio
    n_state = 4 + int(eddy) + int(rail)
    plain = not (saturating or eddy or droop or gap or rail)  # the base model's expressions

    def fem(I: float, b: Branch) -> float:
        return (b.g1 + b.g2 * I) ** 2  # eq. 6 / eq. 10 first term

    def fem_I0(p_bar: float) -> float:
        """F_em(I0) at rail pressure p_bar (eq. 17, Table 1, on the branch that I0 falls on)."""
        dp = p_bar - p.p_amb_bar
        i0 = max(math.sqrt(max(p.release_a_A2 + p.release_b_A2_per_bar * dp, 0.0))
                 - p.release_c_A, 0.0)
        I0 = i0 / p.current_scale_A
        return fem(I0, p.plus if I0 >= I_g else p.minus)

    # Closed-seat hold: leave the seat only when the static EM force reaches F_em(I0) (eq. 17,
    # Table 1, on the branch that I0 falls on) AND the free-flight net force at X = 0 exceeds g4.
    # Both are conditions on F_em alone: F_em > max(F_em(I0), g3 P - g5 + g4).
    I0 = release_current_A(pressure_bar, p) / p.current_scale_A
    fem_release = max(fem(I0, p.plus if I0 >= I_g else p.minus), g3P_g5 + p.g4)

    # ----- forces with effects (used only when some effect is on; `plain` keeps the base) -----
    def em_seat(yy, b: Branch) -> float:
        """EM force on the needle at X = 0 (the gap factor is 1 there): static or lagged."""
        return yy[iF] if eddy else fem(yy[2], b)

    def em(yy, b: Branch) -> float:
        f = yy[iF] if eddy else fem(yy[2], b)
        return f * (1.0 + gap * yy[0]) if gap else f

    def closing(yy) -> float:
        """g3 P Pi - g5: gas force at the (sagging) rail pressure plus the preload term."""
        return p.g3 * P * yy[iPi] - p.g5 if rail else g3P_g5

    def release_margin(yy, b: Branch) -> float:
        """> 0 when the needle leaves the seat: min(F_em - F_em(I0(p)), F_net(X=0) - g4)."""
        F0 = em_seat(yy, b)
        if not rail:
            return F0 - fem_release
        return min(F0 - fem_I0(pressure_bar * yy[iPi]), F0 - closing(yy) - p.g4)

    def release_threshold(yy) -> float:
        """F_em(I0) at the current rail pressure (the force a rising lagged force must beat)."""
        return fem_I0(pressure_bar * yy[iPi]) if rail else fem_I0(pressure_bar)

    # Mutable hybrid state.
    y = np.zeros(n_state)
    if eddy:
        y[iF] = fem(0.0, p.minus)  # F(0) = F_static(I = 0)
    if rail:
        y[iPi] = 1.0  # every injection starts at the set pressure
    mode = SEAT
    s = 0.0  # direction of motion in FLIGHT (+1 / -1)
    branch = p.minus
    pulse_on = theta_off > 0.0
    t = 0.0

    events: List[GasEvent] = []
    seg_t: List[np.ndarray] = []
    seg_y: List[np.ndarray] = []
    samples = None if sample_ms is None else np.asarray(sample_ms, dtype=float) / ms_per_theta
    sample_out = None if samples is None else np.full((n_state, samples.size), np.nan)
    n_segments = 0
    nfev = 0

    def record(kind: str):
        events.append(GasEvent(t * ms_per_theta, kind, float(y[0]), float(y[1]), float(y[2])))

    def net_force(X: float, Xp: float, I: float) -> float:
        """Eq. 10 right-hand side without the friction term (base model)."""
        return fem(I, branch) - g3P_g5 - X - 2.0 * p.zeta * Xp

    def net_force_at(X: float) -> float:
        """Eq. 10 without friction at the current state y, at lift X and X' = 0."""
        if plain:
            return net_force(X, 0.0, y[2])
        yy = y.copy()
        yy[0] = X
        return em(yy, branch) - closing(yy) - X

    def forces_can_change() -> bool:
        """After the pulse: can the forces on a needle at rest still change?"""
        return eddy or (decay and y[2] != 0.0) or rail

    def can_rise() -> bool:
        """After the pulse on the seat: a lagged force still rising towards a static force
        that exceeds F_em(I0) may lift the needle again."""
        if not eddy:
            return False
        target = fem(y[2], branch)
        return y[iF] < target and target > release_threshold(y)

    def settle() -> bool:
        """Apply the mode transitions that hold at the restart point itself (not crossings).
        Returns True when the run is over (resting closed after the pulse)."""
        nonlocal mode, s
        if mode == SEAT:
            y[0] = 0.0
            y[1] = 0.0
            if (pulse_on or eddy or decay) and (
                fem(y[2], branch) > fem_release if plain else release_margin(y, branch) > 0.0
            ):
                mode, s = FLIGHT, 1.0
                record("release")
            elif not pulse_on and not can_rise():
                return True
        elif mode == STOP:
            y[0] = 1.0
            y[1] = 0.0
            if net_force_at(1.0) < -p.g4:
                mode, s = FLIGHT, -1.0
                record("leave_stop")
        elif mode == STICK:
            y[1] = 0.0
            F = net_force_at(y[0])
            if abs(F) > p.g4:
                mode, s = FLIGHT, math.copysign(1.0, F)
                record("slip_up" if F > 0 else "slip_down")
            elif not pulse_on and not forces_can_change():
                raise RuntimeError(
                    f"needle stuck open at X = {y[0]:.6g} after the pulse (|F| = {abs(F):.6g} <= "
                    f"g4 = {p.g4}): at pressure_bar = {pressure_bar} the closing force cannot "
                    "overcome the friction"
                )
        return False

    def end_pulse():
        nonlocal pulse_on, branch
        pulse_on = False
        if not decay:
            y[2] = 0.0  # "instantaneous drop" of the current (section 1)
            branch = p.minus
        record("pulse_end")

    while True:
        if settle():
            record("end")
            break
        t_bound = theta_off if pulse_on else theta_max
        if t >= t_bound:  # the pulse ends exactly at the restart point
            if pulse_on:
                end_pulse()
                continue
            raise RuntimeError(
                f"needle not closed {max_closing_time_ms} ms after the pulse (mode {mode})"
            )

        b = branch
        on = pulse_on
        mode_now, s_now = mode, s
        zeta2 = 2.0 * p.zeta
        moving = mode_now == FLIGHT

        # ----- right-hand side of the current mode -----
        if plain and moving:
            fric = p.g4 * s_now

            def rhs(_t, yy, b=b, on=on, fric=fric):
                X, Xp, I, _ = yy[:4]
                acc = (b.g1 + b.g2 * I) ** 2 - g3P_g5 - X - zeta2 * Xp - fric  # eq. 10
                if on:
                    dI = (1.0 - I - (b.l1 + b.l2 * I) * Xp) / b.theta  # eq. 13
                else:
                    dI = -I * inv_tau_off if decay else 0.0
                return [Xp, acc, dI, X]

        elif plain:

            def rhs(_t, yy, b=b, on=on):
                X, _, I, _ = yy[:4]
                if on:
                    dI = (1.0 - I) / b.theta  # eq. 13 with X' = 0
                else:
                    dI = -I * inv_tau_off if decay else 0.0
                return [0.0, 0.0, dI, X]

        else:
            fric = p.g4 * s_now if moving else 0.0

            def rhs(_t, yy, b=b, on=on, fric=fric, moving=moving):
                X, Xp, I = yy[0], yy[1], yy[2]
                pr = yy[iPi] if rail else 1.0
                out = [0.0] * n_state
                if moving:
                    out[0] = Xp
                    out[1] = em(yy, b) - closing(yy) - X - zeta2 * Xp - fric  # eq. 10
                    emf = (b.l1 + b.l2 * I) * Xp
                else:
                    emf = 0.0
                if on:
                    out[2] = (1.0 - droop * I - I - emf) / b.theta  # eq. 13, supply_droop
                elif decay:
                    out[2] = -I * inv_tau_off  # current_decay
                a = min(1.0, X * area_gain) if saturating else X  # lift_saturated_flow
                out[3] = a * pr  # eq. 16 at the (sagging) rail pressure
                if eddy:
                    out[iF] = (fem(I, b) - yy[iF]) * inv_tau_eddy  # eddy_current_lag
                if rail:
                    out[iPi] = -rail_drain * a * pr + (1.0 - pr) * inv_tau_reg
                return out

        # ----- terminal events of the current mode -----
        evs = []
        if mode_now == FLIGHT:
            evs.append(_event(lambda _t, yy: yy[0], -1.0, "seat"))
            evs.append(_event(lambda _t, yy: yy[0] - 1.0, 1.0, "stop"))
            evs.append(_event(lambda _t, yy: yy[1], -s_now, "velocity_zero"))
        elif mode_now == STICK:
            if plain:
                evs.append(_event(
                    lambda _t, yy, b=b: fem(yy[2], b) - g3P_g5 - yy[0] - p.g4, 1.0, "slip_up"))
                evs.append(_event(
                    lambda _t, yy, b=b: fem(yy[2], b) - g3P_g5 - yy[0] + p.g4, -1.0, "slip_down"))
            else:
                evs.append(_event(
                    lambda _t, yy, b=b: em(yy, b) - closing(yy) - yy[0] - p.g4, 1.0, "slip_up"))
                evs.append(_event(
                    lambda _t, yy, b=b: em(yy, b) - closing(yy) - yy[0] + p.g4, -1.0, "slip_down"))
        elif mode_now == SEAT and (on or eddy):
            if plain:
                evs.append(_event(lambda _t, yy, b=b: fem(yy[2], b) - fem_release, 1.0, "release"))
            else:
                evs.append(_event(lambda _t, yy, b=b: release_margin(yy, b), 1.0, "release"))
            if not on:  # eddy after the pulse: the lagged force stops rising
                evs.append(_event(lambda _t, yy, b=b: fem(yy[2], b) - yy[iF], -1.0, "force_peak"))
        elif mode_now == STOP:
            if plain:
                evs.append(_event(
                    lambda _t, yy, b=b: fem(yy[2], b) - g3P_g5 - 1.0 + p.g4, -1.0, "leave_stop"))
            else:
                evs.append(_event(
                    lambda _t, yy, b=b: em(yy, b) - closing(yy) - 1.0 + p.g4, -1.0, "leave_stop"))
        if on or decay:  # magnetization branch switch at I_g (Fig. 7); watch only the way out
            if b is p.minus:
                if on:
                    evs.append(_event(lambda _t, yy: yy[2] - I_g, 1.0, "branch_plus"))
            else:
                evs.append(_event(lambda _t, yy: yy[2] - I_g, -1.0, "branch_minus"))

        # An event function that is exactly zero at the restart point (X = 0 after a seat
        # impact, X' = 0 after a reversal) is only found at the restart point again if the whole
        # excursion fits into the first step (brentq returns a zero bracket end). Bound the
        # step by the time to the apex when the acceleration opposes the motion, and retry
        # with smaller steps if that still happens.
        y0 = y.copy()
        zero_at_start = [abs(e(t, y0)) == 0.0 for e in evs]
        max_step = np.inf
        if mode_now == FLIGHT and y0[1] != 0.0:
            acc0 = rhs(t, y0)[1]
            if acc0 * y0[1] < 0.0:
                max_step = 0.5 * abs(y0[1] / acc0)
        spurious = False
        for _attempt in range(16):
            sol = solve_ivp(
                rhs,
                (t, t_bound),
                y0,
                method=method,
                rtol=rtol,
                atol=atol,
                events=evs,
                max_step=max_step,
                dense_output=samples is not None,
            )
            nfev += sol.nfev
            if sol.status == -1:
                raise RuntimeError(f"solve_ivp failed at theta = {t}: {sol.message}")
            fired = [k for k, te in enumerate(sol.t_events) if len(te)]
            spurious = (
                sol.status == 1 and zero_at_start[fired[0]] and sol.t_events[fired[0]][0] <= t
            )
            if not spurious:
                break
            span = t_bound - t if not np.isfinite(max_step) else max_step
            max_step = span / 100.0
        n_segments += 1

        t_new = float(sol.t[-1])
        seg_t.append(sol.t)
        seg_y.append(sol.y)
        if samples is not None and t_new > t:
            sel = (samples >= t) & (samples < t_new)
            if sel.any():
                sample_out[:, sel] = sol.sol(samples[sel])
        t = t_new
        y = sol.y[:, -1].copy()

        if sol.status == 0:  # reached t_bound: pulse end (or the closing-time limit)
            if pulse_on:
                end_pulse()
                continue
            raise RuntimeError(
                f"needle not closed {max_closing_time_ms} ms after the pulse (mode {mode})"
            )

        name = evs[fired[0]].__name__
        if spurious:
            # Unresolvable at round-off level: the motion ends where it started.
            if name == "velocity_zero":
                y[1] = 0.0
                mode = STICK
                record("stick")
                continue
            if name in ("seat", "stop"):
                y[1] = 0.0
                mode = SEAT if name == "seat" else STOP
                record("rest_" + name)
                continue

        if name in ("seat", "stop"):
            # The root is X = 0 (or 1) up to brentq's round-off: store the contact position.
            seg_y[-1][0, -1] = 0.0 if name == "seat" else 1.0
        if name == "seat":  # eq. 12 at X = 0 (xi_seat = xi + d, asymmetric_restitution)
            y[0] = 0.0
            rebound = -sqrt_xi_seat * y[1]
            record("impact_seat")
            if rebound < p.rest_speed:
                y[1] = 0.0
                mode = SEAT
                record("rest_seat")
            else:
                y[1] = rebound
                mode, s = FLIGHT, 1.0
        elif name == "stop":  # eq. 12 at X = 1
            y[0] = 1.0
            rebound = -sqrt_xi * y[1]
            record("impact_stop")
            if -rebound < p.rest_speed:
                y[1] = 0.0
                mode = STOP
                record("rest_stop")
            else:
                y[1] = rebound
                mode, s = FLIGHT, -1.0
        elif name == "velocity_zero":
            y[1] = 0.0
            F = net_force_at(y[0])
            if abs(F) <= p.g4:
                mode = STICK
                record("stick")
            else:
                mode, s = FLIGHT, math.copysign(1.0, F)
                record("reversal")
        elif name == "branch_plus":
            branch = p.plus
            record("branch_plus")
        elif name == "branch_minus":
            branch = p.minus
            record("branch_minus")
        elif name == "release":
            mode, s = FLIGHT, 1.0
            y[1] = 0.0
            record("release")
        elif name == "force_peak":
            record("force_peak")  # settle() ends the run unless the needle can still rise
        elif name in ("slip_up", "slip_down"):
            mode, s = FLIGHT, (1.0 if name == "slip_up" else -1.0)
            y[1] = 0.0
            record(name)
        elif name == "leave_stop":
            mode, s = FLIGHT, -1.0
            y[1] = 0.0
            record("leave_stop")
        else:  # pragma: no cover - every event above is handled
            raise AssertionError(name)

    k_mass = mass_per_J_mg(pressure_bar, p)
    if samples is not None:
        tt = samples
        yy = sample_out
        yy[:, samples >= t] = y[:, None]  # resting closed from the end of the run on
        # Dense output next to a contact event can be a round-off outside the stops.
        yy[0] = np.clip(yy[0], 0.0, 1.0)
    else:  # every segment's steps, then the final (post-event, resting) state
        tt = np.concatenate(seg_t + [np.array([t])])
        yy = np.concatenate(seg_y + [y[:, None]], axis=1)
    return GasResult(
        t_ms=tt * ms_per_theta,
        X=yy[0],
        Xp=yy[1],
        I=yy[2],
        mass_mg=k_mass * yy[3],
        events=events,
        injected_mass_mg=k_mass * float(y[3]),
        n_segments=n_segments,
        nfev=nfev,
        params=p,
        lagged_force=yy[iF] if eddy else None,
        rail_pressure_bar=pressure_bar * (yy[iPi] if rail else np.ones_like(tt)),
    )


def injected_mass_mg(
    injection_time_ms: float,
    pressure_bar: float = 9.0,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    params: Optional[GasParams] = None,
    method: str = "DOP853",
) -> float:
    """Injected mass of one injection [mg] (eq. 16, integrated until the needle rests closed)."""
    return simulate(
        injection_time_ms, pressure_bar, params=params, rtol=rtol, atol=atol, method=method
    ).injected_mass_mg


def chart(
    times_ms: Sequence[float],
    pressure_bar: float = 9.0,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    params: Optional[GasParams] = None,
    method: str = "DOP853",
) -> np.ndarray:
    """Injected-mass chart [mg] for the given injection times [ms] (the paper's Fig. 5/11).
    Serial; :func:`reference.tables.gas_chart_table` runs pulses in parallel processes."""
    return np.array(
        [injected_mass_mg(tm, pressure_bar, rtol, atol, params, method) for tm in times_ms]
    )
