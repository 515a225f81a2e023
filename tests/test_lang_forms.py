"""Form keys in spec language v2: read by name in the key's order (never transposed; issue 17), family keys
matched by their indices, the most specific key winning, and the constants reaching the form builders."""

from __future__ import annotations

import numpy as np
import pytest

import bprog
from bprog.engine.oracle import enumerate_answer
from bprog.forms import basic_registry, build_uniform
from bprog.spec import Assembly, read_spec

from conftest import run_cli

# A and B share their labels, so a table read in the wrong order would load without complaint: only the numbers
# tell. Keyed P(C | B A), the outer mapping is B's value and the inner one A's.
REORDERED = """variables:
  A: [x, y]
  B: [x, y]
  C: [x, y]
decomposition:
  - P(A)
  - P(B)
  - P(C | A B)
forms:
  P(A): {table: [0.6, 0.4]}
  P(B): {table: [0.3, 0.7]}
  P(C | B A):
    table:
      x: {x: [0.9, 0.1], y: [0.8, 0.2]}
      y: {x: [0.3, 0.7], y: [0.6, 0.4]}
"""
LEAF = {("x", "x"): 0.9, ("x", "y"): 0.8, ("y", "x"): 0.3, ("y", "y"): 0.6}  # (B, A) -> P(C=x | A, B)


@pytest.mark.parametrize("a,b", [("x", "y"), ("y", "x"), ("x", "x"), ("y", "y")])
def test_a_reordered_key_is_read_by_name_not_transposed(a, b):
    prog = bprog.read_spec(REORDERED, "r.yaml")
    assert prog.ask(f"P(C | A={a} B={b})")["x"] == pytest.approx(LEAF[(b, a)], abs=1e-12)


def test_a_reordered_key_answers_as_the_oracle_and_as_the_same_key_in_order():
    in_order = REORDERED.replace("P(C | B A):", "P(C | A B):").replace(
        "x: {x: [0.9, 0.1], y: [0.8, 0.2]}", "x: {x: [0.9, 0.1], y: [0.3, 0.7]}").replace(
        "y: {x: [0.3, 0.7], y: [0.6, 0.4]}", "y: {x: [0.8, 0.2], y: [0.6, 0.4]}")  # the same numbers, keyed A then B
    reordered, ordered = bprog.read_spec(REORDERED, "r.yaml"), bprog.read_spec(in_order, "o.yaml")
    for evidence in ({"C": "x"}, {"C": "y", "B": "x"}):
        want = enumerate_answer(ordered, ["A"], evidence)
        assert np.allclose(enumerate_answer(reordered, ["A"], evidence), want, atol=1e-12)
        assert np.allclose(reordered.question(["A"], list(evidence))(**evidence).probs, want, atol=1e-12)
    assert ordered.notes == ()


def test_check_says_it_read_a_key_in_its_own_order(write_spec, capsys):
    spec = write_spec(REORDERED)
    status, out, err = run_cli(capsys, "check", str(spec))
    assert (status, err) == (0, "")
    assert out.splitlines()[-1] == ("  forms: P(C | B A) (line 12) names the variables of P(C | A B) in another "
                                    "order: its parameters are read by name, in the key's order")


FAMILY = """variables:
  D: [x, y]
  E: [x, y]
  S: {labels: [x, y], count: 2}
decomposition:
  - P(D)
  - P(E)
  - P(S[i] | D E) for i in 0..1
forms:
  P(D): uniform
  P(E): uniform
  P(S[k] | E D):
    table:
      x: {x: [0.9, 0.1], y: [0.8, 0.2]}
      y: {x: [0.3, 0.7], y: [0.6, 0.4]}
"""


def test_a_reordered_family_key_is_read_by_name_for_every_member():
    # a family key used to be built in the decomposition's order: this table was read as keyed D then E
    prog = bprog.read_spec(FAMILY, "f.yaml")
    for i in (0, 1):
        assert prog.ask(f"P(S{i} | D=x E=y)")["x"] == pytest.approx(0.3, abs=1e-12)  # E=y, D=x
        assert prog.ask(f"P(S{i} | D=y E=x)")["x"] == pytest.approx(0.8, abs=1e-12)  # E=x, D=y
    assert len(prog.notes) == 1 and prog.notes[0].startswith("forms: P(S[k] | E D) (line 12) names the variables")


