"""One value of one answer without its Distribution: Question.draw_at and Question.best_at (and index_array, the
evidence indices a control loop hands them).

Each must give exactly what ``q.at(index).draw(rng)`` and ``q.at(index).best()`` give (the same value from the
same one uniform of the generator), tabulated or not, in linear and in log space, and refuse what ``at`` refuses
with the same message; the draw is the inverse of the oracle's cumulative distribution.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import bprog
from bprog.distribution import cumulative, cumulative_rows, value_at
from bprog.engine.oracle import enumerate_log_answer
from test_engine_properties import STRATEGIES, program_and_question


@pytest.mark.parametrize("tabulate,log_space", STRATEGIES, ids=["per-row", "per-row-log", "tabulated"])
@settings(max_examples=120)
@given(case=program_and_question(), seed=st.integers(0, 2**32 - 1))
def test_draw_at_and_best_at_are_the_answers_draw_and_best(case, seed, tabulate, log_space):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=tabulate, log_space=log_space)
    index = q.index_of(**evidence)
    try:
        expected = np.exp(enumerate_log_answer(program, search, evidence))
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q.draw_at(index, np.random.default_rng(seed))
        with pytest.raises(bprog.ImpossibleEvidence):
            q.best_at(index)
        return
    answer = q.at(index)
    fast, slow, oracle = (np.random.default_rng(seed) for _ in range(3))
    drawn = [q.draw_at(index, fast) for _ in range(25)]
    assert drawn == [answer.draw(slow) for _ in range(25)]
    assert fast.bit_generator.state == slow.bit_generator.state  # one uniform per draw, as before
    oracle_cdf = np.cumsum(expected.reshape(-1)) / expected.sum()
    assert drawn == [value_at(q.search, int(np.searchsorted(oracle_cdf, oracle.random(), "right")))
                     for _ in range(25)]
    assert q.best_at(index) == answer.best()
    as_array = np.array(index, dtype=np.intp)
    assert q.draw_at(as_array, np.random.default_rng(seed)) == drawn[0]
    assert q.best_at(as_array) == answer.best()


def sprinkler_question(tabulate: bool) -> bprog.Question:
    return bprog.load("specs/examples/sprinkler.yaml").question(["Rain", "Sprinkler"], ["Wet", "Cloudy"],
                                                                tabulate=tabulate)


@pytest.mark.parametrize("tabulate", [False, True])
@pytest.mark.parametrize("bad", [(2, 0), (0, -1), (0,), (0, 1, 0), (0.0, 1), np.array([0, 2]), np.array([-1, 0]),
                                 np.array([[0, 1]])])
def test_a_bad_index_is_refused_as_at_refuses_it(bad, tabulate):
    q = sprinkler_question(tabulate)
    with pytest.raises(bprog.EvidenceError) as refused:
        q.at(bad)
    for ask in (lambda: q.draw_at(bad, np.random.default_rng(0)), lambda: q.best_at(bad)):
        with pytest.raises(bprog.EvidenceError) as info:
            ask()
        assert str(info.value) == str(refused.value)


def test_an_index_array_of_another_integer_type_is_checked_one_by_one_and_answered():
    q = sprinkler_question(False)
    assert q.best_at(np.array([1, 0], dtype=np.int32)) == q.at((1, 0)).best()


def test_draw_at_needs_a_generator():
    with pytest.raises(bprog.BprogError, match="draw needs a numpy.random.Generator"):
        sprinkler_question(True).draw_at((0, 0), 0)


@settings(max_examples=60)
@given(probs=hnp.arrays(np.float64, st.tuples(st.integers(1, 6), st.integers(1, 5), st.integers(1, 4)),
                        elements=st.floats(0.001, 1.0)))
def test_the_cumulative_rows_are_each_rows_cumulative_bit_for_bit(probs):
    probs = probs / probs.sum(axis=(1, 2), keepdims=True)
    stacked = cumulative_rows(probs)
    for row, cdf in zip(probs, stacked):
        assert np.array_equal(cdf, cumulative(row))
        assert cdf[-1] == 1.0


DICE = "specs/examples/dice.yaml"  # A, B in 1..6, Sum in 2..12: integer ranges that do not start at 0; Double labels


@pytest.mark.parametrize("known", [["Sum", "B"], ["Sum", "Double"]], ids=["integer ranges", "a labelled variable"])
def test_index_array_is_index_of_as_an_intp_array(known):
    program = bprog.load(DICE)
    q = program.question(["A"], known)
    for values in itertools.product(*(program.variable(name).values for name in known)):
        evidence = dict(zip(known, values))
        index = q.index_array(evidence)
        assert index.dtype == np.intp and index.tolist() == list(q.index_of(**evidence))
    converted = {"Sum": 4.0, known[1]: np.int64(2) if known[1] == "B" else "yes"}  # not Python ints: looked up
    assert q.index_array(converted).tolist() == list(q.index_of(**converted)) == [2, 1]


@pytest.mark.parametrize("evidence", [{"Sum": 13, "B": 1}, {"Sum": 1, "B": 1}, {"Sum": 4, "B": 0},
                                      {"Sum": 4, "B": True}, {"Sum": 4.5, "B": 1}, {"Sum": 4, "B": 1 << 70},
                                      {"Sum": 4, "B": None}, {"Sum": 4}, {"Sum": 4, "B": 1, "A": 2}])
def test_a_value_index_of_refuses_is_refused_by_index_array_or_where_its_index_is_used(evidence):
    q = bprog.load(DICE).question(["A"], ["Sum", "B"])
    with pytest.raises(bprog.EvidenceError):
        q.index_of(**evidence)
    with pytest.raises(bprog.EvidenceError):
        q.draw_at(q.index_array(evidence), np.random.default_rng(0))
