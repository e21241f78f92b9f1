"""Measurement tables: read, validate and write the tidy CSV of ``spec/measurements.md``.

One CSV holds many experiments of one injector model, one observation per row, the conditions
repeated on every row::

    model,experiment,pressure_bar,injection_time_ms,quantity,time_ms,value,std
    gas_injector,e001,9,1.00,injected_mass,,1.92,0.06
    gas_injector,e002,9,1.05,current,0.000,0.000,

Units are fixed by the quantity (``QUANTITIES``) and by the condition column (``CONDITIONS``);
times are in ms from the start of the electrical pulse.

Loading is strict (spec "Rules"): every problem raises :class:`MeasurementError` whose message is
one line ``FILE:LINE: column COL: what is wrong`` (LINE is 1-based and counts the header), and
nothing is guessed. Unknown columns are kept (as text) and ignored. Entirely blank lines are
skipped (they still count for line numbers). When a file has several problems the error names the
first one in file order among the first failing stage (header, then cells, then cross-row rules).

:class:`Measurements` wraps the validated table as a pandas DataFrame in a canonical column order:
``model, experiment, <condition columns present in the file>, quantity, time_ms, value, std,
<unknown columns in file order>``. ``time_ms`` and ``std`` are always present (NaN = empty cell:
a scalar row, or an unknown std); an empty optional condition cell is NaN and means "default".
:meth:`Measurements.write_csv` writes that frame back in the same format with repr precision, so
``load(write(load(f)))`` reproduces the frame exactly.
"""

from __future__ import annotations

import csv
import io
import os
from typing import Any, Callable, Iterable, Mapping, NamedTuple, NoReturn, Optional, Union

import numpy as np
import pandas as pd

__all__ = [
    "CONDITIONS",
    "INPUT_QUANTITIES",
    "MODELS",
    "QUANTITIES",
    "Condition",
    "MeasurementError",
    "Measurements",
    "Quantity",
    "Trace",
    "load",
]

PathLike = Union[str, "os.PathLike[str]"]


class Quantity(NamedTuple):
    """What a ``quantity`` cell means (spec "Quantities and their units")."""

    unit: str
    kind: str  # "scalar" (one value per experiment, time_ms empty) or "trace" (time_ms given)


class Condition(NamedTuple):
    """A condition column (spec "Condition columns")."""

    unit: str
    default: Optional[float]  # applied by Measurements.conditions() when the cell/column is empty
    required: bool  # the column must exist and every cell must hold a number
    positive: bool  # physically meaningful only when > 0 (absolute pressure, durations, ...)


#: Quantities per model, with their unit and kind (spec "Quantities and their units").
QUANTITIES: dict[str, dict[str, Quantity]] = {
    "gas_injector": {
        "injected_mass": Quantity("mg", "scalar"),
        "current": Quantity("A", "trace"),
        "needle_lift": Quantity("mm", "trace"),
    },
    "jet_injector": {
        "coil_position": Quantity("mm", "trace"),
        "piston_position": Quantity("mm", "trace"),
        "jet_speed": Quantity("m/s", "trace"),
        "voltage": Quantity("V", "trace"),
    },
}

#: Quantities that are the model's input, not something it predicts (spec: the measured drive
#: voltage of the jet injector).
INPUT_QUANTITIES: frozenset[str] = frozenset({"voltage"})

#: Condition columns per model (spec "Condition columns"). The jet step conditions have no
#: default: they are required exactly for the experiments that have no ``voltage`` trace.
CONDITIONS: dict[str, dict[str, Condition]] = {
    "gas_injector": {
        "pressure_bar": Condition("bar", None, True, True),
        "injection_time_ms": Condition("ms", None, True, True),
        "supply_voltage_V": Condition("V", 13.0, False, True),
        "temperature_K": Condition("K", 293.0, False, True),
    },
    "jet_injector": {
        "step_voltage_V": Condition("V", None, False, False),
        "step_duration_ms": Condition("ms", None, False, True),
    },
}

