"""One answer without compiling: a linear-space answer plan run once, on one row, straight from the tables.

A question's first call needs one answer. Binding its plan (transposed, stacked and folded
operands, :mod:`bprog.engine.bind`) and compiling a row program (:mod:`bprog.engine.rows`) pay
off over the rows that follow; for one row, each kept term's table is sliced by the evidence
with basic indexing and each step of the plan is one einsum over axis numbers.
:class:`bprog.question.Question` answers its first call here and compiles on its second.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

import numpy as np

from .plan import Plan
from .steps import MAX_LETTERS
from .structure import TermShape

try:  # einsum's C entry point, as bprog.engine.rows uses it
    from numpy._core.multiarray import c_einsum as _einsum
except ImportError:  # another numpy layout: the public function, the same result
    _einsum = np.einsum

_ALL = slice(None)
# Plans of more additions are compiled even for one row: an einsum of many operands over a step's whole
# union then costs more than the row program's pairwise contractions (water, 2-3M additions: 1.3-1.6x)
ONCE_UP_TO = 1 << 20


def runs_once(plan: Plan) -> bool:
    """Whether :func:`answer_once` should run ``plan``: an answer plan of at most :data:`ONCE_UP_TO`
    additions, no soft evidence, every step with inputs and within einsum's letters."""
    return (plan.mode == "answer" and not plan.soft and plan.cost <= ONCE_UP_TO
            and all(step.inputs and len(step.union) <= MAX_LETTERS for step in plan.steps))


def answer_once(plan: Plan, table: Callable[[int], np.ndarray], shapes: Sequence[TermShape],
                evidence: Mapping[str, int]) -> np.ndarray:
    """The unnormalised probabilities over ``plan.search`` (in its order) for one row of evidence indices.

    ``table(i)`` is term ``i``'s table in probabilities; the plan must pass :func:`runs_once` and run in
    linear space (:func:`~bprog.engine.semiring.linear_is_safe`). A group of slices enters as its members,
    each an operand over the group's variables.
    """
    factors: dict[int, list[np.ndarray]] = {}
    for fid, src in plan.sources.items():
        parts = []
        for ti in src.terms:
            part = table(ti)
            if src.known:
                part = part[tuple([evidence[n] if n in evidence else _ALL for n in shapes[ti].names])]
            parts.append(part)
        factors[fid] = parts
    factor_vars = plan.factor_vars
    for step in plan.steps:
        axis = {v: i for i, v in enumerate(step.union)}
        operands: list = []
        for fid in step.inputs:
            labels = [axis[v] for v in factor_vars[fid]]
            for part in factors.pop(fid):
                operands += (part, labels)
        operands.append([axis[v] for v in factor_vars[step.output]])
        factors[step.output] = [_einsum(*operands)]
    return factors[plan.final][0]
