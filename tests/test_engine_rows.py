"""The one-row fast path (bprog.engine.rows) and evidence given as indices (Question.index_of / Question.at).

The row program fuses a plan's steps into few einsum calls; it must give what the step-by-step
executor gives, fused or not, in linear and in log space, and what brute-force enumeration gives.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog.engine import rows
from bprog.engine.execute import run_one
from bprog.engine.oracle import enumerate_log_answer
from bprog.errors import EvidenceError
from bprog.interop import example_network
from bprog.interop.queries import random_queries
from test_engine_properties import program_and_question


def _step_by_step(q: bprog.Question, evidence: dict) -> np.ndarray:
    """The normalised answer from the step-by-step executor (the reference the row program replaces)."""
    bound = q._compiler.compiled(None).bound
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
    first = q.at(index)  # the first call answers from the tables (bprog.engine.once), the next ones compiled
    by_index, by_label = q.at(index), q(**evidence)
    np.testing.assert_allclose(first.probs, expected, atol=1e-9)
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
    bound = q._compiler.compiled(None).bound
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


@pytest.mark.parametrize("matmul_from", [1 << 62, 0], ids=["einsum", "matmul"])
@settings(max_examples=80)
@given(case=program_and_question())
def test_pairwise_and_folded_contractions_give_the_step_by_step_answer(case, matmul_from):
    """Every einsum of three operands or more done two at a time (PAIRWISE_FROM = 0), contractions of
    constants folded at compile time, and (MATMUL_FROM = 0) every pair that sums done by np.matmul: the
    answer is the step-by-step executor's and the oracle's."""
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False)
    bound = q._compiler.compiled(None).bound
    if bound.semiring.log:
        return
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rows, "PAIRWISE_FROM", 0)
        mp.setattr(rows, "MATMUL_FROM", matmul_from)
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


@st.composite
def _pairs(draw):
    """Two tables' variables and an output: shared ones batched or summed, each table's own ones kept."""
    roles = draw(st.lists(st.sampled_from(["batch", "summed", "left", "right"]), min_size=1, max_size=6))
    names = [f"V{i}" for i in range(len(roles))]
    cards = {n: draw(st.integers(1, 4)) for n in names}
    a = draw(st.permutations([n for n, r in zip(names, roles) if r in ("batch", "summed", "left")]))
    b = draw(st.permutations([n for n, r in zip(names, roles) if r in ("batch", "summed", "right")]))
    out = draw(st.permutations([n for n, r in zip(names, roles) if r in ("batch", "left", "right")]))
    return tuple(a), tuple(b), tuple(out), cards


@settings(max_examples=150)
@given(case=_pairs(), seed=st.integers(0, 2**16))
def test_a_matrix_product_is_its_einsum(case, seed):
    a, b, out, cards = case
    product = rows.MatrixProduct.of(a, b, out, cards)
    summed = set(a) & set(b) - set(out)
    assert (product is None) == (not summed)
    if product is None:
        return
    rng = np.random.default_rng(seed)
    left, right = rng.random(tuple(cards[v] for v in a)), rng.random(tuple(cards[v] for v in b))
    letters = {v: chr(ord("a") + i) for i, v in enumerate(sorted(cards))}
    subscripts = f"{''.join(letters[v] for v in a)},{''.join(letters[v] for v in b)}->{''.join(letters[v] for v in out)}"
    np.testing.assert_allclose(product(left, right), np.einsum(subscripts, left, right), rtol=1e-12, atol=1e-300)


def test_a_pair_with_a_private_variable_is_no_matrix_product():
    cards = {"A": 2, "B": 3, "C": 2}
    assert rows.MatrixProduct.of(("A", "B"), ("B", "C"), ("A",), cards) is None  # C is summed in its table alone
    assert rows.MatrixProduct.of(("A", "B"), ("B", "C"), ("A", "B", "C"), cards) is None  # nothing summed
    assert rows.MatrixProduct.of(("A", "B"), ("B", "C"), ("C", "A"), cards) is not None


def test_water_uses_matrix_products():
    """On a network whose untabulated questions are large, some row programs contract pairs by np.matmul."""
    program = bprog.load_any(str(example_network("water")))
    queries = random_queries(program, 40, seed=0)
    products = 0
    for query in queries:
        q = program.question([query.target], list(query.evidence), tabulate=False)
        row_program = q._schedule.reusable().program
        products += sum(c.product is not None for c in row_program.contractions if isinstance(c, rows.Contraction))
        if products:  # (too large for the oracle: against the step-by-step executor, checked against it above)
            np.testing.assert_allclose(q.at(q.index_of(**query.evidence)).probs, _step_by_step(q, query.evidence),
                                       rtol=1e-12, atol=1e-300)
            return
    raise AssertionError("no matrix product in 40 water questions")


def test_a_small_network_is_one_einsum(asia_question):
    q = asia_question
    assert q.linear and len(q._schedule.reusable().program.contractions) == 1  # gathers, one einsum, then one normalisation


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
