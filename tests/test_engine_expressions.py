"""Parameter expressions: one language evaluated over cells as it is on one configuration, the names it may
use (Right variables, the context's constants), and one located error per kind of bad expression or value."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import bprog
from bprog.forms import BuildContext, Scope, basic_registry
from bprog.forms.expr import CellError, ExpressionError, parse_expression
from bprog.limits import Limits
from bprog.variables import Variable

from conftest import run_cli

X_VALUES, Y_VALUES, L_VALUES = (-3, -1, 0, 2, 5), (0.5, 2.0), ("a", "bb")
SAME_BOTH_WAYS = [
    "X + Y*2 - 1", "X // Y", "X % Y", "X / Y", "X ** 2", "Y ** X", "(-X) ** 3", "abs(X) - 1", "min(X, Y, 1)",
    "max(X, -Y)", "round(X / Y)", "round(X / 3, 2)", "exp(X / 3)", "log(Y)", "1/X if X != 0 else 0",
    "X > 0 and 1/X", "X < 0 or 5", "not X", "-X if X < Y < 2 else +X", "(X == 2) + (Y >= 2)",
    "1 if L == 'a' else 2", "X * (L != 'bb')", "log(X) if X > 0 else -1", "X and Y or 7", "2 * 3 - 4 ** 0.5",
]


def grid_env():
    cells = list(itertools.product(X_VALUES, Y_VALUES, L_VALUES))
    env = {"X": np.array([c[0] for c in cells], float), "Y": np.array([c[1] for c in cells]),
           "L": np.array([c[2] for c in cells])}
    return cells, env


@pytest.mark.parametrize("text", SAME_BOTH_WAYS)
def test_over_cells_gives_what_each_configuration_gives(text):
    cells, env = grid_env()
    expression = parse_expression(text)
    want = [float(expression({"X": x, "Y": y, "L": label})) for x, y, label in cells]
    np.testing.assert_allclose(expression.over_cells(env, len(cells)), want, rtol=1e-15, atol=0)


def test_a_branch_is_evaluated_only_at_the_cells_that_take_it():
    expression = parse_expression("log(X) if X > 0 else (1/X if X < 0 else 9)")
    values = expression.over_cells({"X": np.array([-2.0, 0.0, np.e])}, 3)
    np.testing.assert_allclose(values, [-0.5, 9.0, 1.0])
    with pytest.raises(CellError) as info:
        parse_expression("log(X) if X >= 0 else 0").over_cells({"X": np.array([-2.0, 0.0, 1.0])}, 3)
    assert (info.value.cell, info.value.problem) == (1, "log(0) is not defined (log needs a number > 0)")


def test_a_whole_power_is_measured_before_it_is_computed():
    assert parse_expression("2 ** 1000 % 7")({}) == pow(2, 1000, 7)
    with pytest.raises(ExpressionError, match="about 10,000 bits, more than 1024"):
        parse_expression("2 ** 10000")({})
    with pytest.raises(ExpressionError, match=r"about [0-9,]{30,} bits, more than 1024"):
        parse_expression("(2 ** 1000) ** (2 ** 100)")({})
    with pytest.raises(ExpressionError, match=r"\(-8\) \*\* 0.5 is not a real number"):
        parse_expression("(-8) ** 0.5")({})


# -- the names an expression may use ------------------------------------------------------------------------
POS, K = Variable("Pos", tuple(range(5))), Variable("S", tuple(range(20)))


def test_a_parameter_may_use_the_named_integers_of_its_context():
    ctx = BuildContext("family.yaml", 3).with_constants({"k": 3, "unused": 9})
    form = basic_registry().build("gaussian", Scope((K,), (POS,)), {"mean": "Pos + 2*k", "sd": "1 + k/10"}, ctx)
    np.testing.assert_array_equal(form.mean[:, 0], np.arange(5) + 6)
    np.testing.assert_allclose(np.sqrt(form.cov[:, 0, 0]), 1.3)
    assert form.to_spec() == {"gaussian": {"mean": "Pos + 2 * 3", "sd": "1 + 3 / 10"}}  # reads the same without k
    table = basic_registry().build("table", Scope((Variable("Z", ("no", "yes")),), (POS,)), {"p": "Pos / (k + 1)"}, ctx)
    np.testing.assert_allclose(table.probs[:, 1], np.arange(5) / 4)
    determined = basic_registry().build("deterministic", Scope((K,), (POS,)), "Pos + k", ctx)
    np.testing.assert_array_equal(determined.index, np.arange(5) + 3)
    assert determined.to_spec() == {"deterministic": "Pos + 3"}
    assert table.to_spec() == {"table": {"p": "Pos / (3 + 1)"}}
    again = basic_registry().build("gaussian", form.scope, form.to_spec()["gaussian"], BuildContext())
    np.testing.assert_array_equal(again.log_table, form.log_table)


def test_a_name_that_is_neither_a_right_variable_nor_a_constant_lists_the_valid_names():
    ctx = BuildContext("family.yaml", 3).with_constants({"k": 3})
    with pytest.raises(bprog.SpecError) as info:
        basic_registry().build("gaussian", Scope((K,), (POS,)), {"mean": "Pos + 2*i", "sd": 1}, ctx)
    assert str(info.value) == ("family.yaml:3: gaussian of P(S | Pos) mean: unknown name 'i' in 'Pos + 2*i'; "
                               "valid names: Pos, k")


def test_a_name_both_a_right_variable_and_a_constant_is_refused():
    ctx = BuildContext("family.yaml", 3).with_constants({"Pos": 1})
    with pytest.raises(bprog.SpecError) as info:
        basic_registry().build("gaussian", Scope((K,), (POS,)), {"mean": "Pos", "sd": 1}, ctx)
    assert str(info.value) == ("family.yaml:3: gaussian of P(S | Pos) mean: 'Pos' in 'Pos' is both a Right variable "
                               "of P(S | Pos) and a constant; rename one of them")


# -- one located error per kind -------------------------------------------------------------------------------
BASE = """variables:
  Pos: {range: [0, 4]}
  L: [a, b]
  Y: {range: [0, 9]}
  Z: [no, yes]
  W: [lo, mid, hi]
  Q: {range: [0, 3]}
  R: {range: [0, 3]}
