"""Spec language v2: every new error (constants, index arithmetic, family keys, time templates) is one located
line naming the file, the line, what is wrong and the valid choices, a BprogError, never a traceback."""

from __future__ import annotations

import pytest

import bprog
from bprog.errors import LimitError

from conftest import run_cli

CHAIN = """constants: {T: 3}
variables:
  X: {labels: [a, b], count: T}
decomposition:
  - P(X[0])
  - P(X[i] | X[i-1]) for i in 1..T-1
forms:
  P(X[0]): {table: [0.5, 0.5]}
  P(X[i] | X[i-1]): {table: {a: [0.9, 0.1], b: [0.2, 0.8]}}
"""
SLICE = """constants: {T: 4}
time:
  steps: T
  variables:
    X: [a, b]
  initial:
    - P(X[t])
  transition:
    - P(X[t] | X[t-1])
forms:
  P(X[t]): {table: [0.5, 0.5]}
  P(X[t] | X[t-1]): {table: {a: [0.9, 0.1], b: [0.2, 0.8]}}
"""
ROW = "  - P(X[i] | X[i-1]) for i in 1..T-1"
KEY = "  P(X[i] | X[i-1]): {"

CASES = [  # name, spec, line, the message after "t.yaml:LINE: "
    ("constant not an integer", CHAIN.replace("{T: 3}", "{T: 2.5}"), 1,
     "constants: T: 2.5 is not an integer; write a whole number, a constant or an expression like T-1 "
     "(constants: none)"),
    ("constant a boolean", CHAIN.replace("{T: 3}", "{T: true}"), 1, "constants: T: True is not an integer"),
    ("constants not a mapping", CHAIN.replace("{T: 3}", "[T]"), 1,
     "constants: expected a mapping of names to integers, like {T: 50}"),
    ("constant badly named", CHAIN.replace("{T: 3}", "{T: 3, 'a b': 2}"), 1,
     "constants: 'a b' is not a valid name (letters, digits, _)"),
    ("constant of an unknown name", CHAIN.replace("{T: 3}", "{T: 3, N: U-1}"), 1,
     "constants: N: unknown name 'U' in 'U-1'; names it may use: T"),
    ("division in an index", CHAIN.replace("{T: 3}", "{T: 3, N: T/2}"), 1,
     "constants: N: cannot read '/2' in the index 'T/2' (an index is integers, constants and the family index "
     "with + - * and parentheses)"),
    ("count of an unknown constant", CHAIN.replace("count: T", "count: N"), 3,
     "variables: X: count: unknown name 'N' in 'N'; names it may use: T"),
    ("count computed as zero", CHAIN.replace("count: T", "count: T-3"), 3,
     "variables: X: count must be a positive integer, got 0"),
    ("range bound of an unknown constant", CHAIN.replace("{labels: [a, b], count: T}", "{range: [0, U], count: T}"),
     3, "variables: X: range: unknown name 'U' in 'U'; names it may use: T"),
    ("index below the family", CHAIN.replace("for i in 1..T-1", "for i in 0..T-1"), 6,
     "decomposition[1]: X[i-1] is X[-1] at i = 0, out of range: X has the indices 0..2"),
    ("index above the family", CHAIN.replace("for i in 1..T-1", "for i in 1..T"), 6,
     "decomposition[1]: X[i] is X[3] at i = 3, out of range: X has the indices 0..2"),
    ("index of no family", CHAIN.replace("P(X[0])\n", "P(X[0])\n  - P(Z[0])\n"), 6,
     "decomposition[1]: Z[0]: Z is not a family (no variable Z0); families: X"),
    ("empty for range", CHAIN.replace("for i in 1..T-1", "for i in 2..1"), 6,
     "decomposition[1]: empty index range 2..1 in 'P(X[i] | X[i-1]) for i in 2..1'"),
    ("for index named like a constant", CHAIN.replace("{T: 3}", "{T: 3, i: 1}"), 6,
     "decomposition[1]: the index 'i' is also the name of a constant; choose another"),
    ("for index unused", CHAIN.replace("for i in 1..T-1", "for k in 1..T-1"), 6,
     "decomposition[1]: the index 'k' is not used in a [...] of 'P(X[i] | X[i-1]) for k in 1..T-1'"),
    ("family term without its for", CHAIN.replace(ROW, "  - P(X[i] | X[i-1])"), 6,
     "decomposition[1]: indexed names need a 'for i in a..b' clause: 'P(X[i] | X[i-1])'"),
    ("a fraction in an index", CHAIN.replace("X[i-1]) for", "X[i-1.5]) for"), 6,
     "decomposition[1]: cannot read '.5' in the index 'i-1.5'"),
    ("an unclosed parenthesis", CHAIN.replace("X[i-1]) for", "X[(i-1]) for"), 6,
     "decomposition[1]: the index '(i-1' ends too early"),
    ("an empty index", CHAIN.replace("X[i-1]) for", "X[]) for"), 6,
     "decomposition[1]: an empty index []; write an integer, a constant or an expression like i-1"),
    ("a family key of no family term", CHAIN.replace(KEY, "  P(X[i] | X[i+1]): {"), 9,
     "forms: P(X[i] | X[i+1]): matches no family term of the decomposition (same names, same indices)"),
    ("a family key with two indices", CHAIN.replace(KEY, "  P(X[i] | X[k-1]): {"), 9,
     "forms: P(X[i] | X[k-1]): a family key has one index, 'P(X[i] | X[k-1])' uses i, k (constants: T)"),
    ("a key out of range", CHAIN.replace("  P(X[0]): {", "  P(X[3]): {"), 8,
     "forms: P(X[3]): X[3] is out of range: X has the indices 0..2"),
    ("two family keys for one term", CHAIN + "  P(X[k] | X[k-1]): uniform\n", 10,
     "forms: P(X1 | X0) has two forms: 'P(X[i] | X[i-1])' (line 9) and 'P(X[k] | X[k-1])'"),
    ("a question out of range", CHAIN + "questions:\n  q: P(X[T] | X[0])\n", 11,
     "questions: q: X[T] is X[3], out of range: X has the indices 0..2"),
    ("a range given a value", CHAIN + "questions:\n  q: P(X[2] | X[0..1]=a)\n", 11,
     "questions: q: X[0..1]: a range of names cannot take a value; give each one its own (Y0=a Y1=b)"),
    ("an empty range of names", CHAIN + "questions:\n  q: P(X[2] | X[1..0])\n", 11,
     "questions: q: X[1..0] is the empty range X[1..0]"),
    ("time not a mapping", "time: 3\nforms: {}\n", 1,
     "time: expected a mapping with the keys steps, variables, initial, transition"),
    ("time: an unknown key", SLICE.replace("  steps: T", "  steps: T\n  slices: 2"), 4,
     "time: unknown key 'slices'; valid: steps, variables, initial, transition"),
    ("time: no initial terms", SLICE.replace("  initial:\n    - P(X[t])\n", ""), 3,
     "time: missing key 'initial' (a time section has steps, variables, initial, transition)"),
    ("time: steps not an integer", SLICE.replace("steps: T", "steps: 2.5"), 3,
     "time: steps: 2.5 is not an integer; write a whole number, a constant or an expression like T-1 "
     "(constants: T)"),
    ("time: no steps", SLICE.replace("steps: T", "steps: T-4"), 3, "time: steps must be a positive integer, got 0"),
    ("time: a variable with a count", SLICE.replace("X: [a, b]", "X: {labels: [a, b], count: 3}"), 5,
     "time: variables: X: a time variable has one value a step: its count is time: steps"),
    ("time: a term with a for-clause", SLICE.replace("- P(X[t] | X[t-1])", "- P(X[t] | X[t-1]) for t in 1..3"), 9,
     "time: transition[0]: a time term has no for-clause (t runs over the steps): "
     "'P(X[t] | X[t-1]) for t in 1..3'"),
    ("time: a transition without t", SLICE.replace("- P(X[t] | X[t-1])", "- P(Z)").replace("X: [a, b]",
                                                                                          "X: [a, b]\n    Z: [c, d]"),
     10, "time: transition[0]: a transition term is repeated at every step: it must use t (as in X[t] and X[t-1]): "
         "'P(Z)'"),
    ("time: a step before the first", SLICE.replace("- P(X[t] | X[t-1])", "- P(X[t] | X[t-2])"), 9,
     "time: transition[0]: X[t-2] is X[-1] at t = 1, out of range: X has the indices 0..3"),
    ("time: an initial term looking back", SLICE.replace("- P(X[t])\n", "- P(X[t] | X[t-1])\n"), 7,
     "time: initial[0]: X[t-1] is X[-1] at t = 0, out of range: X has the indices 0..3"),
    ("time: a constant named t", SLICE.replace("{T: 4}", "{T: 4, t: 1}"), 1,
     "constants: 't' is the step of time terms; give the constant another name"),
    ("time: a variable defined twice", SLICE.replace("forms:", "variables:\n  X0: [a]\nforms:"), 5,
     "time: variables: X0 is defined twice"),
]


