"""Answers tabulated for every Known configuration: answering is then one lookup per row.

Tabulation is an explicit choice of a question (``tabulate=`` in
:meth:`bprog.Program.question`): when the Known variables have few joint
configurations (a controller asking P(Rot | Dir Prox Dir_next Prox_next), a
network queried on a handful of evidence variables), the weights of every
configuration are computed when the question is compiled, and the normalised
answers are kept. It is the plan/execute split taken to its end: everything
that does not depend on the evidence *values* is done before they arrive.

The weights come from whichever costs fewer additions (``Question``): the
answer plan run on every configuration as rows, or one plan of the joint
P(Known Search) with no evidence, which keeps the Known variables as axes, so
the work they share is done once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..logspace import log_normalise
from ..variables import Variable

MAX_ENTRIES = 1 << 18  # answers kept by default: configurations x searched size
MAX_WORK = 1 << 23  # additions spent tabulating by default
JOINT_FROM = 1 << 21  # row-by-row tabulating work (additions) above which the joint P(Known Search) is planned too:
# planning it costs about what planning the question did, so it must be worth more than that


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity (and no __eq__ to build at import)
class AnswerTable:
    """Normalised answers for every Known configuration, rows in row-major order of the Known domains."""

    known: tuple[Variable, ...]
    strides: tuple[int, ...]
    log_probs: np.ndarray  # (configurations, searched size); -inf rows where impossible
    probs: np.ndarray
    possible: np.ndarray  # (configurations,) bool

    def rows_of(self, indices: dict[str, np.ndarray]) -> np.ndarray:
        flat = np.zeros(len(next(iter(indices.values()))) if indices else 1, dtype=np.intp)
        for var, stride in zip(self.known, self.strides):
            flat += indices[var.name] if stride == 1 else indices[var.name] * stride
        return flat


def configurations(variables: tuple[Variable, ...]) -> tuple[int, dict[str, np.ndarray]]:
    """Every joint configuration of ``variables``, row-major: (count, index column per variable)."""
    cards = [v.card for v in variables]
    count = math.prod(cards)
    grids = np.indices(cards).reshape(len(cards), -1) if cards else np.zeros((0, 1), dtype=np.intp)
    return count, {v.name: grids[i].astype(np.intp) for i, v in enumerate(variables)}


def tabulate(known: tuple[Variable, ...], log_w: np.ndarray) -> AnswerTable:
    """The answer table from the unnormalised log-weights (configurations, searched size) of every Known
    configuration, rows in row-major order of the Known domains."""
    log_probs, possible = log_normalise(log_w)
    with np.errstate(under="ignore"):
        probs = np.exp(log_probs)
    strides = []
    acc = 1
    for var in reversed(known):
        strides.append(acc)
        acc *= var.card
    for arr in (log_probs, probs, possible):
        arr.setflags(write=False)
    return AnswerTable(known, tuple(reversed(strides)), log_probs, probs, possible)
