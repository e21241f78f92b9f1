"""The independent references with the effect catalogue's effects (tests/reference) against
jetcore, plus their null values, eqs. 18-21 and the bench-like table generators.

Each effect at a moderate size is a second implementation of the same physics: the reference
(scipy DOP853 segments, written from the catalogue's definitions) must agree with jetcore's Rust
model. Measured agreement (reference at rtol 1e-8, jetcore dopri5 at rtol 1e-10 for the gas
injector and its defaults for the jet injector):

- gas injected mass, 9 bar, one effect at a time: smooth chart (1.2, 4.5, 5.5 ms) within
  2.1e-6 mg (lift_saturation, whose min() puts a kink into the flow; the others within
  1.6e-7 mg); bounce zone (2.0, 2.3 ms) within 8e-7 mg; all seven at once at 4 bar: 3.3e-7 mg
  at 4.5 ms, 1.8e-6 mg at 2.0 ms;
- jet 304 V / 25 ms step on a 0.25-35 ms grid: coil and tip positions within 3.4e-7 mm
  (tip_cubic_stiffness; the others within 1.6e-7 mm), current within 5e-8 A, jet speed within
  3.2e-6 relative where P > 1 kPa; all six at once: 2.1e-7 mm, 3.4e-6.

The tolerances below leave a margin of ~5x (smooth, positions) to ~100x (bounce zone, where a
tiny difference in an impact time is amplified by the following bounces).
"""

from __future__ import annotations

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from reference import gas, jet, tables  # noqa: E402

import jetcore._core as _core  # noqa: E402
from jetcore.models.gas import GasInjector  # noqa: E402
from jetcore.models.jet import JetInjector  # noqa: E402

# Moderate effect sizes (one at a time).
GAS_EFFECTS = dict(
    tau_eddy_ms=0.15,
    tau_off_ms=0.15,
    lift_saturation=0.15,
    rail_compliance=0.05,
    source_resistance_ohm=2.0,
    gap_force_gain=0.2,
    xi_seat_delta=-0.15,
)
JET_EFFECTS = dict(
    tip_cubic_stiffness=2e10,
    semi_inductance_K=0.05,
    bl_curvature=0.004,
    discharge_loss=0.1,
    orifice_compliance=0.01,
    tau_eddy_ms=0.3,
)

SMOOTH_MS = (1.2, 4.5, 5.5)  # chart points away from the bounce zone
BOUNCE_MS = (2.0, 2.3)  # inside the paper's non-monotonic zone (1.8-2.5 ms at 9 bar)
SMOOTH_TOL_MG = 1e-5
BOUNCE_TOL_MG = 1e-4


def _jetcore_gas(p: gas.GasParams) -> GasInjector:
    """The reference parameter set as a jetcore dimensionless set (groups taken as they are)."""
    d = dict(
        g1_minus=p.minus.g1, g2_minus=p.minus.g2, l1_minus=p.minus.l1, l2_minus=p.minus.l2,
        theta_minus=p.minus.theta,
        g1_plus=p.plus.g1, g2_plus=p.plus.g2, l1_plus=p.plus.l1, l2_plus=p.plus.l2,
        theta_plus=p.plus.theta,
        zeta=p.zeta, g3=p.g3, g4=p.g4, g5=p.g5, xi=p.xi, i_g=p.I_g,
        release_i0sq_a2=p.release_a_A2, release_i0sq_per_bar_a2=p.release_b_A2_per_bar,
        release_c1_over_c2_a=p.release_c_A, a_fo_m2=p.a_fo_mm2 * 1e-6,
        omega_n_rad_s=p.omega_n, x_max_m=p.x_max_mm * 1e-3, resistance_ohm=p.resistance_ohm,
        supply_voltage_v=p.supply_voltage_V, ambient_pressure_pa=p.p_amb_bar * 1e5,
        temperature_k=p.temperature_K, gas_nu=p.nu, gas_r_j_per_kg_k=p.gas_constant_J_per_kgK,
    )
    return GasInjector(d, form="dimensionless", effects=p.effects)


