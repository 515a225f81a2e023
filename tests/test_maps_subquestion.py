"""The ``question`` form: a term that is a question to another program."""

from __future__ import annotations

import numpy as np
import pytest

import bprog
from bprog.forms.question import SubQuestion

# The other program: P(A) = .25 .75; P(B = hi | A) = .4 (no), .9 (yes); C is a deterministic copy of B.
OTHER = """\
program: other
variables:
  A: [no, yes]
  B: [lo, hi]
  C: [lo, hi]
decomposition: [P(A), P(B | A), P(C | B)]
forms:
  P(A): {table: [0.25, 0.75]}
  P(B | A): {table: {no: [0.6, 0.4], yes: [0.1, 0.9]}}
  P(C | B): {deterministic: {lo: lo, hi: hi}}
"""
P_B_HI = 0.25 * 0.4 + 0.75 * 0.9  # .775


def spec(forms: str, variables: str = "  X: [no, yes]\n  Y: [lo, hi]\n", decomposition: str = "[P(X), P(Y | X)]") -> str:
    return f"variables:\n{variables}decomposition: {decomposition}\nforms:\n{forms}"


@pytest.fixture
def other(write_spec):
    return write_spec(OTHER, "other.yaml")


def test_a_term_is_the_other_programs_answer_for_every_right_value(other, write_spec):
    path = write_spec(spec('  P(X): {question: {spec: other.yaml, ask: "P(A | B)", rename: {A: X, B: Y}}}\n'
                           '  P(Y | X): {question: {spec: other.yaml, ask: "P(B | A)", rename: {A: X, B: Y}}}\n',
                           decomposition="[P(X | Y), P(Y)]").replace("P(X):", "P(X | Y):").replace(
        "P(Y | X):", "P(Y):").replace('ask: "P(B | A)"', 'ask: "P(B)"'))
    prog = bprog.load(path)
    form = prog.term_for("X")
    assert isinstance(form, SubQuestion)
    # P(A = yes | B = hi) = .75 * .9 / .775
    assert prog.ask("P(X | Y=hi)")["yes"] == pytest.approx(0.75 * 0.9 / P_B_HI)
    assert prog.ask("P(Y)")["hi"] == pytest.approx(P_B_HI)
    # the product P(Y) P(X | Y) is the other program's P(A B) again
    assert prog.ask("P(X | Y=lo)")["no"] == pytest.approx(0.25 * 0.6 / (1 - P_B_HI))


def test_cases_pick_one_question_per_value(other, write_spec):
    forms = ("  P(K): uniform\n"
             "  P(U V | K):\n    question:\n      by: K\n      cases:\n"
             "        one: {spec: other.yaml, ask: \"P(B C)\", rename: {B: U, C: V}}\n"
             "        two: {spec: other.yaml, ask: \"P(B)\", rename: {B: U}}\n"
             "        three: uniform\n")
    variables = "  K: [one, two, three]\n  U: [lo, hi]\n  V: [lo, hi]\n"
    prog = bprog.load(write_spec(spec(forms, variables, "[P(K), P(U V | K)]")))
    # case one: C copies B, so P(U = hi, V = hi) = .775; case two: V uniform; case three: all uniform
    table = np.exp(prog.term_for("U").log_table)  # axes U, V, K
    assert table[1, 1, 0] == pytest.approx(P_B_HI) and table[1, 0, 0] == 0.0
    assert table[1, 1, 1] == pytest.approx(P_B_HI / 2) and table[0, 0, 1] == pytest.approx((1 - P_B_HI) / 2)
    assert np.allclose(table[..., 2], 0.25)
    # seeing U = hi, V = lo rules out case one: .775 / 2 against .25
    assert np.allclose(prog.ask("P(K | U=hi V=lo)").probs, np.array([0, P_B_HI / 2, 0.25]) / (P_B_HI / 2 + 0.25))


def test_impossible_known_values_are_uniform_or_refused(write_spec):
    write_spec(OTHER.replace("[0.25, 0.75]", "[0.0, 1.0]"), "sure.yaml")  # A is always yes
    text = spec('  P(X): uniform\n  P(Y | X): {question: {spec: sure.yaml, ask: "P(B | A)", rename: {A: X, B: Y}}}\n')
    prog = bprog.load(write_spec(text))
    assert np.allclose(prog.ask("P(Y | X=no)").probs, [0.5, 0.5])  # A = no has probability zero there
    assert prog.ask("P(Y | X=yes)")["hi"] == pytest.approx(0.9)
    refused = text.replace("rename: {A: X, B: Y}", "rename: {A: X, B: Y}, impossible: error")
    with pytest.raises(bprog.SpecError, match=r"spec.yaml:7: question P\(Y \| X\): ask: 'P\(B \| A\)': X=no has "
                                              r"probability zero in the other program"):
        bprog.load(write_spec(refused))


