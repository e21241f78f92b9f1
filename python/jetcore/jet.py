"""The needle-free jet injector of paper 000 (a Lorentz-force motor drives a compliant piston
into a fluid-filled ampoule), simulated by the Rust core.

Units at this edge: time in ms, positions in mm, pressure in MPa, volume in uL, flow in mL/s,
speeds in m/s, voltage in V, current in A, force in N. Parameters are SI and carry their unit
in their name (``coil_resistance_ohm``, ``bulk_modulus_Pa``, ``tau_eddy_ms``).

>>> from jetcore.jet import JetInjector
>>> shot = JetInjector().simulate(voltage=304, duration_ms=25)
>>> round(shot.summary()["steady_jet_speed_m_s"])
180
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from jetcore import _core

__all__ = ["JetInjector", "JetResult", "JetSweep", "param_specs", "sweep", "FRICTION_MODELS", "EFFECTS"]

FRICTION_MODELS = ("regularized", "stick-slip")
INTEGRATORS = ("dopri5", "rk4", "euler")

# Result arrays: name at this edge, core column (SI), factor from SI.
_COLUMNS: Tuple[Tuple[str, str, float], ...] = (
    ("t_ms", "t_s", 1e3),
    ("voltage_V", "voltage_V", 1.0),
    ("current_A", "current_A", 1.0),
    ("coil_position_mm", "coil_position_m", 1e3),
    ("coil_velocity_m_s", "coil_velocity_m_s", 1.0),
    ("tip_position_mm", "tip_position_m", 1e3),
    ("tip_velocity_m_s", "tip_velocity_m_s", 1.0),
    ("pressure_MPa", "pressure_Pa", 1e-6),
    ("delivered_volume_uL", "delivered_volume_m3", 1e9),
    ("eddy_force_N", "eddy_force_N", 1.0),
    ("semi_current_1_A", "semi_current_1_A", 1.0),
    ("semi_current_2_A", "semi_current_2_A", 1.0),
    ("motor_force_N", "motor_force_N", 1.0),
    ("friction_force_N", "friction_force_N", 1.0),
    ("jet_speed_m_s", "jet_speed_m_s", 1.0),
    ("flow_mL_s", "flow_m3_s", 1e6),
    ("tip_compression_mm", "tip_compression_m", 1e3),
)

# Summary keys: name at this edge, core key (SI), factor from SI.
_SUMMARY: Tuple[Tuple[str, str, float], ...] = (
    ("steady_jet_speed_m_s", "steady_jet_speed_m_s", 1.0),
    ("peak_jet_speed_m_s", "peak_jet_speed_m_s", 1.0),
    ("peak_pressure_MPa", "peak_pressure_Pa", 1e-6),
    ("delivered_volume_uL", "delivered_volume_m3", 1e9),
    ("peak_current_A", "peak_current_A", 1.0),
    ("time_to_first_jet_ms", "time_to_first_jet_s", 1e3),
    ("time_of_peak_jet_ms", "time_of_peak_jet_s", 1e3),
    ("max_tip_advance_mm", "max_tip_advance_m", 1e3),
    ("tip_advance_at_pulse_end_mm", "tip_advance_at_pulse_end_m", 1e3),
    ("refill_volume_uL", "refill_volume_m3", 1e9),
    ("final_time_ms", "final_time_s", 1e3),
)
SUMMARY_KEYS = tuple(k for k, _, _ in _SUMMARY)


def param_specs() -> List[Dict[str, Any]]:
    """Every parameter: name, paper symbol, unit, default, allowed range, effect, source."""
    return _core.jet_param_specs()


EFFECTS: Dict[str, List[str]] = {}
for _s in _core.jet_param_specs():
    if _s["effect"] is not None:
        EFFECTS.setdefault(_s["effect"], []).append(_s["name"])


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    return float(value)


def _choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a str, one of {', '.join(map(repr, allowed))}; got {value!r}")
    v = value.lower().replace("_", "-")
    if v == "regularised":
        v = "regularized"
    if v not in allowed:
        raise ValueError(f"{name} = {value!r} is not allowed; allowed: {', '.join(map(repr, allowed))}")
    return v


def _array(name: str, values: Any) -> np.ndarray:
    try:
        a = np.ascontiguousarray(np.asarray(values, dtype=np.float64))
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a 1-D sequence of real numbers: {exc}") from None
    if a.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {a.shape}")
    return a


def _summary_from_si(s: Mapping[str, Any]) -> Dict[str, Optional[float]]:
    out: Dict[str, Optional[float]] = {}
    for key, core_key, factor in _SUMMARY:
        v = s[core_key]
        out[key] = None if v is None else float(v) * factor
    return out


@dataclass
class JetResult:
    """One shot: arrays (units in their names) at every accepted step, or at the requested
    sample times; the event log; work counters; optionally the energy budget (J)."""

    t_ms: np.ndarray
    voltage_V: np.ndarray
    current_A: np.ndarray
    coil_position_mm: np.ndarray
    coil_velocity_m_s: np.ndarray
    tip_position_mm: np.ndarray
    tip_velocity_m_s: np.ndarray
    pressure_MPa: np.ndarray
    delivered_volume_uL: np.ndarray
    eddy_force_N: np.ndarray
    semi_current_1_A: np.ndarray
    semi_current_2_A: np.ndarray
    motor_force_N: np.ndarray
    friction_force_N: np.ndarray
    jet_speed_m_s: np.ndarray
    flow_mL_s: np.ndarray
    tip_compression_mm: np.ndarray
    events: List[Tuple[float, str]]
    stats: Dict[str, int]
    stopped_early: bool
    energy: Optional[Dict[str, float]]
    sampled: bool
    _summary: Dict[str, Optional[float]] = field(repr=False, default_factory=dict)

    def summary(self) -> Dict[str, Optional[float]]:
        """Headline numbers: steady_jet_speed_m_s (time mean over the last third of the pulse),
        peak_jet_speed_m_s, peak_pressure_MPa, delivered_volume_uL, peak_current_A (max |I|),
        time_to_first_jet_ms (v_jet first reaches 1 m/s), time_of_peak_jet_ms,
        max_tip_advance_mm, tip_advance_at_pulse_end_mm, refill_volume_uL, final_time_ms.
        None where undefined (no pulse, no jet, run ended early)."""
        return dict(self._summary)

    def arrays(self) -> Dict[str, np.ndarray]:
        """All arrays by name."""
        return {k: getattr(self, k) for k, _, _ in _COLUMNS}

    def to_frame(self):  # pragma: no cover - thin pandas convenience
        """The arrays as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.arrays())


