"""The gas injector of paper 001: the model object (:mod:`.injector`), its measurement tables
(:mod:`.schema`), the prediction of a table (:mod:`.problem`), the chart and its features
(:mod:`.chart`), and its registry entry (:mod:`.kind`). Equations: docs/models/gas.md."""

from jetcore.models.gas.injector import PAPER_EULER_DT_MS, GasInjection, GasInjector, GasSweep

__all__ = ["GasInjector", "GasInjection", "GasSweep", "PAPER_EULER_DT_MS"]
