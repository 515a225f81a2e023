"""A recorded run as a file: a CSV log or an MCAP recording, chosen by the file's suffix, read back whole.

Reading a CSV log keeps each cell as its text says, so that writing it back gives the same text: an
integer as an int, a float whose shortest form is the cell as a float, anything else as the text. So a CSV
log converted to MCAP and back is the same file, and an MCAP recording converted to CSV and back holds the
same messages (not its beliefs and decisions, which the CSV log has no column for).
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path
from typing import Protocol

from koala.errors import LogError
from koala.mcap_log import PROXIMITY_COLUMNS
from koala.recording import CsvRecorder, Run, csv_rows

KINDS = (".csv", ".mcap")
_INTEGER = re.compile(r"0|-?[1-9][0-9]*")


class BinaryFiles(Protocol):
    """What reads a user's file: ``bprog.FilePolicy`` (a regular file within its size limit)."""

    def read_bytes(self, path: str | Path, limit: str, what: str = "file") -> bytes: ...


def kind_of(path: str | Path, what: str = "recording") -> str:
    """``.csv`` or ``.mcap``, by the file's suffix; any other is an error naming the valid ones."""
    suffix = Path(path).suffix.lower()
    if suffix not in KINDS:
        raise LogError(f"{path}: a {what} is a CSV log (.csv) or an MCAP recording (.mcap), not {suffix or 'a file without suffix'}")
    return suffix


def read_run(path: str | Path, files: BinaryFiles, partial: bool = False) -> Run:
    """The run in ``path`` (read through ``files``, its ``data_bytes`` limit applying), checked whole."""
    kind = kind_of(path)
    data = files.read_bytes(path, "data_bytes", "recording")
    if kind == ".mcap":
        from koala.mcap_log import read_mcap

        return read_mcap(data, str(path), partial)
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise LogError(f"{path}: byte {exc.start} is not UTF-8 text: not a CSV log") from None
    return csv_run(text, str(path))


def cell(text: str) -> object:
    """A CSV cell as the value it writes back as: int, float (in its shortest form), or the text itself."""
    if _INTEGER.fullmatch(text):
        return int(text)
    try:
        value = float(text)
    except ValueError:
        return text
    return value if math.isfinite(value) and repr(value) == text else text


def csv_run(text: str, source: str) -> Run:
    """A CSV log as a run: it must have t and the 16 proximity readings, integers 0..1023."""
    header, rows = csv_rows(text, source)
    if not rows:
        raise LogError(f"{source}: the log has a header but no step")
    missing = [c for c in ("t", *PROXIMITY_COLUMNS) if c not in header]
    if missing or len(set(header)) != len(header):
        what = f"no column {', '.join(missing)}" if missing else "a column named twice"
        raise LogError(f"{source}: a koala run's log has the columns t and px0..px15, once each; this one has {what}")
    records = tuple(dict(zip(header, map(cell, row))) for row in rows)
    for line, record in enumerate(records, start=2):
        check_step(record, f"{source} line {line}")
    return Run(source, tuple(header), records)


def check_step(record: dict[str, object], where: str) -> None:
    """A step's time is a number >= 0 and its readings integers 0..1023 (else a located LogError)."""
    t = record["t"]
    if not isinstance(t, (int, float)) or t < 0:
        raise LogError(f"{where}: t is {t!r}, not a time in seconds (a number >= 0)")
    for name in PROXIMITY_COLUMNS + tuple(f"amb{i}" for i in range(16) if f"amb{i}" in record):
        value = record[name]
        if not isinstance(value, int) or not 0 <= value <= 1023:
            raise LogError(f"{where}: {name} is {value!r}, not a reading (an integer 0..1023)")


def csv_text(run: Run) -> str:
    """The run as its CSV log."""
    out = io.StringIO()
    recorder = CsvRecorder(out, run.columns)
    for record in run.records:
        recorder.write(record)
    return out.getvalue()