def _ref_masses(p: gas.GasParams, times, pressure_bar=9.0) -> np.ndarray:
    return np.array([gas.injected_mass_mg(t, pressure_bar, params=p) for t in times])


# ---------------------------------------------------------------------------------------------
# Gas injector
# ---------------------------------------------------------------------------------------------


def test_gas_effect_parameters_match_the_catalogue():
    cat = _core.gas_effects_catalogue()
    assert tuple(e["parameter"] for e in cat) == gas.EFFECT_PARAMS
    assert all(e["null"] == 0.0 for e in cat)
    for name in gas.EFFECT_PARAMS:
        assert getattr(gas.PAPER, name) == 0.0
    assert gas.RAIL_REGULATOR_TAU_MS == 5.0
    assert set(GAS_EFFECTS) == set(gas.EFFECT_PARAMS)


@pytest.fixture(scope="module")
def gas_base():
    return _ref_masses(gas.PAPER, SMOOTH_MS + BOUNCE_MS)


@pytest.mark.parametrize("name", list(GAS_EFFECTS))
def test_gas_effect_matches_jetcore(name, gas_base):
    value = GAS_EFFECTS[name]
    p = replace(gas.PAPER, **{name: value})
    times = SMOOTH_MS + BOUNCE_MS
    ref = _ref_masses(p, times)
    ours = GasInjector.paper().with_params(**{name: value}).chart(list(times), pressure_bar=9,
                                                                  rtol=1e-10)
    # The effect is visible at this size (>= 0.1 mg on one of the points: the smallest,
    # gap_force_gain, moves the 2.3 ms point by 0.29 mg).
    assert np.max(np.abs(ref - gas_base)) > 0.1
    n = len(SMOOTH_MS)
    np.testing.assert_allclose(ref[:n], ours[:n], rtol=0, atol=SMOOTH_TOL_MG)
    np.testing.assert_allclose(ref[n:], ours[n:], rtol=0, atol=BOUNCE_TOL_MG)


def test_gas_all_effects_at_once_match_jetcore():
    p = replace(gas.PAPER, **GAS_EFFECTS)
    ref = _ref_masses(p, (4.5, 2.0), pressure_bar=4.0)
    ours = GasInjector.paper().with_params(**GAS_EFFECTS).chart([4.5, 2.0], pressure_bar=4,
                                                                rtol=1e-10)
    assert ref[0] == pytest.approx(ours[0], abs=SMOOTH_TOL_MG)
    assert ref[1] == pytest.approx(ours[1], abs=BOUNCE_TOL_MG)


def test_gas_lagged_force_lifts_the_needle_after_the_pulse():
    # A slow eddy lag with a slow current decay: the pulse ends before the lagged force has
    # reached F_em(I0); it keeps rising after the pulse and opens the needle at ~2.5 ms.
    kw = dict(tau_eddy_ms=1.0, tau_off_ms=3.0)
    r = gas.simulate(1.5, 9.0, params=replace(gas.PAPER, **kw))
    kinds = r.event_kinds()
    assert kinds.index("release") > kinds.index("pulse_end")
    ours = GasInjector.paper().with_params(**kw).injected_mass_mg(1.5, 9.0, rtol=1e-10)
    assert r.injected_mass_mg == pytest.approx(ours, abs=SMOOTH_TOL_MG)
    assert r.injected_mass_mg > 5.0
    # 1.4 ms: the lagged force never reaches F_em(I0); the run ends once it cannot.
    assert gas.injected_mass_mg(1.4, 9.0, params=replace(gas.PAPER, **kw)) == 0.0


def test_gas_effects_at_null_are_the_base_model():
    # Values of the base reference before the effects were added (rtol 1e-8, DOP853), to 1e-9:
    # another machine's rounding moves them by ~2e-12 (adaptive steps follow it), an effect
    # that is not off at its null value by far more.
    golden = {1.2: 0.012593736898423913, 2.0: 3.0160157210209104, 4.5: 14.55955080444674}
    nulls = replace(gas.PAPER, **{name: 0.0 for name in gas.EFFECT_PARAMS})
    for t, m in golden.items():
        r = gas.simulate(t, 9.0, params=nulls)
        assert r.injected_mass_mg == pytest.approx(m, rel=1e-9, abs=0)
        assert r.lagged_force is None and np.all(r.rail_pressure_bar == 9.0)
    assert nulls == gas.PAPER and nulls.effects == {}


