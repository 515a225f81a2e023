"""Columns of labels straight to rows of an answer table, in a fixed number of numpy calls.

A tabulated question answers a batch by looking rows up: row = sum over the Known variables of
index * stride. :class:`LabelRows` does the label-to-index conversion of every column and that sum at
once, for object columns whose entries are the domains' own label objects (``Variable.values``, or
literals, since labels are interned; see :mod:`bprog.addresses`): each entry's address, tagged with
its column, is looked up in one :class:`bprog.addresses.AddressTable` of the tagged addresses of every
Known variable's labels, which gives the entry's term of the sum directly. Identity implies equality, so a
match cannot be wrong; a column holding any other object (strings read from a file, numbers) makes
:meth:`LabelRows.rows` return None, and the caller converts by value, column by column.

The cost no longer grows with the columns in numpy calls: 5 columns of 1000 labels on andes took 9 us a
column one at a time (mostly call overhead), and a first call after compiling paid that cold.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..addresses import AddressTable, addresses
from ..variables import Variable

_add, _all = np.add.reduce, np.logical_and.reduce
TAG_SHIFT = 56  # a column's tag sits above every address (user-space addresses are below 2**56)
MAX_COLUMNS = 1 << (63 - TAG_SHIFT)  # tags that fit a signed 64-bit key


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity (and no __eq__ to build at import)
class LabelRows:
    table: AddressTable  # (column << TAG_SHIFT) + a label's address -> its index * the column's stride
    tags: np.ndarray  # (columns, 1): column << TAG_SHIFT

    @staticmethod
    def of(known: Sequence[Variable], strides: Sequence[int]) -> "LabelRows | None":
        """The lookup for labelled Known variables (None when one is numeric, or there are too many)."""
        if not known or len(known) >= MAX_COLUMNS or any(v.numeric for v in known):
            return None
        keys, terms = [], []
        for j, (var, stride) in enumerate(zip(known, strides)):
            for i, value in enumerate(var.values):
                if id(value) >> TAG_SHIFT:
                    return None
                keys.append((j << TAG_SHIFT) + id(value))
                terms.append(i * stride)
        table = AddressTable.of(keys, terms)
        if table is None:
            return None
        return LabelRows(table, (np.arange(len(known), dtype=np.int64) << TAG_SHIFT)[:, None])

    def rows(self, columns: Sequence[np.ndarray]) -> np.ndarray | None:
        """The table rows of object columns (one per Known variable, in order, equal lengths), or None
        when an entry is not one of its domain's own label objects."""
        found = addresses(columns)
        if found is None:
            return None
        if found.shape[0] != len(self.tags):
            raise ValueError(f"{found.shape[0]} columns for {len(self.tags)} Known variables")
        # A tag cannot meet an address's bits: user-space addresses are below 2**56 on every 64-bit system
        # (47 bits on x86-64, 56 with five-level paging, 52 on arm64); the labels' own are checked in of().
        found += self.tags  # (a new array: tagged in place)
        terms, hit = self.table.look_up(found.view(np.uint64))
        if not _all(hit, axis=None):
            return None
        return _add(terms, 0)
