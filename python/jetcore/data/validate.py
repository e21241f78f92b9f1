"""Validation of a measurement table: columns of cells (a file's text, or a DataFrame's
columns) -> the canonical frame, or a :class:`MeasurementError` naming the first problem by line
and column. The rules are those of docs/measurements.md; the vocabulary (quantities, condition
columns) is the model's.

Stages: the header (required and known columns), one known model for the whole table, every
cell on its own, then the rules across rows. When a table has several problems the error names
the first one in file order among the first failing stage.
"""

from __future__ import annotations

import difflib
import warnings
from typing import Any, Callable, Mapping

import numpy as np
import pandas as pd

from jetcore import arguments as arg
from jetcore.data import schema
from jetcore.data.csv_io import format_number
from jetcore.data.schema import REQUIRED, STANDARD, USER_PREFIX, DefaultConditionWarning, MeasurementError

__all__ = ["validate"]

# A plain decimal number; Python's float() also takes "1_000", "nan", "infinity", which a
# measurement file should not contain.
_NUMBER = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"  # ASCII digits only
_NON_FINITE = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}
# Trace samples lie within the run a model can make from the pulse start.
_TRACE_TIMES = arg.Range(0.0, arg.MAX_TIME_MS)


def _check_columns(columns, conditions_spec, model: str, source: str) -> None:
    """Every column is a standard column, one of the model's conditions, or a user column
    (prefix ``x_``); a misspelt name is never silently ignored (its nearest known name is
    suggested). A condition with a default that the table lacks is announced once."""
    known = list(STANDARD) + list(conditions_spec)
    for name in columns:
        if name in known or name.startswith(USER_PREFIX):
            continue
        near = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
        hint = f"did you mean {near[0]!r}? " if near else ""
        raise MeasurementError(source, 1, name, f"unknown column; {hint}known columns for {model}: "
                               f"{', '.join(known)}; name your own columns {USER_PREFIX}...")


def _announce_defaults(columns, conditions_spec, condition_values, source: str) -> None:
    """Say once where the model's default replaces a condition the table does not give."""
    for name, spec in conditions_spec.items():
        if spec.default is None:
            continue
        if name not in columns:
            warnings.warn(DefaultConditionWarning(
                f"{source}: no {name} column: using the model's default {spec.default:g} {spec.unit} "
                "for every experiment (docs/measurements.md)"), stacklevel=5)
        elif np.isnan(condition_values[name]).any():
            n = int(np.isnan(condition_values[name]).sum())
            warnings.warn(DefaultConditionWarning(
                f"{source}: {n} rows leave {name} empty: using the model's default {spec.default:g} {spec.unit} "
                "there (docs/measurements.md)"), stacklevel=5)


class _Problems:
    """Collects candidate errors and raises the earliest (by line, then column position)."""

    def __init__(self, source: str, columns: list[str], lines: np.ndarray) -> None:
        self.source = source
        self.order = {name: i for i, name in enumerate(columns)}
        self.lines = lines
        self.found: list[tuple[int, int, str, str]] = []

    def first(self, mask: np.ndarray, column: str, problem: Callable[[int], str]) -> None:
        hits = np.flatnonzero(mask)
        if hits.size:
            row = int(hits[0])
            line = int(self.lines[row])
            self.found.append((line, self.order.get(column, len(self.order)), column, problem(row)))

    def raise_first(self) -> None:
        if self.found:
            line, _, column, problem = min(self.found)
            raise MeasurementError(self.source, line, column, problem)


