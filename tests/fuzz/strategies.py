"""Hypothesis strategies shared by the fuzz suite (and by the round-trip tests of the
measurement tables): numbers within a documented range, parameter sets of both models within
their plausible ranges, malformed argument values, a valid measurement table as CSV rows, and
mutations of such a table; and :func:`examples`, each fuzz test's budget under the active
profile."""

from __future__ import annotations

import math

from hypothesis import settings
from hypothesis import strategies as st

from jetcore import arguments as arg
from jetcore.arguments import Range
from jetcore.models import registry

__all__ = ["examples", "within", "TRACE_TIME", "plausible_params", "effect_params", "malformed_numbers", "malformed_arrays",
           "not_a_model", "gas_rows", "jet_rows", "to_csv", "MUTATIONS", "mutated_csv"]


def examples(ci: int) -> int:
    """A fuzz test's example count: ``ci`` under the ``ci`` profile (100 examples per test by
    default), scaled with the active profile's ``max_examples`` (``long``: 1000, so 10 x ``ci``)."""
    return max(1, ci * settings.default.max_examples // 100)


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


def _left_alone(model: str) -> dict:
    """Where the fuzz does not draw, because a known failure there belongs to another change
    (tests/fuzz/README.md): parameter -> (lowest, highest) drawn value (None: the range's own).
    Gas: the lags between 0 and their stiff floor, which the gas model runs as states ("step
    size too small"; its predictions interpolate there). The jet takes its whole ranges."""
    if registry.kind(model).name != "gas_injector":
        return {}
    from jetcore.models.gas.problem import GasProblem

    return {name: (floor, None) for name, floor in GasProblem.stiff_floors.items()}


def _drawn(model: str, name: str, lo: float, hi: float) -> tuple:
    low, high = _left_alone(model).get(name, (None, None))
    return (lo if low is None else max(lo, low)), (hi if high is None else min(hi, high))


@st.composite
def plausible_params(draw, model: str) -> dict:
    """A parameter set of ``model`` ("gas" or "jet") with every physical parameter drawn from its
    plausible range (``jetcore params MODEL``; the ranges fits and diagnoses use)."""
    return {s.name: draw(_log_or_linear(*_drawn(model, s.name, s.lower, s.upper)))
            for s in registry.kind(model).parameters()}


@st.composite
def effect_params(draw, model: str) -> dict:
    """Each catalogued effect of ``model`` off or at a size within its catalogue bounds."""
    out = {}
    for effect in registry.kind(model).effects():
        if draw(st.booleans()):
            for p in effect.params:
                out[p.name] = draw(st.floats(*_drawn(model, p.name, p.lower, p.upper), allow_nan=False))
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
    times = sorted(draw(st.permutations([0.5, 1.0, 2.0, 4.0, 8.0, 12.0]))[: draw(st.integers(2, 4))])
    return [{"model": "jet_injector", "experiment": "t1", "step_voltage_V": volts, "step_duration_ms": 10.0,
             "quantity": "coil_position", "time_ms": t, "value": 0.5 * t, "std": 0.02} for t in times]


def to_csv(rows: list) -> bytes:
    """The rows as tidy CSV (UTF-8 bytes; the columns of the first row)."""
    columns = list(rows[0])

    def cell(v) -> str:
        return "" if v is None else (repr(v) if isinstance(v, float) else str(v))

    lines = [",".join(columns)] + [",".join(cell(r.get(c)) for c in columns) for r in rows]
    return ("\n".join(lines) + "\n").encode("utf-8")


def _lines(text: bytes) -> list:
    return text.split(b"\n")


def _data_line(lines: list, k: int) -> int:
    """Data line ``k`` clipped to the table (0, the header, when there is no data line)."""
    return max(0, min(k, len(lines) - 2))


def _replace_cell(line: int, column: int, new: bytes):
    """A mutation that puts ``new`` into one cell (a data line and column, clipped to the table)."""
    def mutate(text: bytes) -> bytes:
        lines = _lines(text)
        k = _data_line(lines, line)
        cells = lines[k].split(b",")
        cells[column % len(cells)] = new
        lines[k] = b",".join(cells)
        return b"\n".join(lines)
    return mutate


def _drop_column(k: int):
    return lambda text: b"\n".join(b",".join(c for j, c in enumerate(line.split(b",")) if j != k) for line in _lines(text))


def _add_column(name: bytes):
    return lambda text: b"\n".join((line + b"," + (name if i == 0 else b"a")) if line else line
                                   for i, line in enumerate(_lines(text)))


def _repeat_line(k: int):
    def mutate(text: bytes) -> bytes:
        lines = _lines(text)
        return b"\n".join(lines + [lines[_data_line(lines, k)]])
    return mutate


_line, _column = st.integers(1, 6), st.integers(0, 9)
#: Every mutation of a valid table that the CLI must accept or report in one line: name -> a
#: strategy of functions bytes -> bytes.
MUTATIONS = {
    "truncated": st.integers(0, 400).map(lambda n: lambda text: text[:n]),
    "bad number": st.builds(_replace_cell, _line, _column, st.sampled_from(
        [b"abc", b"1e", b"--1", b"0x10", b"nan", b"inf", b"1_000", "\u0661".encode(), b'"1"', b"1 2"])),
    "huge number": st.builds(_replace_cell, _line, _column, st.sampled_from(
        [b"1e300", b"-1e300", b"1e400", b"9" * 400, b"1e-300", b"-0"])),
    "negative std": st.builds(_replace_cell, _line, st.just(-1), st.sampled_from([b"-0.05", b"0", b"-1e300"])),
    "missing column": st.builds(_drop_column, _column),
    "extra column": st.builds(_add_column, st.sampled_from([b"operator", b"x_note", b"std", b"", b"value"])),
    "header control": st.sampled_from([b"\r", b"\x00", b"\x01\xff", b"\x1b[31m", b"\t", b'"']).map(
        lambda bad: lambda text: text.replace(b"experiment", b"exp" + bad + b"eriment", 1)),
    "binary": st.binary(min_size=1, max_size=40).map(lambda junk: lambda text: text + junk),
    "empty": st.just(lambda text: b""),
    "duplicated rows": st.builds(_repeat_line, _line),
    "out of range": st.builds(_replace_cell, _line, st.sampled_from([2, 3, 4, 5, 7]), st.sampled_from(
        [b"0.5", b"-1", b"0", b"1e6", b"1e9", b"1e-9", b"20000", b"1e300"])),
}


@st.composite
def mutated_csv(draw, tables: st.SearchStrategy = st.one_of(gas_rows(), jet_rows())) -> tuple:
    """(mutation names, CSV bytes): a valid table (of either model by default) with up to two
    mutations (none: the table as it is)."""
    text = to_csv(draw(tables))
    names = draw(st.lists(st.sampled_from(sorted(MUTATIONS)), max_size=2))
    for name in names:
        text = draw(MUTATIONS[name])(text)
    return "+".join(names), text
