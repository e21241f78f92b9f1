"""The jet injector's registry entry (:data:`KIND`): its measurement vocabulary, every parameter
with a plausible range, the default free set and fit settings, the effect catalogue, its bench
layout, and how a table becomes a prediction problem. docs/models/jet.md explains the choices.
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Sequence, Union

import numpy as np

from jetcore import _core
from jetcore import arguments as arg
from jetcore.arguments import Range
from jetcore.models.base import ModelKind, ParameterSpec
from jetcore.models.effects import catalogue_from
from jetcore.models.jet.injector import JetInjector
from jetcore.models.jet.problem import JetProblem
from jetcore.models.jet.schema import CONDITIONS, QUANTITIES

__all__ = ["JetKind", "KIND", "PLAUSIBLE", "TYPICAL_EFFECT_SIZES", "PAPER_TIMES_MS"]

# name -> (lower, upper, scale, free by default, suspect when fixed). Plausible ranges for a
# moving-coil jet injector of this size (not tuned to any data). The default free set is paper
# 000's Table I (the parameters it set by hand) except the piston damping D_P: it enters the
# piston equation (eq. 2) exactly as the viscous friction C_VF does (both multiply dy2/dt), so no
# data can separate them; D_P stays at 0.01 N s/m and C_VF carries the sum. The breakaway ratio
# C_BF is bounded at 1.15: above ~1.17 steady sliding becomes a stick-slip limit cycle that the
# paper's steady ~180 m/s rules out (docs/models/jet.md). The default set adds the two constants
# that position traces pin and that a bench part does not know well: the rubber tip's stiffness
# K_p and the force constant Bl (measured 8.98 +- 1.51 N/A); each changes a 304 V step's traces
# by chi^2 > 1000 at 5 % (0.02 mm noise). Suspects (released one at a time by a diagnosis): the
# coil's R, L and m_c, and on the fluid side the bulk modulus B_af only: to first order the
# fluid-side parameters (A_p, L_f, rho, B_af, the orifice radius) and the orifice effects move
# the traces in one direction (cosines 0.996-1.000), so one suspect stands for them; the
# geometry (A_p, L_f, r_o) and the fluid (rho) a bench knows.
PLAUSIBLE: Dict[str, tuple] = {
    "coil_resistance_ohm": (4.0, 16.0, 8.4, False, True),  # ~ -0.99 correlated with Bl on a step
    "coil_inductance_H": (2e-3, 3e-2, 8.4e-3, False, True),
    "force_constant_N_A": (6.0, 12.0, 8.98, True, False),  # paper: 8.98 +- 1.51 N/A: free by default
    "coil_mass_kg": (0.02, 0.2, 0.06, False, True),
    "piston_mass_kg": (5e-4, 1e-2, 2e-3, False, False),  # results barely depend on it
    "coil_damping_N_s_m": (0.0, 200.0, 15.0, True, False),
    "piston_damping_N_s_m": (0.0, 10.0, 0.01, False, False),  # indistinguishable from C_VF
    "tip_stiffness_N_m": (2e4, 5e5, 1e5, True, False),  # a rubber tip: free by default
    "preload_force_N": (0.0, 50.0, 4.0, True, False),
    "coulomb_pressure_coeff_m2": (0.0, 5e-5, 9e-6, True, False),
    "breakaway_ratio": (1.0, 1.15, 0.1, True, False),
    "stribeck_coeff_s_m": (0.0, 100.0, 5.0, True, False),
    "viscous_friction_N_s_m": (0.0, 100.0, 9.36, True, False),
    "regularization_speed_m_s": (1e-3, 0.05, 0.01, False, False),  # numerics of eq. 5, not physics
    "bulk_modulus_Pa": (2e8, 2e9, 6.4e8, False, True),  # the fluid side's one suspect (see below)
    "orifice_radius_m": (5e-5, 2e-4, 9.6e-5, False, False),  # measured (paper: 96 um)
    "piston_area_m2": (5e-6, 2e-5, 9.62e-6, False, False),
    "fluid_length_m": (0.01, 0.08, 0.035, False, False),
    "density_kg_m3": (900.0, 1100.0, 1000.0, False, False),
    "laminar_jet_speed_m_s": (0.0, 1.0, 0.0625, False, False),  # numerics of eq. 8 near P = 0
}

#: A typical (moderate) size of each effect parameter (see the gas kind's table for what it sets).
TYPICAL_EFFECT_SIZES = {
    "semi_inductance_K": 0.02, "tip_cubic_stiffness": 1e10, "bl_curvature": 0.002, "discharge_loss": 0.05,
    "orifice_compliance": 0.005, "tau_eddy_ms": 0.1,
}

_EFFECT_TEXT = {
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

#: The paper's validation window (Fig. 2: 18 ms of the 304 V step), every 0.1 ms.
PAPER_TIMES_MS = tuple(np.round(np.arange(0.0, 18.0 + 1e-9, 0.1), 10))
_BENCH = {"times_ms": tuple(np.round(np.arange(0.5, 25.0 + 1e-9, 0.5), 10)), "std": 0.02}


class JetKind(ModelKind):
    name = "jet_injector"
    short = "jet"
    title = "needle-free jet injector (paper 000)"
    quantities = QUANTITIES
    #: The jet traces are smooth in the parameters: one pass at 0.1 % difference steps, a tight
    #: tolerance, extra starts within half of each scale around the initial guess.
    fit_settings = {"fd_step": 1e-3, "tol": 1e-8, "start_spread": 0.5}
    #: Comparison regions: per trace time window and per experiment.
    region_kinds = ("time_window", "experiment")
    moderate_effects = {
        "nonlinear_tip_stiffness": {"tip_cubic_stiffness": 2e10},
        "semi_inductance": {"semi_inductance_K": 0.05},
        "bl_variation": {"bl_curvature": 0.004},
        "orifice_discharge": {"discharge_loss": 0.1},
        "orifice_distension": {"orifice_compliance": 0.01},
        "eddy_current_lag": {"tau_eddy_ms": 0.3},
    }
    #: Paper 000's Table I order.
    free_order = ("preload_force_N", "coulomb_pressure_coeff_m2", "breakaway_ratio", "stribeck_coeff_s_m",
                  "coil_damping_N_s_m", "viscous_friction_N_s_m", "tip_stiffness_N_m", "force_constant_N_A")

    @property
    def model_class(self) -> type:
        return JetInjector

    @property
    def conditions(self):
        return CONDITIONS

    def default_model(self) -> JetInjector:
        return JetInjector.default()

    def model_from_dict(self, d: Mapping[str, Any]) -> JetInjector:
        return JetInjector.from_dict(d)

    def problem(self, model, data, **options) -> JetProblem:
        if not isinstance(model, JetInjector):
            raise TypeError(f"a jet-injector table needs a JetInjector, got {type(model).__name__}")
        return JetProblem(model, data, **options)

    def parameters(self) -> List[ParameterSpec]:
        out = []
        for s in _core.jet_param_specs():
            if s["effect"] is not None:
                continue
            lo, hi, scale, free, suspect = PLAUSIBLE[s["name"]]
            out.append(ParameterSpec(s["name"], s["symbol"], s["unit"], float(s["default"]), lo, hi, scale,
                                     s["range"], s["doc"], free_by_default=free, suspect=suspect,
                                     bounds=Range(float(s["lo"]), float(s["hi"]), bool(s["lo_open"]))))
        return out

    def tolerance_outputs(self, model, names, **conditions):
        """One step shot: conditions voltage, duration_ms (:mod:`.tolerance`)."""
        from jetcore.models.jet.tolerance import CONDITIONS, shot_outputs

        return shot_outputs(model, names, **self._study_conditions(conditions, CONDITIONS))

    def effects(self) -> list:
        entries = [{"effect": s["effect"], "name": s["name"], "unit": s["unit"], "null": s["default"],
                    "lower": s["lo"], "upper": s["hi"], "term": s.get("doc", "")}
                   for s in _core.jet_param_specs() if s["effect"] is not None]
        return catalogue_from(self.name, entries, _EFFECT_TEXT, TYPICAL_EFFECT_SIZES)

    def plan(self, *, step_voltage_V: float = 304.0, duration_ms: float = 25.0,
             times_ms: Sequence[float] = _BENCH["times_ms"],
             quantities: Sequence[str] = ("coil_position", "piston_position"),
             std: Union[None, float, Mapping[str, Any]] = None, repeats: int = 1) -> tuple:
        """Step responses: a ``step_voltage_V`` step of ``duration_ms`` (paper 000: 304 V for
        25 ms), the ``quantities`` sampled at ``times_ms`` [ms, increasing], ``repeats``
        experiments ``test1, test2, ...`` with independent noise; ``std`` in the quantity's unit
        (default 0.02 mm for positions), one value for all or a mapping quantity -> std."""
        times = arg.times_ms("times_ms", times_ms, increasing=True)
        quantities = list(quantities)
        predicted = [q for q, s in QUANTITIES.items() if not s.is_input]
        if not quantities:
            raise ValueError(f"quantities is empty; name at least one of {', '.join(predicted)}")
        for quantity in quantities:
            if quantity not in predicted:
                raise ValueError(f"{quantity!r} is not a predicted jet-injector quantity (known: {', '.join(predicted)})")
        if len(set(quantities)) != len(quantities):
            raise ValueError(f"quantities repeat a name: {quantities}")
        repeats = arg.integer("repeats", repeats, 1, 1000)
        if isinstance(std, Mapping):
            missing = [q for q in quantities if q not in std]
            if missing:
                raise ValueError(f"std has no entry for {missing[0]!r}")
            extra = sorted(set(std) - set(quantities))
            if extra:
                raise ValueError(f"std names {extra[0]!r}, which is not among quantities")
            std_by_quantity = dict(std)
        else:
            std_by_quantity = {q: _BENCH["std"] if std is None else std for q in quantities}
        rows = []
        for k in range(repeats):
            base = dict(model=self.name, experiment=f"test{k + 1}", step_voltage_V=float(step_voltage_V),
                        step_duration_ms=float(duration_ms))
            for quantity in quantities:
                rows.extend(dict(base, quantity=quantity, time_ms=float(t)) for t in times)
        return rows, std_by_quantity


    def discrimination_plan(self) -> tuple:
        """Steps of 100 to 400 V (every 50 V) lasting 5 to 25 ms (every 5 ms), every trace the model
        predicts sampled every 0.5 ms to 10 ms after the pulse. Assumed noise where the data hold
        no such trace: 0.02 mm for positions, 1 m/s for the jet speed."""
        rows, quantities = [], [q for q, s in QUANTITIES.items() if not s.is_input]
        std = {"coil_position": 0.02, "piston_position": 0.02, "jet_speed": 1.0}
        for v in range(100, 401, 50):
            for d in range(5, 26, 5):
                times = tuple(np.round(np.arange(0.5, d + 10.0 + 1e-9, 0.5), 10))
                plan_rows, _ = self.plan(step_voltage_V=float(v), duration_ms=float(d), times_ms=times,
                                         quantities=quantities, std=std)
                rows += [dict(r, experiment=f"v{v}_d{d}") for r in plan_rows]
        return rows, std

    def describe_measurement(self, conditions, quantity, time_ms) -> str:
        return (f"the {quantity.replace('_', ' ')} at {time_ms:g} ms of a {conditions['step_voltage_V']:g} V, "
                f"{conditions['step_duration_ms']:g} ms step")


KIND = JetKind()
