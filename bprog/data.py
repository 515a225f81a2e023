"""Data for learning: named columns, read from CSV files or taken from arrays.

A :class:`Data` is a set of equally long columns (numpy arrays) with a source
name and a way to say where each row came from (``log.csv:17`` for a CSV
file, ``<data> row 16`` for arrays), so that every error about a value names
its file, line and column. :func:`as_data` accepts a CSV path, a numpy
structured array, or any mapping of column name to array -- including a
pandas DataFrame, which is read through ``keys()`` and ``[name]`` without
bprog importing pandas.

CSV files have a header line naming the columns; extra columns are ignored
when only some are asked for. Parsing is done by ``numpy.loadtxt`` (a C
parser), a chunk of lines at a time; a slow pass over the text runs only to
locate a malformed line when numpy refuses the chunk.
"""

from __future__ import annotations

import csv
import itertools
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Callable, Iterator, Mapping, Sequence, cast

import numpy as np

from .errors import DataError, EvidenceError, LimitError, shown, shown_name
from .files import BOM, FilePolicy, decode_utf8
from .headers import column_shown, columns_text, header_fits
from .limits import Limits, over
from .syntax import repeated
from .variables import Variable

CHUNK_LINES = 1 << 18
CHUNK_BYTES = 8 << 20  # a chunk also ends after this many bytes: its tables stay small whatever the lines
TEXT_TABLE_BYTES = 64 << 20  # a chunk of text is read as a fixed-width table only if that stays this small
Locator = Callable[[int], str]  # row number (0-based) -> "file.csv:17" or "<data> row 16"


@dataclass(frozen=True, eq=False)
class Data:
    """Named columns of equal length; ``locate(row)`` names where a row came from.

    :param columns: the columns by name (each made a numpy array).
    :param source: where the data came from, for messages (a file name).
    :param locate: names where a row came from (``file line N``); default ``source row N``.
    :raises DataError: if the columns have different lengths.
    """

    columns: Mapping[str, np.ndarray]
    source: str = "<data>"
    locate: Locator = None  # type: ignore[assignment]  # None: ``SOURCE row N``, made by __post_init__

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", {str(n): np.asarray(c) for n, c in self.columns.items()})
        lengths = {name: len(col) for name, col in self.columns.items()}
        if len(set(lengths.values())) > 1:
            listed = ", ".join(f"{n}: {k}" for n, k in lengths.items())
            raise DataError(f"{self.source}: columns have different lengths ({listed})")
        if self.locate is None:
            object.__setattr__(self, "locate", RowLocator(self.source))

    @property
    def rows(self) -> int:
        """The number of rows."""
        return len(next(iter(self.columns.values()))) if self.columns else 0

    @property
    def names(self) -> tuple[str, ...]:
        """The column names, in order."""
        return tuple(self.columns)

    def column(self, name: str) -> np.ndarray:
        """The column ``name``.

        :param name: a column name.
        :returns: its values.
        :raises DataError: if there is no such column (the message lists those there are).
        """
        try:
            return self.columns[name]
        except KeyError:
            raise DataError(f"{self.source}: no column {shown(name)}; "
                            f"columns: {columns_text(list(self.columns))}") from None

    def require(self, names: Sequence[str], purpose: str = "") -> None:
        """A DataError naming the first of ``names`` that is not a column.

        :param names: the columns needed.
        :param purpose: what needs them, named in the error.
        :raises DataError: if one is missing.
        """
        missing = [n for n in names if n not in self.columns]
        if missing:
            why = f" (needed by {purpose})" if purpose else ""
            raise DataError(f"{self.source}: missing column {shown(missing[0])}{why}; "
                            f"columns: {columns_text(list(self.columns))}")

    def take(self, rows: slice | np.ndarray) -> "Data":
        """A subset of the rows, keeping their locations.

        :param rows: a slice, a boolean mask or row numbers.
        :returns: the rows picked, as a new :class:`Data`.
        """
        picked = np.arange(self.rows)[rows]
        columns = {name: col[picked] for name, col in self.columns.items()}
        return Data(columns, self.source, MappedLocator(self.locate, picked))

    def split(self, at: int) -> tuple["Data", "Data"]:
        """The first ``at`` rows and the rest (e.g. training and held-out data).

        :param at: the number of rows in the first part.
        :returns: the two parts.
        """
        return self.take(slice(0, at)), self.take(slice(at, None))


@dataclass(frozen=True)
class RowLocator:
    source: str

    def __call__(self, row: int) -> str:
        return f"{self.source} row {row}"


