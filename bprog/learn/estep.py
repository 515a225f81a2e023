"""EM's E step on one chunk of coded rows: expected sufficient statistics and the observed-data log-likelihood.

For each missing pattern of the chunk (:class:`~bprog.learn.missing.Patterns`)
one question ``P(hidden | observed)`` is compiled -- hidden: the pattern's
missing variables and the latent ones -- and run on all the pattern's rows at
once (``Question.log_weights``: the engine's exact, unnormalised
``log P(hidden, observed)``). Normalising a row gives the posterior of its
hidden values, and the normaliser is ``log P(observed)``, the row's share of
the log-likelihood. A term's statistics are its learner's own ``accumulate``
on every completion of the row that its hidden variables allow, each
weighted by its posterior probability (the posterior marginalised onto the
term's hidden variables).

The result depends only on the program and the chunk (and, for a randomised
first step, on the seed and the chunk's number), so chunks can run anywhere
and be merged in order: the same numbers as one serial pass, to the bit.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from ..errors import DataError
from ..logspace import logsumexp
from .esoft import soft_statistics
from .etask import ChunkResult, EStepTask, ImpossibleRow
from .missing import Patterns

if TYPE_CHECKING:
    from ..program import Program
    from .fit import TermLearner

MAX_HIDDEN = 1 << 22  # joint configurations of one row's hidden variables
BLOCK_ENTRIES = 1 << 21  # rows x hidden configurations held at once
PATTERN_ROWS = 8  # rows per missing pattern, on average, below which each term is asked once instead


def chunk_statistics(program: "Program", task: EStepTask, codes: np.ndarray, number: int, first_row: int
                     ) -> ChunkResult:
    """The E step on ``codes`` (rows, columns), chunk ``number`` starting at data row ``first_row``."""
    rng = np.random.default_rng([*task.seed, number]) if task.seed is not None else None
    patterns = Patterns.of(codes)
    if _by_term(program, task, codes, patterns):
        loglik, by_term = soft_statistics(program, task, codes, rng, first_row)
        return ChunkResult(by_term, loglik, len(codes))
    stats: list[Any] = [learner.empty() for learner in task.learners]
    loglik = 0.0
    for p, mask in enumerate(patterns.masks):
        rows = patterns.rows(p)
        hidden = [n for n, gone in zip(task.columns, mask) if gone] + list(task.latent)
        known = [n for n, gone in zip(task.columns, mask) if not gone]
        for block in _blocks(program, rows, hidden):
            found = _completions(program, task, codes[block], hidden, known, rng, first_row + block)
            loglik += found[0]
            stats = [_any(learner).accumulate(s, batch, weights, len(block))
                     for learner, s, (batch, weights) in zip(task.learners, stats, found[1])]
    return ChunkResult(tuple(stats), loglik, len(codes))


def _by_term(program: "Program", task: EStepTask, codes: np.ndarray, patterns: Patterns) -> bool:
    """Whether the chunk's missing patterns are too many (fewer than PATTERN_ROWS rows each on average) or one
    is too large for a question each: then each term's family is asked once for all rows (:mod:`.esoft`)."""
    if len(patterns.masks) * PATTERN_ROWS > len(codes) and len(patterns.masks) > 1:
        return True
    cards = np.array([program.variable(n).card for n in task.columns], dtype=float)
    hidden = math.prod(program.variable(n).card for n in task.latent)
    return bool((np.exp(patterns.masks @ np.log(cards)) * hidden > MAX_HIDDEN).any())