def test_saved_with_its_reference_and_loaded_again(other, write_spec, tmp_path):
    text = spec('  P(X): uniform\n  P(Y | X): {question: {spec: other.yaml, ask: "P(B | A)", rename: {A: X, B: Y}}}\n')
    prog = bprog.load(write_spec(text))
    saved = prog.to_spec()["forms"]["P(Y | X)"]["question"]
    assert saved == {"spec": str(other.resolve()), "ask": "P(B | A)", "rename": {"A": "X", "B": "Y"}}
    (tmp_path / "sub").mkdir()
    prog.save(tmp_path / "sub" / "copy.yaml")
    # the saved spec names other.yaml by its absolute path, outside its own folder: refused unless allowed
    with pytest.raises(bprog.SpecError, match=r"copy.yaml:\d+: spec: .*other.yaml is outside the spec's folder"):
        bprog.load(tmp_path / "sub" / "copy.yaml")
    again = bprog.load(tmp_path / "sub" / "copy.yaml", allow_paths=[tmp_path])
    assert np.array_equal(again.term_for("Y").log_table, prog.term_for("Y").log_table)


@pytest.mark.parametrize("form, line, message", [
    ('{question: {spec: other.yaml, ask: "P(B | A)"}}', 7,
     "ask: 'P(B | A)' asks for P(B | A) in this program's names, which is not the term P(Y | X)"),
    ('{question: {spec: other.yaml, ask: "P(B | Q)"}}', 7, "ask: 'P(B | Q)': unknown variable 'Q'"),
    ('{question: {spec: other.yaml, ask: "P(B | A=no)", rename: {A: X, B: Y}}}', 7,
     "a sub-question takes no evidence values (A=...)"),
    ('{question: {spec: nope.yaml, ask: "P(B | A)"}}', 7, "nope.yaml: no such file"),
    ('{question: {spec: other.yaml, ask: "P(B | A)", rename: {A: X, B: Y}}}', 7,
     "Y (low, high) does not have the values of B in 'other' (lo, hi)"),
    ('{question: {spec: other.yaml, ask: "P(B | A)", imposible: error}}', 7, "unknown key 'imposible'; valid: spec, ask"),
    ('{question: {spec: other.yaml}}', 7, "ask is required"),
    ('{question: {by: Z, cases: {}}}', 7, "by names the Right variable whose values pick the case; valid: X"),
])
def test_errors_are_located(other, write_spec, form, line, message):
    text = spec(f"  P(X): uniform\n  P(Y | X): {form}\n", variables="  X: [no, yes]\n  Y: [low, high]\n"
                if "does not have" in message else "  X: [no, yes]\n  Y: [lo, hi]\n")
    with pytest.raises(bprog.SpecError) as info:
        bprog.load(write_spec(text))
    assert message in str(info.value)
    assert info.value.line == line, str(info.value)


def test_specs_referring_back_to_themselves_are_refused(write_spec):
    write_spec(spec('  P(X): uniform\n  P(Y | X): {question: {spec: b.yaml, ask: "P(Y | X)"}}\n'), "a.yaml")
    path = write_spec(spec('  P(X): uniform\n  P(Y | X): {question: {spec: a.yaml, ask: "P(Y | X)"}}\n'), "b.yaml")
    with pytest.raises(bprog.SpecError, match="the specs refer back to themselves: b.yaml -> a.yaml -> b.yaml"):
        bprog.load(path)


def test_a_program_referred_to_twice_is_loaded_once(other, write_spec, monkeypatch):
    import bprog.maps.subquestion as sub

    calls = []
    real = sub._read_nested
    monkeypatch.setattr(sub, "_read_nested", lambda *a: calls.append(a[0]) or real(*a))
    text = spec('  P(X): {question: {spec: other.yaml, ask: "P(A)", rename: {A: X}}}\n'
                '  P(Y | X): {question: {spec: other.yaml, ask: "P(B | A)", rename: {A: X, B: Y}}}\n')
    bprog.load(write_spec(text))
    assert calls == [other.resolve()]
