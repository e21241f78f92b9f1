"""Synthetic measurement tables: the model's own predictions plus seeded noise, in the format."""

import numpy as np
import pandas as pd
import pytest

from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector
from jetcore.data import load
from jetcore.fit.problem import FIT_RTOL
from jetcore.data.synthetic import table
from jetcore.models.jet.kind import PAPER_TIMES_MS as JET_PAPER_TIMES_MS

TIMES = np.round(np.arange(1.0, 6.0 + 1e-9, 0.25), 10)


@pytest.fixture(scope="module")
def paper():
    return GasInjector.paper()


def test_gas_chart_layout_and_conditions(paper):
    m = table(paper, pressures_bar=[8, 9, 10], injection_times_ms=TIMES, std=0.05, seed=1)
    f = m.frame
    assert m.model == "gas_injector"
    assert len(f) == 3 * len(TIMES)
    assert list(f["quantity"].unique()) == ["injected_mass"]
    assert f["time_ms"].isna().all()
    assert np.all(f["std"] == 0.05)
    assert m.experiments()[:2] == ["p8_00", "p8_01"] and m.experiments()[-1] == f"p10_{len(TIMES) - 1}"
    c = m.conditions("p9_04")
    assert c == {"pressure_bar": 9.0, "injection_time_ms": TIMES[4], "supply_voltage_V": 13.0, "temperature_K": 293.0}


def test_noiseless_chart_is_the_models_own_chart(paper):
    m = table(paper, pressures_bar=9, injection_times_ms=TIMES, std=0.0)
    chart = paper.chart(TIMES, 9.0, rtol=FIT_RTOL, atol=FIT_RTOL)
    np.testing.assert_allclose(m.frame["value"], chart, rtol=0, atol=1e-12)
    assert m.frame["std"].isna().all()  # noise-free: no stated scatter


def test_noise_is_gaussian_with_the_given_std_and_seeded(paper):
    clean = table(paper, pressures_bar=[8, 9, 10], injection_times_ms=TIMES, std=0.0).frame["value"].to_numpy()
    a = table(paper, pressures_bar=[8, 9, 10], injection_times_ms=TIMES, std=0.05, seed=7).frame["value"].to_numpy()
    b = table(paper, pressures_bar=[8, 9, 10], injection_times_ms=TIMES, std=0.05, seed=7).frame["value"].to_numpy()
    c = table(paper, pressures_bar=[8, 9, 10], injection_times_ms=TIMES, std=0.05, seed=8).frame["value"].to_numpy()
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    z = (a - clean) / 0.05
    # sum z^2 ~ chi2(n): n = 63, its 0.1 % and 99.9 % quantiles are 33.8 and 103.4
    assert 33.8 < float(z @ z) < 103.4
    assert abs(z.mean()) < 3.3 / np.sqrt(z.size)


def test_std_forms_array_and_callable(paper):
    per_row = np.linspace(0.01, 0.1, len(TIMES))
    m = table(paper, pressures_bar=9, injection_times_ms=TIMES, std=per_row, seed=2)
    np.testing.assert_array_equal(m.frame["std"], per_row)
    clean = table(paper, pressures_bar=9, injection_times_ms=TIMES, std=0.0).frame["value"].to_numpy()
    rel = table(paper, pressures_bar=9, injection_times_ms=TIMES, std=lambda v: 0.02 * v + 0.03, seed=2)
    np.testing.assert_allclose(rel.frame["std"], 0.02 * clean + 0.03, rtol=1e-14)
    with pytest.raises(ValueError, match="values for"):
        table(paper, pressures_bar=9, injection_times_ms=TIMES, std=[0.1, 0.2])
    with pytest.raises(ValueError, match=">= 0"):
        table(paper, pressures_bar=9, injection_times_ms=TIMES, std=-0.1)


def test_traces_are_sampled_from_the_injection(paper):
    samples = [0.0, 0.5, 1.0, 2.0, 3.0]
    m = table(paper, pressures_bar=9, injection_times_ms=[2.0, 5.0], std=0.05, seed=3, traces={"current": samples},
                        trace_std={"current": 0.0}, traces_at_ms=[2.0])
    current = m.traces("current")
    assert list(current) == ["p9_0"]
    shot = paper.simulate(2.0, 9.0, rtol=FIT_RTOL, atol=FIT_RTOL, sample_times_ms=samples)
    np.testing.assert_allclose(current["p9_0"].value, shot.samples["current_a"], atol=1e-9)
    assert current["p9_0"].value[-1] == 0.0  # the circuit is open after the 2 ms pulse
    with pytest.raises(ValueError, match="trace_std has no std"):
        table(paper, pressures_bar=9, injection_times_ms=[2.0], traces={"current": samples})
    with pytest.raises(ValueError, match="not a gas-injector trace"):
        table(paper, pressures_bar=9, injection_times_ms=[2.0], traces={"coil_position": samples}, trace_std={"coil_position": 0.1})


