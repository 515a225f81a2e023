"""Text columns of a CSV chunk without quotes, cut in numpy: no Python object per cell.

The chunk's bytes are cut at every comma and line end; the cells of one
column are every ``width``-th span. A column whose cells are all short (at
most :data:`KEY_BYTES` bytes) is keyed exactly by its bytes, packed into
unsigned integers; ``np.unique`` of the keys gives the column's distinct
cells (decoded and stripped once each) and each row's position among them.
Labels such as a network's states (``TRUE``, ``NORMAL``, ``ONESIDED``) are
that short; a column with a longer cell returns None, for the caller's slower
reader.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

KEY_BYTES = 24  # three 8-byte words per cell at most
SAMPLE = 512  # rows whose distinct cells are looked for first
_COMMA, _NEWLINE = ord(","), ord("\n")


def split_columns(rows: Sequence[str], width: int, positions: Sequence[int]
                  ) -> list[tuple[list[str], np.ndarray]] | None:
    """Each column at ``positions`` as its distinct cells (decoded, stripped) and each row's position among
    them; None when a column has a cell longer than KEY_BYTES bytes. Every row must have ``width`` cells and
    no quote."""
    data = np.frombuffer(("\n".join(rows) + "\n").encode("utf-8"), dtype=np.uint8)
    ends = np.flatnonzero((data == _COMMA) | (data == _NEWLINE))
    if len(ends) != len(rows) * width:
        return None
    starts = np.concatenate([[0], ends[:-1] + 1])
    padded = np.concatenate([data, np.zeros(KEY_BYTES + 16 - len(data) % 8, dtype=np.uint8)])  # whole words
    words = padded.view("<u8")  # reads past the end stay in bounds
    out = []
    for position in positions:
        column = _column(data, words, starts[position::width], ends[position::width])
        if column is None:
            return None
        out.append(column)
    return out


def _word(words: np.ndarray, starts: np.ndarray, left: np.ndarray) -> np.ndarray:
    """The 8 bytes from each start as one little-endian integer (from the two aligned words they span), the
    bytes past the cell's end (``left`` bytes remain in it) zeroed."""
    index, shift = starts >> 3, (starts & 7).astype(np.uint64) * np.uint64(8)
    low, high = words.take(index), words.take(index + 1)
    spill = np.where(shift > 0, high << (np.uint64(64) - np.maximum(shift, np.uint64(1))), np.uint64(0))
    word = (low >> shift) | spill
    keep = np.clip(left, 0, 8).astype(np.uint64) * np.uint64(8)
    mask = np.where(keep >= 64, np.uint64(0xFFFFFFFFFFFFFFFF),
                    (np.uint64(1) << np.minimum(keep, np.uint64(63))) - np.uint64(1))
    return word & mask


def _factorize(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first row of each distinct key (rows of ``keys``) and each row's distinct key number.

    The distinct keys of the first SAMPLE rows usually are all of them: each row is then found among those by
    binary search on a hash of its key, and checked equal to the key found (exact: a row that is not
    found, or whose hash collides, sends the whole column to ``np.unique``)."""
    hashed = keys[:, 0].copy()
    with np.errstate(over="ignore"):
        for k in range(1, keys.shape[1]):
            hashed = hashed * np.uint64(0x9E3779B97F4A7C15) + keys[:, k]
    known, first = np.unique(hashed[:SAMPLE], return_index=True)
    position = np.minimum(np.searchsorted(known, hashed), len(known) - 1)
    if (known[position] == hashed).all() and (keys[first[position]] == keys).all():
        return first, position
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return first, inverse.reshape(-1)


def _column(data: np.ndarray, words: np.ndarray, starts: np.ndarray, ends: np.ndarray
            ) -> tuple[list[str], np.ndarray] | None:
    lengths = ends - starts
    longest = int(lengths.max(initial=0))
    if longest > KEY_BYTES:
        return None
    parts = [_word(words, starts + 8 * w, lengths - 8 * w) for w in range(max(1, -(-longest // 8)))]
    keys = np.stack([lengths.astype(np.uint64)] + parts, axis=1)  # the length first: "a" and "a\0" differ
    first, inverse = _factorize(keys)
    texts = [bytes(data[starts[i]:ends[i]]).decode("utf-8").strip() for i in first]
    return texts, inverse.reshape(-1)
