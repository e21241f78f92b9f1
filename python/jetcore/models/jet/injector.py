"""The needle-free jet injector of paper 000 (a Lorentz-force motor drives a compliant piston
into a fluid-filled ampoule), simulated by the Rust core. Equations and parameters:
docs/models/jet.md.

Units at this edge: time in ms, positions in mm, pressure in MPa, volume in uL, flow in mL/s,
speeds in m/s, voltage in V, current in A, force in N. Parameters are SI and carry their unit
in their name (``coil_resistance_ohm``, ``bulk_modulus_Pa``, ``tau_eddy_ms``).

>>> shot = JetInjector().simulate(voltage=304, duration_ms=25)
>>> round(shot.summary()["steady_jet_speed_m_s"])
180
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from jetcore import _core
from jetcore import arguments as arg
from jetcore.models.views import ModelViews

__all__ = ["JetInjector", "JetResult", "JetSweep", "param_specs", "sweep", "FRICTION_MODELS", "EFFECTS",
           "SUMMARY_KEYS", "INTEGRATORS"]

#: 'regularized': paper eq. 5 with the piston on its slow manifold where the band is stiff (the
#: creep reduction, docs/numerics.md "Stiffness"); 'regularized-full': eq. 5 with the band
#: integrated in full (the reduction's reference); 'stick-slip': exact Coulomb stick-slip.
FRICTION_MODELS = ("regularized", "regularized-full", "stick-slip")
_FRICTION_ALIASES = {"regularised": "regularized", "regularised-full": "regularized-full",
                     "stick_slip": "stick-slip", "stickslip": "stick-slip"}
INTEGRATORS = tuple(arg.INTEGRATORS["names"])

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


_SPECS = {s["name"]: s for s in _core.jet_param_specs()}
_DEFAULTS = {n: float(s["default"]) for n, s in _SPECS.items()}
_EFFECT_PARAMS = {n: s["effect"] for n, s in _SPECS.items() if s["effect"] is not None}
#: effect name -> its parameter names
EFFECTS: Dict[str, List[str]] = {}
for _name, _effect in _EFFECT_PARAMS.items():
    EFFECTS.setdefault(_effect, []).append(_name)


def friction_model(value: Any) -> str:
    return arg.choice("friction", value.replace("_", "-") if isinstance(value, str) else value,
                      FRICTION_MODELS, _FRICTION_ALIASES)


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

    def to_frame(self):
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


class JetInjector(ModelViews):
    """The jet-injector model with one parameter set (default: docs/models/jet.md, every
    effect off). Immutable: ``with_params`` returns a new model."""

    KIND: ClassVar[str] = "jet_injector"

    def __init__(self, params: Optional[Mapping[str, float]] = None, **kw: float) -> None:
        if params is not None and not isinstance(params, Mapping):
            raise TypeError(f"params must be a mapping of parameter name -> value, got {arg.short(params)}")
        merged: Dict[str, float] = dict(params or {})
        merged.update(kw)
        checked = {}
        for k, v in merged.items():
            if not isinstance(k, str):
                raise TypeError(f"parameter names must be str, got {arg.short(k)}")
            if k not in _SPECS:
                raise ValueError(f"unknown jet-injector parameter {k!r}; known: {', '.join(_SPECS)}")
            checked[k] = arg.real(k, v)
        # Validated (names, types, ranges, relations) by the core; the full set comes back.
        self._all: Dict[str, float] = _core.jet_validate_params(checked)

    @classmethod
    def default(cls) -> "JetInjector":
        """The default parameter set."""
        return cls()

    @property
    def params(self) -> Dict[str, float]:
        """The base parameters (SI, units in the names), a copy; effects are in :attr:`effects`."""
        return {k: v for k, v in self._all.items() if k not in _EFFECT_PARAMS}

    @property
    def effects(self) -> Dict[str, float]:
        """The effect parameters that are off their null value (a copy)."""
        return {k: v for k, v in self._all.items() if k in _EFFECT_PARAMS and v != _DEFAULTS[k]}

    def all_params(self) -> Dict[str, float]:
        """Every parameter, base and effect, as the core takes them (a copy)."""
        return dict(self._all)

    def active_effects(self) -> List[str]:
        """The effects that are on (a parameter off its null value)."""
        on = self.effects
        return [e for e, names in EFFECTS.items() if any(n in on for n in names)]

    def value_of(self, name: str) -> float:
        if name not in self._all:
            raise ValueError(f"unknown jet-injector parameter {name!r}; known: {', '.join(self._all)}")
        return float(self._all[name])

    def parameter_names(self) -> List[str]:
        return list(self._all)

    def with_params(self, **kw: float) -> "JetInjector":
        """A new model with some parameters changed (checked: names, types, ranges)."""
        merged = dict(self._all)
        for k, v in kw.items():
            if k not in merged:
                raise ValueError(f"unknown jet-injector parameter {k!r}; known: {', '.join(merged)}")
            merged[k] = arg.real(k, v)
        return JetInjector(merged)

    def parameter_table(self) -> List[Dict[str, Any]]:
        """Every parameter, the effects' last (at their null when the effect is off): name,
        symbol, value, unit, default, range, effect, description."""
        return [{"name": n, "symbol": s["symbol"], "value": self._all[n], "unit": s["unit"], "default": _DEFAULTS[n],
                 "range": s["range"], "effect": s["effect"], "description": s["doc"]}
                for n, s in sorted(_SPECS.items(), key=lambda kv: kv[1]["effect"] is not None)]

    def to_dict(self) -> Dict[str, Any]:
        """A JSON-ready description: {"model": "jet_injector", "params": {...}, "effects": {...}}."""
        return {"model": self.KIND, "params": self.params, "effects": self.effects}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "JetInjector":
        """Inverse of ``to_dict``; also accepts a bare parameter dict (effects among them)."""
        if not isinstance(d, Mapping):
            raise TypeError(f"from_dict needs a mapping, got {type(d).__name__}")
        if "params" in d:
            model = d.get("model", cls.KIND)
            if model not in (cls.KIND, "jet"):
                raise ValueError(f"model = {model!r}; this class reads {cls.KIND!r}")
            params, effects = d["params"], d.get("effects", {})
            for what, part in (("params", params), ("effects", effects)):
                if not isinstance(part, Mapping):
                    raise TypeError(f"{what} must be a mapping, got {type(part).__name__}")
            return cls({**params, **effects})
        return cls(d)

    def __repr__(self) -> str:
        eff = self.active_effects()
        return f"JetInjector(effects={eff})" if eff else "JetInjector(paper default set)"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, JetInjector) and other._all == self._all

    # -- runs ---------------------------------------------------------------------------------

    @staticmethod
    def _drive_args(voltage, duration_ms, voltage_trace) -> Tuple[Dict[str, Any], float]:
        """Core drive arguments and the default end time (ms)."""
        if voltage_trace is not None:
            if voltage is not None or duration_ms is not None:
                raise ValueError("give either a step (voltage, duration_ms) or voltage_trace, not both")
            if not isinstance(voltage_trace, (tuple, list)) or len(voltage_trace) != 2:
                raise TypeError("voltage_trace must be a pair (t_ms, volts) of 1-D arrays")
            t_ms = arg.times_ms("voltage_trace times", voltage_trace[0], 0.0, arg.MAX_TIME_MS, allow_scalar=False)
            volts = arg.array_1d("voltage_trace volts", voltage_trace[1])  # the core checks the range
            t_end_default = float(t_ms[-1]) if t_ms[-1] > 0 else 10.0
            return {"trace_t_s": t_ms * 1e-3, "trace_v": volts}, t_end_default
        v = 304.0 if voltage is None else arg.real("voltage", voltage, unit="V")
        d = 25.0 if duration_ms is None else arg.real("duration_ms", duration_ms, 0.0, arg.MAX_TIME_MS, unit="ms")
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
        or the last trace time. ``friction``: 'regularized' (paper eq. 5; where its band is
        stiff the creeping piston is taken on its slow manifold, docs/numerics.md "Stiffness"),
        'regularized-full' (eq. 5's band integrated in full) or 'stick-slip' (exact). ``integrator``: 'dopri5' or 'rodas' (``rtol``; ``atol`` in the state's solver
        units A, mm, m/s, MPa, uL, N, default 1e-3 rtol; RODAS pays only for a stiff time
        constant such as a short eddy-current lag, docs/numerics.md) or 'rk4' / 'euler' (fixed
        ``dt_ms``).
        ``sample_times_ms``: return the state at these times (dense output, non-decreasing,
        within [0, t_end_ms]) instead of at every step. ``energy``: add the energy budget."""
        drive, t_end_default = self._drive_args(voltage, duration_ms, voltage_trace)
        t_end = t_end_default if t_end_ms is None else arg.real("t_end_ms", t_end_ms, 0.0, arg.MAX_TIME_MS,
                                                               lo_open=True, unit="ms")
        num = arg.integrator_options(integrator, rtol, atol, dt_ms)
        samples_ms = None
        if sample_times_ms is not None:
            samples_ms = arg.times_ms("sample_times_ms", sample_times_ms, 0.0, t_end, allow_scalar=True)
        out = _core.jet_simulate(
            self._all,
            **drive,
            t_end_s=t_end * 1e-3,
            friction=friction_model(friction),
            sample_times_s=None if samples_ms is None else samples_ms * 1e-3,
            record_steps=samples_ms is None,
            energy=arg.flag("energy", energy),
            first_jet_threshold_m_s=arg.real("first_jet_threshold_m_s", first_jet_threshold_m_s, 0.0, 1e3,
                                             lo_open=True, unit="m/s"),
            **num,
        )
        tr = out["samples"] if samples_ms is not None else out["steps"]
        arrays = {k: np.asarray(tr[core]) * f for k, core, f in _COLUMNS}
        if samples_ms is not None:
            arrays["t_ms"] = samples_ms.copy()  # the requested times themselves, not ms -> s -> ms
        return JetResult(
            **arrays,
            events=[(float(t) * 1e3, str(lbl)) for t, lbl in zip(out["event_t_s"], out["event_label"])],
            stats=dict(out["stats"]),
            stopped_early=bool(out["stopped_early"]),
            energy=out["energy"],
            sampled=samples_ms is not None,
            _summary=_summary_from_si(out["summary"]),
        )

    def steady_state(self, voltage: float = 304.0) -> Dict[str, float]:
        """The steady sliding state at a constant voltage, in closed form: jet_speed_m_s,
        pressure_MPa, slide_speed_m_s, current_A, tip_compression_mm, flow_mL_s."""
        s = _core.jet_steady_state(self._all, arg.real("voltage", voltage, unit="V"))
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
    released). Results in order; a failing item fails alone and its message is in ``errors``.
    Parallel and serial runs give identical numbers."""
    if isinstance(models, JetInjector):
        models = [models]
    models = list(models)
    if not models:
        raise ValueError("sweep needs at least one JetInjector")
    for m in models:
        if not isinstance(m, JetInjector):
            raise TypeError(f"sweep needs JetInjector models, got {type(m).__name__}")
    v = arg.array_1d("voltages", voltages, allow_scalar=True)  # a voltage out of range fails its item alone
    duration = arg.real("duration_ms", duration_ms, 0.0, arg.MAX_TIME_MS, unit="ms")
    t_end = duration + 10.0 if t_end_ms is None else arg.real("t_end_ms", t_end_ms, 0.0, arg.MAX_TIME_MS,
                                                                lo_open=True, unit="ms")
    items = _core.jet_sweep_step(
        [m._all for m in models], v, duration_s=duration * 1e-3, t_end_s=t_end * 1e-3,
        friction=friction_model(friction), parallel=arg.flag("parallel", parallel),
        **arg.integrator_options(integrator, rtol, atol, dt_ms),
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
    return JetSweep(voltages_V=v, param_sets=[m.all_params() for m in models], values=values, errors=errors)
