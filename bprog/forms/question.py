"""The sub-question form: a term defined as a question to another program.

::

    P(Dir_next | Rot Dir): {question: {spec: proximity.yaml, ask: "P(Dir_next | Rot Dir)"}}
    P(S1 S2 | Place):                       # one question per value of a Right variable
      question:
        by: Place
        cases: {corner: {spec: corner.yaml, ask: "P(S1 S2)"}, open: {spec: open.yaml, ask: "P(S1)"}}

This module never runs inference. Whoever builds the form (the ``question``
kind's builder in :mod:`bprog.maps.subquestion`, or the operators) loads the
other program, compiles the question and hands its answers over as
:class:`Answers`, one distribution per Known configuration; the form lines them
up with its term by variable name.

Known configurations of probability zero in the other program have no answer.
The ``impossible`` policy says what the term holds there: ``uniform`` (the
default: every Left value equally probable, so the term stays a proper
distribution and no answer is ever NaN) or ``error`` (the builder refuses the
term, naming the first such configuration). In a ``cases`` form, a Left
variable a case does not ask about is uniform for that case, and a case
written ``uniform`` is uniform over all of them.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..variables import Value, Variable
from .base import Form, Scope, check_array
from .table import nested_spec

IMPOSSIBLE = ("uniform", "error")


@dataclass(frozen=True, eq=False)
class Answers:
    """log P(search | known) of another program for every Known configuration, in this program's names.

    ``log_probs`` has axes known..., search...; ``possible`` has axes known...
    (False where the other program gives the configuration probability zero).
    """

    search: tuple[Variable, ...]
    known: tuple[Variable, ...]
    log_probs: np.ndarray
    possible: np.ndarray

    def __post_init__(self) -> None:
        shape = tuple(v.card for v in self.known + self.search)
        if self.log_probs.shape != shape or self.possible.shape != shape[: len(self.known)]:
            raise ValueError(f"answers have shape {self.log_probs.shape}, expected {shape}")


@dataclass(frozen=True)
class Reference:
    """Where a sub-question's answers come from: the other program's file, the question, the renaming.

    ``spec`` is None for a program held in memory (no file says what it is):
    the form is then saved with its numbers, as a ``table``. ``rename`` pairs
    (name in the other program, name in this one).
    """

    ask: str
    spec: str | None = None
    rename: tuple[tuple[str, str], ...] = ()

    def to_spec(self) -> dict[str, Any]:
        out: dict[str, Any] = {"spec": self.spec, "ask": self.ask}
        if self.rename:
            out["rename"] = dict(self.rename)
        return out


def impossible_rows(answers: Answers) -> list[dict[str, Value]]:
    """The Known configurations that have no answer, as {name: value}."""
    rows = []
    for combo in itertools.product(*(range(v.card) for v in answers.known)):
        if not answers.possible[combo]:
            rows.append({v.name: v.values[i] for v, i in zip(answers.known, combo)})
    return rows


def align(answers: Answers, left: tuple[Variable, ...], right: tuple[Variable, ...]) -> np.ndarray:
    """The answers as a log table with axes left..., right... (a term's axes).

    Searched variables must be Left variables and Known ones Right variables;
    Left variables not searched are uniform, Right variables not known are
    not depended on, and impossible Known configurations are uniform.
    """
    names = [v.name for v in left + right]
    for var in answers.search + answers.known:
        if var.name not in names:
            raise ValueError(f"{var.name} is not in the term's scope")
    table = np.where(answers.possible.reshape(answers.possible.shape + (1,) * len(answers.search)),
                     answers.log_probs, -_log_size(answers.search))
    source = [v.name for v in answers.known + answers.search]
    present = [n for n in names if n in source]
    table = np.transpose(table, [source.index(n) for n in present])
    expanded = table.reshape([v.card if v.name in source else 1 for v in left + right])
    unasked = tuple(v for v in left if v.name not in source)
    out = np.broadcast_to(expanded - _log_size(unasked), tuple(v.card for v in left + right))
    return np.array(out)


def _log_size(variables: tuple[Variable, ...]) -> float:
    return math.log(math.prod(v.card for v in variables)) if variables else 0.0


@dataclass(frozen=True, eq=False)
class SubQuestion(Form):
    """P(left | right) of another program; ``values`` is the aligned log table (left..., right...)."""

    kind = "question"
    scope: Scope
    values: np.ndarray
    reference: Reference
    impossible: str = "uniform"

    def compute_log_table(self) -> np.ndarray:
        return self.values

    def verify(self) -> None:
        verify_log_table(self.values, self.scope)

    def to_spec(self) -> Any:
        if self.reference.spec is None:
            return inline_table(self)
        params = self.reference.to_spec()
        if self.impossible != "uniform":
            params["impossible"] = self.impossible
        return {"question": params}


@dataclass(frozen=True, eq=False)
class SubQuestionCases(Form):
    """One question per value of the Right variable ``by`` (None: uniform for that value)."""

    kind = "question"
    scope: Scope
    values: np.ndarray
    by: str
    cases: tuple[tuple[Value, Reference | None], ...]
    impossible: str = "uniform"

    def compute_log_table(self) -> np.ndarray:
        return self.values

    def verify(self) -> None:
        verify_log_table(self.values, self.scope)

    def to_spec(self) -> Any:
        if any(ref is not None and ref.spec is None for _, ref in self.cases):
            return inline_table(self)
        cases = {value: ("uniform" if ref is None else ref.to_spec()) for value, ref in self.cases}
        params: dict[str, Any] = {"by": self.by, "cases": cases}
        if self.impossible != "uniform":
            params["impossible"] = self.impossible
        return {"question": params}


def sub_question(scope: Scope, answers: Answers, reference: Reference, impossible: str = "uniform") -> SubQuestion:
    """The form of a term that is P(search | known) of another program (search = Left, known = Right)."""
    if {v.name for v in answers.search} != {v.name for v in scope.left} or \
            {v.name for v in answers.known} != {v.name for v in scope.right}:
        raise ValueError(f"{reference.ask} does not match the term {scope.text()}")
    values = align(answers, scope.left, scope.right)
    values.setflags(write=False)
    return SubQuestion(scope, values, reference, impossible)


def sub_question_cases(scope: Scope, by: str, cases: Mapping[Value, tuple[Answers, Reference] | None],
                       impossible: str = "uniform") -> SubQuestionCases:
    """The form whose slice at ``by = value`` is that case's answers (uniform where a case is None)."""
    by_axis = [v.name for v in scope.right].index(by)
    by_var = scope.right[by_axis]
    rest = tuple(v for v in scope.right if v.name != by)
    slices = []
    for value in by_var.values:
        case = cases.get(value)
        if case is None:
            slices.append(np.full(tuple(v.card for v in scope.left + rest), -_log_size(scope.left)))
        else:
            slices.append(align(case[0], scope.left, rest))
    axis = len(scope.left) + by_axis
    values = np.stack(slices, axis=axis)
    values.setflags(write=False)
    refs = tuple((value, None if (case := cases.get(value)) is None else case[1]) for value in by_var.values)
    return SubQuestionCases(scope, values, by, refs, impossible)


def verify_log_table(values: Any, scope: Scope) -> None:
    """ValueError unless ``values`` is a log table of ``scope`` (axes left..., right...) normalised over left."""
    check_array(values, scope.shape, "f", f"answers of {scope.text()}")
    if np.isnan(values).any() or (values > 0).any():
        raise ValueError(f"answers of {scope.text()}: not log-probabilities")
    if len(scope.left) and values.size:
        with np.errstate(under="ignore"):
            sums = np.exp(values).sum(axis=tuple(range(len(scope.left))))
        if np.abs(sums - 1.0).max() > 1e-6:
            raise ValueError(f"answers of {scope.text()}: not normalised")


def inline_table(form: Form) -> Any:
    """A form written with its numbers, as a ``table`` (for answers that no file can give again)."""
    n_left = len(form.scope.left)
    order = tuple(range(n_left, form.log_table.ndim)) + tuple(range(n_left))
    with np.errstate(under="ignore"):
        probs = np.exp(np.transpose(form.log_table, order))
    return {"table": nested_spec(probs, form.scope.right)}