def test_gas_effect_states_behave():
    # eddy_current_lag: the lagged force trails the static one and is continuous; the run goes
    # on until it has decayed; rail_pressure_drop: the rail sags while gas flows and recovers.
    r = gas.simulate(2.0, 9.0, params=replace(gas.PAPER, tau_eddy_ms=0.15))
    assert r.lagged_force is not None and r.lagged_force[0] == 0.0
    r = gas.simulate(4.5, 9.0, params=replace(gas.PAPER, rail_compliance=0.05))
    p_min = r.rail_pressure_bar.min()
    assert 8.0 < p_min < 9.0 and r.rail_pressure_bar[-1] > p_min
    # current_decay: the current is continuous at the pulse end and decays with tau_off.
    r = gas.simulate(3.0, 9.0, params=replace(gas.PAPER, tau_off_ms=0.15), sample_ms=[3.0, 3.15])
    assert r.I[1] == pytest.approx(r.I[0] * math.exp(-1.0), rel=1e-6)


def test_gas_effect_bounds_are_checked():
    with pytest.raises(ValueError, match="xi_seat_delta"):
        gas.simulate(2.0, 9.0, params=replace(gas.PAPER, xi_seat_delta=-0.55))
    with pytest.raises(ValueError, match="lift_saturation"):
        gas.simulate(2.0, 9.0, params=replace(gas.PAPER, lift_saturation=0.95))


def _core_dict(p: gas.GasParams) -> dict:
    d = dict(_core.gas_paper_params())
    for tag, b in (("minus", p.minus), ("plus", p.plus)):
        for k in ("g1", "g2", "l1", "l2", "theta"):
            d[f"{k}_{tag}"] = getattr(b, k)
    d["i_g"] = p.I_g
    return d


def _branches(d: dict):
    return [d[f"{k}_{tag}"] for tag in ("minus", "plus") for k in ("g1", "g2", "l1", "l2", "theta")]


@pytest.mark.parametrize("minus", [(10.5, 1.40, 0.500), (11.2, 1.25, 0.62), (9.0, 1.6, 0.0)])
def test_eqs_18_21_match_jetcore(minus):
    # "scaled" (the default): the "+" set follows the "-" set by eqs. 18-21's proportions, as
    # jetcore's fits do; identical to jetcore's gas_with_fitted_minus.
    ref = gas.with_fitted_minus(gas.PAPER, *minus)
    ours = _core.gas_with_fitted_minus(_core.gas_paper_params(), *minus)
    np.testing.assert_allclose(_branches(_core_dict(ref)), _branches(ours), rtol=1e-14, atol=0)
    # "derived": eqs. 18-21 with L+/L- = 2.60/11.0 and I_g of the set, = jetcore's derived set.
    der = gas.with_fitted_minus(gas.PAPER, *minus, plus="derived")
    core_der = _core.gas_with_derived_plus(_core_dict(replace(gas.PAPER, minus=ref.minus)))
    np.testing.assert_allclose(_branches(_core_dict(der)), _branches(core_der), rtol=1e-14,
                               atol=0)
    # Both readings agree on a set that satisfies eqs. 18-21; on the paper set they differ by
    # Table 3's rounding of the "+" groups (g1+: 3.34 vs 3.3306).
    exact = gas.derived_plus(gas.PAPER)
    np.testing.assert_allclose(
        _branches(_core_dict(gas.with_fitted_minus(exact, *minus))),
        _branches(_core_dict(gas.with_fitted_minus(exact, *minus, plus="derived"))),
        rtol=1e-14, atol=0)
    assert gas.with_fitted_minus(gas.PAPER, 10.5, 1.40, 0.500) == gas.PAPER
    assert der.plus.g1 / ref.plus.g1 == pytest.approx(3.3306 / 3.34, abs=1e-4)


