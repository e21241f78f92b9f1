"""Measurement tables (docs/measurements.md): loading, validation errors, round trip."""

import csv
import math
import pickle

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzz.strategies import TRACE_TIME, within
from jetcore.data import DefaultConditionWarning, MeasurementError, Measurements, load
from jetcore.data import schema

QUANTITIES = {m: schema.quantities(m) for m in schema.models()}
CONDITIONS = {m: schema.conditions(m) for m in schema.models()}

SPEC_EXAMPLE = """\
model,experiment,pressure_bar,injection_time_ms,quantity,time_ms,value,std
gas_injector,e001,9,1.00,injected_mass,,1.92,0.06
gas_injector,e002,9,1.05,injected_mass,,2.10,0.05
gas_injector,e002,9,1.05,current,0.000,0.000,
gas_injector,e002,9,1.05,current,0.005,0.012,
"""

GAS_HEADER = "model,experiment,pressure_bar,injection_time_ms,quantity,time_ms,value,std"
GAS_OK_1 = "gas_injector,e001,9,1.00,injected_mass,,1.92,0.06"
GAS_OK_2 = "gas_injector,e002,9,1.05,current,0.000,0.000,"
GAS_OK_3 = "gas_injector,e002,9,1.05,current,0.005,0.012,"

JET_HEADER = "model,experiment,step_voltage_V,step_duration_ms,quantity,time_ms,value,std"


