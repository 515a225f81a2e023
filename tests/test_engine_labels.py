"""A batch of label columns on a tabulated question goes straight to table rows (bprog.engine.labels).

The rows must be what converting each column and summing index * stride gives, whichever objects hold
the labels; columns of other objects fall back to conversion by value with the same answers.
"""

from __future__ import annotations

import numpy as np
import pytest

import bprog
from bprog.engine.labels import LabelRows
from bprog.forms import Scope, Table
from bprog.program import Program
from bprog.variables import Variable


def _program() -> Program:
    """Three variables sharing the labels yes/no (interned: the same objects) and one with its own."""
    yes_no = ("yes", "no")
    variables = {"A": Variable("A", yes_no), "B": Variable("B", yes_no),
                 "C": Variable("C", ("low", "mid", "high", "very high")), "D": Variable("D", yes_no)}
    rng = np.random.default_rng(1)

    def table(left, right):
        shape = tuple(variables[n].card for n in right) + (variables[left].card,)
        probs = rng.random(shape) + 0.05
        return Table(Scope((variables[left],), tuple(variables[n] for n in right)), probs / probs.sum(-1, keepdims=True))

    terms = (table("A", ()), table("B", ("A",)), table("C", ("A", "B")), table("D", ("B", "C")))
    return Program("shared", variables, terms)


@pytest.fixture(scope="module")
def question():
    q = _program().question(["D"], ["A", "C", "B"])
    assert q.answers is not None and q._schedule.tabulated.labels is not None
    return q


def _columns(q, rows: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    return {v.name: np.asarray(v.values, dtype=object)[rng.integers(0, v.card, rows)] for v in q.known}


def test_label_rows_equal_converted_columns(question):
    columns = _columns(question, 500, 0)
    expected = question.answers.rows_of({v.name: v.indices(columns[v.name]) for v in question.known})
    got = question._schedule.tabulated.labels.rows([columns[n] for n in [v.name for v in question.known]])
    assert got is not None and np.array_equal(got, expected)
    literals = {"A": np.array(["yes", "no", "no"], dtype=object), "C": np.array(["mid", "low", "high"], dtype=object),
                "B": np.array(["no", "no", "yes"], dtype=object)}  # literals are the interned labels
    rows = question._schedule.tabulated.labels.rows([literals[n] for n in [v.name for v in question.known]])
    assert rows is not None and rows.tolist() == [0 * 8 + 1 * 2 + 1, 1 * 8 + 0 * 2 + 1, 1 * 8 + 2 * 2 + 0]
    np.testing.assert_array_equal(question.batch(literals),
                                  np.stack([question(A=a, B=b, C=c).probs for a, b, c in
                                            zip(literals["A"], literals["B"], literals["C"])]))


def test_other_objects_fall_back_to_values(question):
    columns = _columns(question, 200, 1)
    reference = question.batch(columns)
    copies = dict(columns, C=np.array([("#" + v)[1:] for v in columns["C"]], dtype=object))
    assert question._schedule.tabulated.labels.rows([copies[n] for n in [v.name for v in question.known]]) is None
    np.testing.assert_array_equal(question.batch(copies), reference)
    swapped = dict(columns, A=columns["C"])  # C's labels in A's column: not A's objects, and not A's values
    assert question._schedule.tabulated.labels.rows([swapped[n] for n in [v.name for v in question.known]]) is None
    with pytest.raises(bprog.EvidenceError, match="low|mid|high"):
        question.batch(swapped)
    as_text = {n: c.astype(str) for n, c in columns.items()}
    np.testing.assert_array_equal(question.batch(as_text), reference)


def test_every_label_has_its_own_slot(question):
    lookup = question._schedule.tabulated.labels.table
    filled = lookup.keys != np.uint64(2**64 - 1)
    assert filled.sum() == sum(v.card for v in question.known)
    assert len(lookup.keys) <= 16 * filled.sum()


def test_numeric_known_variables_have_no_label_lookup():
    x = Variable("X", (0, 1, 2))
    assert LabelRows.of((x,), (1,)) is None


def test_an_impossible_row_is_named():
    variables = {"A": Variable("A", ("a0", "a1")), "B": Variable("B", ("b0", "b1"))}
    terms = (Table(Scope((variables["A"],), ()), np.array([1.0, 0.0])),
             Table(Scope((variables["B"],), (variables["A"],)), np.array([[0.5, 0.5], [0.5, 0.5]])))
    q = Program("zero", variables, terms).question(["B"], ["A"])
    assert q.answers is not None and q._schedule.tabulated.labels is not None  # (reading the answers tabulates)
    column = np.asarray(variables["A"].values, dtype=object)[[0, 0, 1, 0]]
    with pytest.raises(bprog.ImpossibleEvidence) as caught:
        q.batch({"A": column})
    assert caught.value.row == 2