def _blocks(program: "Program", rows: np.ndarray, hidden: Sequence[str]) -> list[np.ndarray]:
    size = math.prod(program.variable(n).card for n in hidden)
    if size > MAX_HIDDEN:
        raise DataError(f"a row has {len(hidden)} hidden variables ({' '.join(hidden)}) with {size:,} joint "
                        f"values, more than {MAX_HIDDEN:,}; give more of their columns, or fewer latent variables")
    step = max(1, BLOCK_ENTRIES // size)
    return [rows[i:i + step] for i in range(0, len(rows), step)]


def _completions(program: "Program", task: EStepTask, codes: np.ndarray, hidden: list[str], known: list[str],
                 rng: np.random.Generator | None, row_numbers: np.ndarray) -> tuple[float, list]:
    """The block's log-likelihood, and per learner the weighted batch of its completions."""
    position = {n: j for j, n in enumerate(task.columns)}
    values = {n: codes[:, position[n]].astype(np.intp) for n in known}
    posterior = None
    if hidden:
        log_weights = _log_weights(program, hidden, known, values, len(codes))
        log_z = logsumexp(log_weights, 1)
        _check_possible(log_z, row_numbers)
        log_p = _log_evidence(program, hidden, known, values, len(codes))
        with np.errstate(under="ignore"):
            posterior = np.exp(log_weights - log_z[:, None])
        if rng is not None:  # a random start: the posterior reweighted at random, per row
            posterior = posterior * rng.exponential(size=posterior.shape)
            posterior /= posterior.sum(axis=1, keepdims=True)
    else:
        log_p = _log_evidence(program, [], known, values, len(codes))
        _check_possible(log_p, row_numbers)
    cards = [program.variable(n).card for n in hidden]
    batches = [_weighted_batch(learner, values, hidden, cards, posterior) for learner in task.learners]
    return float(log_p.sum()), batches


def _check_possible(log_p: np.ndarray, row_numbers: np.ndarray) -> None:
    impossible = np.flatnonzero(~np.isfinite(log_p))
    if impossible.size:
        raise ImpossibleRow(int(row_numbers[impossible[0]]), "the observed values have probability 0 under the "
                            "model being learned (a term that is not learned rules them out)")


def _log_evidence(program: "Program", search: list[str], known: list[str], values: dict[str, np.ndarray],
                  rows: int) -> np.ndarray:
    """log P(known) per row (0 with nothing known): the engine's evidence plan, every other variable summed out
    (a question's answer plan may leave out the terms that are constant given the evidence)."""
    if not known:
        return np.zeros(rows)
    search = search or [n for n in program.variables if n not in known][:1]
    if not search:  # every variable observed: the product of the terms
        total = np.zeros(rows)
        for form in program.terms:
            total = total + form.log_table[tuple(values[n] for n in form.scope.names)]
        return total
    question = program.question(search, known, tabulate=False)
    return question.log_evidence({n: values[n] for n in known}, rows)


def _log_weights(program: "Program", search: list[str], known: list[str], values: dict[str, np.ndarray],
                 rows: int) -> np.ndarray:
    """log P(search, known) for every row and search configuration, shape (rows, configurations)."""
    question = program.question(search, known, tabulate=False)
    found = question.log_weights({n: values[n] for n in known}, rows)
    size = math.prod(program.variable(n).card for n in search)
    return np.broadcast_to(found.reshape(-1, size), (rows, size))


def _any(learner: "TermLearner") -> Any:
    """A table's or a Gaussian's learner, as one type: each takes its own statistics back."""
    return learner


def _weighted_batch(learner: "TermLearner", values: dict[str, np.ndarray], hidden: list[str], cards: list[int],
                    posterior: np.ndarray | None) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
    """Every completion of each row on the term's variables, with its posterior weight (None: all observed)."""
    names = [v.name for v in learner.scope.variables]
    mine = [h for h in hidden if h in names]
    if not mine or posterior is None:
        return {n: values[n] for n in names}, None
    axes = tuple(i for i, h in enumerate(hidden) if h not in mine)
    rows = posterior.shape[0]
    marginal = posterior.reshape((rows, *cards)).sum(axis=tuple(a + 1 for a in axes)).reshape(rows, -1)
    mine_cards = tuple(c for h, c in zip(hidden, cards) if h in mine)
    combos = np.unravel_index(np.arange(marginal.shape[1]), mine_cards)
    row, config = np.nonzero(marginal > 0)  # a completion of weight 0 adds nothing: left out
    batch = {n: values[n][row] for n in names if n not in mine}
    batch.update({h: combo[config] for h, combo in zip(mine, combos)})
    return batch, marginal[row, config]
