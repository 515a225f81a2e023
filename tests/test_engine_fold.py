"""Steps whose only evidence-dependent input is one slice table are run once, at bind, for all its Known values.

``bprog.engine.bind`` folds such a step into a new slice table over the same Known variables (within
``FOLD_ENTRIES``). The answers, the most probable values and the evidence's probability must not change:
each is checked with folding on and off, in linear and log space, against the log-space oracle.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import bprog
import bprog.engine.bind as bind
from bprog.engine.oracle import enumerate_log_answer
from bprog.engine.semiring import MAX, SUM
from bprog.forms import Scope, Table
from bprog.program import Program
from bprog.variables import Variable

from test_engine_properties import program_and_question


def _question(program, search, known, log_space, fold: bool):
    with pytest.MonkeyPatch.context() as mp:
        if not fold:
            mp.setattr(bind, "FOLD_ENTRIES", 0)
        q = program.question(search, known, tabulate=False, log_space=log_space)
        q._compiler.compiled(None)
        q._compiler.compiled(MAX)
        q._compiler.compiled(SUM, evidence=True)
    return q


@pytest.mark.parametrize("log_space", [False, True], ids=["linear", "log"])
@settings(max_examples=120, deadline=None)
@given(case=program_and_question())
def test_folded_steps_give_the_unfolded_answers(case, log_space):
    program, search, evidence = case
    known = list(evidence)
    folded = _question(program, search, known, log_space, True)
    plain = _question(program, search, known, log_space, False)
    assert len(folded._compiler.compiled(None).bound.steps) <= len(plain._compiler.compiled(None).bound.steps)
    try:
        expected = enumerate_log_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        for q in (folded, plain):
            with pytest.raises(bprog.ImpossibleEvidence):
                q(**evidence)
                q(**evidence)  # the second call runs the compiled (folded) plan
        return
    for q in (folded, plain):
        q(**evidence)
        answer = q(**evidence)
        possible = np.isfinite(expected)
        np.testing.assert_allclose(answer.probs, np.exp(expected), rtol=0, atol=1e-9)
        if log_space:
            np.testing.assert_allclose(answer.log_probs[possible], expected[possible], rtol=1e-9, atol=1e-9)
    rng = np.random.default_rng(0)
    rows = {n: rng.integers(0, program.variables[n].card, 5) for n in known}
    try:
        batch = folded.batch(rows)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            plain.batch(rows)
    else:
        np.testing.assert_allclose(batch, plain.batch(rows), rtol=1e-12, atol=1e-300)
    best, reference = folded.best(**evidence), plain.best(**evidence)  # (ties may go either way)
    assert best.log_p == pytest.approx(reference.log_p, abs=1e-9)
    at = tuple(program.variables[n].index(best.values[n]) for n in search)
    assert best.log_p == pytest.approx(expected[at], abs=1e-9) and expected[at] == pytest.approx(expected.max(), abs=1e-9)


def _chain() -> Program:
    """A -> B -> C -> D, each with three values."""
    rng = np.random.default_rng(3)
    v = {n: Variable(n, tuple(range(3))) for n in "ABCD"}
    terms = [Table(Scope((v["A"],), ()), np.array([0.2, 0.5, 0.3]))]
    for parent, child in ("AB", "BC", "CD"):
        terms.append(Table(Scope((v[child],), (v[parent],)), rng.dirichlet(np.ones(3), size=3)))
    return Program("chain", v, tuple(terms))


def test_a_chain_below_the_evidence_is_one_slice_table():
    """P(D | A): summing B, then C, reads only A's evidence, so both steps are done at bind and a row is
    one read of the table P(D | A) (row a: the chain's product summed over B and C)."""
    program = _chain()
    q = program.question(["D"], ["A"], tabulate=False)
    bound = q._compiler.compiled(None).bound
    assert not bound.steps and len(bound.gathers) == 1
    (gather,) = bound.gathers
    assert gather.known == ("A",) and gather.table.shape == (3, 3)
    ab, bc, cd = (program.terms[i].probs for i in (1, 2, 3))  # each (parent, child)
    np.testing.assert_allclose(gather.table, ab @ bc @ cd, rtol=1e-12)
    for a in range(3):
        np.testing.assert_allclose(np.log(q(A=a).probs), enumerate_log_answer(program, ["D"], {"A": a}), atol=1e-12)
        np.testing.assert_allclose(q(A=a).probs, (ab @ bc @ cd)[a], rtol=1e-12)


def test_a_fold_over_the_limit_stays_per_row(monkeypatch):
    program = _chain()
    monkeypatch.setattr(bind, "FOLD_ENTRIES", 8)  # the folded tables would have 9 entries
    q = program.question(["D"], ["A"], tabulate=False)
    assert len(q._compiler.compiled(None).bound.steps) == len(q.plan.steps)  # nothing folded
    np.testing.assert_allclose(np.log(q(A=2).probs), enumerate_log_answer(program, ["D"], {"A": 2}), atol=1e-12)
