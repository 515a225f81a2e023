"""The one-row fast path (bprog.engine.rows) and evidence given as indices (Question.index_of / Question.at).

The row program fuses a plan's steps into few einsum calls; it must give what the step-by-step
executor gives, fused or not, in linear and in log space, and what brute-force enumeration gives.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings

import bprog
from bprog.engine import rows
from bprog.engine.execute import run_one
from bprog.engine.oracle import enumerate_log_answer
from bprog.errors import EvidenceError
from test_engine_properties import program_and_question


def _step_by_step(q: bprog.Question, evidence: dict) -> np.ndarray:
    """The normalised answer from the step-by-step executor (the reference the row program replaces)."""
    bound = q._compiled("answer").bound
    out, _ = run_one(bound, {v.name: v.index(evidence[v.name]) for v in q.known})
    log = bound.semiring.to_log(out[0])
    with np.errstate(invalid="ignore"):
        return np.exp(log - np.logaddexp.reduce(log, axis=None))


@pytest.mark.parametrize("log_space", [False, True], ids=["linear-or-log", "log"])
@settings(max_examples=80)
@given(case=program_and_question())
def test_indices_give_the_label_answer_and_the_oracle(case, log_space):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False, log_space=log_space)
    index = q.index_of(**evidence)
    assert index == tuple(v.index(evidence[v.name]) for v in q.known)
    try:
        expected = np.exp(enumerate_log_answer(program, search, evidence))
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q.at(index)
        return
    by_index, by_label = q.at(index), q(**evidence)
    np.testing.assert_allclose(by_index.probs, expected, atol=1e-9)
    np.testing.assert_array_equal(by_index.probs, by_label.probs)
    np.testing.assert_array_equal(by_index.log_probs, by_label.log_probs)
    assert by_index.known == by_label.known == {v.name: v.values[i] for v, i in zip(q.known, index)}
    np.testing.assert_allclose(by_index.probs, _step_by_step(q, evidence), rtol=1e-12, atol=1e-300)


@settings(max_examples=60)
@given(case=program_and_question())
def test_fused_and_unfused_row_programs_agree(case):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False)
    bound = q._compiled("answer").bound
    names = [v.name for v in q.known]
    index = q.index_of(**evidence)
    fused = rows.compile_row(bound, names)
    with pytest.MonkeyPatch.context() as mp:  # every step its own einsum
        mp.setattr(rows, "FUSE_WORK", 0)
        mp.setattr(rows, "SMALL_FUSE_WORK", 0)
        unfused = rows.compile_row(bound, names)
    if not bound.semiring.log:
        assert len(unfused.contractions) >= len(fused.contractions)
    np.testing.assert_allclose(fused(index), unfused(index), rtol=1e-12, atol=1e-300)


@settings(max_examples=80)
@given(case=program_and_question())
def test_pairwise_and_folded_contractions_give_the_step_by_step_answer(case):
    """Every einsum of three operands or more done two at a time (PAIRWISE_FROM = 0), and contractions
    of constants folded at compile time: the answer is the step-by-step executor's and the oracle's."""
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False)
    bound = q._compiled("answer").bound
    if bound.semiring.log:
        return
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rows, "PAIRWISE_FROM", 0)
        pairwise = rows.compile_row(bound, [v.name for v in q.known])
    assert all(c.subscripts.count(",") <= 1 for c in pairwise.contractions)
    constants = {slot for slot, _ in pairwise.constants}
    assert not any(all(i in constants for i in c.inputs) for c in pairwise.contractions)
    try:
        expected = np.exp(enumerate_log_answer(program, search, evidence))
    except bprog.ImpossibleEvidence:
        return
    weights = pairwise(q.index_of(**evidence))
    np.testing.assert_allclose(weights / weights.sum(), _step_by_step(q, evidence), rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(weights / weights.sum(), expected, atol=1e-9)


def test_a_small_network_is_one_einsum(asia_question):
    q = asia_question
    assert q.linear and len(q._row_program().contractions) == 1  # gathers, one einsum, then one normalisation


@pytest.fixture(scope="module")
def asia_question():
    program = bprog.load_any(bprog.example_network("asia"))
    return program.question(["lung"], ["smoke", "xray", "dysp"], tabulate=False)


def test_at_refuses_indices_it_cannot_use(asia_question):
    q = asia_question
    with pytest.raises(EvidenceError, match="expected 3 indices"):
        q.at((0, 1))
    with pytest.raises(EvidenceError, match=r"index 2 of xray is not in 0\.\.1"):
        q.at((0, 2, 0))
    with pytest.raises(EvidenceError, match=r"index -1 of smoke"):
        q.at((-1, 0, 0))
    with pytest.raises(EvidenceError, match=r"index True of smoke"):
        q.at((True, 0, 0))
    with pytest.raises(EvidenceError, match=r"index 0.0 of smoke"):
        q.at((0.0, 0, 0))


def test_at_on_a_tabulated_question_is_the_table_lookup(asia_question):
    program = asia_question.program
    tabulated = program.question(["lung"], ["smoke", "xray", "dysp"], tabulate=True)
    for index in np.ndindex(2, 2, 2):
        np.testing.assert_allclose(tabulated.at(index).probs, asia_question.at(index).probs, rtol=1e-12)
        assert tabulated.at(index).known == asia_question.at(index).known


def test_a_distribution_takes_known_or_evidence_not_both(asia_question):
    q = asia_question
    with pytest.raises(bprog.BprogError, match="known= or evidence="):
        bprog.Distribution(q.search, np.array([0.5, 0.5]), {"smoke": "yes"}, evidence=(q.known, (0, 0, 0)))
    with pytest.raises(bprog.BprogError, match="log_probs= or log_weights="):
        bprog.Distribution(q.search, np.array([0.5, 0.5]), log_probs=np.log([0.5, 0.5]),
                           log_weights=(np.zeros(2), np.log(2.0)))
    lazy = bprog.Distribution(q.search, np.array([0.5, 0.5]), log_weights=(np.array([-1.0, -1.0]), np.log(2.0) - 1.0))
    np.testing.assert_allclose(lazy.log_probs, np.log([0.5, 0.5]), rtol=1e-15)
    assert lazy.known == {} and lazy.method == "exact" and lazy.stderr is None


@pytest.mark.parametrize("tabulate", [False, True], ids=["per-row", "tabulated"])
@settings(max_examples=60)
@given(case=program_and_question())
def test_batch_of_index_columns_equals_the_label_batch_and_each_row(case, tabulate):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=tabulate)
    rng = np.random.default_rng(0)
    index_columns = {v.name: rng.integers(0, v.card, 7) for v in q.known}
    label_columns = {v.name: np.asarray(v.values, dtype=object)[index_columns[v.name]] for v in q.known}
    try:
        by_label = q.batch(label_columns)
    except bprog.ImpossibleEvidence as exc:
        with pytest.raises(bprog.ImpossibleEvidence) as caught:
            q.batch_at(index_columns)
        assert str(caught.value) == str(exc)
        return
    by_index = q.batch_at(index_columns)
    np.testing.assert_array_equal(by_index, by_label)
    for row in range(7 if q.known else 1):  # no Known variable: one answer
        given = {name: label_columns[name][row] for name in label_columns}
        np.testing.assert_allclose(by_index[row], np.exp(enumerate_log_answer(program, search, given)).reshape(-1),
                                   atol=1e-9)


def test_batch_at_refuses_columns_that_are_not_indices(asia_question):
    q = asia_question
    good = {"smoke": np.array([0, 1]), "xray": np.array([1, 1]), "dysp": np.array([0, 0])}
    assert q.batch_at(good).shape == (2, 2)
    with pytest.raises(EvidenceError, match="indices of xray must be a column of integers"):
        q.batch_at({**good, "xray": np.array(["yes", "no"])})
    with pytest.raises(EvidenceError, match=r"index 2 of dysp is not in 0\.\.1"):
        q.batch_at({**good, "dysp": np.array([0, 2])})
    with pytest.raises(EvidenceError, match="different lengths"):
        q.batch_at({**good, "dysp": np.array([0, 1, 0])})
    with pytest.raises(EvidenceError, match="missing evidence for dysp"):
        q.batch_at({"smoke": good["smoke"], "xray": good["xray"]})
