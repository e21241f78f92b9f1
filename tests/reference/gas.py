"""Independent pure-Python reference of the gas-injector base model (paper 001).

Source: Cammalleri, Pipitone, Beccari, Genchi, "A mathematical model for the prediction of the
injected mass diagram of a S.I. engine gas injector" (``/work/shared/seeds/001_*.txt``), as this
project reads it in ``/work/shared/spec/gas-injector.md`` ("spec" below). Written from the paper
and the spec only, without looking at the Rust model, so that it can serve as a cross-check of
``jetcore`` and as the named baseline in the benchmarks. It uses nothing from ``jetcore``.

Dimensionless form (paper eqs. 9-16; theta = omega_n t, X = x / x_max, I = i / (V/R)).
State ``y = [X, X', I, J]`` with ``J = integral of X dtheta`` (for eq. 16).

The hybrid model is a loop of ``scipy.integrate.solve_ivp`` segments. Each segment runs in one
*mode* with a smooth right-hand side and ends at the first terminal event; the event is applied
(impact, branch switch, stick, release, ...) and a fresh segment starts. Modes:

- ``FLIGHT``: eq. 10 with the discrete direction ``s`` (+1 up, -1 down; sign(0) never appears)
  and eq. 13 for the current.
- ``STICK``: Coulomb stick at X' = 0 between the stops while |F| <= g4 (spec "Friction").
- ``SEAT``: resting closed at X = 0; leaves only under the closed-seat hold rule (spec).
- ``STOP``: resting at the lift stop X = 1 while F >= -g4 (spec "Friction").

Public API: :class:`GasParams`, :func:`simulate`, :func:`injected_mass_mg`, :func:`chart`,
:func:`full_open_rate_mg_per_ms`, :func:`release_current_A`.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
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
    "PAPER",
]

FLIGHT, STICK, SEAT, STOP = "flight", "stick", "seat", "stop"


@dataclass(frozen=True)
class Branch:
    """One magnetization branch of Fig. 7 (spec table): eq. 10 force and eq. 13 circuit terms."""

    g1: float  # gamma_1, eq. 11
    g2: float  # gamma_2, eq. 11
    l1: float  # lambda_1, eq. 14
    l2: float  # lambda_2, eq. 14
    theta: float  # Theta = omega_n L / R, eq. 14


@dataclass(frozen=True)
class GasParams:
    """The paper set exactly as the spec's table (Tables 2-5), air, 13 V, p_amb = 1 bar.

    The dimensionless groups are those of the 13 V supply; ``supply_voltage_V`` and
    ``resistance_ohm`` only set the current scale V/R (I_g, I_0 and the reported current in A).
    """

    f_n_Hz: float = 109.0  # Table 5 natural frequency -> omega_n = 2 pi f_n
    supply_voltage_V: float = 13.0  # section 3 / spec "Scales"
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
    p_amb_bar: float = 1.000  # spec: pressures absolute, p_amb = 1 bar
    # Injected mass, eqs. 15-16 (spec "Injected mass"): air, A_FO = 2.0 mm^2 (project default)
    a_fo_mm2: float = 2.0
    gas_constant_J_per_kgK: float = 287.0
    temperature_K: float = 293.0
    nu: float = 1.4
    # Zeno cut-off (spec "Stops"): a rebound slower than this (X' units) ends the cascade.
    rest_speed: float = 1e-6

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


PAPER = GasParams()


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

    @property
    def current_A(self) -> np.ndarray:
        return self.I * self.params.current_scale_A

    @property
    def lift_mm(self) -> np.ndarray:
        return self.X * self.params.x_max_mm

    def event_kinds(self) -> List[str]:
        return [e.kind for e in self.events]


def release_current_A(pressure_bar: float, params: GasParams = PAPER) -> float:
    """Eq. 17 with Table 1 for every pressure (spec "Closed-seat hold"): the largest current
    for which the needle stays closed, i0 = sqrt(a + b (p - p_amb)[bar]) - c."""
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

    The supply is on for ``injection_time_ms``; then I = 0 at once (spec). The run ends when the
    needle rests closed after the pulse. ``sample_ms`` (optional, increasing) returns the
    trajectory on that grid (dense output of each segment, right-continuous at events) instead of
    the solver steps. Raises ``RuntimeError`` if the needle is still moving or stuck open
    ``max_closing_time_ms`` after the pulse.
    """
    p = PAPER if params is None else params
    _validate(injection_time_ms, pressure_bar, p, rtol, atol)

    P = pressure_bar / p.p_amb_bar
    sqrt_xi = math.sqrt(p.xi)
    g3P_g5 = p.g3 * P - p.g5  # gas + preload term of eq. 10 (positive = closing)
    I_g = p.I_g
    ms_per_theta = 1e3 / p.omega_n
    theta_off = injection_time_ms / ms_per_theta
    theta_max = theta_off + max_closing_time_ms / ms_per_theta

    def fem(I: float, b: Branch) -> float:
        return (b.g1 + b.g2 * I) ** 2  # eq. 6 / eq. 10 first term

    # Closed-seat hold: leave the seat only when the static EM force reaches F_em(I0) (eq. 17,
    # Table 1, on the branch that I0 falls on) AND the free-flight net force at X = 0 exceeds g4.
    # Both are conditions on F_em alone: F_em > max(F_em(I0), g3 P - g5 + g4).
    I0 = release_current_A(pressure_bar, p) / p.current_scale_A
    fem_release = max(fem(I0, p.plus if I0 >= I_g else p.minus), g3P_g5 + p.g4)

    # Mutable hybrid state.
    y = np.zeros(4)
    mode = SEAT
    s = 0.0  # direction of motion in FLIGHT (+1 / -1)
    branch = p.minus
    pulse_on = theta_off > 0.0
    t = 0.0

    events: List[GasEvent] = []
    seg_t: List[np.ndarray] = []
    seg_y: List[np.ndarray] = []
    samples = None if sample_ms is None else np.asarray(sample_ms, dtype=float) / ms_per_theta
    sample_out = None if samples is None else np.full((4, samples.size), np.nan)
    n_segments = 0
    nfev = 0

    def record(kind: str):
        events.append(GasEvent(t * ms_per_theta, kind, float(y[0]), float(y[1]), float(y[2])))

    def net_force(X: float, Xp: float, I: float) -> float:
        """Eq. 10 right-hand side without the friction term."""
        return fem(I, branch) - g3P_g5 - X - 2.0 * p.zeta * Xp

    def settle() -> bool:
        """Apply the mode transitions that hold at the restart point itself (not crossings).
        Returns True when the run is over (resting closed after the pulse)."""
        nonlocal mode, s
        if mode == SEAT:
            y[0] = 0.0
            y[1] = 0.0
            if pulse_on and fem(y[2], branch) > fem_release:
                mode, s = FLIGHT, 1.0
                record("release")
            elif not pulse_on:
                return True
        elif mode == STOP:
            y[0] = 1.0
            y[1] = 0.0
            if net_force(1.0, 0.0, y[2]) < -p.g4:
                mode, s = FLIGHT, -1.0
                record("leave_stop")
        elif mode == STICK:
            y[1] = 0.0
            F = net_force(y[0], 0.0, y[2])
            if abs(F) > p.g4:
                mode, s = FLIGHT, math.copysign(1.0, F)
                record("slip_up" if F > 0 else "slip_down")
            elif not pulse_on:
                raise RuntimeError(
                    f"needle stuck open at X = {y[0]:.6g} after the pulse (|F| = {abs(F):.6g} <= "
                    f"g4 = {p.g4}): at pressure_bar = {pressure_bar} the closing force cannot "
                    "overcome the friction"
                )
        return False

    while True:
        if settle():
            record("end")
            break
        t_bound = theta_off if pulse_on else theta_max
        if t >= t_bound:  # the pulse ends exactly at the restart point
            if pulse_on:
                pulse_on = False
                y[2] = 0.0
                branch = p.minus
                record("pulse_end")
                continue
            raise RuntimeError(
                f"needle not closed {max_closing_time_ms} ms after the pulse (mode {mode})"
            )

        b = branch
        on = pulse_on
        mode_now, s_now = mode, s
        zeta2 = 2.0 * p.zeta

        # ----- right-hand side of the current mode -----
        if mode_now == FLIGHT:
            fric = p.g4 * s_now

            def rhs(_t, yy, b=b, on=on, fric=fric):
                X, Xp, I, _ = yy
                acc = (b.g1 + b.g2 * I) ** 2 - g3P_g5 - X - zeta2 * Xp - fric  # eq. 10
                dI = (1.0 - I - (b.l1 + b.l2 * I) * Xp) / b.theta if on else 0.0  # eq. 13
                return [Xp, acc, dI, X]

        else:

            def rhs(_t, yy, b=b, on=on):
                X, _, I, _ = yy
                dI = (1.0 - I) / b.theta if on else 0.0  # eq. 13 with X' = 0
                return [0.0, 0.0, dI, X]

        # ----- terminal events of the current mode -----
        evs = []
        if mode_now == FLIGHT:
            evs.append(_event(lambda _t, yy: yy[0], -1.0, "seat"))
            evs.append(_event(lambda _t, yy: yy[0] - 1.0, 1.0, "stop"))
            evs.append(_event(lambda _t, yy: yy[1], -s_now, "velocity_zero"))
        elif mode_now == STICK:
            evs.append(
                _event(lambda _t, yy, b=b: fem(yy[2], b) - g3P_g5 - yy[0] - p.g4, 1.0, "slip_up")
            )
            evs.append(
                _event(lambda _t, yy, b=b: fem(yy[2], b) - g3P_g5 - yy[0] + p.g4, -1.0, "slip_down")
            )
        elif mode_now == SEAT and on:
            evs.append(_event(lambda _t, yy, b=b: fem(yy[2], b) - fem_release, 1.0, "release"))
        elif mode_now == STOP:
            evs.append(
                _event(lambda _t, yy, b=b: fem(yy[2], b) - g3P_g5 - 1.0 + p.g4, -1.0, "leave_stop")
            )
        if on:  # magnetization branch switch at I_g (Fig. 7); watch only the way out
            if b is p.minus:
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
                pulse_on = False
                y[2] = 0.0  # "instantaneous drop" of the current (section 1, spec)
                branch = p.minus
                record("pulse_end")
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
        if name == "seat":  # eq. 12 at X = 0
            y[0] = 0.0
            rebound = -sqrt_xi * y[1]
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
            F = net_force(y[0], 0.0, y[2])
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
    """Injected-mass chart [mg] for the given injection times [ms] (the paper's Fig. 5/11)."""
    return np.array(
        [injected_mass_mg(tm, pressure_bar, rtol, atol, params, method) for tm in times_ms]
    )
