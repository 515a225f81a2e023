"""The algebra a plan runs under: how a variable is eliminated (sum or max) and what the numbers are (linear or log).

As in funsor's ``sum_product(sum_op, prod_op)``, a run is the product of factors with variables eliminated,
and the two operations are values, never strings:

* a :class:`Reduction` says how a variable is eliminated: :data:`SUM` (marginals, sampling's forward pass,
  the evidence's probability) or :data:`MAX` (the most probable values). The planner takes one for the
  searched variables (``plan(..., searched=MAX)``; ``None`` keeps them as the answer's axes) and gives each
  step its own (``Step.reduce``);
* a :class:`Semiring` says what the numbers are, hence how factors combine and how a reduction runs on
  them: :data:`LOG` — log-probabilities, combined by adding, summed by log-sum-exp, maxed by max; never
  underflows; :data:`LINEAR` — probabilities, a step one ``einsum`` (multiply and sum in one call), used
  only where a bound proves nothing can underflow (:func:`bprog.engine.steps.linear_is_safe`). The binder
  and every executor take one.

So the four semirings of exact inference are the pairs: (SUM, LINEAR) sum-product, (SUM, LOG) log-sum-exp
and plus, (MAX, LINEAR) max-product, (MAX, LOG) max-plus. Every array carries a leading evidence-row axis
(of length 1 when it does not depend on the evidence).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..logspace import _logsumexp

LOG_FLOOR = -600.0  # e**-600 ~ 1e-261, well above the smallest normal double (~2e-308)

Reducer = Callable[[np.ndarray, int], np.ndarray]  # (table, axis) -> the table with that axis eliminated


def _max(table: np.ndarray, axis: int) -> np.ndarray:
    return np.max(table, axis=axis)


def _sum(table: np.ndarray, axis: int) -> np.ndarray:
    return np.sum(table, axis=axis)


@dataclass(frozen=True, eq=False)  # two values, compared by identity
class Reduction:
    """How a variable is eliminated: its reducer on probabilities (``linear``) and on their logs (``log``)."""

    name: str
    linear: Reducer
    log: Reducer

    def __repr__(self) -> str:
        return self.name


SUM = Reduction("SUM", _sum, _logsumexp)
MAX = Reduction("MAX", _max, _max)


class Semiring:
    """The numbers a bound plan holds: how factors combine, and how a :class:`Reduction` runs on them."""

    name: str
    log: bool

    def encode(self, log_table: np.ndarray) -> np.ndarray:
        """A term's log-probabilities in this semiring's numbers."""
        raise NotImplementedError

    def encode_weights(self, weights: np.ndarray) -> np.ndarray:
        """Soft-evidence weights (non-negative, not logs) in this semiring's numbers."""
        raise NotImplementedError

    def to_log(self, values: np.ndarray) -> np.ndarray:
        """Values in this semiring's numbers, as log-probabilities."""
        raise NotImplementedError

    def product(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The product of two factors (broadcast)."""
        raise NotImplementedError

    def reduce_product(self, stacked: np.ndarray, axis: int) -> np.ndarray:
        """The product of the factors stacked along ``axis``."""
        raise NotImplementedError

    def eliminate(self, table: np.ndarray, axis: int, reduction: Reduction) -> np.ndarray:
        """``table`` with ``axis`` (counted after the row axis) eliminated by ``reduction``."""
        return (reduction.log if self.log else reduction.linear)(table, axis + 1)


class LogSemiring(Semiring):
    name, log = "log", True

    def encode(self, log_table: np.ndarray) -> np.ndarray:
        return log_table

    def encode_weights(self, weights: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(weights)

    def to_log(self, values: np.ndarray) -> np.ndarray:
        return values

    def product(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return a + b

    def reduce_product(self, stacked: np.ndarray, axis: int) -> np.ndarray:
        return np.add.reduce(stacked, axis=axis)


class LinearSemiring(Semiring):
    name, log = "linear", False

    def encode(self, log_table: np.ndarray) -> np.ndarray:
        with np.errstate(under="ignore"):
            return np.exp(log_table)

    def encode_weights(self, weights: np.ndarray) -> np.ndarray:
        return np.asarray(weights, dtype=float)

    def to_log(self, values: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore"):
            return np.log(values)

    def product(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return a * b

    def reduce_product(self, stacked: np.ndarray, axis: int) -> np.ndarray:
        return np.multiply.reduce(stacked, axis=axis)


LOG = LogSemiring()
LINEAR = LinearSemiring()
