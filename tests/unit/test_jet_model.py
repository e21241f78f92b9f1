"""The needle-free jet injector (paper 000) through Python: paper reproduction, closed-form
steady state, balances and invariants over random physical parameters (hypothesis), sweeps,
serialisation and bad input."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from jetcore.models.jet.injector import EFFECTS, SUMMARY_KEYS, JetInjector, param_specs, sweep

PAPER_SUMMARY_KEYS = {
    "steady_jet_speed_m_s",
    "peak_jet_speed_m_s",
    "peak_pressure_MPa",
    "delivered_volume_uL",
    "peak_current_A",
    "time_to_first_jet_ms",
}


@pytest.mark.parametrize("friction", ["regularized", "regularized-full", "stick-slip"])
def test_paper_step_response(friction):
    """docs/models/jet.md: 304 V / 25 ms -> steady ~180 m/s, peak ~205 m/s at ~4 ms, ~36 A,
    ~13 mm of stroke in 25 ms."""
    r = JetInjector().simulate(voltage=304, duration_ms=25, friction=friction)
    s = r.summary()
    assert PAPER_SUMMARY_KEYS <= set(s)
    assert s["steady_jet_speed_m_s"] == pytest.approx(180.0, abs=1.0)
    assert s["peak_jet_speed_m_s"] == pytest.approx(206.0, abs=2.0)
    assert 3.0 < s["time_of_peak_jet_ms"] < 5.0
    assert s["peak_current_A"] == pytest.approx(36.0, abs=1.0)
    assert s["tip_advance_at_pulse_end_mm"] == pytest.approx(13.0, abs=1.0)
    assert 0.0 < s["time_to_first_jet_ms"] < 1.0
    # The jet speed array agrees with the summary and with eq. 8 at high pressure.
    assert r.jet_speed_m_s.max() == pytest.approx(s["peak_jet_speed_m_s"], rel=1e-3)
    hi = r.pressure_MPa > 1.0
    np.testing.assert_allclose(r.jet_speed_m_s[hi], np.sqrt(2 * r.pressure_MPa[hi] * 1e6 / 1000.0), rtol=1e-6)
    assert r.t_ms[-1] == pytest.approx(35.0)
    assert ("pulse_end" in [lbl for _, lbl in r.events])


def test_steady_state_closed_form_matches_a_long_pulse():
    m = JetInjector()
    closed = m.steady_state(304.0)
    assert closed["jet_speed_m_s"] == pytest.approx(180.1, abs=0.5)
    s = m.simulate(voltage=304, duration_ms=30, t_end_ms=30, rtol=1e-9).summary()
    assert s["steady_jet_speed_m_s"] == pytest.approx(closed["jet_speed_m_s"], rel=2e-3)


@pytest.mark.parametrize("voltage", [1e300, -1.0, 2e4])
def test_the_steady_state_takes_the_voltages_a_step_takes(voltage):
    """The closed form is bounded like a step's voltage ([0, 10000] V: a forward push)."""
    with pytest.raises(ValueError) as info:
        JetInjector().steady_state(voltage)
    msg = str(info.value)
    assert msg.startswith("steady-state voltage = ") and "outside the allowed range [0, 10000] V" in msg
    assert len(msg) < 100, msg


def test_energy_budget_closes():
    r = JetInjector().simulate(energy=True, rtol=1e-9)
    e = r.energy
    assert e is not None
    assert abs(e["residual_J"]) < 1e-9 * e["electrical_input_J"]
    assert e["resistive_loss_J"] > 0.9 * e["electrical_input_J"]
    assert e["jet_outflow_J"] > 1.0


def test_sampled_output_and_volume_balance():
    m = JetInjector()
    p = m.params
    t = np.linspace(0.0, 25.0, 251)
    r = m.simulate(sample_times_ms=t, rtol=1e-9)
    assert r.sampled and np.array_equal(r.t_ms, t)
    area = p["piston_area_m2"]
    y2 = r.tip_position_mm * 1e-3
    v_f = area * (p["fluid_length_m"] - y2)
    balance = area * y2 - r.delivered_volume_uL * 1e-9 - v_f * r.pressure_MPa * 1e6 / p["bulk_modulus_Pa"]
    assert np.abs(balance).max() < 1e-7 * area * y2.max()


def test_voltage_trace_equals_the_step():
    m = JetInjector()
    step = m.simulate(voltage=200, duration_ms=10, t_end_ms=15).summary()
    trace = m.simulate(voltage_trace=([0.0, 10.0, 10.0 + 1e-6], [200.0, 200.0, 0.0]), t_end_ms=15).summary()
    assert trace["peak_jet_speed_m_s"] == pytest.approx(step["peak_jet_speed_m_s"], rel=1e-6)
    assert trace["delivered_volume_uL"] == pytest.approx(step["delivered_volume_uL"], rel=1e-4)


