"""Calibration on known truth: recovery within the reported uncertainties, validation at other
pressures at the noise level, Nelder-Mead, identifiability flags, progress and Ctrl-C.

The gas chart's bounce zone is near-chaotic (spec gas-injector.md), so its cost is rugged: the
recovery tests start moderately off the truth (a few percent), as a user starting from the paper
set would, and free parameters whose valley is smooth; the full default set is checked for
reaching the noise level.
"""

import json

import numpy as np
import pytest

from jetcore.fit import engine
from jetcore.fit.engine import fd_jacobian, fit
from jetcore.fit.parameters import FreeParameter
from jetcore.fit.calibrate import calibrate_model
from jetcore.models import registry

DEFAULT_FREE_GAS = registry.kind("gas_injector").default_free()
from jetcore.models.gas import GasInjector
from jetcore.models.jet import JetInjector
from jetcore.data.synthetic import table
from jetcore.models.jet.kind import PAPER_TIMES_MS as JET_PAPER_TIMES_MS

CHART_MS = np.round(np.arange(1.0, 6.0 + 1e-9, 0.05), 10)
STD_MG = 0.05
TRUTH = GasInjector.paper()


def _offset(model, names, fraction, seed):
    """The model with each named parameter moved by +-fraction (signs seeded)."""
    signs = np.random.default_rng(seed).choice([-1.0, 1.0], len(names))
    values = model.dimensionless() if isinstance(model, GasInjector) else model.params
    return model.with_params(**{n: values[n] * (1 + fraction * s) for n, s in zip(names, signs)})


def _truth_values(names):
    return np.array([TRUTH.dimensionless()[n] for n in names])


# --- an exactly solvable problem: the uncertainty machinery itself -------------------------------


class LinearProblem:
    """y = a + b t with known std: least squares and its covariance have closed forms."""

    def __init__(self, seed=0):
        rng = np.random.default_rng(seed)
        self.t = np.linspace(0.0, 2.0, 30)
        self.std = np.full(30, 0.1) * (1 + self.t)
        self.observed = 1.0 + 2.0 * self.t + self.std * rng.standard_normal(30)
        self.rows_predicted = 0

    def initial(self, names):
        return np.array([0.5, 1.0])

    def predict(self, names, thetas):
        thetas = np.atleast_2d(thetas)
        self.rows_predicted += len(thetas)
        return thetas[:, :1] + thetas[:, 1:2] * self.t[None, :]


def test_linear_least_squares_matches_the_closed_form():
    prob = LinearProblem()
    free = [FreeParameter("a", -10, 10, 1.0), FreeParameter("b", -10, 10, 1.0)]
    r = fit(prob, free)
    X = np.column_stack([np.ones_like(prob.t), prob.t]) / prob.std[:, None]
    cov = np.linalg.inv(X.T @ X)
    beta = cov @ X.T @ (prob.observed / prob.std)
    np.testing.assert_allclose(r.values, beta, rtol=1e-6)
    np.testing.assert_allclose(r.stderr, np.sqrt(np.diag(cov)), rtol=1e-4)
    rho = cov[0, 1] / np.sqrt(cov[0, 0] * cov[1, 1])
    assert r.correlation[0, 1] == pytest.approx(rho, rel=1e-4)
    assert r.chi2 == pytest.approx(float(np.sum((X @ beta - prob.observed / prob.std) ** 2)), rel=1e-8)
    assert r.unidentifiable == []


def test_jacobian_reuses_the_last_evaluation_exactly():
    prob = LinearProblem()
    free = [FreeParameter("a", -10, 10, 1.0), FreeParameter("b", -10, 10, 1.0)]
    w = 1.0 / prob.std
    x = np.array([0.7, 1.9])
    fresh = engine._Evaluator(prob, ["a", "b"], w, None)
    before = prob.rows_predicted
    j_fresh = fd_jacobian(fresh, x, free, 1e-3)
    assert prob.rows_predicted - before == 3  # base point + one per parameter
    warm = engine._Evaluator(prob, ["a", "b"], w, None)
    warm.residuals(x)
    before = prob.rows_predicted
    j_warm = fd_jacobian(warm, x, free, 1e-3)
    assert prob.rows_predicted - before == 2  # base point taken from the evaluation just made
    np.testing.assert_array_equal(j_fresh, j_warm)