class _Cells:
    """The input columns: text cells (a file, or a text column of a DataFrame) as stripped
    strings on demand, numeric DataFrame columns kept as numbers (NaN = empty cell)."""

    def __init__(self, table: Mapping[str, np.ndarray], all_text: bool) -> None:
        self.table = table
        self.all_text = all_text  # every cell is already a str (read from a file)
        self._text: dict[str, np.ndarray] = {}

    def __contains__(self, name: str) -> bool:
        return name in self.table

    def is_numeric(self, name: str) -> bool:
        return not self.all_text and self.table[name].dtype.kind in "fiu"

    def text(self, name: str) -> np.ndarray:
        if name not in self._text:
            raw = self.table[name]
            if self.all_text:
                cells = raw
            else:  # a DataFrame column: None/NaN is an empty cell
                missing = pd.isna(raw)
                cells = np.array(["" if m else str(x) for x, m in zip(raw, missing)], dtype=object)
            self._text[name] = pd.Series(cells, dtype=object).str.strip().to_numpy()
        return self._text[name]

    def cell(self, name: str, row: int) -> str:
        """One cell as text, for messages."""
        if self.is_numeric(name):
            return format_number(self.table[name][row])
        return str(self.text(name)[row])

    def numbers(self, name: str, problems: _Problems, *, allow_empty: bool) -> np.ndarray:
        """The column as floats (NaN = empty cell), recording cells that are not numbers."""
        if self.is_numeric(name):
            values = self.table[name].astype(float)
            empty = np.isnan(values)
            problems.first(
                np.isinf(values), name,
                lambda r: f"{name} = {values[r]}: NaN and infinity are not measurements",
            )
        else:
            cells = self.text(name)
            text = pd.Series(cells, dtype=object)
            empty = (text == "").to_numpy()
            numeric = text.str.fullmatch(_NUMBER).fillna(False).to_numpy(dtype=bool)
            values = np.full(len(cells), np.nan)
            if numeric.any():
                values[numeric] = text[numeric].astype(float).to_numpy()

            def bad_text(row: int) -> str:
                if cells[row].lower() in _NON_FINITE:
                    return f"{name} = {_show(cells[row])}: NaN and infinity are not measurements"
                return f"{name} = {_show(cells[row])} is not a number"

            problems.first(~empty & ~numeric, name, bad_text)
            problems.first(
                numeric & ~np.isfinite(values), name,
                lambda r: f"{name} = {_show(cells[r])} overflows to infinity",
            )
        if not allow_empty:
            problems.first(empty, name, lambda r: f"{name} is empty; a number is required")
        return values


def _show(cell: Any) -> str:
    text = repr(cell)
    return text if len(text) <= 40 else text[:37] + "..."


