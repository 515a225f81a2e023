"""The one progress reporter of bprog and koala: long work says how far it is, on a terminal only.

::

    with Progress("bprog learn", unit="rows") as bar:      # no total: a counter
        for chunk in chunks:
            bar.advance(chunk.rows)

    with Progress("koala sweep", total=20, unit="seeds done", done=3) as bar:   # 3 reused
        bar.advance(note="(3 reused), 2 running")

``enabled=None`` (the default) shows progress only when the stream (stderr by
default) is a terminal, so a pipe, a log file or a test's captured output stays
clean; ``enabled=False`` is ``--quiet``. On a terminal one line is redrawn at
most ten times a second; a stream that is not a terminal but was asked for
progress (``enabled=True``) gets one plain line per step instead, so a log
holds no carriage returns. The clock only formats what is shown: nothing
measured here changes a result.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]

REDRAW_SECONDS = 0.1
BAR_WIDTH = 28


class Progress:
    """Progress of one long piece of work; ``total=None`` for work of unknown size (a counter, no bar).

    ``done`` counts work finished before this run (reused results): it is shown
    but not used to estimate the time left.
    """

    def __init__(self, label: str, total: int | None = None, *, unit: str = "", done: int = 0,
                 stream: TextIO | None = None, enabled: bool | None = None) -> None:
        self.label, self.total, self.unit = label, total, unit
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = _is_terminal(self.stream) if enabled is None else enabled
        self.terminal = _is_terminal(self.stream)
        self.done = self.skipped = done
        self.note = ""
        self.start = time.perf_counter()
        self._last = float("-inf")

    def __enter__(self) -> "Progress":
        if self.terminal:
            self._draw(force=True)
        return self

    def __exit__(self, *exc: object) -> None:
        if exc[0] is None and self.total is not None:
            self.done = self.total
        if self.enabled and self.terminal:
            self._draw(force=True)
            self.stream.write("\n")
            self.stream.flush()

    def advance(self, n: int = 1, note: str | None = None) -> None:
        """``n`` more units done; ``note`` replaces the words shown after the count."""
        self.done += n
        if self.total is not None:
            self.done = min(self.done, self.total)
        if note is not None:
            self.note = note
        if self.terminal:
            self._draw()
        elif self.enabled:
            self.stream.write(self.text() + "\n")
            self.stream.flush()

    def text(self) -> str:
        """What is shown now, e.g. ``bprog learn: 120,000 rows, 3.2 s`` or ``koala sweep: 3/20 seeds done, ETA 1.5 min``."""
        elapsed = time.perf_counter() - self.start
        if self.total is None:
            count = f"{self.done:,}"
        else:
            count = f"{self.done}/{self.total}"
        words = " ".join(w for w in (count, self.unit, self.note) if w)
        return f"{self.label}: {words}, " + (self._eta(elapsed, self.total) if self.total is not None else f"{elapsed:.1f} s")

    def _eta(self, elapsed: float, total: int) -> str:
        ran = self.done - self.skipped
        if ran <= 0:
            return f"{elapsed:.1f} s"
        left = elapsed / ran * (total - self.done)
        return f"ETA {left / 60:.1f} min" if left >= 60 else f"ETA {left:.0f} s"

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last < REDRAW_SECONDS:
            return
        self._last = now
        line = self.text()
        if self.total is not None:
            filled = int(BAR_WIDTH * self.done / max(self.total, 1))
            line = f"{line} {'█' * filled}{'·' * (BAR_WIDTH - filled)}"
        self.stream.write(f"\r{line}\x1b[K")  # erase what a longer previous line left
        self.stream.flush()


def _is_terminal(stream: TextIO) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # a closed or file-like stream without a terminal
        return False
