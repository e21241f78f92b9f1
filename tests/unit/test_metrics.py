"""Comparison metrics and their breakdown by region (issue 5 "Comparison")."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jetcore.data import Measurements
from jetcore.fit.metrics import breakdown, metrics, normalized_residuals

approx = pytest.approx


# ---------------------------------------------------------------------------------------------
# metrics()


def test_metrics_match_hand_computed_values():
    measured = [1.0, 2.0, 3.0, 4.0]
    predicted = [1.5, 1.5, 3.5, 4.0]  # residuals 0.5, -0.5, 0.5, 0
    std = [0.5, 0.5, 0.25, 1.0]  # normalised residuals 1, -1, 2, 0
    m = metrics(measured, predicted, std, n_params=1)
    assert m["n"] == 4 and m["dof"] == 3
    assert m["rms"] == approx(math.sqrt(0.75 / 4))
    assert m["mae"] == approx(0.375)
    assert m["max_abs"] == approx(0.5)
    assert m["bias"] == approx(0.125)
    assert m["r2"] == approx(1 - 0.75 / 5.0)  # mean 2.5, total sum of squares 5
    assert m["chi2"] == approx(6.0)
    assert m["chi2_per_dof"] == approx(2.0)


def test_perfect_prediction():
    m = metrics([0.1, 0.7, 0.2], [0.1, 0.7, 0.2], std=0.05)
    assert (m["rms"], m["mae"], m["max_abs"], m["bias"]) == (0, 0, 0, 0)
    assert m["r2"] == 1.0
    assert m["chi2"] == 0.0 and m["chi2_per_dof"] == 0.0


def test_bias_sign_is_predicted_minus_measured():
    assert metrics([1.0, 2.0], [1.5, 2.5])["bias"] == approx(0.5)
    assert metrics([1.0, 2.0], [0.5, 1.5])["bias"] == approx(-0.5)


@pytest.mark.parametrize("std", [None, [0.1, math.nan, 0.1], [0.1, 0.0, 0.1]])
def test_chi2_is_none_without_every_std_known_and_positive(std):
    m = metrics([1.0, 2.0, 3.0], [1.1, 2.0, 2.9], std)
    assert m["chi2"] is None and m["chi2_per_dof"] is None
    assert m["rms"] == approx(math.sqrt(0.02 / 3))


def test_scalar_std_applies_to_every_point():
    m = metrics([0.0, 0.0], [0.2, -0.4], std=0.2)
    assert m["chi2"] == approx(1.0 + 4.0)
    assert m["chi2_per_dof"] == approx(2.5)


def test_single_point():
    m = metrics([2.0], [2.5], std=[0.25])
    assert m["n"] == 1
    assert m["rms"] == m["mae"] == m["max_abs"] == m["bias"] == approx(0.5)
    assert m["r2"] is None  # no variance to explain
    assert m["chi2"] == approx(4.0) and m["chi2_per_dof"] == approx(4.0)
    assert metrics([2.0], [2.5], std=[0.25], n_params=1)["chi2_per_dof"] is None  # dof = 0


def test_constant_measured_has_no_r2():
    # 0.1 three times: the float mean is not exactly 0.1, a naive 1 - ss_res/ss_tot would be huge.
    m = metrics([0.1, 0.1, 0.1], [0.1, 0.2, 0.0])
    assert m["r2"] is None
    assert m["rms"] == approx(math.sqrt(0.02 / 3))


def test_r2_can_be_negative_for_a_bad_model():
    assert metrics([1.0, 2.0, 3.0], [3.0, 2.0, 1.0])["r2"] == approx(1 - 8 / 2)


@pytest.mark.parametrize("args,kwargs,match", [
    (([1.0, 2.0], [1.0]), {}, "2 values"),
    (([], []), {}, "no values"),
    (([1.0, 2.0], [1.0, math.nan]), {}, r"predicted\[1\]"),
    (([1.0, math.inf], [1.0, 2.0]), {}, r"measured\[1\]"),
    (([1.0, 2.0], [1.0, 2.0]), {"std": [0.1, -0.1]}, r"std\[1\]"),
    (([1.0, 2.0], [1.0, 2.0]), {"std": [0.1, math.inf]}, r"std\[1\]"),
    (([1.0, 2.0], [1.0, 2.0]), {"std": [0.1, 0.1, 0.1]}, "std has 3"),
    (([1.0, 2.0], [1.0, 2.0]), {"n_params": -1}, "n_params"),
    (([1.0, 2.0], [1.0, 2.0]), {"n_params": 1.5}, "n_params"),
])
def test_metrics_reject_bad_input(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        metrics(*args, **kwargs)


def test_normalized_residuals():
    z = normalized_residuals([1.0, 2.0, 3.0], [1.5, 1.0, 3.0], [0.5, 0.25, 1.0])
    np.testing.assert_allclose(z, [1.0, -4.0, 0.0])
    with pytest.raises(ValueError, match="std known"):
        normalized_residuals([1.0, 2.0], [1.0, 2.0], [0.1, math.nan])
    with pytest.raises(ValueError, match="std known"):
        normalized_residuals([1.0, 2.0], [1.0, 2.0], 0.0)


def test_chi2_per_dof_is_one_for_gaussian_noise_of_the_stated_std():
    rng = np.random.default_rng(20240501)
    truth = np.sin(np.linspace(0, 10, 20000))
    sigma = rng.uniform(0.05, 0.5, truth.size)
    measured = truth + rng.normal(0, sigma)
    m = metrics(measured, truth, sigma)
    assert m["chi2_per_dof"] == approx(1.0, abs=0.05)  # sd of chi2/n is sqrt(2/n) = 0.01
    assert metrics(measured, truth, sigma / 2)["chi2_per_dof"] == approx(4.0, abs=0.2)


finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(pairs=st.lists(st.tuples(finite, finite, st.floats(1e-3, 1e3)), min_size=1, max_size=30),
       scale=st.floats(1e-3, 1e3))
def test_metric_identities(pairs, scale):
    measured, predicted, std = (np.array(x) for x in zip(*pairs))
    m = metrics(measured, predicted, std)
    assert m["max_abs"] >= m["rms"] * (1 - 1e-12)
    assert m["rms"] >= m["mae"] * (1 - 1e-12)
    assert m["mae"] >= abs(m["bias"]) * (1 - 1e-12)
    z = normalized_residuals(measured, predicted, std)
    assert m["chi2"] == approx(float(np.sum(z**2)), rel=1e-9)
    # Errors scale with the unit, r2 and chi2 do not.
    scaled = metrics(measured * scale, predicted * scale, std * scale)
    assert scaled["rms"] == approx(m["rms"] * scale, rel=1e-9)
    assert scaled["chi2"] == approx(m["chi2"], rel=1e-9)
    if m["r2"] is not None and scaled["r2"] is not None:
        assert scaled["r2"] == approx(m["r2"], rel=1e-6, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# breakdown()


def gas_frame():
    """Three injections at 3 and 9 bar, and one current trace; ``predicted`` added."""
    rows = [
        # experiment, pressure, injection time, quantity, time, value, std, predicted
        ("a", 3.0, 2.0, "injected_mass", None, 1.0, 0.25, 1.5),
        ("b", 9.0, 3.0, "injected_mass", None, 2.0, 0.1, 1.8),
        ("c", 9.0, 6.0, "injected_mass", None, 4.0, 0.2, 4.4),
        ("c", 9.0, 6.0, "current", 0.0, 0.0, None, 0.0),
        ("c", 9.0, 6.0, "current", 1.0, 1.0, None, 1.5),
        ("c", 9.0, 6.0, "current", 2.0, 2.0, None, 2.0),
        ("c", 9.0, 6.0, "current", 3.0, 3.0, None, 2.0),
    ]
    frame = pd.DataFrame(rows, columns=["experiment", "pressure_bar", "injection_time_ms",
                                        "quantity", "time_ms", "value", "std", "predicted"])
    frame.insert(0, "model", "gas_injector")
    measurements = Measurements.from_frame(frame.drop(columns="predicted"))  # the convention: a measurement frame ...
    data = measurements.frame
    data["predicted"] = frame["predicted"].to_numpy(dtype=float)  # ... plus a predicted column
    return data


def by_label(result):
    return {entry["label"]: entry for entry in result}


def test_breakdown_per_quantity_pressure_and_zone():
    result = breakdown(gas_frame())
    labels = [entry["label"] for entry in result]
    assert labels == [
        "overall (each quantity divided by the RMS of its measured values)",
        "injected_mass",
        "injected_mass, 3 bar",
        "injected_mass, 9 bar",
        "injected_mass, injection time 2.00-3.00 ms (bounce zone, < 4 ms)",
        "injected_mass, injection time 6.00 ms (linear zone, >= 4 ms)",
        "current",
        "current, 9 bar",
        "current, injection time 6.00 ms (linear zone, >= 4 ms)",
    ]
    e = by_label(result)
    mass = e["injected_mass"]
    assert (mass["group"], mass["quantity"], mass["unit"], mass["n"]) == (
        "quantity", "injected_mass", "mg", 3)
    assert mass["rms"] == approx(math.sqrt((0.25 + 0.04 + 0.16) / 3))
    assert mass["bias"] == approx(0.7 / 3)
    assert mass["r2"] == approx(1 - 0.45 / (42 / 9))
    assert mass["chi2"] == approx(12.0) and mass["chi2_per_dof"] == approx(4.0)
    three = e["injected_mass, 3 bar"]
    assert (three["region"], three["n"], three["r2"]) == (3.0, 1, None)
    nine = e["injected_mass, 9 bar"]
    assert nine["rms"] == approx(math.sqrt(0.1)) and nine["chi2"] == approx(8.0)
    bounce = e["injected_mass, injection time 2.00-3.00 ms (bounce zone, < 4 ms)"]
    assert (bounce["group"], bounce["region"], bounce["n"]) == ("injection_zone", "bounce", 2)
    assert bounce["max_abs"] == approx(0.5)
    current = e["current"]
    assert current["unit"] == "A" and current["chi2"] is None  # std unknown
    assert current["rms"] == approx(math.sqrt(1.25 / 4))


def test_overall_mixes_quantities_on_normalised_residuals():
    result = breakdown(gas_frame(), n_params=2)
    overall = result[0]
    assert (overall["group"], overall["quantity"], overall["unit"]) == ("overall", None, "1")
    mass_scale2, current_scale2 = 21 / 3, 14 / 4  # mean square of the measured values
    expected = math.sqrt((0.45 / mass_scale2 + 1.25 / current_scale2) / 7)
    assert overall["n"] == 7 and overall["dof"] == 5
    assert overall["rms"] == approx(expected)
    assert overall["chi2"] is None  # the current trace has no std


def test_overall_chi2_adds_over_quantities_when_std_known():
    frame = gas_frame()
    frame["std"] = frame["std"].fillna(0.5)
    result = by_label(breakdown(frame, by=[], n_params=1))
    overall = next(e for e in result.values() if e["group"] == "overall")
    assert overall["chi2"] == approx(result["injected_mass"]["chi2"] + result["current"]["chi2"])
    assert overall["chi2_per_dof"] == approx(overall["chi2"] / 6)


def test_single_quantity_overall_is_in_its_unit():
    frame = gas_frame()
    frame = frame[frame["quantity"] == "injected_mass"]
    result = breakdown(frame, by=["pressure"])
    assert result[0]["label"] == "overall" and result[0]["unit"] == "mg"
    assert result[0]["rms"] == approx(result[1]["rms"])
    assert [e["label"] for e in result[1:]] == [
        "injected_mass", "injected_mass, 3 bar", "injected_mass, 9 bar"]


def test_zone_boundary_is_a_parameter():
    result = breakdown(gas_frame(), by="injection_zone", zone_boundary_ms=2.5)
    labels = [e["label"] for e in result if e["quantity"] == "injected_mass"]
    assert labels == [
        "injected_mass",
        "injected_mass, injection time 2.00 ms (bounce zone, < 2.5 ms)",
        "injected_mass, injection time 3.00-6.00 ms (linear zone, >= 2.5 ms)",
    ]


def test_time_windows_split_traces_only():
    result = breakdown(gas_frame(), by=["time_window"], time_windows_ms=[0, 2, 3])
    windows = [e for e in result if e["group"] == "time_window"]
    assert [e["label"] for e in windows] == ["current, 0-2 ms", "current, 2-3 ms"]
    first, last = windows
    assert first["region"] == (0.0, 2.0) and first["n"] == 2  # [0, 2): t = 0, 1
    assert first["rms"] == approx(math.sqrt(0.25 / 2))
    assert last["n"] == 2 and last["max_abs"] == approx(1.0)  # [2, 3] closed: t = 2, 3
    default = breakdown(gas_frame(), time_windows_ms=[0, 2, 3])
    assert {"pressure", "injection_zone", "time_window"} <= {e["group"] for e in default}


def test_breakdown_per_experiment():
    result = breakdown(gas_frame(), by=["experiment"])
    labels = [e["label"] for e in result if e["group"] == "experiment"]
    assert labels == ["injected_mass, experiment a", "injected_mass, experiment b",
                      "injected_mass, experiment c", "current, experiment c"]


def test_breakdown_ignores_the_jet_voltage_input():
    frame = pd.DataFrame({
        "model": "jet_injector", "experiment": "j",
        "quantity": ["voltage", "voltage", "jet_speed", "jet_speed"],
        "time_ms": [0.0, 1.0, 0.0, 1.0], "value": [0.0, 80.0, 0.0, 100.0],
        "std": [None, None, 5.0, 5.0],
    })
    data = Measurements.from_frame(frame).frame
    data["predicted"] = [math.nan, math.nan, 0.0, 110.0]
    result = breakdown(data)
    assert [e["label"] for e in result] == ["overall", "jet_speed"]
    assert result[1]["unit"] == "m/s" and result[1]["chi2"] == approx(4.0)


def test_breakdown_rejects_bad_input():
    frame = gas_frame()
    with pytest.raises(ValueError, match="'predicted' column"):
        breakdown(frame.drop(columns="predicted"))
    bad = frame.copy()
    bad.loc[4, "predicted"] = math.nan
    with pytest.raises(ValueError, match=r"predicted is missing .* 1 rows .*experiment c"):
        breakdown(bad)
    with pytest.raises(ValueError, match="unknown breakdown"):
        breakdown(frame, by=["zone"])
    with pytest.raises(ValueError, match="needs time_windows_ms"):
        breakdown(frame, by=["time_window"])
    with pytest.raises(ValueError, match="increasing"):
        breakdown(frame, time_windows_ms=[0, 2, 2])
    with pytest.raises(ValueError, match="'pressure_bar' column"):
        breakdown(frame.drop(columns="pressure_bar"), by=["pressure"])
    # Without the condition columns the default simply skips those regions.
    plain = breakdown(frame.drop(columns=["pressure_bar", "injection_time_ms"]))
    assert {e["group"] for e in plain} == {"overall", "quantity"}