@dataclass(frozen=True)
class MappedLocator:
    """Locations of derived rows: row i of the new data is row ``rows[i]`` of the parent."""

    parent: Locator
    rows: np.ndarray

    def __call__(self, row: int) -> str:
        return self.parent(int(self.rows[row]))


@dataclass(frozen=True)
class LineLocator:
    """Rows of a CSV file: row i sits on ``lines[i]`` (1-based), or ``first + i``."""

    path: str
    first: int
    lines: np.ndarray | None = None

    def __call__(self, row: int) -> str:
        line = int(self.lines[row]) if self.lines is not None else self.first + row
        return f"{self.path}:{line}"


# -- from Python objects --------------------------------------------------
DataLike = Any  # Data | str | Path | numpy structured array | mapping name -> array


def as_data(data: DataLike, columns: Sequence[str] | None = None, purpose: str = "") -> Data:
    """A :class:`Data` from a CSV path, a structured array, or a mapping of name -> array.

    :param data: a :class:`Data` (returned as it is), a CSV file's path, a numpy structured array, or a
        mapping of column names to arrays (a pandas DataFrame is one).
    :param columns: the columns read from a CSV file (the others are ignored).
    :param purpose: what the data is for, named in the error for a missing column.
    :returns: the data.
    :raises DataError: if the data cannot be read (an unstructured array, a column that is not 1-D, a bad
        CSV file).
    :raises FileError: if a CSV file cannot be read.
    """
    if isinstance(data, Data):
        return data
    if isinstance(data, (str, Path)):
        return read_csv(data, columns, purpose)
    if isinstance(data, np.ndarray):
        if data.dtype.names is None:
            raise DataError("a numpy array given as data must be structured (with named fields)")
        return Data({name: np.asarray(data[name]).reshape(-1) for name in data.dtype.names}, "<array>")
    if hasattr(data, "keys") and hasattr(data, "__getitem__"):
        return Data({str(name): _column(data[name], str(name)) for name in data.keys()}, "<data>")
    raise DataError(f"cannot read data from a {type(data).__name__}; give a CSV path, a numpy structured array "
                    "or a mapping of column names to arrays (e.g. a pandas DataFrame)")


def _column(values: Any, name: str) -> np.ndarray:
    arr = np.asarray(values)
    if arr.ndim != 1:
        raise DataError(f"<data>: column {name!r} must be one-dimensional, got shape {arr.shape}")
    return arr


# -- CSV ------------------------------------------------------------------
def read_csv(path: str | Path, columns: Sequence[str] | None = None, purpose: str = "",
             files: FilePolicy | None = None, rename: Mapping[str, str] | None = None) -> Data:
    """All rows of a CSV file as one :class:`Data` (its chunks from :func:`iter_csv`, joined).

    :param path: the CSV file (UTF-8, a header line, then one record a line).
    :param columns: the columns read (default: all).
    :param purpose: what the data is for, named in the error for a missing column.
    :param files: the file policy to open it with (default: any regular file, within the default limits).
    :param rename: header names as in the file, mapped to the names used here.
    :returns: the data; each row locates itself as ``file line N``.
    :raises DataError: if a column asked for is missing or a line is malformed (the file and line named).
    :raises FileError: if the file cannot be read.
    :raises LimitError: if the file, a line or a field is larger than a limit.
    """
    chunks = list(iter_csv(path, columns, purpose=purpose, files=files, rename=rename))
    if len(chunks) == 1:
        return chunks[0]
    merged = {name: _concatenate([c.columns[name] for c in chunks]) for name in chunks[0].columns}
    lines = np.concatenate([_lines_of(c) for c in chunks])
    return Data(merged, str(path), LineLocator(str(path), int(lines[0]), lines))


def _concatenate(parts: list[np.ndarray]) -> np.ndarray:
    """One column from its chunks; numbers become text if another chunk holds text there, and text is kept as
    Python strings if one chunk's long cells would widen every row of the others."""
    if len({p.dtype.kind in "iuf" for p in parts}) > 1:
        parts = [_text_column(_labels_from_numbers(p).tolist()) if p.dtype.kind in "iuf" else p for p in parts]
    if any(p.dtype.kind in "UO" for p in parts):
        widest = max((p.dtype.itemsize for p in parts if p.dtype.kind == "U"), default=0)
        if any(p.dtype.kind == "O" for p in parts) or sum(map(len, parts)) * widest > TEXT_TABLE_BYTES:
            parts = [p.astype(object) for p in parts]
    return np.concatenate(parts)


