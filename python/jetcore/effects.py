"""Effects: physical mechanisms a paper's base model leaves out (spec/effects.md), as optional
terms of the Rust models, off at a null value.

Built-in effects live in the Rust core (their equations are documented there, in
``rust/core/src/models/gas/effects.rs`` and ``rust/core/src/models/jet/effects.rs``); this module
is their catalogue: name, one-line physics, source, parameters with units, null value and bounds.
A :class:`CustomEffect` is a user's own term, written as an expression over the model's state,
inputs and its own parameters, attached to a slot; it is parsed once and evaluated inside the
Rust integrator (``rust/core/src/custom.rs``), and is then used like a built-in one.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Optional, Sequence

from jetcore import _core
from jetcore.calibrate import FreeParameter

MODELS = ("gas_injector", "jet_injector")


@dataclass(frozen=True)
class EffectParam:
    """One parameter of an effect: off at ``null``, allowed in [lower, upper]."""

    name: str
    unit: str
    null: float
    lower: float
    upper: float
    scale: float

    def free(self) -> FreeParameter:
        return FreeParameter(self.name, self.lower, self.upper, self.scale)

    @property
    def one_sided(self) -> bool:
        """The null value is a bound: the effect can only act one way."""
        return self.null <= self.lower or self.null >= self.upper


@dataclass(frozen=True)
class Effect:
    name: str
    model: str
    description: str
    source: str
    params: tuple
    term: str = ""

    @property
    def param_names(self) -> list[str]:
        return [p.name for p in self.params]

    def free(self) -> list[FreeParameter]:
        return [p.free() for p in self.params]

    def null_values(self) -> dict:
        return {p.name: p.null for p in self.params}

    def to_dict(self) -> dict:
        return {"name": self.name, "model": self.model, "description": self.description, "source": self.source,
                "term": self.term, "params": [{"name": p.name, "unit": p.unit, "null": p.null, "lower": p.lower,
                                               "upper": p.upper} for p in self.params]}


@dataclass(frozen=True)
class CustomEffect(Effect):
    """A user-defined effect: ``expression`` on ``slot``, over the model's variables and the
    effect's own parameters (see :data:`SLOTS` and :data:`VARIABLES`)."""

    slot: str = ""
    expression: str = ""

    @property
    def custom(self) -> bool:
        return True

    def to_dict(self) -> dict:
        d = super().to_dict()
        d.update({"slot": self.slot, "expression": self.expression})
        return d


#: Slots and variables of user-defined terms (rust/core/src/custom.rs).
SLOTS = {
    "gas_injector": ("needle_force", "coil_voltage", "flow_area_factor"),
    "jet_injector": ("piston_force", "coil_force", "coil_voltage", "flow_area_factor"),
}
VARIABLES = {
    "gas_injector": ("t_ms", "X", "dX", "I", "i_A", "P", "F_em", "on"),
    "jet_injector": ("t_ms", "i_A", "y1_mm", "v1", "y2_mm", "v2", "P_MPa", "d_mm", "V"),
}

# One-line physics and source of each built-in effect (spec/effects.md).
_GAS_TEXT = {
    "lift_saturated_flow": ("the flow area stops growing with lift once the curtain area exceeds the seat/nozzle area",
                            "paper 001 eq. 16 assumes A_out proportional to lift up to full lift; poppet-valve curtain area"),
    "eddy_current_lag": ("eddy currents in the core delay the magnetic force behind the current",
                         "paper 001 sec. 2.2 uses a static force law; first-order eddy-current lag models"),
    "supply_droop": ("the supply/driver has a source resistance, so the coil sees less than V",
                     "paper 001 Fig. 2 (IGBT driver); Thevenin source"),
    "current_decay": ("after the pulse the current decays through the flyback path instead of dropping at once",
                      "paper 001: 'instantaneous drop' of the current at the pulse end"),
    "gap_dependent_force": ("the magnetic force grows as the air gap closes",
                            "paper 001 sec. 2.2 assumes dL/dx = 0 (c1, c2 constant); reluctance force ~ 1/gap^2"),
    "asymmetric_restitution": ("the seat and the lift stop have different restitution",
                               "paper 001 eq. 12 uses one xi for both stops"),
    "rail_pressure_drop": ("the upstream pressure sags while gas flows out of a finite rail volume",
                           "paper 001 sec. 4: gas flow transients neglected"),
}
_JET_TEXT = {
    "semi_inductance": ("coil impedance rising like omega^0.5 (eddy currents in the pole piece)",
                        "paper 000: future work; Leach/Wright LR-2 loudspeaker models"),
    "nonlinear_tip_stiffness": ("the rubber piston tip stiffens with compression",
                                "paper 000: future work on the tip; cubic hardening spring"),
    "bl_variation": ("the force constant varies with coil position",
                     "paper 000 measured Bl = 8.98 +- 1.51 N/A, quadratic in position"),
    "orifice_discharge": ("vena contracta: the jet carries less than the ideal Bernoulli flow",
                          "paper 000 eq. 8 assumes ideal flow; discharge coefficient of sharp orifices"),
    "orifice_distension": ("the orifice widens under pressure",
                           "paper 000: future FE work on the orifice geometry"),
    "eddy_current_lag": ("eddy currents in the motor's core delay the force behind the current",
                         "paper 000 sec. II (coil as first-order low-pass)"),
}


#: A typical (moderate) size of each built-in effect parameter: sets finite-difference steps,
#: refit starts and the strengths the tests use. Physical judgement, not tuned: a tenth of a ms of
#: lag, an ohm of source resistance against the 5.4 ohm coil, ten percent of flow area, ...
TYPICAL = {
    "lift_saturation": 0.1, "tau_eddy_ms": 0.1, "source_resistance_ohm": 1.0, "tau_off_ms": 0.1,
    "gap_force_gain": 0.1, "xi_seat_delta": 0.05, "rail_compliance": 0.02,
    "semi_inductance_K": 0.02, "tip_cubic_stiffness": 1e10, "bl_curvature": 0.002, "discharge_loss": 0.05,
    "orifice_compliance": 0.005,
}


