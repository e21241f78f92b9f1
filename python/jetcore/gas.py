"""The gas injector of paper 001 (a solenoid CNG injector: needle with Coulomb friction and
restitution impacts at both stops, two-branch magnetization, R-L current with back-EMF, choked
flow), simulated by the Rust core.

Units at this edge: injection times in ms, pressures in bar (absolute), masses in mg, mass flow
in mg/ms. Parameter dicts are SI with the unit in the name (``stiffness_n_per_m``, ``a_fo_m2``),
or the paper's dimensionless groups (``g2_minus``, ``theta_plus``, ``zeta``).

>>> from jetcore.gas import GasInjector
>>> inj = GasInjector.paper()
>>> round(inj.injected_mass_mg(6.0, pressure_bar=9.0), 2)
20.93
"""

from __future__ import annotations

import json
import math
import numbers
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from jetcore import _core

__all__ = ["GasInjector", "GasInjection", "GasSweep", "effects_catalogue", "EFFECTS", "INTEGRATORS", "PAPER_EULER_DT_MS"]

INTEGRATORS = ("dopri5", "euler", "rk4")
FORMS = ("dimensionless", "physical")
#: The paper's integrator: Euler at a fixed 1/3200 ms.
PAPER_EULER_DT_MS = 1.0 / 3200.0


def effects_catalogue() -> List[Dict[str, Any]]:
    """The effects of spec/effects.md: name, parameter, unit, null, bounds, term."""
    return _core.gas_effects_catalogue()


#: effect name -> its parameter name
EFFECTS: Dict[str, str] = {e["name"]: e["parameter"] for e in _core.gas_effects_catalogue()}
_EFFECT_PARAMS = set(EFFECTS.values())
_DIMLESS_KEYS = tuple(_core.gas_paper_params().keys())
_PHYSICAL_KEYS = tuple(_core.gas_to_physical().keys())
# Keys that exist in both forms with the same meaning.
_SHARED_KEYS = set(_DIMLESS_KEYS) & set(_PHYSICAL_KEYS)
_FITTED_MINUS = ("g2_minus", "theta_minus", "l2_minus")
# Scales and conditions of the dimensionless form: changing one means changing the physics
# (the groups are recomputed through the physical form), not rescaling a fixed set of groups.
_PHYSICAL_SCALES = ("stiffness_n_per_m", "x_max_m", "resistance_ohm", "ambient_pressure_pa", "temperature_k",
                    "gas_nu", "gas_r_j_per_kg_k", "supply_voltage_v")
_PLUS_KEYS = ("g1_plus", "g2_plus", "l1_plus", "l2_plus", "theta_plus")


def _real(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} = {v} is not a finite number")
    return v