def _lines_of(chunk: Data) -> np.ndarray:
    loc = cast(LineLocator, chunk.locate)  # iter_csv makes every chunk with one
    lines = getattr(loc, "lines", None)
    return lines if lines is not None else np.arange(loc.first, loc.first + chunk.rows)


def iter_csv(path: str | Path, columns: Sequence[str] | None = None, chunk_lines: int = CHUNK_LINES,
             purpose: str = "", files: FilePolicy | None = None,
             rename: Mapping[str, str] | None = None) -> Iterator[Data]:
    """The rows of a CSV file as successive :class:`Data` chunks of at most ``chunk_lines`` rows.

    The file is opened through ``files`` (default: any regular file, within the
    default limits); it is UTF-8 text, with or without a byte-order mark.

    :param path: the CSV file.
    :param columns: the columns read (default: all).
    :param chunk_lines: the most rows in one chunk.
    :param purpose: what the data is for, named in the error for a missing column.
    :param files: the file policy to open it with.
    :param rename: header names as in the file, mapped to the names used here.
    :returns: an iterator over the chunks, read as it advances.
    :raises DataError: if a column asked for is missing or a line is malformed.
    :raises FileError: if the file cannot be read.
    :raises LimitError: if the file, a line or a field is larger than a limit.
    """
    files = files or FilePolicy()
    name = str(path)
    with files.open(path, "data_bytes", "data") as handle:
        lines = _Lines(handle, name, files.limits)
        header, header_line = _read_header(lines, name)
        if rename:
            header = [rename.get(c, c) for c in header]
        wanted = _wanted_columns(header, columns, name, purpose, lambda: header_fits(header, lines.next))
        rows = 0
        while True:
            first = lines.number + 1
            chunk_text = lines.chunk(chunk_lines)
            if not chunk_text:
                break
            chunk = _parse_chunk(chunk_text, first, header, wanted, name, files.limits)
            if chunk.rows:
                rows += chunk.rows
                yield chunk
        if rows == 0:
            raise DataError("the file has a header but no data rows", name, header_line)


class _Lines:
    """The lines of a CSV file, decoded and numbered, none longer than ``limits.csv_line_bytes``.

    The file is read in blocks of ``CHUNK_BYTES``, cut at their last line end:
    a line is never read whole past the limit, and the splitting and decoding
    run in C, a block at a time.
    """

    def __init__(self, handle: BinaryIO, name: str, limits: Limits) -> None:
        self.handle, self.name, self.limits = handle, name, limits
        self.number = 0  # lines handed out so far
        self._lines: list[str] = []  # decoded lines read and not handed out yet, from self._at
        self._at = 0
        self._rest = b""  # the bytes after the last line end read
        self._start = True

    def next(self) -> str | None:
        lines = self.chunk(1)
        return lines[0] if lines else None

    def chunk(self, max_lines: int) -> list[str]:
        """The next lines (at most ``max_lines``, and at most one block's); empty at the end of the file."""
        if self._at >= len(self._lines):
            self._lines, self._at = self._read_block(), 0
        lines = self._lines[self._at:self._at + max_lines]
        self._at += len(lines)
        self.number += len(lines)
        return lines

    def _read_block(self) -> list[str]:
        limit = self.limits.csv_line_bytes
        first = self.number + 1
        while True:  # until a line ends, or the file does
            data = self.handle.read(CHUNK_BYTES)
            if self._start:
                data = data.removeprefix(BOM)  # every spreadsheet writes one
                self._start = False
            data, end = self._rest + data, not data
            cut = len(data) if end else data.rfind(b"\n") + 1
            block, self._rest = data[:cut], data[cut:]
            if len(self._rest) > limit:  # a line that has not ended within the limit
                raise LimitError(over("bytes in one line", None, "csv_line_bytes", limit), self.name,
                                 first + block.count(b"\n"))
            if block or end:
                break
        ends = np.flatnonzero(np.frombuffer(block, np.uint8) == 10)
        lengths = np.diff(ends, prepend=-1) - 1
        if lengths.size and lengths.max() > limit or (end and len(block) - 1 - (ends[-1] if ends.size else -1) > limit):
            row = int(np.argmax(lengths)) if lengths.size and lengths.max() > limit else len(ends)
            raise LimitError(over("bytes in one line", None, "csv_line_bytes", limit), self.name, first + row)
        lines = decode_utf8(block, self.name, first).replace("\r\n", "\n").split("\n")
        if lines[-1] == "":
            lines.pop()  # the text after the last line end
        return lines  # without their line ends


