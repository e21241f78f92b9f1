"""The needle-free jet injector of paper 000: the model object and its runs (:mod:`.injector`),
its measurement tables (:mod:`.schema`), the prediction of a table (:mod:`.problem`) and its
registry entry (:mod:`.kind`). Equations: docs/models/jet.md."""

from jetcore.models.jet.injector import EFFECTS, JetInjector, JetResult, JetSweep, param_specs, sweep

__all__ = ["JetInjector", "JetResult", "JetSweep", "param_specs", "sweep", "EFFECTS"]