def test_at_supply_voltage_matches_jetcore():
    ref = gas.at_supply_voltage(gas.PAPER, 12.0)
    ours = _core.gas_at_supply_voltage(_core.gas_paper_params(), 12.0)
    np.testing.assert_allclose(_branches(_core_dict(ref)), _branches(ours), rtol=1e-13, atol=0)
    assert ref.I_g == pytest.approx(ours["i_g"], rel=1e-14)
    back = gas.at_supply_voltage(ref, 13.0)  # and back again
    np.testing.assert_allclose(_branches(_core_dict(back)), _branches(_core_dict(gas.PAPER)),
                               rtol=1e-14, atol=0)
    # The same injector at 12 V in both.
    assert gas.injected_mass_mg(4.5, 9.0, params=ref) == pytest.approx(
        GasInjector.paper(supply_voltage_v=12.0).injected_mass_mg(4.5, 9.0, rtol=1e-10),
        abs=SMOOTH_TOL_MG)


def test_perturbed_base_parameters_match_jetcore():
    # The benchmark perturbs base parameters that jetcore's fits keep fixed: every one of them
    # enters the reference as jetcore reads it (a dimensionless set taken as it is).
    p = with_fitted = gas.with_fitted_minus(gas.PAPER, 10.9, 1.33, 0.56)
    p = replace(with_fitted, g5=-0.36, i_g_A=1.05, f_n_Hz=112.0, release_a_A2=0.12,
                release_b_A2_per_bar=0.125, zeta=0.055, g4=1.65, a_fo_mm2=2.1,
                temperature_K=300.0, tau_eddy_ms=0.15)
    times = (1.2, 4.5, 2.0)
    ref = _ref_masses(p, times)
    ours = _jetcore_gas(p).chart(list(times), pressure_bar=9, rtol=1e-10)
    np.testing.assert_allclose(ref[:2], ours[:2], rtol=0, atol=SMOOTH_TOL_MG)
    np.testing.assert_allclose(ref[2:], ours[2:], rtol=0, atol=BOUNCE_TOL_MG)
    # ... and with_fitted_minus is what jetcore's with_params does with the fitted groups.
    jc = GasInjector.paper().with_params(g2_minus=10.9, theta_minus=1.33, l2_minus=0.56)
    assert jc.injected_mass_mg(4.5, 9.0, rtol=1e-10) == pytest.approx(
        gas.injected_mass_mg(4.5, 9.0, params=with_fitted), abs=SMOOTH_TOL_MG)


# ---------------------------------------------------------------------------------------------
# Jet injector
# ---------------------------------------------------------------------------------------------

JET_TIMES_MS = np.linspace(0.25, 35.0, 140)
#: The reference integrates eq. 5's band in full; so does jetcore's 'regularized-full' (its
#: default creep reduction is checked against the reference in test_jet_reference.py).
JET_EXACT_FRICTION = "regularized-full"


@pytest.fixture(scope="module")
def jet_base():
    return jet.simulate(304.0, 25.0, 35.0, sample_times_ms=JET_TIMES_MS)


def test_jet_effect_parameters_match_jetcore_specs():
    specs = {s["name"]: s for s in _core.jet_param_specs()}
    for name in jet.EFFECT_PARAMS:
        assert specs[name]["default"] == 0.0 and getattr(jet.DEFAULT, name) == 0.0
    assert set(JET_EFFECTS) == set(jet.EFFECT_PARAMS)


