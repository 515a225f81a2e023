"""Bind a plan to numbers: the terms' tables become the plan's operands under a semiring.

Binding is where tables first appear: each source becomes a constant (no
Known axis), a slice table gathered by the evidence indices, or a group of
slices stacked for one gather. Steps whose inputs are all constants are folded
here, once; so is a step whose only evidence-dependent input is one slice table:
it is run for every value of that table's Known variables, and its output becomes
the slice table (within :data:`FOLD_ENTRIES`). What is left runs per evidence row
(:func:`bprog.engine.execute.run`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from .einsum import einsum as _einsum
from .plan import Plan, Step
from .semiring import LOG_FLOOR, MAX, Semiring
from .steps import MAX_LETTERS, BoundStep, bind_step, execute_step



# A step whose only evidence-dependent input is one slice table is run once, for all that table's Known
# configurations, when the table it makes has at most FOLD_ENTRIES entries and costs at most FOLD_WORK
FOLD_ENTRIES = 1 << 16
FOLD_WORK = 1 << 20
_ALONE = np.arange(1)  # the members of a gather that is not a group (never read)
_ALONE.setflags(write=False)


@dataclass(frozen=True)
class Gather:
    """A sliced factor: ``table`` has its Known axes first (grouped: (G, K, free...), one Known per member)."""

    fid: int
    table: np.ndarray
    known: tuple[str, ...]
    grouped: bool
    members: np.ndarray  # 0..G-1, the group's first index

    def __call__(self, evidence: Mapping[str, np.ndarray], semiring: Semiring) -> np.ndarray:
        """The factor for rows of evidence indices (arrays), rows first."""
        if not self.grouped:
            return self.table[tuple(evidence[name] for name in self.known)]
        index = np.stack([evidence[name] for name in self.known])  # (G, rows)
        return semiring.reduce_product(self.table[self.members[:, None], index], axis=0)

    def one(self, evidence: Mapping[str, int], semiring: Semiring) -> np.ndarray:
        """The factor for one row of evidence indices (ints): basic indexing, a row axis of length 1."""
        if not self.grouped:
            return self.table[tuple(evidence[name] for name in self.known)][None]
        index = np.array([evidence[name] for name in self.known])
        return semiring.reduce_product(self.table[self.members, index], axis=0)[None]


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


def bind(plan: Plan, tables: Mapping[int, np.ndarray], semiring: Semiring,
         linear_tables: Mapping[int, tuple[np.ndarray, float]] | None = None) -> Bound:
    """Operands for ``plan`` from the tables of its kept terms (by term index), in ``semiring``'s numbers.

    ``linear_tables`` (log space): per kept term, its table in probabilities and its smallest finite log.
    A constant step whose entries cannot underflow (the sum of its tables' smallest logs is above
    :data:`LOG_FLOOR`, the bound of :func:`~bprog.engine.steps.linear_is_safe` for that step alone) is
    then one einsum in linear space; its result is taken to logs when a log step needs it.
    """
    constants: dict[int, np.ndarray] = {}
    lowest: dict[int, float] = {}  # constants held in probabilities: their entries are 0 or >= e**lowest
    gathers: list[Gather] = []
    soft: list[tuple[int, str]] = []
    for fid, src in plan.sources.items():
        if src.soft is not None:
            soft.append((fid, src.soft))
            continue
        if not src.known and linear_tables is not None:
            table, lowest[fid] = linear_tables[src.terms[0]]
            constants[fid] = np.transpose(table, src.perms[0])[None, ...]
            continue
        arrays = [np.transpose(tables[ti], perm) for ti, perm in zip(src.terms, src.perms)]
        if not src.known:
            constants[fid] = arrays[0][None, ...]
            continue
        table = np.stack(arrays) if src.grouped else arrays[0]
        members = np.arange(len(src.known)) if src.grouped else _ALONE
        gathers.append(Gather(fid, np.ascontiguousarray(table), src.known, src.grouped, members))
    records: dict[int, np.ndarray] = {}
    steps: list[BoundStep] = []
    factor_vars = plan.factor_vars
    linear = not semiring.log
    sliced = {g.fid: i for i, g in enumerate(gathers)}
    with np.errstate(divide="ignore", under="ignore", invalid="ignore", over="ignore"):
        for step in plan.steps:
            batched = [fid for fid in step.inputs if fid not in constants]
            if batched:
                i = sliced.pop(batched[0]) if len(batched) == 1 and batched[0] in sliced else None
                if i is not None and _folds_into(gathers[i], step, plan):
                    _to_logs([fid for fid in step.inputs if fid in lowest], constants, lowest)
                    gathers[i] = _step_folded(gathers[i], step, factor_vars, constants, semiring)
                    sliced[step.output] = i
                    continue
                if i is not None:
                    sliced[batched[0]] = i
                steps.append(bind_step(step, factor_vars))
            elif _foldable(step) and (linear or _safe(step.inputs, lowest)):
                low = sum(lowest.pop(fid) for fid in step.inputs) if not linear else 0.0
                constants[step.output] = _einsum(*_operands(step, factor_vars, constants))
                if not linear:
                    lowest[step.output] = low
            else:
                _to_logs([fid for fid in step.inputs if fid in lowest], constants, lowest)
                execute_step(bind_step(step, factor_vars), constants, records, semiring)
        _to_logs(list(lowest), constants, lowest)
        steps = _absorb_constants(steps, gathers, constants, plan, semiring)
    return Bound(plan, semiring, tuple(gathers), tuple(soft), constants, tuple(steps), records)


def _folds_into(g: Gather, step: Step, plan: Plan) -> bool:
    """Whether ``step``, whose one evidence-dependent input is the plain slice table ``g``, is computed once
    for every value of ``g``'s Known variables: the table that makes stays within :data:`FOLD_ENTRIES`."""
    if g.grouped or not _foldable(step):
        return False
    configurations = g.table.size // max(math.prod(g.table.shape[len(g.known):]), 1)
    out = math.prod([plan.cards[v] for v in plan.factor_vars[step.output]])
    return configurations * out <= FOLD_ENTRIES and configurations * step.size <= FOLD_WORK


