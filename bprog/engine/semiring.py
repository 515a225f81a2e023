"""The semirings a plan runs under: how factors combine and how a variable is eliminated.

One executor (:mod:`bprog.engine.execute`) runs every plan; a semiring says
what its numbers are and what a step does with them:

* :data:`LOG` — log-probabilities: combine by adding, eliminate by
  log-sum-exp (marginals) or by max (max-product as max-sum). Never underflows.
* :data:`LINEAR` — probabilities: a step is one ``einsum`` (multiply and sum
  in one call). Used only where a bound proves nothing can underflow
  (:func:`linear_is_safe`).

Every array carries a leading evidence-row axis (of length 1 when it does not
depend on the evidence).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..logspace import _logsumexp
from .plan import Plan
from .steps import MAX_LETTERS, BoundStep

LOG_FLOOR = -600.0  # e**-600 ~ 1e-261, well above the smallest normal double (~2e-308)


class Semiring:
    """Combine and eliminate, on arrays with a leading row axis."""

    name: str
    log: bool

    def encode(self, log_table: np.ndarray) -> np.ndarray:
        """A term's log-probabilities in this semiring's numbers."""
        raise NotImplementedError

    def encode_weights(self, weights: np.ndarray) -> np.ndarray:
        """Soft-evidence weights (non-negative, not logs) in this semiring's numbers."""
        raise NotImplementedError

    def to_log(self, values: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def product(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def reduce_product(self, stacked: np.ndarray, axis: int) -> np.ndarray:
        raise NotImplementedError

    def combine(self, step: BoundStep, arrays: Sequence[np.ndarray]) -> np.ndarray:
        """The product of the step's inputs as one table over its union (rows first)."""
        raise NotImplementedError

    def reduce(self, table: np.ndarray, axis: int, op: str | None) -> np.ndarray:
        """Eliminate ``axis`` (counted after the row axis) by ``op`` ('sum' or 'max')."""
        raise NotImplementedError

    def contract(self, step: BoundStep, arrays: Sequence[np.ndarray]) -> np.ndarray:
        """Combine and eliminate in one go (the common, unrecorded step)."""
        table = self.combine(step, arrays)
        if step.step.eliminate is None:
            return table
        return self.reduce(table, step.axis, step.step.reduce)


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

    def combine(self, step: BoundStep, arrays: Sequence[np.ndarray]) -> np.ndarray:
        acc = None
        for arr, perm, shape in zip(arrays, step.step.perms, step.step.shapes):
            arr = np.transpose(arr, (0,) + tuple(p + 1 for p in perm)).reshape((arr.shape[0],) + shape)
            acc = arr if acc is None else acc + arr
        if acc is None:  # no inputs: the empty product
            return np.zeros((1,) + tuple(1 for _ in step.step.union))
        return acc

    def reduce(self, table: np.ndarray, axis: int, op: str | None) -> np.ndarray:
        if op == "max":
            return np.max(table, axis=axis + 1)
        return _logsumexp(table, axis + 1)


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

    def combine(self, step: BoundStep, arrays: Sequence[np.ndarray]) -> np.ndarray:
        if not arrays:
            return np.ones((1,) + tuple(1 for _ in step.step.union))
        return np.einsum(step.combine_subscripts, *arrays)

    def reduce(self, table: np.ndarray, axis: int, op: str | None) -> np.ndarray:
        return (np.max if op == "max" else np.sum)(table, axis=axis + 1)

    def contract(self, step: BoundStep, arrays: Sequence[np.ndarray]) -> np.ndarray:
        if not arrays or step.step.reduce == "max":
            return super().contract(step, arrays)
        return np.einsum(step.contract_subscripts, *arrays)


LOG = LogSemiring()
LINEAR = LinearSemiring()


def linear_is_safe(smallest: Sequence[float], plan: Plan) -> bool:
    """True when no product or sum of products of the plan's tables can underflow in linear space.

    ``smallest`` holds, per kept table, its smallest finite log-probability ``m_i`` (taken as at most 0):
    every entry is 0 or at least ``e**m_i``. A plan multiplies each kept table in once (a
    group's members, a constant folded into a slice, each step's inputs: every table is in one
    factor only), so an entry of any product it builds, and any sum of such entries, is 0 or at
    least ``e**(sum m_i)``; with ``sum m_i >= LOG_FLOOR`` that is far above the smallest double.
    Soft evidence, and steps over more variables than einsum has letters, stay in log space.
    """
    if plan.soft or any(len(s.union) > MAX_LETTERS for s in plan.steps):
        return False
    return sum(min(m, 0.0) for m in smallest) >= LOG_FLOOR