def test_the_generator_uses_the_model_given_effects_included(paper):
    lagged = paper.with_params(tau_eddy_ms=0.3)
    base = table(paper, pressures_bar=9, injection_times_ms=TIMES, std=0.0).frame["value"].to_numpy()
    with_lag = table(lagged, pressures_bar=9, injection_times_ms=TIMES, std=0.0).frame["value"].to_numpy()
    np.testing.assert_allclose(with_lag, lagged.chart(TIMES, 9.0, rtol=FIT_RTOL, atol=FIT_RTOL), atol=1e-12)
    assert np.max(np.abs(with_lag - base)) > 0.1


def test_supply_voltage_and_temperature_are_conditions(paper):
    cool = table(paper, pressures_bar=9, injection_times_ms=[5.0], std=0.0, temperature_K=250.0)
    warm = table(paper, pressures_bar=9, injection_times_ms=[5.0], std=0.0, temperature_K=350.0)
    assert cool.conditions("p9_0")["temperature_K"] == 250.0
    # choked flow (eq. 15): the mass flow goes as 1 / sqrt(T) at the same lift history
    ratio = cool.frame["value"].iat[0] / warm.frame["value"].iat[0]
    assert ratio == pytest.approx(np.sqrt(350.0 / 250.0), rel=1e-9)
    low = table(paper, pressures_bar=9, injection_times_ms=[5.0], std=0.0, supply_voltage_V=11.0)
    assert low.conditions("p9_0")["supply_voltage_V"] == 11.0
    assert low.frame["value"].iat[0] != cool.frame["value"].iat[0]


def test_jet_step_traces_match_the_simulation():
    model = JetInjector()
    m = table(model, std=0.0, times_ms=JET_PAPER_TIMES_MS)
    assert m.model == "jet_injector" and m.experiments() == ["test1"]
    assert m.conditions("test1") == {"step_voltage_V": 304.0, "step_duration_ms": 25.0}
    shot = model.simulate(voltage=304, duration_ms=25, rtol=FIT_RTOL, sample_times_ms=JET_PAPER_TIMES_MS)
    coil = m.traces("coil_position")["test1"]
    piston = m.traces("piston_position")["test1"]
    np.testing.assert_array_equal(coil.time_ms, JET_PAPER_TIMES_MS)
    np.testing.assert_allclose(coil.value, shot.coil_position_mm, atol=1e-6)
    np.testing.assert_allclose(piston.value, shot.tip_position_mm, atol=1e-6)


def test_jet_repeats_get_independent_noise_and_per_quantity_std():
    m = table(JetInjector(), times_ms=np.arange(0.5, 10.01, 0.5), repeats=2, seed=4,
                        quantities=("piston_position", "jet_speed"), std={"piston_position": 0.02, "jet_speed": 3.0})
    assert m.experiments() == ["test1", "test2"]
    a, b = m.traces("jet_speed")["test1"], m.traces("jet_speed")["test2"]
    assert np.all(a.std == 3.0) and np.all(m.traces("piston_position")["test2"].std == 0.02)
    assert not np.allclose(a.value, b.value)
    assert np.max(np.abs(a.value - b.value)) < 8 * 3.0 * np.sqrt(2)
    with pytest.raises(ValueError, match="no entry"):
        table(JetInjector(), quantities=("coil_position", "piston_position"), std={"coil_position": 0.1}, times_ms=JET_PAPER_TIMES_MS)
    with pytest.raises(ValueError, match="not a predicted"):
        table(JetInjector(), quantities=("voltage",), times_ms=JET_PAPER_TIMES_MS, std=0.05)
    with pytest.raises(ValueError, match="increasing"):
        table(JetInjector(), times_ms=[0.0, 2.0, 1.0], std=0.05)


@pytest.mark.parametrize("kind", ["gas", "jet"])
def test_round_trip_through_the_csv_format(tmp_path, paper, kind):
    if kind == "gas":
        m = table(paper, pressures_bar=[8, 9], injection_times_ms=TIMES, std=lambda v: 0.01 + 0.01 * v, seed=5,
                            traces={"needle_lift": [0.5, 1.0]}, trace_std={"needle_lift": 0.002}, traces_at_ms=[3.0])
    else:
        m = table(JetInjector(), repeats=2, seed=6, times_ms=JET_PAPER_TIMES_MS, std=0.05)
    path = tmp_path / "synthetic.csv"
    m.write_csv(path)
    back = load(path)
    pd.testing.assert_frame_equal(back.frame, m.frame)
    assert back.experiments() == m.experiments()
