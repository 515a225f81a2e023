"""Replay a recorded log as a :class:`~koala.robot.Robot`, for deterministic control-loop tests.

The robot answers ``read_proximity`` (and ``read_ambient`` when the log has
``amb*`` columns) with the logged rows, one row per control step, and keeps
the commands it was sent, so a policy can be re-run on a real robot's trace
and compared with what was done then.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from koala.errors import KoalaError, LogError
from koala.recording import TextFiles, read_log


class ReplayExhausted(KoalaError):
    """The replayed log has no more rows."""


class ReplayRobot:
    """A :class:`~koala.robot.Robot` whose sensors play back a log's ``px0..px15`` rows.

    The wheel commands it is sent are kept in ``commands``, for a test to compare.

    :param log: the log's columns (:func:`read_log`), or its file.
    :param files: the file policy a file is read through.
    :raises LogError: if the log lacks a proximity column, or cannot be read.
    """

    def __init__(self, log: dict[str, np.ndarray] | str | Path, files: TextFiles | None = None) -> None:
        columns = read_log(log, files) if isinstance(log, (str, Path)) else log
        try:
            self._proximity = np.column_stack([columns[f"px{i}"] for i in range(16)]).astype(np.int64)
        except KeyError as exc:
            raise LogError(f"log has no proximity column {exc.args[0]}") from None
        has_ambient = all(f"amb{i}" in columns for i in range(16))
        self._ambient = (
            np.column_stack([columns[f"amb{i}"] for i in range(16)]).astype(np.int64) if has_ambient else None
        )
        self._row = 0
        self.commands: list[tuple[int, int]] = []
        self.closed = False

    def __len__(self) -> int:
        return len(self._proximity)

    def read_proximity(self) -> np.ndarray:
        """The next row's proximity readings (the row read then advances).

        :returns: the 16 readings.
        :raises ReplayExhausted: past the log's last row.
        """
        if self._row >= len(self._proximity):
            raise ReplayExhausted(f"replay log has only {len(self._proximity)} rows")
        row = self._proximity[self._row]
        self._row += 1
        return row.copy()

    def read_ambient(self) -> np.ndarray:
        """The ambient readings of the row last read by :meth:`read_proximity` (the first, before any).

        :returns: the 16 readings.
        :raises LogError: if the log has no ambient columns.
        """
        if self._ambient is None:
            raise LogError("replay log has no ambient columns")
        return self._ambient[max(self._row - 1, 0)].copy()

    def set_speeds(self, left: int, right: int) -> None:
        """Note the command in ``commands``.

        :param left: the left wheel's speed.
        :param right: the right wheel's speed.
        """
        self.commands.append((int(left), int(right)))

    def close(self) -> None:
        """Mark the robot closed (``closed``)."""
        self.closed = True