@dataclass
class JetSweep:
    """Step responses over parameter sets x voltages. Every summary key is an array of shape
    (n_sets, n_voltages) (NaN where undefined or failed); ``errors[i][j]`` is None or the
    message of item (i, j)."""

    voltages_V: np.ndarray
    param_sets: List[Dict[str, float]]
    values: Dict[str, np.ndarray]
    errors: List[List[Optional[str]]]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]

    def ok(self) -> np.ndarray:
        """Boolean array: item (i, j) succeeded."""
        return np.array([[e is None for e in row] for row in self.errors], dtype=bool)


class JetInjector:
    """The jet-injector model with one parameter set (default: spec/jet-injector.md, every
    effect off). Immutable: ``with_params`` returns a new model."""

    def __init__(self, params: Optional[Mapping[str, float]] = None, **kw: float) -> None:
        merged: Dict[str, float] = dict(params or {})
        merged.update(kw)
        for k, v in merged.items():
            if not isinstance(k, str):
                raise TypeError(f"parameter names must be str, got {k!r}")
            _real(k, v)
        # Validated (names, types, ranges, relations) by the core; the full set comes back.
        self._params: Dict[str, float] = _core.jet_validate_params({k: float(v) for k, v in merged.items()})

    @classmethod
    def default(cls) -> "JetInjector":
        """The default parameter set."""
        return cls()

    @property
    def params(self) -> Dict[str, float]:
        """A copy of the full parameter set (SI, units in the names)."""
        return dict(self._params)

    def active_effects(self) -> List[str]:
        """The effects that are on (a parameter off its null value)."""
        defaults = {s["name"]: s["default"] for s in param_specs()}
        return [e for e, names in EFFECTS.items() if any(self._params[n] != defaults[n] for n in names)]

    def with_params(self, **kw: float) -> "JetInjector":
        """A new model with some parameters changed (checked: names, types, ranges)."""
        merged = dict(self._params)
        for k, v in kw.items():
            if k not in merged:
                raise TypeError(f"unknown jet-injector parameter {k!r}; known: {', '.join(merged)}")
            merged[k] = _real(k, v)
        return JetInjector(merged)

    def to_dict(self) -> Dict[str, Any]:
        """A JSON-ready description: {"model": "jet_injector", "params": {...}}."""
        return {"model": "jet_injector", "params": self.params}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "JetInjector":
        """Inverse of ``to_dict``; also accepts a bare parameter dict."""
        if not isinstance(d, Mapping):
            raise TypeError(f"from_dict needs a mapping, got {type(d).__name__}")
        if "params" in d:
            model = d.get("model", "jet_injector")
            if model != "jet_injector":
                raise ValueError(f"model = {model!r}; this class reads 'jet_injector'")
            return cls(d["params"])
        return cls(d)

    def __repr__(self) -> str:
        eff = self.active_effects()
        return f"JetInjector(effects={eff})" if eff else "JetInjector(paper default set)"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, JetInjector) and other._params == self._params

    # -- runs ---------------------------------------------------------------------------------

    @staticmethod
    def _drive_args(voltage, duration_ms, voltage_trace) -> Tuple[Dict[str, Any], float]:
        """Core drive arguments and the default end time (ms)."""
        if voltage_trace is not None:
            if voltage is not None or duration_ms is not None:
                raise ValueError("give either a step (voltage, duration_ms) or voltage_trace, not both")
            if not isinstance(voltage_trace, (tuple, list)) or len(voltage_trace) != 2:
                raise TypeError("voltage_trace must be a pair (t_ms, volts) of 1-D arrays")
            t_ms = _array("voltage_trace times", voltage_trace[0])
            volts = _array("voltage_trace volts", voltage_trace[1])
            if len(t_ms) == 0:
                raise ValueError("voltage_trace is empty; it needs at least one sample")
            t_end_default = float(t_ms[-1]) if t_ms[-1] > 0 else 10.0
            return {"trace_t_s": t_ms * 1e-3, "trace_v": volts}, t_end_default
        v = 304.0 if voltage is None else _real("voltage", voltage)
        d = 25.0 if duration_ms is None else _real("duration_ms", duration_ms)
        # The jet stops within ~3 ms of the pulse end (the coil pulls the tip back): 10 ms more.
        return {"voltage": v, "duration_s": d * 1e-3}, d + 10.0

    def simulate(
        self,
        voltage: Optional[float] = None,
        duration_ms: Optional[float] = None,
        t_end_ms: Optional[float] = None,
        voltage_trace: Optional[Tuple[Sequence[float], Sequence[float]]] = None,
        friction: str = "regularized",
        integrator: str = "dopri5",
        rtol: float = 1e-8,
        atol: Optional[float] = None,
        dt_ms: float = 1e-4,
        sample_times_ms: Optional[Sequence[float]] = None,
        energy: bool = False,
        first_jet_threshold_m_s: float = 1.0,
    ) -> JetResult:
        """One shot from rest.

        Drive: a step of ``voltage`` V (default 304) for ``duration_ms`` (default 25), or
        ``voltage_trace=(t_ms, volts)``, linearly interpolated (times strictly increasing,
        held at the end values outside). ``t_end_ms`` defaults to the pulse end + 10 ms (step)
        or the last trace time. ``friction``: 'regularized' (paper eq. 5) or 'stick-slip'
        (exact). ``integrator``: 'dopri5' (``rtol``, ``atol`` in the state's units A, mm, m/s,
        MPa, uL, N; default 1e-3 rtol) or 'rk4' / 'euler' (fixed ``dt_ms``).
        ``sample_times_ms``: return the state at these times (dense output, non-decreasing,
        within [0, t_end_ms]) instead of at every step. ``energy``: add the energy budget."""
        drive, t_end_default = self._drive_args(voltage, duration_ms, voltage_trace)
        t_end = t_end_default if t_end_ms is None else _real("t_end_ms", t_end_ms)
        fr = _choice("friction", friction, FRICTION_MODELS)
        integ = _choice("integrator", integrator, INTEGRATORS)
        samples_ms = None if sample_times_ms is None else _array("sample_times_ms", sample_times_ms)
        samples = None if samples_ms is None else samples_ms * 1e-3
        out = _core.jet_simulate(
            self._params,
            **drive,
            t_end_s=t_end * 1e-3,
            friction=fr,
            integrator=integ,
            rtol=_real("rtol", rtol),
            atol=None if atol is None else _real("atol", atol),
            dt_ms=_real("dt_ms", dt_ms),
            sample_times_s=samples,
            record_steps=samples is None,
            energy=bool(energy),
            first_jet_threshold_m_s=_real("first_jet_threshold_m_s", first_jet_threshold_m_s),
        )
        tr = out["samples"] if samples is not None else out["steps"]
        arrays = {k: np.asarray(tr[core]) * f for k, core, f in _COLUMNS}
        if samples_ms is not None:
            arrays["t_ms"] = samples_ms.copy()  # the requested times themselves, not ms -> s -> ms
        return JetResult(
            **arrays,
            events=[(float(t) * 1e3, str(lbl)) for t, lbl in zip(out["event_t_s"], out["event_label"])],
            stats=dict(out["stats"]),
            stopped_early=bool(out["stopped_early"]),
            energy=out["energy"],
            sampled=samples is not None,
            _summary=_summary_from_si(out["summary"]),
        )

    def steady_state(self, voltage: float = 304.0) -> Dict[str, float]:
        """The steady sliding state at a constant voltage, in closed form: jet_speed_m_s,
        pressure_MPa, slide_speed_m_s, current_A, tip_compression_mm, flow_mL_s."""
        s = _core.jet_steady_state(self._params, _real("voltage", voltage))
        return {
            "jet_speed_m_s": s["jet_speed_m_s"],
            "pressure_MPa": s["pressure_Pa"] * 1e-6,
            "slide_speed_m_s": s["slide_speed_m_s"],
            "current_A": s["current_A"],
            "tip_compression_mm": s["tip_compression_m"] * 1e3,
            "flow_mL_s": s["flow_m3_s"] * 1e6,
        }

    def sweep_voltage(self, voltages: Sequence[float], **kw: Any) -> JetSweep:
        """Step responses at many voltages, in parallel (see ``sweep``); arrays of shape (1, n)."""
        return sweep([self], voltages, **kw)


