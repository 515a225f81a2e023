"""Recorders of a run, one record (column name -> value) per control step, and reading logs back.

* :class:`CsvRecorder`: a CSV log, flushed as written. A crash loses at most
  the row being written. Columns are fixed by the first record (or given up
  front); a later record with other columns is an error, so a log never
  silently changes shape. :func:`read_log` reads it back as columns.
* :class:`MemoryRecorder`: keeps the records, as numpy columns on demand.
* :class:`TeeRecorder`: writes each record to several recorders at once.
* :class:`Run`: a recorded run read back whole (from a CSV log or an MCAP recording), for converting and viewing.

The control loop takes any :class:`Recorder`.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Protocol

import numpy as np

from koala.errors import LogError


class TextSink(Protocol):
    """What a CSV log writes to: an open text file, or bprog's output (``bprog.outputs.open_stream``)."""

    def write(self, data: str, /) -> int: ...

    def flush(self) -> None: ...

    def close(self) -> None: ...

    @property
    def closed(self) -> bool: ...


class Recorder(Protocol):
    """Where the control loop writes each step's record."""

    def write(self, record: Mapping[str, object]) -> None:
        """Take one step's record.

        :param record: column name -> value for one step.
        """


class MemoryRecorder:
    """Keeps every record; :meth:`columns` turns them into numpy columns."""

    def __init__(self) -> None:
        self.records: list[dict[str, object]] = []

    def write(self, record: Mapping[str, object]) -> None:
        """Keep a copy of the record.

        :param record: column name -> value for one step.
        """
        self.records.append(dict(record))

    def columns(self) -> dict[str, np.ndarray]:
        """The records as columns, named as the first record's keys (empty for no records).

        :returns: one numpy array per column.
        """
        if not self.records:
            return {}
        names = list(self.records[0])
        return {name: np.array([r[name] for r in self.records]) for name in names}


class TeeRecorder:
    """Writes each record to every recorder given (e.g. memory and a flushed CSV log); ``None`` is skipped."""

    def __init__(self, *recorders: Recorder | None) -> None:
        self.recorders = [r for r in recorders if r is not None]

    def write(self, record: Mapping[str, object]) -> None:
        """Write the record to each recorder, in order.

        :param record: column name -> value for one step.
        """
        for recorder in self.recorders:
            recorder.write(record)


class CsvRecorder:
    """Write records (mappings of column name to value) to a CSV file, flushing each.

    :param target: a file path (opened, and closed by :meth:`close`) or an open text file (left open).
    :param fieldnames: the columns, in order (default: the first record's keys).
    :param opener: opens a path given as ``target`` (the builtin ``open`` for writing if None).
    :raises OSError: if the path cannot be opened for writing.
    """

    def __init__(self, target: str | Path | IO[str], fieldnames: Sequence[str] | None = None,
                 opener: Callable[[str | Path], TextSink] | None = None) -> None:
        """``opener`` opens a path given as ``target`` (the builtin ``open`` for writing if None); a caller
        that may import bprog passes ``bprog.outputs.open_stream``, which never replaces a device by a file."""
        if isinstance(target, (str, Path)):
            self._file: TextSink = opener(target) if opener is not None else \
                open(target, "w", newline="", encoding="utf-8")  # noqa: SIM115 - closed in close()
            self._owned = True
        else:
            self._file = target
            self._owned = False
        self.fieldnames: tuple[str, ...] | None = tuple(fieldnames) if fieldnames is not None else None
        self._writer: csv.writer | None = None  # type: ignore[valid-type]
        self.rows = 0

    def write(self, record: Mapping[str, object]) -> None:
        """Append one row and flush it to the file.

        :param record: column name -> value for one step.
        :raises ValueError: if the record's columns differ from the log's.
        """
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
        """Close the file, if this recorder opened it."""
        if self._owned and not self._file.closed:
            self._file.close()

    def __enter__(self) -> CsvRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _format(value: object) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(int(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return repr(value) if math.isfinite(value) else str(value)
    return str(value)


@dataclass(frozen=True)
class Run:
    """A recorded run: its log's columns in order and one record per step (as the CSV log holds them), and what
    only an MCAP recording holds: each step's log time (ns), belief and decision (JSON payloads, or None) and the
    arena (a ``foxglove.SceneUpdate`` payload). ``closed``: the recording was finished (an MCAP file stopped by a
    crash has its complete steps but no summary)."""

    source: str
    columns: tuple[str, ...]
    records: tuple[Mapping[str, object], ...]
    log_times: tuple[int, ...] | None = None
    beliefs: tuple[Mapping[str, object] | None, ...] | None = None
    decisions: tuple[Mapping[str, object] | None, ...] | None = None
    arena: Mapping[str, object] | None = None
    closed: bool = True

    def __len__(self) -> int:
        return len(self.records)


class TextFiles(Protocol):
    """What reads a user's file as text: ``bprog.FilePolicy`` (regular files only, within their size limit).

    The robot layer never imports bprog, so the policy is handed in by whoever holds it.
    """

    def read_text(self, path: str | Path, limit: str, what: str = "file") -> str: ...


def read_log(source: str | Path | IO[str], files: TextFiles | None = None) -> dict[str, np.ndarray]:
    """Read a CSV log back as columns: integer, float or string arrays by content.

    :param source: a CSV file's path, or an open text file.
    :param files: the file policy a path is read through (``bprog.FilePolicy.make(allow, limits)``; its
        ``data_bytes`` limit applies, and only a regular file is read). Without one, a path is read as given.
    :returns: the columns by name.
    :raises LogError: if the log has no header or a row has the wrong number of fields.
    :raises OSError: if the file cannot be read (``bprog.FileError`` through a file policy).
    """
    if isinstance(source, (str, Path)):
        text = files.read_text(source, "data_bytes", "log") if files is not None \
            else Path(source).read_text(encoding="utf-8")
    else:
        text = source.read()
    header, rows = csv_rows(text)
    columns = list(zip(*rows)) if rows else [()] * len(header)
    return {name: _column(values) for name, values in zip(header, columns)}


def csv_rows(text: str, source: str | None = None) -> tuple[list[str], list[list[str]]]:
    """The header and the rows of a CSV log, each row as long as the header (else a located LogError).

    ``source``: the file's name, which the errors start with (without it they say "log")."""
    empty, line = ("empty log", "log line") if source is None else (f"{source}: empty file", f"{source} line")
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader)
        rows = list(reader)
    except StopIteration:
        raise LogError(f"{empty}: no header row") from None
    except csv.Error as exc:
        raise LogError(f"{line} {reader.line_num}: {exc}") from None
    for number, row in enumerate(rows, start=2):
        if len(row) != len(header):
            raise LogError(f"{line} {number}: {len(row)} fields, header has {len(header)}")
    return header, rows


def _column(values: Sequence[str]) -> np.ndarray:
    for kind in (int, float):
        try:
            return np.array([kind(v) for v in values], dtype=np.int64 if kind is int else float)
        except ValueError:
            continue
    return np.array(values, dtype=str)
