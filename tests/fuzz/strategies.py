"""Hypothesis strategies shared by the fuzz suite (and by the round-trip tests of the
measurement tables): numbers within a documented range, parameter sets of both models within
their plausible ranges, malformed argument values, a valid measurement table as CSV rows, and
mutations of such a table."""

from __future__ import annotations

import math

from hypothesis import strategies as st

from jetcore import arguments as arg
from jetcore.arguments import Range
from jetcore.models import registry

__all__ = ["within", "TRACE_TIME", "plausible_params", "effect_params", "malformed_numbers", "malformed_arrays",
           "not_a_model", "gas_rows", "jet_rows", "to_csv", "MUTATIONS", "mutated_csv"]


def within(allowed: Range, *, fallback: float = 1e6) -> st.SearchStrategy:
    """Finite floats inside ``allowed`` (an unbounded end stands at +-``fallback``)."""
    lo = -fallback if allowed.lo is None else allowed.lo
    hi = fallback if allowed.hi is None else allowed.hi
    return st.floats(lo, hi, exclude_min=allowed.lo_open, exclude_max=allowed.hi_open,
                     allow_nan=False, allow_infinity=False)


#: A trace sample time: within the run every model can make from the pulse start.
TRACE_TIME = within(Range(0.0, arg.MAX_TIME_MS))


def _log_or_linear(lo: float, hi: float) -> st.SearchStrategy:
    """A value in [lo, hi]: log-uniform over a wide positive range, uniform otherwise."""
    if lo > 0 and hi / lo > 20:
        return st.floats(math.log(lo), math.log(hi)).map(lambda x: min(max(math.exp(x), lo), hi))
    return st.floats(lo, hi, allow_nan=False)


@st.composite
def plausible_params(draw, model: str) -> dict:
    """A parameter set of ``model`` ("gas" or "jet") with every physical parameter drawn from its
    plausible range (``jetcore params MODEL``; the ranges fits and diagnoses use)."""
    kind = registry.kind(model)
    return {s.name: draw(_log_or_linear(s.lower, s.upper)) for s in kind.parameters()}


@st.composite
def effect_params(draw, model: str) -> dict:
    """Each catalogued effect of ``model`` off or at a size within its catalogue bounds."""
    out = {}
    for effect in registry.kind(model).effects():
        if draw(st.booleans()):
            for p in effect.params:
                out[p.name] = draw(st.floats(p.lower, p.upper, allow_nan=False))
    return out


#: Values that are not a usable number: wrong types, non-finite, too large for a float.
malformed_numbers = st.one_of(
    st.sampled_from([None, True, False, "1", "", b"1", [], [1.0], {}, 1j, float("nan"), float("inf"),
                     -float("inf"), 10 ** 400, -(10 ** 400), object()]),
    st.text(max_size=5),
)

#: Values that are not a usable 1-D array of numbers.
malformed_arrays = st.sampled_from([None, True, "1,2", b"12", [], [[1.0, 2.0], [3.0, 4.0]], [1.0, "a"],
                                    [1.0, None], [float("nan")], [float("inf"), 1.0], [10 ** 400], [True, False],
                                    {"a": 1.0}, [[1.0], [1.0, 2.0]], object()])

#: Things that are not a model object.
not_a_model = st.sampled_from([None, "gas_injector", "jet", 1.0, {}, object(), type])


def _gas_row(experiment: str, pressure: float, pulse: float, quantity: str, time_ms, value: float) -> dict:
    return {"model": "gas_injector", "experiment": experiment, "pressure_bar": pressure,
            "injection_time_ms": pulse, "supply_voltage_V": 13.0, "temperature_K": 293.0, "quantity": quantity,
            "time_ms": time_ms, "value": value, "std": 0.05}


@st.composite
def gas_rows(draw) -> list:
    """A small valid gas-injector table (dicts): a few chart points and maybe a current trace."""
    n = draw(st.integers(1, 4))
    pressures = draw(st.lists(st.sampled_from([6.0, 8.0, 9.0, 10.0]), min_size=n, max_size=n))
    pulses = draw(st.lists(st.floats(1.0, 6.0), min_size=n, max_size=n))
    rows = [_gas_row(f"e{k}", p, t, "injected_mass", None, draw(st.floats(0.0, 20.0)))
            for k, (p, t) in enumerate(zip(pressures, pulses))]
    if draw(st.booleans()):
        rows += [_gas_row("e0", pressures[0], pulses[0], "current", t, 1.0) for t in (0.5, 1.0, 1.5)]
    return rows


