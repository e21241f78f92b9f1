"""Where a diagnosis's refits start (docs/diagnosis.md, steps 7 and 8): an effect on top of the
released parameters at the best of the fits it nests, so that it can only improve on each
(diagnose/nuisance.py); a rival hypothesis at the best one's point (selection.cross_refit)."""

from types import SimpleNamespace

from jetcore.diagnose import nuisance as nz
from jetcore.diagnose import selection as sel
from jetcore.diagnose.candidates import effect_candidate, release_candidate
from jetcore.models import registry

KIND = registry.kind("gas_injector")


class Values:
    """A stand-in problem: parameter values, as with_values / value_of see them."""

    def __init__(self, values):
        self.values = dict(values)

    def with_values(self, values):
        return Values(self.values | dict(values))

    def value_of(self, name):
        return self.values[name]


def refit(candidate, params: dict, cost: float, problem) -> sel.Refit:
    fit = SimpleNamespace(params=params, cost=cost)
    return sel.Refit(candidate=candidate, fit=fit, problem=problem, chi2=2 * cost, n_params=len(params),
                     aic=2 * cost + 2 * len(params), lr_statistic=0.0, lr_p_value=1.0, explained_share=None)


def starts_of(effect_cost: float, joint_cost: float, monkeypatch) -> list:
    nominal = {"zeta": 1.0, "g5": -0.375, "release_i0sq_a2": 0.114, "gap_force_gain": 0.0}
    problem = Values(nominal)
    effect = effect_candidate(KIND.effect("gap_dependent_force"))
    releases = [release_candidate(KIND.parameter(n), nominal[n]) for n in ("g5", "release_i0sq_a2")]
    single = refit(effect, {"zeta": 1.1, "gap_force_gain": 0.03}, effect_cost, problem)
    g5 = refit(releases[0], {"zeta": 0.9, "g5": -0.4}, joint_cost + 5, problem)
    i0 = refit(releases[1], {"zeta": 0.95, "release_i0sq_a2": 0.12}, joint_cost + 9, problem)
    joint = refit(nz.combined(None, releases), {"zeta": 0.92, "g5": -0.41, "release_i0sq_a2": 0.118}, joint_cost,
                  problem)
    seen = []

    def fake_fit(prob, free, fine_only=False):
        seen.append(dict(prob.values))
        return SimpleNamespace(cost=float(len(seen)))

    monkeypatch.setattr(nz, "fit_for_diagnosis", fake_fit)
    base_free = [SimpleNamespace(name="zeta")]
    nz.fit_with_releases(problem, base_free, [single, g5, i0], nz.combined(effect, releases), {"zeta": 1.0}, joint)
    return seen


def test_an_effect_fit_better_than_the_releases_together_starts_at_its_own_fit(monkeypatch):
    near, own = starts_of(effect_cost=143.0, joint_cost=322.0, monkeypatch=monkeypatch)
    assert near == {"zeta": 1.1, "gap_force_gain": 0.03, "g5": -0.375, "release_i0sq_a2": 0.114}
    assert own == {"zeta": 1.0, "gap_force_gain": 0.03, "g5": -0.375, "release_i0sq_a2": 0.114}


def test_otherwise_it_starts_at_the_releases_joint_fit(monkeypatch):
    near, _ = starts_of(effect_cost=400.0, joint_cost=322.0, monkeypatch=monkeypatch)
    assert near == {"zeta": 0.92, "gap_force_gain": 0.0, "g5": -0.41, "release_i0sq_a2": 0.118}


def test_a_rival_is_refitted_from_the_best_hypothesis_point(monkeypatch):
    # sel.cross_refit: the base parameters and shared releases at the best's fitted values, the
    # rival's own parameters at its own fit, every one of them free.
    nominal = {"zeta": 1.0, "g5": -0.375, "lift_saturation": 0.0, "rail_compliance": 0.0}
    problem = Values(nominal)
    release = release_candidate(KIND.parameter("g5"), nominal["g5"])
    lift = nz.combined(effect_candidate(KIND.effect("lift_saturated_flow")), [release])
    rail = nz.combined(effect_candidate(KIND.effect("rail_pressure_drop")), [release])
    best = refit(rail, {"zeta": 1.2, "g5": -0.36, "rail_compliance": 0.05}, 177.0, problem)
    rival = refit(lift, {"zeta": 0.8, "g5": -0.39, "lift_saturation": 0.02}, 261.0, problem)
    seen = []

    def fake_fit(prob, free, fine_only=False):
        seen.append((dict(prob.values), [p.name for p in free], fine_only))
        return SimpleNamespace(cost=1.0)

    monkeypatch.setattr(sel, "fit_for_diagnosis", fake_fit)
    fit, prob = sel.cross_refit(problem, [SimpleNamespace(name="zeta")], rival, best)
    (values, free, fine_only), = seen
    assert values == {"zeta": 1.2, "g5": -0.36, "lift_saturation": 0.02, "rail_compliance": 0.0}
    assert prob.values == values and fine_only
    assert free[1:] == ["lift_saturation", "g5"]