@pytest.mark.parametrize("name,text,line,message", CASES, ids=[c[0] for c in CASES])
def test_a_new_spec_error_is_located(name, text, line, message):
    with pytest.raises(bprog.SpecError) as info:
        bprog.read_spec(text, "t.yaml")
    assert str(info.value).startswith(f"t.yaml:{line}: {message}"), str(info.value)


def test_an_index_nested_past_the_limit_is_refused_before_it_is_read():
    deep = CHAIN.replace("X[i-1]) for", "X[" + "(" * 50 + "i-1" + ")" * 50 + "]) for")
    with pytest.raises(LimitError, match=r"^t.yaml:6: decomposition\[1\]: nesting of the index .*: 41 is more than "
                                         r"the limit expression_depth = 40"):
        bprog.read_spec(deep, "t.yaml")
    assert len(bprog.read_spec(deep, "t.yaml", limits=bprog.Limits(expression_depth=60)).terms) == 3


def test_constants_growing_past_int_digits_are_refused():
    text = CHAIN.replace("{T: 3}", "{T: 3, A: 100000000000000 * 100000000000000, B: A*A}")
    with pytest.raises(LimitError, match=r"^t.yaml:1: constants: B: digits of the value of the index 'A\*A': more "
                                         r"than the limit int_digits = 30"):
        bprog.read_spec(text, "t.yaml")


def test_the_cli_prints_one_line_and_exits_2(write_spec, capsys):
    spec = write_spec(CHAIN.replace("for i in 1..T-1", "for i in 0..T-1"))
    status, out, err = run_cli(capsys, "check", str(spec))
    assert (status, out) == (2, "")
    assert err == f"bprog: {spec}:6: decomposition[1]: X[i-1] is X[-1] at i = 0, out of range: X has the indices 0..2\n"


def test_an_ad_hoc_question_out_of_range_is_a_question_error():
    prog = bprog.read_spec(CHAIN, "t.yaml")
    with pytest.raises(bprog.QuestionError, match=r"^X\[T\] is X\[3\], out of range: X has the indices 0..2$"):
        prog.ask("P(X[T] | X[0]=a)")
    assert prog.ask("P(X[T-1] | X[0]=a)").probs == pytest.approx([0.9 * 0.9 + 0.1 * 0.2, 0.9 * 0.1 + 0.1 * 0.8])
