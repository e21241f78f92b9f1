"""The diagnosis on data it did not make (docs/diagnosis.md).

The tables come from the independent reference models (``tests/reference``: scipy, no jetcore
code), with base parameters a few percent off the defaults (free AND fixed ones), effects
smaller than typical, and the diagnosis started from the defaults, as a user's would be. The
layouts are small on purpose (a CI budget): gas charts at 9 and 10 bar every 0.1 ms, the jet's
304 V step every 0.5 ms. The rates over many cases and the bench layouts are measured by
``benchmarks/diagnosis_robustness.py`` (README, "Diagnosis").
"""

import numpy as np
import pandas as pd
import pytest
from diagnosis_cases import GAS_LAYOUT, JET_LAYOUT, reference_case, reference_table
from reference import cases

from jetcore.data import Measurements
from jetcore.data.bundled import hidden_effect_table
from jetcore.diagnose import diagnose, holm, lag1_autocorrelation, runs_test
from jetcore.models import effects as fx
from jetcore.models import registry
from jetcore.models.gas import GasInjector
from jetcore.models.gas.problem import GasProblem
from jetcore.models.jet import JetInjector
from jetcore.models.jet.problem import JetProblem

GAS = registry.kind("gas_injector")
JET = registry.kind("jet_injector")
VERDICT_KEYS = {"missing_effect", "adequate_after", "parameter_changes", "ambiguous", "discriminating_experiment",
                "noise", "decisive_aic", "message"}


def named_or_ambiguous_with(verdict, truth) -> bool:
    """The truth named, or among at most two rivals; never another name."""
    ambiguous = [e["name"] for e in verdict["ambiguous"]]
    return verdict["missing_effect"] == truth or (verdict["missing_effect"] is None and truth in ambiguous
                                                  and len(ambiguous) <= 2)


# ---- effects in data made by another implementation ----

@pytest.mark.parametrize("effect, size", [("nonlinear_tip_stiffness", 0.7), ("semi_inductance", 1.0)])
def test_a_jet_effect_in_reference_data_is_named(effect, size):
    case = reference_case(JET, 1, 0.03, effect, size, fixed=("coil_inductance_H", "coil_mass_kg"))
    d = diagnose(JET.default_model(), reference_table(case))
    assert d.verdict["missing_effect"] == effect, d.verdict["message"]
    assert not d.baseline["adequate"]
    (name, truth), = case["effect_params"].items()
    fitted = d.refits[d.ranking[0]["candidate"]].fit.params[name]
    assert abs(fitted / truth - 1) < 0.3, (fitted, truth)


def test_a_gas_effect_in_reference_data_is_named():
    case = reference_case(GAS, 2, 0.03, "lift_saturated_flow", 0.7, fixed=("g5",))
    d = diagnose(GAS.default_model(), reference_table(case))
    assert named_or_ambiguous_with(d.verdict, "lift_saturated_flow"), d.verdict["message"]
    assert not d.baseline["adequate"] and d.verdict["adequate_after"] is not None


def test_reference_data_without_an_effect_claim_no_effect():
    for seed in (11, 12, 13):
        d = diagnose(JET.default_model(), reference_table(reference_case(JET, seed, 0.03)))
        assert d.verdict["missing_effect"] is None, (seed, d.verdict["message"])


# ---- a fixed parameter that differs is not an effect ----

def test_a_released_fixed_parameter_explains_a_misfit_and_no_effect_is_claimed():
    # The coil's inductance 25 % above the model's, nothing else missing.
    case = reference_case(JET, 3, 0.0, exact={"coil_inductance_H": 0.25})
    d = diagnose(JET.default_model(), reference_table(case))
    v = d.verdict
    assert not d.baseline["adequate"]
    assert v["missing_effect"] is None and not v["ambiguous"], v["message"]
    changes = {c["name"]: c for c in v["parameter_changes"]}
    change = changes.pop("coil_inductance_H")
    assert set(change) == {"name", "unit", "default", "fitted", "stderr"} and change["unit"] == "H"
    assert change["default"] == pytest.approx(JET.default_model().value_of("coil_inductance_H"))
    assert abs(change["fitted"] - 1.25 * change["default"]) < max(4 * change["stderr"], 0.02 * change["default"])
    # Freeing R and m_c with it ties with L alone (AIC within 1, which one wins moves with the
    # integration tolerance): where they are listed, they are at their values.
    for other in changes.values():
        assert abs(other["fitted"] - other["default"]) < max(4 * other["stderr"], 0.02 * other["default"]), other
    assert v["adequate_after"] and "no effect is missing" in v["message"]