def _read_header(lines: _Lines, name: str) -> tuple[list[str], int]:
    while (text := lines.next()) is not None:
        if text.strip():
            if "\r" in text.rstrip("\r\n"):
                raise DataError("the lines end with a bare carriage return (CR); save the file with LF or CRLF "
                                "line ends", name, lines.number)
            try:
                cells = next(csv.reader([text]))
            except csv.Error as exc:
                raise DataError(f"cannot read the header: {exc}", name, lines.number) from None
            header = [c.strip() for c in cells]
            _check_fields(header, name, lines.number, lines.limits)
            return header, lines.number
    raise DataError("the file is empty (expected a header line naming the columns)", name)


def _check_fields(cells: Sequence[str], name: str, line: int, limits: Limits) -> None:
    for column, cell in enumerate(cells, start=1):
        if len(cell) > limits.csv_field_chars:
            raise LimitError(over(f"characters in cell {column}", len(cell), "csv_field_chars",
                                  limits.csv_field_chars), name, line)


def _rename_hint(missing: str, header: list[str]) -> str:
    """A hint when the file names the column in another case (a koala log writes dir, the map says Dir)."""
    for column in header:
        if column.lower() == missing.lower():
            return f" (the file has {shown_name(column)}: give bprog learn --rename {column}={missing})"
    return ""


def _wanted_columns(header: list[str], columns: Sequence[str] | None, name: str, purpose: str,
                    fits: Callable[[], bool] = lambda: True) -> dict[str, int]:
    twice = repeated(header)
    if twice:
        raise DataError(f"column {column_shown(twice[0])} appears twice in the header", name, 1)
    if columns is None:
        return {c: i for i, c in enumerate(header)}
    position = {c: i for i, c in enumerate(header)}
    missing = [c for c in columns if c not in position]
    if missing:
        why = f" (needed by {purpose})" if purpose else ""
        shown_header = fits()
        raise DataError(f"missing column {shown(missing[0])}{why}; columns: {columns_text(header, fits=shown_header)}"
                        f"{_rename_hint(missing[0], header) if shown_header else ''}", name)
    return {c: position[c] for c in columns}


def _parse_chunk(lines: list[str], first_line: int, header: list[str], wanted: dict[str, int], name: str,
                 limits: Limits) -> Data:
    """One chunk of lines: numbers by numpy's C parser, else text by it, else (to locate a fault) by the csv module."""
    usecols = tuple(wanted.values())
    try:
        table = _loadtxt(lines, usecols, float)
    except ValueError:
        table = None
    if table is None and len(lines) * len(usecols) * 4 * max(map(len, lines)) <= TEXT_TABLE_BYTES:
        try:  # a fixed-width text table: cheap while no line is long
            table = np.char.strip(_loadtxt(lines, usecols, str))
        except ValueError:
            pass
    if table is None:
        return _parse_text_chunk(lines, first_line, len(header), wanted, name, limits)
    _check_widths(lines, first_line, len(header), name)  # numpy reads the columns asked for, not the others
    lines_of_rows = None
    if len(table) != len(lines):  # numpy skipped blank lines: number the rows exactly
        lines_of_rows = np.array([first_line + i for i, text in enumerate(lines) if text.strip()])
    locate = LineLocator(name, first_line, lines_of_rows)
    if table.dtype.kind == "U" and table.size:
        lengths = np.char.str_len(table)
        if lengths.max() > limits.csv_field_chars:
            row, column = np.unravel_index(int(lengths.argmax()), lengths.shape)
            line = int(lines_of_rows[row]) if lines_of_rows is not None else first_line + int(row)
            raise LimitError(over(f"characters in cell {usecols[column] + 1}", int(lengths.max()), "csv_field_chars",
                                  limits.csv_field_chars), name, line)
    columns = {col: _numbers_if_possible(table[:, i]) for i, col in enumerate(wanted)}
    return Data(columns, name, locate)


def _check_widths(lines: list[str], first_line: int, width: int, name: str) -> None:
    """Every row has as many cells as the header (a quoted cell may hold a comma: those lines are parsed)."""
    commas = width - 1
    counts = list(map(str.count, lines, itertools.repeat(",")))
    if min(counts) == max(counts) == commas:
        return
    for offset, text in enumerate(lines):
        if counts[offset] != commas and text.strip():
            found = len(next(csv.reader([text]))) if '"' in text else text.count(",") + 1
            if found != width:
                raise DataError(f"expected {width} cells as in the header, found {found}", name, first_line + offset)


