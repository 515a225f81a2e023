"""The executor: run a bound plan on rows of evidence under its semiring (batches, soft evidence, best, sampling).

Evidence arrives as index arrays (one entry per row), soft evidence as weight
rows; every factor carries a leading row axis. Recorded steps keep what the
backward passes need: argmax tables for max-product (the most probable
configuration), union tables for forward filtering (exact sampling).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from .bind import Bound
from .steps import execute_step


def run(bound: Bound, evidence: Mapping[str, np.ndarray], rows: int,
        soft: Mapping[str, np.ndarray] | None = None) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """The final table (rows, *final variables), in the semiring's numbers, and the recorded tables."""
    semiring = bound.semiring
    arrays = dict(bound.constants)
    for gather in bound.gathers:
        arrays[gather.fid] = gather(evidence, semiring)
    out, records = _execute(bound, arrays, soft)
    if out.shape[0] != rows:
        out = np.broadcast_to(out, (rows,) + out.shape[1:])
    return out, records


def run_one(bound: Bound, evidence: Mapping[str, int],
            soft: Mapping[str, np.ndarray] | None = None) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """:func:`run` for one row of evidence given as ints (the control loop's path: no index arrays)."""
    semiring = bound.semiring
    arrays = dict(bound.constants)
    for gather in bound.gathers:
        arrays[gather.fid] = gather.one(evidence, semiring)
    return _execute(bound, arrays, soft)


def _execute(bound: Bound, arrays: dict[int, np.ndarray],
             soft: Mapping[str, np.ndarray] | None) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    semiring = bound.semiring
    for fid, name in bound.soft:
        arrays[fid] = semiring.encode_weights(soft[name])  # type: ignore[index]
    records = dict(bound.records)
    if bound.steps:
        with np.errstate(divide="ignore", under="ignore", invalid="ignore", over="ignore"):
            for step in bound.steps:
                execute_step(step, arrays, records, semiring)
    return arrays[bound.plan.final], records
