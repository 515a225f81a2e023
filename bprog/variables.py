"""Finite discrete variables and their domains."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Iterable, Sequence

import numpy as np

from .addresses import AddressTable, addresses
from .errors import EvidenceError, shown

Value = Any  # a label (str) or a number (int/float)


def is_number(value: object) -> bool:
    """Whether ``value`` is a number a numeric domain may hold (Python or numpy; ``True``/``False`` are not).

    :param value: any value read from a spec, a data file or a question.
    :returns: True for ints and floats, numpy's included, False for booleans and everything else.
    """
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


@dataclass(frozen=True, eq=False)
class Variable:
    """A named finite variable: its values in domain order.

    ``numeric`` domains hold numbers (ranges, ``values:``); labelled domains
    hold strings. ``circular`` marks an angular variable whose distances wrap
    around the domain (its values must then be evenly spaced).

    :param name: the variable's name, as specs and questions write it.
    :param values: its domain, in order: labels (strings) or numbers.
    :param circular: whether the domain wraps around (an angle).
    :raises ValueError: if the domain is empty.
    """

    name: str
    values: tuple[Value, ...]
    circular: bool = False
    _index: dict[Any, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if len(self.values) == 0:
            raise ValueError(f"variable {self.name} has an empty domain")
        # labels interned: a label written as a literal in Python code is then the domain's own object,
        # which a column of labels is matched by first (see _label_indices)
        values = tuple(sys.intern(v) if type(v) is str else v for v in self.values)
        object.__setattr__(self, "values", values)
        object.__setattr__(self, "_index", {v: i for i, v in enumerate(values)})

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without the addresses of its labels (``_label_table``): they mean nothing in another
        process, or after the labels are copied, and could match unrelated objects there."""
        return {k: v for k, v in self.__dict__.items() if k != "_label_table"}

    def __eq__(self, other: object) -> bool:
        return (
            isinstance(other, Variable)
            and self.name == other.name
            and self.values == other.values
            and self.circular == other.circular
        )

    def __hash__(self) -> int:
        return hash((self.name, self.values, self.circular))

    @property
    def card(self) -> int:
        """The number of values in the domain."""
        return len(self.values)

    @cached_property
    def numeric(self) -> bool:
        """Whether every value is a number."""
        return all(is_number(v) for v in self.values)

    @cached_property
    def points(self) -> np.ndarray:
        """The domain as floats (numeric domains only)."""
        if not self.numeric:
            raise EvidenceError(f"{self.name} has labels, not numbers: {list(self.values)}")
        return np.asarray(self.values, dtype=float)

    @cached_property
    def period(self) -> float:
        """For circular numeric domains: the length of one turn."""
        pts = self.points
        step = (pts[-1] - pts[0]) / (len(pts) - 1) if len(pts) > 1 else 1.0
        return float(step * len(pts))

    def with_name(self, name: str) -> "Variable":
        """The same domain under another name (``Dir`` -> ``Dir_next``).

        :param name: the new name.
        :returns: the new variable.
        """
        return Variable(name, self.values, self.circular)

    def parse(self, text: str) -> Value:
        """Read a value written in a question: literal label, or number for numeric domains.

        :param text: the value as written (``wet``, ``-2``).
        :returns: the domain's value.
        :raises EvidenceError: if it is not in the domain (the domain is described).
        """
        if not self.numeric:
            if text in self._index:
                return text
            raise EvidenceError(self._not_in_domain(text))
        try:
            number = float(text)
        except (ValueError, OverflowError):
            raise EvidenceError(self._not_in_domain(text)) from None
        return self.values[self.index(number)]

    def index(self, value: Value) -> int:
        """The position of ``value`` in the domain.

        :param value: a label, or a number for a numeric domain (a number written as text is read).
        :returns: its index.
        :raises EvidenceError: if it is not in the domain.
        """
        if self.numeric:
            if isinstance(value, str):
                try:
                    value = float(value)
                except ValueError:
                    raise EvidenceError(self._not_in_domain(value)) from None
            if not is_number(value):
                raise EvidenceError(self._not_in_domain(value))
            try:
                if float(value).is_integer():
                    value = int(value)
            except OverflowError:  # an integer too large for a float is in no domain
                raise EvidenceError(self._not_in_domain(value)) from None
        elif not isinstance(value, str):
            value = str(value)
        try:
            return self._index[value]
        except (KeyError, TypeError):
            raise EvidenceError(self._not_in_domain(value)) from None

    def indices(self, values: Iterable[Value] | np.ndarray) -> np.ndarray:
        """Vectorised :meth:`index` for a column of values.

        :param values: a 1-D column of labels or numbers.
        :returns: their indices, as an intp array.
        :raises EvidenceError: if the column is not 1-D, or a value is not in the domain (the first named).
        """
        arr = np.asarray(values)
        if arr.ndim != 1:
            arr = arr.reshape(-1)
        if self.numeric and arr.dtype.kind in "iuf":
            return self._numeric_indices(arr)
        if not self.numeric and arr.dtype.kind in "OU":
            return self._label_indices(arr)
        uniq, inverse = np.unique(arr, return_inverse=True)
        lookup = np.array([self.index(v.item() if hasattr(v, "item") else v) for v in uniq], dtype=np.intp)
        return lookup[inverse.reshape(-1)]

    @cached_property
    def _sorted_labels(self) -> tuple[np.ndarray, np.ndarray]:
        labels = np.array(self.values, dtype=str)
        order = np.argsort(labels, kind="stable")
        return labels[order], order.astype(np.intp)

    @cached_property
    def _label_table(self) -> AddressTable | None:
        """The addresses of the domain's own label objects, to their indices (see :mod:`bprog.addresses`)."""
        return AddressTable.of([id(v) for v in self.values], range(len(self.values)))

    def _label_indices(self, arr: np.ndarray) -> np.ndarray:
        """Labels to indices without a Python loop: an object column by identity first, then by value."""
        if arr.dtype.kind == "O":
            return self._object_indices(arr)
        return self._text_indices(arr)

    def _object_indices(self, arr: np.ndarray) -> np.ndarray:
        """An object column: entries that are the domain's own label objects (``values``, or a literal,
        since labels are interned) are found by their address, a few ns a row, in the domain's
        :class:`~bprog.addresses.AddressTable` (identity implies equality, so this cannot mistake a
        label); the others, such as strings read from a file, by value (a dict lookup each)."""
        found = addresses([arr]) if len(arr) else None
        table = self._label_table if found is not None else None
        if found is not None and table is not None:
            index, hit = table.look_up(found[0].view(np.uint64))
            rest = ~hit
            if not np.count_nonzero(rest):
                return index
        else:
            index, rest = np.empty(len(arr), dtype=np.intp), np.ones(len(arr), dtype=bool)
        others = arr[rest]
        try:  # every other value is a label: one dict lookup each
            index[rest] = np.fromiter(map(self._index.__getitem__, others.tolist()), np.intp, len(others))
        except (KeyError, TypeError):  # as :meth:`index` does, a non-string value is matched by its text
            index[rest] = self._text_indices(others.astype(str))
        return index

    def _text_indices(self, arr: np.ndarray) -> np.ndarray:
        """A column of text: binary search over the sorted labels."""
        labels, order = self._sorted_labels
        pos = np.minimum(np.searchsorted(labels, arr), len(labels) - 1)
        ok = labels[pos] == arr
        if not ok.all():
            raise EvidenceError(self._not_in_domain(str(arr[~ok][0])))
        return order[pos]

    def _numeric_indices(self, arr: np.ndarray) -> np.ndarray:
        pts = self.points
        order = np.argsort(pts, kind="stable")
        sorted_pts = pts[order]
        pos = np.searchsorted(sorted_pts, arr)
        pos = np.clip(pos, 0, len(pts) - 1)
        ok = sorted_pts[pos] == arr
        if not ok.all():
            bad = arr[~ok][0]
            bad = bad.item() if hasattr(bad, "item") else bad
            raise EvidenceError(self._not_in_domain(bad))
        return order[pos].astype(np.intp)

    def describe(self) -> str:
        """The domain in a few words, for messages: ``0..49``, ``no, yes``, or its first values and count.

        :returns: the description.
        """
        vals = list(self.values)
        if self.numeric and len(vals) > 6 and vals == list(range(vals[0], vals[0] + len(vals))):
            text = f"{vals[0]}..{vals[-1]}"
        elif len(vals) > 8:
            text = ", ".join(map(str, vals[:4])) + f", ... ({len(vals)} values)"
        else:
            text = ", ".join(map(str, vals))
        return text + (" (circular)" if self.circular else "")

    def _not_in_domain(self, value: object) -> str:
        return f"{shown(value)} is not a value of {self.name}; valid: {self.describe()}"


def product_size(variables: Sequence[Variable]) -> int:
    size = 1
    for var in variables:
        size *= var.card
    return size
