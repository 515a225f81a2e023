"""Every answer of the engine, under every semiring and mode, equals brute-force enumeration in log space.

Marginals in linear space, in log space and tabulated; the most probable
configuration by max-product; exact samples by forward filtering and backward
sampling; ancestral samples; soft evidence. The oracle (bprog.engine.oracle)
sums log-weights, so it cannot underflow where the engine does not.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog.forms import Scope, Table
from bprog.engine.oracle import enumerate_answer, enumerate_best, enumerate_log_answer
from bprog.program import Program
from bprog.variables import Variable


# zeros, ordinary values, anything in [0, 1], and values near the float limits (they force log space)
PROBABILITY = st.one_of(st.just(0.0), st.floats(1e-3, 1.0), st.floats(0.0, 1.0),
                        st.sampled_from([1e-300, 1e-200, 1e-160, 5e-324]))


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
    assert not (q.linear and log_space)  # linear space only where asked for and where it cannot underflow
    try:
        expected_log = enumerate_log_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q(**evidence)
        return
    expected = np.exp(expected_log)
    answer = q(**evidence)
    np.testing.assert_allclose(answer.probs, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.exp(answer.log_probs), expected, rtol=0, atol=1e-9)
    assert not np.isnan(answer.probs).any()
    if not q.linear:  # log space keeps tiny probabilities exactly, where linear space may round them to 0
        possible = np.isfinite(expected_log)
        assert np.array_equal(np.isfinite(answer.log_probs), possible)
        np.testing.assert_allclose(answer.log_probs[possible], expected_log[possible], rtol=1e-9, atol=1e-9)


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


@settings(max_examples=200)
@given(case=program_and_question())
def test_best_equals_enumeration(case):
    """Max-product (free variables summed first) finds a maximiser of P(search | evidence) and its probability."""
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False)
    try:
        winners, top = enumerate_best(program, search, evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q.best(**evidence)
        return
    best = q.best(**evidence)
    assert {n: program.variables[n].index(v) for n, v in best.values.items()} in winners
    assert best.log_p == pytest.approx(top, rel=1e-9, abs=1e-9)
    assert best.p == pytest.approx(np.exp(top), rel=1e-9, abs=1e-300)


def _frequencies(program: Program, search: list[str], drawn: dict[str, np.ndarray]) -> np.ndarray:
    cards = [program.variables[n].card for n in search]
    flat = np.ravel_multi_index(tuple(np.asarray(drawn[n], dtype=np.intp) for n in search), cards)
    return np.bincount(flat, minlength=int(np.prod(cards))).reshape(cards) / len(flat)


def _assert_sampled(freq: np.ndarray, expected: np.ndarray, n: int) -> None:
    """Every frequency within 5 standard errors (plus one draw) of its probability; impossible ones never drawn."""
    bound = 5 * np.sqrt(expected * (1 - expected) / n) + 1.0 / n
    assert (np.abs(freq - expected) <= bound).all(), (freq, expected)
    assert (freq[expected == 0] == 0).all()


@settings(max_examples=100)
@given(case=program_and_question())
def test_samples_follow_enumeration(case):
    """Forward filtering, backward sampling: joint draws of the searched variables follow P(search | evidence)."""
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False)
    rng = np.random.default_rng(1)
    try:
        expected = enumerate_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q.sample(10, rng, **evidence)
        return
    n = 4000
    drawn = q.sample(n, rng, **evidence)
    assert set(drawn) == set(search) and all(len(v) == n for v in drawn.values())
    _assert_sampled(_frequencies(program, search, drawn), expected, n)


@settings(max_examples=60)
@given(program=programs())
def test_ancestral_samples_follow_the_joint(program):
    names = list(program.variables)[:2]
    n = 4000
    drawn = program.sample(n, np.random.default_rng(2))
    assert set(drawn) == set(program.variables)
    _assert_sampled(_frequencies(program, names, drawn), enumerate_answer(program, names, {}), n)


def _with_virtual_child(program: Program, name: str, weights: np.ndarray) -> Program:
    """The program with a child Z of ``name``, P(Z=1 | name) proportional to the weights: virtual evidence."""
    parent = program.variables[name]
    z = Variable("Zsoft", (0, 1))
    p1 = weights / weights.max()
    table = Table(Scope((z,), (parent,)), np.stack([1 - p1, p1], axis=-1))
    return Program("virtual", {**program.variables, "Zsoft": z}, program.terms + (table,))


@settings(max_examples=120)
@given(case=program_and_question(), data=st.data())
def test_soft_evidence_is_a_virtual_child(case, data):
    """likelihood={V: w} answers as hard evidence Z=1 on a child Z of V with P(Z=1 | V) proportional to w."""
    program, search, evidence = case
    candidates = [n for n in program.variables if n not in evidence]
    name = data.draw(st.sampled_from(candidates))
    card = program.variables[name].card
    weights = np.array(data.draw(st.lists(st.sampled_from([0.0, 0.1, 0.5, 1.0, 3.0, 1e-200]),
                                          min_size=card, max_size=card)))
    if weights.sum() == 0:
        weights[0] = 1.0
    likelihood = {name: {v: float(w) for v, w in zip(program.variables[name].values, weights)}}
    q = program.question(search, list(evidence), tabulate=False)
    virtual = _with_virtual_child(program, name, weights)
    try:
        expected = enumerate_answer(virtual, search, {**evidence, "Zsoft": 1})
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q(likelihood=likelihood, **evidence)
        return
    np.testing.assert_allclose(q(likelihood=likelihood, **evidence).probs, expected, rtol=0, atol=1e-9)
    rows = q.batch({n: [v, v] for n, v in evidence.items()}, likelihood={name: np.stack([weights, weights])})
    np.testing.assert_allclose(rows[-1], expected.reshape(-1), rtol=0, atol=1e-9)
    winners, top = enumerate_best(virtual, search, {**evidence, "Zsoft": 1})
    best = q.best(likelihood=likelihood, **evidence)
    assert {n: program.variables[n].index(v) for n, v in best.values.items()} in winners
    assert best.log_p == pytest.approx(top, rel=1e-9, abs=1e-9)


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
    from bprog.engine.oracle import enumerate_log_answer
    log = enumerate_log_answer(program, ["V1", "V0"], {"V4": 3})
    assert log[2, 1] == pytest.approx(np.log(2.22507386e-302), rel=1e-12)
    for tabulate, log_space in STRATEGIES:
        answer = program.question(["V1", "V0"], ["V4"], tabulate=tabulate, log_space=log_space)(V4=3)
        np.testing.assert_allclose(answer.probs, expected, rtol=1e-9, atol=0)
        assert answer.log_probs[2, 1] == pytest.approx(np.log(2.22507386e-302), rel=1e-9)
