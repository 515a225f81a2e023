"""Columns of labels straight to rows of an answer table, in a fixed number of numpy calls.

A tabulated question answers a batch by looking rows up: row = sum over the Known variables of
index * stride. :class:`LabelRows` does the label-to-index conversion of every column and that sum at
once, for object columns whose entries are the domains' own label objects (``Variable.values``, or
literals, since labels are interned; see ``Variable._object_indices``): each entry's address, tagged
with its column, is looked up in a perfect-hash table of the tagged addresses of every Known
variable's labels (a multiply and a shift per entry, no search), which gives the entry's term of the
sum directly. Identity implies equality, so a
match cannot be wrong; a column holding any other object (strings read from a file, numbers) makes
:meth:`LabelRows.rows` return None, and the caller converts by value, column by column.

The cost no longer grows with the columns in numpy calls: 5 columns of 1000 labels on andes took 9 us a
column one at a time (mostly call overhead), and a first call after compiling paid that cold.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..variables import Variable, addresses

_add = np.add.reduce
TAG_SHIFT = 56  # a column's tag sits above every address (user-space addresses are below 2**56)
MAX_COLUMNS = 1 << (63 - TAG_SHIFT)  # tags that fit a signed 64-bit key


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity (and no __eq__ to build at import)
class LabelRows:
    multiplier: np.uint64  # the hash: slot = (key * multiplier mod 2**64) >> shift, no two keys in one slot
    shift: np.uint64
    keys: np.ndarray  # per slot: its key, (column << TAG_SHIFT) + a label's address, or EMPTY
    terms: np.ndarray  # per slot: its label's index * the column's stride
    tags: np.ndarray  # (columns, 1): column << TAG_SHIFT

    @staticmethod
    def of(known: Sequence[Variable], strides: Sequence[int]) -> "LabelRows | None":
        """The lookup for labelled Known variables (None when one is numeric, or there are too many)."""
        if not known or len(known) >= MAX_COLUMNS or any(v.numeric for v in known) or sys.implementation.name != "cpython":
            return None
        keys, terms = [], []
        for j, (var, stride) in enumerate(zip(known, strides)):
            for i, value in enumerate(var.values):
                if id(value) >> TAG_SHIFT:
                    return None
                keys.append((j << TAG_SHIFT) + id(value))
                terms.append(i * stride)
        tagged = np.array(keys, dtype=np.int64).view(np.uint64)
        found = _perfect_hash(tagged)
        if found is None:
            return None
        multiplier, bits, slots = found
        table = np.full(1 << bits, EMPTY, dtype=np.uint64)
        table[slots] = tagged
        per_slot = np.zeros(1 << bits, dtype=np.intp)
        per_slot[slots] = terms
        tags = (np.arange(len(known), dtype=np.int64) << TAG_SHIFT)[:, None]
        return LabelRows(multiplier, np.uint64(64 - bits), table, per_slot, tags)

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
        tagged = (found + self.tags).view(np.uint64)
        slot = ((tagged * self.multiplier) >> self.shift).view(np.int64)
        if np.count_nonzero(self.keys.take(slot) != tagged):
            return None
        return _add(self.terms.take(slot), 0)


EMPTY = np.uint64(2**64 - 1)  # an empty slot's key: no tagged address is this (they are below 2**63)
HASH_TRIES = 64  # multipliers tried per table size


def _perfect_hash(keys: np.ndarray) -> tuple[np.uint64, int, np.ndarray] | None:
    """A multiplier and a table size (bits) that put every key in its own slot, and the slots; the
    multipliers come from a fixed seed, so a question gets the same table every time."""
    rng = np.random.default_rng(0)
    least = max(int(len(keys) - 1).bit_length(), 1)
    for bits in range(least + 1, least + 5):
        shift = np.uint64(64 - bits)
        for multiplier in rng.integers(1, 2**63, size=HASH_TRIES, dtype=np.uint64) | np.uint64(1):
            slots = ((keys * multiplier) >> shift).view(np.int64)
            if len(np.unique(slots)) == len(keys):
                return multiplier, bits, slots
    return None
