"""What every learner shares: the accumulate/finalize protocol and cell bookkeeping.

A learner turns batches of rows into sufficient statistics (``accumulate``,
which returns new statistics and never changes the old ones) and statistics
into a new immutable form (``finalize``). Statistics of two batches ``merge``
into the statistics of both, so data can stream in chunks in any order.
A *cell* is one configuration of the term's Right variables.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..errors import DataError
from ..forms.base import Scope
from ..variables import Variable
from .config import LearnConfig

Batch = Mapping[str, np.ndarray]  # variable name -> domain indices, one entry per row


def flat_index(batch: Batch, variables: Sequence[Variable]) -> np.ndarray:
    """Row-major position of each row's configuration of ``variables`` (0 when there are none)."""
    rows = len(next(iter(batch.values()))) if batch else 0
    if not variables:
        return np.zeros(rows, dtype=np.intp)
    return np.ravel_multi_index([batch[v.name] for v in variables], tuple(v.card for v in variables))


def cell_label(right: Sequence[Variable], combo: Sequence[int]) -> str:
    return " ".join(f"{v.name}={v.values[i]}" for v, i in zip(right, combo)) or "(the only cell)"


def check_unseen(scope: Scope, config: LearnConfig, cell_counts: np.ndarray, sources: tuple[str, ...]) -> np.ndarray:
    """The mask of empty cells; under ``unseen: error`` a DataError naming them; never all-empty with ``pooled``."""
    empty = cell_counts == 0
    where = f"learning {scope.text()} from {', '.join(dict.fromkeys(sources)) or '(no data)'}"
    if empty.any() and config.unseen == "error":
        combos = np.argwhere(empty)
        shown = "; ".join(cell_label(scope.right, c) for c in combos[:5])
        more = f" and {len(combos) - 5} more" if len(combos) > 5 else ""
        raise DataError(f"{where}: no samples for {shown}{more} ({len(combos)} of {empty.size} cells); "
                        "give more data, or set unseen: uniform or pooled")
    if empty.all() and config.unseen == "pooled":
        raise DataError(f"{where}: no samples at all, so there is nothing to pool for unseen cells")
    return empty


def pool_axes(scope: Scope, config: LearnConfig) -> tuple[int, ...]:
    """The Right axes an unseen cell's ``pooled`` estimate sums over: the ``pool`` variables, or all."""
    names = [v.name for v in scope.right]
    return tuple(names.index(n) for n in config.pool) if config.pool else tuple(range(len(names)))


def pooled_over(values: np.ndarray, axes: tuple[int, ...]) -> np.ndarray:
    """``values`` (leading axes: the Right variables) summed over ``axes``, broadcast back to every cell."""
    return np.broadcast_to(values.sum(axis=axes, keepdims=True), values.shape)
