"""Every spec error is reported at load time as FILE:LINE: what is wrong."""

from __future__ import annotations

import pytest

import bprog

BASE = """variables:
  A: [no, yes]
  B: [lo, hi]
decomposition:
  - P(A)
  - P(B | A)
forms:
  P(A): {table: [0.3, 0.7]}
  P(B | A): {table: {no: [0.5, 0.5], yes: [0.1, 0.9]}}
"""

CASES = [
    ("unknown top-level key", BASE + "extra: 1\n", 10,
     "unknown top-level key 'extra'; valid: program, variables, decomposition, forms, questions"),
    ("unknown variable", BASE.replace("- P(B | A)", "- P(B | C)"), 6,
     "decomposition[1]: unknown variable 'C'; known: A, B"),
    ("unknown form kind", BASE.replace("{table: [0.3, 0.7]}", "{tabel: [0.3, 0.7]}"), 8,
     "unknown form kind 'tabel' for P(A); valid: " + ", ".join(bprog.default_registry().kinds())),
    ("left twice", BASE.replace("- P(B | A)", "- P(B | A)\n  - P(A | B)"), 7,
     "decomposition[2]: A is on a left side twice (first at line 5)"),
    ("never on the left", BASE.replace("  - P(B | A)\n", ""), 4,
     "no term has B on its left side"),
    ("cycle", BASE.replace("- P(A)", "- P(A | B)").replace(
        "P(A): {table: [0.3, 0.7]}", "P(A | B): {table: {lo: [0.3, 0.7], hi: [0.5, 0.5]}}"), 6,
     "the terms form a cycle: A -> B -> A"),
    ("table of the wrong shape", BASE.replace("[0.3, 0.7]", "[0.3, 0.3, 0.4]"), 8,
     "expected a list of 2 probabilities for A (no, yes), got 3 entries"),
    ("table not summing to 1", BASE.replace("[0.3, 0.7]", "[0.3, 0.6]"), 8,
     "probabilities sum to 0.9, not 1 (within 1e-06)"),
    ("zero sd", "variables:\n  X: {range: [0, 3]}\ndecomposition:\n  - P(X)\nforms:\n"
     "  P(X): {gaussian: {mean: 1, sd: 0}}\n", 6, "sd must be positive, got 0"),
    ("negative sd", "variables:\n  X: {range: [0, 3]}\ndecomposition:\n  - P(X)\nforms:\n"
     "  P(X):\n    gaussian:\n      mean: 1\n      sd: -2\n", 9, "sd must be positive, got -2"),
    ("value outside its domain", BASE.replace("yes: [0.1, 0.9]}", "maybe: [0.1, 0.9]}"), 9,
     "'maybe' is not a value of A; valid: no, yes"),
    ("question value outside its domain", BASE + "questions:\n  q: P(A | B=medium)\n", 11,
     "questions: q: 'medium' is not a value of B; valid: lo, hi"),
    ("malformed question", BASE + "questions:\n  q: P(A | B\n", 11,
     "questions: q: expected the form P(Search | Known)"),
    ("duplicate YAML key", BASE.replace("  B: [lo, hi]", "  B: [lo, hi]\n  A: [x, y]"), 4,
     "duplicate key 'A' (first at line 2)"),
    ("YAML syntax error", BASE.replace("  - P(A)", "  - P(A)\n   bad: [1"), 6, "YAML syntax error"),
    ("missing form", BASE.replace("  P(A): {table: [0.3, 0.7]}\n", ""), 7, "forms: no form for P(A)"),
    ("form for no term", BASE + "  P(A | B): uniform\n", 10, "P(A | B) is not a term of the decomposition"),
    ("unknown variable key", BASE.replace("B: [lo, hi]", "B: {labels: [lo, hi], circle: true}"), 3,
     "unknown key 'circle'; valid: range, values, labels, like, circular, count"),
    ("like an undefined variable", BASE.replace("B: [lo, hi]", "B: {like: Z}"), 3, "unknown variable 'Z'"),
    ("gaussian on labels", BASE.replace("{table: [0.3, 0.7]}", "{gaussian: {mean: 0, sd: 1}}"), 8,
     "gaussian needs numeric Left variables; A has labels"),
    ("covariance not positive definite",
     "variables:\n  X: {range: [0, 3]}\n  Y: {like: X}\ndecomposition:\n  - P(X Y)\nforms:\n"
     "  P(X Y): {gaussian: {mean: [1, 1], cov: [[1, 2], [2, 1]]}}\n", 7, "cov must be positive definite"),
    ("expression outside the whitelist",
     "variables:\n  X: {range: [0, 3]}\n  Y: {like: X}\ndecomposition:\n  - P(X)\n  - P(Y | X)\nforms:\n"
     "  P(X): uniform\n  P(Y | X): {deterministic: \"__import__('os')\"}\n", 9, "only min, max, abs, round, exp and log may be called"),
    ("expression outside the domain",
     "variables:\n  X: {range: [0, 3]}\n  Y: {like: X}\ndecomposition:\n  - P(X)\n  - P(Y | X)\nforms:\n"
     "  P(X): uniform\n  P(Y | X): {deterministic: \"X + 1\"}\n", 9, "at X=3: 4 is not a value of Y"),
    ("a YAML 1.1 boolean label", "variables:\n  A: [no, yes, true]\ndecomposition:\n  - P(A)\nforms:\n"
     "  P(A): uniform\n", 2, "label True must be a plain word (write it in quotes)"),
]


