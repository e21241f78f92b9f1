"""The Rust jet-injector model against the independent pure-Python reference
(tests/reference/jet.py: scipy DOP853, written from the paper and this project's reading of it only). Same
equations (eq. 8 exactly: laminar_jet_speed_m_s = 0; and the default blend, which differs
from eq. 8 by < 1e-6 above 1 kPa), regularised friction, C_BF = 1.1."""

import numpy as np
import pytest

from jetcore.models.jet import JetInjector
from reference import jet as ref


@pytest.fixture(scope="module", params=[(304.0, 25.0, 35.0), (180.0, 12.0, 20.0)], ids=["paper", "short"])
def pair(request):
    volts, dur, t_end = request.param
    r = ref.simulate(volts, dur, t_end, rtol=1e-9)
    inside = r.t_ms[(r.t_ms > 0.0) & (r.t_ms <= t_end)]
    times = np.unique(inside[:: max(1, len(inside) // 400)])
    ours = {
        vt: JetInjector().with_params(laminar_jet_speed_m_s=vt).simulate(
            voltage=volts, duration_ms=dur, t_end_ms=t_end, rtol=1e-10, sample_times_ms=times)
        for vt in (0.0, 0.0625)
    }
    return r, times, ours


@pytest.mark.parametrize("vt", [0.0, 0.0625])
def test_summary_matches_the_reference(pair, vt):
    r, _, ours = pair
    s = ours[vt].summary()
    rs = r.summary
    assert s["steady_jet_speed_m_s"] == pytest.approx(rs["steady_jet_speed_m_s"], rel=1e-6)
    assert s["peak_jet_speed_m_s"] == pytest.approx(rs["peak_jet_speed_m_s"], rel=1e-6)
    # The peak is flat (P'' ~ 1e13 Pa/s^2): a 1e-6 agreement in value allows ~2 us in time.
    assert s["time_of_peak_jet_ms"] == pytest.approx(rs["peak_jet_speed_time_ms"], abs=5e-3)
    assert s["peak_pressure_MPa"] == pytest.approx(rs["peak_pressure_MPa"], rel=1e-6)
    assert s["peak_current_A"] == pytest.approx(rs["peak_current_A"], rel=1e-7)
    assert s["delivered_volume_uL"] == pytest.approx(rs["delivered_volume_uL"], rel=1e-6)
    assert s["tip_advance_at_pulse_end_mm"] == pytest.approx(rs["piston_stroke_mm"], rel=1e-6)
    assert s["max_tip_advance_mm"] == pytest.approx(rs["max_piston_position_mm"], rel=1e-6)


@pytest.mark.parametrize("vt", [0.0, 0.0625])
def test_trajectories_match_the_reference(pair, vt):
    r, times, ours = pair
    o = ours[vt]
    at = lambda a: np.interp(times, r.t_ms, a)  # noqa: E731 - times are reference step points
    np.testing.assert_allclose(o.tip_position_mm, at(r.piston_position_mm), atol=1e-6)
    np.testing.assert_allclose(o.coil_position_mm, at(r.coil_position_mm), atol=1e-6)
    np.testing.assert_allclose(o.current_A, at(r.current_A), atol=1e-6)
    np.testing.assert_allclose(o.pressure_MPa, at(r.pressure_MPa), atol=2e-5)
    # The jet speed where it is not the square root of round-off (P > 1 kPa).
    wet = at(r.pressure_MPa) > 1e-3
    np.testing.assert_allclose(o.jet_speed_m_s[wet], at(r.jet_speed_m_s)[wet], rtol=1e-5)
    np.testing.assert_allclose(o.delivered_volume_uL, at(r.volume_uL), atol=1e-5)
