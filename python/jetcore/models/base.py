"""What every injector model provides, and the registry entry that holds everything
model-specific.

Two things make a model:

- the **model object** (``GasInjector``, ``JetInjector``): one parameter set with its effects,
  immutable, simulated by the Rust core. It follows :class:`InjectorModel`;
- its **kind** (a :class:`ModelKind`, one instance per model in :mod:`jetcore.models.registry`):
  the name used in measurement tables and JSON, the quantities and conditions of its
  measurement tables, every physical parameter with its unit and plausible range, the default
  free set and fit settings, the effect catalogue, how a table becomes a prediction problem, and
  how a dict becomes a model. Workflow code (fits, diagnosis, CLI) asks the kind; nothing else
  dispatches on a model's name.

A third model is one new subpackage with these two classes and one line in the registry.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Dict, List, Mapping, Optional, Protocol, Sequence, runtime_checkable

from jetcore.arguments import Range
from jetcore.fit.parameters import Parameter

__all__ = ["Quantity", "Condition", "ParameterSpec", "InjectorModel", "ModelKind"]


@dataclass(frozen=True)
class Quantity:
    """What a ``quantity`` cell of a measurement table means: its unit, whether it is one value
    per experiment (``"scalar"``) or sampled over time (``"trace"``), whether it is the model's
    input rather than something it predicts, a label for figures, and the values the model can
    take (an input's range; a measured value may be anything finite)."""

    unit: str
    kind: str
    is_input: bool = False
    label: str = ""
    allowed: Range = Range()

    @property
    def axis_label(self) -> str:
        return f"{self.label or 'value'} [{self.unit}]"


@dataclass(frozen=True)
class Condition:
    """A condition column of a measurement table: unit, the default used where the column or the
    cell is empty (None: no default), whether every row needs it, the values the model can run
    (docs/measurements.md lists them; a row outside is refused when the table is read), and the
    input quantity that replaces it (the jet's step conditions are only needed for experiments
    without a measured ``voltage`` trace)."""

    unit: str
    default: Optional[float]
    required: bool
    allowed: Range
    replaced_by_input: Optional[str] = None
    description: str = ""


@dataclass(frozen=True)
class ParameterSpec:
    """One physical parameter of a model: what the core says (name, paper symbol, unit, default,
    allowed range, meaning, source) and what fits need (a plausible range for the parameter of a
    real injector of this type, a typical scale, whether the default fit frees it, whether the
    diagnosis suspects it when it is fixed)."""

    name: str
    symbol: str
    unit: str
    default: float
    lower: float
    upper: float
    scale: float
    allowed: str
    description: str
    free_by_default: bool = False
    suspect: bool = False
    effect: Optional[str] = None
    #: The core's allowed range as numbers (``allowed`` is its text).
    bounds: Range = Range()

    def free(self) -> Parameter:
        """This parameter as a fit parameter over its plausible range."""
        return Parameter(self.name, self.lower, self.upper, self.scale, unit=self.unit)

    def to_dict(self) -> Dict[str, Any]:
        return {"name": self.name, "symbol": self.symbol, "unit": self.unit, "default": self.default,
                "lower": self.lower, "upper": self.upper, "allowed": self.allowed,
                "free_by_default": self.free_by_default, "suspect": self.suspect, "effect": self.effect,
                "description": self.description}


@runtime_checkable
class InjectorModel(Protocol):
    """A model object: one immutable parameter set with its effects."""

    KIND: ClassVar[str]

    @property
    def params(self) -> Dict[str, float]:
        """The base parameters (the model's own form), a copy."""

    @property
    def effects(self) -> Dict[str, float]:
        """The effect parameters that are off their null value, a copy."""

    def active_effects(self) -> List[str]:
        """Names of the effects that are on."""

    def value_of(self, name: str) -> float:
        """The value of any parameter the model knows (base, other form, effect)."""

    def parameter_names(self) -> List[str]:
        """Every name :meth:`with_params` accepts."""

    def with_params(self, **values: float) -> "InjectorModel":
        """A new model with some parameters changed."""

    def to_dict(self) -> Dict[str, Any]:
        """JSON-ready: ``{"model": KIND, "params": ..., "effects": ...}``."""


class ModelKind(ABC):
    """Everything model-specific, in one registry entry per model (see the module docstring)."""

    #: The name in measurement tables, JSON and the registry ("gas_injector").
    name: ClassVar[str]
    #: The short name of the CLI ("gas").
    short: ClassVar[str]
    #: A title for listings and figures.
    title: ClassVar[str]
    #: The quantities of its measurement tables.
    quantities: ClassVar[Mapping[str, Quantity]]
    #: Options of :func:`jetcore.fit.engine.fit` for this model's numerics (why: the kind says).
    fit_settings: ClassVar[Mapping[str, Any]]
    #: The region kinds of a comparison (:data:`jetcore.fit.metrics.BREAKDOWNS`).
    region_kinds: ClassVar[tuple] = ("time_window",)
    #: The boundary of the "injection_zone" regions [ms] (None: the model has none).
    zone_boundary_ms: ClassVar[Optional[float]] = None
    #: The order of the default free set (the order of its source; others follow in table order).
    free_order: ClassVar[tuple] = ()
    #: A moderate size of every catalogued effect (effect -> {parameter: value}): each makes the
    #: base fit's chi2/dof several times the noise in the bench layout. Tests and benchmarks hide
    #: these in synthetic data.
    moderate_effects: ClassVar[Mapping[str, Mapping[str, float]]] = {}

    # -- construction -------------------------------------------------------------------------
    @property
    @abstractmethod
    def model_class(self) -> type:
        """The model object's class."""

    @abstractmethod
    def default_model(self) -> InjectorModel:
        """The model with its paper (or default) parameter set and no effect."""

    @abstractmethod
    def model_from_dict(self, d: Mapping[str, Any]) -> InjectorModel:
        """A model from its ``to_dict()`` (older shapes accepted)."""

    # -- measurement tables -------------------------------------------------------------------
    @property
    @abstractmethod
    def conditions(self) -> Mapping[str, Condition]:
        """The condition columns of its measurement tables."""

    @abstractmethod
    def problem(self, model: InjectorModel, data, **options):
        """The prediction problem of ``model`` on ``data`` (a :class:`jetcore.fit.problem.Problem`)."""

    def condition_problem(self, model: InjectorModel, conditions: Mapping[str, float]) -> Optional[tuple]:
        """Why ``model`` cannot run an experiment with these ``conditions`` (defaults applied):
        ``(column, reason)``, or None. Only what depends on the model's own parameters: the
        ranges of :attr:`conditions` are checked when a table is read (default: nothing more)."""
        return None

    @abstractmethod
    def plan(self, **layout) -> tuple:
        """An experiment plan in the kind's bench layout (``layout`` overrides its defaults):
        (rows, std) with one dict per table row (conditions, ``quantity``, ``time_ms``) and the
        noise std per quantity. :func:`jetcore.data.synthetic.table` predicts and adds noise."""

    def prepare_for_fit(self, model: InjectorModel, free: Sequence[Parameter]) -> InjectorModel:
        """The model in the form a fit of ``free`` needs (default: as it is)."""
        return model

    @abstractmethod
    def discrimination_plan(self) -> tuple:
        """The experiments a diagnosis may propose to tell rivals apart, over the conditions the
        model supports: (rows, std per quantity) like :meth:`plan`, the std being the bench
        noise assumed for a quantity the data do not hold."""

    @abstractmethod
    def describe_measurement(self, conditions: Mapping[str, float], quantity: str, time_ms: Optional[float]) -> str:
        """One measurement in words ("a 2.1 ms pulse at 11 bar")."""

    # -- parameters and effects ---------------------------------------------------------------
    @abstractmethod
    def parameters(self) -> List[ParameterSpec]:
        """Every physical parameter (not the effect parameters), with a plausible range."""

    @abstractmethod
    def effects(self) -> list:
        """The built-in effect catalogue (:class:`jetcore.models.effects.Effect`)."""

    def parameter(self, name: str) -> ParameterSpec:
        for spec in self.parameters():
            if spec.name == name:
                return spec
        raise ValueError(f"{name!r} is not a {self.name} parameter; known: "
                         f"{', '.join(s.name for s in self.parameters())}")

    def default_free(self) -> List[Parameter]:
        """The documented default free set of a fit."""
        free = [s for s in self.parameters() if s.free_by_default]
        rank = {n: k for k, n in enumerate(self.free_order)}
        return [s.free() for s in sorted(free, key=lambda s: rank.get(s.name, len(rank)))]

    def tolerance_outputs(self, model: InjectorModel, names: Sequence[str], **conditions: Any):
        """What a tolerance study (:mod:`jetcore.tolerance`) computes for ``model`` when the
        parameters ``names`` vary, at the model's study ``conditions`` (keywords; a name the
        model does not take is a ValueError naming those it takes): a picklable object with
        ``axis`` (name, values: what the output columns stand for), ``quantity`` (the output's
        name with its unit), ``evaluate(rows) -> (outputs, errors)`` (one row of parameter
        values in, one row of outputs out, NaN and an error message where a run failed) and
        ``chunk_hint`` (a chunk size that keeps one chunk near a second)."""
        raise ValueError(f"the {self.name} has no tolerance study")

    def _study_conditions(self, given: Mapping[str, Any], known: Mapping[str, Any]) -> Dict[str, Any]:
        """``given`` (None values dropped) after checking that the study takes each name."""
        given = {k: v for k, v in given.items() if v is not None}
        unknown = sorted(set(given) - set(known))
        if unknown:
            raise ValueError(f"{unknown[0]} is not a condition of a {self.name} tolerance study; "
                             f"its conditions: {', '.join(known)}")
        return given

    def release_suspects(self) -> List[ParameterSpec]:
        """Fixed parameters the diagnosis also suspects (each may be freed on its own)."""
        return [s for s in self.parameters() if s.suspect and not s.free_by_default]

    def effect(self, name: str, custom: Sequence = ()):
        """An effect by name: one of ``custom`` or of the built-in catalogue."""
        known = list(custom) + self.effects()
        for e in known:
            if e.name == name:
                return e
        raise ValueError(f"unknown effect {name!r} for {self.name}; known: {', '.join(e.name for e in known)}")

    def known_free(self, custom: Sequence = ()) -> Dict[str, Parameter]:
        """Every parameter with known bounds: the physical parameters, then effect and custom
        effect parameters (their catalogue ranges)."""
        known = {s.name: s.free() for s in self.parameters()}
        for effect in list(self.effects()) + list(custom):
            for p in effect.params:
                known.setdefault(p.name, p.free())
        return known

    def smooth_experiments(self, data) -> Optional[List[str]]:
        """The experiments of ``data`` that form its smooth part, where a fit's objective has no
        near-chaotic zone; None when the model has no such zone or too little data lies there.
        A diagnosis fits there first, then on all the data (docs/diagnosis.md, "Refits")."""
        return None

    def measured_quantities(self) -> List[str]:
        """The quantities the model predicts (inputs excluded)."""
        return [q for q, spec in self.quantities.items() if not spec.is_input]

    def __repr__(self) -> str:
        return f"<model kind {self.name}: {self.title}>"