def write(tmp_path, text, name="data.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def load_text(tmp_path, text):
    return load(write(tmp_path, text))


# ---------------------------------------------------------------------------------------------
# The documented example and the accessors


def test_spec_example_loads(tmp_path):
    m = load_text(tmp_path, SPEC_EXAMPLE)
    assert m.model == "gas_injector"
    assert m.experiments() == ["e001", "e002"]
    assert m.quantities() == ["injected_mass", "current"]
    assert len(m) == 4
    masses = m.scalars("injected_mass")
    assert list(masses["experiment"]) == ["e001", "e002"]
    assert list(masses["value"]) == [1.92, 2.10]
    assert list(masses["std"]) == [0.06, 0.05]
    assert masses["time_ms"].isna().all()
    traces = m.traces("current")
    assert list(traces) == ["e002"]
    np.testing.assert_array_equal(traces["e002"].time_ms, [0.0, 0.005])
    np.testing.assert_array_equal(traces["e002"].value, [0.0, 0.012])
    assert np.isnan(traces["e002"].std).all()


def test_conditions_apply_spec_defaults(tmp_path):
    m = load_text(tmp_path, SPEC_EXAMPLE)
    assert m.conditions("e002") == {
        "pressure_bar": 9.0,
        "injection_time_ms": 1.05,
        "supply_voltage_V": 13.0,
        "temperature_K": 293.0,
    }
    with pytest.raises(KeyError, match="e999"):
        m.conditions("e999")


def test_conditions_given_override_defaults_and_empty_cell_means_default(tmp_path):
    text = (
        "model,experiment,pressure_bar,injection_time_ms,supply_voltage_V,temperature_K,"
        "quantity,value\n"
        "gas_injector,a,3,2,12.5,,injected_mass,1\n"
        "gas_injector,b,3,2,,310,injected_mass,1\n"
    )
    m = load_text(tmp_path, text)
    assert m.conditions("a")["supply_voltage_V"] == 12.5
    assert m.conditions("a")["temperature_K"] == 293.0
    assert m.conditions("b")["supply_voltage_V"] == 13.0
    assert m.conditions("b")["temperature_K"] == 310.0


def test_frame_has_canonical_columns_and_keeps_user_columns(tmp_path):
    text = (
        "x_note,quantity,value,experiment,model,injection_time_ms,pressure_bar,x_operator\n"
        "first run,injected_mass,1.5,e1,gas_injector,2,9,ann\n"
    )
    m = load_text(tmp_path, text)
    assert list(m.frame.columns) == [
        "model", "experiment", "pressure_bar", "injection_time_ms", "quantity", "time_ms",
        "value", "std", "x_note", "x_operator",
    ]
    assert m.frame["x_note"].tolist() == ["first run"]
    assert m.frame["x_operator"].tolist() == ["ann"]
    out = tmp_path / "out.csv"
    m.write_csv(out)
    again = load(out)
    pd.testing.assert_frame_equal(again.frame, m.frame)


def test_frame_is_a_copy(tmp_path):
    m = load_text(tmp_path, SPEC_EXAMPLE)
    frame = m.frame
    frame.loc[0, "value"] = 1e9
    assert m.frame.loc[0, "value"] == 1.92


def test_scalars_and_traces_check_the_quantity(tmp_path):
    m = load_text(tmp_path, SPEC_EXAMPLE)
    with pytest.raises(ValueError, match="is a trace"):
        m.scalars("current")
    with pytest.raises(ValueError, match="is a scalar"):
        m.traces("injected_mass")
    with pytest.raises(ValueError, match="not a gas_injector quantity"):
        m.traces("jet_speed")
    assert m.traces("needle_lift") == {}


def test_traces_keep_file_order_when_experiments_interleave(tmp_path):
    text = "\n".join([
        GAS_HEADER,
        "gas_injector,a,9,2,current,0,0,",
        "gas_injector,b,9,3,current,0,5,0.1",
        "gas_injector,a,9,2,current,1,1,",
        "gas_injector,b,9,3,current,2,6,0.1",
        "gas_injector,a,9,2,needle_lift,0,0,",
        "gas_injector,a,9,2,current,3,2,",
    ]) + "\n"
    m = load_text(tmp_path, text)
    traces = m.traces("current")
    assert list(traces) == ["a", "b"]
    np.testing.assert_array_equal(traces["a"].time_ms, [0, 1, 3])
    np.testing.assert_array_equal(traces["a"].value, [0, 1, 2])
    np.testing.assert_array_equal(traces["b"].std, [0.1, 0.1])


def test_subset_by_condition_and_predicate(tmp_path):
    text = "\n".join([
        GAS_HEADER,
        "gas_injector,a,9,2,injected_mass,,1,",
        "gas_injector,b,3,2,injected_mass,,2,",
        "gas_injector,c,9,5,injected_mass,,3,",
        "gas_injector,c,9,5,current,0,0,",
    ]) + "\n"
    m = load_text(tmp_path, text)
    nine = m.subset(pressure_bar=9)
    assert nine.experiments() == ["a", "c"]
    assert len(nine) == 3  # whole experiments are kept
    long_pulses = m.subset(lambda c: c["injection_time_ms"] >= 4)
    assert long_pulses.experiments() == ["c"]
    assert m.subset(experiments=["b"]).experiments() == ["b"]
    assert m.subset(pressure_bar=9, injection_time_ms=2).experiments() == ["a"]
    assert m.subset(supply_voltage_V=13).experiments() == ["a", "b", "c"]  # default applies
    with pytest.raises(ValueError, match="no experiment"):
        m.subset(pressure_bar=90)
    with pytest.raises(ValueError, match="not a gas_injector condition"):
        m.subset(pressure=9)


def test_repr_is_a_short_summary(tmp_path):
    m = load_text(tmp_path, SPEC_EXAMPLE)
    text = repr(m)
    assert "\n" not in text
    assert "gas_injector" in text and "2 experiments" in text and "4 rows" in text
    assert "injected_mass x2" in text and "current 1 trace" in text


def test_jet_table_voltage_trace_and_step_conditions(tmp_path):
    text = "\n".join([
        JET_HEADER,
        "jet_injector,step,40,5,jet_speed,0,0,",
        "jet_injector,step,40,5,jet_speed,1,50,2",
        "jet_injector,traced,,,voltage,0,0,",
        "jet_injector,traced,,,voltage,0.5,80,",
        "jet_injector,traced,,,coil_position,0,0,",
    ]) + "\n"
    m = load_text(tmp_path, text)
    assert m.model == "jet_injector"
    assert m.conditions("step") == {"step_voltage_V": 40.0, "step_duration_ms": 5.0}
    assert m.conditions("traced") == {}  # the trace is the input
    assert m.voltage_trace("step") is None
    voltage = m.voltage_trace("traced")
    np.testing.assert_array_equal(voltage.time_ms, [0, 0.5])
    np.testing.assert_array_equal(voltage.value, [0, 80])
    assert m.subset(step_voltage_V=40).experiments() == ["step"]
    gas = load_text(tmp_path, SPEC_EXAMPLE)
    with pytest.raises(ValueError, match="jet_injector"):
        gas.voltage_trace("e001")


def test_whitespace_bom_crlf_and_blank_lines_are_tolerated(tmp_path):
    text = "\ufeff" + SPEC_EXAMPLE.replace(",", " , ").replace("\n", "\r\n") + "\r\n\r\n"
    path = tmp_path / "data.csv"
    path.write_bytes(text.encode("utf-8"))
    m = load(path)
    pd.testing.assert_frame_equal(m.frame, load_text(tmp_path, SPEC_EXAMPLE).frame)


def test_from_frame_validates_like_a_file(tmp_path):
    good = load_text(tmp_path, SPEC_EXAMPLE).frame
    again = Measurements.from_frame(good)
    pd.testing.assert_frame_equal(again.frame, good)
    bad = good.copy()
    bad.loc[2, "std"] = -1.0
    with pytest.raises(MeasurementError) as err:
        Measurements.from_frame(bad)
    assert str(err.value).startswith("<frame>:4: column std: ")  # row position 2 -> line 4
    bad = good.copy()
    bad.loc[1, "value"] = np.inf
    with pytest.raises(MeasurementError, match=r"^<frame>:3: column value: .*infinity"):
        Measurements.from_frame(bad)
    with pytest.raises(TypeError):
        Measurements.from_frame([{"model": "gas_injector"}])


def test_from_frame_accepts_numeric_and_text_columns():
    frame = pd.DataFrame({
        "model": ["gas_injector"] * 2,
        "experiment": ["a", "a"],
        "pressure_bar": [9, 9],  # int dtype
        "injection_time_ms": ["1.5", "1.5"],  # text
        "quantity": ["current", "current"],
        "time_ms": [0.0, 0.1],
        "value": [0.0, 1 / 3],
        "std": [None, 0.1],
        "x_extra": [1.25, None],
    })
    m = Measurements.from_frame(frame)
    assert m.conditions("a")["injection_time_ms"] == 1.5
    assert m.traces("current")["a"].value[1] == 1 / 3
    assert math.isnan(m.traces("current")["a"].std[0])
    assert m.frame["x_extra"].iloc[0] == 1.25


def test_error_is_a_value_error_with_parts_and_pickles(tmp_path):
    path = write(tmp_path, GAS_HEADER + "\ngas_injector,e1,9,1,injected_mass,,abc,\n")
    with pytest.raises(ValueError) as err:
        load(path)
    e = err.value
    assert isinstance(e, MeasurementError)
    assert (e.source, e.line, e.column) == (str(path), 2, "value")
    again = pickle.loads(pickle.dumps(e))
    assert str(again) == str(e)


# ---------------------------------------------------------------------------------------------
# Malformed files: each names file, line and column

MALFORMED = [
    # (id, text, line, column, words in the problem)
    ("empty file", "", 1, "model", "empty file"),
    ("blank lines only", "\n\n", 1, "model", "empty file"),
    ("header only", GAS_HEADER + "\n", 2, "model", "no data rows"),
    ("missing value column",
     "model,experiment,pressure_bar,injection_time_ms,quantity\n"
     "gas_injector,e1,9,1,injected_mass\n", 1, "value", "missing required column"),
    ("missing model column",
     "experiment,quantity,value\ne1,injected_mass,1\n", 1, "model", "missing required column"),
    ("missing pressure for gas",
     "model,experiment,injection_time_ms,quantity,value\n"
     "gas_injector,e1,1,injected_mass,2\n", 1, "pressure_bar", "missing required column"),
    ("duplicate header", GAS_HEADER + ",value\n" + GAS_OK_1 + ",1\n", 1, "value", "twice"),
    ("empty header name", GAS_HEADER + ",\n" + GAS_OK_1 + ",x\n", 1, "#9", "empty column name"),
    ("unknown model", GAS_HEADER + "\n" + GAS_OK_1 + "\n"
     + "gas_injectr,e2,9,1,injected_mass,,1,\n", 3, "model", "unknown model"),
    ("mixed models", GAS_HEADER + "\n" + GAS_OK_1 + "\n"
     + "jet_injector,e2,9,1,injected_mass,,1,\n", 3, "model", "one file holds one model"),
    ("unknown quantity", GAS_HEADER + "\n" + GAS_OK_1 + "\n"
     + "gas_injector,e2,9,1,mass,,1,\n", 3, "quantity", "not a gas_injector quantity"),
    ("quantity of the other model", GAS_HEADER + "\n"
     + "gas_injector,e2,9,1,jet_speed,0,1,\n", 2, "quantity", "belongs to jet_injector"),
    ("non-numeric value", GAS_HEADER + "\n" + GAS_OK_1 + "\n" + GAS_OK_2 + "\n"
     + "gas_injector,e002,9,1.05,current,0.005,1.2.3,\n", 4, "value", "not a number"),
    ("empty value", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,,,0.1\n",
     2, "value", "empty"),
    ("nan value", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,,NaN,\n",
     2, "value", "NaN and infinity"),
    ("inf value", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,,-inf,\n",
     2, "value", "NaN and infinity"),
    ("overflowing value", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,,1e999,\n",
     2, "value", "overflows"),
    ("underscore number", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,,1_000,\n",
     2, "value", "not a number"),
    ("non-numeric std", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,,1,n/a\n",
     2, "std", "not a number"),
    ("negative std", GAS_HEADER + "\n" + GAS_OK_1 + "\n"
     + "gas_injector,e2,9,1,injected_mass,,1,-0.1\n", 3, "std", "negative"),
    ("zero std", GAS_HEADER + "\n" + GAS_OK_1 + "\n"
     + "gas_injector,e2,9,1,injected_mass,,1,0\n", 3, "std", "must be > 0"),
    ("nan std", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,,1,nan\n",
     2, "std", "NaN"),
    ("non-numeric time", GAS_HEADER + "\n" + "gas_injector,e1,9,1,current,0.1s,1,\n",
     2, "time_ms", "not a number"),
    ("non-numeric condition", GAS_HEADER + "\n" + "gas_injector,e1,9 bar,1,injected_mass,,1,\n",
     2, "pressure_bar", "not a number"),
    ("empty required condition", GAS_HEADER + "\n" + "gas_injector,e1,9,,injected_mass,,1,\n",
     2, "injection_time_ms", "empty"),
    ("non-positive pressure", GAS_HEADER + "\n" + "gas_injector,e1,-1,1,injected_mass,,1,\n",
     2, "pressure_bar", "pressure_bar = -1 bar of experiment e1 is outside the allowed range (0, 1000] bar"),
    ("huge pressure", GAS_HEADER + "\n" + "gas_injector,e1,1e300,1,injected_mass,,1,\n",
     2, "pressure_bar", "pressure_bar = 1e+300 bar of experiment e1 is outside the allowed range"),
    ("pulse too long", GAS_HEADER + "\n" + "gas_injector,e1,9,1e6,injected_mass,,1,\n",
     2, "injection_time_ms", "injection_time_ms = 1e+06 ms of experiment e1 is outside the allowed range (0, 10000] ms"),
    ("negative trace time", GAS_HEADER + "\n" + "gas_injector,e1,9,1,current,-1,1,\n",
     2, "time_ms", "time_ms = -1 ms of experiment e1 is outside the allowed range [0, 10000] ms"),
    ("supply voltage too low", "model,experiment,pressure_bar,injection_time_ms,supply_voltage_V,quantity,value\n"
     "gas_injector,e1,9,1,1e-9,injected_mass,1\n", 2, "supply_voltage_V", "supply_voltage_V = 1e-09 V"),
    ("temperature too high", "model,experiment,pressure_bar,injection_time_ms,temperature_K,quantity,value\n"
     "gas_injector,e1,9,1,1e9,injected_mass,1\n", 2, "temperature_K", "allowed range [1, 5000] K"),
    ("jet step voltage", JET_HEADER + "\n" + "jet_injector,t1,1e300,25,coil_position,1,0.1,\n",
     2, "step_voltage_V", "step_voltage_V = 1e+300 V of experiment t1 is outside the allowed range [-10000, 10000] V"),
    ("jet voltage trace", "model,experiment,quantity,time_ms,value\njet_injector,t1,voltage,0,2e4\n",
     2, "value", "value = 20000 V of the voltage trace of experiment t1 is outside the allowed range"),
    ("non-numeric optional condition",
     "model,experiment,pressure_bar,injection_time_ms,temperature_K,quantity,value\n"
     "gas_injector,e1,9,1,warm,injected_mass,1\n", 2, "temperature_K", "not a number"),
    ("trace without time", GAS_HEADER + "\n" + GAS_OK_2 + "\n"
     + "gas_injector,e002,9,1.05,current,,0.012,\n", 3, "time_ms", "needs time_ms"),
    ("trace without a time column",
     "model,experiment,pressure_bar,injection_time_ms,quantity,value\n"
     "gas_injector,e1,9,1,injected_mass,1\n"
     "gas_injector,e1,9,1,needle_lift,0\n", 3, "time_ms", "needs a time_ms column"),
    ("scalar with time", GAS_HEADER + "\n" + "gas_injector,e1,9,1,injected_mass,0.5,1,\n",
     2, "time_ms", "must leave time_ms empty"),
    ("times going back", GAS_HEADER + "\n" + GAS_OK_1 + "\n" + GAS_OK_2 + "\n" + GAS_OK_3 + "\n"
     + "gas_injector,e002,9,1.05,current,0.004,0.02,\n", 5, "time_ms", "must increase"),
    ("duplicate time", GAS_HEADER + "\n" + GAS_OK_2 + "\n" + GAS_OK_3 + "\n"
     + "gas_injector,e002,9,1.05,current,0.005,0.02,\n", 4, "time_ms", "duplicate sample"),
    ("duplicate scalar", GAS_HEADER + "\n" + GAS_OK_1 + "\n" + GAS_OK_2 + "\n"
     + "gas_injector,e001,9,1.00,injected_mass,,1.95,\n", 4, "quantity", "already given on line 2"),
    ("conditions differ in one experiment", GAS_HEADER + "\n" + GAS_OK_2 + "\n"
     + "gas_injector,e002,9,1.10,current,0.005,0.012,\n", 3, "injection_time_ms",
     "differs from '1.05' on line 2"),
    ("optional condition given on some rows only",
     "model,experiment,pressure_bar,injection_time_ms,supply_voltage_V,quantity,time_ms,value\n"
     "gas_injector,e1,9,1,12,current,0,0\n"
     "gas_injector,e1,9,1,,current,1,0\n", 3, "supply_voltage_V", "differs"),
    ("empty experiment id", GAS_HEADER + "\n" + "gas_injector,,9,1,injected_mass,,1,\n",
     2, "experiment", "empty"),
    ("too few cells", GAS_HEADER + "\n" + GAS_OK_1 + "\n" + "gas_injector,e2,9,1,injected_mass\n",
     3, "time_ms", "cell missing"),
    ("too many cells", GAS_HEADER + "\n" + GAS_OK_1 + ",extra\n", 2, "#9 (beyond the header)",
     "9 cells"),
    ("bad quoting", GAS_HEADER + "\n" + 'gas_injector,"e1"x,9,1,injected_mass,,1,\n',
     2, "experiment", "quoting"),
    ("unterminated quote", GAS_HEADER + "\n" + GAS_OK_1 + "\n" + 'gas_injector,e2,9,1,"mass,,1,\n',
     3, "quantity", "quoting"),
    ("jet experiment without input", JET_HEADER + "\n"
     + "jet_injector,j1,40,5,jet_speed,0,0,\n" + "jet_injector,j2,,,jet_speed,0,0,\n",
     3, "step_voltage_V", "has no voltage trace"),
    ("jet experiment without step duration", JET_HEADER + "\n"
     + "jet_injector,j1,40,,jet_speed,0,0,\n", 2, "step_duration_ms", "step_duration_ms is empty"),
    ("blank lines count for the line number", GAS_HEADER + "\n\n" + GAS_OK_1 + "\n\n"
     + "gas_injector,e2,9,1,injected_mass,,x,\n", 5, "value", "not a number"),
    ("the earliest of several problems", GAS_HEADER + "\n" + GAS_OK_1 + "\n"
     + "gas_injector,e2,9,1,injected_mass,,1,-1\n" + "gas_injector,e3,9,1,injected_mass,,x,\n",
     3, "std", "negative"),
]


@pytest.mark.parametrize("text,line,column,words", [c[1:] for c in MALFORMED],
                         ids=[c[0] for c in MALFORMED])
def test_malformed_file_names_file_line_and_column(tmp_path, text, line, column, words):
    path = write(tmp_path, text)
    with pytest.raises(MeasurementError) as err:
        load(path)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"{path}:{line}: column {column}: "), message
    assert words.lower() in message.lower(), message


