"""A jet-injector model next to a jet-injector measurement table (:class:`JetProblem`):
``coil_position``, ``piston_position`` and ``jet_speed`` samples of each experiment's shot,
driven by its measured ``voltage`` trace when present, else by its step; every experiment of
every parameter set in one parallel Rust call."""

from __future__ import annotations

import numpy as np

from jetcore import _core
from jetcore.fit.problem import Layout, ModelProblem
from jetcore.models.jet.injector import friction_model
from jetcore.models.jet.schema import QUANTITIES

__all__ = ["JetProblem"]


class JetProblem(ModelProblem):
    """A jet-injector model next to jet-injector trace measurements; ``friction`` is
    'regularized' (paper eq. 5, with the creep reduction of docs/numerics.md "Stiffness"),
    'regularized-full' or 'stick-slip'. Per predicted row it has ``time_ms`` and ``experiment``."""

    kind = "jet_injector"
    #: The eddy-current lag of the motor force: stiff for DOPRI5 below 1e-3 ms (see
    #: :attr:`jetcore.fit.problem.ModelProblem.stiff_floors`).
    stiff_floors = {"tau_eddy_ms": 1e-3}

    def __init__(self, model, data, *, friction: str = "regularized", **kw):
        super().__init__(model, data, friction=friction_model(friction), **kw)

    @property
    def friction(self) -> str:
        return self.options["friction"]

    def _build(self) -> None:
        f = self.frame
        q = f["quantity"].to_numpy()
        inputs = [n for n, s in QUANTITIES.items() if s.is_input]
        experiment = f["experiment"].to_numpy()
        order, self.experiments, self.item_labels = [], [], []
        for exp in self.data.experiments():
            rows = np.flatnonzero((experiment == exp) & ~np.isin(q, inputs))
            if len(rows) == 0:
                continue
            obs = [(q[r], float(f["time_ms"].iat[r])) for r in rows]
            e = {"observations": obs, "t_end_ms": max(max(t for _, t in obs), 1e-3)}
            v = self.data.voltage_trace(exp)
            if v is not None:
                e["trace_t_ms"], e["trace_V"] = list(map(float, v.time_ms)), list(map(float, v.value))
            else:
                c = self.data.conditions(exp)
                e["step_voltage_V"], e["step_duration_ms"] = float(c["step_voltage_V"]), float(c["step_duration_ms"])
            self.experiments.append(e)
            self.item_labels.append(f"experiment {exp}")
            order += list(rows)
        self._order(order)
        self.time_ms = f["time_ms"].to_numpy(dtype=float)[self.rows]
        self.experiment = experiment[self.rows]

    def _run(self, models, customs):
        # atol = rtol in the solver's units (mm, m/s, A, MPa, uL, N), as the gas problem's: the
        # core's default 1e-3 rtol holds a creeping piston's velocity to 1e-11 m/s. Measured on a
        # 304 V / 25 ms shot to 30 ms at rtol 1e-8: 2103 -> 1319 steps at the defaults, 8954 ->
        # 7044 in a stick-slip regime, positions within 4e-7 mm of rtol 1e-11 (noise: ~0.02 mm).
        return _core.jet_predict([m.all_params() for m in models], self.experiments, friction=self.friction,
                                 integrator=self.integrator, rtol=self.rtol, atol=self.rtol,
                                 custom=self._custom_arg(customs), parallel=self.parallel)

    def _layout(self) -> Layout:
        """One trace per experiment and quantity, over time since the drive started."""
        groups = np.array([f"{e}, {q}" for e, q in zip(self.experiment, self.quantity)])
        return Layout(groups, self.time_ms, {g: "time [ms]" for g in groups})