MODELS: tuple[str, ...] = tuple(QUANTITIES)

_REQUIRED = ("model", "experiment", "quantity", "value")
_STANDARD = ("model", "experiment", "quantity", "time_ms", "value", "std")
_KNOWN_NAMES = frozenset(_STANDARD) | {c for conds in CONDITIONS.values() for c in conds}
# A plain decimal number; Python's float() also takes "1_000", "nan", "infinity", which a
# measurement file should not contain.
_NUMBER = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"  # ASCII digits only
_NON_FINITE = {"nan", "+nan", "-nan", "inf", "+inf", "-inf", "infinity", "+infinity", "-infinity"}


class MeasurementError(ValueError):
    """A measurement table that breaks a rule of spec/measurements.md.

    ``str(err)`` is one line ``FILE:LINE: column COL: problem``; the parts are also attributes
    (``source``, ``line``, ``column``, ``problem``).
    """

    def __init__(self, source: str, line: int, column: str, problem: str) -> None:
        self.source = str(source)
        self.line = int(line)
        self.column = str(column)
        self.problem = " ".join(str(problem).split())  # one line, whatever the cell held
        super().__init__(f"{self.source}:{self.line}: column {self.column}: {self.problem}")

    def __reduce__(self):  # keep it picklable despite the 4-argument constructor
        return (type(self), (self.source, self.line, self.column, self.problem))


class Trace(NamedTuple):
    """One measured trace, in file order: times in ms, values and std in the quantity's unit.

    ``std`` is NaN where unknown.
    """

    time_ms: np.ndarray
    value: np.ndarray
    std: np.ndarray


# --------------------------------------------------------------------------------------------
# Public entry points


def load(path: PathLike) -> "Measurements":
    """Read and validate a measurement CSV; see :meth:`Measurements.read_csv`."""
    return Measurements.read_csv(path)


