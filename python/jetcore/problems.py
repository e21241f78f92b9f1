"""A model next to a measurement table: every measured row predicted by the model, for any
number of parameter vectors in one parallel Rust call (the calibration ``Problem`` protocol of
:mod:`jetcore.calibrate`).

Gas injector: ``injected_mass`` rows are chart points (one chart per operating condition:
pressure, supply voltage, temperature); ``current`` and ``needle_lift`` rows are trace samples of
their experiment's injection, taken from the dense output. Jet injector: ``coil_position``,
``piston_position`` and ``jet_speed`` samples of each experiment's shot, driven by its measured
``voltage`` trace when present, else by its step.

Free parameters are named as the model names them (base parameters of either form, effect
parameters) or as a user-defined effect's parameters (:class:`jetcore.effects.CustomEffect`).
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from jetcore import _core
from jetcore.measurements import Measurements

#: Tight default tolerance for fits: finite differences must see the parameters, not the steps.
FIT_RTOL = 1e-8


class ModelProblem:
    """Base of the two model adapters: observed values, std, custom effects, prediction."""

    def __init__(self, model, data: Measurements, *, custom: Sequence = (), integrator: str = "dopri5",
                 rtol: float = FIT_RTOL, parallel: bool = True):
        self.model = model
        self.data = data
        self.custom = list(custom)
        self.custom_values = {p.name: p.null for c in self.custom for p in c.params}
        self.integrator, self.rtol, self.parallel = integrator, float(rtol), parallel
        self.frame = data.frame
        self._build()
        std = self.frame["std"].to_numpy(dtype=float)[self.rows]
        self.observed = self.frame["value"].to_numpy(dtype=float)[self.rows]
        self.std = std if np.all(np.isfinite(std) & (std > 0)) else None
        self.quantity = self.frame["quantity"].to_numpy()[self.rows]

    # -- the Problem protocol --------------------------------------------------------------
    def initial(self, names: Sequence[str]) -> np.ndarray:
        return np.array([self.value_of(n) for n in names], dtype=float)

    def value_of(self, name: str) -> float:
        if name in self.custom_values:
            return float(self.custom_values[name])
        return float(self._model_value(name))

    def predict(self, names: Sequence[str], thetas: np.ndarray) -> np.ndarray:
        thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
        if thetas.shape[1] != len(names):
            raise ValueError(f"{thetas.shape[1]} values per row for {len(names)} names")
        models, customs = [], []
        for row in thetas:
            own = {n: float(v) for n, v in zip(names, row) if n not in self.custom_values}
            cv = dict(self.custom_values)
            cv.update({n: float(v) for n, v in zip(names, row) if n in self.custom_values})
            try:
                models.append(self.model.with_params(**own) if own else self.model)
            except (ValueError, TypeError):
                models.append(None)  # out of the model's range: a failed row
            customs.append(cv)
        good = [i for i, m in enumerate(models) if m is not None]
        out = np.full((len(models), len(self.rows)), np.nan)
        if good:
            pred, errors = self._run([models[i] for i in good], [customs[i] for i in good])
            out[good] = pred[:, self._inverse]
            self.last_errors = errors
        return out

    def with_model(self, model) -> "ModelProblem":
        """The same data and settings with another model."""
        return type(self)(model, self.data, custom=self.custom, integrator=self.integrator, rtol=self.rtol,
                          parallel=self.parallel)

    def model_with(self, names: Sequence[str], values: Sequence[float]):
        own = {n: float(v) for n, v in zip(names, values) if n not in self.custom_values}
        return self.model.with_params(**own) if own else self.model

    def predict_at(self, names: Sequence[str] = (), values: Sequence[float] = ()) -> np.ndarray:
        return self.predict(list(names), np.array([list(values)], dtype=float).reshape(1, len(names)))[0]

    # -- custom-effect plumbing ------------------------------------------------------------
    def _custom_arg(self, customs: list[dict]):
        if not self.custom:
            return None
        terms = [(c.slot, c.expression) for c in self.custom]
        names = [p.name for c in self.custom for p in c.params]
        return (terms, names, [[cv[n] for n in names] for cv in customs])


class GasProblem(ModelProblem):
    """A gas-injector model next to gas-injector measurements."""

    def _build(self):
        f = self.frame
        if self.data.model != "gas_injector":
            raise ValueError(f"{self.data.source}: holds {self.data.model} data, not gas_injector data")
        q = f["quantity"].to_numpy()
        keep = np.where(q != "voltage")[0]
        conds = {}
        groups = []
        # output position of each kept row, filled in group order
        positions = {}
        for r in keep:
            exp = f["experiment"].iat[r]
            c = self.data.conditions(exp)
            key = (float(c["pressure_bar"]), float(c.get("supply_voltage_V", 13.0)), float(c.get("temperature_K", 293.0)))
            if key not in conds:
                conds[key] = len(groups)
                groups.append({"pressure_bar": key[0], "supply_voltage_V": key[1], "temperature_K": key[2],
                               "pulses_ms": [], "traces": {}, "mass_rows": [], "trace_rows": {}})
            g = groups[conds[key]]
            if q[r] == "injected_mass":
                g["pulses_ms"].append(float(c["injection_time_ms"]))
                g["mass_rows"].append(r)
            else:
                pulse = float(c["injection_time_ms"])
                g["traces"].setdefault(exp, (pulse, []))[1].append((q[r], float(f["time_ms"].iat[r])))
                g["trace_rows"].setdefault(exp, []).append(r)
        order = []
        self.groups = []
        for g in groups:
            order += g["mass_rows"]
            traces = []
            for exp, (pulse, obs) in g["traces"].items():
                traces.append((pulse, obs))
                order += g["trace_rows"][exp]
            self.groups.append({k: g[k] for k in ("pressure_bar", "supply_voltage_V", "temperature_K", "pulses_ms")}
                               | {"traces": traces})
        self.rows = np.array(sorted(order), dtype=int)
        # the Rust output comes in `order`; map it back to frame-row order
        pos = {r: i for i, r in enumerate(order)}
        self._inverse = np.array([pos[r] for r in self.rows], dtype=int)
        self.pressure_bar = np.array([self.data.conditions(f["experiment"].iat[r])["pressure_bar"] for r in self.rows])
        self.injection_time_ms = np.array([self.data.conditions(f["experiment"].iat[r])["injection_time_ms"]
                                           for r in self.rows])
        self.time_ms = f["time_ms"].to_numpy(dtype=float)[self.rows]

    def _model_value(self, name):
        m = self.model
        if name in m.effects:
            return m.effects[name]
        if name in m.params:
            return m.params[name]
        other = m.physical() if m.form == "dimensionless" else m.dimensionless()
        if name in other:
            return other[name]
        from jetcore.gas import EFFECTS
        if name in EFFECTS.values():
            return 0.0
        raise ValueError(f"unknown gas-injector parameter {name!r}")

    def _run(self, models, customs):
        forms = {m.form for m in models}
        form = forms.pop() if len(forms) == 1 else "dimensionless"
        params = [m.params if m.form == form else m.dimensionless() for m in models]
        effects = [dict(m.effects) for m in models]
        return _core.gas_predict(params, effects, self.groups, form=form, integrator=self.integrator, rtol=self.rtol,
                                 atol=self.rtol, custom=self._custom_arg(customs), parallel=self.parallel)


class JetProblem(ModelProblem):
    """A jet-injector model next to jet-injector trace measurements."""

    def __init__(self, model, data: Measurements, *, friction: str = "regularized", **kw):
        self.friction = friction
        super().__init__(model, data, **kw)

    def with_model(self, model) -> "JetProblem":
        return JetProblem(model, self.data, friction=self.friction, custom=self.custom, integrator=self.integrator,
                          rtol=self.rtol, parallel=self.parallel)

    def _build(self):
        f = self.frame
        if self.data.model != "jet_injector":
            raise ValueError(f"{self.data.source}: holds {self.data.model} data, not jet_injector data")
        q = f["quantity"].to_numpy()
        order, self.experiments = [], []
        for exp in self.data.experiments():
            rows = np.where((f["experiment"].to_numpy() == exp) & (q != "voltage"))[0]
            if len(rows) == 0:
                continue
            obs = [(q[r], float(f["time_ms"].iat[r])) for r in rows]
            e = {"observations": obs, "t_end_ms": max(t for _, t in obs) if obs else 1.0}
            v = self.data.voltage_trace(exp)
            if v is not None:
                e["trace_t_ms"], e["trace_V"] = list(map(float, v.time_ms)), list(map(float, v.value))
            else:
                c = self.data.conditions(exp)
                e["step_voltage_V"], e["step_duration_ms"] = float(c["step_voltage_V"]), float(c["step_duration_ms"])
            e["t_end_ms"] = max(e["t_end_ms"], 1e-3)
            self.experiments.append(e)
            order += list(rows)
        self.rows = np.array(sorted(order), dtype=int)
        pos = {r: i for i, r in enumerate(order)}
        self._inverse = np.array([pos[r] for r in self.rows], dtype=int)
        self.time_ms = f["time_ms"].to_numpy(dtype=float)[self.rows]
        self.experiment = f["experiment"].to_numpy()[self.rows]

    def _model_value(self, name):
        params = self.model.params
        if name not in params:
            raise ValueError(f"unknown jet-injector parameter {name!r}; known: {', '.join(params)}")
        return params[name]

    def _run(self, models, customs):
        return _core.jet_predict([m.params for m in models], self.experiments, friction=self.friction,
                                 integrator=self.integrator, rtol=self.rtol, custom=self._custom_arg(customs),
                                 parallel=self.parallel)


def problem_for(model, data: Measurements, **kw) -> ModelProblem:
    """The adapter that fits the data's model."""
    if data.model == "gas_injector":
        return GasProblem(model, data, **kw)
    return JetProblem(model, data, **kw)