@pytest.mark.parametrize("name,text,line,message", CASES, ids=[c[0] for c in CASES])
def test_spec_error_is_located(name, text, line, message):
    with pytest.raises(bprog.SpecError) as info:
        bprog.read_spec(text, "t.yaml")
    assert info.value.line == line, str(info.value)
    assert message in str(info.value)
    assert str(info.value).startswith(f"t.yaml:{line}: ")


def test_registry_lists_the_builtin_kinds():
    assert {"deterministic", "gaussian", "table", "uniform"} <= set(bprog.default_registry().kinds())


def test_yaml_1_2_core_schema():
    prog = bprog.read_spec(
        "variables:\n  A: [no, yes]\n  B: [on, off, 5_12]\n  X: {values: [1e-6, 5E-5]}\n"
        "decomposition:\n  - P(A)\n  - P(B)\n  - P(X)\nforms:\n  P(A): uniform\n  P(B): uniform\n  P(X): uniform\n"
    )
    assert prog.variables["A"].values == ("no", "yes")
    assert prog.variables["B"].values == ("on", "off", "5_12")
    assert prog.variables["X"].values == (1e-6, 5e-5)
    assert prog.ask("P(B)")["5_12"] == pytest.approx(1 / 3)
    with pytest.raises(bprog.EvidenceError, match="'512' is not a value of B"):
        prog.ask("P(A | B=512)")


def test_load_missing_file(tmp_path):
    with pytest.raises(bprog.SpecError, match="no such file"):
        bprog.load(tmp_path / "nope.yaml")


@pytest.mark.parametrize("question,message", [
    ("P(Rain | Wet=wet", "expected the form P(Search | Known)"),
    ("P(Rainn | Wet=wet)", "unknown variable 'Rainn' (did you mean Rain?)"),
    ("P(Rain | Wet=soaked)", "'soaked' is not a value of Wet; valid: dry, wet"),
    ("P(Rain | Rain=yes)", "Rain appears twice"),
    ("P(Rain | Wet=wet | Cloudy)", "more than one '|'"),
])
def test_bad_questions(question, message):
    prog = bprog.load("specs/examples/sprinkler.yaml")
    with pytest.raises(bprog.BprogError) as info:
        prog.ask(question)
    assert message in str(info.value)


def test_bad_evidence_in_compiled_questions():
    prog = bprog.load("specs/examples/sprinkler.yaml")
    q = prog.question(["Rain"], ["Wet"])
    with pytest.raises(bprog.EvidenceError, match="missing evidence for Wet"):
        q()
    with pytest.raises(bprog.EvidenceError, match="Cloudy not known"):
        q(Wet="wet", Cloudy="yes")
    with pytest.raises(bprog.EvidenceError, match="'damp' is not a value of Wet"):
        q.batch({"Wet": ["wet", "damp"]})
