"""Objects found by identity: the addresses an object column holds, and a table from addresses to numbers.

A column of labels that holds a domain's own label objects (``Variable.values``, or literals, since labels
are interned) can be converted without looking at a single string: each entry's address is looked up in an
:class:`AddressTable` of the labels' addresses. Identity implies equality, so a match cannot be wrong; an
entry that matches nothing (a string read from a file) is left to the caller, who converts it by value.
``bprog.variables`` uses it for one column, ``bprog.engine.labels`` for every column of a batch at once.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

IDS_ARE_ADDRESSES = sys.implementation.name == "cpython"  # id() is the object's address, which a column holds
EMPTY = np.uint64(2**64 - 1)  # an empty slot's key: no key is this (user-space addresses are below 2**56)
HASH_TRIES = 64  # multipliers tried per table size


def _pointers(column: np.ndarray) -> np.ndarray:
    """The pointers a C-contiguous object column holds, as integers: a read-only view (no copy) of its
    buffer, which keeps the column alive; nothing is dereferenced. (A memoryview of an object array
    exports its pointers with format "O"; cast to bytes, numpy reads them as integers.)"""
    return np.frombuffer(column.data.cast("B"), dtype=np.intp)


def addresses(columns: Sequence[Any]) -> np.ndarray | None:
    """The addresses of the objects in equal-length 1-D object columns, shape (columns, rows); None when
    a column is something else (or on an interpreter whose ``id`` is not an address)."""
    if not IDS_ARE_ADDRESSES:
        return None
    rows = len(columns[0]) if columns else 1
    out = np.empty((len(columns), rows), dtype=np.intp)
    for j, column in enumerate(columns):
        if type(column) is not np.ndarray or column.dtype.kind != "O" or column.shape != (rows,):
            return None
        out[j] = _pointers(column if column.flags.c_contiguous else np.ascontiguousarray(column))
    return out


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity
class AddressTable:
    """Keys (addresses, possibly tagged in their top bits) to numbers, by a perfect hash: a key's slot is
    ``(key * multiplier mod 2**64) >> shift``, and no two keys share one, so a lookup is a multiply, a
    shift and two takes, with no search."""

    multiplier: np.uint64
    shift: np.uint64
    keys: np.ndarray  # per slot: its key, or EMPTY
    values: np.ndarray  # per slot: its key's number

    @staticmethod
    def of(keys: Sequence[int], values: Sequence[int]) -> "AddressTable | None":
        """The table of ``keys`` (distinct, non-negative, below 2**63) to ``values``; None when ids are not
        addresses here, or no multiplier tried puts every key in its own slot."""
        if not IDS_ARE_ADDRESSES:
            return None
        keyed = np.array(keys, dtype=np.int64).view(np.uint64)
        found = _perfect_hash(keyed)
        if found is None:
            return None
        multiplier, bits, slots = found
        table = np.full(1 << bits, EMPTY, dtype=np.uint64)
        table[slots] = keyed
        per_slot = np.zeros(1 << bits, dtype=np.intp)
        per_slot[slots] = values
        return AddressTable(multiplier, np.uint64(64 - bits), table, per_slot)

    def look_up(self, keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each key's number, and whether it is one of the table's (where not, its number means nothing);
        ``keys`` is an array of uint64 of any shape."""
        slot = keys * self.multiplier
        slot >>= self.shift
        slot = slot.view(np.int64)  # in range by construction: below the table's 2**bits slots
        hit = self.keys.take(slot) == keys
        return self.values.take(slot, out=slot, mode="clip"), hit  # (in place: each slot read, then written)


def _perfect_hash(keys: np.ndarray) -> tuple[np.uint64, int, np.ndarray] | None:
    """A multiplier and a table size (bits) that put every key in its own slot, and the slots; the
    multipliers come from a fixed seed, so the same keys get the same table every time."""
    rng = np.random.default_rng(0)
    least = max(int(len(keys) - 1).bit_length(), 1)
    for bits in range(least + 1, least + 5):
        shift = np.uint64(64 - bits)
        for multiplier in rng.integers(1, 2**63, size=HASH_TRIES, dtype=np.uint64) | np.uint64(1):
            slots = ((keys * multiplier) >> shift).view(np.int64)
            if len(np.unique(slots)) == len(keys):
                return multiplier, bits, slots
    return None
