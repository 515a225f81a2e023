"""Backward passes over a recorded run: the most probable configuration, and exact samples.

A max plan (``searched=MAX``) records, for each searched variable it maxes out, the argmax as
a table over the variables eliminated after it; walking the steps backwards
assigns each variable from values already assigned. A sum plan (``searched=SUM``) records
each searched variable's table before it is summed out (forward filtering);
walking backwards draws each variable from its table given the values already
drawn (backward sampling), which is an exact draw from P(Search | evidence).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .plan import Plan
from .semiring import MAX, Semiring


def most_probable(plan: Plan, records: Mapping[int, np.ndarray], rows: int) -> dict[str, np.ndarray]:
    """Value indices of the searched variables at the max, one entry per evidence row."""
    chosen: dict[str, np.ndarray] = {}
    every_row = np.arange(rows)
    for step in reversed(plan.steps):
        if step.reduce is not MAX or step.eliminate is None:
            continue
        argmax = records[step.output]
        index: tuple[np.ndarray, ...] = (every_row if argmax.shape[0] == rows else np.zeros(rows, dtype=np.intp),)
        index += tuple(chosen[v] for v in plan.factor_vars[step.output])
        chosen[step.eliminate] = argmax[index]
    return chosen


def backward_sample(plan: Plan, records: Mapping[int, np.ndarray], semiring: Semiring, n: int,
                    rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` joint draws of the searched variables (value indices), from a recorded ``sum`` run of one row."""
    drawn: dict[str, np.ndarray] = {}
    for step in reversed(plan.steps):
        if not step.record or step.eliminate not in plan.search:
            continue
        axis = step.union.index(step.eliminate)
        table = np.moveaxis(semiring.to_log(records[step.output][0]), axis, -1)  # the drawn variable last
        log_w = table[tuple(drawn[v] for v in step.union if v != step.eliminate)]
        drawn[step.eliminate] = draw_rows(np.broadcast_to(log_w, (n, log_w.shape[-1])), rng)
    return drawn


def draw_rows(log_w: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index per row of log-weights (inverse CDF, one uniform per row)."""
    with np.errstate(under="ignore", invalid="ignore"):
        top = np.max(log_w, axis=1, keepdims=True)
        weights = np.exp(log_w - np.where(np.isfinite(top), top, 0.0))
    cumulative = np.cumsum(weights, axis=1)
    u = rng.random(log_w.shape[0]) * cumulative[:, -1]
    picks = (cumulative <= u[:, None]).sum(axis=1)
    return np.minimum(picks, log_w.shape[1] - 1)
