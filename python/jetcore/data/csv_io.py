"""Reading and writing the tidy CSV (docs/measurements.md) as columns of text, keeping the line
each row came from so that every error can name its file, line and column."""

from __future__ import annotations

import csv
import io
import os
import re
from typing import Any, Iterable, Optional, NoReturn, Sequence

import numpy as np

from jetcore.data.schema import STANDARD, MeasurementError

__all__ = ["read_table", "write_table", "format_number", "format_numbers", "check_header"]

# A character no column name holds: ASCII control characters (CR, NUL, tab, ...) and DEL.
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def read_table(data: bytes, source: str) -> tuple[list[str], dict[str, np.ndarray], np.ndarray]:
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
    _check_header_line(text, source)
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
            source, 1, "model", f"empty file: expected a header row ({','.join(STANDARD)},...)"
        )
    header = [name.strip() for name in rows[keep[0]]]
    check_header(header, source)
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


def _check_header_line(text: str, source: str) -> None:
    """A carriage return inside the header line (outside quotes) of a file with LF line ends: the
    CSV reader would take it for a line end and split the header, so say what it is. (Inside
    quotes it is part of a name, which :func:`check_header` refuses.)"""
    first = text.split("\n", 1)[0].rstrip("\r")
    cr = first.find("\r")
    if "\n" in text and cr >= 0 and first.count('"', 0, cr) % 2 == 0:
        field = first.count(",", 0, cr)
        raise MeasurementError(source, 1, f"#{field + 1}", "a carriage return inside the header line "
                               "(a column name is plain text; line ends are LF or CR LF)")


def check_header(columns: list[str], source: str) -> None:
    """Column names: not empty, printable, each once."""
    seen: dict[str, int] = {}
    for index, name in enumerate(columns):
        if not name:
            raise MeasurementError(source, 1, f"#{index + 1}", "empty column name in the header")
        bad = _CONTROL.search(name)
        if bad:
            raise MeasurementError(source, 1, f"#{index + 1}", f"column name {name!r} holds the control "
                                   f"character {bad.group()!r}; a column name is plain text")
        if name in seen:
            raise MeasurementError(
                source, 1, name,
                f"column appears twice in the header (columns {seen[name] + 1} and {index + 1})",
            )
        seen[name] = index


# --------------------------------------------------------------------------------------------
# Validation: columns of cells -> canonical frame


def format_number(x: float) -> str:
    """Shortest text that reads back to the same float (repr), ``9.0`` as ``9``; NaN as empty."""
    return format_numbers([x])[0]


def format_numbers(values: Iterable[float]) -> list[str]:
    texts = [repr(float(x)) for x in values]
    return ["" if t == "nan" else t[:-2] if t.endswith(".0") else t for t in texts]


def format_extra(x: Any) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return ""
    return str(x)



def write_table(path, columns: Sequence[str], texts: Sequence[Sequence[str]]) -> None:
    """Write columns of cell text as CSV (UTF-8, RFC 4180 ``\\r\\n`` line ends)."""
    with open(os.fspath(path), "w", encoding="utf-8", newline="") as handle:
        # \r\n: Python < 3.13 quotes a cell holding \r only if \r is in the line terminator.
        writer = csv.writer(handle, lineterminator="\r\n")
        writer.writerow(list(columns))
        writer.writerows(zip(*texts))
