"""A validated measurement table of one injector model (:class:`Measurements`), read from the
tidy CSV of docs/measurements.md (:func:`load`) or built from a DataFrame.

One CSV holds many experiments of one injector model, one observation per row, the conditions
repeated on every row::

    model,experiment,pressure_bar,injection_time_ms,quantity,time_ms,value,std
    gas_injector,e001,9,1.00,injected_mass,,1.92,0.06
    gas_injector,e002,9,1.05,current,0.000,0.000,

Units are fixed by the quantity and by the condition column (the model's vocabulary); times are
in ms from the start of the electrical pulse. Loading is strict: every problem raises
:class:`MeasurementError` whose message is one line ``FILE:LINE: column COL: what is wrong``
(LINE is 1-based and counts the header), and nothing is guessed. Columns of the user's own
(prefix ``x_``) are kept as text and ignored. Entirely blank lines are skipped (they still count
for line numbers).

The frame is in a canonical column order: ``model, experiment, <condition columns present in
the file>, quantity, time_ms, value, std, <user columns in file order>``. ``time_ms`` and
``std`` are always present (NaN = empty cell: a scalar row, or an unknown std); an empty
optional condition cell is NaN and means "default". :meth:`Measurements.write_csv` writes that
frame back in the same format with repr precision, so ``load(write(load(f)))`` reproduces the
frame exactly.
"""

from __future__ import annotations

import os
from typing import Callable, Iterable, NamedTuple, Optional, Union

import numpy as np
import pandas as pd

from jetcore.data import schema
from jetcore.data.csv_io import check_header, format_extra, format_numbers, read_table, write_table
from jetcore.data.schema import STANDARD
from jetcore.data.validate import validate

__all__ = ["Measurements", "Trace", "load"]

PathLike = Union[str, "os.PathLike[str]"]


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
    """Read and validate a measurement CSV; see :meth:`Measurements.read_csv`. The name of a
    bundled dataset (``"gas_eddy_lag"``, see ``jetcore datasets``) works too."""
    return Measurements.read_csv(resolve(path))


def resolve(path: PathLike) -> str:
    """``path``, or the bundled dataset of that name when no such file exists."""
    if not isinstance(path, (str, os.PathLike)) or isinstance(os.fspath(path), bytes):
        raise TypeError(f"path must be a file path (str or os.PathLike) or a bundled dataset's name, "
                        f"got {type(path).__name__}")
    name = os.fspath(path)
    if not os.path.exists(name) and os.sep not in name and not name.endswith(".csv"):
        from importlib import resources

        candidate = resources.files("jetcore.data") / "bundled" / f"{name}.csv"
        if candidate.is_file():
            return str(candidate)
    return name


