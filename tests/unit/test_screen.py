"""The candidate screen of a diagnosis (jetcore.diagnose.screen) on problems whose answer is known in
closed form: a linear base model with an effect that is linear, mimicked, or mimicked to first order;
and the candidates' trial sizes (jetcore.diagnose.candidates)."""

import numpy as np
import pytest

from jetcore.fit.parameters import FreeParameter
from jetcore.models.effects import Effect, EffectParam
from jetcore.diagnose.candidates import EFFECT_MULTIPLES, RELEASE_STEPS, effect_candidate, release_candidate
from jetcore.diagnose.screen import linearise, score_test, screen, screen_all
from jetcore.models.base import ParameterSpec

X = np.linspace(-1.0, 1.0, 41)
BASE = [FreeParameter("b0", -10.0, 10.0, 1.0), FreeParameter("b1", -10.0, 10.0, 1.0)]


class ToyProblem:
    """y = b0 + b1 x + term(e, x), observed with std 0.01; unknown names are an error."""

    def __init__(self, term, truth: dict, std=0.01, seed=0):
        self.term, self.std_value = term, std
        self.values = {"b0": 0.5, "b1": -0.3, "e": 0.0}
        clean = self._model(dict(self.values, **truth))
        self.observed = clean + std * np.random.default_rng(seed).standard_normal(len(X))
        self.std = np.full(len(X), std)

    def _model(self, v):
        return v["b0"] + v["b1"] * X + self.term(v["e"], X)

    def predict(self, names, thetas):
        out = []
        for row in np.atleast_2d(thetas):
            v = dict(self.values)
            for n, x in zip(names, row):
                if n not in v:
                    raise KeyError(n)
                v[n] = float(x)
            out.append(self._model(v))
        return np.array(out)


def effect(lower=0.0, upper=10.0, scale=0.1):
    return effect_candidate(Effect("toy", "toy", "a toy term", "test", (EffectParam("e", "", 0.0, lower, upper, scale),)))


def test_effect_sizes_are_multiples_of_the_typical_size_from_a_sixteenth_to_eight_on_the_allowed_sides():
    c = effect(0.0, 0.5, 0.1)
    one_sided = c.trial_values(c.params[0])
    assert one_sided == pytest.approx([m * 0.1 for m in EFFECT_MULTIPLES if m * 0.1 <= 0.5])
    assert min(EFFECT_MULTIPLES) == pytest.approx(1 / 16) and max(EFFECT_MULTIPLES) == pytest.approx(8)
    c = effect(-0.3, 0.3, 0.1)
    two_sided = c.trial_values(c.params[0])
    assert min(two_sided) >= -0.3 and max(two_sided) <= 0.3
    assert any(v < 0 for v in two_sided) and any(v > 0 for v in two_sided)
    assert 0.0 not in two_sided  # the null value is the base model itself


def test_a_release_tries_relative_changes_of_its_current_value_within_its_plausible_range():
    spec = ParameterSpec("k", "k", "N/m", 100.0, 90.0, 200.0, 100.0, "(0, inf)", "a stiffness")
    c = release_candidate(spec, 100.0)
    values = c.trial_values(c.params[0])
    assert c.is_release and c.name == "release:k" and not c.params[0].one_sided
    assert sorted(values) == pytest.approx(sorted(v for s in RELEASE_STEPS for v in (100 * (1 + s), 100 * (1 - s))
                                                  if 90.0 <= v <= 200.0))
    # a current value outside the plausible range widens it rather than being clipped
    wide = release_candidate(spec, 300.0)
    assert wide.params[0].upper == 300.0 and wide.params[0].null == 300.0


