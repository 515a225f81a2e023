"""A plan step bound for execution, and running one step under a semiring."""

from __future__ import annotations

import string
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Mapping

import numpy as np

from .plan import Step

if TYPE_CHECKING:
    from .semiring import Semiring

_LETTERS = string.ascii_letters
MAX_LETTERS = len(_LETTERS)  # einsum labels: a step over more variables runs in log space


@dataclass(frozen=True)
class BoundStep:
    """A plan step with what its semiring needs (the eliminated axis; einsum subscripts, derived when read)."""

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


def execute_step(step: BoundStep, arrays: dict[int, np.ndarray], records: dict[int, np.ndarray],
                 semiring: "Semiring") -> None:
    """Run one step: its inputs are taken out of ``arrays`` and its output put in."""
    s = step.step
    if step.passthrough:
        arrays[s.output] = arrays.pop(s.inputs[0])
        return
    inputs = [arrays.pop(fid) for fid in s.inputs]
    if not s.record:
        arrays[s.output] = semiring.contract(step, inputs)
        return
    table = semiring.combine(step, inputs)
    if s.reduce == "max":
        records[s.output] = table.argmax(axis=step.axis + 1)
        arrays[s.output] = table.max(axis=step.axis + 1)
    else:
        records[s.output] = table
        arrays[s.output] = semiring.reduce(table, step.axis, "sum")