class Measurements:
    """A validated measurement table of one injector model.

    Build it with :func:`load` / :meth:`read_csv` or :meth:`from_frame`; both apply the same
    validation. The object is immutable: :attr:`frame` returns a copy.
    """

    # -- construction -------------------------------------------------------------------------

    def __init__(self, frame: pd.DataFrame, source: str = "<frame>") -> None:
        """Validate a DataFrame laid out like the CSV; the same as :meth:`from_frame`."""
        if not isinstance(frame, pd.DataFrame):
            raise TypeError(f"frame must be a pandas DataFrame laid out like the CSV, got {type(frame).__name__}")
        columns = [str(c).strip() for c in frame.columns]
        check_header(columns, source)
        table = {name: frame.iloc[:, i].to_numpy() for i, name in enumerate(columns)}
        lines = np.arange(2, len(frame) + 2)  # the lines write_csv would put the rows on
        validated, model = validate(columns, table, lines, source, all_text=False)
        self._set(validated, model, source, lines)

    @classmethod
    def read_csv(cls, path: PathLike) -> "Measurements":
        """Read the canonical tidy CSV at ``path`` (UTF-8, optional BOM).

        Raises :class:`MeasurementError` naming file, line and column for any bad content, and
        ``OSError`` if the file cannot be opened.
        """
        source = os.fspath(path)
        with open(source, "rb") as handle:
            data = handle.read()
        columns, table, lines = read_table(data, source)
        frame, model = validate(columns, table, lines, source, all_text=True)
        return cls._trusted(frame, model, source, lines)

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
    def _trusted(cls, frame: pd.DataFrame, model: str, source: str, lines: np.ndarray) -> "Measurements":
        """Wrap a frame that is already valid (a validated one, or whole experiments of it) with
        the line each of its rows came from."""
        self = object.__new__(cls)
        self._set(frame, model, source, lines)
        return self

    def _set(self, frame: pd.DataFrame, model: str, source: str, lines: np.ndarray) -> None:
        self._frame = frame.reset_index(drop=True)
        self._lines = np.asarray(lines, dtype=np.int64)  # for messages about a row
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
        conditions = schema.conditions(self._model)
        texts = []
        for name in frame.columns:
            column = frame[name].to_numpy(dtype=object)
            if name in ("model", "experiment", "quantity"):
                texts.append([str(x) for x in column])
            elif name in STANDARD or name in conditions:
                texts.append(format_numbers(column.tolist()))
            else:
                texts.append([format_extra(x) for x in column])
        write_table(path, list(frame.columns), texts)

    # -- reading the data ---------------------------------------------------------------------

    @property
    def frame(self) -> pd.DataFrame:
        """A copy of the validated table (canonical column order, see the module docstring)."""
        return self._frame.copy()

    @property
    def model(self) -> str:
        """The model the table belongs to (``'gas_injector'``, ``'jet_injector'``)."""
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
        """The model's conditions for ``experiment``, defaults applied (units in the names).

        gas_injector: ``pressure_bar``, ``injection_time_ms``, ``supply_voltage_V`` (default 13),
        ``temperature_K`` (default 293). jet_injector: ``step_voltage_V`` and
        ``step_duration_ms`` when the experiment has no voltage trace; without them when it has
        one (a condition that an input trace replaces is not the experiment's input then).
        """
        if self._conditions is None:
            self._conditions = self._all_conditions()
        try:
            return dict(self._conditions[experiment])
        except KeyError:
            raise KeyError(f"no experiment {experiment!r} in {self._source}") from None

    def line_of(self, experiment: str) -> int:
        """The line of the experiment's first row (in the file, or where :meth:`write_csv` would put
        it), for messages about the experiment."""
        rows = np.flatnonzero(self._frame["experiment"].to_numpy() == experiment)
        if rows.size == 0:
            raise KeyError(f"no experiment {experiment!r} in {self._source}")
        return int(self._lines[rows[0]])

    def voltage_trace(self, experiment: str) -> Optional[Trace]:
        """The measured drive voltage (V over ms) of an experiment, or None if it has none."""
        if "voltage" not in schema.input_quantities(self._model):
            owner = schema.owner_of("voltage")
            raise ValueError(f"{self._model} tables have no voltage input trace (voltage traces belong to {owner} tables)")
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
        allowed = schema.conditions(self._model)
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
        mask = self._frame["experiment"].isin(keep).to_numpy()
        return Measurements._trusted(self._frame[mask], self._model, self._source, self._lines[mask])

    def __len__(self) -> int:
        """Number of observations (rows)."""
        return len(self._frame)

    def __repr__(self) -> str:
        counts = []
        for quantity in self.quantities():
            rows = self._frame[self._frame["quantity"] == quantity]
            if schema.quantities(self._model)[quantity].kind == "scalar":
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
        known = schema.quantities(self._model)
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
        specs = schema.conditions(self._model)
        with_input = {q: set(frame.loc[frame["quantity"] == q, "experiment"])
                      for q in {s.replaced_by_input for s in specs.values()} if q is not None}
        out = {}
        for _, row in first.iterrows():
            values = {}
            for name, spec in specs.items():
                if spec.replaced_by_input is not None and row["experiment"] in with_input[spec.replaced_by_input]:
                    continue
                value = row[name] if name in frame.columns else float("nan")
                if np.isnan(value):
                    value = spec.default
                if value is not None:
                    values[name] = float(value)
            out[row["experiment"]] = values
        return out