def _step_folded(g: Gather, step: Step, factor_vars: Mapping[int, tuple[str, ...]],
                 constants: dict[int, np.ndarray], semiring: Semiring) -> Gather:
    """The slice table of ``step``'s output: the step run once with ``g``'s Known configurations as its rows
    (its other inputs, constants, taken out of ``constants``)."""
    known_shape = g.table.shape[:len(g.known)]
    arrays = {fid: constants.pop(fid) for fid in step.inputs if fid != g.fid}
    arrays[g.fid] = g.table.reshape((math.prod(known_shape),) + g.table.shape[len(g.known):])
    execute_step(bind_step(step, factor_vars), arrays, {}, semiring)
    table = arrays[step.output]
    return Gather(step.output, np.ascontiguousarray(table.reshape(known_shape + table.shape[1:])), g.known, False,
                  _ALONE)


def _foldable(step: Step) -> bool:
    """Whether a constant step is one einsum: summed or kept, nothing recorded."""
    return bool(step.inputs) and not step.record and step.reduce is not MAX and len(step.union) <= MAX_LETTERS


def _safe(inputs: tuple[int, ...], lowest: Mapping[int, float]) -> bool:
    """Whether the product of these constants (all in probabilities) stays far above the smallest double."""
    return all(fid in lowest for fid in inputs) and sum(lowest[fid] for fid in inputs) >= LOG_FLOOR


def _to_logs(fids: list[int], constants: dict[int, np.ndarray], lowest: dict[int, float]) -> None:
    """Constants held in probabilities put in logs (errors ignored by the caller: log 0 is -inf)."""
    for fid in fids:
        constants[fid] = np.log(constants[fid])
        del lowest[fid]


def _operands(step: Step, factor_vars: Mapping[int, tuple[str, ...]], constants: dict[int, np.ndarray]) -> list[Any]:
    """The step's inputs (taken out of ``constants``) as einsum operands with axis numbers, then its output's:
    the step's contraction (:meth:`LinearSemiring.contract`) without building its subscripts."""
    axis = {v: i for i, v in enumerate(step.union)}
    operands: list[Any] = []
    for fid in step.inputs:
        operands += [constants.pop(fid), [Ellipsis] + [axis[v] for v in factor_vars[fid]]]
    operands.append([Ellipsis] + [axis[v] for v in factor_vars[step.output]])
    return operands


def _absorb_constants(steps: list[BoundStep], gathers: list[Gather], constants: dict[int, np.ndarray],
                      plan: Plan, semiring: Semiring) -> list[BoundStep]:
    """Multiply each constant into the slice table it first meets, when the slice covers its variables.

    A prior P(Dir Prox) met by the sensor group P(Px_i | Dir Prox) is then part of the gathered table:
    one factor less to combine on every row. A step left with one input and nothing to eliminate
    becomes a pass-through.
    """
    by_fid = {g.fid: i for i, g in enumerate(gathers)}
    out = []
    for bound in steps:
        step = bound.step
        slices = [fid for fid in step.inputs if fid in by_fid]
        absorbed = []
        if len(slices) == 1 and not step.record:
            g = gathers[by_fid[slices[0]]]
            free = plan.factor_vars[g.fid]
            for fid in step.inputs:
                names = plan.factor_vars[fid]
                if fid in constants and set(names) <= set(free):
                    gathers[by_fid[g.fid]] = g = _with_factor(g, constants.pop(fid)[0], names, free, semiring)
                    absorbed.append(fid)
        if absorbed:
            keep = [i for i, fid in enumerate(step.inputs) if fid not in absorbed]
            step = replace(step, inputs=tuple(step.inputs[i] for i in keep),
                           input_vars=tuple(step.input_vars[i] for i in keep))
            bound = bind_step(step, plan.factor_vars)
        out.append(bound)
    return out


def _with_factor(g: Gather, factor: np.ndarray, names: tuple[str, ...], free: tuple[str, ...],
                 semiring: Semiring) -> Gather:
    """The gather with ``factor`` (over ``names``, a subset of its free variables) multiplied in."""
    order = sorted(range(len(names)), key=lambda i: free.index(names[i]))
    shape = [1] * len(free)
    for i in order:
        shape[free.index(names[i])] = factor.shape[i]
    aligned = np.transpose(factor, order).reshape(shape)
    table = g.table.copy()
    if g.grouped:  # members are multiplied together when gathered: the factor joins the first one
        table[0] = semiring.product(table[0], aligned)
    else:
        table = semiring.product(table, aligned)
    return replace(g, table=np.ascontiguousarray(table))
