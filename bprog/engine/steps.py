"""A plan step bound for execution, and running one step under a semiring (its reduction is the step's own)."""

from __future__ import annotations

import string
from dataclasses import dataclass
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np

from .einsum import einsum
from .plan import Plan, Step
from .semiring import LOG_FLOOR, MAX, SUM, Semiring

_LETTERS = string.ascii_letters
MAX_LETTERS = len(_LETTERS)  # einsum labels: a step over more variables runs in log space


@dataclass(frozen=True)
class BoundStep:
    """A plan step with what execution needs (the eliminated axis; einsum subscripts, derived when read)."""

    step: Step
    axis: int  # the eliminated variable's position in the union (-1 if none)
    passthrough: bool = False  # one input already in union order, nothing eliminated or recorded

    @cached_property
    def combine_subscripts(self) -> str:
        """The product of the inputs over the union, rows first ("" beyond einsum's letters)."""
        return self._subscripts(self.step.union)

    @cached_property
    def contract_subscripts(self) -> str:
        """The product with the eliminated variable summed out."""
        return self._subscripts(tuple(v for v in self.step.union if v != self.step.eliminate))

    def _subscripts(self, out: tuple[str, ...]) -> str:
        step = self.step
        if self.passthrough or len(step.union) > MAX_LETTERS:
            return ""
        letters = {v: _LETTERS[i] for i, v in enumerate(step.union)}
        operands = ",".join("..." + "".join(letters[v] for v in names) for names in step.input_vars)
        return f"{operands}->...{''.join(letters[v] for v in out)}"


def bind_step(step: Step, factor_vars: Mapping[int, tuple[str, ...]]) -> BoundStep:
    axis = step.union.index(step.eliminate) if step.eliminate is not None else -1
    passthrough = (len(step.inputs) == 1 and step.eliminate is None and not step.record
                   and factor_vars[step.inputs[0]] == step.union)
    return BoundStep(step, axis, passthrough)


def combine(step: BoundStep, arrays: Sequence[np.ndarray], semiring: Semiring) -> np.ndarray:
    """The product of the step's inputs as one table over its union (rows first), in ``semiring``'s numbers."""
    s = step.step
    if not arrays:  # the empty product
        return (np.zeros if semiring.log else np.ones)((1,) + tuple(1 for _ in s.union))
    if not semiring.log:
        return einsum(step.combine_subscripts, *arrays)
    acc = None
    for arr, perm, shape in zip(arrays, s.perms, s.shapes):
        arr = np.transpose(arr, (0,) + tuple(p + 1 for p in perm)).reshape((arr.shape[0],) + shape)
        acc = arr if acc is None else acc + arr
    return acc  # type: ignore[return-value]  # (arrays is not empty)


def contract(step: BoundStep, arrays: Sequence[np.ndarray], semiring: Semiring) -> np.ndarray:
    """Combine and eliminate by the step's reduction in one go (the common, unrecorded step); a linear sum is
    one einsum."""
    s = step.step
    if not semiring.log and arrays and s.reduce is SUM:
        return einsum(step.contract_subscripts, *arrays)
    table = combine(step, arrays, semiring)
    if s.eliminate is None or s.reduce is None:
        return table
    return semiring.eliminate(table, step.axis, s.reduce)


def execute_step(step: BoundStep, arrays: dict[int, np.ndarray], records: dict[int, np.ndarray],
                 semiring: Semiring) -> None:
    """Run one step: its inputs are taken out of ``arrays`` and its output put in."""
    s = step.step
    if step.passthrough:
        arrays[s.output] = arrays.pop(s.inputs[0])
        return
    inputs = [arrays.pop(fid) for fid in s.inputs]
    if not s.record:
        arrays[s.output] = contract(step, inputs, semiring)
        return
    table = combine(step, inputs, semiring)
    if s.reduce is MAX:
        records[s.output] = table.argmax(axis=step.axis + 1)
        arrays[s.output] = table.max(axis=step.axis + 1)
    else:
        records[s.output] = table
        arrays[s.output] = semiring.eliminate(table, step.axis, SUM)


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
