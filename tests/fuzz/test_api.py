"""Fuzz: malformed arguments at every public entry point (the model objects' constructors,
``with_params``, runs, charts, sweeps, ``Measurements.from_frame`` / ``load``, ``compare``,
``calibrate_model``, ``diagnose``). Bools, strings, None, NaN, infinity, integers too large for
a float, negative values, empty, 2-D and ragged arrays, the other model's data: each is refused
with a ValueError or a TypeError (a MeasurementError is a ValueError) whose message names the
argument, before anything runs; never another exception, never a Rust panic (PanicException
derives from BaseException, so it fails the test)."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fuzz.strategies import examples, malformed_arrays, malformed_numbers, not_a_model
from jetcore import GasInjector, JetInjector, load
from jetcore.data import Measurements
from jetcore.diagnose import diagnose
from jetcore.fit.calibrate import calibrate_model
from jetcore.fit.compare import compare
from jetcore.models.jet.injector import sweep as jet_sweep

GAS = GasInjector.paper()
JET = JetInjector.default()
GAS_DATA = load("gas_no_effect").subset(pressure_bar=9)
JET_DATA = load("jet_tip_stiffening")

negative = st.sampled_from([-1.0, -1e-300, -1e300, -(2 ** 70)])
bad_number = malformed_numbers
bad_positive = st.one_of(malformed_numbers, negative)
bad_choice = st.sampled_from([None, True, 1, 1.5, b"dopri5", ["dopri5"], "", "bogus", "dopri 5", "none"])
bad_flag = st.sampled_from([None, 1, 0, 1.0, "yes", "True", [], np.array([True, False])])
not_a_mapping = st.sampled_from([0, 1.5, "g3", [("g3", 1.0)], ("g3",), np.zeros(2), True])
bad_key = st.sampled_from([1, 1.5, ("g3",), "no_such_parameter", ""])
bad_trace = st.sampled_from([1, "0,1", ([0.0, 1.0],), ([0.0, 1.0], [1.0, "a"]), ([[0.0]], [1.0]), ([], []),
                             ([0.0, 1.0], [1.0]), ([1.0, 0.0], [1.0, 2.0]), ([0.0, -1.0], [1.0, 2.0]),
                             ([0.0, 1.0], [1.0, 1e300]), ([0.0, float("nan")], [1.0, 2.0])])
bad_frame = st.sampled_from([None, 1, "model,experiment\n", {"model": ["gas_injector"]}, [1, 2], np.zeros((2, 2))])
bad_data = st.sampled_from([None, 1, "gas_no_effect", {}, pd.DataFrame(), JET_DATA])
bad_free = st.sampled_from([1, 1.5, [None], ["no_such_parameter"], ["g3=1"], ["g3=2:1"], ["g3=a:b"], ["g3", "g3"],
                            [], ["g3=nan:1"]])



def optional(bad: st.SearchStrategy) -> st.SearchStrategy:
    """The bad values of an argument whose default is None (None is its ordinary value)."""
    return bad.filter(lambda v: v is not None)


_GAS_NAMES = GAS.parameter_names()
_JET_NAMES = JET.parameter_names()


# (what the message names, the call with the bad value, the bad values). Every call checks its
# arguments before it runs anything, so a case costs well under a millisecond.
CASES = [
    # -- GasInjector ----------------------------------------------------------------------------
    ("plus_set", lambda v: GasInjector.paper(plus_set=v), bad_choice),
    ("supply_voltage_v", lambda v: GasInjector.paper(supply_voltage_v=v), optional(bad_positive)),
    ("params", lambda v: GasInjector(v), optional(not_a_mapping)),
    ("parameter", lambda v: GasInjector({v: 1.0}), bad_key),
    ("{name}", lambda nv: GasInjector({nv[0]: nv[1]}), st.tuples(st.sampled_from(list(GAS.dimensionless())), bad_number)),
    ("form", lambda v: GasInjector(form=v), bad_choice),
    ("effects", lambda v: GasInjector(effects=v), optional(not_a_mapping)),
    ("effect", lambda v: GasInjector(effects={v: 0.1}), bad_key),
    ("{name}", lambda nv: GAS.with_params(**{nv[0]: nv[1]}), st.tuples(st.sampled_from(_GAS_NAMES), bad_number)),
    ("{name}", lambda nv: GasInjector.from_physical(**{nv[0]: nv[1]}),
     st.tuples(st.sampled_from(list(GAS.physical())), bad_number)),
    ("{name}", lambda nv: GasInjector.from_dimensionless(**{nv[0]: nv[1]}),
     st.tuples(st.sampled_from(list(GAS.dimensionless())), bad_number)),
    ("injection_time_ms", lambda v: GAS.simulate(v), bad_positive),
    ("pressure_bar", lambda v: GAS.simulate(2.0, v), bad_positive),
    ("integrator", lambda v: GAS.simulate(2.0, integrator=v), bad_choice),
    ("rtol", lambda v: GAS.simulate(2.0, rtol=v), bad_positive),
    ("atol", lambda v: GAS.simulate(2.0, atol=v), optional(bad_positive)),
    ("dt_ms", lambda v: GAS.simulate(2.0, integrator="euler", dt_ms=v), bad_positive),
    ("sample_times_ms", lambda v: GAS.simulate(2.0, sample_times_ms=v), optional(malformed_arrays)),
    ("closing_horizon_ms", lambda v: GAS.simulate(2.0, closing_horizon_ms=v), bad_positive),
    ("event_samples", lambda v: GAS.simulate(2.0, event_samples=v), optional(bad_positive)),
    ("closing", lambda v: GAS.simulate(2.0, closing=v), bad_choice),
    ("injection_time_ms", lambda v: GAS.injected_mass_mg(v), bad_positive),
    ("model", lambda v: GAS.injected_mass_mg(2.0, model=v), bad_choice),
    ("injection_time_ms", lambda v: GAS.chart(v), malformed_arrays),
    ("pressure_bar", lambda v: GAS.chart([1.0, 2.0], v), bad_positive),
    ("parallel", lambda v: GAS.chart([1.0, 2.0], parallel=v), bad_flag),
    ("injection_time_ms", lambda v: GAS.sweep(v), malformed_arrays),
    ("pressures_bar", lambda v: GAS.sweep([1.0, 2.0], v), malformed_arrays),
    ("param_sets", lambda v: GAS.sweep([1.0, 2.0], param_sets=v),
     st.sampled_from([[], [JET], [None], [1.0]])),
    ("pressure_bar", lambda v: GAS.full_open_rate_mg_per_ms(v), bad_positive),
    ("pressure_bar", lambda v: GAS.is_choked(v), bad_positive),
    ("supply_voltage_v", lambda v: GAS.at_supply_voltage(v), bad_positive),
    ("inductance_ratio", lambda v: GAS.with_derived_plus(v), optional(bad_positive)),
    ("from_dict", lambda v: GasInjector.from_dict(v), st.sampled_from([None, 1, "gas", [1]])),
    # -- JetInjector ----------------------------------------------------------------------------
    ("params", lambda v: JetInjector(v), optional(not_a_mapping)),
    ("parameter", lambda v: JetInjector({v: 1.0}), bad_key),
    ("parameter", lambda v: JET.with_params(**{v: 1.0}), bad_key.filter(lambda k: isinstance(k, str))),
    ("{name}", lambda nv: JET.with_params(**{nv[0]: nv[1]}), st.tuples(st.sampled_from(_JET_NAMES), bad_number)),
    ("{name}", lambda nv: JetInjector(**{nv[0]: nv[1]}), st.tuples(st.sampled_from(_JET_NAMES), bad_number)),
    ("voltage", lambda v: JET.simulate(voltage=v), optional(st.one_of(bad_number, st.sampled_from([2e4, -1e300])))),
    ("duration_ms", lambda v: JET.simulate(duration_ms=v), optional(bad_positive)),
    ("t_end_ms", lambda v: JET.simulate(t_end_ms=v), optional(bad_positive)),
    ("voltage_trace", lambda v: JET.simulate(voltage_trace=v), bad_trace),
    ("friction", lambda v: JET.simulate(friction=v), bad_choice),
    ("integrator", lambda v: JET.simulate(integrator=v), bad_choice),
    ("rtol", lambda v: JET.simulate(rtol=v), bad_positive),
    ("atol", lambda v: JET.simulate(atol=v), optional(bad_positive)),
    ("dt_ms", lambda v: JET.simulate(integrator="rk4", dt_ms=v), bad_positive),
    ("sample_times_ms", lambda v: JET.simulate(sample_times_ms=v), optional(malformed_arrays)),
    ("energy", lambda v: JET.simulate(energy=v), bad_flag),
    ("first_jet_threshold_m_s", lambda v: JET.simulate(first_jet_threshold_m_s=v), bad_positive),
    ("voltage", lambda v: JET.steady_state(v), st.one_of(bad_number, st.sampled_from([-1.0, 2e4, 1e300]))),
    ("voltages", lambda v: JET.sweep_voltage(v), malformed_arrays),
    ("duration_ms", lambda v: jet_sweep([JET], [300.0], duration_ms=v), bad_positive),
    ("parallel", lambda v: jet_sweep([JET], [300.0], parallel=v), bad_flag),
    ("JetInjector", lambda v: jet_sweep(v, [300.0]), st.sampled_from([[], [GAS], [None], [1.0]])),
    ("from_dict", lambda v: JetInjector.from_dict(v), st.sampled_from([None, 1, "jet", [1]])),
    # -- measurement tables and workflows -------------------------------------------------------
    ("frame", lambda v: Measurements.from_frame(v), bad_frame),
    ("path", lambda v: load(v), st.sampled_from([None, 1, 1.5, True, ["a.csv"], b"gas_no_effect"])),
    ("model", lambda v: compare(v, GAS_DATA), not_a_model),
    ("data", lambda v: compare(GAS, v), bad_data),
    ("model", lambda v: calibrate_model(v, GAS_DATA), not_a_model),
    ("data", lambda v: calibrate_model(GAS, v), bad_data),
    ("free", lambda v: calibrate_model(GAS, GAS_DATA, v), optional(bad_free)),
    ("method", lambda v: calibrate_model(GAS, GAS_DATA, method=v), bad_choice),
    ("starts", lambda v: calibrate_model(GAS, GAS_DATA, starts=v), st.one_of(bad_positive, st.just(0))),
    ("max_calls", lambda v: calibrate_model(GAS, GAS_DATA, max_calls=v), st.one_of(bad_positive, st.just(0))),
    ("seed", lambda v: calibrate_model(GAS, GAS_DATA, seed=v), st.one_of(bad_positive, st.just(1.5))),
    ("staged", lambda v: calibrate_model(GAS, GAS_DATA, staged=v), bad_flag),
    ("validation data", lambda v: calibrate_model(GAS, GAS_DATA, validate=v), bad_data.filter(lambda v: v is not None)),
    ("model", lambda v: diagnose(v, JET_DATA), not_a_model),
    ("data", lambda v: diagnose(JET, v), st.sampled_from([None, 1, "jet_tip_stiffening", {}, GAS_DATA])),
]


@pytest.mark.parametrize("name, call, bad", CASES, ids=[f"{k}-{c[0]}" for k, c in enumerate(CASES)])
@settings(max_examples=examples(8))
@given(data=st.data())
def test_malformed_arguments_are_refused_naming_the_argument(name, call, bad, data):
    value = data.draw(bad, label=name)
    try:
        call(value)
    except (ValueError, TypeError) as err:
        msg = str(err).lower()
        expected = (value[0] if name == "{name}" else name).lower()
        assert expected in msg or expected.replace("_", " ") in msg, f"{name}: {msg}"
        assert "\n" not in msg and len(msg) < 600, msg
    else:
        raise AssertionError(f"{name} = {value!r} was accepted")

