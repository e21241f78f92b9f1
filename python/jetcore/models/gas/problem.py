"""A gas-injector model next to a gas-injector measurement table (:class:`GasProblem`).

``injected_mass`` rows are chart points: one chart per operating condition (pressure, supply
voltage, temperature), each integrated once over its pulse lengths; ``current`` and
``needle_lift`` rows are trace samples of their experiment's injection, taken from the dense
output. Every condition group of every parameter set runs in one parallel Rust call.
"""

from __future__ import annotations

from typing import Dict, List

import numpy as np

from jetcore import _core
from jetcore.fit.problem import Layout, ModelProblem
from jetcore.models.gas.schema import CONDITIONS, QUANTITIES

__all__ = ["GasProblem"]


class GasProblem(ModelProblem):
    """A gas-injector model next to gas-injector measurements (see the module docstring).

    Besides the :class:`jetcore.fit.problem.Problem` members it has, per predicted row,
    ``pressure_bar``, ``injection_time_ms`` and ``time_ms`` (NaN for chart points)."""

    kind = "gas_injector"
    #: The eddy-current lag and the current decay are time constants: below 1e-3 ms (0.07 % of the
    #: 1.46 ms time unit) their state is stiff for DOPRI5 and a chart costs up to 100x more, while
    #: the effect itself is linear in them (0.016 mg at most on the 9 bar chart at 1e-3 ms).
    stiff_floors = {"tau_eddy_ms": 1e-3, "tau_off_ms": 1e-3}

    def _build(self) -> None:
        f = self.frame
        q = f["quantity"].to_numpy()
        keep = np.flatnonzero(~np.isin(q, [n for n, s in QUANTITIES.items() if s.is_input]))
        defaults = {name: c.default for name, c in CONDITIONS.items()}
        index: Dict[tuple, int] = {}
        groups: List[dict] = []
        conditions = {exp: self.data.conditions(exp) for exp in self.data.experiments()}
        for r in keep:
            exp = f["experiment"].iat[r]
            c = conditions[exp]
            key = (float(c["pressure_bar"]), float(c.get("supply_voltage_V", defaults["supply_voltage_V"])),
                   float(c.get("temperature_K", defaults["temperature_K"])))
            if key not in index:
                index[key] = len(groups)
                groups.append({"pressure_bar": key[0], "supply_voltage_V": key[1], "temperature_K": key[2],
                               "pulses_ms": [], "traces": {}, "mass_rows": [], "trace_rows": {}})
            g = groups[index[key]]
            pulse = float(c["injection_time_ms"])
            if q[r] == "injected_mass":
                g["pulses_ms"].append(pulse)
                g["mass_rows"].append(r)
            else:
                g["traces"].setdefault(exp, (pulse, []))[1].append((q[r], float(f["time_ms"].iat[r])))
                g["trace_rows"].setdefault(exp, []).append(r)
        order: List[int] = []
        self.groups = []
        for g in groups:
            order += g["mass_rows"]
            traces = []
            for exp, (pulse, obs) in g["traces"].items():
                traces.append((pulse, obs))
                order += g["trace_rows"][exp]
            self.groups.append({k: g[k] for k in ("pressure_bar", "supply_voltage_V", "temperature_K", "pulses_ms")}
                               | {"traces": traces})
        self._order(order)
        self.item_labels = [f"the experiments at {g['pressure_bar']:g} bar, {g['supply_voltage_V']:g} V, "
                            f"{g['temperature_K']:g} K" for g in groups]
        exps = f["experiment"].to_numpy()[self.rows]
        self.pressure_bar = np.array([conditions[e]["pressure_bar"] for e in exps], dtype=float)
        self.injection_time_ms = np.array([conditions[e]["injection_time_ms"] for e in exps], dtype=float)
        self.time_ms = f["time_ms"].to_numpy(dtype=float)[self.rows]

    def _run(self, models, customs):
        forms = {m.form for m in models}
        form = forms.pop() if len(forms) == 1 else "dimensionless"
        params = [m.params if m.form == form else m.dimensionless() for m in models]
        effects = [m.effects for m in models]
        return _core.gas_predict(params, effects, self.groups, form=form, integrator=self.integrator, rtol=self.rtol,
                                 atol=self.rtol, custom=self._custom_arg(customs), parallel=self.parallel)

    def _layout(self) -> Layout:
        """A chart per pressure (over injection time) and a trace per pressure and quantity
        (over time since the pulse start)."""
        is_mass = self.quantity == "injected_mass"
        coords = np.where(is_mass, self.injection_time_ms, self.time_ms)
        groups = np.array([f"{p:g} bar" if m else f"{p:g} bar, {q} trace"
                           for p, m, q in zip(self.pressure_bar, is_mass, self.quantity)])
        axis = {g: ("injection time [ms]" if m else "time [ms]") for g, m in zip(groups, is_mass)}
        return Layout(groups, coords, axis)