class Measurements:
    """A validated measurement table of one injector model.

    Build it with :func:`load` / :meth:`read_csv` or :meth:`from_frame`; both apply the same
    validation. The object is immutable: :attr:`frame` returns a copy.
    """

    # -- construction -------------------------------------------------------------------------

    def __init__(self, frame: pd.DataFrame, source: str = "<frame>") -> None:
        """Validate a DataFrame laid out like the CSV; the same as :meth:`from_frame`."""
        if not isinstance(frame, pd.DataFrame):
            raise TypeError(f"Measurements expects a pandas DataFrame, got {type(frame).__name__}")
        columns = [str(c).strip() for c in frame.columns]
        _check_header(columns, source)
        table = {name: frame.iloc[:, i].to_numpy() for i, name in enumerate(columns)}
        lines = np.arange(2, len(frame) + 2)  # the lines write_csv would put the rows on
        validated, model = _validate(columns, table, lines, source, all_text=False)
        self._set(validated, model, source)

    @classmethod
    def read_csv(cls, path: PathLike) -> "Measurements":
        """Read the canonical tidy CSV at ``path`` (UTF-8, optional BOM).

        Raises :class:`MeasurementError` naming file, line and column for any bad content, and
        ``OSError`` if the file cannot be opened.
        """
        source = os.fspath(path)
        with open(source, "rb") as handle:
            data = handle.read()
        columns, table, lines = _read_table(data, source)
        frame, model = _validate(columns, table, lines, source, all_text=True)
        return cls._trusted(frame, model, source)

    @classmethod
    def from_frame(cls, frame: pd.DataFrame, source: str = "<frame>") -> "Measurements":
        """Validate a DataFrame laid out like the CSV (one observation per row).

        Numbers may be numeric dtypes or text; NaN/None in ``time_ms``, ``std`` or a condition
        column means an empty cell; unknown columns are kept with their dtype. Errors name
        ``source`` and LINE = row position + 2, the line the row would occupy in the CSV
        written by :meth:`write_csv`.
        """
        return cls(frame, source)

    @classmethod
    def _trusted(cls, frame: pd.DataFrame, model: str, source: str) -> "Measurements":
        """Wrap a frame that is already valid (a validated one, or whole experiments of it)."""
        self = object.__new__(cls)
        self._set(frame, model, source)
        return self

    def _set(self, frame: pd.DataFrame, model: str, source: str) -> None:
        self._frame = frame.reset_index(drop=True)
        self._model = model
        self._source = source
        self._experiments = list(pd.unique(self._frame["experiment"]))
        self._conditions: Optional[dict[str, dict[str, float]]] = None

    # -- writing ------------------------------------------------------------------------------

    def write_csv(self, path: PathLike) -> None:
        """Write the table in the canonical format (UTF-8, RFC 4180 ``\\r\\n`` line ends).

        Numbers are written with repr precision (``9.0`` as ``9``), NaN as an empty cell, unknown
        columns as their text, so reading the file back gives an equal frame.
        """
        frame = self._frame
        texts = []
        for name in frame.columns:
            column = frame[name].to_numpy(dtype=object)
            if name in ("model", "experiment", "quantity"):
                texts.append([str(x) for x in column])
            elif name in _STANDARD or name in CONDITIONS[self._model]:
                texts.append(_format_numbers(column.tolist()))
            else:
                texts.append([_format_extra(x) for x in column])
        with open(os.fspath(path), "w", encoding="utf-8", newline="") as handle:
            # \r\n: Python < 3.13 quotes a cell holding \r only if \r is in the line terminator.
            writer = csv.writer(handle, lineterminator="\r\n")
            writer.writerow(list(frame.columns))
            writer.writerows(zip(*texts))

    # -- reading the data ---------------------------------------------------------------------

    @property
    def frame(self) -> pd.DataFrame:
        """A copy of the validated table (canonical column order, see the module docstring)."""
        return self._frame.copy()

    @property
    def model(self) -> str:
        """``'gas_injector'`` or ``'jet_injector'``."""
        return self._model

    @property
    def source(self) -> str:
        """The file path (or ``'<frame>'``) the table came from."""
        return self._source

    def experiments(self) -> list[str]:
        """Experiment ids in order of first appearance."""
        return list(self._experiments)

    def quantities(self) -> list[str]:
        """Quantities present, in order of first appearance."""
        return list(pd.unique(self._frame["quantity"]))

    def scalars(self, quantity: str) -> pd.DataFrame:
        """The rows of scalar ``quantity`` (one per experiment, file order) as a new frame.

        Empty if the model knows the quantity but the file has none.
        """
        self._check_quantity(quantity, "scalar")
        rows = self._frame[self._frame["quantity"] == quantity]
        return rows.reset_index(drop=True)

    def traces(self, quantity: str) -> dict[str, Trace]:
        """The traces of ``quantity`` per experiment (experiment order, samples in file order)."""
        self._check_quantity(quantity, "trace")
        rows = self._frame[self._frame["quantity"] == quantity]
        out: dict[str, Trace] = {}
        for experiment, group in rows.groupby("experiment", sort=False):
            out[experiment] = Trace(
                group["time_ms"].to_numpy(dtype=float, copy=True),
                group["value"].to_numpy(dtype=float, copy=True),
                group["std"].to_numpy(dtype=float, copy=True),
            )
        return out

    def conditions(self, experiment: str) -> dict[str, float]:
        """The model's conditions for ``experiment``, defaults applied (SI-edge units in names).

        gas_injector: ``pressure_bar``, ``injection_time_ms``, ``supply_voltage_V`` (default 13),
        ``temperature_K`` (default 293).
        jet_injector: ``step_voltage_V`` and ``step_duration_ms`` when the experiment has no
        voltage trace; an empty dict when it has one (the trace is the input, see
        :meth:`voltage_trace`, and the spec uses the step conditions only without a trace).
        """
        if self._conditions is None:
            self._conditions = self._all_conditions()
        try:
            return dict(self._conditions[experiment])
        except KeyError:
            raise KeyError(f"no experiment {experiment!r} in {self._source}") from None

    def voltage_trace(self, experiment: str) -> Optional[Trace]:
        """The measured drive voltage (V over ms) of a jet experiment, or None if it has none."""
        if self._model != "jet_injector":
            raise ValueError(f"voltage traces belong to jet_injector tables, this is {self._model}")
        if experiment not in self._experiments:
            raise KeyError(f"no experiment {experiment!r} in {self._source}")
        return self.traces("voltage").get(experiment)

    def subset(
        self,
        predicate: Optional[Callable[[dict[str, float]], bool]] = None,
        *,
        experiments: Optional[Iterable[str]] = None,
        **conditions: float,
    ) -> "Measurements":
        """Whole experiments that match every criterion, e.g. ``m.subset(pressure_bar=9)``.

        ``conditions`` compare a condition (defaults applied, as in :meth:`conditions`) for
        equality; ``predicate`` receives that conditions dict; ``experiments`` lists ids to keep.
        Raises ValueError for an unknown condition name or when nothing matches (a Measurements
        is never empty).
        """
        allowed = CONDITIONS[self._model]
        for name in conditions:
            if name not in allowed:
                raise ValueError(
                    f"{name!r} is not a {self._model} condition (known: {', '.join(allowed)})"
                )
        wanted = None if experiments is None else set(experiments)
        if wanted is not None:
            missing = sorted(wanted - set(self._experiments))
            if missing:
                raise KeyError(f"no experiment {missing[0]!r} in {self._source}")
        keep = []
        for experiment in self._experiments:
            values = self.conditions(experiment)
            if wanted is not None and experiment not in wanted:
                continue
            if any(values.get(name) != float(v) for name, v in conditions.items()):
                continue
            if predicate is not None and not predicate(dict(values)):
                continue
            keep.append(experiment)
        if not keep:
            criteria = ", ".join(f"{k}={v!r}" for k, v in conditions.items()) or "the predicate"
            raise ValueError(f"no experiment of {self._source} matches {criteria}")
        rows = self._frame[self._frame["experiment"].isin(keep)]
        return Measurements._trusted(rows, self._model, self._source)

    def __len__(self) -> int:
        """Number of observations (rows)."""
        return len(self._frame)

    def __repr__(self) -> str:
        counts = []
        for quantity in self.quantities():
            rows = self._frame[self._frame["quantity"] == quantity]
            if QUANTITIES[self._model][quantity].kind == "scalar":
                counts.append(f"{quantity} x{len(rows)}")
            else:
                traces = rows["experiment"].nunique()
                counts.append(f"{quantity} {traces} trace{'s' if traces != 1 else ''}")
        return (
            f"<Measurements {self._model} from {self._source!r}: {len(self._experiments)} "
            f"experiments, {len(self)} rows; {', '.join(counts)}>"
        )

    # -- helpers ------------------------------------------------------------------------------

    def _check_quantity(self, quantity: str, kind: str) -> None:
        known = QUANTITIES[self._model]
        if quantity not in known:
            raise ValueError(
                f"{quantity!r} is not a {self._model} quantity (known: {', '.join(known)})"
            )
        if known[quantity].kind != kind:
            other = "traces" if kind == "scalar" else "scalars"
            raise ValueError(f"{quantity!r} is a {known[quantity].kind}; use .{other}()")

    def _all_conditions(self) -> dict[str, dict[str, float]]:
        frame = self._frame
        first = frame.drop_duplicates("experiment")  # conditions agree on every row (validated)
        has_voltage = set(frame.loc[frame["quantity"] == "voltage", "experiment"])
        out = {}
        for _, row in first.iterrows():
            values = {}
            for name, spec in CONDITIONS[self._model].items():
                value = row[name] if name in frame.columns else float("nan")
                if np.isnan(value):
                    value = spec.default
                if value is not None:
                    values[name] = float(value)
            if self._model == "jet_injector" and row["experiment"] in has_voltage:
                values = {}
            out[row["experiment"]] = values
        return out


