"""A question's evidence read and checked: values to domain indices, index rows, soft-evidence weights.

Every answerer (:mod:`bprog.engine.answerers`) takes evidence as domain indices, one per Known variable in
the question's order; this module is where values, indices given by a caller and soft evidence are checked
first, with one clear error for each fault.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any, Callable, Mapping, Sequence, cast

import numpy as np

from ..errors import BprogError, EvidenceError
from ..variables import Value, Variable

Likelihood = Mapping[str, Any]  # variable -> {label: weight}, a weight vector, or (batch) a (rows, card) array
MAX_DRAWS = 10_000_000  # joint samples drawn in one call
_INTP, _UINTP = np.dtype(np.intp), np.dtype(np.uintp)
_INT = {int}  # the one type of values that index_array subtracts in one step
_maximum, _all = np.maximum.reduce, np.logical_and.reduce  # without the array methods' Python wrappers


class EvidenceReader:
    """The Known variables of a question (``text``), and how their values and indices are read and checked."""

    __slots__ = ("known", "variable", "text", "names", "_name_set", "_lookups", "__dict__")  # (__dict__: the
    # properties worked out once)

    def __init__(self, known: tuple[Variable, ...], variable: Callable[[str], Variable], text: str) -> None:
        """:param known: the Known variables, in the question's order.
        :param variable: the program's variable by name (raising its error for an unknown name).
        :param text: the question, as errors name it.
        """
        self.known, self.variable, self.text = known, variable, text
        self.names = tuple(v.name for v in known)
        self._name_set = frozenset(self.names)
        self._lookups = tuple(v._index.get for v in known)  # value -> index, None if it needs converting

    def indices_of(self, evidence: Mapping[str, Value]) -> list[int]:
        """Domain indices of the Known values: dict lookups on the common path, full checks otherwise."""
        if len(evidence) != len(self.known):
            self.check_names(evidence)
        try:
            values = [evidence[name] for name in self.names]
        except KeyError:
            self.check_names(evidence)
            raise
        index = [lookup(x) for lookup, x in zip(self._lookups, values)]
        if None in index or bool in map(type, values):  # a value to convert (or refuse), or True/False (not 1/0)
            return [v.index(x) for v, x in zip(self.known, values)]
        return cast("list[int]", index)  # no None in it

    def index_array(self, evidence: Mapping[str, Value]) -> np.ndarray:
        """The domain indices of the Known values as one ``intp`` array: when every Known variable is a range of
        consecutive integers and every value a Python int, each value less its range's lowest, in one step (a
        value outside its domain is refused where the index is used); otherwise :meth:`indices_of`'s."""
        integers, lowest = self._integer_ranges
        if integers and len(evidence) == len(self.names):
            values = list(map(evidence.get, self.names))
            if set(map(type, values)) == _INT:  # not a float, a label, True (not 1), None or missing
                try:
                    index = np.fromiter(values, np.intp, len(values))
                except OverflowError:  # too large for an index: in no domain (the lookup below says so)
                    pass
                else:
                    return index if lowest is None else index - lowest
        return np.array(self.indices_of(evidence), dtype=np.intp)

    @cached_property
    def _integer_ranges(self) -> tuple[bool, np.ndarray | None]:
        """Whether every Known variable is a range of consecutive integers, and then their lowest values (None
        when all start at 0: the values are the indices)."""
        lowest = []
        for var in self.known:
            values = var.values
            if not all(type(v) is int for v in values) or values != tuple(range(values[0], values[0] + len(values))):
                return False, None
            lowest.append(values[0])
        return True, np.array(lowest, dtype=np.intp) if any(lowest) else None

    def checked(self, index: Sequence[int] | np.ndarray) -> Sequence[int]:
        """``index`` if it holds one domain index per Known variable, else the EvidenceError that says which not.

        An ``intp`` array is checked in one comparison: viewed as unsigned, a negative index is too large."""
        known = self.known
        if type(index) is np.ndarray and index.dtype == _INTP and index.shape == (len(known),):
            cards, unsigned = self._cards, index.view(_UINTP)
            if (_maximum(unsigned) < cards) if type(cards) is int else _all(unsigned < cards):
                return cast("Sequence[int]", index)  # an intp array indexes as a sequence of ints does
        if len(index) != len(known):
            raise EvidenceError(f"{self.text}: expected {len(known)} indices ({' '.join(self.names)}), "
                                f"got {len(index)}")
        for var, i in zip(known, index):
            if not (type(i) is int or isinstance(i, np.integer)) or not 0 <= i < var.card:
                raise EvidenceError(f"{self.text}: index {i!r} of {var.name} is not in 0..{var.card - 1}")
        return cast("Sequence[int]", index)

    @cached_property
    def _cards(self) -> int | np.ndarray:
        """The Known variables' sizes: one number when they are all the same size, else an array."""
        cards = {v.card for v in self.known}
        return cards.pop() if len(cards) == 1 else np.array([v.card for v in self.known], dtype=np.uintp)

    def index_columns(self, columns: Mapping[str, Any]) -> dict[str, np.ndarray]:
        """An integer column per Known variable, each checked to be in its range, as ``intp``."""
        self.check_names(columns)
        indices = {}
        for var in self.known:
            column = np.asarray(columns[var.name])
            if column.dtype.kind not in "iu" or column.ndim != 1:
                raise EvidenceError(f"{self.text}: the indices of {var.name} must be a column of integers, "
                                    f"got {column.dtype} of shape {column.shape}")
            if column.size and (column.min() < 0 or column.max() >= var.card):
                bad = int(column[(column < 0) | (column >= var.card)][0])
                raise EvidenceError(f"{self.text}: index {bad} of {var.name} is not in 0..{var.card - 1}")
            indices[var.name] = column.astype(np.intp, copy=False)
        return indices

    def soft(self, likelihood: Likelihood, rows: int | None) -> dict[str, np.ndarray]:
        """Soft evidence as weight rows (1 or ``rows``, card) per variable, validated."""
        if not isinstance(likelihood, Mapping):
            raise EvidenceError("likelihood: expected a mapping of variable names to weights, e.g. "
                                "{'Var': {'a': 0.8, 'b': 0.2}}")
        out = {}
        for name, weights in likelihood.items():
            var = self.variable(name)
            if name in self._name_set:
                raise EvidenceError(f"likelihood for {name}: {name} is hard evidence in {self.text}; "
                                    "a variable takes a value or a likelihood, not both")
            out[name] = soft_weights(var, weights, rows)
        return out

    def row_count(self, indices: Mapping[str, np.ndarray], soft: Mapping[str, np.ndarray] | None) -> int:
        """The rows of index columns and soft-evidence weights (1 when there are none); raises if they differ."""
        lengths = {len(ix) for ix in indices.values()}
        if soft:
            lengths |= {len(w) for w in soft.values() if len(w) > 1}
        if len(lengths) > 1:
            raise EvidenceError(f"evidence columns have different lengths: {sorted(lengths)}")
        return lengths.pop() if lengths else 1

    def check_names(self, given: Mapping[str, Any]) -> None:
        """Raise unless ``given`` names every Known variable and nothing else."""
        if given.keys() == self._name_set:  # the common case, in one comparison
            return
        missing = sorted(self._name_set - set(given))
        extra = sorted(set(given) - self._name_set)
        if missing:
            raise EvidenceError(f"{self.text}: missing evidence for {', '.join(missing)}")
        if extra:
            raise EvidenceError(f"{self.text}: {', '.join(extra)} not known in this question; known: "
                                f"{', '.join(sorted(self._name_set)) or '(none)'}")

    def check_subset(self, given: Mapping[str, Any]) -> None:
        """Raise unless every name ``given`` is a Known variable."""
        extra = sorted(set(given) - self._name_set)
        if extra:
            raise EvidenceError(f"{self.text}: {', '.join(extra)} not known in this question")

    def values(self, index: Sequence[int]) -> dict[str, Value]:
        """The Known values at ``index``, by name (as an impossible evidence's error names them)."""
        return {v.name: v.values[i] for v, i in zip(self.known, index)}


