"""Time-lagged reconstruction: (L_t, A_t, L_{t+lag}) records from a time series.

A time series is sampled at a fixed period, one row per sample. Row t records
the state L_t and the action A_t applied from sample t until sample t + 1.
For a lag of k samples, the record for row t pairs L_t and A_t with the state
k samples later, L_{t+k}. It is kept only if the action stayed the same over
the whole span, i.e. A_t = A_{t+1} = ... = A_{t+k-1} (with ``include_end``, also
A_{t+k}, for logs whose row records the action that led to its state), and, if a
``segment`` column is given, only if all rows t..t+k lie in the same segment
(so a record never spans a break in the recording). This is Section III-C of
the seed paper, for any variables and any lag.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..data import Data, DataLike, as_data
from ..errors import DataError


@dataclass(frozen=True)
class Lag:
    """The parameters of a lagged reconstruction; :meth:`bprog.Lag.apply` builds the records (each parameter
    is described at :func:`lagged`).

    :param state: the state columns.
    :param action: the action columns, held over each pair.
    :param lag: samples from t to the later state.
    :param suffix: the later state's column suffix.
    :param segment: the column of run numbers, if any.
    :param include_end: the action held at t+lag too.
    :raises DataError: if the lag is not a whole number from 1, no state is given, the suffix is empty, or a
        column would appear twice in the records.
    """

    state: tuple[str, ...]
    action: tuple[str, ...] = ()
    lag: int = 1
    suffix: str = "_next"
    segment: str | None = None
    include_end: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.lag, bool) or not isinstance(self.lag, (int, np.integer)) or self.lag < 1:
            raise DataError(f"lagged: the lag is a number of samples, at least 1; got {self.lag!r}")
        if not self.state:
            raise DataError("lagged: give at least one state variable")
        if not self.suffix:
            raise DataError("lagged: the suffix of the later state's columns must not be empty")
        names = list(self.state) + list(self.action) + [s + self.suffix for s in self.state]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise DataError(f"lagged: column {twice[0]!r} would appear twice (state, action and "
                            f"state{self.suffix} names must differ)")

    @property
    def outputs(self) -> tuple[str, ...]:
        """The columns of the records: state, action, then the later state."""
        return self.state + self.action + tuple(s + self.suffix for s in self.state)

    def apply(self, series: DataLike) -> Data:
        """The records of ``series``: one row per pair (t, t+lag) kept.

        :param series: the time series: a :class:`Data`, a mapping of columns, or a CSV file's path.
        :returns: columns :attr:`outputs`, each row located at its first sample.
        :raises DataError: if a column is missing from the series.
        """
        data = as_data(series)
        needed = list(self.state) + list(self.action) + ([self.segment] if self.segment else [])
        data.require(needed, f"lagged reconstruction of {' '.join(self.state)}")
        starts = kept_starts(data, self.action, self.lag, self.segment, self.include_end)
        ends = starts + self.lag
        columns: dict[str, np.ndarray] = {}
        for name in self.state + self.action:
            columns[name] = data.column(name)[starts]
        for name in self.state:
            columns[name + self.suffix] = data.column(name)[ends]
        return Data(columns, f"{data.source} (lag {self.lag})", PairLocator(data.locate, starts, self.lag))


def lagged(series: DataLike, state: Sequence[str], action: Sequence[str] = (), lag: int = 1,
           suffix: str = "_next", segment: str | None = None, include_end: bool = False) -> Data:
    """Records (state at t, action at t, state at t+lag as ``NAME+suffix``) where the action held.

    :param series: the time series: a :class:`Data`, a mapping of columns, or a CSV file's path.
    :param state: the state variables' columns (at least one).
    :param action: the action variables' columns: a pair is kept only if the action held from t to t+lag
        (and at t+lag too with ``include_end``).
    :param lag: the samples between the two states (at least 1).
    :param suffix: appended to a state column's name for the later state (``Dir`` -> ``Dir_next``).
    :param segment: a column that marks separate runs: no pair spans two of them.
    :param include_end: whether the action must still hold at t+lag.
    :returns: the records (see :class:`Lag`).
    :raises DataError: for bad parameters (see :class:`Lag`) or a column missing from the series.
    """
    return Lag(tuple(state), tuple(action), lag, suffix, segment, include_end).apply(series)


def kept_starts(data: Data, action: Sequence[str], lag: int, segment: str | None, include_end: bool) -> np.ndarray:
    """Rows t for which (t, t+lag) is a valid pair, in increasing order."""
    n = data.rows
    if n <= lag:
        return np.zeros(0, dtype=np.intp)
    starts = np.arange(n - lag)
    ok = np.ones(n - lag, dtype=bool)
    action_span = lag if include_end else lag - 1  # transitions between consecutive rows to check
    if action and action_span:
        ok &= _no_change(_changes(data, action), starts, action_span)
    if segment:
        ok &= _no_change(_changes(data, [segment]), starts, lag)
    return starts[ok]


def _changes(data: Data, names: Sequence[str]) -> np.ndarray:
    """changed[i]: some column differs between rows i and i + 1."""
    changed = np.zeros(max(data.rows - 1, 0), dtype=bool)
    for name in names:
        col = data.column(name)
        changed |= col[1:] != col[:-1]
    return changed


def _no_change(changed: np.ndarray, starts: np.ndarray, span: int) -> np.ndarray:
    """For each start t: no change among transitions t .. t+span-1."""
    cum = np.concatenate([[0], np.cumsum(changed)])
    return cum[starts + span] - cum[starts] == 0


@dataclass(frozen=True)
class PairLocator:
    """Record i pairs rows ``starts[i]`` and ``starts[i] + lag`` of the series."""

    parent: Callable[[int], str]
    starts: np.ndarray
    lag: int

    def __call__(self, row: int) -> str:
        t = int(self.starts[row])
        start, end = self.parent(t), self.parent(t + self.lag)
        for sep, word in ((":", "line"), (" row ", "row")):  # same file: name only the other line
            if sep in start and start.rsplit(sep, 1)[0] == end.rsplit(sep, 1)[0]:
                return f"{start} (paired with {word} {end.rsplit(sep, 1)[1]})"
        return f"{start} (paired with {end})"
