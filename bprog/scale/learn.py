"""``bprog learn SPEC --data 'logs/*.csv' [--workers N | --scheduler ADDRESS]``: learn from many files in parallel.

Each file is read by a worker exactly as a serial learn reads it (the
command's own file reader is passed in, so there is one definition of how a
file becomes batches); the worker returns the statistics of each batch
alone, and they are merged here in file order and batch order. Statistics
merge by addition, and adding a batch's statistics to the running total is
what a serial update does, so the learned spec is the serial one, to the bit.
A file's batches never mix with another file's: lagged records pair samples
within one file only.
"""

from __future__ import annotations

import glob
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..errors import BprogError, DataError
from ..learn import Lag, Learning, learning
from ..api import load_any

# (session, path, lag) -> session after the file; it also takes ``progress=`` (a Progress, or None) by keyword
FileReader = Callable[..., Learning]
Parts = tuple[tuple[tuple[Any, tuple[str, ...]], ...], ...]  # per batch, per term: (statistics, sources)


def expand_data(patterns: Sequence[str]) -> list[str]:
    """The files of ``--data`` arguments: a glob pattern stands for its matches in sorted path order."""
    files: list[str] = []
    for pattern in patterns:
        if glob.has_magic(pattern):
            matches = sorted(glob.glob(pattern))
            if not matches:
                raise DataError(f"--data {pattern!r}: no file matches the pattern")
            files += matches
        else:
            files.append(pattern)
    return files


@dataclass(frozen=True, eq=False)
class BatchRecorder(Learning):
    """A session that keeps each batch's statistics apart instead of adding them up (runs on a worker)."""

    parts: Parts = ()

    def update(self, data) -> "BatchRecorder":
        alone = Learning(self.program, self.terms).update(data)  # from this session's empty statistics
        return replace(self, parts=self.parts + (tuple((t.stats, t.sources) for t in alone.terms),))


def file_parts(spec: str, terms: Sequence[str] | None, path: str, given: str, lag: Lag | None,
               read: FileReader) -> Parts:
    """The statistics of each batch of one file, read by ``read`` as a serial learn reads it.

    ``path`` is where the worker reads the file, ``given`` how the user named it: sources and
    messages name it as given, as a serial learn does.
    """
    try:
        empty = learning(load_any(spec), terms)
        recorder = read(BatchRecorder(empty.program, empty.terms), path, lag)
    except BprogError as exc:  # a plain message crosses process boundaries intact
        kind = DataError if isinstance(exc, DataError) else BprogError
        raise kind(str(exc).replace(path, given)) from None
    return tuple(tuple((stats, tuple(s.replace(path, given) for s in sources)) for stats, sources in batch)
                 for batch in recorder.parts)


def merged(session: Learning, parts: Parts) -> Learning:
    """``session`` with each batch's statistics added, in order."""
    for batch in parts:
        other = Learning(session.program, tuple(replace(t, stats=stats, sources=sources)
                                                for t, (stats, sources) in zip(session.terms, batch)))
        session = session.merge(other)
    return session


def learn_files(session: Learning, spec: str, terms: Sequence[str] | None, files: Sequence[str], lag: Lag | None,
                read: FileReader, executor: Executor, window: int = 8) -> Learning:
    """``session`` after every file, each read on ``executor``; merged in file order (at most ``window`` at once)."""
    spec = str(Path(spec).resolve())
    pending = []
    for given in files:  # workers may run in another folder: they read the file by its absolute path
        pending.append(executor.submit(file_parts, spec, terms, str(Path(given).resolve()), given, lag, read))
        if len(pending) >= window:
            session = merged(session, pending.pop(0).result())
    for future in pending:
        session = merged(session, future.result())
    return session
