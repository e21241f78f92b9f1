"""The integrators and the exact event layer through Python (issue 2): exact solutions, physical
invariants over random bodies (hypothesis), and bad input."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from jetcore.models.oscillator import bouncing_ball, bouncing_ball_exact, simulate_oscillator

G = 9.81


@pytest.mark.parametrize("integrator,dt,tol", [("dopri5", None, 1e-8), ("rodas", None, 1e-8), ("rk4", 1e-3, 1e-6),
                                               ("euler", 1e-5, 2e-2)])
def test_bouncing_ball_impact_times_match_the_exact_ones(integrator, dt, tol):
    kw = {"integrator": integrator, "rtol": 1e-10, "atol": 1e-12}
    if dt:
        kw["dt"] = dt
    run = bouncing_ball(10.0, 0.8, **kw)
    exact = bouncing_ball_exact(10.0, 0.8, G, 10)
    got = run.times_of("impact_lower")[:10]
    np.testing.assert_allclose(got, exact["impact_times"], atol=tol)
    # twice the rest time and no fall-through
    assert run.x.min() >= -1e-12
    assert run.final_mode == "Resting(Lower)"


def test_apex_heights_follow_e_to_the_2k():
    run = bouncing_ball(10.0, 0.7, rtol=1e-11, atol=1e-13)
    v_after = np.array([e.v_after for e in run.events if e.kind == "impact_lower"])[:8]
    np.testing.assert_allclose(v_after**2 / (2 * G), bouncing_ball_exact(10.0, 0.7, G, 8)["apex_heights"], rtol=1e-7)


def test_harmonic_oscillator_dense_samples_are_exact():
    ts = np.linspace(0.0, 20.0, 57)
    run = simulate_oscillator(x0=1.0, v0=0.0, t_end=20.0, stiffness=4.0, rtol=1e-11, atol=1e-13, sample_times=ts)
    np.testing.assert_allclose(run.sample_x, np.cos(2.0 * ts), atol=1e-8)
    np.testing.assert_allclose(run.sample_v, -2.0 * np.sin(2.0 * ts), atol=1e-8)


def _global_error(integrator, dt):
    run = simulate_oscillator(x0=1.0, v0=0.0, t_end=5.0, stiffness=1.0, integrator=integrator, dt=dt)
    return math.hypot(run.x[-1] - math.cos(5.0), run.v[-1] + math.sin(5.0))


@pytest.mark.parametrize("integrator,dt,order", [("euler", 1e-3, 1.0), ("rk4", 0.05, 4.0)])
def test_convergence_orders(integrator, dt, order):
    p = math.log2(_global_error(integrator, dt) / _global_error(integrator, dt / 2))
    assert abs(p - order) < 0.1, p


@pytest.mark.parametrize("integrator", ["dopri5", "rodas"])
def test_adaptive_global_error_falls_with_tolerance(integrator):
    errs = []
    for rtol in (1e-5, 1e-7, 1e-9, 1e-11):
        run = simulate_oscillator(x0=1.0, v0=0.0, t_end=10.0, stiffness=1.0, rtol=rtol, atol=rtol * 1e-3,
                                  integrator=integrator)
        errs.append(abs(run.x[-1] - math.cos(10.0)))
    assert all(b < a / 10 for a, b in zip(errs, errs[1:])), errs


@pytest.mark.parametrize("integrator", ["dopri5", "rodas"])
def test_coulomb_block_stops_at_the_analytic_time_and_stays_stuck(integrator):
    mu_g, v0 = 1.5, 3.0
    run = simulate_oscillator(x0=0.0, v0=v0, t_end=10.0, friction=mu_g, rtol=1e-10, atol=1e-12, integrator=integrator)
    assert [e.kind for e in run.events] == ["stick"]
    assert run.events[0].t == pytest.approx(v0 / mu_g, abs=1e-9)
    assert run.x[-1] == pytest.approx(v0**2 / (2 * mu_g), abs=1e-9)
    assert run.final_mode == "Stuck"


bodies = st.fixed_dictionaries({
    "h0": st.floats(0.01, 20.0),
    "e": st.floats(0.0, 0.95),
    "friction": st.floats(0.0, 3.0),
    "stiffness": st.floats(0.0, 50.0),
    "upper": st.floats(0.5, 30.0),
    "integrator": st.sampled_from(["dopri5", "rodas", "rk4", "euler"]),
})


@settings(max_examples=60, deadline=None)
@given(bodies)
def test_random_bodies_between_two_stops_keep_the_invariants(b):
    """Energy never grows across an impact, the body stays within its stops, the run ends."""
    upper = max(b["upper"], b["h0"] + 0.1)
    x0 = min(b["h0"], upper)
    m, k, f = 1.0, b["stiffness"], -G
    run = simulate_oscillator(x0=x0, v0=0.0, t_end=6.0, mass=m, stiffness=k, force=f, friction=b["friction"],
                              lower=0.0, upper=upper, e_lower=b["e"], e_upper=b["e"], rest_speed=1e-7,
                              integrator=b["integrator"], dt=2e-4, rtol=1e-8, atol=1e-10)

    def energy(x, v):
        return 0.5 * m * v * v + 0.5 * k * x * x - f * x

    for ev in run.events:
        assert energy(ev.x_after, ev.v_after) <= energy(ev.x_before, ev.v_before) + 1e-9, ev
    slack = 1e-9 if b["integrator"] in ("dopri5", "rodas") else 1e-3
    assert run.x.min() >= -slack and run.x.max() <= upper + slack
    assert run.t[-1] == pytest.approx(6.0)


@pytest.mark.parametrize("kw,match", [
    ({"e_lower": 1.5, "lower": 0.0}, "restitution"),
    ({"e_lower": -0.1, "lower": 0.0}, "restitution"),
    ({"integrator": "rk45x"}, "unknown integrator"),
    ({"integrator": "euler", "dt": -1e-3}, "dt"),
    ({"integrator": "rk4", "dt": 0.0}, "dt"),
    ({"rtol": -1e-6}, "rtol"),
    ({"atol": float("nan")}, "atol"),
    ({"x0": float("nan")}, "x0"),
    ({"t_end": float("nan")}, "t_end"),
    ({"mass": -1.0}, "mass"),
    ({"lower": 2.0}, "x0"),
])
def test_bad_input_raises_a_clear_value_error(kw, match):
    args = {"x0": 1.0, "v0": 0.0, "t_end": 1.0, "force": -G}
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        simulate_oscillator(**args)


def test_bad_sample_times_shape_and_order():
    with pytest.raises(ValueError, match="1-D"):
        simulate_oscillator(x0=1.0, v0=0.0, t_end=1.0, sample_times=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="increasing"):
        simulate_oscillator(x0=1.0, v0=0.0, t_end=1.0, sample_times=[0.5, 0.2])
    with pytest.raises(TypeError):
        simulate_oscillator(x0="one", v0=0.0, t_end=1.0)
