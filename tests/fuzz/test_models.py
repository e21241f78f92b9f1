"""Fuzz: both models over random physical parameter sets (every parameter within its plausible
range, each effect off or within its catalogue bounds) and random drives. A run either keeps
its invariants or is refused with a one-line ValueError (a documented check: a cross-parameter
relation, a needle that never comes to rest); it never panics, never returns NaN, and never
fails with another error (an integration failure on allowed inputs is a bug).

Invariants: gas lift in [0, 1], injected mass finite, >= 0 and non-decreasing in time within a
run, the chart finite and >= 0; jet pressure and jet speed >= 0, delivered volume non-decreasing
to the end of the run, every array and summary value finite, and the energy balance closing
(DOPRI5) to 1e-6 of the electrical input.
"""

import numpy as np
from hypothesis import event, example, given, settings
from hypothesis import strategies as st

from fuzz.strategies import effect_params, examples, plausible_params
from jetcore import GasInjector, JetInjector


def refused(err: ValueError) -> None:
    """A documented refusal: one line, counted in the statistics (``--hypothesis-show-statistics``)."""
    msg = str(err)
    assert msg and "\n" not in msg, msg
    event(f"refused: {msg.split(' = ')[0][:40]}")


# The long profile's case of a coil behind 589 ohm of source resistance: RK4 at dt 1e-3 ms, beyond
# the current's stability limit, went to NaN (a RuntimeError); now refused (docs/numerics.md).
STIFF_COIL = {"g1_minus": 0.0, "g2_minus": 1.0, "l1_minus": 0.0, "l2_minus": 0.0, "theta_minus": 0.06392786120670757,
              "g1_plus": 0.0, "g2_plus": 0.0, "l1_plus": 0.0, "l2_plus": 0.0, "theta_plus": 1.0, "zeta": 0.0, "g3": 0.0,
              "g4": 0.0, "g5": 0.0, "xi": 0.0, "i_g": 1.0, "release_i0sq_a2": 0.0, "release_i0sq_per_bar_a2": 0.0,
              "release_c1_over_c2_a": 0.0, "a_fo_m2": 1.670170079024566e-05, "omega_n_rad_s": 315.0, "x_max_m": 0.001,
              "stiffness_n_per_m": 403.4287934927351, "resistance_ohm": 1.0, "supply_voltage_v": 6.0,
              "ambient_pressure_pa": 80000.0, "temperature_k": 250.0, "gas_nu": 1.5, "gas_r_j_per_kg_k": 200.0}


@settings(max_examples=examples(60))
@example(params=STIFF_COIL, effects={"source_resistance_ohm": 589.0}, pulse_ms=2.0, pressure_bar=2.0, integrator="rk4")
@given(params=plausible_params("gas"), effects=effect_params("gas"), pulse_ms=st.floats(0.2, 8.0),
       pressure_bar=st.floats(2.0, 20.0), integrator=st.sampled_from(["dopri5", "rk4"]))
def test_gas_runs_keep_their_invariants(params, effects, pulse_ms, pressure_bar, integrator):
    try:
        model = GasInjector.from_dimensionless(effects=effects, **params)
        run = model.simulate(pulse_ms, pressure_bar, integrator=integrator, dt_ms=1e-3,
                             sample_times_ms=np.linspace(0.0, pulse_ms + 5.0, 41))
        chart = model.chart([0.5 * pulse_ms, pulse_ms, 2.0 * pulse_ms], pressure_bar, integrator=integrator, dt_ms=1e-3)
    except ValueError as err:
        refused(err)
        return
    event("ran")
    for lift, mass in ((run.lift, run.mass_mg), (run.samples["lift"], run.samples["mass_mg"])):  # steps, samples
        assert np.all(np.isfinite(lift)) and np.all(np.isfinite(mass))
        assert lift.min() >= 0.0 and lift.max() <= 1.0, (lift.min(), lift.max())
        assert mass.min() >= 0.0 and np.all(np.diff(mass) >= 0.0), np.diff(mass).min()
    assert np.isfinite(run.injected_mass_mg) and run.injected_mass_mg >= 0.0
    assert np.all(np.isfinite(chart)) and np.all(chart >= 0.0), chart


@settings(max_examples=examples(40))
@example(params={"g2_minus": 11.8155, "g3": 2.2364, "g4": 1.1709, "i_g": 0.646, "omega_n_rad_s": 1104.5075,
                 "ambient_pressure_pa": 69168.6209}, xi=0.969, effects={}, pulse_ms=2.85, pressure_bar=12.5)  # issue 12
@given(params=plausible_params("gas"), xi=st.floats(0.8, 0.999), effects=effect_params("gas"),
       pulse_ms=st.floats(0.2, 8.0), pressure_bar=st.floats(2.0, 20.0))
