"""The verdict's rules on hand-made evidence (docs/diagnosis.md, "The verdict"): the decisive AIC
margin, ambiguity, and the Wald check on a named effect's size."""

import numpy as np
import pytest

from jetcore.diagnose import selection as sel
from jetcore.diagnose.candidates import effect_candidate, release_candidate
from jetcore.diagnose.noise import Noise
from jetcore.fit.engine import FitResult
from jetcore.models.effects import Effect, EffectParam

N_OBS = 300
BASE_CHI2 = 600.0
BASE_K = 10


def effect(name: str, null: float = 0.0) -> Effect:
    param = EffectParam(f"{name}_size", "1", null, -1.0, 1.0, 0.1)
    return Effect(name, "gas_injector", f"{name} (test)", "test", (param,))


def fake_fit(params: dict, stderr: dict, chi2: float) -> FitResult:
    names = list(params)
    k = len(names)
    return FitResult(names=names, values=np.array([params[n] for n in names]),
                     stderr=np.array([stderr.get(n, np.nan) for n in names]), correlation=np.eye(k),
                     cost=chi2 / 2, chi2=chi2, n_obs=N_OBS, predicted=np.zeros(N_OBS),
                     initial_values=np.zeros(k), initial_predicted=np.zeros(N_OBS), unidentifiable=[],
                     singular_values=np.ones(k), n_model_calls=1, seconds=0.0, method="test", success=True,
                     message="")


def refit(candidate, size: float, stderr: float, chi2: float, adequate: bool = True) -> sel.Refit:
    name = candidate.param_names[0]
    k = BASE_K + 1
    lr = BASE_CHI2 - chi2
    r = sel.Refit(candidate=candidate, fit=fake_fit({name: size}, {name: stderr}, chi2), problem=None, chi2=chi2,
                  n_params=k, aic=chi2 + 2 * k, lr_statistic=lr, lr_p_value=1e-9, explained_share=0.9,
                  residuals={"adequate": adequate})
    r.lr_p_value_adjusted = 1e-9
    return r


def verdict(refits):
    base_res = {"chi2_per_dof": BASE_CHI2 / (N_OBS - BASE_K), "adequate": False}
    return sel.verdict(base_res, BASE_CHI2, BASE_CHI2 + 2 * BASE_K, refits, Noise("stated"), {}, 0.01)


@pytest.mark.parametrize("size, stderr, named", [(0.02, 0.002, True), (0.004, 0.007, False), (0.013, 0.007, False),
                                                 (0.015, 0.007, True), (-0.02, 0.002, True)])
def test_an_effect_is_named_only_when_its_size_lies_two_standard_errors_from_null(size, stderr, named):
    v = verdict([refit(effect_candidate(effect("a")), size, stderr, 300.0)])
    assert (v["missing_effect"] == "a") is named
    if not named:
        assert v["missing_effect"] is None and v["ambiguous"] == []


def test_an_undetermined_winner_leaves_the_field_to_the_next_hypothesis():
    v = verdict([refit(effect_candidate(effect("a")), 0.004, 0.007, 300.0),
                 refit(effect_candidate(effect("b")), 0.05, 0.005, 320.0)])
    assert v["missing_effect"] == "b"


def test_rivals_within_the_decisive_margin_are_ambiguous_and_beyond_it_are_not():
    a, b = effect_candidate(effect("a")), effect_candidate(effect("b"))
    close = verdict([refit(a, 0.05, 0.005, 300.0), refit(b, 0.05, 0.005, 300.0 + sel.DECISIVE_AIC - 1)])
    assert close["missing_effect"] is None and [e["name"] for e in close["ambiguous"]] == ["a", "b"]
    far = verdict([refit(a, 0.05, 0.005, 300.0), refit(b, 0.05, 0.005, 300.0 + sel.DECISIVE_AIC + 1)])
    assert far["missing_effect"] == "a" and far["ambiguous"] == []


def test_a_release_is_not_held_to_the_wald_check_of_an_effect_size():
    from jetcore.models import registry

    release = release_candidate(registry.kind("gas_injector").parameter("g5"), -0.375)
    v = verdict([refit(release, release.params[0].null + 0.001, 0.01, 300.0)])
    assert v["missing_effect"] is None and v["parameter_changes"][0]["name"] == "g5"


def test_released_parameters_that_leave_a_misfit_are_not_the_whole_answer():
    from jetcore.models import registry

    release = release_candidate(registry.kind("gas_injector").parameter("g5"), -0.375)
    whole = verdict([refit(release, -0.3, 0.01, 300.0)])
    assert whole["message"].startswith("no effect is missing") and whole["adequate_after"] is True
    part = verdict([refit(release, -0.3, 0.01, 450.0, adequate=False)])
    assert part["message"].startswith("misfit not explained by the catalogue: fixed parameters differ")
    assert part["missing_effect"] is None and part["adequate_after"] is False
    assert [c["name"] for c in part["parameter_changes"]] == ["g5"]


def test_an_effect_that_does_not_beat_the_base_fit_decisively_is_not_named():
    # Significant by its likelihood ratio, but "nothing differs" is a rival hypothesis too.
    base_aic = BASE_CHI2 + 2 * BASE_K
    weak = refit(effect_candidate(effect("a")), 0.05, 0.005, base_aic - sel.DECISIVE_AIC + 1 - 2 * (BASE_K + 1))
    v = verdict([weak])
    assert v["missing_effect"] is None and v["ambiguous"] == [] and v["parameter_changes"] == []
    assert "decisively" in v["message"] and "the best, a, lowers AIC by 9.0" in v["message"]
    strong = refit(effect_candidate(effect("a")), 0.05, 0.005, base_aic - sel.DECISIVE_AIC - 1 - 2 * (BASE_K + 1))
    assert verdict([strong])["missing_effect"] == "a"


def test_a_hypothesis_that_is_not_significant_on_its_own_is_no_rival():
    # However close its AIC: it is the model it extends fitting the noise.
    a, b = effect_candidate(effect("a")), effect_candidate(effect("b"))
    rival = refit(b, 0.05, 0.005, 300.0 + sel.DECISIVE_AIC - 1)
    rival.lr_p_value_adjusted = 0.5
    v = verdict([refit(a, 0.05, 0.005, 300.0), rival])
    assert v["missing_effect"] == "a" and v["ambiguous"] == []


def test_an_effect_on_top_of_the_named_releases_that_adds_nothing_significant_is_no_rival():
    from jetcore.diagnose import nuisance as nz
    from jetcore.models import registry

    release = release_candidate(registry.kind("gas_injector").parameter("g5"), -0.375)
    best = refit(release, -0.3, 0.01, 300.0)
    both = nz.combined(effect_candidate(effect("a")), [release])
    k = BASE_K + 2
    on_top = sel.Refit(candidate=both, fit=fake_fit({"a_size": 0.05, "g5": -0.3}, {"a_size": 0.02, "g5": 0.01}, 297.0),
                       problem=None, chi2=297.0, n_params=k, aic=297.0 + 2 * k, lr_statistic=3.0, lr_p_value=0.08,
                       explained_share=0.01, residuals={"adequate": True}, against=release.name)
    on_top.lr_p_value_adjusted = 0.2
    v = verdict([best, on_top])
    assert v["message"].startswith("no effect is missing") and v["ambiguous"] == []
