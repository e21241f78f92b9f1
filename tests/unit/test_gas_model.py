"""The gas injector (paper 001) through Python: the paper set and its conversions, the chart's
long-pulse slope, SI vs dimensionless, parallel vs serial, invariants over random physical
parameter sets (hypothesis), sweeps, effects, serialisation and bad input."""

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from jetcore import _core
from jetcore.models.gas import GasInjector
from jetcore.models.gas.injector import EFFECT_PARAMETERS as EFFECTS

FULL_OPEN_9BAR_MG_PER_MS = 4.2503  # A_FO p f(nu) / sqrt(R' T), docs/models/gas.md
PAPER = GasInjector.paper()


def test_paper_set_is_the_spec_table():
    p = PAPER.params
    assert (p["g1_minus"], p["g2_minus"], p["l1_minus"], p["l2_minus"], p["theta_minus"]) == (0, 10.5, 0, 0.5, 1.40)
    assert (p["g1_plus"], p["g2_plus"], p["l1_plus"], p["l2_plus"], p["theta_plus"]) == (3.34, 2.48, 0.049, 0, 0.33)
    assert (p["zeta"], p["g3"], p["g4"], p["g5"], p["xi"]) == (0.05, 1.3, 1.7, -0.375, 0.55)
    ph = PAPER.physical()
    assert ph["stiffness_n_per_m"] == pytest.approx(1600)
    assert ph["mass_kg"] == pytest.approx(3.41e-3, abs=5e-6)
    assert ph["damping_n_s_per_m"] == pytest.approx(0.233, abs=1e-3)
    assert ph["area_equivalent_m2"] == pytest.approx(6.24e-6, abs=5e-9)
    assert ph["friction_n"] == pytest.approx(0.816, abs=5e-4)
    assert ph["inductance_minus_h"] == pytest.approx(11.0e-3, abs=5e-5)
    assert ph["inductance_plus_h"] == pytest.approx(2.60e-3, abs=5e-6)
    # Physical form -> the same groups.
    back = GasInjector.from_physical(**ph).dimensionless()
    for k, v in p.items():
        assert back[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k
    derived = GasInjector.paper(plus_set="derived").params
    assert derived["g1_plus"] == pytest.approx(3.3306, abs=5e-5)


def test_json_round_trip_and_with_params():
    g = PAPER.with_params(tau_eddy_ms=0.1, lift_saturated_flow=0.2)
    assert g.effects == {"tau_eddy_ms": 0.1, "lift_saturation": 0.2}
    again = GasInjector.from_json(g.to_json())
    assert again == g and json.loads(g.to_json())["model"] == "gas_injector"
    assert GasInjector.from_dict({**g.to_dict(), "model": "gas"}) == g  # files written before the name was unified
    # Freed "-" groups carry the "+" set along (eqs. 18-21, spec).
    h = PAPER.with_params(g2_minus=21.0)
    assert h.params["g1_plus"] == pytest.approx(2 * 3.34) and h.params["g2_plus"] == pytest.approx(2 * 2.48)
    explicit = PAPER.with_params(g2_minus=21.0, g1_plus=3.0)
    # a "+" value given in the same call replaces its followed value; the rest still follow
    assert explicit.params["g1_plus"] == 3.0 and explicit.params["g2_plus"] == pytest.approx(2 * 2.48)
    # Another supply voltage: through the physics.
    v = PAPER.with_params(supply_voltage_v=26.0)
    assert v.params["g2_minus"] == pytest.approx(21.0) and v.params["i_g"] == pytest.approx(PAPER.params["i_g"] / 2)
    assert v == PAPER.at_supply_voltage(26.0)
    # A physical name switches to the physical form.
    m = PAPER.with_params(mass_kg=4e-3)
    assert m.form == "physical" and m.dimensionless()["omega_n_rad_s"] == pytest.approx(math.sqrt(1600 / 4e-3))


def test_long_pulse_slope_is_the_full_open_rate():
    c = PAPER.chart([5.0, 6.0], pressure_bar=9.0)
    assert c[1] - c[0] == pytest.approx(FULL_OPEN_9BAR_MG_PER_MS, rel=1e-4)


def test_si_and_dimensionless_charts_agree():
    ts = np.array([1.3, 1.7, 2.2, 3.0, 5.0])
    a = PAPER.chart(ts, rtol=1e-10)
    b = PAPER.chart(ts, rtol=1e-10, atol=1e-16, model="si")
    np.testing.assert_allclose(a, b, atol=1e-5)


def test_parallel_chart_is_bitwise_serial():
    ts = np.round(np.arange(1.0, 6.0001, 0.05), 10)
    for kw in ({}, {"integrator": "euler"}):
        s = PAPER.chart(ts, parallel=False, **kw)
        p = PAPER.chart(ts, parallel=True, **kw)
        assert np.array_equal(s.view(np.int64), p.view(np.int64))


def test_no_mass_when_the_needle_never_lifts():
    assert np.all(PAPER.chart([1.0, 10.0], pressure_bar=30.0) == 0.0)
    assert np.all(PAPER.at_supply_voltage(5.0).chart([2.0, 10.0]) == 0.0)
    r = PAPER.simulate(10.0, pressure_bar=30.0)
    assert not r.opened and r.injected_mass_mg == 0.0 and "release_seat" not in r.events["label"]


def test_simulate_result_and_dense_samples():
    r = PAPER.simulate(2.0, sample_times_ms=[3.0, 1.0, 50.0])
    assert r.opened and r.choked
    assert list(r.samples["t_ms"]) == pytest.approx([1.0, 3.0, 50.0])
    assert r.samples["mass_mg"][-1] == r.injected_mass_mg == r.mass_mg[-1]
    assert r.event_times_ms("pulse_end") == pytest.approx([2.0])
    start = r.event_times_ms("release_seat")[0]
    assert 0.9 < start < 1.3  # needle-start delay at 9 bar
    # Injected mass of the run equals the single-pulse function (same integration).
    assert PAPER.injected_mass_mg(2.0) == r.injected_mass_mg


def test_effects_at_null_are_the_base_model():
    base = PAPER.injected_mass_mg(5.0)
    for e in _core.gas_effects_catalogue():
        assert PAPER.with_params(**{e["parameter"]: e["null"]}).injected_mass_mg(5.0) == base, e["name"]
    assert set(EFFECTS) == {
        "lift_saturated_flow", "eddy_current_lag", "supply_droop", "current_decay",
        "gap_dependent_force", "asymmetric_restitution", "rail_pressure_drop",
    }
    assert PAPER.with_params(rail_pressure_drop=0.05).injected_mass_mg(5.0) < base
    assert PAPER.with_params(current_decay=0.3).injected_mass_mg(5.0) > base


def test_sweep_reports_each_item():
    s = PAPER.sweep([2.0, 5.0], pressures_bar=[8.0, -1.0, 10.0], param_sets=[PAPER, PAPER.with_params(xi=0.4)])
    assert s.masses_mg.shape == (6, 2) and len(s.errors) == 6
    assert s.items[1] == (0, 1) and s.errors[1] is not None and "pressure" in s.errors[1]
    assert np.all(np.isnan(s.masses_mg[1])) and np.all(np.isnan(s.masses_mg[4]))
    np.testing.assert_array_equal(s.masses_mg[0], PAPER.chart([2.0, 5.0], pressure_bar=8.0))
    assert s.errors[0] is None and s.errors[5] is None


# ---------------------------------------------------------------- bad input

@pytest.mark.parametrize(
    "call, exc, words",
    [
        (lambda: PAPER.simulate(2.0, pressure_bar=-1.0), ValueError, "pressure_bar = -1"),
        (lambda: PAPER.simulate(2.0, pressure_bar=float("nan")), ValueError, "pressure_bar"),
        (lambda: PAPER.simulate(-2.0), ValueError, "injection_time_ms = -2"),
        (lambda: PAPER.chart([1.0, -0.5]), ValueError, "injection_time_ms[1] = -0.5"),
        (lambda: PAPER.chart([1.0, float("nan")]), ValueError, "injection_time_ms[1]"),
        (lambda: PAPER.chart([]), ValueError, "empty"),
        (lambda: PAPER.chart(np.ones((2, 2))), TypeError, "1-D"),
        (lambda: PAPER.chart("2.0"), TypeError, "injection_time_ms"),
        (lambda: PAPER.with_params(xi=1.5), ValueError, "xi = 1.5"),
        (lambda: PAPER.with_params(xi=-0.1), ValueError, "[0, 1]"),
        (lambda: PAPER.with_params(bogus=1.0), ValueError, "bogus"),
        (lambda: PAPER.with_params(zeta="a lot"), TypeError, "zeta"),
        (lambda: PAPER.with_params(asymmetric_restitution=0.6), ValueError, "xi_seat_delta = 0.6"),
        (lambda: PAPER.with_params(lift_saturation=2.0), ValueError, "lift_saturation = 2"),
        (lambda: PAPER.simulate(2.0, integrator="heun"), ValueError, "allowed"),
        (lambda: PAPER.simulate(2.0, integrator="euler", dt_ms=0.0), ValueError, "dt_ms = 0"),
        (lambda: PAPER.simulate(2.0, rtol=-1e-8), ValueError, "rtol"),
        (lambda: GasInjector.from_physical(stiffness_n_per_m=-3.0), ValueError, "stiffness_n_per_m = -3"),
        (lambda: GasInjector({}, form="sideways"), ValueError, "form"),
        (lambda: PAPER.sweep([1.0], pressures_bar=np.ones((2, 2))), TypeError, "pressures_bar"),
        (lambda: PAPER.chart([2.0], 0.5), ValueError, "pressure = 0.5 bar is not above the ambient pressure 1 bar"),
        (lambda: PAPER.simulate(2.0, pressure_bar=1.0), ValueError, "not above the ambient pressure"),
    ],
)
def test_bad_input_is_a_clear_python_error(call, exc, words):
    with pytest.raises(exc) as info:
        call()
    assert words in str(info.value)


# ---------------------------------------------------------------- invariants (hypothesis)

physical_sets = st.fixed_dictionaries(
    {
        "mass": st.floats(0.7, 1.4),
        "stiffness": st.floats(0.8, 1.25),
        "damping": st.floats(0.3, 3.0),
        "friction": st.floats(0.3, 1.5),
        "area_equivalent": st.floats(0.8, 1.2),
        "force_constant": st.floats(0.85, 1.2),
        "inductance": st.floats(0.6, 1.6),
        "emf": st.floats(0.3, 2.5),
        "xi": st.floats(0.1, 0.85),
        "pressure_bar": st.floats(2.5, 14.0),
        "pulse_ms": st.floats(0.5, 6.0),
    }
)


def _random_injector(r):
    ph = PAPER.physical()
    ph["mass_kg"] *= r["mass"]
    ph["stiffness_n_per_m"] *= r["stiffness"]
    ph["damping_n_s_per_m"] *= r["damping"]
    ph["friction_n"] *= r["friction"]
    ph["area_equivalent_m2"] *= r["area_equivalent"]
    for b in ("minus", "plus"):
        ph[f"c1_{b}_sqrt_n"] *= r["force_constant"]
        ph[f"c2_{b}_sqrt_n_per_a"] *= r["force_constant"]
        ph[f"inductance_{b}_h"] *= r["inductance"]
        ph[f"emf1_{b}_v_s_per_m"] *= r["emf"]
        ph[f"emf2_{b}_ohm_s_per_m"] *= r["emf"]
    ph["xi"] = r["xi"]
    return GasInjector.from_physical(**ph)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(physical_sets)
def test_invariants_over_random_physical_sets(r):
    g = _random_injector(r)
    res = g.simulate(r["pulse_ms"], pressure_bar=r["pressure_bar"])  # terminates (or raises)
    assert np.all((res.lift >= 0.0) & (res.lift <= 1.0))
    assert np.all(res.mass_flow_mg_per_ms >= 0.0)
    assert np.all(np.diff(res.mass_mg) >= 0.0) and np.all(np.diff(res.t_ms) >= 0.0)
    assert res.injected_mass_mg == res.mass_mg[-1] >= 0.0
    # Kinetic energy never grows across an impact.
    lab = np.asarray(res.events["label"], dtype=object)
    hits = np.isin(lab, ["impact_seat", "impact_stop", "rest_seat", "rest_stop"])
    assert np.all(np.abs(res.events["velocity_after_m_s"][hits]) <= np.abs(res.events["velocity_before_m_s"][hits]))
    # Current: eq. 13 relaxes I towards I* = (1 - l1 X') / (1 + l2 X') (which exceeds 1 while the
    # back-EMF adds to the supply); so I <= max(1, sup I*) wherever 1 + l2 X' > 0.
    d = g.dimensionless()
    v_over_r = d["supply_voltage_v"] / d["resistance_ohm"]
    xdot = res.velocity_m_s / (d["x_max_m"] * d["omega_n_rad_s"])
    i_dimless = res.current_a / v_over_r
    plus = i_dimless >= d["i_g"]
    l1 = np.where(plus, d["l1_plus"], d["l1_minus"])
    l2 = np.where(plus, d["l2_plus"], d["l2_minus"])
    denom = 1.0 + l2 * xdot
    if np.all(denom > 0.1):
        bound = max(1.0, float(np.max((1.0 - l1 * xdot) / denom)))
        assert np.all(np.abs(i_dimless) <= bound * 1.02 + 1e-12)
    assert np.all(res.current_a >= -1e-12)
    # Every run ends closed: the final event leaves the needle resting on the seat.
    assert res.events["label"][-1] in ("rest_seat", "pulse_end")


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(physical_sets)
def test_chart_is_nonnegative_and_zero_before_the_needle_lifts(r):
    g = _random_injector(r)
    p = r["pressure_bar"]
    long_run = g.simulate(8.0, pressure_bar=p)
    ts = np.linspace(0.2, 6.0, 30)
    c = g.chart(ts, pressure_bar=p)
    assert np.all(c >= 0.0)
    starts = long_run.event_times_ms("release_seat")
    if starts.size == 0:
        assert np.all(c == 0.0)
    else:
        assert np.all(c[ts <= starts[0]] == 0.0)
        assert np.all(c[ts > starts[0] + 0.1] > 0.0)