decomposition: [P(Pos), P(L), P(Y | Pos L), P(Z | Pos L), P(W | Pos L), P(Q R | Pos)]
forms:
  P(Pos): uniform
  P(L): uniform
  P(Y | Pos L): {gaussian: {mean: "Pos", sd: 1}}
  P(Z | Pos L): {table: {p: "Pos/4"}}
  P(W | Pos L): {table: {p: {lo: 0.2, mid: 0.3, hi: 0.5}}}
  P(Q R | Pos): {gaussian: {mean: ["Pos", 1], sd: [1, 1]}}
"""
Y_FORM, Z_FORM = '{gaussian: {mean: "Pos", sd: 1}}', '{table: {p: "Pos/4"}}'
W_FORM, QR_FORM = "{table: {p: {lo: 0.2, mid: 0.3, hi: 0.5}}}", '{gaussian: {mean: ["Pos", 1], sd: [1, 1]}}'
GY, GQ = "gaussian of P(Y | Pos L)", "gaussian of P(Q R | Pos)"
TZ, TW = "table of P(Z | Pos L)", "table of P(W | Pos L)"

ERRORS = [  # (what is wrong, the form replaced, its replacement, the line, the message)
    ("unknown name", Y_FORM, '{gaussian: {mean: "Pos + Lx", sd: 1}}', 13,
     f"{GY} mean: unknown name 'Lx' in 'Pos + Lx'; valid names: L, Pos"),
    ("outside the whitelist", Y_FORM, '{gaussian: {mean: "Pos.real", sd: 1}}', 13,
     f"{GY} mean: Attribute is not allowed in expression 'Pos.real'"),
    ("a call outside the whitelist", Y_FORM, '{gaussian: {mean: "sqrt(Pos)", sd: 1}}', 13,
     f"{GY} mean: only min, max, abs, round, exp and log may be called in 'sqrt(Pos)'"),
    ("arguments", Y_FORM, '{gaussian: {mean: "exp(Pos, 2)", sd: 1}}', 13,
     f"{GY} mean: exp takes 1 argument, not 2, in 'exp(Pos, 2)'"),
    ("an infinite constant", Y_FORM, '{gaussian: {mean: "1e400 * Pos", sd: 1}}', 13,
     f"{GY} mean: a number in '1e400 * Pos' is too large (it reads as inf)"),
    ("division by zero", Y_FORM, '{gaussian: {mean: "1/Pos", sd: 1}}', 13,
     f"{GY} mean '1/Pos': division by zero at Pos=0 L=a"),
    ("log of a number <= 0", Y_FORM, '{gaussian: {mean: 1, sd: "log(Pos)"}}', 13,
     f"{GY} sd 'log(Pos)': log(0) is not defined (log needs a number > 0) at Pos=0 L=a"),
    ("an infinite result", Y_FORM, '{gaussian: {mean: "exp(300*Pos)", sd: 1}}', 13,
     f"{GY} mean 'exp(300*Pos)': exp(900) is inf, not a finite number at Pos=3 L=a"),
    ("a NaN result", Y_FORM, '{gaussian: {mean: "(Pos - 2) ** 0.5", sd: 1}}', 13,
     f"{GY} mean '(Pos - 2) ** 0.5': (-2) ** 0.5 is nan, not a finite number at Pos=0 L=a"),
    ("a label used as a number", Y_FORM, '{gaussian: {mean: "L + 1", sd: 1}}', 13,
     f"{GY} mean 'L + 1': + needs numbers, got the label 'a' at Pos=0 L=a"),
    ("a label ordered with a number", Y_FORM, '{gaussian: {mean: "1 if L < 2 else 0", sd: 1}}', 13,
     f"{GY} mean '1 if L < 2 else 0': a label cannot be ordered with a number at Pos=0 L=a"),
    ("a label as the result", Y_FORM, "{gaussian: {mean: \"'x' if L == 'b' else 'y'\", sd: 1}}", 13,
     f"{GY} mean \"'x' if L == 'b' else 'y'\": the result needs numbers, got the label 'y' at Pos=0 L=a"),
    ("branches of two kinds", Y_FORM, "{gaussian: {mean: \"Pos if L == 'a' else 'x'\", sd: 1}}", 13,
     f"{GY} mean \"Pos if L == 'a' else 'x'\": the branches of an expression give a label at some cells and a "
     "number at others at Pos=0 L=a"),
    ("an sd <= 0", Y_FORM, '{gaussian: {mean: "Pos", sd: "2 - Pos"}}', 13,
     f"{GY}: sd must be positive, got 0 at Pos=2 L=a"),
    ("an sd too small for floats", Y_FORM, '{gaussian: {mean: "Pos", sd: "1e-170 if Pos == 1 else 1"}}', 13,
     f"{GY}: sd is too small for floats: ((x - mean) / sd)^2 overflows at 8 from the mean (make sd larger, or bring "
     "the mean nearer the domain) at Pos=1 L=a"),
    ("a vector of the wrong length", QR_FORM, '{gaussian: {mean: ["Pos"], sd: [1, 1]}}', 16,
     f"{GQ} mean: expected a list of 2 numbers or expressions, got 1 entries"),
    ("a covariance not symmetric", QR_FORM, '{gaussian: {mean: [0, 0], cov: [[1, "Pos/10"], [0, 1]]}}', 16,
     f"{GQ}: cov must be symmetric at Pos=1"),
    ("a covariance not positive definite", QR_FORM,
     '{gaussian: {mean: [0, 0], cov: [[1, "Pos/2"], ["Pos/2", 1]]}}', 16,
     f"{GQ}: cov must be positive definite (smallest eigenvalue 0) at Pos=2"),
    ("p outside [0, 1]", Z_FORM, '{table: {p: "Pos/2"}}', 14, f"{TZ}: p is 1.5 (must be in [0, 1]) at Pos=3 L=a"),
    ("one p for a Left of three values", W_FORM, "{table: {p: 0.5}}", 15,
     f"{TW}: p: one expression gives P(W=hi) only when W has two values; it has 3 (lo, mid, hi): give one per "
     "value, p: {lo: ..., mid: ..., hi: ...}, or one expression that names W and gives the probability of each of its "
     "values"),
    ("p for a value that is not one", W_FORM, "{table: {p: {low: 0.2, mid: 0.3, hi: 0.5}}}", 15,
     f"{TW} p: 'low' is not a value of W; valid: lo, mid, hi"),
    ("p missing a value", W_FORM, "{table: {p: {lo: 0.5, mid: 0.5}}}", 15, f"{TW} p: missing values of W: hi"),
    ("a negative p", W_FORM, "{table: {p: {lo: \"0.2 - 0.4*(L == 'b')\", mid: 0.3, hi: \"0.5 + 0.4*(L == 'b')\"}}}",
     15, f"{TW}: p of lo is -0.2 (must be >= 0) at Pos=0 L=b"),
    ("p not summing to 1", W_FORM, '{table: {p: {lo: 0.2, mid: "0.3 + Pos/100", hi: 0.5}}}', 15,
     f"{TW}: p sums to 1.01, not 1 (within 1e-06) at Pos=1 L=a"),
    ("p for two Left variables", QR_FORM, "{table: {p: 0.5}}", 16,
     "table of P(Q R | Pos): p: needs one Left variable, P(Q R | Pos) has 2; write the probabilities out instead"),
    ("a whole power too large", Y_FORM, '{deterministic: "2 ** (Pos * 2000) % 7"}', 13,
     "deterministic P(Y | Pos L) at Pos=1 L=a: ** would make a whole number of about 2,000 bits, more than 1024"),
]


def test_the_base_spec_of_the_error_cases_loads():
    program = bprog.read_spec(BASE, "t.yaml")
    np.testing.assert_allclose(program.term_for("Z").probs[:, 0, 1], np.arange(5) / 4)


@pytest.mark.parametrize("what, old, new, line, message", ERRORS, ids=[e[0] for e in ERRORS])
def test_a_bad_expression_or_value_is_one_located_error(what, old, new, line, message):
    assert old in BASE
    with pytest.raises(bprog.SpecError) as info:
        bprog.read_spec(BASE.replace(old, new), "t.yaml")
    assert str(info.value) == f"t.yaml:{line}: {message}"


def test_a_parameter_expression_over_too_many_cells_is_refused_before_it_runs():
    with pytest.raises(bprog.LimitError) as info:
        bprog.read_spec(BASE, "t.yaml", limits=Limits(expression_cells=9))
    assert str(info.value) == ("t.yaml:13: gaussian of P(Y | Pos L) mean: configurations of Pos L to evaluate the "
                               "expression at: 10 is more than the limit expression_cells = 9 (see docs/security.md; "
                               "raise it with --max expression_cells=N)")


def test_the_cli_reports_a_bad_expression_in_one_line(write_spec, capsys):
    spec = write_spec(BASE.replace(Y_FORM, '{gaussian: {mean: "1/Pos", sd: 1}}'))
    status, out, err = run_cli(capsys, "check", str(spec))
    assert (status, out) == (2, "")
    assert err == f"bprog: {spec}:13: {GY} mean '1/Pos': division by zero at Pos=0 L=a\n"


def test_a_term_without_right_variables_takes_expressions_too():
    program = bprog.read_spec('variables:\n  X: {range: [0, 9]}\n  Z: [no, yes]\ndecomposition: [P(X), P(Z)]\n'
                              'forms:\n  P(X): {gaussian: {mean: "2**3 - 1", sd: "exp(0)"}}\n'
                              '  P(Z): {table: {p: "1/4"}}\n', "t.yaml")
    np.testing.assert_allclose(program.ask("P(Z)").probs, [0.75, 0.25])
    density = np.exp(-0.5 * (np.arange(10) - 7.0) ** 2)
    np.testing.assert_allclose(program.ask("P(X)").probs, density / density.sum(), rtol=1e-12)
    with pytest.raises(bprog.SpecError) as info:
        bprog.read_spec("variables:\n  Z: [no, yes]\ndecomposition: [P(Z)]\nforms:\n  P(Z): {table: {p: \"log(0)\"}}\n",
                        "t.yaml")
    assert str(info.value) == "t.yaml:5: table of P(Z) p 'log(0)': log(0) is not defined (log needs a number > 0)"
