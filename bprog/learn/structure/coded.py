"""Columns as domain indices, and the counts of any family of them from one ``np.bincount``.

The structure search counts thousands of families (a child and a candidate
parent set) over the same rows. :func:`code` turns each column into its
domain indices once (int32; a mixed-radix key is widened to int64
only when its values could pass 2**31); :meth:`Coded.family` then counts a family as one
``bincount`` of the key ``parents * r + child``, and never loops over rows in
Python. A parent key whose radix would pass :data:`COMPACT_AT` is first made
dense (``np.unique``: at most one code per row), so no key space larger than
the data is ever allocated.

A domain read from the data is the column's distinct values, sorted: whole
numbers become integer values, other numbers stay floats, and text is labels.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np

from ...data import Data, to_indices
from ...errors import DataError, shown_name
from ...syntax import NAME
from ...variables import Variable

COMPACT_AT = 1 << 31  # a key radix above this is renumbered densely first (the key stays far from 2**63)
INT32_BOUND = 1 << 31  # keys below it are computed in int32 (half the memory traffic of int64)
MAX_VALUES = 1000  # distinct values of a column read as a discrete variable
NLOGN_ROWS = 1 << 22  # up to this many rows, n ln n is looked up in a table of rows + 1 entries
DENSE_ROWS_FACTOR = 8  # bincount over a key space up to this many times the rows; beyond, over observed keys only
BATCH_CELLS = 1 << 22  # cells one bincount may count for several families at once
_NAME = re.compile(rf"^{NAME}$")


@dataclass(frozen=True)
class FamilyCounts:
    """Counts ``n[j, k]`` of a family: rows j are parent configurations (all of them, or only those observed when
    ``observed_only``), columns k the child's values; ``configurations`` is the number of parent configurations."""

    counts: np.ndarray
    configurations: int
    observed_only: bool = False
    nlogn: np.ndarray | None = None  # n ln n for n = 0..rows, to look the log-likelihood's terms up

    def sum_nlogn(self, counts: np.ndarray) -> float:
        """sum n ln n over ``counts`` (0 ln 0 = 0)."""
        if self.nlogn is not None:
            return float(self.nlogn[counts].sum())
        seen = counts[counts > 0].astype(float)
        return float((seen * np.log(seen)).sum())

    @property
    def child_values(self) -> int:
        return self.counts.shape[1]


