"""A question's first call answers straight from the tables (``bprog.engine.once``); the second compiles.

Both calls must give the log-space oracle's answer, and the same answer as each other; the first call
must leave nothing compiled, fall back to the compiled plan where linear space could underflow or the
plan is too large, and raise on impossible evidence as the compiled plan does.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import bprog
import bprog.engine.once as once
from bprog.engine.answerers import TABLES_ONCE, TablesOnce, choose
from bprog.engine.oracle import enumerate_log_answer
from bprog.forms import Scope, Table
from bprog.program import Program
from bprog.variables import Variable

from test_engine_linear import chain
from test_engine_properties import program_and_question


def answered_once(q, index):
    """The first call's unnormalised answer from the tables and whether it is in logs, or None when the rule
    sends the first call elsewhere (the row program)."""
    if choose(q._compiler, q._schedule.tabulate, "first call") != TABLES_ONCE:
        return None
    return TablesOnce(q._compiler, q._schedule.normaliser).weights(tuple(index))


@settings(max_examples=200, deadline=None)
@given(case=program_and_question())
def test_the_first_call_equals_the_compiled_call_and_the_oracle(case):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False)
    try:
        expected = enumerate_log_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q(**evidence)
        with pytest.raises(bprog.ImpossibleEvidence):
            q(**evidence)
        return
    index = q.index_of(**evidence)
    once = answered_once(q, index)
    first = q(**evidence)
    assert (q._schedule.rows is None) == (once is not None)  # answered once: nothing compiled yet
    second = q(**evidence)
    assert q._schedule.rows is not None
    np.testing.assert_allclose(first.probs, np.exp(expected), rtol=0, atol=1e-9)
    np.testing.assert_allclose(first.probs, second.probs, rtol=1e-12, atol=1e-300)
    if once is not None:
        weights, log = once
        assert weights.shape == q._schedule.normaliser.shape and log == (not q.linear)
        if log:  # in logs where linear space could underflow: every entry the oracle's, tiny ones too
            possible = np.isfinite(expected)
            assert np.array_equal(np.isfinite(first.log_probs), possible)
            np.testing.assert_allclose(first.log_probs[possible], expected[possible], rtol=1e-9, atol=1e-9)
        else:
            np.testing.assert_allclose(weights / weights.sum(), second.probs, rtol=1e-12, atol=1e-300)


def _sensors(n: int) -> Program:
    """P(C) prod_i P(S_i | C): with every S_i known, one group of slices over C."""
    rng = np.random.default_rng(n)
    c = Variable("C", tuple(range(3)))
    sensors = [Variable(f"S{i}", tuple(range(4))) for i in range(n)]
    variables = {v.name: v for v in [c, *sensors]}
    terms = [Table(Scope((c,), ()), np.array([0.2, 0.3, 0.5]))]
    for s in sensors:
        probs = rng.dirichlet(np.ones(4), size=3)
        terms.append(Table(Scope((s,), (c,)), probs))
    return Program("sensors", variables, tuple(terms))


def test_a_group_of_slices_enters_as_its_members():
    program = _sensors(5)
    known = [f"S{i}" for i in range(5)]
    evidence = dict(zip(known, [0, 3, 1, 1, 2]))
    q = program.question(["C"], known, tabulate=False)
    assert any(src.grouped for src in q.plan.sources.values())
    first = q(**evidence)
    assert q._schedule.rows is None
    np.testing.assert_allclose(np.log(first.probs), enumerate_log_answer(program, ["C"], evidence), rtol=0, atol=1e-12)
    np.testing.assert_allclose(first.probs, q(**evidence).probs, rtol=1e-12)


def test_a_plan_that_could_underflow_is_answered_once_partly_in_logs():
    """Six flips of e**-110 (-660, below the floor): linear space could underflow, so the first call holds the
    products that could in logs, and keeps the unlikeliest path (e**-660, 0 in probabilities) exactly."""
    path = [f"X{i}" for i in range(1, 7)]
    q = chain([-110.0] * 6).question(path, ["X0"], tabulate=False)
    assert not q.linear and answered_once(q, (0,))[1] is True
    first = q(X0=0)
    assert q._schedule.rows is None
    expected = enumerate_log_answer(q.program, path, {"X0": 0})
    assert expected.min() < -650
    np.testing.assert_allclose(first.log_probs, expected, rtol=1e-12)
    second = q(X0=0)
    assert q._schedule.rows is not None and q._schedule.rows.program.log
    np.testing.assert_allclose(second.log_probs, first.log_probs, rtol=1e-12)


def test_a_plan_over_the_limit_is_compiled_on_the_first_call(monkeypatch):
    program = _sensors(3)
    evidence = {"S0": 2, "S1": 0}
    q = program.question(["C"], list(evidence), tabulate=False)
    monkeypatch.setattr(once, "ONCE_UP_TO", q.plan.cost - 1)
    assert not once.runs_once(q.plan)
    answer = q(**evidence)
    assert q._schedule.rows is not None
    np.testing.assert_allclose(np.log(answer.probs), enumerate_log_answer(program, ["C"], evidence), rtol=0, atol=1e-12)


def test_log_space_questions_are_compiled_on_the_first_call():
    program = _sensors(2)
    q = program.question(["C"], ["S0"], tabulate=False, log_space=True)
    assert answered_once(q, (1,)) is None
    q(S0=1)
    assert q._schedule.rows is not None and q._schedule.rows.program.log
