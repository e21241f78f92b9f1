"""Comparison of a model with measurements: metrics overall and per region, JSON, figures;
the default free sets and the free-parameter syntax."""

import json

import numpy as np
import pytest

from jetcore.fit.parameters import FreeParameter
from jetcore.fit.calibrate import calibrate_model, free_parameters, parse_free
from jetcore.fit.compare import compare
from jetcore.models import registry

DEFAULT_FREE_GAS = registry.kind("gas_injector").default_free()
DEFAULT_FREE_JET = registry.kind("jet_injector").default_free()
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector
from jetcore.data import MeasurementError, Measurements
from jetcore.data.synthetic import table
from jetcore.models.jet.kind import PAPER_TIMES_MS as JET_PAPER_TIMES_MS

CHART_MS = np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 10)  # the paper's 101-point chart


@pytest.fixture(scope="module")
def paper():
    return GasInjector.paper()


@pytest.fixture(scope="module")
def clean_chart(paper):
    return table(paper, pressures_bar=[8, 9, 10], injection_times_ms=CHART_MS, std=0.05, seed=0).frame


def _shifted(frame, offset_mg):
    """The noiseless chart values moved by a known offset (the model then errs by -offset)."""
    from jetcore.models.gas.problem import GasProblem

    f = frame.copy()
    m = Measurements.from_frame(f)
    f["value"] = GasProblem(GasInjector.paper(), m).predict_at() + offset_mg
    return Measurements.from_frame(f)


def test_metrics_of_a_known_offset(clean_chart, paper):
    data = _shifted(clean_chart, 0.1)
    c = compare(paper, data)
    m = c.metrics
    assert m["unit"] == "mg" and m["n"] == 303
    assert m["rms"] == pytest.approx(0.1, rel=1e-9)
    assert m["mae"] == pytest.approx(0.1, rel=1e-9)
    assert m["max_abs"] == pytest.approx(0.1, rel=1e-9)
    assert m["bias"] == pytest.approx(-0.1, rel=1e-9)
    assert m["chi2_per_dof"] == pytest.approx((0.1 / 0.05) ** 2, rel=1e-9)
    assert 0.99 < m["r2"] < 1.0
    np.testing.assert_allclose(c.frame["residual"], -0.1, atol=1e-12)


def test_regions_pressure_and_injection_zones(clean_chart, paper):
    c = compare(paper, _shifted(clean_chart, 0.0))
    lines = {r["label"]: r for r in c.regions}
    assert [r["region"] for r in c.regions if r["group"] == "pressure"] == [8.0, 9.0, 10.0]
    zones = {r["region"]: r for r in c.regions if r["group"] == "injection_zone"}
    assert zones["bounce"]["n"] == 3 * 60 and zones["linear"]["n"] == 3 * 41  # < 4 ms, >= 4 ms
    assert c.metrics["rms"] < 1e-12 and c.metrics["r2"] == pytest.approx(1.0)
    assert "injected_mass, 9 bar" in lines
    # a moved zone boundary moves the split
    c2 = compare(paper, _shifted(clean_chart, 0.0), zone_boundary_ms=2.5)
    zones2 = {r["region"]: r["n"] for r in c2.regions if r["group"] == "injection_zone"}
    assert zones2 == {"bounce": 3 * 30, "linear": 3 * 71}


def test_metrics_after_a_fit_count_the_fitted_parameters(clean_chart, paper):
    data = _shifted(clean_chart, 0.02)
    c = compare(paper, data, n_params=8)
    assert c.metrics["dof"] == 303 - 8
    assert c.metrics["chi2_per_dof"] == pytest.approx(303 * 0.4 ** 2 / 295, rel=1e-9)


def test_unknown_std_gives_no_chi2(clean_chart, paper):
    f = clean_chart.copy()
    f["std"] = np.nan
    c = compare(paper, Measurements.from_frame(f))
    assert c.metrics["chi2"] is None and c.metrics["chi2_per_dof"] is None and c.metrics["rms"] >= 0