def test_gas_high_restitution_cascades_end_at_rest(params, xi, effects, pulse_ms, pressure_bar):
    """Issue 12 item 3: a bounce cascade at any restitution below 1 ends at its accumulation point
    (docs/numerics.md, "The end of a bounce cascade") with every integrator and both closing
    paths: never a RuntimeError (the Zeno guard), the needle at rest on the seat at the end, the
    mass finite and non-decreasing. (A seat restitution xi + xi_seat_delta outside [0, 1) is
    refused by the model; such a draw keeps xi alone.)"""
    if not 0.0 <= xi + effects.get("xi_seat_delta", 0.0) < 1.0:
        effects = {k: v for k, v in effects.items() if k != "xi_seat_delta"}
    try:
        model = GasInjector.from_dimensionless(effects=effects, **{**params, "xi": xi})
        runs = [model.simulate(pulse_ms, pressure_bar, integrator=integrator, closing=closing)
                for integrator in ("euler", "rk4", "dopri5", "rodas") for closing in ("analytic", "numerical")]
    except ValueError as err:
        refused(err)
        return
    event("ran")
    for run in runs:
        # The run ends where the needle is closed for good: at rest on the seat (whatever event
        # that was: the rest itself, the pulse end, a branch switch, the lagged force's peak).
        assert run.lift[-1] == 0.0, run.events["label"][-5:]
        assert np.all(np.isfinite(run.mass_mg)) and run.mass_mg.min() >= 0.0
        # Non-decreasing up to rounding: RODAS's linear solves round the increments of the mass
        # over the cascade's micro-bounces (lift ~1e-13) to a few ulp either way (measured: -2 ulp
        # for issue 12's set; -2.5e-11 of the mass on a needle that barely opens, rail_compliance
        # = 1, in the long run); the explicit methods and the closed form add non-negative terms.
        # Allowed: 4 ulp, or 1e-10 of the mass (two orders below the runs' rtol 1e-8).
        allowed = max(4.0 * np.spacing(run.mass_mg.max()), 1e-10 * run.mass_mg.max())
        assert np.all(np.diff(run.mass_mg) >= -allowed), (np.diff(run.mass_mg).min(), allowed)
        assert np.isfinite(run.injected_mass_mg) and run.injected_mass_mg == run.mass_mg[-1]


@settings(max_examples=examples(30))
@given(params=plausible_params("jet"), effects=effect_params("jet"), voltage=st.floats(0.0, 400.0),
       duration_ms=st.floats(0.5, 25.0), tail_ms=st.floats(0.0, 20.0),
       friction=st.sampled_from(["regularized", "regularized-full", "stick-slip"]))
def test_jet_shots_keep_their_invariants(params, effects, voltage, duration_ms, tail_ms, friction):
    try:
        model = JetInjector({**params, **effects})
        shot = model.simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=duration_ms + tail_ms + 0.1,
                              friction=friction, rtol=1e-8, energy=True)
    except ValueError as err:
        refused(err)
        return
    event("ran")
    for name, a in shot.arrays().items():
        assert np.all(np.isfinite(a)), name
    assert np.all(shot.pressure_MPa >= 0.0) and np.all(shot.jet_speed_m_s >= 0.0)
    volume = shot.delivered_volume_uL
    assert np.all(np.diff(volume) >= 0.0), np.diff(volume).min()
    summary = shot.summary()
    assert summary["delivered_volume_uL"] == volume[-1]
    assert all(v is None or np.isfinite(v) for v in summary.values()), summary
    e = shot.energy
    assert abs(e["residual_J"]) <= 1e-6 * max(e["electrical_input_J"], 1e-9) + 1e-12, e


#: The creep reduction's agreement with the full band (docs/numerics.md, "Stiffness"): positions
#: differ by (1-3) v_e m_p / c, at most ~9e-4 mm (3 v_e x 6e-6 s at the largest plausible
#: v_e = 0.05 m/s; measured at most 3.1e-4 mm over 48 sets); 1e-3 mm is 20 times below the
#: 0.02 mm bench noise.
CREEP_POSITION_TOL_MM = 1e-3


@settings(max_examples=examples(20))
@given(params=plausible_params("jet"), voltage=st.floats(50.0, 400.0), duration_ms=st.floats(1.0, 25.0))
def test_jet_creep_reduction_agrees_with_the_full_band(params, voltage, duration_ms):
    """Over random plausible sets: friction='regularized' (the creeping piston on its slow
    manifold) against 'regularized-full' (eq. 5's band integrated), both at rtol 1e-10: no NaN,
    positions within CREEP_POSITION_TOL_MM. Where a growing Stribeck oscillation makes the
    trajectory itself sensitive (docs/numerics.md: the full band moves by 2e-3 mm from rtol 1e-11
    to 1e-10 there), the bound is the full band's own change from rtol 1e-10 to 1e-9."""
    try:
        model = JetInjector(params)
        t_end = duration_ms + 5.0
        t = np.linspace(0.0, t_end, 301)
        run = {fr: model.simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=t_end, friction=fr,
                                  rtol=1e-10, atol=1e-10, sample_times_ms=t)
               for fr in ("regularized", "regularized-full")}
    except ValueError as err:
        refused(err)
        return
    red, full = run["regularized"], run["regularized-full"]
    creeps = any(label.startswith("creep") for _, label in
                 model.simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=t_end).events)
    event("creeps" if creeps else "never creeps")
    for name, a in red.arrays().items():
        assert not np.any(np.isnan(a)) or red.stopped_early, name
    assert red.stopped_early == full.stopped_early
    live = ~np.isnan(full.tip_position_mm)
    diff = max(np.max(np.abs(red.tip_position_mm - full.tip_position_mm)[live]),
               np.max(np.abs(red.coil_position_mm - full.coil_position_mm)[live]))
    if diff > CREEP_POSITION_TOL_MM:
        coarse = model.simulate(voltage=voltage, duration_ms=duration_ms, t_end_ms=t_end, friction="regularized-full",
                                rtol=1e-9, atol=1e-9, sample_times_ms=t)
        own = max(np.max(np.abs(coarse.tip_position_mm - full.tip_position_mm)[live]),
                  np.max(np.abs(coarse.coil_position_mm - full.coil_position_mm)[live]))
        event("sensitive trajectory")
        assert diff <= own, (diff, own)
