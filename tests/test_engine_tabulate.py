"""The answer table built from one plan of the joint P(Known Search) equals the one built row by row.

Both ways are exact; the joint is used when it costs fewer additions (``bprog.engine.tabulate``). The
row-by-row table is itself checked against the log-space oracle in ``test_engine_properties``; here the
joint's table is checked against both, on random programs (with the threshold lowered so the joint is
tried on every question) and on the HMM example, where it is the default.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import bprog
import bprog.engine.compiler
from bprog.engine.oracle import enumerate_log_answer

from test_engine_properties import program_and_question


def _tables(program, search, known, joint_from: int):
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(bprog.engine.compiler, "JOINT_FROM", joint_from)
        q = bprog.question.Question(program, search, known, tabulate=True)
    return q, q.answers


@settings(max_examples=150, deadline=None)
@given(case=program_and_question())
def test_the_joint_table_equals_the_row_by_row_table_and_the_oracle(case):
    program, search, evidence = case
    known = list(evidence)
    joint_q, joint = _tables(program, search, known, 0)
    rows_q, rows = _tables(program, search, known, 1 << 62)
    assert rows_q._compiler.joint_plan() is None
    assert np.array_equal(joint.possible, rows.possible)
    np.testing.assert_allclose(joint.probs, rows.probs, rtol=0, atol=1e-12)
    try:
        expected = np.exp(enumerate_log_answer(program, search, evidence))
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            joint_q(**evidence)
        return
    np.testing.assert_allclose(joint_q(**evidence).probs, expected, rtol=0, atol=1e-9)


def test_the_hmm_tabulates_through_the_joint_by_default():
    program = bprog.load("specs/examples/hmm.yaml")
    known = [f"Y{i}" for i in range(0, 50, 4)]  # 13 observations: 8,192 configurations
    q = program.question(["X25"], known)
    joint = q._compiler.joint_plan()
    assert joint is not None and q.answers is not None
    rowwise = q.plan.configurations * q.plan.cost
    assert joint.cost * 10 < rowwise  # the reason it was chosen: 58,260 additions against 8,011,776
    _, rows = _tables(program, ["X25"], known, 1 << 62)
    assert np.array_equal(q.answers.possible, rows.possible)
    np.testing.assert_allclose(q.answers.probs, rows.probs, rtol=0, atol=1e-12)
    untabulated = program.question(["X25"], known, tabulate=False)
    rng = np.random.default_rng(0)
    columns = {n: np.array(["a", "b"])[rng.integers(0, 2, 50)] for n in known}
    np.testing.assert_allclose(q.batch(columns), untabulated.batch(columns), rtol=0, atol=1e-12)
