"""Diagnosis of missing physics on generated data with known hidden effects (issue 6).

The data are small on purpose (a CI budget): gas charts at two pressures every 0.1 ms, jet
coil and piston traces every 0.5 ms. The hit rates over many more seeds are measured by
``benchmarks/diagnosis_hit_rates.py`` and recorded in the README.
"""

import numpy as np
import pytest

from jetcore.models import effects as fx
from jetcore.models import registry
from jetcore.data.bundled import MODERATE_EFFECTS, hidden_effect_table
from jetcore.diagnose import diagnose, holm, runs_test, lag1_autocorrelation
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector
from jetcore.data import Measurements
from jetcore.models.gas.problem import GasProblem
from jetcore.models.jet.problem import JetProblem

GAS_TIMES = np.round(np.arange(1.0, 6.0 + 1e-9, 0.1), 10)
GAS_KW = {"pressures_bar": (9.0, 10.0), "injection_times_ms": GAS_TIMES}

GAS_FOUND = MODERATE_EFFECTS["gas_injector"]
JET_FOUND = MODERATE_EFFECTS["jet_injector"]


def _check_found(d, effect):
    assert d.ranking[0]["effect"] == effect, [r["effect"] for r in d.ranking]
    assert d.verdict["missing_effect"] == effect, d.verdict
    assert d.verdict["adequate_after"], d.verdict
    refit = d.ranking[0]["refit"]
    assert refit["chi2_per_dof"] < 1.5 and refit["adequate"]
    assert not d.baseline["adequate"]


@pytest.mark.parametrize("effect", sorted(GAS_FOUND))
def test_gas_hidden_effect_is_ranked_first_and_removes_the_misfit(effect):
    data = hidden_effect_table("gas_injector", GAS_FOUND[effect], seed=3, **GAS_KW)
    d = diagnose(GasInjector.paper(), data)
    _check_found(d, effect)
    (name, truth), = GAS_FOUND[effect].items()
    fitted, err = d.ranking[0]["refit"]["params"][name], d.ranking[0]["refit"]["stderr"][name]
    assert abs(fitted - truth) < max(5 * err, 0.15 * truth), (fitted, err, truth)


@pytest.mark.parametrize("effect", sorted(JET_FOUND))
def test_jet_hidden_effect_is_ranked_first_and_removes_the_misfit(effect):
    data = hidden_effect_table("jet_injector", JET_FOUND[effect], seed=4)
    d = diagnose(JetInjector.default(), data)
    _check_found(d, effect)


def _claims(kind, model, seeds, **kw):
    claims = []
    for s in seeds:
        data = hidden_effect_table(kind, {}, seed=s, **kw)
        d = diagnose(model, data, top=1)
        claims.append(d.verdict["missing_effect"])
        if d.verdict["missing_effect"] is None:
            assert d.verdict["adequate_after"] == d.baseline["adequate"]
    return claims


def test_gas_without_a_hidden_effect_claims_nothing_in_95_percent_of_seeds():
    claims = _claims("gas_injector", GasInjector.paper(), range(100, 120), pressures_bar=(9.0,),
                     injection_times_ms=GAS_TIMES)
    assert sum(c is not None for c in claims) <= 1, claims


def test_jet_without_a_hidden_effect_claims_nothing_in_95_percent_of_seeds():
    claims = _claims("jet_injector", JetInjector.default(), range(200, 220))
    assert sum(c is not None for c in claims) <= 1, claims


def test_two_hidden_effects_are_found_one_after_the_other():
    data = hidden_effect_table("gas_injector", {"lift_saturation": 0.15, "rail_compliance": 0.08}, seed=5, **GAS_KW)
    model = GasInjector.paper()
    first = diagnose(model, data)
    assert first.verdict["missing_effect"] == "lift_saturated_flow", first.verdict
    assert not first.verdict["adequate_after"], "the second effect is still missing"
    assert "diagnose again" in first.verdict["message"]
    second = diagnose(model, data, with_effects=["lift_saturated_flow"])
    assert second.verdict["missing_effect"] == "rail_pressure_drop", second.verdict
    assert second.verdict["adequate_after"]


def test_two_hidden_jet_effects_are_found_one_after_the_other():
    data = hidden_effect_table("jet_injector", {"tip_cubic_stiffness": 2e10, "discharge_loss": 0.1}, seed=10)
    model = JetInjector.default()
    first = diagnose(model, data)
    assert first.verdict["missing_effect"] == "nonlinear_tip_stiffness", first.verdict
    assert not first.verdict["adequate_after"], "the second effect is still missing"
    second = diagnose(model, data, with_effects=["nonlinear_tip_stiffness"])
    assert second.verdict["missing_effect"] == "orifice_discharge", second.verdict
    assert second.verdict["adequate_after"], second.verdict


