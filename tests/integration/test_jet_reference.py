"""The Rust jet-injector model against the independent pure-Python reference
(tests/reference/jet.py: scipy DOP853, written from the paper and this project's reading of it only). Same
equations (eq. 8 exactly: laminar_jet_speed_m_s = 0; and the default blend, which differs
from eq. 8 by < 1e-6 above 1 kPa), regularised friction with eq. 5's band integrated in full
(jetcore's friction='regularized-full'), C_BF = 1.1; and jetcore's default creep reduction
within its own bound of the reference."""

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
    # key -> (laminar_jet_speed_m_s, friction); "creep": the default friction, its default blend.
    runs = {0.0: (0.0, "regularized-full"), 0.0625: (0.0625, "regularized-full"), "creep": (0.0625, "regularized")}
    ours = {
        key: JetInjector().with_params(laminar_jet_speed_m_s=vt).simulate(
            voltage=volts, duration_ms=dur, t_end_ms=t_end, rtol=1e-10, sample_times_ms=times, friction=friction)
        for key, (vt, friction) in runs.items()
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
    p_atol = 2e-5
    np.testing.assert_allclose(o.pressure_MPa, at(r.pressure_MPa), atol=p_atol)
    # The jet speed where it is not the square root of round-off (P > 1 kPa), to 1e-5 and what the
    # pressure's tolerance allows: v = sqrt(2 P / rho), dv = v dP / (2 P) (measured on one machine:
    # 3.3e-5 relative at 2 kPa, with the pressures 1.3e-7 MPa apart).
    p, v = at(r.pressure_MPa), at(r.jet_speed_m_s)
    wet = p > 1e-3
    allowed = 1e-5 * v[wet] + v[wet] * p_atol / (2 * p[wet])
    assert np.all(np.abs(o.jet_speed_m_s[wet] - v[wet]) <= allowed)
    np.testing.assert_allclose(o.delivered_volume_uL, at(r.volume_uL), atol=1e-5)


#: The creep reduction's position bound (rust/core/src/models/jet/creep.rs): ~3 v_e tau_b with
#: tau_b at most CREEP_EXIT_FACTOR (2) x the 3e-6 s floor, at v_e = 0.01 m/s: 1.8e-4 mm.
CREEP_BOUND_MM = 3 * 0.01 * 2 * 3e-6 * 1e3


def test_the_creep_reduction_stays_within_its_bound_of_the_reference(pair):
    """jetcore's default friction (the creeping piston on its slow manifold, docs/numerics.md
    "Stiffness") against the reference's full band: positions within the reduction's bound,
    the headline numbers unchanged to 1e-6."""
    r, times, ours = pair
    o = ours["creep"]
    at = lambda a: np.interp(times, r.t_ms, a)  # noqa: E731
    np.testing.assert_allclose(o.tip_position_mm, at(r.piston_position_mm), atol=CREEP_BOUND_MM)
    np.testing.assert_allclose(o.coil_position_mm, at(r.coil_position_mm), atol=CREEP_BOUND_MM)
    s, rs = o.summary(), r.summary
    assert s["steady_jet_speed_m_s"] == pytest.approx(rs["steady_jet_speed_m_s"], rel=1e-6)
    assert s["peak_jet_speed_m_s"] == pytest.approx(rs["peak_jet_speed_m_s"], rel=1e-6)
    assert s["delivered_volume_uL"] == pytest.approx(rs["delivered_volume_uL"], rel=1e-5)
