"""Whole-program budgets (issue 24): a spec's variables, its tables together and its expressions' work together
are counted before the work, the memory budget also governs building tables, every builtin's arguments and
every whole number an expression makes are bounded, and every limit has a maximum (docs/security.md, Budgets).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import bprog
from bprog.engine.budget import DEFAULT_MEMORY, MemoryBudgetError, show_bytes, table_bytes
from bprog.errors import LimitError
from bprog.forms.expr import POWER_BITS, ROUND_DIGITS, parse_expression
from bprog.limits import CELL_STEPS, DEFAULT_LIMITS, MAXIMA, NAMES, TABLE_ENTRIES, VECTORISED_SHARE, Limits

from conftest import ROOT, run_cli
from hostile_budget_corpus import build, chain_of_tables
from sandbox import MEMORY, run_batch

DOC = ROOT / "docs" / "security.md"


def refusal(capsys, *argv: str) -> str:
    status, out, err = run_cli(capsys, *argv)
    assert status == 2 and out == "" and err.count("\n") == 1, err
    return err.rstrip("\n")


def test_the_audit_specs_are_refused_in_one_located_line_within_1_gib_and_10_s(tmp_path):
    cases = build(tmp_path)
    runs = run_batch([(case.argv, case.stdin) for case in cases], tmp_path)
    for case, run in zip(cases, runs):
        assert (run.status, run.out, run.err.count("\n")) == (2, "", 1), (case.name, run.err)
        assert case.says in run.err and "Warning" not in run.err, (case.name, run.err)
        assert run.seconds < 10, (case.name, run.seconds)
    assert runs[0].peak_kb * 1024 < MEMORY  # the child's peak over every case (it runs under RLIMIT_AS = 1 GiB)


# -- program_entries: the tables together, and before them the variables' values -------------------------------
def test_the_tables_together_are_counted_at_the_term_that_passes_the_limit(write_spec, capsys):
    spec = write_spec(chain_of_tables(2, card=64))  # 64 + 2 x 64 x 64 = 8,256 entries
    assert run_cli(capsys, "check", "--no-cache", str(spec), "--max", "program_entries=8256")[0] == 0
    assert refusal(capsys, "check", "--no-cache", str(spec), "--max", "program_entries=8255") == (
        f"bprog: {spec}:5: decomposition[2]: P(V2 | V1): entries of the program's tables together (families and "
        "time steps unrolled): 8,256 is more than the limit program_entries = 8,255 (see docs/security.md; raise "
        "it with --max program_entries=N)")


def test_the_values_of_the_variables_are_counted_before_the_variables_are_made(write_spec, capsys):
    spec = write_spec(chain_of_tables(2, card=64))  # 3 variables of 64 values: 192 values; V2 passes 150
    assert refusal(capsys, "check", "--no-cache", str(spec), "--max", "program_entries=150") == (
        f"bprog: {spec}:4: variables: V2: values of the program's variables together (each heads a term whose table "
        "holds them): 192 is more than the limit program_entries = 150 (see docs/security.md; raise it with --max "
        "program_entries=N)")


def test_one_term_over_the_table_limit_is_refused_at_its_line_when_the_spec_is_read(write_spec, capsys):
    spec = write_spec("variables:\n  A: {range: [0, 4096]}\n  B: {like: A}\ndecomposition: [P(A), P(B | A)]\n"
                      "forms:\n  P(A): uniform\n  P(B | A): uniform\n")
    assert refusal(capsys, "check", "--no-cache", str(spec), "--max", "program_entries=64M") == (
        f"bprog: {spec}:4: decomposition[1]: the table of P(B | A) would hold {4097 ** 2:,} entries, more than the "
        f"{TABLE_ENTRIES:,} a term's table may hold (use fewer or smaller variables)")


# -- program_variables: families and time steps unrolled ------------------------------------------------------
FAMILY = "variables:\n  X: {labels: [a, b], count: 30}\ndecomposition: ['P(X[i]) for i in 0..29']\nforms:\n" \
         "  P(X[i]): uniform\n"
TIME = ("time:\n  steps: 10\n  variables:\n    X: [a, b]\n    Y: [c, d]\n  initial: ['P(X[t])', 'P(Y[t] | X[t])']\n"
        "  transition: ['P(X[t] | X[t-1])', 'P(Y[t] | X[t])']\nforms:\n  P(X[t]): uniform\n"
        "  P(X[t] | X[t-1]): uniform\n  P(Y[t] | X[t]): uniform\n")


@pytest.mark.parametrize("text, variables, line, what", [(FAMILY, 30, 2, "variables: X"),
                                                           (TIME, 20, 5, "time: variables: Y")])
def test_the_variables_of_families_and_time_steps_are_counted_before_they_are_made(write_spec, capsys, text,
                                                                                  variables, line, what):
    spec = write_spec(text)
    assert run_cli(capsys, "check", "--no-cache", str(spec), "--max", f"program_variables={variables}")[0] == 0
    assert refusal(capsys, "check", "--no-cache", str(spec), "--max", f"program_variables={variables - 1}") == (
        f"bprog: {spec}:{line}: {what}: variables of the program (families and time steps unrolled): {variables:,} "
        f"is more than the limit program_variables = {variables - 1:,} (see docs/security.md; raise it with --max "
        "program_variables=N)")


# -- expression_steps: every expression of the program together ------------------------------------------------
TWO_DETERMINISTIC = ("variables:\n  X: {range: [0, 9]}\n  Y: {range: [0, 9]}\n  A: [0, 1]\n  B: [0, 1]\n"
                     "  G: {range: [0, 3]}\ndecomposition: [P(X), P(Y), P(A | X Y), P(B | X Y), P(G | Y)]\nforms:\n"
                     "  P(X): uniform\n  P(Y): uniform\n  P(A | X Y): {deterministic: \"(X + Y) % 2\"}\n"
                     "  P(B | X Y): {deterministic: \"(X + Y) % 2\"}\n  P(G | Y): {gaussian: {mean: \"Y + 1\", sd: 1}}\n")


def test_operations_are_counted_by_hand():
    # BinOp, Call, its name, X, 2, UnaryOp, Y
    assert parse_expression("max(X, 2) * -Y").operations == 7
    assert parse_expression("(X + Y) % 2").operations == 5


def test_the_expressions_work_is_summed_over_the_program(write_spec, capsys):
    spec = write_spec(TWO_DETERMINISTIC)
    one = 100 * (5 + CELL_STEPS)  # 100 cells of X Y, 5 operations each, in Python
    vectorised = math.ceil(10 * 3 / VECTORISED_SHARE)  # "Y + 1" over 10 cells, by numpy
    assert run_cli(capsys, "check", "--no-cache", str(spec), "--max",
                   f"expression_steps={2 * one + vectorised}")[0] == 0
    assert refusal(capsys, "check", "--no-cache", str(spec), "--max",
                   f"expression_steps={2 * one + vectorised - 1}") == (
        f"bprog: {spec}:13: gaussian of P(G | Y) mean: steps of the program's expressions together (operations x "
        f"cells): {2 * one + vectorised:,} is more than the limit expression_steps = {2 * one + vectorised - 1:,} "
        "(see docs/security.md; raise it with --max expression_steps=N)")
    assert refusal(capsys, "check", "--no-cache", str(spec), "--max", f"expression_steps={2 * one - 1}").startswith(
        f"bprog: {spec}:12: deterministic P(B | X Y): steps of the program's expressions together (operations x "
        f"cells): {2 * one:,} is more than")  # the second term passes it: the first one's steps counted


# -- builtins and whole numbers ----------------------------------------------------------------------------------
ROUNDED = ("variables:\n  A: {range: [0, 3]}\n  B: {range: [-1, 3]}\n  G: {range: [0, 3]}\n"
           "decomposition: [P(A), P(B | A), P(G | A)]\nforms:\n  P(A): uniform\n  P(B | A): {deterministic: \"EXPR\"}\n"
           "  P(G | A): {gaussian: {mean: \"MEAN\", sd: 1}}\n")


def test_round_takes_its_digits_up_to_400_in_both_evaluations(write_spec, capsys):
    fine = write_spec(ROUNDED.replace("EXPR", f"round(A, -{ROUND_DIGITS}) + round(A * 1.0, {ROUND_DIGITS})")
                      .replace("MEAN", f"round(A, -{ROUND_DIGITS}) + A"))
    status, out, _ = run_cli(capsys, "ask", "--no-cache", "--json", str(fine), "P(B G | A=3)")
    assert status == 0, out
    rows = {(row["B"], row["G"]): row["p"] for row in json.loads(out)["rows"]}
    gauss = np.exp(-(np.arange(4) - 3.0) ** 2 / 2)  # G's mean round(3, -400) + 3 = 3, sd 1, over 0..3
    np.testing.assert_allclose([rows[3, g] for g in range(4)], gauss / gauss.sum(), rtol=1e-12)
    assert sum(p for (b, _), p in rows.items() if b != 3) == 0  # B = round(3, -400) + round(3.0, 400) = 3
    python = write_spec(ROUNDED.replace("EXPR", "round(A, -401)").replace("MEAN", "A"), "python.yaml")
    assert refusal(capsys, "check", "--no-cache", str(python)) == (
        f"bprog: {python}:8: deterministic P(B | A) at A=0: round(x, n) takes n from -400 to 400, got -401")
    numpy = write_spec(ROUNDED.replace("EXPR", "A").replace("MEAN", "round(A, 401)"), "numpy.yaml")
    assert refusal(capsys, "check", "--no-cache", str(numpy)) == (
        f"bprog: {numpy}:9: gaussian of P(G | A) mean 'round(A, 401)': round(x, n) takes n from -400 to 400, "
        "got 401 at A=0")


def balanced_product(count: int) -> str:
    return "9**300" if count == 1 else f"({balanced_product(count // 2)}*{balanced_product(count - count // 2)})"


@pytest.mark.parametrize("expression, message", [
    (balanced_product(110), " at A=0: the expression makes a whole number of 1,902 bits, more than 1024"),
    ("A + " + "9" * 400, ": a whole number in 'A + 9999999999999999999999999999999999999999999999999999..."
                         " has more than 1024 bits"),
    ("abs(-(2**1000) * 2**100)", " at A=0: the expression makes a whole number of 1,101 bits, more than 1024"),
])
def test_every_whole_number_an_expression_makes_is_bounded(write_spec, capsys, expression, message):
    spec = write_spec(ROUNDED.replace("EXPR", expression).replace("MEAN", "A"))
    assert refusal(capsys, "check", "--no-cache", str(spec)) == f"bprog: {spec}:8: deterministic P(B | A){message}"


def test_an_sd_whose_square_overflows_is_located_and_warns_nothing(write_spec, capsys):
    spec = write_spec("variables:\n  A: {range: [0, 3]}\n  B: {range: [0, 3]}\ndecomposition: [P(A), P(B | A)]\n"
                      "forms:\n  P(A): uniform\n  P(B | A): {gaussian: {mean: A, sd: {0: 1, 1: 1, 2: 1e200, 3: 1}}}\n")
    # (pytest turns any RuntimeWarning into an error: none is raised)
    assert refusal(capsys, "ask", "--no-cache", str(spec), "P(B)") == (
        f"bprog: {spec}:7: gaussian of P(B | A): sd 1e+200 is too large for floats (its square overflows) at A=2")


# -- the memory budget governs building ----------------------------------------------------------------------------
def test_a_question_whose_tables_do_not_fit_the_memory_together_is_refused_before_any_is_built(write_spec):
    spec = write_spec(chain_of_tables(2, card=512))  # 512 + 2 x 262,144 entries: 12.0 MiB at 24 bytes an entry
    program = bprog.load(spec, memory="8M", cache=False)
    with pytest.raises(MemoryBudgetError, match=re.escape(
            "3 term tables of 524,800 entries together (12 MiB to build them, with working copies) are over the "
            "memory budget of 8 MiB, for P(V0 | V2); ")):
        program.question(["V0"], ["V2"])
    with pytest.raises(MemoryBudgetError, match=r"^3 term tables of 524,800 entries .*, for 10 draws of the program; "):
        program.sample(10, np.random.default_rng(0))
    with pytest.raises(MemoryBudgetError, match=r"^3 term tables of 524,800 entries .*, for P\(V0 \| V2\) by lbp; "):
        program.ask("P(V0 | V2=5)", method="lbp")
    assert program.model.tables._encoded == {} and program.model.tables._positive == {}  # nothing was built
    # P(V0 | V1) reads 2 tables (6.0 MiB): answered, as the discretised gaussian says by hand
    answer = program.question(["V0"], ["V1"])(V1=5)
    v = np.arange(512.0)
    log_like = -(5 - v) ** 2 / 18 - np.logaddexp.reduce(-(v[None, :] - v[:, None]) ** 2 / 18, axis=1)
    np.testing.assert_allclose(answer.log_probs, log_like - np.logaddexp.reduce(log_like), rtol=1e-9, atol=1e-9)


# -- every limit has a maximum -------------------------------------------------------------------------------------
def test_every_limit_takes_its_maximum_and_refuses_one_more(capsys):
    assert Limits(**MAXIMA) == DEFAULT_LIMITS.changed(f"{name}={MAXIMA[name]}" for name in NAMES)
    assert set(MAXIMA) == set(NAMES)
    for name in NAMES:
        with pytest.raises(LimitError, match=rf"^--max {name}=\d+: [\d,]+ is more than the maximum of {name}, "):
            DEFAULT_LIMITS.changed([f"{name}={MAXIMA[name] + 1}"])
    with pytest.raises(LimitError, match=r"^limit int_digits: 4,001 is more than its maximum, 4,000"):
        Limits(int_digits=4001)
    with pytest.raises(LimitError, match=r"^limit spec_bytes: expected a positive whole number, got 0"):
        Limits(spec_bytes=0)


def test_the_budgets_section_says_what_the_code_counts():
    text = DOC.read_text()
    section = text[text.index("## Budgets"):]
    section = section[:section.index("\n## ", 1)]  # (the table of defaults and maxima: tests/test_hostile_docs.py)
    for name in ("program_variables", "program_entries", "expression_steps"):
        assert f"| `{name}` |" in section
    assert f"(operations + {CELL_STEPS}) x cells" in section and f"x cells / {VECTORISED_SHARE}" in section
    assert f"`round(x, n)` takes `n` from -{ROUND_DIGITS} to {ROUND_DIGITS}" in section
    assert f"at most {POWER_BITS:,} bits" in section and f"(`max(X, 2) * -Y` has 7)" in section
    assert f"(`--memory`, default {show_bytes(DEFAULT_MEMORY)})" in section.replace("\n", " ")
    assert f"at {table_bytes(1)} bytes an entry (8 for the entry, three working copies)" in section.replace("\n", " ")