@st.composite
def jet_rows(draw) -> list:
    """A small valid jet-injector table (dicts): a 304 V-like step and a few coil positions."""
    volts = draw(st.floats(200.0, 320.0))
    times = sorted(draw(st.sets(st.sampled_from([0.5, 1.0, 2.0, 4.0, 8.0, 12.0]), min_size=2, max_size=4)))
    return [{"model": "jet_injector", "experiment": "t1", "step_voltage_V": volts, "step_duration_ms": 10.0,
             "quantity": "coil_position", "time_ms": t, "value": 0.5 * t, "std": 0.02} for t in times]


def to_csv(rows: list) -> str:
    """The rows as tidy CSV text (the columns of the first row)."""
    columns = list(rows[0])

    def cell(v) -> str:
        return "" if v is None else (repr(v) if isinstance(v, float) else str(v))

    return "\n".join([",".join(columns)] + [",".join(cell(r.get(c)) for c in columns) for r in rows]) + "\n"


def _replace_cell(text: str, line: int, column: int, new: str) -> str:
    lines = text.split("\n")
    line = min(line, len(lines) - 2)
    cells = lines[line].split(",")
    cells[column % len(cells)] = new
    lines[line] = ",".join(cells)
    return "\n".join(lines)


#: Every mutation of a valid table the CLI must report in one line (or accept): name -> strategy of
#: a function text -> text.
MUTATIONS = {
    "truncated": st.integers(0, 400).map(lambda n: lambda text: text[: min(n, len(text))]),
    "bad number": st.tuples(st.integers(1, 6), st.integers(2, 9), st.sampled_from(["abc", "1,5", "1e", "--1", "0x10",
                                                                                  "nan", "inf", "1_000", "١"])).map(
        lambda a: lambda text: _replace_cell(text, a[0], a[1], a[2])),
    "huge number": st.tuples(st.integers(1, 6), st.integers(2, 9), st.sampled_from(["1e300", "-1e300", "1e400",
                                                                                   "9" * 400, "1e-300"])).map(
        lambda a: lambda text: _replace_cell(text, a[0], a[1], a[2])),
    "negative std": st.integers(1, 6).map(lambda k: lambda text: _replace_cell(text, k, -1, "-0.05")),
    "missing column": st.integers(0, 9).map(
        lambda k: lambda text: "\n".join(",".join(c for j, c in enumerate(line.split(",")) if j != k)
                                         for line in text.split("\n"))),
    "extra column": st.sampled_from(["operator", "x_note", "std", ""]).map(
        lambda name: lambda text: "\n".join((line + "," + (name if i == 0 else "a")) if line else line
                                            for i, line in enumerate(text.split("\n")))),
    "header control": st.sampled_from(["\r", "\x00", "\x01\xff", "\x1b[31m", "\t"]).map(
        lambda bad: lambda text: text.replace("experiment", "exp" + bad + "eriment", 1)),
    "binary": st.binary(min_size=1, max_size=40).map(lambda b: lambda text: text + b.decode("latin-1")),
    "empty": st.just(lambda text: ""),
    "duplicated rows": st.integers(1, 6).map(
        lambda k: lambda text: "\n".join(text.split("\n") + [text.split("\n")[min(k, len(text.split("\n")) - 2)]])),
    "out of range": st.tuples(st.integers(1, 6), st.sampled_from([2, 3, 4, 5, 7]),
                              st.sampled_from(["0.5", "-1", "0", "1e6", "1e9", "1e-9", "20000"])).map(
        lambda a: lambda text: _replace_cell(text, a[0], a[1], a[2])),
}


@st.composite
def mutated_csv(draw) -> tuple:
    """(mutation name, CSV text): a valid table of either model with one or two mutations."""
    rows = draw(st.one_of(gas_rows(), jet_rows()))
    text = to_csv(rows)
    names = draw(st.lists(st.sampled_from(sorted(MUTATIONS)), min_size=1, max_size=2))
    for name in names:
        text = draw(MUTATIONS[name])(text)
    return "+".join(names), text