def test_a_constant_beyond_the_freed_releases_is_freed_too_before_an_effect_is_named():
    # No effect; four fixed constants off, the bulk modulus among them. With the three releases
    # that fit best alone (L, R, m_c) freed together, the orifice discharge loss stood in for
    # B_af on a single step and was named (an older code). Freed with the other three, B_af is
    # its rival of the same size: no effect may be named.
    off = {"bulk_modulus_Pa": -0.035, "coil_resistance_ohm": -0.049, "coil_inductance_H": 0.009,
           "coil_mass_kg": 0.028}
    case = reference_case(JET, 5, 0.05, exact=off)
    table = reference_table(case, times_ms=tuple(np.round(np.arange(0.0, 30.0 + 1e-9, 0.1), 10)))
    d = diagnose(JET.default_model(), table)
    v = d.verdict
    assert v["missing_effect"] is None, v["message"]
    assert all(e["name"] in ("orifice_discharge", e["model"]) for e in v["ambiguous"]), v["message"]
    freed_four = [r for r in d.ranking if r["kind"] == "release" and "release:bulk_modulus_Pa" in r["candidate"]
                  and r["candidate"].count("release:") == 4]
    assert freed_four, [r["candidate"] for r in d.ranking]


# ---- honest ambiguity ----

def test_rivals_the_data_cannot_separate_are_ambiguous_with_an_experiment_that_separates_them():
    # An orifice that widens with pressure and a softer fluid move a single step's position
    # traces alike (docs/diagnosis.md): the verdict lists both and says where they differ.
    case = reference_case(JET, 4, 0.02, "orifice_distension", 1.0)
    d = diagnose(JET.default_model(), reference_table(case))
    v = d.verdict
    assert v["missing_effect"] is None, v["message"]
    names = [e["name"] for e in v["ambiguous"]]
    assert "orifice_distension" in names and len(names) >= 2, names
    for e in v["ambiguous"]:
        assert {"name", "model", "chi2_per_dof", "aic", "params", "description"} <= set(e)
        assert all({"value", "unit", "stderr"} <= set(p) for p in e["params"].values())
    exp = v["discriminating_experiment"]
    assert exp is not None and exp["separation_sigma"] > 3, exp
    assert set(exp["conditions"]) == {"step_voltage_V", "step_duration_ms"} and exp["quantity"] in JET.quantities
    # The rivals' fitted models, simulated there independently of the diagnosis, differ as stated.
    frame = pd.DataFrame([{"model": "jet_injector", "experiment": "x", **exp["conditions"], "quantity": exp["quantity"],
                           "time_ms": exp["time_ms"], "value": 0.0, "std": exp["std"]}])
    plan = Measurements.from_frame(frame)
    two = [d.refits[e["model"]] for e in v["ambiguous"][:2]]
    pred = [JET.problem(r.problem.model_with(r.fit.names, r.fit.values), plan).predict_at()[0] for r in two]
    assert abs(pred[0] - pred[1]) / exp["std"] == pytest.approx(exp["separation_sigma"], rel=1e-6)
    assert "separates them by" in v["message"]


# ---- noise ----

def test_a_table_without_std_never_claims_consistency_with_the_noise():
    case = reference_case(JET, 5, 0.02, "nonlinear_tip_stiffness", 1.0)
    frame = cases.case_table(case, **JET_LAYOUT).drop(columns="std")
    d = diagnose(JET.default_model(), Measurements.from_frame(frame))
    v = d.verdict
    assert v["noise"]["source"] == "unknown" and v["adequate_after"] is None
    assert d.baseline["adequate"] is None and d.baseline["chi2_per_dof"] is None
    assert "noise" in v["message"] and "consistent with the noise" not in v["message"]
    assert v["missing_effect"] in (None, "nonlinear_tip_stiffness")