CHAIN = """constants: {T: 4}
variables:
  X: {labels: [a, b], count: T}
decomposition:
  - P(X[0])
  - P(X[i] | X[i-1]) for i in 1..T-1
forms:
  P(X[0]): {table: [0.5, 0.5]}
  P(X[j] | X[j-1]): {table: {a: [0.9, 0.1], b: [0.2, 0.8]}}
"""


def transition(prog, t):
    return np.exp(prog.term_for(f"X{t}").log_table)  # axes: X_t, X_t-1


def test_one_family_key_gives_every_member_its_form_and_a_more_specific_key_overrides_it():
    base = bprog.read_spec(CHAIN, "c.yaml")
    for t in (1, 2, 3):
        assert np.allclose(transition(base, t), [[0.9, 0.2], [0.1, 0.8]])
    ranged = CHAIN + "  P(X[i] | X[i-1]) for i in 2..3: {table: {a: [0.5, 0.5], b: [0.5, 0.5]}}\n"
    exact = ranged + "  P(X[3] | X[T-2]): {table: {a: [0.0, 1.0], b: [1.0, 0.0]}}\n"
    prog = bprog.read_spec(exact, "c.yaml")
    assert np.allclose(transition(prog, 1), [[0.9, 0.2], [0.1, 0.8]])  # the family key
    assert np.allclose(transition(prog, 2), 0.5)  # the for-clause key
    assert np.allclose(transition(prog, 3), [[0.0, 1.0], [1.0, 0.0]])  # the term itself


def test_family_keys_differ_by_their_index_arithmetic():
    twice = """constants: {N: 3}
variables:
  X: {labels: [a, b], count: 2*N}
decomposition:
  - P(X[2*i] | X[2*i+1]) for i in 0..N-1
  - P(X[2*i+1]) for i in 0..N-1
forms:
  P(X[2*k+1]): {table: [0.25, 0.75]}
  P(X[2*(k+1)-2] | X[k+k+1]): {table: {a: [1.0, 0.0], b: [0.0, 1.0]}}
"""
    prog = bprog.read_spec(twice, "t.yaml")
    assert [t.scope.text() for t in prog.terms] == ["P(X0 | X1)", "P(X2 | X3)", "P(X4 | X5)", "P(X1)", "P(X3)",
                                                     "P(X5)"]
    assert prog.ask("P(X4)")["b"] == pytest.approx(0.75, abs=1e-12)  # X4 copies X5
    with pytest.raises(bprog.SpecError, match="matches no family term"):
        bprog.read_spec(twice.replace("X[k+k+1]", "X[k+k-1]"), "t.yaml")


def test_form_builders_see_the_constants_and_the_members_index():
    seen: list[tuple[str, dict]] = []

    def recording(scope, params, ctx):
        seen.append((scope.text(), dict(ctx.constants)))
        return build_uniform(scope, None, ctx)

    registry = basic_registry()
    registry.register("recorded", recording)
    spec = CHAIN.replace("{table: {a: [0.9, 0.1], b: [0.2, 0.8]}}", "recorded").replace(
        "P(X[0]): {table: [0.5, 0.5]}", "P(X[0]): recorded")
    read_spec(spec, "c.yaml", assembly=Assembly(registry))
    assert seen == [("P(X0)", {"T": 4}), ("P(X1 | X0)", {"T": 4, "j": 1}), ("P(X2 | X1)", {"T": 4, "j": 2}),
                    ("P(X3 | X2)", {"T": 4, "j": 3})]


def test_constants_survive_saving_and_loading_again(tmp_path):
    prog = bprog.read_spec(CHAIN, "c.yaml")
    prog.save(tmp_path / "saved.yaml")
    again = bprog.load(tmp_path / "saved.yaml")
    assert dict(again.constants) == {"T": 4}
    assert np.allclose(again.ask("P(X[T-1] | X[0]=a)").probs, prog.ask("P(X3 | X0=a)").probs, atol=1e-12)


def test_a_label_with_brackets_given_as_a_value_is_read_literally():
    text = """variables:
  L: {labels: ["a[1]", b]}
  X: {labels: [u, v], count: 2}
decomposition: [P(L), 'P(X[i] | L) for i in 0..1']
forms:
  P(L): uniform
  P(X[i] | L): {table: {"a[1]": [0.9, 0.1], b: [0.5, 0.5]}}
questions:
  q: P(X[1] | L=a[1])
"""
    prog = bprog.read_spec(text, "l.yaml")
    assert prog.questions["q"] == "P(X1 | L=a[1])"
    assert prog.ask("P(X[0] | L = a[1])")["u"] == pytest.approx(0.9, abs=1e-12)
