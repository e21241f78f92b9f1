"""The gas injector's closing phase in closed form (paper 001, eq. 10 after the pulse: a linear ODE
between events, with a constant force, or with the decaying coil force of eddy_current_lag and
current_decay; rust/core/src/models/gas/closing.rs) against the numerical path, over random
parameter sets and pulse lengths (hypothesis), and the ``closing`` option of the bindings.

The reference is the numerical closing phase at a tight tolerance: DOPRI5 rtol 1e-12 with event
times located to 1e-15 of the run (at the default event tolerance, 1e-12, the reference's own
event-location error is ~1e-9 mg). Both runs share the opening phase (the same integration up to
the pulse end), so the difference is the closing phase's alone. Worst seen over 3000 random sets
(4733 pulses) without saturation: 6.9e-11 mg.

``lift_saturated_flow`` clips the flow integrand at X = 1 - s, a kink DOPRI5 does not locate;
worse, a bounce whose apex exceeds 1 - s by ~1e-5 puts a short plateau into the integrand that a
step can jump without its error estimate noticing. The closed form splits the flight there
exactly (checked against quadrature in the Rust tests); the reference only converges to it as its
tolerance falls (a grazing apex: 1.2e-7 mg off at rtol 1e-12, 1.2e-10 at 1e-13). Saturated sets
therefore use rtol 1e-14 and a bound of 5e-8 mg (worst seen over ~1800 random saturated sets:
9.3e-9 mg; typically below 1e-9).

With a decaying coil force (tau_eddy_ms, tau_off_ms in [1e-3, 1] ms, alone and together) the
closed form solves the forced flights and finds every event on them exactly. Worst seen over
36000 random pulses (12000 sets, each effect alone and both): 5.4e-10 mg, except for 2 pulses
(5.0e-9, 3.4e-9 mg) whose slow last rebounds at a stop DOPRI5 resolves only at a tighter
tolerance (6e-10 and 3e-12 mg off at rtol 1e-14): where the rtol 1e-12 reference misses by more
than 1e-9 mg, it is rerun at rtol 1e-14 and must agree to 1e-9 mg there.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from jetcore import _core
from jetcore.models.gas import GasInjector

TIGHT = dict(integrator="dopri5", rtol=1e-12, event_tol=1e-15)
TIGHTER = dict(TIGHT, rtol=1e-14)
AGREE_MG = 1e-9
AGREE_SATURATED_MG = 5e-8
PAPER = GasInjector.paper()


def _chart(ts, pressure_bar, params, effects, closing, **kw):
    """(masses, None) or (None, error message)."""
    try:
        return _core.gas_chart(np.asarray(ts, dtype=float), pressure_bar, params=params, effects=effects,
                               closing=closing, parallel=False, **kw), None
    except (ValueError, RuntimeError) as e:
        return None, str(e)


parameter_sets = st.fixed_dictionaries({
    "zeta": st.one_of(st.floats(0.0, 0.3), st.floats(0.9, 2.0)),   # under- and overdamped
    "g3": st.floats(0.9, 1.6),
    "g4": st.one_of(st.just(0.0), st.floats(0.5, 2.5)),            # with and without friction
    "g5": st.floats(-0.8, 0.0),
    "xi": st.floats(0.2, 0.85),
    "g1_minus": st.one_of(st.just(0.0), st.floats(0.0, 0.6)),      # remanent force
})
effect_sets = st.fixed_dictionaries({}, optional={
    "gap_force_gain": st.floats(0.0, 2.0),
    "xi_seat_delta": st.floats(-0.15, 0.1),
    "lift_saturation": st.floats(0.05, 0.6),
    "source_resistance_ohm": st.floats(0.0, 2.0),
})
pulse_lists = st.lists(st.floats(0.5, 6.0), min_size=1, max_size=3)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=parameter_sets, effects=effect_sets, pressure_bar=st.floats(3.0, 12.0), pulses=pulse_lists)
def test_closed_form_closing_agrees_with_the_numerical_path(params, effects, pressure_bar, pulses):
    saturated = effects.get("lift_saturation", 0.0) > 0.0
    ref, tol = (TIGHTER, AGREE_SATURATED_MG) if saturated else (TIGHT, AGREE_MG)
    exact, e1 = _chart(pulses, pressure_bar, params, effects, "analytic", **ref)
    numerical, e2 = _chart(pulses, pressure_bar, params, effects, "numerical", **ref)
    # The same rules: the same failures (a needle that sticks open runs out of closing horizon).
    assert (e1 is None) == (e2 is None), (e1, e2)
    if e1 is not None:
        return
    np.testing.assert_array_less(np.abs(exact - numerical), tol)


def test_agreement_over_the_paper_chart():
    ts = np.round(np.arange(1.0, 6.0001, 0.05), 10)
    p = PAPER.dimensionless()
    exact, _ = _chart(ts, 9.0, p, {}, "analytic", **TIGHT)
    numerical, _ = _chart(ts, 9.0, p, {}, "numerical", **TIGHT)
    assert np.max(np.abs(exact - numerical)) < AGREE_MG
    # At the default tolerances both are within the numerical path's own error of each other.
    assert np.max(np.abs(PAPER.chart(ts) - PAPER.chart(ts, closing="numerical"))) < 1e-6


def test_auto_is_the_closed_form_except_for_euler():
    ts = np.array([1.5, 2.5, 5.0])
    for kw, analytic in (({}, True), ({"integrator": "rk4", "dt_ms": 1e-3}, True), ({"integrator": "euler"}, False)):
        auto = PAPER.chart(ts, **kw)
        same = PAPER.chart(ts, closing="analytic" if analytic else "numerical", **kw)
        other = PAPER.chart(ts, closing="numerical" if analytic else "analytic", **kw)
        assert np.array_equal(auto, same) and not np.array_equal(auto, other), kw
    # The single-pulse function and the trace use the same closing phase as the chart's default.
    assert PAPER.injected_mass_mg(2.0) == PAPER.simulate(2.0).injected_mass_mg
    assert PAPER.injected_mass_mg(2.0) == pytest.approx(PAPER.chart([2.0])[0], abs=1e-6)


taus = st.floats(-3.0, 0.0).map(lambda e: float(10.0 ** e))       # [1e-3, 1] ms, log-uniform
decaying_forces = st.one_of(
    st.fixed_dictionaries({"tau_eddy_ms": taus}),
    st.fixed_dictionaries({"tau_off_ms": taus}),
    st.fixed_dictionaries({"tau_eddy_ms": taus, "tau_off_ms": taus}),
)
other_effects = st.fixed_dictionaries({}, optional={
    "xi_seat_delta": st.floats(-0.15, 0.1),
    "lift_saturation": st.floats(0.05, 0.6),
    "source_resistance_ohm": st.floats(0.0, 2.0),
})


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(params=parameter_sets, forces=decaying_forces, others=other_effects, pressure_bar=st.floats(3.0, 12.0),
       pulses=pulse_lists)
def test_closed_form_under_a_decaying_coil_force_agrees_with_the_numerical_path(params, forces, others,
                                                                               pressure_bar, pulses):
    effects = {**forces, **others}
    saturated = effects.get("lift_saturation", 0.0) > 0.0
    ref, tol = (TIGHTER, AGREE_SATURATED_MG) if saturated else (TIGHT, AGREE_MG)
    exact, e1 = _chart(pulses, pressure_bar, params, effects, "analytic", **ref)
    numerical, e2 = _chart(pulses, pressure_bar, params, effects, "numerical", **ref)
    assert (e1 is None) == (e2 is None), (e1, e2)
    if e1 is not None:
        return
    off = np.abs(exact - numerical) >= tol
    if off.any() and not saturated:
        # The reference's own error (module docs): it converges to the closed form.
        tighter, _ = _chart(np.asarray(pulses)[off], pressure_bar, params, effects, "numerical", **TIGHTER)
        assert np.all(np.abs(exact[off] - tighter) < np.abs(exact[off] - numerical[off]))
        numerical = numerical.copy()
        numerical[off] = tighter
    np.testing.assert_array_less(np.abs(exact - numerical), tol)


def test_decaying_coil_forces_take_the_closed_form():
    ts = np.array([1.5, 2.5, 5.0])
    for kw in ({"tau_eddy_ms": 0.15}, {"tau_off_ms": 0.15}, {"tau_eddy_ms": 0.15, "tau_off_ms": 0.4}):
        g = PAPER.with_params(**kw)
        exact, numerical = g.chart(ts, closing="analytic"), g.chart(ts, closing="numerical")
        assert not np.array_equal(exact, numerical), kw
        np.testing.assert_allclose(exact, numerical, atol=1e-6)
        assert np.array_equal(g.chart(ts), exact), kw


def test_nonlinear_closing_phases_fall_back_to_the_numerical_path():
    ts = np.array([1.5, 2.5, 5.0])
    for kw in ({"rail_compliance": 0.05}, {"rail_compliance": 0.05, "tau_eddy_ms": 0.2},
               {"gap_force_gain": 0.5, "tau_eddy_ms": 0.2}, {"gap_force_gain": 0.5, "tau_off_ms": 0.3},
               {"tau_eddy_ms": 0.2, "tau_off_ms": 0.2}):       # tau_off = tau_e: the lag resonates
        g = PAPER.with_params(**kw)
        assert np.array_equal(g.chart(ts, closing="analytic"), g.chart(ts, closing="numerical")), kw


def test_traces_through_the_closed_form_are_exact_samples():
    times = np.round(np.arange(2.0, 5.0, 0.05), 10)
    a = PAPER.simulate(2.0, sample_times_ms=times, closing="analytic")
    d = _core.gas_simulate(2.0, 9.0, params=PAPER.dimensionless(), sample_times_ms=times, closing="numerical",
                           **TIGHT)
    np.testing.assert_allclose(a.samples["lift"], d["samples"]["lift"], atol=1e-7)
    np.testing.assert_allclose(a.samples["mass_mg"], d["samples"]["mass_mg"], atol=1e-6)
    assert list(a.events["label"]) == list(d["events"]["label"])
    # A smooth trace (sub-steps, not only the events), in [0, 1], mass never decreasing.
    after = a.t_ms > 2.0
    assert after.sum() > 2 * len(a.events["label"])
    assert a.lift.min() >= 0.0 and a.lift.max() <= 1.0
    assert np.all(np.diff(a.mass_mg) >= 0.0)


def test_predict_takes_the_closing_option():
    group = {"pressure_bar": 9.0, "supply_voltage_V": 13.0, "temperature_K": 293.0, "pulses_ms": [1.5, 2.5, 5.0],
             "traces": [(2.0, [("needle_lift", 2.6), ("current", 1.0)])]}
    p = PAPER.dimensionless()
    default, err = _core.gas_predict([p], [{}], [group])
    assert err == [None]
    np.testing.assert_array_equal(default[0, :3], PAPER.chart([1.5, 2.5, 5.0]))
    numerical, _ = _core.gas_predict([p], [{}], [group], closing="numerical")
    np.testing.assert_array_equal(numerical[0, :3], PAPER.chart([1.5, 2.5, 5.0], closing="numerical"))
    np.testing.assert_allclose(default, numerical, atol=1e-6)


@pytest.mark.parametrize("call", [
    lambda: PAPER.chart([2.0], closing="exact"),
    lambda: PAPER.injected_mass_mg(2.0, closing=""),
    lambda: _core.gas_predict([PAPER.dimensionless()], [{}], [{"pressure_bar": 9.0, "supply_voltage_V": 13.0,
                                                               "temperature_K": 293.0, "pulses_ms": [2.0]}],
                              closing="closed"),
    lambda: _core.gas_chart(np.array([2.0]), 9.0, event_tol=0.1),
])
def test_bad_closing_options_are_value_errors(call):
    with pytest.raises(ValueError) as info:
        call()
    assert "closing" in str(info.value) or "event_tol" in str(info.value)