def sweep(
    models: Sequence[JetInjector],
    voltages: Sequence[float],
    duration_ms: float = 25.0,
    t_end_ms: Optional[float] = None,
    friction: str = "regularized",
    integrator: str = "dopri5",
    rtol: float = 1e-8,
    atol: Optional[float] = None,
    dt_ms: float = 1e-4,
    parallel: bool = True,
) -> JetSweep:
    """Step responses for every model x voltage in one parallel call (Rust, rayon; the GIL is
    released). Results in order; a failing item (e.g. a voltage out of range) fails alone and
    its message is in ``errors``. Parallel and serial runs give identical numbers."""
    if isinstance(models, JetInjector):
        models = [models]
    models = list(models)
    for m in models:
        if not isinstance(m, JetInjector):
            raise TypeError(f"sweep needs JetInjector models, got {type(m).__name__}")
    v = _array("voltages", voltages)
    duration = _real("duration_ms", duration_ms)
    t_end = duration + 10.0 if t_end_ms is None else _real("t_end_ms", t_end_ms)
    items = _core.jet_sweep_step(
        [m._params for m in models],
        v,
        duration_s=duration * 1e-3,
        t_end_s=t_end * 1e-3,
        friction=_choice("friction", friction, FRICTION_MODELS),
        integrator=_choice("integrator", integrator, INTEGRATORS),
        rtol=_real("rtol", rtol),
        atol=None if atol is None else _real("atol", atol),
        dt_ms=_real("dt_ms", dt_ms),
        parallel=bool(parallel),
    )
    n_sets, n_v = len(models), len(v)
    values = {k: np.full((n_sets, n_v), math.nan) for k in SUMMARY_KEYS}
    errors: List[List[Optional[str]]] = [[None] * n_v for _ in range(n_sets)]
    for idx, item in enumerate(items):
        i, j = divmod(idx, n_v)
        if isinstance(item, str):
            errors[i][j] = item
            continue
        for k, val in _summary_from_si(item).items():
            if val is not None:
                values[k][i, j] = val
    return JetSweep(voltages_V=v, param_sets=[m.params for m in models], values=values, errors=errors)
