"""The gas injector's registry entry (:data:`KIND`): its measurement vocabulary, every parameter
with a plausible range, the default free set and fit settings, the effect catalogue, its bench
layout, and how a table becomes a prediction problem. docs/models/gas.md explains the choices.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Mapping, Optional, Sequence

import numpy as np

from jetcore import _core
from jetcore import arguments as arg
from jetcore.arguments import Range
from jetcore.models.base import ModelKind, ParameterSpec
from jetcore.models.effects import catalogue_from
from jetcore.models.gas.injector import GasInjector
from jetcore.models.gas.problem import GasProblem
from jetcore.models.gas.schema import CONDITIONS, QUANTITIES

__all__ = ["GasKind", "KIND", "PLAUSIBLE", "TYPICAL_EFFECT_SIZES"]

# name -> (lower, upper, scale, free by default, suspect when fixed). Plausible ranges of the
# dimensionless groups for an injector of this type (not tuned to any data): the paper's value
# within a factor of a few, inside the core's allowed range. The default free set is the seven
# groups paper 001 calibrated on its 9 bar chart (section 3.2), the flow area A_FO, which the paper
# does not give, and two constants the chart pins that a bench part does not know well: the
# natural frequency omega_n (Table 5 fitted it) and the magnetization knee I_g (each changes a
# chart at 8-10 bar by chi^2 of 20-800 at 5 %, 0.05 mg noise). Freeing gamma2-, Theta- or
# lambda2- moves the "+" branch with them through eqs. 18-21, as in the paper. Suspects (released
# one at a time by a diagnosis) are the fixed constants a chart can see: the release law of
# eq. 17, g5, the "+" branch's offset g1+ and the remanent offsets g1- and c1/c2.
PLAUSIBLE: Dict[str, tuple] = {
    "g1_minus": (0.0, 2.0, 0.5, False, True),  # a remanent force (Table 3: 0)
    "g2_minus": (0.0, 50.0, 10.5, True, False),
    "l1_minus": (-1.0, 1.0, 0.1, False, False),
    "l2_minus": (0.0, 10.0, 0.5, True, False),
    "theta_minus": (0.05, 20.0, 1.4, True, False),
    "g1_plus": (0.0, 10.0, 3.34, False, True),
    "g2_plus": (0.0, 10.0, 2.48, False, False),
    "l1_plus": (0.0, 0.5, 0.049, False, False),
    "l2_plus": (-1.0, 1.0, 0.1, False, False),
    "theta_plus": (0.01, 5.0, 0.33, False, False),
    "zeta": (0.0, 1.0, 0.05, True, False),  # at most critical damping
    "g3": (0.0, 10.0, 1.3, True, False),
    "g4": (0.0, 10.0, 1.7, True, False),
    "g5": (-2.0, 1.0, 0.375, False, True),  # preload and ambient-area force: a spring tolerance
    "xi": (0.0, 1.0, 0.55, True, False),  # a ratio of kinetic energies
    "i_g": (0.1, 1.0, 5.4 / 13.0, True, False),  # the magnetization knee, 0.24-2.4 A at 13 V / 5.4 ohm
    "release_i0sq_a2": (0.0, 1.0, 0.114, False, True),  # Table 1, measured on another bench
    "release_i0sq_per_bar_a2": (0.0, 1.0, 0.119, False, True),
    "release_c1_over_c2_a": (0.0, 1.0, 0.1, False, True),
    "a_fo_m2": (1e-8, 2e-5, 2e-6, True, False),  # not in the paper; at most ~7 seat areas
    "omega_n_rad_s": (2 * math.pi * 50, 2 * math.pi * 250, 2 * math.pi * 109.0, True, False),  # Table 5 fitted 109 Hz
    "x_max_m": (1e-4, 1e-3, 3e-4, False, False),
    "stiffness_n_per_m": (200.0, 1e4, 1600.0, False, False),
    "resistance_ohm": (1.0, 20.0, 5.4, False, False),
    "supply_voltage_v": (6.0, 30.0, 13.0, False, False),  # conditions: set by the bench, not fitted
    "ambient_pressure_pa": (0.8e5, 1.1e5, 1e5, False, False),
    "temperature_k": (250.0, 350.0, 293.0, False, False),
    "gas_nu": (1.2, 1.67, 1.4, False, False),
    "gas_r_j_per_kg_k": (200.0, 600.0, 287.0, False, False),
}

#: A typical (moderate) size of each effect parameter: it sets finite-difference steps, refit
#: starts and the strengths the tests use. Physical judgement, not tuned: a tenth of a ms of lag,
#: an ohm of source resistance against the 5.4 ohm coil, ten percent of flow area, ...
TYPICAL_EFFECT_SIZES = {
    "lift_saturation": 0.1, "tau_eddy_ms": 0.1, "source_resistance_ohm": 1.0, "tau_off_ms": 0.1,
    "gap_force_gain": 0.1, "xi_seat_delta": 0.05, "rail_compliance": 0.02,
}

# One-line mechanism and source of each effect (docs/effects.md).
_EFFECT_TEXT = {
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

_BENCH = {"pressures_bar": (8.0, 9.0, 10.0), "injection_times_ms": tuple(np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 10)),
          "std": 0.05}


class GasKind(ModelKind):
    name = "gas_injector"
    short = "gas"
    title = "gas injector (paper 001)"
    quantities = QUANTITIES
    #: The gas chart's bounce zone is piecewise smooth (a bounce that appears or vanishes moves a
    #: mass by ~1e-3 mg within a 1e-5 relative parameter change): least squares runs a coarse pass
    #: with 1 % difference steps (it follows the smoothed valley), then a 0.1 % pass, and stops at
    #: a relative cost change of 1e-4 (chi^2 to ~0.01 on a 100-point chart). Extra starts near the
    #: initial guess (5 % of each scale): far starts end in the rugged zone's local minima.
    fit_settings = {"fd_step": (1e-2, 1e-3), "tol": 1e-4, "start_spread": 0.05}
    #: Comparison regions: per pressure, per injection-time zone (bounce < 4 ms, linear), per
    #: trace time window.
    region_kinds = ("pressure", "injection_zone", "time_window")
    #: The bounce / linear zone boundary of the injection time (paper 001: ~4 ms at 9 bar).
    zone_boundary_ms = 4.0
    #: The gas gap force and seat restitution are mimicked to first order by the force scale and
    #: by xi, so a score test alone may miss them; the seat restitution is two-sided (here a
    #: softer seat). Sizes for the tests' layout: charts at 9 and 10 bar, 0.05 mg.
    moderate_effects = {
        "eddy_current_lag": {"tau_eddy_ms": 0.15},
        "current_decay": {"tau_off_ms": 0.15},
        "lift_saturated_flow": {"lift_saturation": 0.15},
        "rail_pressure_drop": {"rail_compliance": 0.05},
        "supply_droop": {"source_resistance_ohm": 2.0},
        "gap_dependent_force": {"gap_force_gain": 0.2},
        "asymmetric_restitution": {"xi_seat_delta": -0.15},
    }
    #: Paper 001 section 3.2's calibrated groups in its order, then the flow area.
    free_order = ("zeta", "g2_minus", "g3", "g4", "xi", "theta_minus", "l2_minus", "a_fo_m2", "omega_n_rad_s", "i_g")

    @property
    def model_class(self) -> type:
        return GasInjector

    @property
    def conditions(self):
        return CONDITIONS

    def default_model(self) -> GasInjector:
        return GasInjector.paper()

    def model_from_dict(self, d: Mapping[str, Any]) -> GasInjector:
        return GasInjector.from_dict(d)

    def problem(self, model, data, **options) -> GasProblem:
        if not isinstance(model, GasInjector):
            raise TypeError(f"a gas-injector table needs a GasInjector, got {type(model).__name__}")
        return GasProblem(model, data, **options)

    def condition_problem(self, model: GasInjector, conditions: Mapping[str, float]) -> Optional[tuple]:
        """The rail pressure must lie above the model's ambient pressure: eq. 15 is an outflow."""
        ambient_bar = model.value_of("ambient_pressure_pa") / 1e5
        p = conditions["pressure_bar"]
        if p <= ambient_bar:
            return "pressure_bar", (f"pressure_bar = {arg.short(p)} bar is not above the model's ambient pressure "
                                    f"{arg.short(ambient_bar)} bar: no gas flows out (paper 001 eq. 15)")
        return None

    def smooth_experiments(self, data) -> Optional[List[str]]:
        """The pulses past the bounce zone (injection time >= the zone boundary), where the mass
        grows smoothly with the injection time; None when they hold fewer than a quarter of the
        rows (or fewer than 10), or all of them."""
        frame = data.frame
        keep = frame["injection_time_ms"].to_numpy(dtype=float) >= self.zone_boundary_ms
        n = int(keep.sum())
        if not max(10, len(keep) / 4) <= n < len(keep):
            return None
        return list(dict.fromkeys(frame["experiment"][keep]))

    def prepare_for_fit(self, model: GasInjector, free: Sequence) -> GasInjector:
        """A physical-form model with dimensionless free groups becomes the same model in the
        dimensionless form, where freeing gamma2-, Theta-, lambda2- ties the "+" set."""
        if model.form == "dimensionless":
            return model
        groups = set(model.dimensionless()) - set(model.physical())
        return model.in_dimensionless_form() if any(p.name in groups for p in free) else model

    def parameters(self) -> List[ParameterSpec]:
        out = []
        for s in _core.gas_param_specs("dimensionless"):
            lo, hi, scale, free, suspect = PLAUSIBLE[s["name"]]
            out.append(ParameterSpec(s["name"], s["symbol"], s["unit"], float(s["default"]), lo, hi, scale,
                                     s["range"], s["doc"], free_by_default=free, suspect=suspect,
                                     bounds=Range(float(s["lo"]), float(s["hi"]), bool(s["lo_open"]))))
        return out

    def physical_parameters(self) -> List[ParameterSpec]:
        """The physical (SI) form's parameters, for listings (fits use the dimensionless form)."""
        return [ParameterSpec(s["name"], s["symbol"], s["unit"], float(s["default"]), float(s["lo"]), float(s["hi"]),
                              max(abs(float(s["default"])), 1e-300), s["range"], s["doc"])
                for s in _core.gas_param_specs("physical")]

    def tolerance_outputs(self, model, names, **conditions):
        """The injected-mass chart: conditions pressure_bar, from_ms, to_ms, step_ms (:mod:`.tolerance`)."""
        from jetcore.models.gas.tolerance import CONDITIONS, chart_outputs

        return chart_outputs(model, names, **self._study_conditions(conditions, CONDITIONS))

    def effects(self) -> list:
        entries = []
        for e in _core.gas_effects_catalogue():
            lo, hi = float(e["lower"]), float(e["upper"])
            if e["open_bounds"]:  # keep clear of an open bound
                w = 1e-6 * (hi - lo)
                lo, hi = lo + w, hi - w
            entries.append({"effect": e["name"], "name": e["parameter"], "unit": e["unit"], "null": e["null"],
                            "lower": lo, "upper": hi, "term": e["term"]})
        return catalogue_from(self.name, entries, _EFFECT_TEXT, TYPICAL_EFFECT_SIZES)

    def plan(self, *, pressures_bar: Sequence[float] = _BENCH["pressures_bar"],
             injection_times_ms: Sequence[float] = _BENCH["injection_times_ms"], std: Optional[float] = None,
             supply_voltage_V: Optional[float] = None, temperature_K: Optional[float] = None,
             traces: Optional[Mapping[str, Sequence[float]]] = None, trace_std: Optional[Mapping[str, Any]] = None,
             traces_at_ms: Optional[Sequence[float]] = None) -> tuple:
        """An injected-mass chart per pressure, one experiment per (pressure, injection time),
        pressure-major, ids ``p9_000, p9_001, ...``; ``std`` the scatter of each mass [mg]
        (default 0.05, the paper's repeatability scale); optional sampled ``traces`` per
        experiment (quantity ``current`` [A] or ``needle_lift`` [mm] -> sample times [ms from
        the pulse start]) with their ``trace_std`` (required: a trace's noise is not guessed),
        at the injection times ``traces_at_ms`` (default: all)."""
        pressures = _distinct_positive("pressures_bar", pressures_bar)
        times = _distinct_positive("injection_times_ms", injection_times_ms)
        traces = dict(traces or {})
        trace_std = dict(trace_std or {})
        for quantity in traces:
            spec = QUANTITIES.get(quantity)
            if spec is None or spec.kind != "trace":
                known = [q for q, s in QUANTITIES.items() if s.kind == "trace"]
                raise ValueError(f"traces: {quantity!r} is not a gas-injector trace quantity (known: {', '.join(known)})")
            if quantity not in trace_std:
                raise ValueError(f"trace_std has no std for {quantity!r}; give trace_std={{{quantity!r}: ...}}")
        unknown = sorted(set(trace_std) - set(traces))
        if unknown:
            raise ValueError(f"trace_std names {unknown[0]!r}, which is not among traces")
        samples = {q: arg.times_ms(f"traces[{q}]", t, increasing=True) for q, t in traces.items()}
        with_traces = None if traces_at_ms is None else set(np.round(_distinct_positive("traces_at_ms", traces_at_ms), 12))
        voltage = CONDITIONS["supply_voltage_V"].default if supply_voltage_V is None else supply_voltage_V
        temperature = CONDITIONS["temperature_K"].default if temperature_K is None else temperature_K
        digits = len(str(len(times) - 1))
        rows = []
        for p in pressures:
            for i, t in enumerate(times):
                base = dict(model=self.name, experiment=f"p{p:g}_{i:0{digits}d}", pressure_bar=float(p),
                            injection_time_ms=float(t), supply_voltage_V=float(voltage), temperature_K=float(temperature))
                rows.append(dict(base, quantity="injected_mass", time_ms=np.nan))
                if with_traces is None or round(float(t), 12) in with_traces:
                    for quantity, ts in samples.items():
                        rows.extend(dict(base, quantity=quantity, time_ms=float(s)) for s in ts)
        return rows, {"injected_mass": _BENCH["std"] if std is None else std, **trace_std}


    def discrimination_plan(self) -> tuple:
        """Charts at 2 to 20 bar (every bar; the flow is choked from 1.9 bar, and eq. 17 opens the
        needle up to ~24 bar), pulses of 1 to 6 ms every 0.1 ms."""
        times = tuple(np.round(np.arange(1.0, 6.0 + 1e-9, 0.1), 10))
        return self.plan(pressures_bar=tuple(float(p) for p in range(2, 21)), injection_times_ms=times)

    def describe_measurement(self, conditions, quantity, time_ms) -> str:
        what = "the injected mass of" if quantity == "injected_mass" else f"the {quantity} at {time_ms:g} ms of"
        return f"{what} a {conditions['injection_time_ms']:g} ms pulse at {conditions['pressure_bar']:g} bar"


def _distinct_positive(name: str, values) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a number or a non-empty 1-D sequence")
    bad = np.flatnonzero(~np.isfinite(arr) | (arr <= 0))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] = {arr[bad[0]]} must be finite and > 0")
    if np.unique(arr).size != arr.size:
        raise ValueError(f"{name} repeats a value; each condition is one experiment")
    return arr


KIND = GasKind()