def validate(
    columns: list[str],
    table: Mapping[str, np.ndarray],
    lines: np.ndarray,
    source: str,
    all_text: bool,
) -> tuple[pd.DataFrame, str]:
    for name in REQUIRED:
        if name not in table:
            raise MeasurementError(source, 1, name, "missing required column")
    n = len(lines)
    if n == 0:
        raise MeasurementError(source, 2, "model", "no data rows after the header")
    cells = _Cells(table, all_text)

    # Stage 1: one known model for the whole file (its quantities and conditions differ, and one
    # Measurements feeds one model).
    problems = _Problems(source, columns, lines)
    model_cells = cells.text("model")
    known_models = schema.models()
    problems.first(
        ~np.isin(model_cells, known_models), "model",
        lambda r: f"unknown model {_show(model_cells[r])} (known: {', '.join(known_models)})",
    )
    problems.raise_first()
    model = str(model_cells[0])
    problems.first(
        model_cells != model, "model",
        lambda r: f"model {model_cells[r]} in a {model} file (line {lines[0]}); "
        "one file holds one model",
    )
    problems.raise_first()
    conditions_spec = schema.conditions(model)
    _check_columns(columns, conditions_spec, model, source)
    for name, spec in conditions_spec.items():
        if spec.required and name not in table:
            raise MeasurementError(source, 1, name, f"missing required column for {model}")

    # Stage 2: every cell on its own.
    quantities = schema.quantities(model)
    experiment = cells.text("experiment")
    problems.first(experiment == "", "experiment", lambda r: "experiment id is empty")
    quantity = cells.text("quantity")
    known_quantity = np.isin(quantity, list(quantities))

    def unknown_quantity(row: int) -> str:
        name = quantity[row]
        owner = schema.owner_of(name)
        hint = f" (it belongs to {owner})" if owner else f" (known: {', '.join(quantities)})"
        return f"{_show(name)} is not a {model} quantity{hint}"

    problems.first(~known_quantity, "quantity", unknown_quantity)
    value = cells.numbers("value", problems, allow_empty=False)
    for name, spec in quantities.items():  # an input (the jet's drive voltage) within what the model runs
        problems.first(
            (quantity == name) & np.isfinite(value) & ~spec.allowed.contains(value), "value",
            lambda r, name=name, spec=spec: f"value = {arg.short(value[r])} {spec.unit} of the {name} trace of "
            f"experiment {experiment[r]} is outside the allowed range {spec.allowed.text(spec.unit)}",
        )
    std = np.full(n, np.nan)
    if "std" in cells:
        std = cells.numbers("std", problems, allow_empty=True)
        problems.first(std < 0, "std", lambda r: f"std = {cells.cell('std', r)} is negative")
        problems.first(std == 0, "std", lambda r: f"std = {cells.cell('std', r)} must be > 0 (a measurement has "
                       "scatter; leave the cell empty when it is unknown)")
    trace_names = [q for q, spec in quantities.items() if spec.kind == "trace"]
    is_trace = np.isin(quantity, trace_names)
    is_scalar = known_quantity & ~is_trace
    time_ms = np.full(n, np.nan)
    if "time_ms" in cells:
        time_ms = cells.numbers("time_ms", problems, allow_empty=True)
        no_time = np.isnan(time_ms)  # empty cell (a bad one is reported above)
        if not cells.is_numeric("time_ms"):
            no_time = cells.text("time_ms") == ""
        problems.first(
            is_trace & no_time, "time_ms", lambda r: f"trace quantity {quantity[r]} needs time_ms"
        )
        problems.first(
            is_trace & np.isfinite(time_ms) & ~_TRACE_TIMES.contains(time_ms), "time_ms",
            lambda r: f"time_ms = {arg.short(time_ms[r])} ms of experiment {experiment[r]} is outside the "
            f"allowed range {_TRACE_TIMES.text('ms')} (time since the pulse start)",
        )
        problems.first(
            is_scalar & ~no_time, "time_ms",
            lambda r: f"scalar quantity {quantity[r]} must leave time_ms empty",
        )
    else:
        problems.first(
            is_trace, "time_ms", lambda r: f"trace quantity {quantity[r]} needs a time_ms column"
        )
    condition_values: dict[str, np.ndarray] = {}
    for name, spec in conditions_spec.items():
        if name not in cells:
            continue
        values = cells.numbers(name, problems, allow_empty=not spec.required)
        problems.first(
            np.isfinite(values) & ~spec.allowed.contains(values), name,
            lambda r, name=name, spec=spec: f"{name} = {arg.short(values[r])} {spec.unit} of experiment "
            f"{experiment[r]} is outside the allowed range {spec.allowed.text(spec.unit)}",
        )
        condition_values[name] = values
    problems.raise_first()

    # Stage 3: rules across rows.
    experiment_code, _ = pd.factorize(experiment)
    first_row = np.unique(experiment_code, return_index=True)[1][experiment_code]
    for name, values in condition_values.items():
        reference = values[first_row]
        same = (values == reference) | (np.isnan(values) & np.isnan(reference))
        problems.first(
            ~same, name,
            lambda r, name=name: f"{name} = {_show(cells.cell(name, r))} differs from "
            f"{_show(cells.cell(name, first_row[r]))} on line {lines[first_row[r]]} for "
            f"experiment {experiment[r]}; conditions must be the same on every row of an "
            "experiment",
        )
    quantity_code, _ = pd.factorize(quantity)
    show_time = (lambda r: cells.cell("time_ms", r))
    _check_trace_times(is_trace, experiment_code, quantity_code, time_ms, experiment, quantity,
                       lines, problems, show_time)
    _check_scalar_duplicates(is_scalar, experiment_code, quantity_code, experiment, quantity,
                             lines, problems)
    _check_inputs(experiment_code, quantity, conditions_spec, condition_values, experiment, problems)
    problems.raise_first()

    _announce_defaults(columns, conditions_spec, condition_values, source)

    # Canonical frame.
    data: dict[str, Any] = {"model": model_cells, "experiment": experiment}
    for name in conditions_spec:
        if name in condition_values:
            data[name] = condition_values[name]
    data.update({"quantity": quantity, "time_ms": time_ms, "value": value, "std": std})
    for name in columns:
        if name not in data and name not in STANDARD:
            data[name] = table[name]  # unknown column: kept as given
    frame = pd.DataFrame(data)
    for name in ("model", "experiment", "quantity"):
        frame[name] = frame[name].astype(object)
    return frame, model


