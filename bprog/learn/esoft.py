"""EM's E step by term, for chunks with many missing patterns (each row its own, as in a wide network).

Each learned term's family (its variables) is asked once for the whole chunk:
``P(family)`` with soft evidence on every other column -- a one-hot weight at
the row's value where it is observed, no weight where it is missing -- so the
answer is ``P(family, the other observed cells)`` for every row. Keeping the
family's configurations that agree with the row's own observed cells and
normalising gives the posterior of the family's missing values given
everything observed; the normaliser is ``log P(observed)``. The statistics are
those of the pattern-by-pattern E step (:mod:`.estep`), with T questions for T
terms however many patterns there are.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..logspace import logsumexp
from .etask import EStepTask, ImpossibleRow

if TYPE_CHECKING:
    from ..program import Program


def soft_statistics(program: "Program", task: EStepTask, codes: np.ndarray, rng: np.random.Generator | None,
                    first_row: int) -> tuple[float, tuple[Any, ...]]:
    rows = len(codes)
    column = {n: codes[:, j].astype(np.intp) for j, n in enumerate(task.columns)}
    weights = {n: _soft_weights(program.variable(n).card, column[n]) for n in task.columns}
    loglik, stats = None, []
    for learner in task.learners:
        typed: Any = learner  # a table's or a Gaussian's learner, each with its own statistics
        names = [v.name for v in learner.scope.variables]
        soft = {n: w for n, w in weights.items() if n not in names}
        log_weights = program.question(names, (), tabulate=False).log_weights({}, rows, soft).reshape(rows, -1)
        log_weights = np.where(_agrees(program, names, column, rows), log_weights, -np.inf)
        log_z = logsumexp(log_weights, 1)
        bad = np.flatnonzero(~np.isfinite(log_z))
        if bad.size:
            raise ImpossibleRow(first_row + int(bad[0]), "the observed values have probability 0 under the model "
                                                         "being learned (a term that is not learned rules them out)")
        if loglik is None:
            loglik = float(log_z.sum())
        with np.errstate(under="ignore"):
            posterior = np.exp(log_weights - log_z[:, None])
        if rng is not None:  # a random start: the posterior reweighted at random, per row
            posterior = posterior * rng.exponential(size=posterior.shape) * (posterior > 0)
            posterior /= posterior.sum(axis=1, keepdims=True)
        stats.append(typed.accumulate(typed.empty(), *_completions(program, names, posterior), rows))
    return loglik or 0.0, tuple(stats)


def _soft_weights(card: int, codes: np.ndarray) -> np.ndarray:
    """One-hot rows at observed values, all ones where the cell is missing."""
    weights = np.zeros((len(codes), card))
    weights[codes < 0] = 1.0
    seen = np.flatnonzero(codes >= 0)
    weights[seen, codes[seen]] = 1.0
    return weights


def _agrees(program: "Program", names: list[str], column: dict[str, np.ndarray], rows: int) -> np.ndarray:
    """(rows, family configurations): the configuration has each observed family cell's value."""
    cards = [program.variable(n).card for n in names]
    ok = np.ones((rows, *cards), dtype=bool)
    for axis, name in enumerate(names):
        if name not in column:  # latent: any value
            continue
        allowed = (column[name][:, None] < 0) | (column[name][:, None] == np.arange(cards[axis]))
        shape = [rows] + [1] * len(names)
        shape[axis + 1] = cards[axis]
        ok &= allowed.reshape(shape)
    return ok.reshape(rows, -1)


def _completions(program: "Program", names: list[str], posterior: np.ndarray
                 ) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every configuration of the family for every row with a positive weight, and the weights."""
    cards = [program.variable(n).card for n in names]
    row, config = np.nonzero(posterior > 0)
    combos = np.unravel_index(config, cards) if names else ()
    return dict(zip(names, combos)), posterior[row, config]