def _scale(null: float, lower: float, upper: float, name: str = "") -> float:
    """A typical magnitude: :data:`TYPICAL`, else a tenth of the allowed range on the acting side."""
    if name in TYPICAL:
        return TYPICAL[name]
    span = (upper - null) if upper > null else (null - lower)
    if not math.isfinite(span) or span <= 0:
        span = max(abs(null), 1.0)
    return 0.1 * span


def _gas_catalogue() -> list[Effect]:
    out = []
    for e in _core.gas_effects_catalogue():
        lo, hi = float(e["lower"]), float(e["upper"])
        if e["open_bounds"]:  # keep clear of an open bound
            w = 1e-6 * (hi - lo)
            lo, hi = lo + w, hi - w
        p = EffectParam(e["parameter"], e["unit"], float(e["null"]), lo, hi,
                        _scale(float(e["null"]), lo, hi, e["parameter"]))
        desc, src = _GAS_TEXT.get(e["name"], (e["term"], "spec/effects.md"))
        out.append(Effect(e["name"], "gas_injector", desc, src, (p,), e["term"]))
    return out


def _jet_catalogue() -> list[Effect]:
    by_effect: dict = {}
    for s in _core.jet_param_specs():
        if s.get("effect"):
            lo, hi = float(s["lo"]), float(s["hi"])
            null = float(s["default"])
            by_effect.setdefault(s["effect"], []).append(
                (EffectParam(s["name"], s["unit"], null, lo, hi, _scale(null, lo, hi, s["name"])), s.get("doc", "")))
    out = []
    for name, items in by_effect.items():
        desc, src = _JET_TEXT.get(name, (items[0][1], "spec/effects.md"))
        out.append(Effect(name, "jet_injector", desc, src, tuple(p for p, _ in items), items[0][1]))
    return out


_CATALOGUE: dict = {}


def catalogue(model: str) -> list[Effect]:
    """The built-in effects of ``model`` ('gas_injector' or 'jet_injector')."""
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; allowed: {', '.join(MODELS)}")
    if model not in _CATALOGUE:
        _CATALOGUE[model] = _gas_catalogue() if model == "gas_injector" else _jet_catalogue()
    return list(_CATALOGUE[model])


def get(model: str, name: str, custom: Sequence[Effect] = ()) -> Effect:
    """An effect by name: a built-in one of ``model`` or one of ``custom``."""
    for e in list(custom) + catalogue(model):
        if e.name == name:
            return e
    known = [e.name for e in list(custom) + catalogue(model)]
    raise ValueError(f"unknown effect {name!r} for {model}; known: {', '.join(known)}")


_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def custom_effect(model: str, name: str, slot: str, expression: str, params: dict,
                  description: str = "", source: str = "user-defined") -> CustomEffect:
    """A user-defined effect. ``params`` maps each parameter name to
    ``{"null": 0.0, "lower": 0.0, "upper": 1.0, "unit": "N"}`` (``unit`` optional). The
    expression is compiled once here to report errors early, and again inside every run."""
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; allowed: {', '.join(MODELS)}")
    if slot not in SLOTS[model]:
        raise ValueError(f"unknown slot {slot!r} for {model}; allowed: {', '.join(SLOTS[model])}")
    if not _NAME.match(name or ""):
        raise ValueError(f"effect name {name!r} must be an identifier")
    ps = []
    for pname, spec in params.items():
        if not _NAME.match(pname) or pname in VARIABLES[model]:
            raise ValueError(f"parameter name {pname!r} must be an identifier that is not a model variable")
        try:
            null, lo, hi = float(spec["null"]), float(spec["lower"]), float(spec["upper"])
        except (KeyError, TypeError, ValueError):
            raise ValueError(f"parameter {pname!r} needs numbers 'null', 'lower' and 'upper'") from None
        if not (lo <= null <= hi and lo < hi):
            raise ValueError(f"parameter {pname!r}: need lower <= null <= upper (got {lo}, {null}, {hi})")
        ps.append(EffectParam(pname, str(spec.get("unit", "")), null, lo, hi, _scale(null, lo, hi)))
    eff = CustomEffect(name, model, description or f"{slot} += {expression}", source, tuple(ps),
                       f"{slot}: {expression}", slot=slot, expression=expression)
    _core.check_custom_terms(model, [(slot, expression)], [p.name for p in ps])
    return eff


def load_custom(path: str, model: Optional[str] = None) -> list[CustomEffect]:
    """User-defined effects from a JSON file: a list of objects with ``name``, ``slot``,
    ``expression``, ``params`` (and optionally ``model``, ``description``)."""
    import json

    with open(path, encoding="utf-8") as fh:
        try:
            items = json.load(fh)
        except json.JSONDecodeError as e:
            raise ValueError(f"{path}:{e.lineno}: not valid JSON: {e.msg}") from None
    if isinstance(items, dict):
        items = [items]
    out = []
    for k, it in enumerate(items):
        if not isinstance(it, dict):
            raise ValueError(f"{path}: item {k} must be an object")
        m = it.get("model", model)
        try:
            out.append(custom_effect(m, it["name"], it["slot"], it["expression"], it.get("params", {}),
                                     it.get("description", "")))
        except KeyError as e:
            raise ValueError(f"{path}: item {k} lacks {e.args[0]!r}") from None
        except ValueError as e:
            raise ValueError(f"{path}: item {k}: {e}") from None
    return out
