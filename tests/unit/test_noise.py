"""The noise of a table without a std column (jetcore.diagnose.noise, docs/diagnosis.md)."""

import numpy as np
import pandas as pd
import pytest

from jetcore.data import Measurements
from jetcore.data.synthetic import table
from jetcore.diagnose.noise import estimate_noise
from jetcore.models import registry
from jetcore.models.gas import GasInjector

GAS = registry.kind("gas_injector")
TIMES_MS = np.round(np.arange(1.0, 6.0 + 1e-9, 0.25), 10)


def gas_chart(seed: int) -> pd.DataFrame:
    return table(GasInjector.paper(), seed=seed, pressures_bar=[9.0], injection_times_ms=TIMES_MS, std=0.05).frame


def noise_of(frame: pd.DataFrame):
    data = Measurements.from_frame(frame.drop(columns="std"))
    return estimate_noise(GAS.problem(GAS.default_model(), data))


def test_a_gas_chart_without_std_and_without_replicates_has_unknown_noise():
    # A chart's rows carry no time_ms (missing, NaN): the grouping by conditions must hold them.
    assert gas_chart(0)["time_ms"].isna().all()
    assert noise_of(gas_chart(0)).source == "unknown"


def test_replicated_gas_charts_without_std_give_the_noise_estimate():
    again = gas_chart(1).assign(experiment=lambda f: f["experiment"] + "_again")
    noise = noise_of(pd.concat([gas_chart(0), again], ignore_index=True))
    assert noise.source == "replicates"
    (q, s), = noise.std_by_quantity.items()
    assert s == pytest.approx(0.05, rel=0.35), (q, s)
    assert noise.dof_by_quantity[q] == len(TIMES_MS)