def test_jet_traces_time_windows_and_experiments():
    model = JetInjector()
    data = table(model, repeats=2, seed=1, std=0.05, times_ms=JET_PAPER_TIMES_MS)
    c = compare(model, data)
    assert c.metrics["unit"] == "mm" and c.metrics["n"] == 4 * 181
    assert set(c.by_quantity) == {"coil_position", "piston_position"}
    windows = [r["region"] for r in c.regions if r["group"] == "time_window" and r["quantity"] == "coil_position"]
    assert windows == [(0.0, 5.0), (5.0, 10.0), (10.0, 15.0), (15.0, 20.0)]  # round edges over 0-18 ms
    assert {r["region"] for r in c.regions if r["group"] == "experiment"} == {"test1", "test2"}
    # noise only: chi2/dof at the noise level
    assert 0.8 < c.metrics["chi2_per_dof"] < 1.2
    own = compare(model, data, time_windows_ms=[0, 2, 18])
    assert [r["region"] for r in own.regions if r["group"] == "time_window"][:2] == [(0.0, 2.0), (2.0, 18.0)]


def test_quantities_of_different_units_have_a_dimensionless_overall_line():
    model = JetInjector()
    data = table(model, quantities=("piston_position", "jet_speed"),
                           std={"piston_position": 0.02, "jet_speed": 2.0}, seed=2, times_ms=JET_PAPER_TIMES_MS)
    c = compare(model, data)
    assert c.metrics["unit"] == "1"
    assert c.by_quantity["jet_speed"]["unit"] == "m/s" and c.by_quantity["piston_position"]["unit"] == "mm"