def test_bad_fit_options_are_refused():
    prob = LinearProblem()
    free = [FreeParameter("a", -10, 10, 1.0)]
    with pytest.raises(ValueError, match="relative steps"):
        fit(prob, free, fd_step=(1e-2, 0.0))
    with pytest.raises(ValueError, match="start_spread"):
        fit(prob, free, starts=2, start_spread=-1.0)
    with pytest.raises(ValueError, match="finite bounds"):
        fit(prob, [FreeParameter("a", -np.inf, np.inf, 1.0), FreeParameter("b", 0, 5)], starts=2)


# --- gas injector: recovery, validation, options ------------------------------------------------


@pytest.fixture(scope="module")
def charts():
    return {seed: table(TRUTH, pressures_bar=9, injection_times_ms=CHART_MS, std=STD_MG, seed=seed) for seed in (11, 12, 13)}


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_gas_parameters_are_recovered_within_their_uncertainty(charts, seed):
    names = ["g3", "g4", "a_fo_m2"]
    start = _offset(TRUTH, names, 0.03, seed)
    rep = calibrate_model(start, charts[seed], names)
    z = (rep.result.values - _truth_values(names)) / rep.result.stderr
    assert np.all(np.abs(z) < 3.5), dict(zip(names, z))
    assert rep.unidentifiable == {}
    assert 0.7 < rep.metrics_after["chi2_per_dof"] < 1.35
    assert rep.metrics_before["chi2_per_dof"] > 5 * rep.metrics_after["chi2_per_dof"]


def test_full_default_set_reaches_the_noise_level(charts):
    names = [p.name for p in DEFAULT_FREE_GAS]
    start = _offset(TRUTH, names, 0.02, 5)
    rep = calibrate_model(start, charts[11])
    assert rep.result.names == names
    assert rep.metrics_before["chi2_per_dof"] > 10
    assert rep.metrics_after["chi2_per_dof"] < 1.35
    assert rep.metrics_after["rms"] < 1.2 * STD_MG
    # the fitted model is the start with the fitted values, and its '+' set followed the
    # fitted '-' set (eqs. 18-21, GasInjector.with_params)
    assert rep.fitted_model == start.with_params(**rep.params)
    fitted, initial = rep.fitted_model.dimensionless(), start.dimensionless()
    for key in ("g2_plus", "theta_plus"):
        assert fitted[key] != initial[key]
    assert np.all(np.isfinite(rep.result.stderr)) and rep.result.correlation.shape == (len(names), len(names))


def test_train_at_9_bar_validate_at_8_and_10_at_the_noise_level():
    names = ["g3", "xi", "a_fo_m2"]
    train = table(TRUTH, pressures_bar=9, injection_times_ms=CHART_MS, std=STD_MG, seed=21)
    other = table(TRUTH, pressures_bar=[8, 10], injection_times_ms=CHART_MS, std=STD_MG, seed=22)
    start = _offset(TRUTH, names, 0.02, 3)
    rep = calibrate_model(start, train, names, validate=other)
    v = rep.validation_metrics
    assert v["n"] == 202 and v["dof"] == 202  # nothing was fitted to these data
    assert 0.75 < v["chi2_per_dof"] < 1.3
    assert v["rms"] < 1.15 * STD_MG and v["max_abs"] < 4.5 * STD_MG
    assert rep.validation_before.metrics["chi2_per_dof"] > 3 * v["chi2_per_dof"]
    per_pressure = {r["region"]: r for r in rep.validation.regions if r["group"] == "pressure"}
    assert set(per_pressure) == {8.0, 10.0}
    for r in per_pressure.values():
        assert r["chi2_per_dof"] < 1.4
    d = rep.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["validation"]["chi2_per_dof"] == pytest.approx(v["chi2_per_dof"])


def test_nelder_mead_minimises_the_papers_absolute_error_sum(charts):
    names = ["g3", "a_fo_m2"]
    data = charts[12]
    start = _offset(TRUTH, names, 0.03, 1)
    rep = calibrate_model(start, data, names, method="nelder-mead", max_calls=120)
    assert rep.result.method == "nelder-mead"
    observed = data.frame["value"].to_numpy()
    e_before = np.sum(np.abs(rep.result.initial_predicted - observed))  # paper 001 eq. 22
    e_after = np.sum(np.abs(rep.result.predicted - observed))
    assert e_after < 0.3 * e_before
    assert e_after == pytest.approx(rep.metrics_after["mae"] * len(observed), rel=1e-9)
    z = (rep.result.values - _truth_values(names)) / rep.result.stderr
    assert np.all(np.abs(z) < 4)


