"""Rows with missing cells, as integer codes: each variable's domain index, or -1 where the cell is missing.

A cell is missing when it is empty, or (as text) one of the missing symbols
(``NA`` and ``?`` by default), or NaN in a numeric array. Every other cell must
be a value of its variable, with the located error of complete data. A
*pattern* is the set of columns missing in a row: EM's E step asks one
question per pattern, for all the rows that share it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..data import Data, to_indices
from ..errors import DataError
from ..variables import Variable

MISSING_SYMBOLS = ("NA", "?")
MISSING = -1


def missing_mask(column: np.ndarray, symbols: Sequence[str]) -> np.ndarray:
    """Where ``column`` holds a missing cell: empty text, one of ``symbols``, or NaN."""
    if column.dtype.kind == "f":
        return np.isnan(column)
    if column.dtype.kind not in "UO":
        return np.zeros(len(column), dtype=bool)
    text = np.char.strip(column.astype(str))
    return np.isin(text, ["", *symbols])


def coded(data: Data, variables: Sequence[Variable], symbols: Sequence[str] = MISSING_SYMBOLS) -> np.ndarray:
    """The rows of ``data`` as codes (rows, variables): domain indices, -1 where missing (int16, or wider)."""
    dtype = np.int16 if max((v.card for v in variables), default=1) < (1 << 15) else np.int64
    codes = np.full((data.rows, len(variables)), MISSING, dtype=dtype)
    for j, var in enumerate(variables):
        column = data.column(var.name)
        present = ~missing_mask(column, symbols)
        if present.all():
            codes[:, j] = to_indices(data, [var])[var.name]
        elif present.any():
            codes[present, j] = to_indices(data.take(present), [var])[var.name]
    return codes


@dataclass(frozen=True, eq=False)
class Patterns:
    """The distinct missing patterns of a block of codes: ``masks[p]`` (which columns are missing), and for
    each row the pattern it has (``of_row``)."""

    masks: np.ndarray  # (patterns, variables) bool
    of_row: np.ndarray  # (rows,) pattern number

    @classmethod
    def of(cls, codes: np.ndarray) -> "Patterns":
        missing = codes < 0
        if missing.shape[1] <= 62:  # one integer key per row: a far cheaper unique than over rows
            keys = missing.astype(np.int64) @ (np.int64(1) << np.arange(missing.shape[1], dtype=np.int64))
            unique, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
            return cls(missing[first], inverse.reshape(-1))
        masks, inverse = np.unique(missing, axis=0, return_inverse=True)
        return cls(masks, inverse.reshape(-1))

    def rows(self, pattern: int) -> np.ndarray:
        return np.flatnonzero(self.of_row == pattern)


def check_not_all_missing(codes: np.ndarray, source: str, names: Sequence[str]) -> None:
    """A DataError when no row has any observed cell: EM would have nothing to learn from."""
    if codes.size and (codes < 0).all():
        raise DataError(f"{source}: every cell of {', '.join(names)} is missing in every row; "
                        "there is nothing to learn from")