def _loadtxt(lines: list[str], usecols: tuple[int, ...], dtype: type) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*contained no data", category=UserWarning)
        return np.loadtxt(lines, delimiter=",", dtype=dtype, usecols=usecols, comments=None,
                          quotechar='"', ndmin=2, encoding=None)


def _parse_text_chunk(lines: list[str], first_line: int, width: int, wanted: dict[str, int], name: str,
                      limits: Limits) -> Data:
    """A chunk that is not all numbers: read by the csv module, every cell checked, located by line."""
    reader = csv.reader(lines)
    rows: list[list[str]] = []
    row_lines: list[int] = []
    usecols = tuple(wanted.values())
    try:
        for cells in reader:
            if not cells or (len(cells) == 1 and not cells[0].strip()):
                continue  # a blank line, as numpy skips it
            line = first_line + reader.line_num - 1
            if len(cells) != width:
                raise DataError(f"expected {width} cells as in the header, found {len(cells)}", name, line)
            picked = [cells[i].strip() for i in usecols]
            if max(map(len, picked)) > limits.csv_field_chars:
                _check_fields(picked, name, line, limits)
            rows.append(picked)
            row_lines.append(line)
    except csv.Error as exc:
        raise DataError(f"cannot read the line: {exc}", name, first_line + reader.line_num - 1) from None
    columns = {col: _numbers_if_possible(_text_column(list(cells)))
               for col, cells in zip(wanted, zip(*rows))} if rows else {col: np.array([]) for col in wanted}
    return Data(columns, name, LineLocator(name, first_line, np.array(row_lines, dtype=np.int64)))


def _text_column(cells: list[str]) -> np.ndarray:
    """Text cells as a fixed-width array, or as Python strings when a few long cells would make that wide."""
    longest = max(map(len, cells), default=0)
    if longest <= 16 or 4 * longest <= 64 + sum(map(len, cells)) / max(len(cells), 1):
        return np.array(cells, dtype=f"<U{max(longest, 1)}")
    return np.array(cells, dtype=object)


def _numbers_if_possible(column: np.ndarray) -> np.ndarray:
    """A text column of numbers as floats; other text columns stay text."""
    if column.dtype.kind not in "UO":
        return column
    try:
        return column.astype(float)
    except (TypeError, ValueError):
        return column


# -- values to domain indices --------------------------------------------
def to_indices(data: Data, variables: Sequence[Variable]) -> dict[str, np.ndarray]:
    """Each variable's column as domain indices; a value outside a domain is a located DataError."""
    out: dict[str, np.ndarray] = {}
    for var in variables:
        column = data.column(var.name)
        if not var.numeric and column.dtype.kind in "iuf":
            column = _labels_from_numbers(column)
        try:
            out[var.name] = var.indices(column)
        except EvidenceError:
            raise DataError(_bad_value_message(data, var, column)) from None
    return out


def _labels_from_numbers(column: np.ndarray) -> np.ndarray:
    """Numbers read from a file, as the label text they were written as (1.0 -> '1')."""
    as_int = column.astype(np.int64) if column.dtype.kind == "f" and np.all(np.mod(column, 1) == 0) else column
    return as_int.astype(str)


def _bad_value_message(data: Data, var: Variable, column: np.ndarray) -> str:
    row = _first_bad_row(var, column)
    value = column[row]
    value = value.item() if hasattr(value, "item") else value
    if isinstance(value, float) and value.is_integer():
        value = int(value)  # a CSV file's 9 was read as 9.0
    where = f"{data.locate(row)}: column {var.name}"
    if isinstance(value, str) and not value.strip():
        return f"{where}: empty cell; {var.name} takes {var.describe()}"
    if var.numeric and not _is_number_text(value):
        return f"{where}: {shown(value)} is not a number; {var.name} takes {var.describe()}"
    return f"{where}: {shown(value)} is not a value of {var.name}; valid: {var.describe()}"


def _first_bad_row(var: Variable, column: np.ndarray) -> int:
    uniq, inverse = np.unique(column, return_inverse=True)
    ok = np.array([_in_domain(var, v.item() if hasattr(v, "item") else v) for v in uniq], dtype=bool)
    bad = np.flatnonzero(~ok[inverse.reshape(-1)])
    return int(bad[0]) if bad.size else 0


def _in_domain(var: Variable, value: Any) -> bool:
    try:
        var.index(value)
    except EvidenceError:
        return False
    return True


def _is_number_text(value: Any) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True