@pytest.mark.parametrize("name", list(JET_EFFECTS))
def test_jet_effect_matches_jetcore(name, jet_base):
    value = JET_EFFECTS[name]
    r = jet.simulate(304.0, 25.0, 35.0, params=replace(jet.DEFAULT, **{name: value}),
                     sample_times_ms=JET_TIMES_MS)
    o = JetInjector.default().with_params(**{name: value}).simulate(
        voltage=304, duration_ms=25, t_end_ms=35, sample_times_ms=JET_TIMES_MS, friction=JET_EXACT_FRICTION)
    # The effect is visible at this size.
    assert np.max(np.abs(r.piston_position_mm - jet_base.piston_position_mm)) > 0.05
    np.testing.assert_allclose(o.coil_position_mm, r.coil_position_mm, rtol=0, atol=1e-6)
    np.testing.assert_allclose(o.tip_position_mm, r.piston_position_mm, rtol=0, atol=1e-6)
    np.testing.assert_allclose(o.current_A, r.current_A, rtol=0, atol=1e-6)
    wet = r.pressure_MPa > 1e-3  # where v_jet is not the square root of round-off
    assert wet.sum() > 50
    np.testing.assert_allclose(o.jet_speed_m_s[wet], r.jet_speed_m_s[wet], rtol=1e-5)


def test_jet_all_effects_at_once_match_jetcore():
    r = jet.simulate(304.0, 25.0, 35.0, params=replace(jet.DEFAULT, **JET_EFFECTS),
                     sample_times_ms=JET_TIMES_MS[::4])
    o = JetInjector.default().with_params(**JET_EFFECTS).simulate(
        voltage=304, duration_ms=25, t_end_ms=35, sample_times_ms=JET_TIMES_MS[::4], friction=JET_EXACT_FRICTION)
    np.testing.assert_allclose(o.coil_position_mm, r.coil_position_mm, rtol=0, atol=1e-6)
    np.testing.assert_allclose(o.tip_position_mm, r.piston_position_mm, rtol=0, atol=1e-6)
    wet = r.pressure_MPa > 1e-3
    np.testing.assert_allclose(o.jet_speed_m_s[wet], r.jet_speed_m_s[wet], rtol=1e-5)


def test_jet_effects_at_null_are_the_base_model(jet_base):
    # Values of the base reference before the effects were added (rtol 1e-8, DOP853), to 1e-9 (as
    # for the gas: another machine's rounding moves them by ~1e-12).
    golden = {"steady_jet_speed_m_s": 180.0317066911335, "peak_jet_speed_m_s": 206.36764130400212,
              "peak_current_A": 36.21411976769325, "delivered_volume_uL": 133.88932535963755,
              "piston_stroke_mm": 13.424723721061305, "coil_stroke_mm": 16.558020709738972}
    nulls = replace(jet.DEFAULT, **{name: 0.0 for name in jet.EFFECT_PARAMS})
    r = jet.simulate(304.0, 25.0, 35.0, params=nulls)
    for key, value in golden.items():
        assert r.summary[key] == pytest.approx(value, rel=1e-9, abs=0), key
    assert nulls == jet.DEFAULT and nulls.effects == {}
    np.testing.assert_array_equal(r.motor_force_N, 8.98 * r.current_A)


def test_jet_samples_are_the_dense_output_of_the_steps():
    r = jet.simulate(304.0, 12.0, 20.0)
    t = np.unique(r.t_ms[5:-5:40])
    s = jet.simulate(304.0, 12.0, 20.0, sample_times_ms=t)
    at = np.searchsorted(r.t_ms, t)
    np.testing.assert_allclose(s.piston_position_mm, r.piston_position_mm[at], rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.pressure_MPa, r.pressure_MPa[at], rtol=0, atol=1e-9)
    assert s.summary == r.summary


def test_jet_semi_inductance_ladder_follows_sqrt_omega():
    for w in np.geomspace(200.0, 2e4, 25):
        z = jet.semi_ladder_impedance(w)
        assert 0.80 < abs(z) / math.sqrt(w) < 1.12
        assert 25.0 < math.degrees(math.atan2(z.imag, z.real)) < 65.0


def test_jet_orifice_effects_in_the_closed_form_steady_state():
    p = replace(jet.DEFAULT, discharge_loss=0.1)
    r = jet.simulate(304.0, 25.0, 25.0, params=p)
    assert r.summary["steady_jet_speed_m_s"] == pytest.approx(
        jet.steady_state(304.0, p)["jet_speed_m_s"], rel=2e-3)


