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
    padded = np.concatenate([data, np.zeros(KEY_BYTES + 8, dtype=np.uint8)])  # reads past the end stay in bounds
    windows = np.lib.stride_tricks.sliding_window_view(padded, 8)
    out = []
    for position in positions:
        column = _column(data, windows, starts[position::width], ends[position::width])
        if column is None:
            return None
        out.append(column)
    return out


def _word(windows: np.ndarray, starts: np.ndarray, left: np.ndarray) -> np.ndarray:
    """The 8 bytes from each start as one little-endian integer, the bytes past the cell's end (``left``
    bytes remain in it) zeroed."""
    word = np.ascontiguousarray(windows[starts]).view("<u8").reshape(-1)
    keep = np.clip(left, 0, 8).astype(np.uint64) * np.uint64(8)
    mask = np.where(keep >= 64, np.uint64(0xFFFFFFFFFFFFFFFF),
                    (np.uint64(1) << np.minimum(keep, np.uint64(63))) - np.uint64(1))
    return word & mask


def _column(data: np.ndarray, windows: np.ndarray, starts: np.ndarray, ends: np.ndarray
            ) -> tuple[list[str], np.ndarray] | None:
    lengths = ends - starts
    longest = int(lengths.max(initial=0))
    if longest > KEY_BYTES:
        return None
    words = [_word(windows, starts + 8 * w, lengths - 8 * w) for w in range(max(1, -(-longest // 8)))]
    if longest <= 7:  # one word: seven bytes and the length ("a" and "a\0" differ)
        keys = words[0] | (lengths.astype(np.uint64) << np.uint64(56))
        _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    else:
        keys = np.stack([lengths.astype(np.uint64)] + words, axis=1)
        _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    texts = [bytes(data[starts[i]:ends[i]]).decode("utf-8").strip() for i in first]
    return texts, inverse.reshape(-1)
