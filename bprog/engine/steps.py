"""A plan step bound for execution, and running one step under a semiring."""

from __future__ import annotations

import string
from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping

import numpy as np

from .plan import Step

if TYPE_CHECKING:
    from .semiring import Semiring

_LETTERS = string.ascii_letters
MAX_LETTERS = len(_LETTERS)  # einsum labels: a step over more variables runs in log space


@dataclass(frozen=True)
class BoundStep:
    """A plan step with what its semiring needs precomputed (einsum subscripts, the eliminated axis)."""

    step: Step
    axis: int  # the eliminated variable's position in the union (-1 if none)
    combine_subscripts: str
    contract_subscripts: str
    passthrough: bool = False  # one input already in union order, nothing eliminated or recorded


def bind_step(step: Step, factor_vars: Mapping[int, tuple[str, ...]], subscripts: bool = True) -> BoundStep:
    """The step bound; ``subscripts`` False leaves out the einsum subscripts (log space never reads them)."""
    axis = step.union.index(step.eliminate) if step.eliminate is not None else -1
    if (len(step.inputs) == 1 and step.eliminate is None and not step.record
            and factor_vars[step.inputs[0]] == step.union):
        return BoundStep(step, axis, "", "", passthrough=True)
    letters = ({v: _LETTERS[i] for i, v in enumerate(step.union)}
               if subscripts and len(step.union) <= MAX_LETTERS else None)
    if letters is None:
        return BoundStep(step, axis, "", "")
    operands = ",".join("..." + "".join(letters[v] for v in factor_vars[fid]) for fid in step.inputs)
    union = "".join(letters[v] for v in step.union)
    kept = "".join(letters[v] for v in step.union if v != step.eliminate)
    return BoundStep(step, axis, f"{operands}->...{union}", f"{operands}->...{kept}")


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
