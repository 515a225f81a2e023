"""Learning a gaussian: mean and covariance of the Left conjunction per Right configuration.

For each cell (configuration of the Right variables) with n samples x_1..x_n
of the k Left variables, the estimates are the maximum-likelihood ones:

    mean = (1/n) sum x_i          cov = (1/n) sum (x_i - mean)(x_i - mean)^T

On a ``circular`` Left variable the mean is the circular mean (the direction
of the sum of the unit vectors of the samples' angles, mapped back to the
domain's units) and the deviations x_i - mean are wrapped into [-P/2, P/2)
for the period P, so the sd is the root-mean-square wrapped deviation (the
deviations are taken from the circular mean, not re-centred: the Gaussian
form measures its wrapped differences from the mean it is given).

**Floor** (``min_sd``, per Left variable; default half the variable's grid
step): measured in units of each variable's ``min_sd``, no direction of the
Gaussian has a standard deviation below 1. Precisely, with F = diag(min_sd),
the eigenvalues of F^-1 cov F^-1 are raised to at least 1. In one dimension
this is ``sd = max(sd, min_sd)``; for a diagonal covariance each variable's sd
is floored at its own ``min_sd``; a cell whose samples are all equal (or
perfectly correlated) gets a proper, invertible covariance. A covariance that
needs no floor is left exactly as estimated.

**Unseen cells** (``unseen``): ``uniform`` gives a Gaussian centred on the
domain with sd 1000 times the domain's width (uniform over the domain within
1e-6); ``pooled`` gives the estimate from all samples pooled over the cells
(floored likewise); ``{pooled: [V...]}`` the estimate from the samples of the
cells that differ from it only in V... (from all samples if those are empty
too); ``error`` refuses, naming the empty cells.

**Trimming** (``trim``, per Left variable): in each cell, the samples whose
value of a trimmed variable is farther than its ``trim`` (within rounding)
from the cell's median of that variable are left out of the cell's estimates
(mean, covariance and pooled estimates). The median is the sample value with
the least total distance to the cell's samples (the first such value in the
domain's order on ties; on a circular variable distances are wrapped).
Several trimmed variables are trimmed one after the other, in Left order,
each median taken over the samples still kept, so every cell with samples
keeps at least one.

**Tied covariance** (``covariance: tied``): one covariance for every cell, the
pooled within-cell maximum-likelihood covariance sum_c n_c cov_c / sum_c n_c
(each cell's deviations from its own mean), floored once; means stay per cell.
With ``unseen: pooled`` an unseen cell gets the pooled mean and the tied
covariance.

Sufficient statistics (exact, and merged by addition): per cell and per
configuration q of the *grouped* Left variables (circular or trimmed), the
count, the sum of the other Left values, and the sum of their outer products.
Those values are shifted by a reference point of their domain so the sums
stay small.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..forms.base import Scope
from ..variables import Variable
from .base import Batch, check_unseen, flat_index, pool_axes, pooled_over
from .config import LearnConfig, grouped_left
from .forms import LearnedGaussian, Provenance

UNIFORM_WIDTHS = 1000.0


@dataclass(frozen=True, eq=False)
class GaussianStats:
    """``count`` (cells, Q); ``sums`` (cells, Q, m); ``outer`` (cells, Q, m, m); Q grouped configurations."""

    count: np.ndarray
    sums: np.ndarray
    outer: np.ndarray
    right_shape: tuple[int, ...]
    rows: int = 0

    def merge(self, other: "GaussianStats") -> "GaussianStats":
        return GaussianStats(self.count + other.count, self.sums + other.sums, self.outer + other.outer,
                             self.right_shape, self.rows + other.rows)

    @property
    def cell_counts(self) -> np.ndarray:
        return self.count.sum(axis=1).reshape(self.right_shape)

    def pooled(self) -> "GaussianStats":
        """All cells summed into one."""
        return GaussianStats(self.count.sum(0, keepdims=True), self.sums.sum(0, keepdims=True),
                             self.outer.sum(0, keepdims=True), (), self.rows)


@dataclass(frozen=True)
class GaussianLearner:
    scope: Scope
    config: LearnConfig

    @cached_property
    def grouped(self) -> tuple[Variable, ...]:
        """Left variables whose statistics are kept per value: circular ones (circular mean) and trimmed ones."""
        return grouped_left(self.scope, self.config.trim)

    @cached_property
    def linear(self) -> tuple[Variable, ...]:
        """The other Left variables, summed."""
        return tuple(v for v in self.scope.left if v not in self.grouped)

    @cached_property
    def references(self) -> np.ndarray:
        return np.array([v.points[v.card // 2] for v in self.linear])

    @property
    def n_cells(self) -> int:
        return int(np.prod([v.card for v in self.scope.right]))

    @property
    def n_grouped(self) -> int:
        return int(np.prod([v.card for v in self.grouped]))

    def empty(self) -> GaussianStats:
        cells, q, m = self.n_cells, self.n_grouped, len(self.linear)
        return GaussianStats(np.zeros((cells, q), dtype=np.int64), np.zeros((cells, q, m)),
                             np.zeros((cells, q, m, m)), tuple(v.card for v in self.scope.right))

    def accumulate(self, stats: GaussianStats, batch: Batch, weights: np.ndarray | None = None,
                   rows: int | None = None) -> GaussianStats:
        """``weights`` (one per entry of ``batch``) weight the samples, as EM's E step gives them; ``rows`` is
        then the number of data rows they stand for."""
        group = flat_index(batch, self.scope.right) * self.n_grouped + flat_index(batch, self.grouped)
        size = self.n_cells * self.n_grouped
        m = len(self.linear)
        y = [v.points[batch[v.name]] - ref for v, ref in zip(self.linear, self.references)]
        count = np.bincount(group, weights=weights, minlength=size)
        sums = np.zeros((size, m))
        outer = np.zeros((size, m, m))
        for a in range(m):
            weighted = y[a] if weights is None else y[a] * weights
            sums[:, a] = np.bincount(group, weights=weighted, minlength=size)
            for b in range(a, m):
                outer[:, a, b] = outer[:, b, a] = np.bincount(group, weights=weighted * y[b], minlength=size)
        cells, q = self.n_cells, self.n_grouped
        batch_stats = GaussianStats(count.reshape(cells, q), sums.reshape(cells, q, m),
                                    outer.reshape(cells, q, m, m), stats.right_shape,
                                    len(group) if rows is None else rows)
        return stats.merge(batch_stats)

    def finalize(self, stats: GaussianStats, sources: tuple[str, ...] = ()) -> LearnedGaussian:
        cells = stats.cell_counts
        empty = check_unseen(self.scope, self.config, cells, sources).reshape(-1)
        kept = self.trimmed(stats)
        mean, cov = self.moments(kept)
        if self.config.covariance == "tied" and not empty.all():
            tied = floor_covariance(self.tied(kept, cov)[None], self.floors())[0]  # floored once, for every cell
            cov = np.array(np.broadcast_to(tied, cov.shape))
        else:
            tied = None
            mean, cov = self.floored(mean, cov)
        if empty.any():
            fill_mean, fill_cov = self._unseen(kept, tied)
            mean[empty], cov[empty] = fill_mean[empty], fill_cov[empty]
        k = len(self.scope.left)
        # C order, as the spec reader builds them (a saved and reloaded form has the same layout)
        mean = np.ascontiguousarray(mean.reshape(stats.right_shape + (k,)))
        cov = np.ascontiguousarray(cov.reshape(stats.right_shape + (k, k)))
        mean.setflags(write=False)
        cov.setflags(write=False)
        trimmed = int(stats.count.sum() - kept.count.sum())
        return LearnedGaussian(self.scope, mean, cov, Provenance(self.config, sources, stats.rows, cells, trimmed))

    # -- estimates ---------------------------------------------------------
    def moments(self, stats: GaussianStats) -> tuple[np.ndarray, np.ndarray]:
        """Mean (cells, k) and ML covariance (cells, k, k) in Left order; empty cells give 0s."""
        count = stats.count.astype(float)
        n = count.sum(axis=1)
        inv_n = np.divide(1.0, n, out=np.zeros_like(n), where=n > 0)
        g_mean, dev = self._grouped_moments(count, inv_n)  # (cells, g), (cells, Q, g)
        l_mean = stats.sums.sum(axis=1) * inv_n[:, None]  # shifted by the references
        centred = stats.sums - count[:, :, None] * l_mean[:, None, :]  # (cells, Q, m)
        gg = np.einsum("nq,nqa,nqb->nab", count, dev, dev) * inv_n[:, None, None]
        gl = np.einsum("nqa,nqb->nab", dev, centred) * inv_n[:, None, None]
        ll = stats.outer.sum(axis=1) * inv_n[:, None, None] - np.einsum("na,nb->nab", l_mean, l_mean)
        g, m = len(self.grouped), len(self.linear)
        block = np.zeros((len(n), g + m, g + m))
        block[:, :g, :g], block[:, :g, g:], block[:, g:, :g], block[:, g:, g:] = gg, gl, np.swapaxes(gl, 1, 2), ll
        order = self._left_order()
        mean = np.concatenate([g_mean, l_mean + self.references], axis=1)[:, order]
        return mean, block[:, order][:, :, order]

    def _grouped_values(self) -> np.ndarray:
        """The values of the grouped Left variables in each grouped configuration, shape (Q, g)."""
        return np.stack([v.points[i] for v, i in zip(self.grouped, self._grouped_indices())], axis=1) \
            if self.grouped else np.zeros((1, 0))

    def _grouped_indices(self) -> tuple[np.ndarray, ...]:
        """For each grouped variable, the index of its value in each grouped configuration, shape (Q,)."""
        return np.unravel_index(np.arange(self.n_grouped), tuple(v.card for v in self.grouped))

    def _grouped_moments(self, count: np.ndarray, inv_n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per cell, the mean of each grouped variable (circular mean if circular) and each configuration's
        deviation from it (wrapped if circular)."""
        values = self._grouped_values()
        cells, q = count.shape
        if not self.grouped:
            return np.zeros((cells, 0)), np.zeros((cells, q, 0))
        means, devs = [], []
        for j, var in enumerate(self.grouped):
            if var.circular:
                period, start = var.period, var.points[0]
                angle = 2 * np.pi * (values[:, j] - start) / period
                direction = np.arctan2(count @ np.sin(angle), count @ np.cos(angle))
                low = start - period / (2 * var.card)  # half a step below the first value
                mean = low + np.mod(start + direction * period / (2 * np.pi) - low, period)
                dev = wrap(values[None, :, j] - mean[:, None], period)
            else:
                mean = (count @ values[:, j]) * inv_n
                dev = np.broadcast_to(values[None, :, j] - mean[:, None], (cells, q))
            means.append(mean)
            devs.append(dev)
        return np.stack(means, axis=1), np.stack(devs, axis=2)

    def trimmed(self, stats: GaussianStats) -> GaussianStats:
        """The statistics without the samples farther than ``trim`` from their cell's median (module docstring)."""
        if not self.config.trim:
            return stats
        keep = np.ones(stats.count.shape, dtype=bool)
        for var, index in zip(self.grouped, self._grouped_indices()):
            limit = self.config.trim.get(var.name)
            if limit is None:
                continue
            distance = value_distance(var)  # (card, card)
            onehot = np.eye(var.card)[index]  # (Q, card)
            marginal = np.where(keep, stats.count, 0) @ onehot  # (cells, card): kept samples per value of var
            cost = np.where(marginal > 0, marginal @ distance, np.inf)  # total distance to each sample value
            centre = np.argmin(cost, axis=1)  # the first minimiser; a cell without samples keeps index 0
            keep &= distance[index[None, :], centre[:, None]] <= limit * (1 + 1e-9)  # within rounding
        return GaussianStats(np.where(keep, stats.count, 0), stats.sums * keep[..., None],
                             stats.outer * keep[..., None, None], stats.right_shape, stats.rows)

    def tied(self, stats: GaussianStats, cov: np.ndarray) -> np.ndarray:
        """The pooled within-cell covariance: the cells' ML covariances weighted by their sample counts."""
        n = stats.count.sum(axis=1).astype(float)
        return np.einsum("c,cab->ab", n, cov) / n.sum()

    def _left_order(self) -> list[int]:
        """Positions in (grouped..., linear...) of each Left variable in scope order."""
        ordered = list(self.grouped) + list(self.linear)
        return [next(i for i, g in enumerate(ordered) if g is v) for v in self.scope.left]

    def floors(self) -> np.ndarray:
        return np.array([self.config.min_sd.get(v.name, default_floor(v)) for v in self.scope.left])

    def floored(self, mean: np.ndarray, cov: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return mean, floor_covariance(cov, self.floors())

    def _unseen(self, stats: GaussianStats, tied: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """What an unseen cell gets, for every cell: mean (cells, k) and covariance (cells, k, k)."""
        k, cells = len(self.scope.left), self.n_cells
        if self.config.unseen == "pooled":
            pooled = self._pooled(stats, pool_axes(self.scope, self.config))
            mean, cov = self.moments(pooled)
            lonely = pooled.count.sum(axis=1) == 0  # no cell around it has samples either: pool them all
            if lonely.any():
                every_mean, every_cov = self.moments(stats.pooled())
                mean[lonely], cov[lonely] = every_mean[0], every_cov[0]
            return mean, (floor_covariance(cov, self.floors()) if tied is None else np.broadcast_to(tied, cov.shape))
        left = self.scope.left
        width = np.array([v.period if v.circular else np.ptp(v.points) + grid_step(v) for v in left])
        centre = np.array([v.points[0] if v.circular else (v.points.min() + v.points.max()) / 2 for v in left])
        return (np.broadcast_to(centre, (cells, k)),
                np.broadcast_to(np.diag((UNIFORM_WIDTHS * width) ** 2), (cells, k, k)))

    def _pooled(self, stats: GaussianStats, axes: tuple[int, ...]) -> GaussianStats:
        """Each cell's statistics replaced by those summed over the cells that differ from it only on ``axes``."""
        shape = stats.right_shape

        def pool(a: np.ndarray) -> np.ndarray:
            return pooled_over(a.reshape(shape + a.shape[1:]), axes).reshape(a.shape)

        return GaussianStats(pool(stats.count), pool(stats.sums), pool(stats.outer), shape, stats.rows)


def wrap(diff: np.ndarray, period: float) -> np.ndarray:
    """A difference of angles wrapped into [-period/2, period/2)."""
    half = period / 2
    return np.mod(diff + half, period) - half


def value_distance(var: Variable) -> np.ndarray:
    """|a - b| between every two values of a numeric variable, wrapped on a circular one; shape (card, card)."""
    diff = var.points[:, None] - var.points[None, :]
    return np.abs(wrap(diff, var.period) if var.circular else diff)


def grid_step(var: Variable) -> float:
    """The smallest spacing of a numeric domain (1 for a single value)."""
    pts = np.sort(var.points)
    return float(np.diff(pts).min()) if len(pts) > 1 else 1.0


def default_floor(var: Variable) -> float:
    return 0.5 * grid_step(var)


def floor_covariance(cov: np.ndarray, floors: np.ndarray) -> np.ndarray:
    """Raise the eigenvalues of F^-1 cov F^-1 to at least 1 (F = diag(floors)); see the module docstring."""
    out = np.array(cov, dtype=float)
    if out.shape[-1] == 1:
        out[..., 0, 0] = np.maximum(out[..., 0, 0], floors[0] ** 2)
        return out
    scale = np.outer(floors, floors)
    z = out / scale
    eig, vec = np.linalg.eigh(z)
    low = eig.min(axis=-1) < 1
    if low.any():
        fixed = np.einsum("nab,nb,ncb->nac", vec[low], np.maximum(eig[low], 1.0), vec[low]) * scale
        out[low] = (fixed + np.swapaxes(fixed, -1, -2)) / 2
    return out
