"""Bind a plan to numbers: the terms' tables become the plan's operands under a semiring.

Binding is where tables first appear: each source becomes a constant (no
Known axis), a slice table gathered by the evidence indices, or a group of
slices stacked for one gather. Steps whose inputs are all constants are folded
here, once; what is left runs per evidence row (:func:`bprog.engine.execute.run`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .plan import Plan
from .semiring import Semiring
from .steps import BoundStep, bind_step, execute_step


@dataclass(frozen=True)
class Gather:
    """A sliced factor: ``table`` has its Known axes first (grouped: (G, K, free...), one Known per member)."""

    fid: int
    table: np.ndarray
    known: tuple[str, ...]
    grouped: bool

    def __call__(self, evidence: Mapping[str, np.ndarray], semiring: Semiring) -> np.ndarray:
        if not self.grouped:
            return self.table[tuple(evidence[name] for name in self.known)]
        index = np.stack([evidence[name] for name in self.known])  # (G, rows)
        members = np.arange(len(self.known))[:, None]
        return semiring.reduce_product(self.table[members, index], axis=0)


@dataclass(frozen=True)
class Bound:
    """A plan with its operands: what runs per evidence row, and what was folded once."""

    plan: Plan
    semiring: Semiring
    gathers: tuple[Gather, ...]
    soft: tuple[tuple[int, str], ...]  # (factor id, variable) supplied per call
    constants: Mapping[int, np.ndarray]  # row axis of length 1
    steps: tuple[BoundStep, ...]  # steps left to run per call
    records: Mapping[int, np.ndarray]  # recorded tables of folded steps, by output id


def bind(plan: Plan, log_tables: Mapping[int, np.ndarray], semiring: Semiring) -> Bound:
    """Operands for ``plan`` from the log tables of its kept terms (by term index)."""
    constants: dict[int, np.ndarray] = {}
    gathers: list[Gather] = []
    soft: list[tuple[int, str]] = []
    for fid, src in plan.sources.items():
        if src.soft is not None:
            soft.append((fid, src.soft))
            continue
        tables = [np.transpose(log_tables[ti], perm) for ti, perm in zip(src.terms, src.perms)]
        if not src.known:
            constants[fid] = semiring.encode(tables[0])[None, ...]
            continue
        table = np.stack(tables) if src.grouped else tables[0]
        gathers.append(Gather(fid, np.ascontiguousarray(semiring.encode(table)), src.known, src.grouped))
    records: dict[int, np.ndarray] = {}
    steps: list[BoundStep] = []
    with np.errstate(divide="ignore", under="ignore", invalid="ignore", over="ignore"):
        for step in plan.steps:
            bound = bind_step(step, plan.factor_vars)
            if all(fid in constants for fid in step.inputs):
                execute_step(bound, constants, records, semiring)
            else:
                steps.append(bound)
    return Bound(plan, semiring, tuple(gathers), tuple(soft), constants, tuple(steps), records)