# --------------------------------------------------------------------------------------------
# Reading a CSV into columns of text, keeping line numbers


def _read_table(data: bytes, source: str) -> tuple[list[str], dict[str, np.ndarray], np.ndarray]:
    """Header, columns of raw cell text and the 1-based line each data row starts on."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = data.count(b"\n", 0, err.start) + 1
        line_start = data.rfind(b"\n", 0, err.start) + 1
        field = data.count(b",", line_start, err.start)  # ignores quoting: a hint, not a parse
        header = data.split(b"\n", 1)[0].decode("utf-8", "replace").split(",")
        column = header[field].strip() if field < len(header) else f"#{field + 1}"
        raise MeasurementError(
            source, line, column, f"not UTF-8 text (byte {data[err.start]:#04x})"
        ) from None
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    try:
        records = [(row, reader.line_num) for row in reader]
    except csv.Error:
        _raise_quoting_error(text, source)
    # A record starts on the line after the previous one ended (blank lines are records too).
    ends = np.array([end for _, end in records], dtype=np.int64)
    starts = np.concatenate(([1], ends[:-1] + 1)) if len(records) else ends
    rows = [row for row, _ in records]
    blank = np.array([not row or (len(row) == 1 and not row[0].strip()) for row in rows], bool)
    keep = np.flatnonzero(~blank)
    if keep.size == 0:
        raise MeasurementError(
            source, 1, "model", f"empty file: expected a header row ({','.join(_STANDARD)},...)"
        )
    header = [name.strip() for name in rows[keep[0]]]
    _check_header(header, source)
    body = keep[1:]
    rows = [rows[i] for i in body]
    lines = starts[body]
    widths = np.fromiter(map(len, rows), dtype=np.int64, count=len(rows))
    ragged = np.flatnonzero(widths != len(header))
    if ragged.size:
        width = int(widths[ragged[0]])
        if width < len(header):
            column = header[width]
            problem = f"row has {width} cells, the header has {len(header)}: cell missing"
        else:
            column = f"#{len(header) + 1} (beyond the header)"
            problem = f"row has {width} cells, the header has {len(header)}"
        raise MeasurementError(source, int(lines[ragged[0]]), column, problem)
    columns_text = list(zip(*rows)) if rows else [() for _ in header]
    table = {name: np.array(cells, dtype=object) for name, cells in zip(header, columns_text)}
    return header, table, lines


def _raise_quoting_error(text: str, source: str) -> NoReturn:
    """Re-read record by record to say where the CSV quoting breaks."""
    physical = io.StringIO(text, newline="").readlines()
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    header: Optional[list[str]] = None
    while True:
        start = reader.line_num + 1
        try:
            row = next(reader)
        except (csv.Error, StopIteration) as err:
            record = "".join(physical[start - 1 : max(reader.line_num, start)])
            field = _quote_error_field(record)
            column = header[field] if header and field < len(header) else f"#{field + 1}"
            raise MeasurementError(source, start, column, f"bad CSV (quoting?): {err}") from None
        if header is None and row and any(cell.strip() for cell in row):
            header = [name.strip() for name in row]


def _quote_error_field(record: str) -> int:
    """Index of the field where a CSV quoting error happens (0-based), for the error message."""
    field, in_quotes, at_start, closed = 0, False, True, False
    for char in record:
        if in_quotes:
            if char == '"':
                in_quotes, closed = False, True
            continue
        if closed and char == '"':  # a doubled quote "" inside a quoted field
            in_quotes, closed = True, False
            continue
        if char == ",":
            field, at_start, closed = field + 1, True, False
        elif char == '"' and at_start:
            in_quotes, at_start = True, False
        elif closed and char not in "\r\n":
            return field  # text after a closing quote
        else:
            at_start = False
    return field


def _check_header(columns: list[str], source: str) -> None:
    seen: dict[str, int] = {}
    for index, name in enumerate(columns):
        if not name:
            raise MeasurementError(source, 1, f"#{index + 1}", "empty column name in the header")
        if name in seen:
            raise MeasurementError(
                source, 1, name,
                f"column appears twice in the header (columns {seen[name] + 1} and {index + 1})",
            )
        seen[name] = index


# --------------------------------------------------------------------------------------------
# Validation: columns of cells -> canonical frame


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
            return _format_number(self.table[name][row])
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


def _validate(
    columns: list[str],
    table: Mapping[str, np.ndarray],
    lines: np.ndarray,
    source: str,
    all_text: bool,
) -> tuple[pd.DataFrame, str]:
    for name in _REQUIRED:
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
    problems.first(
        ~np.isin(model_cells, MODELS), "model",
        lambda r: f"unknown model {_show(model_cells[r])} (known: {', '.join(MODELS)})",
    )
    problems.raise_first()
    model = str(model_cells[0])
    problems.first(
        model_cells != model, "model",
        lambda r: f"model {model_cells[r]} in a {model} file (line {lines[0]}); "
        "one file holds one model",
    )
    problems.raise_first()
    conditions_spec = CONDITIONS[model]
    for name, spec in conditions_spec.items():
        if spec.required and name not in table:
            raise MeasurementError(source, 1, name, f"missing required column for {model}")

    # Stage 2: every cell on its own.
    quantities = QUANTITIES[model]
    experiment = cells.text("experiment")
    problems.first(experiment == "", "experiment", lambda r: "experiment id is empty")
    quantity = cells.text("quantity")
    known_quantity = np.isin(quantity, list(quantities))

    def unknown_quantity(row: int) -> str:
        name = quantity[row]
        owner = next((m for m in MODELS if name in QUANTITIES[m]), None)
        hint = f" (it belongs to {owner})" if owner else f" (known: {', '.join(quantities)})"
        return f"{_show(name)} is not a {model} quantity{hint}"

    problems.first(~known_quantity, "quantity", unknown_quantity)
    value = cells.numbers("value", problems, allow_empty=False)
    std = np.full(n, np.nan)
    if "std" in cells:
        std = cells.numbers("std", problems, allow_empty=True)
        problems.first(std < 0, "std", lambda r: f"std = {cells.cell('std', r)} is negative")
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
        if spec.positive:
            problems.first(
                values <= 0, name,
                lambda r, name=name, unit=spec.unit: f"{name} = {cells.cell(name, r)} {unit} "
                "must be > 0",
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
    if model == "jet_injector":
        _check_jet_input(experiment_code, quantity, condition_values, experiment, problems)
    problems.raise_first()

    # Canonical frame.
    data: dict[str, Any] = {"model": model_cells, "experiment": experiment}
    for name in conditions_spec:
        if name in condition_values:
            data[name] = condition_values[name]
    data.update({"quantity": quantity, "time_ms": time_ms, "value": value, "std": std})
    for name in columns:
        if name not in data and name not in _STANDARD:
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


def _check_jet_input(experiment_code, quantity, condition_values, experiment, problems) -> None:
    """A jet experiment needs an input: a voltage trace, or both step conditions (spec)."""
    has_voltage = np.zeros(experiment_code.max() + 1, dtype=bool)
    has_voltage[experiment_code[quantity == "voltage"]] = True
    needs_step = ~has_voltage[experiment_code]
    for name in ("step_voltage_V", "step_duration_ms"):
        values = condition_values.get(name, np.full(len(experiment_code), np.nan))
        problems.first(
            needs_step & np.isnan(values), name,
            lambda r, name=name: f"{name} is empty but experiment {experiment[r]} has no voltage "
            "trace; without one its input is the step given by step_voltage_V and "
            "step_duration_ms",
        )


# --------------------------------------------------------------------------------------------
# Writing


def _format_number(x: float) -> str:
    """Shortest text that reads back to the same float (repr), ``9.0`` as ``9``; NaN as empty."""
    return _format_numbers([x])[0]


def _format_numbers(values: Iterable[float]) -> list[str]:
    texts = [repr(float(x)) for x in values]
    return ["" if t == "nan" else t[:-2] if t.endswith(".0") else t for t in texts]


def _format_extra(x: Any) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return ""
    return str(x)