def test_to_dict_is_strict_json_and_plots_are_written(tmp_path, clean_chart, paper):
    data = _shifted(clean_chart, 0.05)
    c = compare(paper.with_params(g3=1.31), data)
    text = json.dumps(c.to_dict(), allow_nan=False)
    d = json.loads(text)
    assert set(d) == {"source", "model", "n_params", "metrics", "by_quantity", "regions"}
    for key in ("rms", "mae", "max_abs", "r2", "chi2_per_dof"):
        assert key in d["metrics"]
    c.plot(tmp_path / "gas.png")
    jet = compare(JetInjector(), table(JetInjector(), seed=3, times_ms=JET_PAPER_TIMES_MS, std=0.05))
    jet.plot(tmp_path / "jet.png")
    for name in ("gas.png", "jet.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_model_and_data_must_match(clean_chart):
    data = Measurements.from_frame(clean_chart)
    with pytest.raises(ValueError, match="gas_injector"):
        compare(JetInjector(), data)
    with pytest.raises(ValueError, match="jet_injector"):
        calibrate_model(GasInjector.paper(), table(JetInjector(), seed=1, times_ms=JET_PAPER_TIMES_MS, std=0.05))


@pytest.mark.parametrize("model", ["gas_injector", GasInjector, None])
def test_the_model_must_be_a_model_object(clean_chart, model):
    data = Measurements.from_frame(clean_chart)
    for run in (compare, calibrate_model):
        with pytest.raises(TypeError, match=r"model must be a jetcore model \(GasInjector, JetInjector\), got"):
            run(model, data)
    with pytest.raises(TypeError, match="model must be a jetcore model"):
        compare(data, data)


def test_a_pressure_at_the_ambient_one_is_refused_before_anything_runs(clean_chart):
    frame = clean_chart.copy()
    frame.loc[frame.index[-1], "pressure_bar"] = 0.9
    data = Measurements.from_frame(frame)
    last = frame["experiment"].iat[-1]
    with pytest.raises(MeasurementError) as info:
        compare(GasInjector.paper(), data)
    assert str(info.value) == (f"<frame>:{len(frame) + 1}: column pressure_bar: pressure_bar = 0.9 bar is not above "
                               "the model's ambient pressure 1 bar: no gas flows out (paper 001 eq. 15); the model "
                               f"cannot run experiment {last}")
    compare(GasInjector.paper().with_params(ambient_pressure_pa=0.5e5), data)  # a model it can run


def test_default_free_sets():
    gas = [p.name for p in DEFAULT_FREE_GAS]
    # paper 001 section 3.2: the seven calibrated groups, plus the flow area, omega_n and I_g
    assert gas == ["zeta", "g2_minus", "g3", "g4", "xi", "theta_minus", "l2_minus", "a_fo_m2", "omega_n_rad_s", "i_g"]
    paper = GasInjector.paper()
    for p in DEFAULT_FREE_GAS:
        assert p.lower < paper.dimensionless()[p.name] < p.upper
        assert p.scale == pytest.approx(paper.dimensionless()[p.name])
    jet = [p.name for p in DEFAULT_FREE_JET]
    assert set(jet) == {"preload_force_N", "coulomb_pressure_coeff_m2", "breakaway_ratio", "stribeck_coeff_s_m",
                        "coil_damping_N_s_m", "viscous_friction_N_s_m", "tip_stiffness_N_m",
                        "force_constant_N_A"}
    params = JetInjector().params
    for p in DEFAULT_FREE_JET:
        assert p.lower <= params[p.name] < p.upper


def test_free_parameter_syntax():
    assert parse_free("g3", "gas_injector") == DEFAULT_FREE_GAS[2]
    p = parse_free("g3=0.5:2", "gas_injector")
    assert (p.lower, p.upper, p.scale) == (0.5, 2.0, 1.3)
    eddy = parse_free("tau_eddy_ms", "gas_injector")  # an effect parameter: catalogue bounds
    assert (eddy.lower, eddy.upper) == (0.0, 10.0)
    custom = parse_free("coil_resistance_ohm=5:12", "jet_injector")
    assert (custom.lower, custom.upper, custom.scale) == (5.0, 12.0, 8.4)  # the known scale
    fixed = parse_free("tip_stiffness_N_m", "jet_injector")  # every physical parameter has a plausible range
    assert fixed.lower < 1e5 < fixed.upper and fixed.unit == "N/m"
    scaled = parse_free("my_own=-5:2", "jet_injector")
    assert scaled.scale == pytest.approx(0.5)
    with pytest.raises(ValueError, match="no plausible range"):
        parse_free("no_such_parameter", "jet_injector")
    with pytest.raises(ValueError, match="LO:HI"):
        parse_free("g3=1", "gas_injector")
    with pytest.raises(ValueError, match="LO < HI"):
        parse_free("g3=2:1", "gas_injector")
    with pytest.raises(ValueError, match="not a gas_injector parameter"):
        free_parameters(GasInjector.paper(), ["bogus=0:1"])
    with pytest.raises(ValueError, match="named twice"):
        free_parameters(GasInjector.paper(), ["g3", "g3=0:2"])
    mixed = free_parameters(GasInjector.paper(), ["zeta", FreeParameter("g4", 0, 3, 1.7)])
    assert [p.name for p in mixed] == ["zeta", "g4"]


def test_parameters_of_two_forms_cannot_be_freed_together(clean_chart):
    data = Measurements.from_frame(clean_chart)
    with pytest.raises(ValueError, match="cannot free"):
        calibrate_model(GasInjector.paper(), data, ["g3", "damping_n_s_per_m=0:1"])


def test_a_run_that_fails_is_named_by_its_experiment():
    """The core reports a failing item by its index; the message names the data's experiment."""
    data = table(JetInjector(), seed=3, times_ms=(1.0, 2.0), std=0.05)
    # Allowed, but eq. 5's band is very stiff (m_p / c = 2e-9 s): the full band needs more than
    # the prediction's step cap; the default creep reduction runs it.
    stiff = JetInjector().with_params(preload_force_N=1e3, breakaway_ratio=10.0)
    assert np.all(np.isfinite(compare(stiff, data).frame["residual"]))
    with pytest.raises(ValueError) as info:
        compare(stiff, data, friction="regularized-full")
    msg = str(info.value)
    experiment = data.experiments()[0]
    assert f"the model cannot run experiment {experiment} (step_voltage_V = 304" in msg, msg
    assert "more than 200000 steps" in msg and "experiment 0" not in msg and msg.count(experiment) == 1, msg