def test_multistart_near_the_start_keeps_the_best(charts):
    names = ["g3", "a_fo_m2"]
    rep = calibrate_model(_offset(TRUTH, names, 0.03, 2), charts[13], names, starts=3, seed=1)
    starts = rep.result.starts
    assert len(starts) == 4 and starts[-1]["x0"] == "staged"  # 3 starts, and the staged fit from the first
    assert rep.result.cost <= min(s["cost"] for s in starts) + 1e-9
    x0 = np.array(starts[0]["x0"])
    scale = np.array([p.scale for p in rep.free])
    for s in starts[1:-1]:  # drawn within 5 % of each scale around the start (FIT_SETTINGS)
        assert np.all(np.abs(np.array(s["x0"]) - x0) <= 0.05 * scale + 1e-15)


def test_an_exactly_degenerate_pair_is_flagged(charts):
    # Choked flow (eq. 15): the mass depends on A_FO / sqrt(R' T) only, so the flow area and the
    # gas constant are one direction; S_eq (g3's physical parameter) is well identified.
    physical = GasInjector.from_physical(**TRUTH.physical())
    free = ["a_fo_m2", "gas_r_j_per_kg_k=100:1000", "area_equivalent_m2=3e-6:9e-6"]
    rep = calibrate_model(physical, charts[11], free, max_calls=20)
    assert set(rep.unidentifiable) == {"a_fo_m2", "gas_r_j_per_kg_k"}
    assert all(why.startswith("near-singular") for why in rep.unidentifiable.values())
    se = rep.stderr
    assert np.isinf(se["a_fo_m2"]) and np.isinf(se["gas_r_j_per_kg_k"]) and np.isfinite(se["area_equivalent_m2"])
    assert rep.to_dict()["stderr"]["a_fo_m2"] is None


def test_progress_is_reported_and_ctrl_c_returns_the_best_point(charts):
    names = ["g3", "g4", "a_fo_m2"]
    start = _offset(TRUTH, names, 0.03, 4)
    seen = []
    calibrate_model(start, charts[11], names, progress=lambda calls, cost: seen.append((calls, cost)))
    calls = [c for c, _ in seen]
    assert len(seen) > 3 and calls == sorted(calls) and all(np.isfinite(c) for _, c in seen)

    state = {"n": 0, "costs": []}

    def interrupt_once(calls, cost):
        state["n"] += 1
        state["costs"].append(cost)
        if state["n"] == 6:
            raise KeyboardInterrupt

    rep = calibrate_model(start, charts[11], names, progress=interrupt_once)
    assert rep.interrupted and not rep.result.success
    best_before_interrupt = min(state["costs"][:6])
    assert rep.result.cost == pytest.approx(best_before_interrupt, rel=1e-12)
    assert rep.result.cost < 0.5 * rep.metrics_before["chi2"]
    assert rep.to_dict()["interrupted"] is True


# --- jet injector ----------------------------------------------------------------------------


JET_NAMES = ["preload_force_N", "coulomb_pressure_coeff_m2", "coil_damping_N_s_m", "viscous_friction_N_s_m"]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_jet_parameters_are_recovered_from_a_304_V_step(seed):
    truth = JetInjector()
    data = table(truth, step_voltage_V=304, duration_ms=25, std=0.05, seed=seed, times_ms=JET_PAPER_TIMES_MS)
    start = _offset(truth, JET_NAMES, 0.2, seed)
    rep = calibrate_model(start, data, JET_NAMES)
    z = (rep.result.values - np.array([truth.params[n] for n in JET_NAMES])) / rep.result.stderr
    assert np.all(np.abs(z) < 3.5), dict(zip(JET_NAMES, z))
    assert 0.8 < rep.metrics_after["chi2_per_dof"] < 1.2
    for q in ("coil_position", "piston_position"):
        assert rep.after.by_quantity[q]["rms"] < 1.15 * 0.05


def test_jet_piston_damping_and_viscous_friction_are_one_direction():
    # Eq. 2 with eqs. 3/5: D_P y2' and C_VF y2' are the same force, so no data separate them.
    truth = JetInjector()
    data = table(truth, std=0.05, seed=4, times_ms=JET_PAPER_TIMES_MS)
    rep = calibrate_model(truth, data, ["coil_damping_N_s_m", "piston_damping_N_s_m=0:50", "viscous_friction_N_s_m"])
    assert set(rep.unidentifiable) == {"piston_damping_N_s_m", "viscous_friction_N_s_m"}
    assert np.isfinite(rep.stderr["coil_damping_N_s_m"])