def _check_trace_times(is_trace, experiment_code, quantity_code, time_ms, experiment, quantity,
                       lines, problems, show_time) -> None:
    """Times strictly increase in file order within each (experiment, quantity) trace."""
    rows = np.flatnonzero(is_trace)
    if rows.size < 2:
        return
    rows = rows[np.lexsort((rows, quantity_code[rows], experiment_code[rows]))]
    previous, current = rows[:-1], rows[1:]
    same_trace = (experiment_code[previous] == experiment_code[current]) & (
        quantity_code[previous] == quantity_code[current]
    )
    before = np.full(len(time_ms), -1)
    before[current] = previous
    repeated = np.zeros(len(time_ms), dtype=bool)
    repeated[current[same_trace & (time_ms[current] == time_ms[previous])]] = True
    backwards = np.zeros(len(time_ms), dtype=bool)
    backwards[current[same_trace & (time_ms[current] < time_ms[previous])]] = True
    problems.first(
        repeated, "time_ms",
        lambda r: f"duplicate sample: time_ms = {show_time(r)} already on line {lines[before[r]]} "
        f"for experiment {experiment[r]}, quantity {quantity[r]}",
    )
    problems.first(
        backwards, "time_ms",
        lambda r: f"trace times must increase: time_ms = {show_time(r)} after "
        f"{show_time(before[r])} on line {lines[before[r]]} (experiment {experiment[r]}, "
        f"quantity {quantity[r]})",
    )


def _check_scalar_duplicates(is_scalar, experiment_code, quantity_code, experiment, quantity,
                             lines, problems) -> None:
    """At most one value of a scalar quantity per experiment."""
    rows = np.flatnonzero(is_scalar)
    keys = pd.DataFrame({"e": experiment_code[rows], "q": quantity_code[rows]})
    duplicate = np.zeros(len(experiment_code), dtype=bool)
    duplicate[rows[keys.duplicated().to_numpy()]] = True

    def problem(r: int) -> str:
        same = rows[(experiment_code[rows] == experiment_code[r])
                    & (quantity_code[rows] == quantity_code[r])]
        return (f"duplicate: {quantity[r]} of experiment {experiment[r]} already given on line "
                f"{lines[same[0]]}")

    problems.first(duplicate, "quantity", problem)


def _check_inputs(experiment_code, quantity, conditions_spec, condition_values, experiment, problems) -> None:
    """A condition that an input trace replaces (the jet's step conditions, replaced by a
    measured ``voltage`` trace) is required exactly for the experiments without that trace."""
    for name, spec in conditions_spec.items():
        if spec.replaced_by_input is None:
            continue
        has_input = np.zeros(experiment_code.max() + 1, dtype=bool)
        has_input[experiment_code[quantity == spec.replaced_by_input]] = True
        needs = ~has_input[experiment_code]
        values = condition_values.get(name, np.full(len(experiment_code), np.nan))
        problems.first(
            needs & np.isnan(values), name,
            lambda r, name=name, q=spec.replaced_by_input: f"{name} is empty but experiment {experiment[r]} "
            f"has no {q} trace; without one its input is given by the condition columns "
            f"{', '.join(n for n, s in conditions_spec.items() if s.replaced_by_input == q)}",
        )
