"""Every answer of the engine equals brute-force enumeration of the joint."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog.forms import Scope, Table
from bprog.oracle import enumerate_answer
from bprog.program import Program
from bprog.variables import Variable


# zeros, ordinary values, and anything in [0, 1] (extremes force log-space execution)
PROBABILITY = st.one_of(st.just(0.0), st.floats(1e-3, 1.0), st.floats(0.0, 1.0))


@st.composite
def programs(draw) -> Program:
    """Random DAG decompositions: 2-7 variables, 2-4 values, some multi-variable Left sides, zeros allowed."""
    n = draw(st.integers(2, 7))
    cards = [draw(st.integers(2, 4)) for _ in range(n)]
    variables = {f"V{i}": Variable(f"V{i}", tuple(range(c))) for i, c in enumerate(cards)}
    names = list(variables)
    terms = []
    i = 0
    while i < n:
        width = draw(st.integers(1, 2)) if i + 1 < n else 1
        left = names[i : i + width]
        parents = draw(st.lists(st.sampled_from(names[:i]), unique=True, max_size=min(3, i))) if i else []
        scope = Scope(tuple(variables[v] for v in left), tuple(variables[v] for v in parents))
        right_shape = tuple(v.card for v in scope.right)
        left_size = int(np.prod([v.card for v in scope.left]))
        raw = np.array(draw(st.lists(PROBABILITY, min_size=left_size * max(1, int(np.prod(right_shape))),
                                     max_size=left_size * max(1, int(np.prod(right_shape))))))
        raw = raw.reshape(right_shape + (left_size,)) + 1e-3 * (raw.reshape(right_shape + (left_size,)) > 0.2)
        raw[..., 0] += 1e-6  # every row has some mass
        probs = raw / raw.sum(axis=-1, keepdims=True)
        probs = probs.reshape(right_shape + tuple(v.card for v in scope.left))
        terms.append(Table(scope, probs))
        i += width
    return Program("random", variables, tuple(terms))


@st.composite
def program_and_question(draw):
    program = draw(programs())
    names = list(program.variables)
    roles = [draw(st.sampled_from(["search", "known", "free"])) for _ in names]
    if "search" not in roles:
        roles[draw(st.integers(0, len(names) - 1))] = "search"
    search = [n for n, r in zip(names, roles) if r == "search"]
    known = [n for n, r in zip(names, roles) if r == "known"]
    evidence = {n: draw(st.integers(0, program.variables[n].card - 1)) for n in known}
    return program, search, evidence


STRATEGIES = [(False, False), (False, True), (True, False)]


@pytest.mark.parametrize("tabulate,log_space", STRATEGIES, ids=["per-row", "per-row-log", "tabulated"])
@settings(max_examples=200)
@given(case=program_and_question())
def test_answers_equal_enumeration(case, tabulate, log_space):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=tabulate, log_space=log_space)
    assert q._linear is None or not log_space  # linear space only where it cannot underflow
    try:
        expected = enumerate_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q(**evidence)
        return
    answer = q(**evidence)
    np.testing.assert_allclose(answer.probs, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.exp(answer.log_probs), expected, rtol=0, atol=1e-9)
    assert not np.isnan(answer.probs).any()


@pytest.mark.parametrize("tabulate,log_space", STRATEGIES, ids=["per-row", "per-row-log", "tabulated"])
@settings(max_examples=80)
@given(case=program_and_question())
def test_batch_equals_row_by_row(case, tabulate, log_space):
    program, search, evidence = case
    known = list(evidence)
    q = program.question(search, known, tabulate=tabulate, log_space=log_space)
    rng = np.random.default_rng(len(known))
    rows = 7
    columns = {n: rng.integers(0, program.variables[n].card, rows) for n in known}
    try:
        batch = q.batch(columns)
    except bprog.ImpossibleEvidence as exc:
        row = exc.row if exc.row is not None else 0
        with pytest.raises(bprog.ImpossibleEvidence):
            q(**{n: int(columns[n][row]) for n in known})
        return
    assert batch.shape == (1 if not known else rows, int(np.prod([program.variables[n].card for n in search])))
    for r in range(batch.shape[0]):
        single = q(**{n: int(columns[n][r]) for n in known})
        np.testing.assert_allclose(batch[r], single.probs.reshape(-1), rtol=0, atol=1e-12)


@settings(max_examples=60)
@given(program_and_question())
def test_compiled_and_uncompiled_answers_agree(case):
    """A question text (parsed and compiled fresh) equals the cached compiled question."""
    program, search, evidence = case
    text = f"P({' '.join(search)}" + (" | " + " ".join(f"{k}={v}" for k, v in evidence.items()) if evidence else "") + ")"
    try:
        compiled = program.question(search, list(evidence))(**evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            Program(program.name, program.variables, program.terms).ask(text)
        return
    fresh = Program(program.name, program.variables, program.terms).ask(text)
    np.testing.assert_allclose(fresh.probs, compiled.probs, rtol=0, atol=1e-12)


def test_oracle_keeps_products_below_the_smallest_double():
    """A case that once failed: P(V1=2 | V0=1) P(V4=3 | V0=1) = 2.2e-302 * 1.1e-157 underflows as a
    product of floats, so a float oracle called the row impossible. In log space it is the only possible row."""
    v0, v1, v4 = (Variable(n, tuple(range(c))) for n, c in (("V0", 2), ("V1", 3), ("V4", 4)))
    p0 = np.array([0.5, 0.5])
    p1 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 2.22507386e-302]])
    p1[1, 0] = 1.0 - p1[1, 2]
    p4 = np.array([[1.0, 0.0, 0.0, 0.0], [1.0 - 1.09144156e-157, 0.0, 0.0, 1.09144156e-157]])
    program = Program("underflow", {"V0": v0, "V1": v1, "V4": v4},
                      (Table(Scope((v0,)), p0), Table(Scope((v1,), (v0,)), p1), Table(Scope((v4,), (v0,)), p4)))
    # V4=3 forces V0=1; then V1 is 0 with weight 1 - 2.2e-302 (= 1 in doubles) and 2 with weight 2.2e-302.
    expected = np.array([[0.0, 1.0 - 2.22507386e-302], [0.0, 0.0], [0.0, 2.22507386e-302]])  # axes V1, V0
    np.testing.assert_allclose(enumerate_answer(program, ["V1", "V0"], {"V4": 3}), expected, rtol=1e-12, atol=0)
    from bprog.oracle import enumerate_log_answer
    log = enumerate_log_answer(program, ["V1", "V0"], {"V4": 3})
    assert log[2, 1] == pytest.approx(np.log(2.22507386e-302), rel=1e-12)
    for tabulate, log_space in STRATEGIES:
        answer = program.question(["V1", "V0"], ["V4"], tabulate=tabulate, log_space=log_space)(V4=3)
        np.testing.assert_allclose(answer.probs, expected, rtol=1e-9, atol=0)
        assert answer.log_probs[2, 1] == pytest.approx(np.log(2.22507386e-302), rel=1e-9)
