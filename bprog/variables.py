"""Finite discrete variables and their domains."""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Iterable, Sequence

import numpy as np

from .errors import EvidenceError, shown

Value = Any  # a label (str) or a number (int/float)
_ADDRESSES = sys.implementation.name == "cpython"  # id() is the object's address, which a column holds
_INTP = np.dtype(np.intp).str


class _Addresses:
    """The pointers an object column holds, as integers: ``np.asarray(_Addresses(column))`` is a read-only
    view (no copy) that keeps the column alive; nothing is dereferenced."""

    __slots__ = ("column", "__array_interface__")

    def __init__(self, column: np.ndarray) -> None:
        self.column = column
        self.__array_interface__ = {"shape": column.shape, "typestr": _INTP, "version": 3,
                                    "data": (column.__array_interface__["data"][0], True)}


def addresses(columns: Sequence[Any]) -> np.ndarray | None:
    """The addresses of the objects in equal-length 1-D object columns, shape (columns, rows); None when
    a column is something else (or on an interpreter whose ``id`` is not an address)."""
    if not _ADDRESSES:
        return None
    rows = len(columns[0]) if columns else 1
    out = np.empty((len(columns), rows), dtype=np.intp)
    for j, column in enumerate(columns):
        if type(column) is not np.ndarray or column.dtype.kind != "O" or column.shape != (rows,):
            return None
        out[j] = np.asarray(_Addresses(column if column.flags.c_contiguous else np.ascontiguousarray(column)))
    return out


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


@dataclass(frozen=True, eq=False)
class Variable:
    """A named finite variable: its values in domain order.

    ``numeric`` domains hold numbers (ranges, ``values:``); labelled domains
    hold strings. ``circular`` marks an angular variable whose distances wrap
    around the domain (its values must then be evenly spaced).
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
        """Pickled without the addresses of its labels (``_label_ids``): they mean nothing in another process,
        or after the labels are copied, and could match unrelated objects there."""
        return {k: v for k, v in self.__dict__.items() if k != "_label_ids"}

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
        return len(self.values)

    @cached_property
    def numeric(self) -> bool:
        return all(_is_number(v) for v in self.values)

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
        return Variable(name, self.values, self.circular)

    def parse(self, text: str) -> Value:
        """Read a value written in a question: literal label, or number for numeric domains."""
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
        """The position of ``value`` in the domain, or an EvidenceError."""
        if self.numeric:
            if isinstance(value, str):
                try:
                    value = float(value)
                except ValueError:
                    raise EvidenceError(self._not_in_domain(value)) from None
            if not _is_number(value):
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

    def prepare_indices(self) -> None:
        """Build now what :meth:`indices` builds on its first column (the label lookups), so a first
        batch costs what the next ones do."""
        if not self.numeric:
            self._label_ids

    def indices(self, values: Iterable[Value] | np.ndarray) -> np.ndarray:
        """Vectorised :meth:`index` for a column of values."""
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
    def _label_ids(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The addresses of the domain's own label objects, sorted; the same with one more entry, for an
        address above them all (the first one again, which cannot match it); the labels' indices in that order."""
        pairs = sorted((id(v), i) for i, v in enumerate(self.values))  # in Python: a few labels, no numpy calls
        pairs.append(pairs[0])
        return (np.array([a for a, _ in pairs[:-1]], dtype=np.intp), np.array([a for a, _ in pairs], dtype=np.intp),
                np.array([i for _, i in pairs], dtype=np.intp))

    def _label_indices(self, arr: np.ndarray) -> np.ndarray:
        """Labels to indices without a Python loop: an object column by identity first, then by value."""
        if arr.dtype.kind == "O":
            return self._object_indices(arr)
        return self._text_indices(arr)

    def _object_indices(self, arr: np.ndarray) -> np.ndarray:
        """An object column: entries that are the domain's own label objects (``values``, or a literal,
        since labels are interned) are found by their address, a few ns a row, by binary search over the
        domain's addresses (identity implies equality, so this cannot mistake a label); the others,
        such as strings read from a file, by value (a dict lookup each)."""
        found = addresses([arr]) if len(arr) else None
        if found is not None:
            found = found[0]
            ids, padded, order = self._label_ids
            pos = np.searchsorted(ids, found)
            rest = padded.take(pos) != found
            index = order.take(pos)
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