def _custom_table(kind, model, custom, values, seed, **kw):
    """Data from a model with a user-defined (out-of-catalogue) term switched on."""
    clean = hidden_effect_table(kind, {}, seed=seed, **kw)
    cls = GasProblem if kind == "gas_injector" else JetProblem
    prob = cls(model, clean, custom=[custom])
    prob.custom_values.update(values)
    pred = prob.predict([], np.zeros((1, 0)))[0]
    frame = clean.frame
    rng = np.random.default_rng(seed)
    frame.loc[prob.rows, "value"] = pred + rng.normal(0.0, frame["std"].to_numpy()[prob.rows])
    return Measurements.from_frame(frame)


def test_a_gas_effect_outside_the_catalogue_is_reported_unexplained():
    # Quadratic (turbulent) drag on the needle: nothing in the catalogue, not a damping change.
    drag = fx.custom_effect("gas_injector", "quadratic_drag", "needle_force", "-c * dX * abs(dX)",
                            {"c": {"null": 0.0, "lower": 0.0, "upper": 5.0}})
    model = GasInjector.paper()
    data = _custom_table("gas_injector", model, drag, {"c": 1.5}, seed=6, **GAS_KW)
    d = diagnose(model, data, top=2)
    assert not d.baseline["adequate"]
    assert d.verdict["missing_effect"] is None, d.verdict
    assert "not explained by the catalogue" in d.verdict["message"]


def test_a_jet_effect_outside_the_catalogue_is_reported_unexplained():
    # The coil heats during the shot: its resistance, and so its voltage drop, grows with time.
    drift = fx.custom_effect("jet_injector", "resistance_drift", "coil_voltage", "-c * i_A * t_ms",
                             {"c": {"null": 0.0, "lower": 0.0, "upper": 1.0}})
    model = JetInjector.default()
    data = _custom_table("jet_injector", model, drift, {"c": 0.03}, seed=9)
    d = diagnose(model, data)
    assert not d.baseline["adequate"]
    assert d.verdict["missing_effect"] is None, d.verdict
    assert "not explained by the catalogue" in d.verdict["message"]


def test_a_user_defined_effect_takes_part_in_diagnosis_like_a_built_in_one():
    # The user's own orifice factor (1 - c) stands in for the built-in discharge loss.
    user = fx.custom_effect("jet_injector", "my_discharge", "flow_area_factor", "1 - c",
                            {"c": {"null": 0.0, "lower": 0.0, "upper": 0.5}})
    data = hidden_effect_table("jet_injector", {"discharge_loss": 0.1}, seed=7)
    cands = [e.name for e in registry.kind("jet_injector").effects() if e.name != "orifice_discharge"] + ["my_discharge"]
    d = diagnose(JetInjector.default(), data, custom=[user], candidates=cands)
    assert d.verdict["missing_effect"] == "my_discharge", d.verdict
    assert abs(d.ranking[0]["refit"]["params"]["c"] - 0.1) < 0.01


def test_diagnosis_json_contract():
    data = hidden_effect_table("jet_injector", {"tip_cubic_stiffness": 2e10}, seed=8)
    out = diagnose(JetInjector.default(), data, top=2).to_dict()
    assert set(out) == {"baseline", "ranking", "verdict"}
    assert {"rms", "chi2_per_dof", "p_value", "adequate", "regions"} <= set(out["baseline"])
    for r in out["ranking"]:
        assert {"effect", "score", "p_value", "refit"} <= set(r)
    refit = out["ranking"][0]["refit"]
    assert {"rms", "chi2_per_dof", "delta_aic", "params", "adequate"} <= set(refit)
    assert set(out["verdict"]) >= {"missing_effect", "adequate_after", "message"}
    assert out["baseline"]["regions"] and "model" in out["baseline"]["regions"][0]["description"]


def test_statistics_are_calibrated_on_white_noise():
    rng = np.random.default_rng(0)
    groups = np.repeat([1, 2, 3], 100)
    runs = [runs_test(rng.normal(size=300), groups) for _ in range(1000)]
    rho = [lag1_autocorrelation(rng.normal(size=300), groups)[1] for _ in range(1000)]
    assert 0.02 < np.mean(np.array(runs) < 0.05) < 0.08
    assert 0.02 < np.mean(np.array(rho) < 0.05) < 0.08
    # structure is seen: a slow sine has few runs
    z = np.sin(np.linspace(0, 6, 300)) + 0.3 * rng.normal(size=300)
    assert runs_test(z, groups) < 1e-6
    assert holm([0.01, 0.04, 0.03]) == pytest.approx([0.03, 0.06, 0.06])


def test_bundled_datasets_ship_with_the_package_and_match_their_recorded_truth():
    from jetcore.data.bundled import BUNDLED, bundled

    for name, (kind, hidden, kw) in BUNDLED.items():
        data = bundled(name)
        assert data.model == kind
        again = hidden_effect_table(kind, hidden, **kw)
        # The files are written by python -m jetcore.data.bundled with the current numerics.
        np.testing.assert_allclose(data.frame["value"].to_numpy(), again.frame["value"].to_numpy(), rtol=0, atol=1e-9)
