"""A program's term tables as the engine uses them, each derived once per program, not once per question.

A question binds the tables of the terms its plan keeps, in its semiring's numbers
(probabilities in linear space), asks which tables have no zero (to drop parts the
evidence cuts off) and how small their smallest entry is (whether linear space can
underflow). Those answers depend on the program alone, so a program keeps one
:class:`TermTables` (``Model.tables``, :mod:`bprog.engine.model`) and every question reads from it.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from ..errors import BprogError
from .semiring import Semiring


class TermTables:
    """Per term index: the log table, its encodings, whether it is positive, its smallest finite log entry."""

    def __init__(self, log_table: Callable[[int], np.ndarray]) -> None:
        self._log_table = log_table
        self._encoded: dict[tuple[str, int], np.ndarray] = {}
        self._positive: dict[int, bool] = {}
        self._smallest: dict[int, float] = {}

    def log(self, i: int) -> np.ndarray:
        """Term ``i``'s log table (its form's error if it cannot be computed)."""
        return self._log_table(i)

    def encoded(self, i: int, semiring: Semiring) -> np.ndarray:
        """Term ``i``'s table in ``semiring``'s numbers (read-only)."""
        key = (semiring.name, i)
        found = self._encoded.get(key)
        if found is None:
            found = semiring.encode(self.log(i))
            if found.flags.writeable:
                found.setflags(write=False)
            self._encoded[key] = found
        return found

    def positive(self, i: int) -> bool:
        """Whether term ``i``'s table has no zero (an unusable term counts as not: it is then kept, and says why)."""
        found = self._positive.get(i)
        if found is None:
            try:
                found = bool(np.isfinite(self.log(i)).all())
            except BprogError:
                found = False
            self._positive[i] = found
        return found

    def smallest(self, i: int) -> float:
        """The smallest finite log-probability of term ``i`` (0.0 when it has none)."""
        found = self._smallest.get(i)
        if found is None:
            table = self.log(i)
            finite = table[np.isfinite(table)]
            found = min(0.0, float(finite.min())) if finite.size else 0.0
            self._smallest[i] = found
        return found