def _times(name: str, value: Any) -> np.ndarray:
    """A 1-D float array of times in ms (a scalar becomes one element)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise TypeError(f"{name} must be a number or a 1-D array of numbers, got {value!r}")
    arr = np.asarray(value, dtype=float) if not isinstance(value, np.ndarray) else value
    if arr.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise TypeError(f"{name} must be 1-D, got an array of shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"{name} is empty; give at least one value")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] = {arr[bad[0]]} is not a finite number")
    neg = np.flatnonzero(arr < 0)
    if neg.size:
        raise ValueError(f"{name}[{neg[0]}] = {arr[neg[0]]} ms is negative; allowed range [0, 10000] ms")
    return arr


def _check_integrator(integrator: str) -> str:
    if not isinstance(integrator, str) or integrator.lower() not in INTEGRATORS + ("rk45",):
        raise ValueError(f"integrator = {integrator!r}; allowed: {', '.join(map(repr, INTEGRATORS))}")
    return integrator.lower()


@dataclass
class GasInjection:
    """One injection. Trajectory arrays hold every accepted step end and every reset (a reset is
    two points at one time); ``samples`` the dense samples at the requested times."""

    t_ms: np.ndarray
    lift: np.ndarray
    lift_mm: np.ndarray
    velocity_m_s: np.ndarray
    current_a: np.ndarray
    mass_flow_mg_per_ms: np.ndarray
    mass_mg: np.ndarray
    pressure_bar: np.ndarray
    samples: Dict[str, np.ndarray]
    #: event log: t_ms, label, lift_before/after, velocity_before/after_m_s
    events: Dict[str, Any]
    injected_mass_mg: float
    end_ms: float
    opened: bool
    choked: bool
    stats: Dict[str, int] = field(default_factory=dict)

    @classmethod
    def _from_core(cls, d: Mapping[str, Any]) -> "GasInjection":
        tr = d["trajectory"]
        smp = dict(d["samples"])
        smp["t_ms"] = smp.pop("t_s") * 1e3
        ev = dict(d["events"])
        ev["t_ms"] = ev.pop("t_s") * 1e3
        return cls(
            t_ms=tr["t_s"] * 1e3,
            lift=tr["lift"],
            lift_mm=tr["lift_mm"],
            velocity_m_s=tr["velocity_m_s"],
            current_a=tr["current_a"],
            mass_flow_mg_per_ms=tr["mass_flow_mg_per_ms"],
            mass_mg=tr["mass_mg"],
            pressure_bar=tr["pressure_bar"],
            samples=smp,
            events=ev,
            injected_mass_mg=float(d["mass_mg"]),
            end_ms=float(d["end_s"]) * 1e3,
            opened=bool(d["opened"]),
            choked=bool(d["choked"]),
            stats=dict(d["stats"]),
        )

    def event_times_ms(self, label: str) -> np.ndarray:
        """Times [ms] of the events with this label ("release_seat", "impact_stop", ...)."""
        lab = np.asarray(self.events["label"], dtype=object)
        return np.asarray(self.events["t_ms"])[lab == label]


@dataclass
class GasSweep:
    """A 2-D sweep: ``masses_mg[i, j]`` for item i (parameter set x pressure) and pulse j; rows of
    failed items are NaN and ``errors[i]`` says why (None where it worked)."""

    injection_time_ms: np.ndarray
    pressures_bar: np.ndarray
    masses_mg: np.ndarray
    errors: List[Optional[str]]
    #: for each row: (index of the parameter set, index of the pressure)
    items: List[tuple]


class GasInjector:
    """A gas-injector parameter set with its effects.

    Build it from the paper set (:meth:`paper`), from physical SI parameters
    (:meth:`from_physical`) or from the dimensionless groups (:meth:`from_dimensionless`);
    missing names take the paper's values. Objects are immutable: :meth:`with_params` returns
    a new one.
    """

    def __init__(self, params: Optional[Mapping[str, float]] = None, *, form: str = "dimensionless",
                 effects: Optional[Mapping[str, float]] = None):
        if form not in FORMS:
            raise ValueError(f"form = {form!r}; allowed: {', '.join(map(repr, FORMS))}")
        params = {} if params is None else {str(k): _real(str(k), v) for k, v in dict(params).items()}
        self._form = form
        self._params: Dict[str, float] = dict(_core.gas_check_params(params, form))
        eff = {} if effects is None else dict(effects)
        self._effects: Dict[str, float] = {}
        for k, v in eff.items():
            key = EFFECTS.get(k, k)
            if key not in _EFFECT_PARAMS:
                raise ValueError(f"unknown effect {k!r}; known: {', '.join(sorted(EFFECTS))} "
                                 f"(parameters: {', '.join(sorted(_EFFECT_PARAMS))})")
            self._effects[key] = _real(key, v)
        # Bounds of the effects need xi: let the core check them now.
        _core.gas_injected_mass_mg(0.0, 9.0, self.dimensionless(), self._effects)

    # ------------------------------------------------------------------ construction
    @classmethod
    def paper(cls, plus_set: str = "table", supply_voltage_v: Optional[float] = None) -> "GasInjector":
        """The paper set (Tables 3, 4; air, 13 V, A_FO = 2.0 mm^2). ``plus_set="derived"``: the
        exactly continuous "+" set of eqs. 18-21. ``supply_voltage_v``: the same physics at
        another voltage (groups recomputed through the physical form)."""
        if plus_set not in ("table", "derived"):
            raise ValueError(f"plus_set = {plus_set!r}; allowed: 'table', 'derived'")
        p = _core.gas_paper_params(plus_set == "derived")
        if supply_voltage_v is not None:
            p = _core.gas_at_supply_voltage(p, _real("supply_voltage_v", supply_voltage_v))
        return cls(p, form="dimensionless")

    @classmethod
    def from_physical(cls, effects: Optional[Mapping[str, float]] = None, **params: float) -> "GasInjector":
        """From SI parameters (``mass_kg``, ``stiffness_n_per_m``, ...; missing: the paper's)."""
        return cls(params, form="physical", effects=effects)

    @classmethod
    def from_dimensionless(cls, effects: Optional[Mapping[str, float]] = None, **params: float) -> "GasInjector":
        """From the dimensionless groups and scales (missing: the paper's)."""
        return cls(params, form="dimensionless", effects=effects)

    # ------------------------------------------------------------------ views
    @property
    def form(self) -> str:
        """The form the parameters were given in ('dimensionless' or 'physical')."""
        return self._form

    @property
    def params(self) -> Dict[str, float]:
        """The parameters in their own form (a copy)."""
        return dict(self._params)

    @property
    def effects(self) -> Dict[str, float]:
        """The effect parameters that are set (a copy; absent = null)."""
        return dict(self._effects)

    def dimensionless(self) -> Dict[str, float]:
        """The dimensionless groups and scales (Tables 3, 4)."""
        if self._form == "dimensionless":
            return dict(self._params)
        return dict(_core.gas_to_dimensionless(self._params))

    def physical(self) -> Dict[str, float]:
        """The physical SI parameters (Tables 2, 5)."""
        if self._form == "physical":
            return dict(self._params)
        return dict(_core.gas_to_physical(self._params))

    def with_params(self, **kw: float) -> "GasInjector":
        """A copy with some parameters changed. Names may be parameters of either form or
        effect parameters (or effect names). In the dimensionless form, changing any of
        ``g2_minus``, ``theta_minus``, ``l2_minus`` lets the "+" set follow through eqs. 18-21
        (unless "+" values are given too), and the scales and conditions (``supply_voltage_v``,
        ``stiffness_n_per_m``, ``x_max_m``, ``resistance_ohm``, ``ambient_pressure_pa``, ...) go
        through the physics: the physical quantity changes, the groups are recomputed. Other
        names of the other form switch the object to that form."""
        effects = dict(self._effects)
        own: Dict[str, float] = {}
        other: Dict[str, float] = {}
        other_keys = _PHYSICAL_KEYS if self._form == "dimensionless" else _DIMLESS_KEYS
        own_keys = _DIMLESS_KEYS if self._form == "dimensionless" else _PHYSICAL_KEYS
        for k, v in kw.items():
            if k in EFFECTS or k in _EFFECT_PARAMS:
                effects[EFFECTS.get(k, k)] = _real(k, v)
            elif self._form == "dimensionless" and k in _PHYSICAL_SCALES:
                other[k] = _real(k, v)
            elif k in own_keys:
                own[k] = _real(k, v)
            elif k in other_keys:
                other[k] = _real(k, v)
            else:
                raise ValueError(f"unknown gas-injector parameter {k!r}; known ({self._form}): "
                                 f"{', '.join(own_keys)}; effects: {', '.join(sorted(_EFFECT_PARAMS))}")
        if own and other:
            raise ValueError("give parameters of one form at a time (got "
                             f"{sorted(own)} and {sorted(other)})")
        if other and self._form == "dimensionless" and all(k in _PHYSICAL_SCALES for k in other):
            # Physics fixed except the named quantities; the set stays dimensionless.
            phys = self.physical()
            phys.update(other)
            return GasInjector(_core.gas_to_dimensionless(phys), form="dimensionless", effects=effects)
        if other:
            form = "physical" if self._form == "dimensionless" else "dimensionless"
            base = self.physical() if form == "physical" else self.dimensionless()
            base.update(other)
            return GasInjector(base, form=form, effects=effects)
        params = dict(self._params)
        if self._form == "dimensionless":
            fitted = {k: own.pop(k) for k in _FITTED_MINUS if k in own}
            if fitted and not any(k in own for k in _PLUS_KEYS):
                params = dict(_core.gas_with_fitted_minus(
                    params, *(fitted.get(k, params[k]) for k in _FITTED_MINUS)))
            else:
                params.update(fitted)
        params.update(own)
        return GasInjector(params, form=self._form, effects=effects)

    def at_supply_voltage(self, supply_voltage_v: float) -> "GasInjector":
        """The same physics at another supply voltage (gamma2, lambda1, I_g recomputed)."""
        p = _core.gas_at_supply_voltage(self.dimensionless(), _real("supply_voltage_v", supply_voltage_v))
        return GasInjector(p, form="dimensionless", effects=self._effects)

    def with_derived_plus(self, inductance_ratio: Optional[float] = None) -> "GasInjector":
        """The "+" set derived from the "-" set by eqs. 18-21 (L+/L- default: Table 2's 2.60/11.0)."""
        args = () if inductance_ratio is None else (_real("inductance_ratio", inductance_ratio),)
        p = _core.gas_with_derived_plus(self.dimensionless(), *args)
        return GasInjector(p, form="dimensionless", effects=self._effects)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> Dict[str, Any]:
        """A JSON-ready dict: {"model": "gas", "form", "params", "effects"}."""
        return {"model": "gas", "form": self._form, "params": dict(self._params), "effects": dict(self._effects)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "GasInjector":
        if not isinstance(d, Mapping):
            raise TypeError(f"from_dict expects a mapping, got {type(d).__name__}")
        if d.get("model", "gas") != "gas":
            raise ValueError(f"model = {d.get('model')!r}; this is the gas injector ('gas')")
        return cls(d.get("params", {}), form=d.get("form", "dimensionless"), effects=d.get("effects", {}))

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, sort_keys=True)

    @classmethod
    def from_json(cls, s: str) -> "GasInjector":
        return cls.from_dict(json.loads(s))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, GasInjector) and self.to_dict() == other.to_dict()

    def __repr__(self) -> str:
        eff = f", effects={self._effects}" if self._effects else ""
        return f"GasInjector(form={self._form!r}, {len(self._params)} parameters{eff})"

    # ------------------------------------------------------------------ runs
    def _run_kw(self, integrator: str, rtol: float, atol: Optional[float], dt_ms: float,
                closing_horizon_ms: float, closing: str = "auto") -> Dict[str, Any]:
        return dict(
            params=self._params, effects=self._effects, form=self._form,
            integrator=_check_integrator(integrator), rtol=_real("rtol", rtol),
            atol=None if atol is None else _real("atol", atol), dt_ms=_real("dt_ms", dt_ms),
            closing_horizon_ms=_real("closing_horizon_ms", closing_horizon_ms), closing=closing,
        )

    def simulate(self, injection_time_ms: float, pressure_bar: float = 9.0, *, integrator: str = "dopri5",
                 rtol: float = 1e-8, atol: Optional[float] = None, dt_ms: float = PAPER_EULER_DT_MS,
                 sample_times_ms: Optional[Sequence[float]] = None, closing_horizon_ms: float = 100.0,
                 event_samples: Optional[int] = None, closing: str = "auto") -> GasInjection:
        """One injection of ``injection_time_ms`` at rail pressure ``pressure_bar`` (absolute):
        trajectory, dense samples at ``sample_times_ms`` (sorted), event log, injected mass.
        ``atol`` defaults to ``rtol`` (the state is O(1)); ``dt_ms`` is the fixed step of
        'euler' / 'rk4' (paper: 1/3200 ms). ``closing``: the phase after the pulse end in closed
        form ("analytic", where it is linear), integrated ("numerical"), or "auto" (closed form for
        dopri5 / rk4, numerical for euler); see :meth:`chart`."""
        kw = self._run_kw(integrator, rtol, atol, dt_ms, closing_horizon_ms, closing)
        samples = None if sample_times_ms is None else _times("sample_times_ms", sample_times_ms)
        if event_samples is not None and (isinstance(event_samples, bool) or not isinstance(event_samples, numbers.Integral) or event_samples < 0):
            raise ValueError(f"event_samples = {event_samples!r} must be an integer in [0, 64]")
        d = _core.gas_simulate(_real("injection_time_ms", injection_time_ms), _real("pressure_bar", pressure_bar),
                               sample_times_ms=samples, event_samples=event_samples, **kw)
        return GasInjection._from_core(d)

    def injected_mass_mg(self, injection_time_ms: float, pressure_bar: float = 9.0, *, integrator: str = "dopri5",
                         rtol: float = 1e-8, atol: Optional[float] = None, dt_ms: float = PAPER_EULER_DT_MS,
                         closing_horizon_ms: float = 100.0, model: str = "dimensionless",
                         closing: str = "auto") -> float:
        """The injected mass of one pulse [mg] (eq. 16, closing bounces included).
        ``model="si"`` runs the SI form of the base model instead (a check). ``closing``: see
        :meth:`chart`."""
        kw = self._run_kw(integrator, rtol, atol, dt_ms, closing_horizon_ms, closing)
        return float(_core.gas_injected_mass_mg(_real("injection_time_ms", injection_time_ms),
                                                _real("pressure_bar", pressure_bar), model=model, **kw))

    def chart(self, injection_time_ms: Union[float, Sequence[float], np.ndarray], pressure_bar: float = 9.0, *,
              integrator: str = "dopri5", rtol: float = 1e-8, atol: Optional[float] = None,
              dt_ms: float = PAPER_EULER_DT_MS, closing_horizon_ms: float = 100.0, parallel: bool = True,
              model: str = "dimensionless", closing: str = "auto") -> np.ndarray:
        """The injected-mass chart [mg] for the pulse lengths ``injection_time_ms`` (any order):
        the opening phase is integrated once, the closing phases in parallel (bit-identical to
        serial).

        ``closing`` is how the phase after the pulse end is computed: "analytic" in closed form
        wherever it is linear (no eddy_current_lag, current_decay, rail_pressure_drop or
        user-defined terms; exact), "numerical" with the integrator, "auto" (default): closed form
        for dopri5 and rk4, numerical for euler (the paper's procedure, whose first-order errors
        in opening and closing cancel in the long-pulse zone)."""
        kw = self._run_kw(integrator, rtol, atol, dt_ms, closing_horizon_ms, closing)
        ts = _times("injection_time_ms", injection_time_ms)
        return _core.gas_chart(ts, _real("pressure_bar", pressure_bar), parallel=bool(parallel), model=model, **kw)

    def sweep(self, injection_time_ms: Union[Sequence[float], np.ndarray],
              pressures_bar: Union[float, Sequence[float], np.ndarray] = 9.0, *,
              param_sets: Optional[Sequence["GasInjector"]] = None, integrator: str = "dopri5",
              rtol: float = 1e-8, atol: Optional[float] = None, dt_ms: float = PAPER_EULER_DT_MS,
              closing_horizon_ms: float = 100.0, closing: str = "auto") -> GasSweep:
        """2-D sweep: (parameter sets x pressures) x pulse lengths, parallel across items. Each
        item fails alone (its row is NaN, its error in ``errors``). ``param_sets`` default:
        this injector only. Rows are ordered set-major: (set 0, p0), (set 0, p1), ..."""
        ts = _times("injection_time_ms", injection_time_ms)
        ps = np.atleast_1d(np.asarray(pressures_bar, dtype=float))
        if ps.ndim != 1 or ps.size == 0:
            raise TypeError(f"pressures_bar must be a number or a non-empty 1-D array, got shape {ps.shape}")
        sets = [self] if param_sets is None else list(param_sets)
        if not sets or not all(isinstance(s, GasInjector) for s in sets):
            raise TypeError("param_sets must be a non-empty sequence of GasInjector")
        items, plist, elist, pressures = [], [], [], []
        for i, s in enumerate(sets):
            dim = s.dimensionless()
            for j, p in enumerate(ps):
                items.append((i, j))
                plist.append(dim)
                elist.append(s._effects)
                pressures.append(float(p))
        kw = dict(integrator=_check_integrator(integrator), rtol=_real("rtol", rtol),
                  atol=None if atol is None else _real("atol", atol), dt_ms=_real("dt_ms", dt_ms),
                  closing_horizon_ms=_real("closing_horizon_ms", closing_horizon_ms), closing=closing)
        masses, errors = _core.gas_sweep(ts, np.asarray(pressures, dtype=np.float64), plist, elist,
                                         form="dimensionless", **kw)
        return GasSweep(injection_time_ms=ts, pressures_bar=ps, masses_mg=masses, errors=list(errors), items=items)
