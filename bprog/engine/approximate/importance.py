"""Likelihood weighting: ancestral samples of the hidden variables, weighted by the evidence.

Each term is visited in topological order, for all samples at once. A term
with no known Left variable draws its Left block from its table given the
sampled parents. A term whose Left variables are all known multiplies the
weight by its probability. A term with some known Left variables draws the
others from the table sliced at the known values, renormalised, and
multiplies the weight by the slice's mass: that keeps the estimate exact in
expectation for joint Left blocks. Likelihoods multiply the weight by the
weight vector at the sampled value. Weights stay in log space throughout.

The estimate is self-normalised: p(s) = sum_i w_i [x_i = s] / sum_i w_i.
Kish's effective sample size is n_e = (sum_i w_i)^2 / sum_i w_i^2.
Its variance is the larger of the delta method's (first-order Taylor
expansion of the ratio), sum_i w_i^2 ([x_i = s] - p(s))^2 / (sum_i w_i)^2,
and a binomial proportion's from n_e draws with Agresti and Coull's two
added successes and failures, q (1 - q) / (n_e + 4) with
q = (n_e p(s) + 2) / (n_e + 4). The delta method's variance is estimated
from the same samples as p(s): where few heavy draws reach a value, both
collapse together and p(s) +- 2 SE covered the exact answer only 74-89 %
of the time at 500 samples (child, P(Disease | CO2Report XrayReport
GruntingReport), 400 seeds). The floor keeps a value seldom or never drawn
from claiming a tiny error; with it, coverage is 95-99 % at 500, 2,000 and
10,000 samples (tests/test_approximate_coverage.py).
"""

from __future__ import annotations

import math

import numpy as np

from .answer import ApproximateAnswer
from .model import ApproximationError, Model, sliced_log_table

# Samples held in memory at once: chunk rows times kept variables (intp each).
CHUNK_ENTRIES = 1 << 22


def likelihood_weighting(model: Model, samples: int, rng: np.random.Generator) -> ApproximateAnswer:
    """Estimate P(search | evidence) from ``samples`` weighted samples, drawn in chunks."""
    sums = _WeightSums(math.prod(model.search_shape))
    chunk = max(1, min(samples, CHUNK_ENTRIES // max(1, len(model.cards))))
    done = 0
    while done < samples:
        rows = min(chunk, samples - done)
        values, log_w = draw_weighted(model, rows, rng)
        sums.add(search_index(model, values), log_w)
        done += rows
    if sums.empty:
        raise ApproximationError(
            f"importance sampling: all {samples:,} samples have weight 0 given {model.describe_evidence()}: "
            "the evidence is impossible, or too unlikely for likelihood weighting to reach it. Ask exactly, "
            "or try method 'gibbs', or many more samples")
    probs, stderr, ess = sums.estimate()
    shape = model.search_shape
    return ApproximateAnswer(probs.reshape(shape), "importance", stderr=stderr.reshape(shape), samples=samples,
                             effective_samples=ess)


def draw_weighted(model: Model, rows: int, rng: np.random.Generator) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """``rows`` ancestral samples of the hidden variables (value indices) and their log weights.

    Per term, the work on the table (the known Left values' mass, cumulative
    probabilities) is done once per parent configuration; per sample, only a
    gather, a comparison and a sum remain.
    """
    values = {n: np.full(rows, i, dtype=np.intp) for n, i in model.evidence.items()}
    log_w = np.zeros(rows)
    for form in model.terms:
        left = [v.name for v in form.scope.left]
        hidden = [n for n in left if n not in model.evidence]
        names, table = sliced_log_table(form, {n: model.evidence[n] for n in left if n in model.evidence})
        right_cards = tuple(v.card for v in form.scope.right)
        parents = parent_index([values[v.name] for v in form.scope.right], right_cards, rows)
        columns = table.reshape(-1, math.prod(right_cards))  # (hidden Left configurations, parent configurations)
        if not hidden:
            log_w += columns[0, parents]
            continue
        log_mass, cumulative = _column_cumulative(columns)
        if len(hidden) < len(left):  # the known Left values' mass given the parents
            log_w += log_mass[parents]
        u = rng.random(rows)
        drawn = np.minimum((cumulative[:, parents] <= u).sum(axis=0), columns.shape[0] - 1)
        cards = tuple(model.cards[n] for n in hidden)
        for name, index in zip(hidden, np.unravel_index(drawn, cards) if len(hidden) > 1 else (drawn,)):
            values[name] = index.astype(np.intp, copy=False)
            if name in model.log_likelihood:
                log_w += model.log_likelihood[name][index]
    return values, log_w


def parent_index(parents: list[np.ndarray], cards: tuple[int, ...], rows: int) -> np.ndarray:
    """The flat (row-major) index of each row's parent configuration."""
    if not parents:
        return np.zeros(rows, dtype=np.intp)
    return np.ravel_multi_index(parents, cards)


def _column_cumulative(log_columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each column's log mass and its cumulative probabilities (ending at 1; a column of zeros draws its last
    value, its mass being -inf)."""
    top = log_columns.max(axis=0)
    finite = np.isfinite(top)
    with np.errstate(invalid="ignore", under="ignore", divide="ignore"):
        weights = np.exp(log_columns - np.where(finite, top, 0.0))
        total = weights.sum(axis=0)
        log_mass = np.where(finite, top + np.log(np.where(finite, total, 1.0)), -np.inf)
    cumulative = np.cumsum(weights, axis=0) / np.where(finite, total, 1.0)
    return log_mass, cumulative


def search_index(model: Model, values: dict[str, np.ndarray]) -> np.ndarray:
    """Each sample's searched configuration as a flat index into the answer."""
    return np.ravel_multi_index([values[n] for n in model.search], model.search_shape)


class _WeightSums:
    """Running sums of w, w^2, and w, w^2 per searched configuration, on a common log scale."""

    def __init__(self, size: int) -> None:
        self.scale = -np.inf  # the sums hold exp(log w - scale)
        self.w1 = 0.0
        self.w2 = 0.0
        self.s1 = np.zeros(size)
        self.s2 = np.zeros(size)

    @property
    def empty(self) -> bool:
        return self.scale == -np.inf

    def add(self, index: np.ndarray, log_w: np.ndarray) -> None:
        top = float(log_w.max())
        if top == -np.inf:
            return
        if top > self.scale:
            shrink = math.exp(self.scale - top) if self.scale > -np.inf else 0.0
            self.w1, self.s1 = self.w1 * shrink, self.s1 * shrink
            self.w2, self.s2 = self.w2 * shrink**2, self.s2 * shrink**2
            self.scale = top
        with np.errstate(under="ignore"):
            w = np.exp(log_w - self.scale)
        self.w1 += float(w.sum())
        self.w2 += float((w * w).sum())
        self.s1 += np.bincount(index, weights=w, minlength=self.s1.size)
        self.s2 += np.bincount(index, weights=w * w, minlength=self.s2.size)

    def estimate(self) -> tuple[np.ndarray, np.ndarray, float]:
        """(probabilities, standard errors (see the module's docstring), Kish effective sample size)."""
        probs = self.s1 / self.w1
        ess = self.w1**2 / self.w2
        # sum_i w_i^2 (f_i - p)^2 with f_i in {0, 1}: S2 - 2 p S2 + p^2 W2
        delta = (self.s2 * (1.0 - 2.0 * probs) + probs**2 * self.w2) / self.w1**2
        shrunk = (probs * ess + 2.0) / (ess + 4.0)
        return probs, np.sqrt(np.maximum(delta, shrunk * (1.0 - shrunk) / (ess + 4.0))), ess