def draw_request(n: Any, rng: Any) -> int:
    """``n`` as a draw count, after checking it and the generator (one clear error for each)."""
    if not isinstance(rng, np.random.Generator):
        raise BprogError("sampling needs rng=numpy.random.default_rng(seed) (a numpy.random.Generator)")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 0 <= n <= MAX_DRAWS:
        raise BprogError(f"sampling: the number of draws must be a whole number from 0 to {MAX_DRAWS:,}, got {n!r:.40}")
    return int(n)


def soft_weights(var: Variable, weights: Any, rows: int | None = None) -> np.ndarray:
    """Validated soft-evidence weights for ``var``: an array (1 or rows, card), finite, >= 0, no row all zero.

    ``weights`` is ``{value: weight}`` (values left out weigh 0), a sequence of ``card`` weights,
    or (for a batch of ``rows``) an array (rows, card).
    """
    if isinstance(weights, Mapping):
        arr: np.ndarray = np.zeros(var.card)
        for value, w in weights.items():
            arr[var.index(value)] = _weight(var, w)
        arr = arr[None, :]
    else:
        try:
            arr = np.array(weights, dtype=float)
        except (TypeError, ValueError):
            raise EvidenceError(f"likelihood for {var.name}: expected {{value: weight}} or {var.card} "
                                f"numbers, got {weights!r:.80}") from None
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != var.card or (rows is not None and arr.shape[0] not in (1, rows)):
            want = f"{var.card} weights" + (f" (or a ({rows}, {var.card}) array)" if rows and rows > 1 else "")
            raise EvidenceError(f"likelihood for {var.name}: expected {want}, got shape {arr.shape}")
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise EvidenceError(f"likelihood for {var.name}: weights must be finite and non-negative")
    if (arr.sum(axis=1) == 0).any():
        raise EvidenceError(f"likelihood for {var.name}: the weights are all zero"
                            + (f" (row {int(np.flatnonzero(arr.sum(axis=1) == 0)[0])})" if len(arr) > 1 else ""))
    return arr


def _weight(var: Variable, w: Any) -> float:
    if isinstance(w, bool) or not isinstance(w, (int, float, np.integer, np.floating)):
        raise EvidenceError(f"likelihood for {var.name}: a weight must be a number, got {w!r:.40}")
    return float(w)