def test_zero_voltage_moves_nothing():
    r = JetInjector().simulate(voltage=0.0, duration_ms=10, friction="stick-slip")
    for name, a in r.arrays().items():
        if name not in ("t_ms",):
            assert np.all(a == 0.0), name
    s = r.summary()
    assert s["steady_jet_speed_m_s"] is None and s["time_to_first_jet_ms"] is None


def test_friction_laws_agree_away_from_zero_speed():
    t = np.linspace(2.0, 25.0, 117)
    m = JetInjector()
    a = m.simulate(sample_times_ms=t, t_end_ms=25, rtol=1e-9)
    b = m.simulate(sample_times_ms=t, t_end_ms=25, rtol=1e-9, friction="stick-slip")
    assert np.abs(a.jet_speed_m_s - b.jet_speed_m_s).max() < 0.1
    assert np.abs(a.tip_position_mm - b.tip_position_mm).max() < 5e-3


def test_sweep_is_ordered_parallel_equals_serial_and_fails_per_item():
    volts = [50, 100, 200, 304, 350, 1e5]
    models = [JetInjector(), JetInjector().with_params(tip_stiffness_N_m=8e4)]
    par = sweep(models, volts, duration_ms=8, rtol=1e-7)
    ser = sweep(models, volts, duration_ms=8, rtol=1e-7, parallel=False)
    for k in SUMMARY_KEYS:
        np.testing.assert_array_equal(par[k], ser[k])
    ok = par.ok()
    assert ok[:, :-1].all() and not ok[:, -1].any()
    assert "allowed range" in par.errors[0][-1]
    peaks = par["peak_jet_speed_m_s"][:, :-1]
    assert np.all(np.diff(peaks, axis=1) > 0)
    one = JetInjector().sweep_voltage([304.0], duration_ms=8, rtol=1e-7)
    assert one["peak_jet_speed_m_s"].shape == (1, 1)
    assert one["peak_jet_speed_m_s"][0, 0] == par["peak_jet_speed_m_s"][0, 3]


def test_params_round_trip_and_effects():
    m = JetInjector().with_params(tau_eddy_ms=0.2, bl_curvature=-0.01)
    assert m.active_effects() == ["bl_variation", "eddy_current_lag"]
    d = json.loads(json.dumps(m.to_dict()))
    assert JetInjector.from_dict(d) == m
    assert JetInjector.from_dict({**d["params"], **d["effects"]}) == m  # a bare parameter dict
    assert m.effects == {"tau_eddy_ms": 0.2, "bl_curvature": -0.01} and "tau_eddy_ms" not in m.params
    assert JetInjector().params["breakaway_ratio"] == 1.1
    assert set(EFFECTS) == {
        "semi_inductance",
        "nonlinear_tip_stiffness",
        "bl_variation",
        "orifice_discharge",
        "orifice_distension",
        "eddy_current_lag",
    }
    specs = {s["name"]: s for s in param_specs()}
    assert specs["coil_resistance_ohm"]["symbol"] == "R"
    assert all(JetInjector().value_of(n) == s["default"] for n, s in specs.items())


@pytest.mark.parametrize(
    "kw,exc,words",
    [
        ({"coil_mass_kg": -0.06}, ValueError, ["coil_mass_kg", "-0.06", "(0, 10]"]),
        ({"orifice_radius_m": -1e-6}, ValueError, ["orifice_radius_m", "(0, 0.1]"]),
        ({"orifice_radius_m": 5e-3}, ValueError, ["A_o < A_p"]),
        ({"breakaway_ratio": 0.5}, ValueError, ["breakaway_ratio", "[1, 10]"]),
        ({"breakaway_ratio": 1e300}, ValueError, ["breakaway_ratio = 1e+300 is outside the allowed range [1, 10]"]),
        ({"bulk_modulus_Pa": 1e13}, ValueError, ["bulk_modulus_Pa = 1e+13", "(0, 1e+12]"]),
        ({"discharge_loss": 0.7}, ValueError, ["discharge_loss", "[0, 0.5]"]),
        ({"tip_stiffness_N_m": float("nan")}, ValueError, ["tip_stiffness_N_m", "NaN"]),
        ({"no_such": 1.0}, ValueError, ["no_such", "known"]),
        ({"coil_mass_kg": "heavy"}, TypeError, ["coil_mass_kg", "real number"]),
    ],
)
def test_bad_parameters(kw, exc, words):
    with pytest.raises(exc) as info:
        JetInjector().with_params(**kw)
    for w in words:
        assert w in str(info.value)


