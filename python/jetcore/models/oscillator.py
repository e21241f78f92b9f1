"""The core's test body: a mass on a line with a spring, damping, a constant force, Coulomb
friction and optional stops with restitution. Its special cases have exact solutions (harmonic
oscillator, bouncing ball, Coulomb block), which is what the integrator and event tests check.

Units are whatever the caller uses consistently (SI in the demo: m, s, kg, N).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from jetcore import _core
from jetcore import arguments as arg


def _num(name: str, v) -> float:
    """A real number or a TypeError naming the argument."""
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(v).__name__}")
    return float(v)


@dataclass(frozen=True)
class Event:
    """One event of a run: time, kind, and position/velocity before and after its reset."""

    t: float
    kind: str
    x_before: float
    v_before: float
    x_after: float
    v_after: float


@dataclass
class OscillatorRun:
    """A recorded run: step ends (t, x, v, with the state after each reset repeated at its time),
    the event log, optional dense samples, the final discrete mode and the work counters."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    events: list[Event]
    sample_x: np.ndarray
    sample_v: np.ndarray
    final_mode: str
    stats: dict = field(default_factory=dict)
    #: the requested sample times (empty when none were requested)
    sample_t: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def times_of(self, kind: str) -> np.ndarray:
        """Times of all events of one kind (e.g. ``"impact_lower"``)."""
        return np.array([e.t for e in self.events if e.kind == kind])


def simulate_oscillator(
    *,
    x0: float,
    v0: float,
    t_end: float,
    mass: float = 1.0,
    stiffness: float = 0.0,
    damping: float = 0.0,
    force: float = 0.0,
    friction: float = 0.0,
    lower: Optional[float] = None,
    upper: Optional[float] = None,
    e_lower: float = 1.0,
    e_upper: float = 1.0,
    rest_speed: float = 1e-9,
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    dt: float = 1e-3,
    event_samples: int = 4,
    sample_times: Optional[Sequence[float]] = None,
) -> OscillatorRun:
    """Integrate m x'' = -k x - c x' + force - friction sign(v) from (x0, v0) to ``t_end``.

    ``integrator`` is ``"dopri5"`` or ``"rodas"`` (adaptive, ``rtol``/``atol``; RODAS for stiff
    bodies), ``"rk4"`` or ``"euler"`` (fixed step ``dt``). Raises ``ValueError`` for out-of-range input (restitution outside
    [0, 1], negative step or tolerance, NaN, start outside the stops, unknown integrator).
    """
    st = None
    if sample_times is not None:
        st = np.ascontiguousarray(sample_times, dtype=float)
        if st.ndim != 1:
            raise ValueError(f"sample_times must be 1-D, got shape {st.shape}")
    if not isinstance(event_samples, (int, np.integer)) or event_samples < 0:
        raise ValueError(f"event_samples = {event_samples!r} must be an integer >= 0")
    if not isinstance(integrator, str):
        raise TypeError(f"integrator must be a string, got {type(integrator).__name__}")
    nums = dict(x0=x0, v0=v0, t_end=t_end, mass=mass, stiffness=stiffness, damping=damping, force=force,
                friction=friction, e_lower=e_lower, e_upper=e_upper, rest_speed=rest_speed, rtol=rtol,
                atol=atol, dt=dt)
    args = {k: _num(k, v) for k, v in nums.items()}
    args["lower"] = None if lower is None else _num("lower", lower)
    args["upper"] = None if upper is None else _num("upper", upper)
    d = _core.simulate_oscillator(integrator=integrator, event_samples=int(event_samples), sample_times=st, **args)
    events = [
        Event(float(t), k, float(xb), float(vb), float(xa), float(va))
        for t, k, xb, vb, xa, va in zip(
            d["event_t"], d["event_kind"], d["event_x_before"], d["event_v_before"],
            d["event_x_after"], d["event_v_after"],
        )
    ]
    return OscillatorRun(d["t"], d["x"], d["v"], events, d["sample_x"], d["sample_v"], d["final_mode"], d["stats"],
                         np.zeros(0) if st is None else st)


def bouncing_ball(h0: float = 10.0, e: float = 0.8, g: float = 9.81, t_end: Optional[float] = None, **kw) -> OscillatorRun:
    """A ball dropped from ``h0`` [m] onto a floor at 0 with velocity restitution ``e``.
    By default it runs to twice the exact rest time (see :func:`bouncing_ball_exact`)."""
    if t_end is None:
        t_end = 2.0 * bouncing_ball_exact(h0, e, g, 1)["rest_time"]
    return simulate_oscillator(x0=h0, v0=0.0, t_end=t_end, force=-g, lower=0.0, e_lower=e, **kw)


def bouncing_ball_exact(h0: float, e: float, g: float = 9.81, n_impacts: int = 10) -> dict:
    """The exact bouncing ball (docs/numerics.md): t_1 = sqrt(2 h0 / g), T_(k+1) = T_k + 2 e^k t_1,
    apex after impact k: e^(2k) h0, rest at T_inf = t_1 (1 + e) / (1 - e). A drop of up to 1 km
    under up to 1000 m/s^2 (the demo: 10 m at 9.81), at most :data:`jetcore.arguments.MAX_IMPACTS`
    impacts."""
    h0 = arg.real("h0", h0, 0.0, 1e3, lo_open=True, unit="m")
    e = arg.real("e", e, 0.0, 1.0, hi_open=True)
    g = arg.real("g", g, 0.0, 1e3, lo_open=True, unit="m/s^2")
    n_impacts = arg.integer("n_impacts", n_impacts, 1, arg.MAX_IMPACTS)
    t1 = np.sqrt(2.0 * h0 / g)
    k = np.arange(n_impacts)
    impact_times = t1 + 2.0 * t1 * np.concatenate([[0.0], np.cumsum(e ** (k[1:]))])
    apex = h0 * e ** (2 * (k + 1))
    return {"impact_times": impact_times, "apex_heights": apex, "rest_time": t1 * (1 + e) / (1 - e)}
