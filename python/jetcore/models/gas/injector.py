"""The gas injector of paper 001 (a solenoid CNG injector: needle with Coulomb friction and
restitution impacts at both stops, two-branch magnetization, R-L current with back-EMF, choked
flow), simulated by the Rust core. Equations and parameters: docs/models/gas.md.

Units at this edge: injection times in ms, pressures in bar (absolute), masses in mg, mass flow
in mg/ms. Parameter dicts are SI with the unit in the name (``stiffness_n_per_m``, ``a_fo_m2``),
or the paper's dimensionless groups (``g2_minus``, ``theta_plus``, ``zeta``).

>>> inj = GasInjector.paper()
>>> round(inj.injected_mass_mg(6.0, pressure_bar=9.0), 2)
20.93
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, ClassVar, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from jetcore import _core
from jetcore import arguments as arg
from jetcore.models.views import ModelViews

__all__ = ["GasInjector", "GasInjection", "GasSweep", "PAPER_EULER_DT_MS", "FORMS", "INTEGRATORS"]

FORMS = ("dimensionless", "physical")
#: The integrators (names and limits from the core, the same for every model).
INTEGRATORS = tuple(arg.INTEGRATORS["names"])
#: The paper's integrator: Euler at a fixed 1/3200 ms.
PAPER_EULER_DT_MS = 1.0 / 3200.0
#: How the phase after the pulse end is computed (see :meth:`GasInjector.chart`).
CLOSINGS = ("auto", "analytic", "numerical")

#: effect name -> its parameter name (one parameter per gas effect)
EFFECT_PARAMETERS: Dict[str, str] = {e["name"]: e["parameter"] for e in _core.gas_effects_catalogue()}
_EFFECT_NULL = {e["parameter"]: float(e["null"]) for e in _core.gas_effects_catalogue()}
_DIMLESS_KEYS = tuple(_core.gas_paper_params().keys())
_PHYSICAL_KEYS = tuple(_core.gas_to_physical().keys())
_FITTED_MINUS = ("g2_minus", "theta_minus", "l2_minus")
# Scales and conditions of the dimensionless form: changing one means changing the physics
# (the groups are recomputed through the physical form), not rescaling a fixed set of groups.
_PHYSICAL_SCALES = ("stiffness_n_per_m", "x_max_m", "resistance_ohm", "ambient_pressure_pa", "temperature_k",
                    "gas_nu", "gas_r_j_per_kg_k", "supply_voltage_v")
_PLUS_KEYS = ("g1_plus", "g2_plus", "l1_plus", "l2_plus", "theta_plus")


def _pressure(value: Any) -> float:
    return arg.real("pressure_bar", value, 0.0, 1000.0, lo_open=True, unit="bar")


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
            t_ms=tr["t_s"] * 1e3, lift=tr["lift"], lift_mm=tr["lift_mm"], velocity_m_s=tr["velocity_m_s"],
            current_a=tr["current_a"], mass_flow_mg_per_ms=tr["mass_flow_mg_per_ms"], mass_mg=tr["mass_mg"],
            pressure_bar=tr["pressure_bar"], samples=smp, events=ev, injected_mass_mg=float(d["mass_mg"]),
            end_ms=float(d["end_s"]) * 1e3, opened=bool(d["opened"]), choked=bool(d["choked"]),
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


class GasInjector(ModelViews):
    """A gas-injector parameter set with its effects.

    Build it from the paper set (:meth:`paper`), from physical SI parameters
    (:meth:`from_physical`) or from the dimensionless groups (:meth:`from_dimensionless`);
    missing names take the paper's values. Objects are immutable: :meth:`with_params` returns
    a new one.
    """

    KIND: ClassVar[str] = "gas_injector"

    def __init__(self, params: Optional[Mapping[str, float]] = None, *, form: str = "dimensionless",
                 effects: Optional[Mapping[str, float]] = None):
        form = arg.choice("form", form, FORMS)
        if params is not None and not isinstance(params, Mapping):
            raise TypeError(f"params must be a mapping of parameter name -> value, got {arg.short(params)}")
        if effects is not None and not isinstance(effects, Mapping):
            raise TypeError(f"effects must be a mapping of effect parameter -> value, got {arg.short(effects)}")
        checked = {}
        for k, v in dict(params or {}).items():
            if not isinstance(k, str):
                raise TypeError(f"parameter names must be str, got {arg.short(k)}")
            checked[k] = arg.real(k, v)
        self._form = form
        self._params: Dict[str, float] = dict(_core.gas_check_params(checked, form))
        self._effects: Dict[str, float] = {}
        for k, v in dict(effects or {}).items():
            key = EFFECT_PARAMETERS.get(k, k)
            if key not in _EFFECT_NULL:
                raise ValueError(f"unknown effect {k!r}; known: {', '.join(sorted(EFFECT_PARAMETERS))} "
                                 f"(parameters: {', '.join(sorted(_EFFECT_NULL))})")
            value = arg.real(key, v)
            if value != _EFFECT_NULL[key]:
                self._effects[key] = value
        # The effects' ranges may depend on the parameters (the seat restitution on xi).
        _core.gas_check_effects(self._effects, self._params, form)

    # ------------------------------------------------------------------ construction
    @classmethod
    def paper(cls, plus_set: str = "table", supply_voltage_v: Optional[float] = None) -> "GasInjector":
        """The paper set (Tables 3, 4; air, 13 V, A_FO = 2.0 mm^2). ``plus_set="derived"``: the
        exactly continuous "+" set of eqs. 18-21. ``supply_voltage_v``: the same physics at
        another voltage (groups recomputed through the physical form)."""
        plus_set = arg.choice("plus_set", plus_set, ("table", "derived"))
        p = _core.gas_paper_params(plus_set == "derived")
        if supply_voltage_v is not None:
            p = _core.gas_at_supply_voltage(p, arg.real("supply_voltage_v", supply_voltage_v))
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
        """The effect parameters that are off their null value (a copy; absent = null, off)."""
        return dict(self._effects)

    def active_effects(self) -> List[str]:
        """The effects that are on (their parameter off its null value)."""
        return [e for e, p in EFFECT_PARAMETERS.items() if p in self._effects]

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

    def value_of(self, name: str) -> float:
        """Any parameter: of either form, or an effect parameter (its null value when unset)."""
        if name in _EFFECT_NULL:
            return float(self._effects.get(name, _EFFECT_NULL[name]))
        if name in self._params:
            return float(self._params[name])
        other = self.physical() if self._form == "dimensionless" else self.dimensionless()
        if name in other:
            return float(other[name])
        raise ValueError(f"unknown gas-injector parameter {name!r}")

    def parameter_names(self) -> List[str]:
        """Every name :meth:`with_params` takes: both forms and the effect parameters."""
        return list(dict.fromkeys(list(_DIMLESS_KEYS) + list(_PHYSICAL_KEYS) + list(_EFFECT_NULL)))

    def with_params(self, **kw: float) -> "GasInjector":
        """A copy with some parameters changed. Names may be parameters of either form or
        effect parameters (or effect names). In the dimensionless form, changing any of
        ``g2_minus``, ``theta_minus``, ``l2_minus`` lets the "+" set follow through eqs. 18-21
        (a "+" value given in the same call replaces the followed one), and the scales and conditions (``supply_voltage_v``,
        ``stiffness_n_per_m``, ``x_max_m``, ``resistance_ohm``, ``ambient_pressure_pa``, ...) go
        through the physics: the physical quantity changes, the groups are recomputed. Other
        names of the other form switch the object to that form."""
        effects = dict(self._effects)
        own: Dict[str, float] = {}
        other: Dict[str, float] = {}
        other_keys = _PHYSICAL_KEYS if self._form == "dimensionless" else _DIMLESS_KEYS
        own_keys = _DIMLESS_KEYS if self._form == "dimensionless" else _PHYSICAL_KEYS
        for k, v in kw.items():
            if k in EFFECT_PARAMETERS or k in _EFFECT_NULL:
                effects[EFFECT_PARAMETERS.get(k, k)] = arg.real(k, v)
            elif self._form == "dimensionless" and k in _PHYSICAL_SCALES:
                other[k] = arg.real(k, v)
            elif k in own_keys:
                own[k] = arg.real(k, v)
            elif k in other_keys:
                other[k] = arg.real(k, v)
            else:
                raise ValueError(f"unknown gas-injector parameter {k!r}; known ({self._form}): "
                                 f"{', '.join(own_keys)}; effects: {', '.join(sorted(_EFFECT_NULL))}")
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
            if fitted:  # the "+" set follows (eqs. 18-21); "+" values given too override it below
                params = dict(_core.gas_with_fitted_minus(
                    params, *(fitted.get(k, params[k]) for k in _FITTED_MINUS)))
        params.update(own)
        return GasInjector(params, form=self._form, effects=effects)

    def in_dimensionless_form(self) -> "GasInjector":
        """The same model in the dimensionless form (where freeing gamma2-, Theta-, lambda2- ties
        the "+" set through eqs. 18-21)."""
        if self._form == "dimensionless":
            return self
        return GasInjector(self.dimensionless(), form="dimensionless", effects=self._effects)

    def at_supply_voltage(self, supply_voltage_v: float) -> "GasInjector":
        """The same physics at another supply voltage (gamma2, lambda1, I_g recomputed)."""
        p = _core.gas_at_supply_voltage(self.dimensionless(), arg.real("supply_voltage_v", supply_voltage_v))
        return GasInjector(p, form="dimensionless", effects=self._effects)

    def with_derived_plus(self, inductance_ratio: Optional[float] = None) -> "GasInjector":
        """The "+" set derived from the "-" set by eqs. 18-21 (L+/L- default: Table 2's 2.60/11.0)."""
        args = () if inductance_ratio is None else (arg.real("inductance_ratio", inductance_ratio),)
        p = _core.gas_with_derived_plus(self.dimensionless(), *args)
        return GasInjector(p, form="dimensionless", effects=self._effects)

    def full_open_rate_mg_per_ms(self, pressure_bar: float) -> float:
        """The mass flow with the needle at its stop (eq. 15 with X = 1), mg/ms."""
        return float(_core.gas_flow_at(_pressure(pressure_bar), self._params, self._form)["full_open_rate_mg_per_ms"])

    def is_choked(self, pressure_bar: float) -> bool:
        """Eq. 15 holds at this pressure: p / p_amb >= ((nu + 1) / 2)^(nu / (nu - 1))."""
        return bool(_core.gas_flow_at(_pressure(pressure_bar), self._params, self._form)["choked"])

    def parameter_table(self) -> List[Dict[str, Any]]:
        """Every parameter of the model's form, then every effect parameter (at its null when the
        effect is off): name, symbol, value, unit, default, range, effect, description."""
        rows = [{"name": s["name"], "symbol": s["symbol"], "value": self._params[s["name"]], "unit": s["unit"],
                 "default": float(s["default"]), "range": s["range"], "effect": None, "description": s["doc"]}
                for s in _core.gas_param_specs(self._form)]
        rows += [{"name": e["parameter"], "symbol": "", "value": self._effects.get(e["parameter"], float(e["null"])),
                  "unit": e["unit"], "default": float(e["null"]), "range": f"[{e['lower']:g}, {e['upper']:g}]",
                  "effect": e["name"], "description": e["term"]} for e in _core.gas_effects_catalogue()]
        return rows

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> Dict[str, Any]:
        """A JSON-ready dict: {"model": "gas_injector", "form", "params", "effects"}."""
        return {"model": self.KIND, "form": self._form, "params": dict(self._params), "effects": dict(self._effects)}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "GasInjector":
        """Inverse of :meth:`to_dict` (``"model": "gas"`` of older files accepted)."""
        if not isinstance(d, Mapping):
            raise TypeError(f"from_dict expects a mapping, got {type(d).__name__}")
        if d.get("model", cls.KIND) not in (cls.KIND, "gas"):
            raise ValueError(f"model = {d.get('model')!r}; this is the gas injector ({cls.KIND!r})")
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
    def _run_kw(self, integrator, rtol, atol, dt_ms, closing_horizon_ms, closing="auto") -> Dict[str, Any]:
        return dict(params=self._params, effects=self._effects, form=self._form,
                    closing_horizon_ms=arg.real("closing_horizon_ms", closing_horizon_ms, 1e-3, 1e6, unit="ms"),
                    closing=arg.choice("closing", closing, CLOSINGS),
                    **arg.integrator_options(integrator, rtol, atol, dt_ms))

    def simulate(self, injection_time_ms: float, pressure_bar: float = 9.0, *, integrator: str = "dopri5",
                 rtol: float = 1e-8, atol: Optional[float] = None, dt_ms: float = PAPER_EULER_DT_MS,
                 sample_times_ms: Optional[Sequence[float]] = None, closing_horizon_ms: float = 100.0,
                 event_samples: Optional[int] = None, closing: str = "auto") -> GasInjection:
        """One injection of ``injection_time_ms`` at rail pressure ``pressure_bar`` (absolute):
        trajectory, dense samples at ``sample_times_ms`` (sorted), event log, injected mass.
        ``atol`` defaults to ``rtol`` (the state is O(1)); ``dt_ms`` is the fixed step of
        'euler' / 'rk4' (paper: 1/3200 ms). ``closing``: the phase after the pulse end in closed
        form ("analytic", where it is linear: also with eddy_current_lag and current_decay),
        integrated ("numerical"), or "auto" (closed form for dopri5 / rk4, numerical for euler);
        see :meth:`chart`."""
        kw = self._run_kw(integrator, rtol, atol, dt_ms, closing_horizon_ms, closing)
        samples = None if sample_times_ms is None else arg.times_ms("sample_times_ms", sample_times_ms, 0.0, arg.MAX_TIME_MS)
        if event_samples is not None:
            event_samples = arg.integer("event_samples", event_samples, 0, 64)
        d = _core.gas_simulate(arg.real("injection_time_ms", injection_time_ms, 0.0, arg.MAX_TIME_MS, unit="ms"),
                               _pressure(pressure_bar), sample_times_ms=samples, event_samples=event_samples, **kw)
        return GasInjection._from_core(d)

    def injected_mass_mg(self, injection_time_ms: float, pressure_bar: float = 9.0, *, integrator: str = "dopri5",
                         rtol: float = 1e-8, atol: Optional[float] = None, dt_ms: float = PAPER_EULER_DT_MS,
                         closing_horizon_ms: float = 100.0, model: str = "dimensionless",
                         closing: str = "auto") -> float:
        """The injected mass of one pulse [mg] (eq. 16, closing bounces included).
        ``model="si"`` runs the SI form of the base model instead (a check). ``closing``: see
        :meth:`chart`."""
        kw = self._run_kw(integrator, rtol, atol, dt_ms, closing_horizon_ms, closing)
        return float(_core.gas_injected_mass_mg(
            arg.real("injection_time_ms", injection_time_ms, 0.0, arg.MAX_TIME_MS, unit="ms"), _pressure(pressure_bar),
            model=arg.choice("model", model, ("dimensionless", "si")), **kw))

    def chart(self, injection_time_ms: Union[float, Sequence[float], np.ndarray], pressure_bar: float = 9.0, *,
              integrator: str = "dopri5", rtol: float = 1e-8, atol: Optional[float] = None,
              dt_ms: float = PAPER_EULER_DT_MS, closing_horizon_ms: float = 100.0, parallel: bool = True,
              model: str = "dimensionless", closing: str = "auto") -> np.ndarray:
        """The injected-mass chart [mg] for the pulse lengths ``injection_time_ms`` (any order):
        the opening phase is integrated once, the closing phases in parallel (bit-identical to
        serial).

        ``closing`` is how the phase after the pulse end is computed: "analytic" in closed form
        wherever it is linear (exact): the base model and every effect but rail_pressure_drop,
        eddy_current_lag and current_decay included (alone or together; their decaying coil force
        is solved in closed form, the events on it located exactly), except gap_dependent_force
        together with one of them; "numerical" with the integrator (also what "analytic" falls
        back to where the closed form does not apply: rail_pressure_drop, user-defined terms,
        gap_dependent_force with a decaying force, a time constant within 1 % of a resonance);
        "auto" (default): closed form for dopri5 and rk4, numerical for euler (the paper's
        procedure, whose first-order errors in opening and closing cancel in the long-pulse
        zone)."""
        kw = self._run_kw(integrator, rtol, atol, dt_ms, closing_horizon_ms, closing)
        ts = arg.times_ms("injection_time_ms", injection_time_ms, 0.0, arg.MAX_TIME_MS)
        return _core.gas_chart(ts, _pressure(pressure_bar), parallel=arg.flag("parallel", parallel),
                               model=arg.choice("model", model, ("dimensionless", "si")), **kw)

    def sweep(self, injection_time_ms: Union[Sequence[float], np.ndarray],
              pressures_bar: Union[float, Sequence[float], np.ndarray] = 9.0, *,
              param_sets: Optional[Sequence["GasInjector"]] = None, integrator: str = "dopri5",
              rtol: float = 1e-8, atol: Optional[float] = None, dt_ms: float = PAPER_EULER_DT_MS,
              closing_horizon_ms: float = 100.0, closing: str = "auto") -> GasSweep:
        """2-D sweep: (parameter sets x pressures) x pulse lengths, parallel across items. Each
        item fails alone (its row is NaN, its error in ``errors``). ``param_sets`` default:
        this injector only. Rows are ordered set-major: (set 0, p0), (set 0, p1), ..."""
        ts = arg.times_ms("injection_time_ms", injection_time_ms, 0.0, arg.MAX_TIME_MS)
        ps = arg.array_1d("pressures_bar", pressures_bar, allow_scalar=True)  # a bad one fails its item alone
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
        kw = dict(closing_horizon_ms=arg.real("closing_horizon_ms", closing_horizon_ms, 1e-3, 1e6, unit="ms"),
                  closing=arg.choice("closing", closing, CLOSINGS), **arg.integrator_options(integrator, rtol, atol, dt_ms))
        masses, errors = _core.gas_sweep(ts, np.asarray(pressures, dtype=np.float64), plist, elist,
                                         form="dimensionless", **kw)
        return GasSweep(injection_time_ms=ts, pressures_bar=ps, masses_mg=masses, errors=list(errors), items=items)