@pytest.mark.parametrize(
    "kw,exc,words",
    [
        ({"voltage": 2e4}, ValueError, ["step voltage", "allowed range"]),
        ({"voltage": 1e300}, ValueError, ["step voltage = 1e+300 V is outside the allowed range [-10000, 10000] V"]),
        ({"voltage": "high"}, TypeError, ["voltage"]),
        ({"duration_ms": -1.0}, ValueError, ["duration"]),
        ({"t_end_ms": -5.0}, ValueError, ["t_end"]),
        ({"friction": "dry"}, ValueError, ["friction", "stick-slip"]),
        ({"integrator": "bdf"}, ValueError, ["integrator", "dopri5"]),
        ({"rtol": 0.0}, ValueError, ["rtol"]),
        ({"sample_times_ms": [5.0, 1.0]}, ValueError, ["non-decreasing"]),
        ({"sample_times_ms": [50.0]}, ValueError, ["sample_times_ms", "allowed range"]),
        ({"voltage_trace": ([0.0, 0.0], [1.0, 2.0])}, ValueError, ["strictly increasing"]),
        ({"voltage_trace": ([0.0, 1.0], [1.0])}, ValueError, ["same length"]),
        ({"voltage_trace": ([0.0, 1.0], [1.0, 2.0]), "voltage": 100.0}, ValueError, ["either"]),
    ],
)
def test_bad_run_input(kw, exc, words):
    with pytest.raises(exc) as info:
        JetInjector().simulate(**kw)
    for w in words:
        assert w in str(info.value)


def test_stick_slip_without_preload_is_rejected():
    with pytest.raises(ValueError, match="preload_force_N"):
        JetInjector().with_params(preload_force_N=0.0).simulate(friction="stick-slip")


# Physical ranges around the default set (factor ~2 either way), effects within their bounds.
_phys = st.fixed_dictionaries(
    {
        "coil_resistance_ohm": st.floats(5.0, 15.0),
        "coil_inductance_H": st.floats(4e-3, 16e-3),
        "force_constant_N_A": st.floats(6.0, 11.0),
        "coil_mass_kg": st.floats(0.03, 0.12),
        "piston_mass_kg": st.floats(0.001, 0.004),
        "tip_stiffness_N_m": st.floats(5e4, 2e5),
        "preload_force_N": st.floats(1.0, 8.0),
        "breakaway_ratio": st.floats(1.0, 1.6),
        "viscous_friction_N_s_m": st.floats(4.0, 20.0),
        "bulk_modulus_Pa": st.floats(3e8, 1.2e9),
        "orifice_radius_m": st.floats(60e-6, 150e-6),
        "piston_area_m2": st.floats(6e-6, 1.5e-5),
        "semi_inductance_K": st.sampled_from([0.0, 0.02, 0.1]),
        "tip_cubic_stiffness": st.sampled_from([0.0, 1e9, 1e10]),
        "bl_curvature": st.floats(-0.02, 0.02),
        "discharge_loss": st.floats(0.0, 0.5),
        "orifice_compliance": st.floats(0.0, 0.05),
        "tau_eddy_ms": st.sampled_from([0.0, 0.1, 1.0]),
    }
)


@settings(max_examples=40, deadline=None)
@given(
    params=_phys,
    voltage=st.floats(0.0, 350.0),
    duration_ms=st.floats(1.0, 12.0),
    friction=st.sampled_from(["regularized", "regularized-full", "stick-slip"]),
)
def test_random_physical_shots_keep_the_invariants(params, voltage, duration_ms, friction):
    m = JetInjector(params)
    t = np.linspace(0.0, duration_ms + 4.0, 97)
    r = m.simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=duration_ms + 4.0, friction=friction,
                   rtol=1e-7, sample_times_ms=t, energy=True)
    for name, a in r.arrays().items():
        assert np.all(np.isfinite(a)), name
    assert np.all(r.pressure_MPa >= 0.0)
    # The reported volume is the running maximum of the integral (shot.rs, monotone_volume).
    assert np.all(np.diff(r.delivered_volume_uL) >= 0.0)
    assert np.all(r.jet_speed_m_s >= 0.0)
    s = r.summary()
    assert all(v is None or math.isfinite(v) for v in s.values())
    e = r.energy
    assert abs(e["residual_J"]) <= 1e-6 * max(e["electrical_input_J"], 1e-9) + 1e-12
    # Volume balance until the tip first retracts (no refill yet): A_p y2 = V_del + V_f P / B.
    p = m.params
    area = p["piston_area_m2"]
    y2 = r.tip_position_mm * 1e-3
    v_f = area * (p["fluid_length_m"] - y2)
    bal = area * y2 - r.delivered_volume_uL * 1e-9 - v_f * r.pressure_MPa * 1e6 / p["bulk_modulus_Pa"]
    if s["refill_volume_uL"] == 0.0:
        assert np.abs(bal).max() <= 1e-5 * area * max(y2.max(), 1e-6)
