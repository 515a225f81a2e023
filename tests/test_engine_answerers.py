"""The answerers are one contract: each gives the log-space oracle's answer, and the rule picks them as documented.

Every exact answerer of ``bprog.engine.answerers`` (from the tables once, the row program, the table of every
answer, the executor on a row and, with weights that change nothing, on soft evidence) is run directly on
random programs and compared with brute-force enumeration in log space; impossible evidence must raise in
each. Then the rule (``choose``): the default's first call builds no table, its reuse does, and repr and
explain say so.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import bprog
from bprog.engine.answerers import (EXECUTOR, ROW_PROGRAM, TABLES_ONCE, TABULATED, Executor, RowAnswerer,
                                    Tabulated, TablesOnce, choose)
from bprog.engine.once import runs_once
from bprog.engine.oracle import enumerate_log_answer

from test_engine_properties import program_and_question

SOFT = "executor, soft evidence of weight 1"


def _free(q: bprog.Question) -> list[str]:
    return [n for n in q.program.variables if n not in {v.name for v in q.search + q.known}]


def _applies(q: bprog.Question, kind: str) -> bool:
    """Whether answerer ``kind`` can answer this question (tables once: a small plan; soft: a free variable)."""
    return runs_once(q.plan) if kind == TABLES_ONCE else bool(_free(q)) if kind == SOFT else True


def _answer(q: bprog.Question, kind: str, index: tuple[int, ...]) -> np.ndarray:
    """The answer's probabilities from answerer ``kind`` alone."""
    compiler, normaliser = q._compiler, q._schedule.normaliser
    if kind == TABLES_ONCE:
        return TablesOnce(compiler, normaliser).at(index).probs
    if kind == ROW_PROGRAM:
        return RowAnswerer(compiler, normaliser).at(index).probs
    if kind == TABULATED:
        return Tabulated(compiler, normaliser).at(index).probs
    if kind == EXECUTOR:
        columns = {v.name: np.array([i], dtype=np.intp) for v, i in zip(q.known, index)}
        return Executor(compiler, normaliser).rows(columns, 1, None, lambda row: {})[0].reshape(normaliser.shape)
    free = _free(q)[0]
    soft = {free: np.ones((1, q.program.variable(free).card))}  # weight 1 everywhere: no change
    return Executor(compiler, normaliser).at_soft(index, soft).probs


@pytest.mark.parametrize("log_space", [False, True], ids=["linear where safe", "log space"])
@pytest.mark.parametrize("kind", [TABLES_ONCE, ROW_PROGRAM, TABULATED, EXECUTOR, SOFT])
@settings(max_examples=40, deadline=None)
@given(case=program_and_question())
def test_every_answerer_equals_the_oracle(case, kind, log_space):
    program, search, evidence = case
    q = bprog.Question(program, search, list(evidence), tabulate=False, log_space=log_space)
    index = q.index_of(**evidence)
    if not _applies(q, kind):
        return
    try:
        expected = enumerate_log_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            _answer(q, kind, index)
        return
    np.testing.assert_allclose(_answer(q, kind, index), np.exp(expected), rtol=0, atol=1e-9)

def test_the_default_tabulates_on_reuse_not_when_compiled(tmp_path):
    program = bprog.load("specs/examples/sprinkler.yaml")
    q = bprog.Question(program, ["Rain"], ["Wet"])
    assert [choose(q._compiler, None, o) for o in ("first call", "reuse", "batch", "soft evidence")] == [
        TABLES_ONCE, TABULATED, TABULATED, EXECUTOR]
    first = q(Wet="wet")
    assert q._schedule.tabulated is None and q._schedule.rows is None  # the first call: from the tables, nothing built
    assert "tabulated now" not in repr(q) and "first call tables once, then tabulated" in q.explain()
    second = q(Wet="wet")
    assert q._schedule.tabulated is not None and q._schedule.rows is None and "; tabulated now" in repr(q)
    np.testing.assert_allclose(first.probs, second.probs, rtol=1e-12)
    batched = bprog.Question(program, ["Rain"], ["Wet"])
    rows = batched.batch({"Wet": ["wet", "dry"]})  # a batch is reuse too
    assert batched._schedule.tabulated is not None
    np.testing.assert_allclose(rows[0], second.probs, rtol=1e-12)


def test_a_first_batch_smaller_than_the_table_runs_the_executor():
    program = bprog.load("specs/examples/sprinkler.yaml")
    q = bprog.Question(program, ["Cloudy"], ["Wet", "Rain"])  # a table of 4 rows
    assert "(a first batch of fewer rows than the table's: executor)" in repr(q)
    few = q.batch({"Wet": ["wet", "dry", "wet"], "Rain": ["yes", "no", "no"]})
    assert q._schedule.tabulated is None  # three rows: the executor, no table
    again = q.batch({"Wet": ["wet", "dry", "wet"], "Rain": ["yes", "no", "no"]})
    assert q._schedule.tabulated is not None  # the second batch is reuse: the table is built
    np.testing.assert_allclose(few, again, rtol=1e-12)
    for row, (wet, rain) in enumerate([("wet", "yes"), ("dry", "no"), ("wet", "no")]):
        expected = np.exp(enumerate_log_answer(program, ["Cloudy"], {"Wet": wet, "Rain": rain}))
        np.testing.assert_allclose(few[row], expected.reshape(-1), rtol=0, atol=1e-12)
    whole = bprog.Question(program, ["Cloudy"], ["Wet", "Rain"])
    whole.batch({"Wet": ["wet", "dry", "wet", "dry"], "Rain": ["yes", "no", "no", "yes"]})
    assert whole._schedule.tabulated is not None  # as many rows as the table: built at once


def test_tabulate_false_never_tabulates_and_true_tabulates_when_compiled():
    program = bprog.load("specs/examples/sprinkler.yaml")
    never = bprog.Question(program, ["Rain"], ["Wet"], tabulate=False)
    never(Wet="wet"), never(Wet="dry"), never.batch({"Wet": ["wet"]}), never.draw_at((0,), np.random.default_rng(0))
    assert never._schedule.tabulated is None and never.answers is None and never._schedule.rows is not None
    assert repr(never).endswith("first call tables once, then row program, batches executor, soft evidence executor>")
    assert "a first batch" not in repr(never)
    now = bprog.Question(program, ["Rain"], ["Wet"], tabulate=True)
    assert now._schedule.tabulated is not None and repr(now).endswith("first call tabulated, then tabulated, batches "
                                                             "tabulated, soft evidence executor; tabulated now>")


def test_a_large_table_is_not_built_by_default():
    program = bprog.load("specs/examples/hmm.yaml")
    known = [f"Y{i}" for i in range(0, 50, 2)]  # 25 observations: 3**25 configurations
    q = bprog.Question(program, ["X25"], known)
    evidence = {n: program.variable(n).values[0] for n in known}
    q(**evidence), q(**evidence)
    assert choose(q._compiler, None, "reuse") == ROW_PROGRAM and q._schedule.tabulated is None and q._schedule.rows is not None
