"""Self-checks of the pure-Python reference models (``tests/reference``), independent of jetcore.

The references are the cross-check for the Rust models, so they are checked here against what
can be derived by hand from the papers and the spec: closed-form release times, the full-open
flow rate, the hold limit of the closed-seat rule, the exact volume invariant of eq. 7, the
closed-form sliding steady state of the jet injector, and the independent numbers of docs/models/jet.md.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from reference import gas, jet  # noqa: E402

# ---------------------------------------------------------------------------------------------
# Gas injector (paper 001, docs/models/gas.md)
# ---------------------------------------------------------------------------------------------

# Spec numbers, written out here so that the checks do not reuse the module's own arithmetic.
OMEGA_N = 2.0 * math.pi * 109.0  # rad/s
I_SCALE = 13.0 / 5.4  # V/R [A]
I_G = 1.0 / I_SCALE
THETA_MINUS, THETA_PLUS = 1.40, 0.330


def _full_open_rate_mg_per_ms(pressure_bar: float, a_fo_mm2: float = 2.0) -> float:
    nu = 1.4
    f_nu = math.sqrt(nu * (2.0 / (nu + 1.0)) ** ((nu + 1.0) / (nu - 1.0)))
    kg_per_s = a_fo_mm2 * 1e-6 * pressure_bar * 1e5 * f_nu / math.sqrt(287.0 * 293.0)
    return kg_per_s * 1e3  # 1 kg/s = 1000 mg/ms


def _theta_to_ms(theta: float) -> float:
    return theta / OMEGA_N * 1e3


@pytest.fixture(scope="module")
def long_pulses_9bar():
    return {t: gas.simulate(t, 9.0) for t in (4.0, 5.0, 6.0)}


def test_gas_long_pulse_slope_is_the_full_open_rate(long_pulses_9bar):
    # Above ~4 ms the needle rests open before the pulse ends and the closing transient is the
    # same for every pulse (I drops to 0 at once), so the chart slope is eq. 15 at X = 1.
    rate = _full_open_rate_mg_per_ms(9.0)
    assert rate == pytest.approx(4.2503, rel=2e-5)  # spec: "full-open rate 4.2503 mg/ms"
    m = {t: r.injected_mass_mg for t, r in long_pulses_9bar.items()}
    assert m[6.0] - m[5.0] == pytest.approx(rate, rel=1e-6)
    assert m[5.0] - m[4.0] == pytest.approx(rate, rel=1e-6)
    assert m[6.0] == pytest.approx(20.9, abs=0.05)  # spec: "~20.9 mg at 6 ms"


def test_gas_no_mass_when_the_needle_never_opens():
    r = gas.simulate(5.0, 30.0)
    assert r.injected_mass_mg == 0.0
    assert "release" not in r.event_kinds()
    assert np.all(r.X == 0.0)


def test_gas_hold_limit_of_the_closed_seat_rule():
    # Condition (b) of the closed-seat hold: F_em(I -> 1) = (g1+ + g2+)^2 must exceed
    # g3 P - g5 + g4, i.e. P < ((3.34 + 2.48)^2 + (-0.375) - 1.70) / 1.30 = 24.46 (spec: "eq. 17
    # opens it up to ~24 bar").
    p_limit = ((3.34 + 2.48) ** 2 - 0.375 - 1.70) / 1.30
    assert 24.0 < p_limit < 25.0
    assert gas.injected_mass_mg(8.0, 24.0) > 0.0
    assert gas.injected_mass_mg(8.0, 25.0) == 0.0


def test_gas_release_time_matches_the_locked_needle_current():
    # On the seat X' = 0, so eq. 13 is a plain R-L rise on each branch: I = 1 - exp(-theta/Theta-)
    # up to I_g, then the "+" time constant from I_g on.
    # 9 bar: condition (a) binds, I0 = i0 / (V/R) with eq. 17 / Table 1, on the "+" branch.
    i0 = math.sqrt(0.114 + 0.119 * (9.0 - 1.0))
    I0 = i0 / I_SCALE
    assert I0 > I_G
    theta_r = THETA_MINUS * math.log(1.0 / (1.0 - I_G)) + THETA_PLUS * math.log(
        (1.0 - I_G) / (1.0 - I0)
    )
    ev = {e.kind: e for e in gas.simulate(1.5, 9.0).events}
    assert ev["release"].t_ms == pytest.approx(_theta_to_ms(theta_r), rel=1e-8)
    assert ev["release"].I == pytest.approx(I0, rel=1e-9)
    assert ev["branch_plus"].t_ms == pytest.approx(
        _theta_to_ms(THETA_MINUS * math.log(1.0 / (1.0 - I_G))), rel=1e-8
    )

    # 2 bar: condition (b) binds (net force at X = 0 must exceed g4), on the "-" branch.
    fem_b = 1.30 * 2.0 + 0.375 + 1.70
    I0_2 = math.sqrt(0.114 + 0.119 * 1.0) / I_SCALE
    assert (10.5 * I0_2) ** 2 < fem_b  # (a) is weaker here
    I_r = math.sqrt(fem_b) / 10.5
    assert I_r < I_G
    ev2 = {e.kind: e for e in gas.simulate(1.5, 2.0).events}
    assert ev2["release"].t_ms == pytest.approx(
        _theta_to_ms(THETA_MINUS * math.log(1.0 / (1.0 - I_r))), rel=1e-8
    )


def test_gas_trajectory_respects_stops_restitution_and_pulse_end():
    r = gas.simulate(3.0, 9.0)
    assert r.X.min() >= 0.0 and r.X.max() <= 1.0
    assert np.all(np.diff(r.mass_mg) >= -1e-12)
    t_off = next(e.t_ms for e in r.events if e.kind == "pulse_end")
    assert t_off == pytest.approx(3.0, rel=1e-14)
    after = np.flatnonzero(r.t_ms == t_off)[-1]  # post-event copy of the pulse-end point
    assert np.all(r.I[after:] == 0.0) and r.I[after - 1] > 0.9  # "I = 0 at once"
    assert r.events[-1].kind == "end" and r.X[-1] == 0.0 and r.Xp[-1] == 0.0
    # Every impact in the trace (an event time repeated, at a stop, moving into it):
    # X'+ = -sqrt(xi) X'-, or rest (0) when that rebound is below 1e-6.
    same_t = np.flatnonzero(np.diff(r.t_ms) == 0.0)
    impacts = [
        i for i in same_t
        if (r.X[i] == 0.0 and r.Xp[i] < 0.0) or (r.X[i] == 1.0 and r.Xp[i] > 0.0)
    ]
    assert len(impacts) >= 10
    for i in impacts:
        expected = -math.sqrt(0.55) * r.Xp[i]
        if abs(expected) < 1e-6:
            assert r.Xp[i + 1] == 0.0
        else:
            assert r.Xp[i + 1] == pytest.approx(expected, rel=1e-12)
    # Opening bounces at the lift stop, closing bounces on the seat (paper: ~3 ms after the
    # pulse at 9 bar; this model closes within 2-3.5 ms).
    closing = r.events[-1].t_ms - 3.0
    assert 2.0 < closing < 3.5


def test_gas_chart_has_the_papers_non_monotonic_zone():
    # Paper: negative chart slopes between 1.8 and 2.5 ms at 9 bar (needle bounce dynamics).
    times = np.round(np.arange(1.80, 2.501, 0.05), 2)
    m = gas.chart(times, 9.0)
    assert np.any(np.diff(m) < 0.0)
    assert np.all(m > 0.0)


def test_gas_tolerance_and_method_convergence():
    ref = gas.injected_mass_mg(2.0, 9.0)
    assert gas.injected_mass_mg(2.0, 9.0, rtol=1e-6, atol=1e-8) == pytest.approx(ref, abs=1e-4)
    assert gas.injected_mass_mg(2.0, 9.0, method="RK45") == pytest.approx(ref, abs=1e-4)


def test_gas_mass_scales_linearly_with_flow_area():
    half = replace(gas.PAPER, a_fo_mm2=1.0)
    assert gas.injected_mass_mg(2.3, 9.0, params=half) == pytest.approx(
        0.5 * gas.injected_mass_mg(2.3, 9.0), rel=1e-12
    )


def test_gas_branch_switches_back_and_forth_exactly_at_I_g():
    # Not reachable with the paper set; a stronger "+" back-EMF (lambda1+ = 0.3) pulls the
    # current back below I_g during the opening bounces.
    params = replace(gas.PAPER, plus=replace(gas.PAPER.plus, l1=0.3))
    r = gas.simulate(4.0, 9.0, params=params)
    kinds = [e for e in r.events if e.kind.startswith("branch_")]
    assert [e.kind for e in kinds].count("branch_minus") >= 1
    for a, b in zip(kinds, kinds[1:]):
        assert a.kind != b.kind
    for e in kinds:
        assert e.I == pytest.approx(I_G, abs=1e-9)


def test_gas_needle_stuck_open_is_reported():
    # With friction larger than the closing force after the pulse the needle cannot close:
    # the run must say so instead of integrating forever.
    with pytest.raises(RuntimeError, match="stuck open"):
        gas.simulate(6.0, 1.9, params=replace(gas.PAPER, g4=3.2))


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(injection_time_ms=-1.0),
        dict(injection_time_ms=float("nan")),
        dict(pressure_bar=1.5),  # below the choked-flow ratio of eq. 15
        dict(rtol=0.0),
    ],
)
def test_gas_rejects_invalid_input(kwargs):
    args = dict(injection_time_ms=2.0, pressure_bar=9.0)
    args.update(kwargs)
    with pytest.raises(ValueError):
        gas.simulate(**args)


# ---------------------------------------------------------------------------------------------
# Jet injector (paper 000, docs/models/jet.md)
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def jet_default():
    return jet.simulate(voltage=304.0, duration_ms=25.0, t_end_ms=35.0)


def test_jet_reproduces_the_specs_independent_check(jet_default):
    # Spec: 180.0 m/s steady (mean over the last third of the pulse), 206 m/s peak at ~4 ms,
    # ~36 A peak current, ~13 mm of stroke in 25 ms (paper: ~180 steady, 205 peak).
    s = jet_default.summary
    assert s["steady_jet_speed_m_s"] == pytest.approx(180.0, abs=0.5)
    assert s["peak_jet_speed_m_s"] == pytest.approx(206.0, abs=1.0)
    assert 3.0 < s["peak_jet_speed_time_ms"] < 4.5
    assert s["peak_current_A"] == pytest.approx(36.0, abs=1.0)
    assert s["piston_stroke_mm"] == pytest.approx(13.0, abs=1.0)
    # Consistency of the reported peak with the trace.
    assert jet_default.jet_speed_m_s.max() <= s["peak_jet_speed_m_s"] * (1 + 1e-12)
    assert jet_default.jet_speed_m_s.max() == pytest.approx(s["peak_jet_speed_m_s"], rel=1e-3)


@pytest.mark.parametrize("voltage", [304.0, 200.0])
def test_jet_steady_speed_matches_the_closed_form(voltage, jet_default):
    r = jet_default if voltage == 304.0 else jet.simulate(voltage=voltage, t_end_ms=25.0)
    closed = jet.steady_state(voltage)
    assert r.summary["steady_jet_speed_m_s"] == pytest.approx(closed["jet_speed_m_s"], rel=2e-3)
    # The closed form itself: P = rho v_jet^2 / 2 and the flow balance of eq. 7 at dP/dt = 0.
    p = jet.DEFAULT
    vj = closed["jet_speed_m_s"]
    assert closed["pressure_MPa"] * 1e6 == pytest.approx(0.5 * 1000.0 * vj * vj, rel=1e-12)
    v = closed["piston_speed_m_s"]
    P = closed["pressure_MPa"] * 1e6
    assert (p.B_af_Pa + P) * v == pytest.approx(p.B_af_Pa * p.A_o_m2 / p.A_p_m2 * vj, rel=1e-12)


def test_jet_volume_obeys_the_exact_invariant_of_eq7(jet_default):
    # d[(B_af + P)(L_f - y2)] = -B_af (A_o / A_p) v_jet dt, so while the column stays
    # pressurised: vol = A_p [L_f - (1 + P / B_af)(L_f - y2)].
    r, p = jet_default, jet_default.params
    first_stop = min(e.t_ms for e in r.events if e.kind == "jet_stops")
    m = r.t_ms < first_stop
    y2 = r.piston_position_mm[m] * 1e-3
    P = r.pressure_MPa[m] * 1e6
    predicted = p.A_p_m2 * (p.L_f_m - (1.0 + P / p.B_af_Pa) * (p.L_f_m - y2))
    np.testing.assert_allclose(r.volume_uL[m] * 1e-9, predicted, rtol=0, atol=1e-6 * 1.2e-7)


def test_jet_pressure_is_never_negative_and_the_jet_stops_after_the_pulse(jet_default):
    r = jet_default
    assert r.pressure_MPa.min() >= 0.0
    stops = [e.t_ms for e in r.events if e.kind == "jet_stops"]
    assert stops and stops[0] > 25.0  # only after the pulse ...
    k = int(np.searchsorted(r.t_ms, stops[0]))
    assert r.pressure_MPa[k] == 0.0 and r.jet_speed_m_s[k] == 0.0  # ... and clamped exactly
    # Spec: after the pulse the coil pulls the piston back ~2 mm.
    pullback = r.piston_position_mm.max() - r.piston_position_mm[r.t_ms > 25.0].min()
    assert 1.0 < pullback < 3.0


def test_jet_zero_voltage_stays_at_rest():
    r = jet.simulate(voltage=0.0, duration_ms=5.0, t_end_ms=6.0)
    for arr in (r.current_A, r.coil_position_mm, r.piston_position_mm, r.pressure_MPa,
                r.volume_uL):
        assert np.all(arr == 0.0)


def test_jet_friction_law():
    p = jet.DEFAULT
    for P in (0.0, 1.6e7):
        F_C = p.F_P_N + p.C_CFF_m2 * P
        ve = p.v_e_m_per_s
        # Eq. 5 line meets eq. 3 at v_e (continuity) and friction is odd in v.
        assert jet.friction_force(ve * (1 - 1e-12), P) == pytest.approx(
            jet.friction_force(ve * (1 + 1e-12), P), rel=1e-9
        )
        assert jet.friction_force(-0.3, P) == -jet.friction_force(0.3, P)
        assert jet.friction_force(0.0, P) == 0.0
        # Far above the Stribeck range: Coulomb + viscous.
        assert jet.friction_force(10.0, P) == pytest.approx(F_C + p.C_VF_Ns_per_m * 10.0,
                                                            rel=1e-12)
        # Breakaway: C_BF times Coulomb as v -> 0+ (outside the eq. 5 band).
        assert jet.friction_force(ve, P) == pytest.approx(
            F_C * (1 + (p.C_BF - 1) * math.exp(-p.C_TA_s_per_m * ve)) + p.C_VF_Ns_per_m * ve
        )


def test_jet_tolerance_convergence_and_truncated_run(jet_default):
    loose = jet.simulate(rtol=1e-6, t_end_ms=35.0)
    for key in ("steady_jet_speed_m_s", "peak_jet_speed_m_s", "peak_pressure_MPa",
                "peak_current_A", "delivered_volume_at_pulse_end_uL", "piston_stroke_mm"):
        assert loose.summary[key] == pytest.approx(jet_default.summary[key], rel=1e-5), key
    # The paper's 18 ms window of the same 25 ms step: same early dynamics.
    short = jet.simulate(duration_ms=25.0, t_end_ms=18.0)
    assert short.t_ms[-1] == pytest.approx(18.0)
    assert short.summary["peak_jet_speed_m_s"] == pytest.approx(
        jet_default.summary["peak_jet_speed_m_s"], rel=1e-7
    )
    assert "pulse_end" not in [e.kind for e in short.events]
