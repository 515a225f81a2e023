"""One answer without compiling: an answer plan run once, on one row, straight from the tables.

A question's first call needs one answer. Binding its plan (transposed, stacked and folded
operands, :mod:`bprog.engine.bind`) and compiling a row program (:mod:`bprog.engine.rows`) pay
off over the rows that follow; for one row, each kept term's table is sliced by the evidence
with basic indexing and each step of the plan is one einsum over axis numbers; where linear space
could underflow, the factors that could are held in logs (:func:`mixed_answer_once`).
:class:`bprog.question.Question` answers its first call here and compiles on its second.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .einsum import einsum as _einsum
from .plan import Plan, Step
from .semiring import LOG, LOG_FLOOR
from .steps import MAX_LETTERS, bind_step, execute_step
from .structure import Source, TermShape


_ALL = slice(None)
# Plans of more additions are compiled even for one row: an einsum of many operands over a step's whole
# union then costs more than the row program's pairwise contractions (water, 2-3M additions: 1.3-1.6x)
ONCE_UP_TO = 1 << 20


def runs_once(plan: Plan) -> bool:
    """Whether :func:`answer_once` should run ``plan``: an answer plan of at most :data:`ONCE_UP_TO`
    additions, no soft evidence, every step with inputs and within einsum's letters."""
    return (plan.searched is None and not plan.soft and plan.cost <= ONCE_UP_TO
            and all(step.inputs and len(step.union) <= MAX_LETTERS for step in plan.steps))


def answer_once(plan: Plan, table: Callable[[int], np.ndarray], shapes: Sequence[TermShape],
                evidence: Mapping[str, int]) -> np.ndarray:
    """The unnormalised probabilities over ``plan.search`` (in its order) for one row of evidence indices.

    ``table(i)`` is term ``i``'s table in probabilities; the plan must pass :func:`runs_once` and run in
    linear space (:func:`~bprog.engine.steps.linear_is_safe`). A group of slices enters as its members,
    each an operand over the group's variables.
    """
    factors = {fid: _slices(src, table, shapes, evidence) for fid, src in plan.sources.items()}
    for step in plan.steps:
        factors[step.output] = [_contracted(step, plan.factor_vars, [factors.pop(fid) for fid in step.inputs])]
    return factors[plan.final][0]


def mixed_answer_once(plan: Plan, table: Callable[[int], np.ndarray], log_table: Callable[[int], np.ndarray],
                      smallest: Callable[[int], float], shapes: Sequence[TermShape],
                      evidence: Mapping[str, int]) -> np.ndarray:
    """:func:`answer_once` for a plan that could underflow in linear space: the unnormalised log-weights.

    Each factor is held in probabilities while its entries are provably 0 or at least ``e**LOG_FLOOR`` (the
    sum of its tables' smallest logs, ``smallest(i)``, is at least :data:`LOG_FLOOR`; as bind folds a log
    plan's constant steps), and a step over such factors is one einsum; any other step takes its inputs to
    logs, combines them and takes the log-sum-exp of its variable, as the log semiring runs a bound step."""
    held: dict[int, tuple[np.ndarray, float | None]] = {}  # factor -> (its table, its lowest log or None: logs)
    for fid, src in plan.sources.items():
        lowest = sum(min(smallest(ti), 0.0) for ti in src.terms)
        if lowest >= LOG_FLOOR:  # its probabilities: none underflows
            parts = _slices(src, table, shapes, evidence)
            held[fid] = (parts[0] if len(parts) == 1 else np.multiply.reduce(np.stack(parts), 0), lowest)
        else:  # its logs, read from the log tables (their probabilities may have underflowed)
            parts = _slices(src, log_table, shapes, evidence)
            held[fid] = (parts[0] if len(parts) == 1 else np.add.reduce(np.stack(parts), 0), None)
    factor_vars = plan.factor_vars
    with np.errstate(divide="ignore", under="ignore", invalid="ignore", over="ignore"):
        for step in plan.steps:
            inputs = [held.pop(fid) for fid in step.inputs]
            lows = [low for _, low in inputs]
            low_sum = sum(low for low in lows if low is not None) if None not in lows else None  # (None: in logs)
            if low_sum is not None and low_sum >= LOG_FLOOR:
                held[step.output] = (_contracted(step, factor_vars, [[part] for part, _ in inputs]), low_sum)
                continue
            arrays = {fid: (np.log(part) if low is not None else part)[None]
                      for fid, (part, low) in zip(step.inputs, inputs)}
            execute_step(bind_step(step, factor_vars), arrays, {}, LOG)
            held[step.output] = (arrays[step.output][0], None)
    out, low = held[plan.final]
    return np.log(out) if low is not None else out


def _contracted(step: Step, factor_vars: Mapping[int, tuple[str, ...]],
                inputs: Sequence[Sequence[np.ndarray]]) -> np.ndarray:
    """The step's product summed over its variable, one einsum over axis numbers; ``inputs`` holds each input's
    tables (a group's members, each over the group's variables)."""
    axis = {v: i for i, v in enumerate(step.union)}
    operands: list[Any] = []
    for fid, parts in zip(step.inputs, inputs):
        labels = [axis[v] for v in factor_vars[fid]]
        for part in parts:
            operands += (part, labels)
    operands.append([axis[v] for v in factor_vars[step.output]])
    return _einsum(*operands)


def _slices(src: Source, table: Callable[[int], np.ndarray], shapes: Sequence[TermShape],
            evidence: Mapping[str, int]) -> list[np.ndarray]:
    """A source's terms' tables, each sliced by the evidence."""
    parts = []
    for ti in src.terms:
        part = table(ti)
        if src.known:
            part = part[tuple([evidence[n] if n in evidence else _ALL for n in shapes[ti].names])]
        parts.append(part)
    return parts