# ---------------------------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------------------------


def test_gas_chart_table_format_seed_and_noise():
    p = replace(gas.PAPER, tau_eddy_ms=0.15)
    kw = dict(pressures_bar=[8.0, 9.0], injection_times_ms=[1.5, 4.5])
    f = tables.gas_chart_table(p, std_mg=0.05, seed=3, max_workers=2, **kw)
    assert list(f.columns) == tables.GAS_COLUMNS
    assert list(f.experiment) == ["p8_0", "p8_1", "p9_0", "p9_1"]
    assert (f.model == "gas_injector").all() and (f.quantity == "injected_mass").all()
    assert f.time_ms.isna().all() and (f["std"] == 0.05).all()
    assert list(f.pressure_bar) == [8.0, 8.0, 9.0, 9.0]
    assert (f.supply_voltage_V == 13.0).all() and (f.temperature_K == 293.0).all()
    clean = tables.gas_chart_table(p, std_mg=0.0, seed=3, max_workers=1, **kw)
    np.testing.assert_array_equal(clean.value, [gas.injected_mass_mg(t, pr, params=p)
                                                for pr, t in zip(f.pressure_bar,
                                                                 f.injection_time_ms)])
    noise = np.random.default_rng(3).standard_normal(4)
    np.testing.assert_allclose(f.value - clean.value, 0.05 * noise, rtol=0, atol=1e-12)
    again = tables.gas_chart_table(p, std_mg=0.05, seed=3, max_workers=1, **kw)
    np.testing.assert_array_equal(f.value, again.value)
    other = tables.gas_chart_table(p, std_mg=lambda m: 0.01 * m + 0.02, seed=4, max_workers=1,
                                   **kw)
    np.testing.assert_allclose(other["std"], 0.01 * clean.value + 0.02)
    assert not np.any(other.value == f.value)


def test_jet_trace_table_format_seed_and_noise():
    times = np.linspace(0.5, 18.0, 50)
    std = {"coil_position": 0.05, "piston_position": 0.05, "jet_speed": 2.0}
    q = ("coil_position", "piston_position", "jet_speed")
    f = tables.jet_trace_table(None, 304.0, 25.0, times, quantities=q, std=std, seed=7,
                               repeats=2)
    assert list(f.columns) == tables.JET_COLUMNS
    assert len(f) == 2 * 3 * 50
    assert list(f.experiment.unique()) == ["test1", "test2"]
    assert (f.step_voltage_V == 304.0).all() and (f.step_duration_ms == 25.0).all()
    clean = tables.jet_trace_table(None, 304.0, 25.0, times, quantities=q, std=0.0, repeats=2)
    run = jet.simulate(304.0, 25.0, 18.0, sample_times_ms=times)
    first = clean[clean.experiment == "test1"]
    np.testing.assert_array_equal(first[first.quantity == "piston_position"].value,
                                  run.piston_position_mm)
    np.testing.assert_array_equal(first[first.quantity == "jet_speed"].value, run.jet_speed_m_s)
    np.testing.assert_array_equal(first.time_ms[first.quantity == "coil_position"], times)
    z = (f.value - clean.value) / f["std"]
    np.testing.assert_allclose(z, np.random.default_rng(7).standard_normal(len(f)), atol=1e-9)
    assert 0.85 < np.std(z) < 1.15  # 300 draws
    again = tables.jet_trace_table(None, 304.0, 25.0, times, quantities=q, std=std, seed=7,
                                   repeats=2)
    np.testing.assert_array_equal(f.value, again.value)
    with pytest.raises(ValueError, match="current"):
        tables.jet_trace_table(quantities=("current",))


def test_reference_parameter_sets_are_fully_settable():
    # Every field of both parameter sets is a plain number (or a Branch) that replace() sets.
    for cls, base in ((gas.GasParams, gas.PAPER), (jet.JetParams, jet.DEFAULT)):
        for f in fields(cls):
            v = getattr(base, f.name)
            new = replace(base, **{f.name: v})
            assert new == base