def test_replicates_give_the_noise_estimate():
    frame = cases.case_table(reference_case(JET, 6, 0.0), jet_std=0.02, **JET_LAYOUT)
    again = cases.case_table({**reference_case(JET, 6, 0.0), "seed": 7}, jet_std=0.02, **JET_LAYOUT)
    both = pd.concat([frame, again.assign(experiment="repeat")], ignore_index=True).drop(columns="std")
    d = diagnose(JET.default_model(), Measurements.from_frame(both), candidates=["nonlinear_tip_stiffness"])
    noise = d.verdict["noise"]
    assert noise["source"] == "replicates"
    for q, s in noise["std_by_quantity"].items():
        assert s == pytest.approx(0.02, rel=0.2), (q, s)
    assert d.verdict["adequate_after"] is not None


def test_the_verdict_keys_and_the_json_contract():
    data = hidden_effect_table("jet_injector", {"tip_cubic_stiffness": 2e10}, seed=8)
    out = diagnose(JetInjector.default(), data).to_dict()
    assert set(out) == {"baseline", "ranking", "verdict"}
    assert VERDICT_KEYS <= set(out["verdict"])
    assert {"rms", "chi2_per_dof", "p_value", "adequate", "regions", "noise", "params", "units"} <= set(out["baseline"])
    for r in out["ranking"]:
        assert {"candidate", "kind", "hypothesis", "released", "refit"} <= set(r)
        assert {"rms", "chi2_per_dof", "delta_aic", "lr_p_value", "params", "stderr", "units", "adequate"} <= set(r["refit"])
    aics = [r["refit"]["delta_aic"] for r in out["ranking"]]
    assert aics == sorted(aics)
    assert out["verdict"]["missing_effect"] == "nonlinear_tip_stiffness"
    assert out["baseline"]["regions"] and "model" in out["baseline"]["regions"][0]["description"]


# ---- beyond the catalogue, and the user's own effects ----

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
    data = _custom_table("gas_injector", model, drag, {"c": 1.5}, seed=6, **GAS_LAYOUT)
    d = diagnose(model, data)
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
    # The user's own orifice factor (1 - c) in place of the built-in discharge loss: named, and
    # fitted as the built-in one is (the candidates are effects only: a softer fluid would fit a
    # single step as well, see above).
    user = fx.custom_effect("jet_injector", "my_discharge", "flow_area_factor", "1 - c",
                            {"c": {"null": 0.0, "lower": 0.0, "upper": 0.5}})
    data = reference_table(reference_case(JET, 7, 0.02, "orifice_discharge", 1.0))
    others = ["nonlinear_tip_stiffness", "semi_inductance"]
    mine = diagnose(JetInjector.default(), data, custom=[user], candidates=["my_discharge"] + others)
    built_in = diagnose(JetInjector.default(), data, candidates=["orifice_discharge"] + others)
    assert mine.verdict["missing_effect"] == "my_discharge", mine.verdict["message"]
    assert built_in.verdict["missing_effect"] == "orifice_discharge", built_in.verdict["message"]
    # The same model: the two predict alike to rounding ...
    model = JetInjector.default()
    as_user = JET.problem(model, data, custom=[user]).predict(["c"], np.array([[0.036]]))
    as_built_in = JET.problem(model, data).predict(["discharge_loss"], np.array([[0.036]]))
    np.testing.assert_allclose(as_user, as_built_in, rtol=1e-9, atol=1e-12)
    # ... but the fits follow rounding differences into nearby ends of a flat valley (measured on
    # one machine: c 0.0360 against 0.0357, AIC 1.4 apart): the same within the fit's uncertainty.
    mine_fit, built_fit = mine.ranking[0]["refit"], built_in.ranking[0]["refit"]
    c, loss = mine_fit["params"]["c"], built_fit["params"]["discharge_loss"]
    assert abs(c - loss) < 2 * built_fit["stderr"]["discharge_loss"], (c, loss, built_fit["stderr"])
    assert mine_fit["delta_aic"] == pytest.approx(built_fit["delta_aic"], abs=3.0)


# ---- the statistics and the bundled data ----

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