def test_not_utf8_names_the_line(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes((GAS_HEADER + "\n" + GAS_OK_1 + "\ngas_injector,e\xe9,9,1,injected_mass,,1,\n")
                     .encode("latin-1"))
    with pytest.raises(MeasurementError, match=r":3: column experiment: not UTF-8"):
        load(path)


@pytest.mark.parametrize("column,suggestion", [("temperature_K_x", "temperature_K"), ("presure_bar", "pressure_bar"),
                                               ("operator", None)])
def test_an_unknown_column_is_an_error_that_suggests_the_nearest_name(tmp_path, column, suggestion):
    with pytest.raises(MeasurementError) as info:
        load_text(tmp_path, GAS_HEADER + f",{column}\n" + GAS_OK_1 + ",1\n")
    msg = str(info.value)
    assert msg.count("\n") == 0 and f"column {column}: unknown column" in msg and "x_" in msg
    if suggestion:
        assert f"did you mean {suggestion!r}" in msg


def test_a_header_cell_with_control_characters_is_one_printable_line(tmp_path):
    with pytest.raises(MeasurementError) as info:
        load_text(tmp_path, GAS_HEADER + ',"bad\rname"\n' + GAS_OK_1 + ",1\n")
    assert "\r" not in str(info.value) and "\n" not in str(info.value) and "bad\\rname" in str(info.value)


def test_a_missing_default_condition_is_announced(tmp_path):
    with pytest.warns(DefaultConditionWarning, match="supply_voltage_V.*13 V"):
        load_text(tmp_path, GAS_HEADER + "\n" + GAS_OK_1 + "\n")


def test_multiline_quoted_extra_cell_keeps_line_numbers(tmp_path):
    text = (GAS_HEADER + ",x_note\n" + GAS_OK_1 + ',"two\nlines"\n'
            + "gas_injector,e2,9,1,injected_mass,,oops,,\n")
    with pytest.raises(MeasurementError, match=r":4: column value: "):
        load_text(tmp_path, text)
    m = load_text(tmp_path, GAS_HEADER + ",x_note\n" + GAS_OK_1 + ',"two\nlines"\n')
    assert m.frame["x_note"].tolist() == ["two\nlines"]


# ---------------------------------------------------------------------------------------------
# Round trip on generated tables

finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
std_cell = st.one_of(st.none(), st.floats(min_value=1e-300, allow_infinity=False, allow_nan=False))
note = st.text(alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
               max_size=8)


@st.composite
def gas_tables(draw):
    """Rows (dicts of cell text) of a random valid gas-injector table, and its extra columns."""
    optional = [c for c in ("supply_voltage_V", "temperature_K") if draw(st.booleans())]
    extras = draw(st.lists(st.sampled_from(["x_note", "x_operator", "x_run id"]), unique=True,
                           max_size=2))
    spec = CONDITIONS["gas_injector"]
    rows = []
    for index in range(draw(st.integers(1, 4))):
        experiment = f"e{index:03d}"
        conditions = {name: draw(within(spec[name].allowed)) for name in ("pressure_bar", "injection_time_ms")}
        for name in optional:
            conditions[name] = draw(st.one_of(st.none(), within(spec[name].allowed)))
        parts = []
        if draw(st.booleans()):
            parts.append(("injected_mass", [None]))
        for quantity in draw(st.lists(st.sampled_from(["current", "needle_lift"]), unique=True)):
            times = sorted(draw(st.sets(TRACE_TIME, min_size=1, max_size=5)))
            parts.append((quantity, times))
        if not parts:
            parts.append(("injected_mass", [None]))
        for quantity, times in parts:
            for time in times:
                row = {"model": "gas_injector", "experiment": experiment, **conditions,
                       "quantity": quantity, "time_ms": time, "value": draw(finite),
                       "std": draw(std_cell)}
                for name in extras:
                    row[name] = draw(note)
                rows.append(row)
    order = draw(st.permutations(list(rows[0])))  # any column order is accepted
    return rows, order, extras


def cell(x):
    return "" if x is None else (repr(x) if isinstance(x, float) else x)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(table=gas_tables())
def test_round_trip_on_generated_tables(tmp_path, table):
    rows, order, extras = table
    source = tmp_path / "generated.csv"
    with open(source, "w", encoding="utf-8", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(order)
        for row in rows:
            writer.writerow([cell(row[name]) for name in order])
    m = load(source)

    # The loaded values are exactly the generated ones.
    frame = m.frame
    assert len(m) == len(rows)
    for name in ("value", "time_ms", "std"):
        expected = [math.nan if r[name] is None else r[name] for r in rows]
        np.testing.assert_array_equal(frame[name].to_numpy(), np.array(expected, dtype=float))
    for name in extras:
        assert frame[name].tolist() == [r[name] for r in rows]
    for row in rows:
        conditions = m.conditions(row["experiment"])
        for name, spec in CONDITIONS["gas_injector"].items():
            given_value = row.get(name)
            assert conditions[name] == (spec.default if given_value is None else given_value)

    # Writing and reading again gives an equal frame, and the written text is stable.
    first = tmp_path / "first.csv"
    second = tmp_path / "second.csv"
    m.write_csv(first)
    again = load(first)
    pd.testing.assert_frame_equal(again.frame, frame)
    again.write_csv(second)
    assert second.read_bytes() == first.read_bytes()


@settings(max_examples=20, deadline=None)
@given(values=st.lists(within(QUANTITIES["jet_injector"]["voltage"].allowed), min_size=1, max_size=6), data=st.data())
def test_round_trip_jet_from_frame(values, data, tmp_path_factory):
    times = sorted(data.draw(st.sets(TRACE_TIME, min_size=len(values), max_size=len(values))))
    frame = pd.DataFrame({
        "model": "jet_injector",
        "experiment": "j",
        "quantity": "voltage",
        "time_ms": times,
        "value": values,
        "std": data.draw(st.lists(std_cell, min_size=len(values), max_size=len(values))),
    })
    m = Measurements.from_frame(frame)
    path = tmp_path_factory.mktemp("jet") / "jet.csv"
    m.write_csv(path)
    again = load(path)
    pd.testing.assert_frame_equal(again.frame, m.frame)
    np.testing.assert_array_equal(again.voltage_trace("j").value, np.array(values, dtype=float))


def test_written_numbers_are_short_and_exact(tmp_path):
    frame = pd.DataFrame({
        "model": "gas_injector", "experiment": "e", "pressure_bar": 9.0,
        "injection_time_ms": 1.05, "quantity": "current", "time_ms": [0.0, 0.1, 0.2],
        "value": [-0.0, 1 / 3, 1e300], "std": [np.nan, 0.5, 2.0],
    })
    m = Measurements.from_frame(frame)
    path = tmp_path / "out.csv"
    m.write_csv(path)
    lines = path.read_text().splitlines()
    assert lines[0] == GAS_HEADER
    assert lines[1] == "gas_injector,e,9,1.05,current,0,-0,"
    assert lines[2] == "gas_injector,e,9,1.05,current,0.1,0.3333333333333333,0.5"
    assert lines[3] == "gas_injector,e,9,1.05,current,0.2,1e+300,2"
    assert load(path).frame["value"].iloc[1] == 1 / 3


def test_quantity_tables_match_the_spec():
    units = {q: spec.unit for model in QUANTITIES.values() for q, spec in model.items()}
    assert units == {"injected_mass": "mg", "current": "A", "needle_lift": "mm",
                     "coil_position": "mm", "piston_position": "mm", "jet_speed": "m/s",
                     "voltage": "V"}
    assert QUANTITIES["gas_injector"]["injected_mass"].kind == "scalar"
    assert CONDITIONS["gas_injector"]["supply_voltage_V"].default == 13
    assert CONDITIONS["gas_injector"]["temperature_K"].default == 293
