"""Learning a table: counts per Right configuration with a symmetric Dirichlet prior.

For each cell (configuration r of the Right variables) with counts n(l, r) of
the Left configurations l, n(r) samples in all and K Left configurations:

    P(l | r) = (n(l, r) + alpha) / (n(r) + K alpha)

``alpha`` = 1 is Laplace's rule (``prior: laplace``), 0 is maximum likelihood
(``prior: none``). A cell without samples follows ``unseen``: ``uniform``
gives 1/K, ``pooled`` gives the same formula applied to the counts pooled
over all cells (the Left marginal), ``{pooled: [V...]}`` to the counts of the
cells that differ from it only in V... (all cells if those are empty too),
``error`` refuses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..forms.base import Scope
from .base import Batch, check_unseen, flat_index, pool_axes, pooled_over
from .config import LearnConfig
from .forms import LearnedTable, Provenance


@dataclass(frozen=True, eq=False)
class TableStats:
    """``counts`` has axes right..., left... (the axes of the table's ``probs``)."""

    counts: np.ndarray
    n_left: int
    rows: int = 0

    def merge(self, other: "TableStats") -> "TableStats":
        return TableStats(self.counts + other.counts, self.n_left, self.rows + other.rows)

    @property
    def cell_counts(self) -> np.ndarray:
        return self.counts.sum(axis=tuple(range(self.counts.ndim - self.n_left, self.counts.ndim)))


@dataclass(frozen=True)
class TableLearner:
    scope: Scope
    config: LearnConfig

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(v.card for v in self.scope.right + self.scope.left)

    def empty(self) -> TableStats:
        return TableStats(np.zeros(self.shape, dtype=np.int64), len(self.scope.left))

    def accumulate(self, stats: TableStats, batch: Batch, weights: np.ndarray | None = None,
                   rows: int | None = None) -> TableStats:
        """``weights`` (one per entry of ``batch``) make the counts expected counts, as EM's E step gives them;
        ``rows`` is then the number of data rows they stand for."""
        flat = flat_index(batch, self.scope.right + self.scope.left)
        counts = np.bincount(flat, weights=weights, minlength=int(np.prod(self.shape))).reshape(self.shape)
        return stats.merge(TableStats(counts, len(self.scope.left), len(flat) if rows is None else rows))

    def finalize(self, stats: TableStats, sources: tuple[str, ...] = ()) -> LearnedTable:
        cells = stats.cell_counts
        empty = check_unseen(self.scope, self.config, cells, sources)
        n_left = len(self.scope.left)
        left_axes = tuple(range(stats.counts.ndim - n_left, stats.counts.ndim))
        probs = dirichlet_mean(stats.counts, self.config.alpha, left_axes)
        if empty.any():
            probs[empty] = self._unseen_rows(stats, left_axes)[empty]
        probs = np.ascontiguousarray(probs)
        probs.setflags(write=False)
        return LearnedTable(self.scope, probs, Provenance(self.config, sources, stats.rows, cells))

    def _unseen_rows(self, stats: TableStats, left_axes: tuple[int, ...]) -> np.ndarray:
        """What an unseen cell gets, for every cell (shape of the counts)."""
        left_shape = tuple(v.card for v in self.scope.left)
        if self.config.unseen != "pooled":
            return np.full(stats.counts.shape, 1.0 / int(np.prod(left_shape)))
        every = pooled_over(stats.counts, tuple(range(len(self.scope.right))))
        counts = pooled_over(stats.counts, pool_axes(self.scope, self.config))
        seen = counts.sum(axis=left_axes, keepdims=True) > 0
        return dirichlet_mean(np.where(seen, counts, every), self.config.alpha, left_axes)


def dirichlet_mean(counts: np.ndarray, alpha: float, left_axes: tuple[int, ...]) -> np.ndarray:
    """(counts + alpha) / (total + K alpha) over ``left_axes``; an all-zero cell gives 0s (filled later)."""
    k = int(np.prod([counts.shape[a] for a in left_axes]))
    num = counts + alpha
    den = counts.sum(axis=left_axes, keepdims=True) + k * alpha
    with np.errstate(invalid="ignore", divide="ignore"):
        probs = np.where(den > 0, num / np.where(den > 0, den, 1), 0.0)
    return probs.astype(float)
