"""Linear space is used only where nothing can underflow: there, every answer keeps its tiny entries.

``linear_is_safe`` bounds every number a plan computes from below by the sum of the tables' smallest
log-probabilities. Where it says linear, each answer entry must equal the log-space oracle to a relative
1e-9, down to the smallest probability (an underflow would make an entry 0 or lose its digits); where it
says log, the bound must really be below the floor.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings

import bprog
from bprog.engine.oracle import enumerate_log_answer
from bprog.engine.semiring import LOG_FLOOR
from bprog.forms import Scope, Table
from bprog.program import Program
from bprog.variables import Variable

from test_engine_properties import program_and_question


def _bound(q) -> float:
    return sum(min(q.program.model.tables.smallest(i), 0.0) for i in q.plan.kept)


@settings(max_examples=200, deadline=None)
@given(case=program_and_question())
def test_linear_answers_keep_every_tiny_entry(case):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False)
    assert q.linear == (_bound(q) >= LOG_FLOOR)
    if not q.linear:
        return
    try:
        expected = enumerate_log_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        return
    answer = q(**evidence)
    possible = np.isfinite(expected)
    assert np.array_equal(answer.probs > 0, possible)
    np.testing.assert_allclose(np.log(answer.probs[possible]), expected[possible], rtol=0, atol=1e-9)


def chain(smallest: list[float]) -> Program:
    """A chain X0 -> X1 -> ... whose table i has one entry e**smallest[i] in every row."""
    variables = {f"X{i}": Variable(f"X{i}", (0, 1)) for i in range(len(smallest) + 1)}
    terms = [Table(Scope((variables["X0"],), ()), np.array([0.5, 0.5]))]
    for i, m in enumerate(smallest):
        tiny = math.exp(m)
        probs = np.array([[1 - tiny, tiny], [tiny, 1 - tiny]])
        terms.append(Table(Scope((variables[f"X{i + 1}"],), (variables[f"X{i}"],)), probs))
    return Program("chain", variables, tuple(terms))


def test_the_bound_adds_the_tables_smallest_entries():
    """Five tables down to e**-110 each: -550 is above the floor, so linear, and the unlikeliest path
    (X1..X5 = 1, 0, 1, 0, 1 from X0 = 0, a flip at every step, e**-550) is exact; a sixth makes -660,
    below the floor: log space."""
    path = [f"X{i}" for i in range(1, 6)]
    safe = chain([-110.0] * 5).question(path, ["X0"], tabulate=False)
    assert safe.linear
    expected = enumerate_log_answer(safe.program, path, {"X0": 0})
    assert -551 < expected[1, 0, 1, 0, 1] == expected.min() < -549
    np.testing.assert_allclose(np.log(safe(X0=0).probs), expected, rtol=1e-12)
    assert not chain([-110.0] * 6).question(path + ["X6"], ["X0"], tabulate=False).linear
