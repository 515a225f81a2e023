"""Recorders of a run, one record (column name -> value) per control step, and reading logs back.

* :class:`CsvRecorder`: a CSV log, flushed as written. A crash loses at most
  the row being written. Columns are fixed by the first record (or given up
  front); a later record with other columns is an error, so a log never
  silently changes shape. :func:`read_log` reads it back as columns.
* :class:`MemoryRecorder`: keeps the records, as numpy columns on demand.
* :class:`TeeRecorder`: writes each record to several recorders at once.

The control loop takes any :class:`Recorder`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Protocol

import numpy as np

from koala.errors import LogError


class Recorder(Protocol):
    """Where the control loop writes each step's record."""

    def write(self, record: Mapping[str, object]) -> None: ...


class MemoryRecorder:
    """Keeps every record; :meth:`columns` turns them into numpy columns."""

    def __init__(self) -> None:
        self.records: list[dict[str, object]] = []

    def write(self, record: Mapping[str, object]) -> None:
        self.records.append(dict(record))

    def columns(self) -> dict[str, np.ndarray]:
        if not self.records:
            return {}
        names = list(self.records[0])
        return {name: np.array([r[name] for r in self.records]) for name in names}


class TeeRecorder:
    """Writes each record to every recorder given (e.g. memory and a flushed CSV log); ``None`` is skipped."""

    def __init__(self, *recorders: Recorder | None) -> None:
        self.recorders = [r for r in recorders if r is not None]

    def write(self, record: Mapping[str, object]) -> None:
        for recorder in self.recorders:
            recorder.write(record)


class CsvRecorder:
    """Write records (mappings of column name to value) to a CSV file, flushing each."""

    def __init__(self, target: str | Path | IO[str], fieldnames: Sequence[str] | None = None) -> None:
        if isinstance(target, (str, Path)):
            self._file: IO[str] = open(target, "w", newline="", encoding="utf-8")  # noqa: SIM115 - closed in close()
            self._owned = True
        else:
            self._file = target
            self._owned = False
        self.fieldnames: tuple[str, ...] | None = tuple(fieldnames) if fieldnames is not None else None
        self._writer: csv.writer | None = None  # type: ignore[valid-type]
        self.rows = 0

    def write(self, record: Mapping[str, object]) -> None:
        """Append one row and flush it to the file."""
        if self.fieldnames is None:
            self.fieldnames = tuple(record)
        if self._writer is None:
            self._writer = csv.writer(self._file, lineterminator="\n")
            self._writer.writerow(self.fieldnames)
        if set(record) != set(self.fieldnames):
            missing = sorted(set(self.fieldnames) - set(record))
            extra = sorted(set(record) - set(self.fieldnames))
            raise ValueError(f"record columns differ from the log's: missing {missing}, unexpected {extra}")
        self._writer.writerow([_format(record[name]) for name in self.fieldnames])
        self._file.flush()
        self.rows += 1

    def close(self) -> None:
        if self._owned and not self._file.closed:
            self._file.close()

    def __enter__(self) -> CsvRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _format(value: object) -> str:
    if value is None:  # a reading that is missing (a sensor dropout): an empty cell
        return ""
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


class TextFiles(Protocol):
    """What reads a user's file as text: ``bprog.FilePolicy`` (regular files only, within their size limit).

    The robot layer never imports bprog, so the policy is handed in by whoever holds it.
    """

    def read_text(self, path: str | Path, limit: str, what: str = "file") -> str: ...


def read_log(source: str | Path | IO[str], files: TextFiles | None = None) -> dict[str, np.ndarray]:
    """Read a CSV log back as columns: integer, float or string arrays by content.

    ``files``: the file policy a path is read through (``bprog.FilePolicy.make(allow, limits)``; its
    ``data_bytes`` limit applies, and only a regular file is read). Without one, a path is read as given.
    """
    if isinstance(source, (str, Path)):
        text = files.read_text(source, "data_bytes", "log") if files is not None \
            else Path(source).read_text(encoding="utf-8")
    else:
        text = source.read()
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
    except StopIteration:
        raise LogError("empty log: no header row") from None
    rows = list(reader)
    for number, row in enumerate(rows, start=2):
        if len(row) != len(header):
            raise LogError(f"log line {number}: {len(row)} fields, header has {len(header)}")
    columns = list(zip(*rows)) if rows else [()] * len(header)
    return {name: _column(values) for name, values in zip(header, columns)}


def _column(values: Sequence[str]) -> np.ndarray:
    for kind in (int, float):
        try:
            return np.array([kind(v) for v in values], dtype=np.int64 if kind is int else float)
        except ValueError:
            continue
    return np.array(values, dtype=str)
