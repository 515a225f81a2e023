"""Learned tables equal counts computed independently, with each prior and unseen policy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog.errors import DataError
from bprog.learn.forms import LearnedTable, Unlearned

SPEC = """
variables:
  A: [no, yes]
  B: {range: [0, 2]}
  C: [lo, mid, hi]
decomposition: [P(A), P(B | A), P(C | A B)]
forms:
  P(A): {learn: {form: table, prior: none}}
  P(B | A): {learn: {form: table, prior: laplace}}
  P(C | A B): {learn: {form: table, alpha: 0.5, unseen: UNSEEN}}
"""

# Ten hand-written records: A B C
ROWS = [("no", 0, "lo"), ("no", 0, "lo"), ("no", 1, "hi"), ("yes", 2, "mid"), ("yes", 2, "mid"),
        ("yes", 2, "hi"), ("yes", 0, "lo"), ("no", 0, "mid"), ("yes", 2, "mid"), ("no", 1, "hi")]


def program(unseen: str = "uniform") -> bprog.Program:
    return bprog.read_spec(SPEC.replace("UNSEEN", unseen))


def columns(rows=ROWS) -> dict[str, np.ndarray]:
    return {"A": np.array([r[0] for r in rows], dtype=str), "B": np.array([r[1] for r in rows], dtype=int),
            "C": np.array([r[2] for r in rows], dtype=str)}


def test_maximum_likelihood_table_is_the_frequencies():
    learned = bprog.learn(program(), columns())
    # A: 5 'no', 5 'yes' of 10 rows
    assert learned.terms[0].probs.tolist() == [5 / 10, 5 / 10]


def test_laplace_adds_one_to_every_count():
    learned = bprog.learn(program(), columns())
    # A=no: B = 0,0,1,0,1 -> counts 3, 2, 0 of 5;  A=yes: B = 2,2,2,0,2 -> counts 1, 0, 4 of 5
    expected = [[(3 + 1) / (5 + 3), (2 + 1) / (5 + 3), (0 + 1) / (5 + 3)],
                [(1 + 1) / (5 + 3), (0 + 1) / (5 + 3), (4 + 1) / (5 + 3)]]
    np.testing.assert_allclose(learned.terms[1].probs, expected, rtol=0, atol=1e-15)


def test_alpha_and_uniform_unseen_cells():
    probs = bprog.learn(program("uniform"), columns()).terms[2].probs  # axes A, B, C
    # A=no B=0: C = lo, lo, mid -> counts 2, 1, 0 of 3, alpha 0.5 over 3 values
    np.testing.assert_allclose(probs[0, 0], [(2 + .5) / (3 + 1.5), (1 + .5) / (3 + 1.5), (0 + .5) / (3 + 1.5)])
    # A=yes B=2: C = mid, mid, hi, mid -> 0, 3, 1 of 4
    np.testing.assert_allclose(probs[1, 2], [(0 + .5) / (4 + 1.5), (3 + .5) / (4 + 1.5), (1 + .5) / (4 + 1.5)])
    # A=no B=2 and A=yes B=1 have no samples: uniform
    np.testing.assert_allclose(probs[0, 2], [1 / 3] * 3)
    np.testing.assert_allclose(probs[1, 1], [1 / 3] * 3)


def test_pooled_unseen_cells_use_the_left_marginal():
    probs = bprog.learn(program("pooled"), columns()).terms[2].probs
    # all 10 rows: C = lo 3, mid 4, hi 3
    np.testing.assert_allclose(probs[0, 2], [(3 + .5) / (10 + 1.5), (4 + .5) / (10 + 1.5), (3 + .5) / (10 + 1.5)])


def test_error_unseen_names_the_empty_cells():
    with pytest.raises(DataError, match=r"P\(C \| A B\).*no samples for A=no B=2; A=yes B=1 \(2 of 6 cells\)"):
        bprog.learn(program("error"), columns())


def test_maximum_likelihood_never_gives_nan_for_an_empty_cell():
    spec = SPEC.replace("alpha: 0.5", "prior: none").replace("UNSEEN", "uniform")
    probs = bprog.learn(bprog.read_spec(spec), columns()).terms[2].probs
    assert np.isfinite(probs).all()
    np.testing.assert_allclose(probs[0, 0], [2 / 3, 1 / 3, 0])
    np.testing.assert_allclose(probs[0, 2], [1 / 3] * 3)


def test_comment_gives_the_samples_per_cell():
    learned = bprog.learn(program(), columns())
    comment = learned.terms[2].comment
    assert "samples per cell, over B = 0, 1, 2:" in comment
    assert "  A=no: 3 2 0" in comment.splitlines()
    assert "  A=yes: 1 0 4" in comment.splitlines()
    assert "2 cells without data (unseen: uniform)" in comment


def test_input_program_is_not_changed():
    prog = program()
    terms = prog.terms
    learned = bprog.learn(prog, columns())
    assert prog.terms is terms
    assert all(isinstance(t, Unlearned) for t in prog.terms)
    assert all(isinstance(t, LearnedTable) for t in learned.terms)
    with pytest.raises(bprog.NotLearnedError, match=r"P\(A\) must be learned"):
        prog.ask("P(A)")


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(["no", "yes"]), st.integers(0, 2), st.sampled_from(["lo", "mid", "hi"])),
                min_size=1, max_size=40), st.integers(0, 40))
def test_chunked_learning_equals_one_shot(rows, cut):
    prog = program()
    one_shot = bprog.learn(prog, columns(rows))
    session = bprog.learning(prog)
    for part in (rows[:cut], rows[cut:]):  # either part may be empty
        session = session.update(columns(part))
    chunked = session.finalize()
    for a, b in zip(one_shot.terms, chunked.terms):
        np.testing.assert_array_equal(a.probs, b.probs)


def test_merged_sessions_equal_one_shot():
    prog = program()
    left = bprog.learning(prog).update(columns(ROWS[:4]))
    right = bprog.learning(prog).update(columns(ROWS[4:]))
    merged = left.merge(right).finalize()
    one_shot = bprog.learn(prog, columns())
    for a, b in zip(one_shot.terms, merged.terms):
        np.testing.assert_array_equal(a.probs, b.probs)


def test_unseen_pooled_over_some_right_variables_by_hand():
    # P(C | A B), alpha 0.5. Seen cells: (no, 0), (no, 1), (yes, 0), (yes, 2). Unseen: (no, 2) and (yes, 1).
    # Pooled over B, (no, 2) gets the counts of A=no: lo 2, mid 1, hi 2 -> (2.5, 1.5, 2.5) / 6.5;
    # (yes, 1) gets those of A=yes: lo 1, mid 3, hi 1 -> (1.5, 3.5, 1.5) / 6.5.
    term = bprog.learn(program("{pooled: [B]}"), columns()).terms[2]
    np.testing.assert_allclose(term.probs[0, 2], np.array([2.5, 1.5, 2.5]) / 6.5)
    np.testing.assert_allclose(term.probs[1, 1], np.array([1.5, 3.5, 1.5]) / 6.5)
    # Pooled over A, (no, 2) gets B=2's counts (mid 3, hi 1, all from A=yes) and (yes, 1) gets B=1's (hi 2)
    term = bprog.learn(program("{pooled: [A]}"), columns()).terms[2]
    np.testing.assert_allclose(term.probs[0, 2], np.array([0.5, 3.5, 1.5]) / 5.5)
    np.testing.assert_allclose(term.probs[1, 1], np.array([0.5, 0.5, 2.5]) / 3.5)
    assert "unseen pooled over A" in term.comment


def test_unseen_pooled_over_falls_back_to_all_samples():
    rows = [r for r in ROWS if r[0] == "no"]  # nothing for A=yes at any B
    term = bprog.learn(program("{pooled: [B]}"), columns(rows)).terms[2]
    everything = bprog.learn(program("pooled"), columns(rows)).terms[2]
    np.testing.assert_allclose(term.probs[1], everything.probs[1])
    np.testing.assert_allclose(term.probs[0, 2], np.array([2.5, 1.5, 2.5]) / 6.5)  # A=no, B=2 from A=no


@pytest.mark.parametrize("unseen, message", [
    ("{pooled: [C]}", r"unseen: pooled: 'C' is not a Right variable; valid: A, B"),
    ("{pooled: []}", r"unseen as a mapping is \{pooled: \[some Right variables\]\}"),
    ("{pool: [A]}", r"unseen as a mapping is \{pooled: \[some Right variables\]\}"),
])
def test_unseen_pooled_over_errors_are_located(unseen, message):
    with pytest.raises(bprog.SpecError, match=r"<string>:\d+: learn P\(C \| A B\): " + message):
        program(unseen)