@dataclass(frozen=True, eq=False)
class Coded:
    """``codes[i]`` is ``variables[i]``'s column as domain indices (int32); ``source`` names the data."""

    variables: tuple[Variable, ...]
    codes: tuple[np.ndarray, ...]
    source: str

    @property
    def rows(self) -> int:
        return len(self.codes[0]) if self.codes else 0

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @cached_property
    def cards(self) -> tuple[int, ...]:
        return tuple(v.card for v in self.variables)

    def position(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise DataError(f"{shown_name(name)} is not a variable of {self.source}; "
                            f"variables: {', '.join(self.names)}") from None

    def key(self, columns: Sequence[int]) -> tuple[np.ndarray, int]:
        """Each row's configuration of ``columns`` as one integer, and how many values the key can take
        (the product of the cards, or fewer once the key has been renumbered densely)."""
        key, radix = np.zeros(self.rows, dtype=np.int32), 1
        for column in columns:
            key, radix = self.extended(key, radix, column)
        return key, radix

    def extended(self, key: np.ndarray, radix: int, column: int) -> tuple[np.ndarray, int]:
        """A key of some columns with one more column appended."""
        card = self.cards[column]
        if radix * card > COMPACT_AT:
            key, radix = _renumbered(key)
        return _wide_enough(key, radix * card) * card + self.codes[column], radix * card

    def family(self, child: Sequence[int], parents: Sequence[int]) -> FamilyCounts:
        """The counts of ``child`` (one column, or several counted as one joint variable) given ``parents``."""
        return self.counted(self.key(child), self.key(parents), _product(self.variables[p].card for p in parents))

    def counted(self, child: tuple[np.ndarray, int], parents: tuple[np.ndarray, int],
                configurations: int) -> FamilyCounts:
        """The counts of a child key given a parent key (each with its radix) of ``configurations`` values."""
        (child_key, r), (parent_key, q) = child, parents
        observed_only = q < configurations  # the key was renumbered on the way
        if not observed_only and q * r > max(DENSE_ROWS_FACTOR * self.rows, 1 << 12):
            (parent_key, q), observed_only = _renumbered(parent_key), True
        flat = _wide_enough(parent_key, q * r) * r + child_key
        counts = np.bincount(flat, minlength=q * r).reshape(q, r)
        return FamilyCounts(counts, configurations, observed_only, self.nlogn)

    def logliks_with_each(self, child: int, base: tuple[np.ndarray, int], configurations: int,
                          extra: Sequence[int]) -> np.ndarray | None:
        """The maximum-likelihood log-likelihood of ``child`` given the parents whose key is ``base`` and each
        one of ``extra`` more, all counted by one ``bincount`` (each family's cells offset past the previous
        ones'); None when a key was renumbered, a family would be counted sparsely or all would hold more than
        :data:`BATCH_CELLS` cells: count those one by one."""
        key, q = base
        r = self.cards[child]
        cards = np.array([self.cards[u] for u in extra], dtype=np.int64)
        sizes = q * cards * r  # in int64; the keys below stay int32, as their sum is at most BATCH_CELLS
        if q < configurations or self.nlogn is None or not len(extra) or sizes.sum() > BATCH_CELLS \
                or sizes.max() > max(DENSE_ROWS_FACTOR * self.rows, 1 << 12):
            return None
        starts = np.concatenate(([0], np.cumsum(sizes)[:-1]))
        flat = key[None, :] * cards[:, None].astype(np.int32) + self.matrix[list(extra)]
        flat *= r
        flat += self.codes[child]
        flat += starts[:, None].astype(np.int32)
        counts = np.bincount(flat.reshape(-1), minlength=int(sizes.sum()))
        cells = counts.reshape(-1, r).sum(axis=1)
        return np.add.reduceat(self.nlogn[counts], starts) - np.add.reduceat(self.nlogn[cells], starts // r)

    @cached_property
    def matrix(self) -> np.ndarray:
        """The codes as one array, a row per variable."""
        return np.stack(self.codes) if self.codes else np.zeros((0, 0), dtype=np.int32)

    @cached_property
    def nlogn(self) -> np.ndarray | None:
        """n ln n for every count a family can hold (None past ``NLOGN_ROWS`` rows: computed then)."""
        if self.rows > NLOGN_ROWS:
            return None
        n = np.arange(self.rows + 1, dtype=float)
        return n * np.log(np.maximum(n, 1.0))

    def table_counts(self, child: int, parents: Sequence[int]) -> np.ndarray:
        """Counts with axes parents..., child (a table's ``right..., left`` order), every configuration."""
        shape = tuple(self.variables[p].card for p in parents) + (self.variables[child].card,)
        flat = np.ravel_multi_index([self.codes[p] for p in parents] + [self.codes[child]], shape)
        return np.bincount(flat, minlength=_product(shape)).reshape(shape)


def _renumbered(key: np.ndarray) -> tuple[np.ndarray, int]:
    values, dense = np.unique(key, return_inverse=True)
    return dense.reshape(-1).astype(np.int32), max(len(values), 1)  # at most one value per row


def _wide_enough(key: np.ndarray, bound: int) -> np.ndarray:
    """``key`` as int64 when values up to ``bound`` would overflow its int32 (numpy would wrap silently)."""
    return key.astype(np.int64) if bound >= INT32_BOUND and key.dtype != np.int64 else key


def _product(cards) -> int:
    size = 1
    for card in cards:
        size *= int(card)
    return size


def code(data: Data, variables: Mapping[str, Variable] | None = None) -> Coded:
    """The columns of ``data`` coded: with ``variables``, those variables (each must be a column; a value outside
    its domain is a located error); without, every column, its domain read from the data."""
    if data.rows == 0:
        raise DataError(f"{data.source}: no data rows")
    if variables is not None:
        chosen = list(variables.values())
        data.require([v.name for v in chosen], "the variables of --variables")
        indices = to_indices(data, chosen)
        return Coded(tuple(chosen), tuple(indices[v.name].astype(np.int32) for v in chosen), data.source)
    found = [_coded_column(data, name) for name in data.names]
    return Coded(tuple(v for v, _ in found), tuple(c for _, c in found), data.source)


def _coded_column(data: Data, name: str) -> tuple[Variable, np.ndarray]:
    if not _NAME.match(name):
        raise DataError(f"{data.source}: column {shown_name(name)} is not a valid variable name (letters, digits, _);"
                        " rename it in the header")
    column = data.column(name)
    if column.dtype.kind in "UO":
        column = column.astype(str)
        empty = np.flatnonzero(np.char.str_len(column) == 0)
        if empty.size:
            raise DataError(f"{data.locate(int(empty[0]))}: column {name}: empty cell; learning a structure needs "
                            "every cell")
    elif column.dtype.kind == "f" and np.isnan(column).any():
        row = int(np.flatnonzero(np.isnan(column))[0])
        raise DataError(f"{data.locate(row)}: column {name}: not a number; learning a structure needs every cell")
    values, codes = np.unique(column, return_inverse=True)
    if len(values) > MAX_VALUES:
        raise DataError(f"{data.source}: column {name} has {len(values)} distinct values, more than the "
                        f"{MAX_VALUES} a discrete variable read from data may have; bin it first, or declare its "
                        "domain with --variables")
    return Variable(name, _domain(values)), codes.reshape(-1).astype(np.int32)


def _domain(values: np.ndarray) -> tuple:
    if values.dtype.kind == "f" and np.all(np.mod(values, 1) == 0):
        return tuple(int(v) for v in values)
    if values.dtype.kind in "iuf":
        return tuple(v.item() for v in values)
    return tuple(str(v) for v in values)