def test_gauss_newton_of_a_linear_base_is_the_exact_least_squares_fit():
    prob = ToyProblem(lambda e, x: e * x ** 2, {"e": 0.2})
    lin = linearise(prob, BASE, [0.0, 0.0])
    rss, step = lin.gauss_newton(lin.residual)
    design = np.column_stack([np.ones_like(X), X]) / 0.01
    exact, *_ = np.linalg.lstsq(design, prob.observed / 0.01, rcond=None)
    assert step == pytest.approx(exact, rel=1e-6)
    assert rss == pytest.approx(float(np.sum((design @ exact - prob.observed / 0.01) ** 2)), rel=1e-6)
    # what is left is orthogonal to the base directions
    assert np.abs(lin.jacobian.T @ lin.projected(lin.residual)).max() < 1e-6 * np.abs(lin.residual).sum()


def test_an_effect_the_base_can_mimic_does_not_score_and_a_new_shape_does():
    mimicked = ToyProblem(lambda e, x: e * x, {"e": 0.5})  # e x is b1 x again
    lin = linearise(mimicked, BASE, [0.5, 0.2])  # b1 has absorbed the effect
    assert score_test(mimicked, lin, effect()).p_value == 1.0
    new_shape = ToyProblem(lambda e, x: e * x ** 2, {"e": 0.05})
    lin = linearise(new_shape, BASE, [0.5, -0.3])
    s = score_test(new_shape, lin, effect())
    assert s.p_value < 1e-10 and s.direction > 0
    # pointing out of the allowed side (the data want e < 0 but e >= 0): no score
    wrong_side = ToyProblem(lambda e, x: e * x ** 2, {"e": -0.05})
    assert score_test(wrong_side, linearise(wrong_side, BASE, [0.5, -0.3]), effect()).p_value == 1.0


def test_the_screen_finds_the_size_of_an_effect_whose_first_order_part_the_base_mimics():
    # term = e x + e^3 x^3 / 0.1: to first order b1 absorbs it; at e = 0.3 the cubic shows, and
    # only sizes near 0.3 leave residuals at the noise level after a base re-fit.
    term = lambda e, x: e * x + (e ** 3 / 0.1) * x ** 3
    prob = ToyProblem(term, {"e": 0.3})
    design = np.column_stack([np.ones_like(X), X])
    bent, *_ = np.linalg.lstsq(design, prob.observed, rcond=None)  # the base fit, b1 bent to mimic it
    lin = linearise(prob, BASE, bent)
    sc = screen(prob, [lin], effect())
    best = sc.starts[0].values["e"]
    assert 0.3 / np.sqrt(2) <= best <= 0.3 * np.sqrt(2)
    assert sc.approx_chi2 < 3 * len(X)  # at the noise level: the linearised re-fit is exact here
    # the start carries the base values of its anchor and the effect's size
    assert set(sc.starts[0].values) == {"b0", "b1", "e"}


def test_the_screen_skips_sizes_where_the_model_fails_and_keeps_one_start_per_anchor():
    def term(e, x):
        if e > 0.5:
            return np.full_like(x, np.nan)
        return e * x ** 2

    prob = ToyProblem(term, {"e": 0.2})
    anchors = [linearise(prob, BASE, [0.5, -0.3]), linearise(prob, BASE, [0.4, -0.2])]
    sc = screen(prob, anchors, effect())
    assert all(s.values["e"] <= 0.5 for s in sc.starts)
    assert [s.anchor for s in sc.best_starts(2)] in ([0, 1], [1, 0])


def test_screening_all_candidates_at_once_gives_each_its_own_screen():
    prob = ToyProblem(lambda e, x: e * x ** 2, {"e": 0.2})
    lin = linearise(prob, BASE, [0.5, -0.3])
    a, b = effect(), effect_candidate(Effect("other", "toy", "", "test", (EffectParam("e", "", 0.0, 0.0, 10.0, 0.3),)))
    both = screen_all(prob, [lin], [a, b])
    assert set(both) == {"toy", "other"}
    assert [s.values for s in both["toy"].starts] == [s.values for s in screen(prob, [lin], a).starts]
