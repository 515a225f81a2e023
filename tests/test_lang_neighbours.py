"""Expressions across families and time: one expression names a member's neighbours generically (``S[i-1]``,
``X[t-1]``), serves every member, is parsed once a load, is charged to the expression budget at every member,
and any other subscript is one located error."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from conftest import run_cli

import bprog
from bprog.forms import exprparams
from bprog.forms.expr import parse_expression
from bprog.limits import VECTORISED_SHARE

T = 20
PRIOR = np.array([0.5, 0.3, 0.2])
# MOVE[previous, next]: one step up (cyclically) 0.7, staying 0.2, the other state 0.1 (not symmetric: a
# transposed table would be caught)
MOVE = np.array([[0.2, 0.7, 0.1], [0.1, 0.2, 0.7], [0.7, 0.1, 0.2]])
EMIT = np.array([[0.9, 0.1], [0.5, 0.5], [0.1, 0.9]])  # EMIT[state, symbol]
TRANSITION = "0.7 if S[i] == (S[i-1] + 1) % 3 else (0.2 if S[i] == S[i-1] else 0.1)"
EMISSION = '{a: "0.9 - 0.4*S[i]", b: "0.1 + 0.4*S[i]"}'


def forms(index: str, first: str) -> str:
    """The forms of the HMM, written with the index ``index``; ``first``: the key of the first state's."""
    text = (f"  {first}: {{table: [0.5, 0.3, 0.2]}}\n  P(S[i] | S[i-1]): {{table: {{p: \"{TRANSITION}\"}}}}\n"
            f"  P(O[i] | S[i]): {{table: {{p: {EMISSION}}}}}\n")
    return text.replace("[i", f"[{index}")


FAMILY = ("constants: {T: %d}\nvariables:\n  S: {range: [0, 2], count: T}\n  O: {labels: [a, b], count: T}\n"
          "decomposition:\n  - P(S[0])\n  - P(S[i] | S[i-1]) for i in 1..T-1\n  - P(O[i] | S[i]) for i in 0..T-1\n"
          "forms:\n" % T) + forms("i", "P(S[0])")
TIME = ("time:\n  steps: %d\n  variables:\n    S: {range: [0, 2]}\n    O: [a, b]\n"
        "  initial: ['P(S[t])', 'P(O[t] | S[t])']\n  transition: ['P(S[t] | S[t-1])', 'P(O[t] | S[t])']\n"
        "forms:\n" % T) + forms("t", "P(S[t])")
SPECS = {"family": FAMILY, "time": TIME}


def log_forward(y: list[int]) -> np.ndarray:
    """Filtered log P(S_t | O_0..t), one row a step, in log space throughout."""
    log_move, log_emit = np.log(MOVE), np.log(EMIT)
    rows = [np.log(PRIOR) + log_emit[:, y[0]]]
    for symbol in y[1:]:
        step = rows[-1][:, None] + log_move
        top = step.max(axis=0)
        rows.append(top + np.log(np.exp(step - top).sum(axis=0)) + log_emit[:, symbol])
    out = np.array(rows)
    top = out.max(axis=1, keepdims=True)
    return out - (top + np.log(np.exp(out - top).sum(axis=1, keepdims=True)))


@pytest.mark.parametrize("kind", list(SPECS))
def test_an_hmm_whose_transition_is_one_expression_filters_as_numpy(kind):
    prog = bprog.read_spec(SPECS[kind], f"{kind}.yaml")
    for i in range(1, T):  # every member's table is the matrix, the right way round
        term = prog.term_for(f"S{i}")
        assert term.scope.text() == f"P(S{i} | S{i - 1})"
        assert np.allclose(np.exp(term.log_table), MOVE.T, atol=1e-15)
    assert np.allclose(np.exp(prog.term_for("O7").log_table), EMIT.T, atol=1e-15)
    y = [int(v) for v in np.random.default_rng(26).integers(0, 2, size=T)]
    expected = log_forward(y)
    for t in (0, 1, 9, T - 1):
        answer = prog.ask(f"P(S{t} | " + " ".join(f"O{k}={'ab'[v]}" for k, v in enumerate(y[:t + 1])) + ")")
        assert np.allclose(answer.log_probs, expected[t], rtol=0, atol=1e-9), t


def test_one_text_is_parsed_once_for_every_member_and_step(monkeypatch):
    texts: list[str] = []

    def counting(text, limits=exprparams.parse_expression.__defaults__[0]):
        texts.append(text)
        return parse_expression(text, limits)

    monkeypatch.setattr(exprparams, "parse_expression", counting)
    for kind in SPECS:
        texts.clear()
        bprog.read_spec(SPECS[kind], f"{kind}.yaml")  # 19 transitions and 20 emissions of two expressions each
        index = "[i" if kind == "family" else "[t"
        assert sorted(texts) == sorted(text.replace("[i", index) for text in (TRANSITION, "0.9 - 0.4*S[i]",
                                                                               "0.1 + 0.4*S[i]")), kind


def test_every_member_is_charged_to_the_expression_budget(write_spec, capsys):
    spec = write_spec(FAMILY)
    move, a, b = (parse_expression(text).operations for text in (TRANSITION, "0.9 - 0.4*S[i]",
                                                                  "0.1 + 0.4*S[i]"))
    # a transition is evaluated at 3 x 3 cells (S[i-1], then S[i]); an emission's two at 3 cells of S[i]
    steps = (T - 1) * math.ceil(9 * move / VECTORISED_SHARE) + T * (math.ceil(3 * a / VECTORISED_SHARE)
                                                                    + math.ceil(3 * b / VECTORISED_SHARE))
    assert run_cli(capsys, "check", "--no-cache", str(spec), "--max", f"expression_steps={steps}")[0] == 0
    status, out, err = run_cli(capsys, "check", "--no-cache", str(spec), "--max", f"expression_steps={steps - 1}")
    assert (status, out, err.count("\n")) == (2, "", 1)
    assert err.startswith(f"bprog: {spec}:12: table of P(O{T - 1} | S{T - 1}) p of b: steps of the program's "
                          f"expressions together (operations x cells): {steps:,} is more than"), err


def test_members_are_saved_standalone_and_load_to_the_same_tables():
    prog = bprog.read_spec(FAMILY, "family.yaml")
    saved = prog.to_spec()
    assert saved["forms"]["P(S3 | S2)"] == {"table": {"p": "0.7 if S3 == (S2 + 1) % 3 else 0.2 if S3 == S2 else 0.1"}}
    assert saved["forms"]["P(O3 | S3)"] == {"table": {"p": {"a": "0.9 - 0.4 * S3", "b": "0.1 + 0.4 * S3"}}}
    again = bprog.read_spec(yaml.safe_dump(saved, sort_keys=False), "saved.yaml")
    for name in prog.variables:
        assert np.array_equal(again.term_for(name).log_table, prog.term_for(name).log_table), name


ROBOT = ("time:\n  steps: 4\n  variables:\n    Loc: {range: [0, 4]}\n    Move: [-1, 0, 1]\n    Seen: {range: [0, 4]}\n"
         "  initial: ['P(Loc[t])', 'P(Move[t])', 'P(Seen[t] | Loc[t])']\n"
         "  transition: ['P(Move[t])', 'P(Loc[t] | Loc[t-1] Move[t])', 'P(Seen[t] | Loc[t])']\n"
         "forms:\n  P(Loc[t]): uniform\n  P(Move[t]): uniform\n"
         "  P(Loc[t] | Loc[t-1] Move[t]): {deterministic: \"min(max(Loc[t-1] + Move[t], 0), 4)\"}\n"
         "  P(Seen[t] | Loc[t]): {gaussian: {mean: \"Loc[t]\", sd: 0.5}}\n")


def test_a_time_template_moves_and_senses_through_generic_expressions():
    prog = bprog.read_spec(ROBOT, "robot.yaml")
    moved = prog.ask("P(Loc3 | Loc0=1 Move1=1 Move2=1 Move3=1)")  # 1 -> 2 -> 3 -> 4, clipped at 4 after
    assert moved.probs.tolist() == [0.0, 0.0, 0.0, 0.0, 1.0]
    clipped = prog.ask("P(Loc2 | Loc0=0 Move1=-1 Move2=1)")  # 0 -> 0 (clipped) -> 1
    assert clipped.probs.tolist() == [0.0, 1.0, 0.0, 0.0, 0.0]
    grid = np.arange(5.0)  # the gaussian discretised on Seen's values: its weight at Seen=2 given Loc
    weights = np.exp(-0.5 * ((grid[:, None] - grid[None, :]) / 0.5) ** 2)
    sensed = weights / weights.sum(axis=0)  # sensed[seen, loc]
    answer = prog.ask("P(Loc1 | Loc0=1 Seen1=2)")  # Move1 uniform: Loc1 is 0, 1 or 2, each 1/3 before seeing
    prior = np.array([1, 1, 1, 0, 0]) / 3
    assert np.allclose(answer.probs, prior * sensed[2] / (prior * sensed[2]).sum(), atol=1e-12)


HMM_BAD = FAMILY.replace('{p: "' + TRANSITION + '"}', '{p: "EXPR"}')


@pytest.mark.parametrize("expression, problem", [
    ("0.9 if S[i] == S[i-2] else 0.05", "S[i-2] in '0.9 if S[i] == S[i-2] else 0.05' is S[-1] at i = 1, out of "
                                         "range: S has the indices 0..19"),
    ("0.9 if S[i] == S[j] else 0.05", "S[j] in '0.9 if S[i] == S[j] else 0.05' uses 'j', which is neither the "
                                       "term's index nor a constant (here: T, i)"),
    ("0.9 if S[i] == Q[i] else 0.05", "Q[i] in '0.9 if S[i] == Q[i] else 0.05' subscripts Q, which is not a "
                                       "family (families: O, S)"),
    ("0.9 if S[i] == S[i+1] else 0.05", "S[i+1] in '0.9 if S[i] == S[i+1] else 0.05' is S2 at i = 1, not a "
                                         "variable of the term"),
    ("0.9 if S[i] == O[i-1] else 0.05", "O[i-1] in '0.9 if S[i] == O[i-1] else 0.05' is O0 at i = 1, not a "
                                         "variable of the term"),
    ("0.9 if S[i] == S[2*i] else 0.05", "the subscript S[2 * i] in '0.9 if S[i] == S[2*i] else 0.05' is not one "
                                         "bprog reads"),
    ("0.9 if S[i] == S[i-k] else 0.05", "the subscript S[i - k] in '0.9 if S[i] == S[i-k] else 0.05' is not one "
                                         "bprog reads"),
])
def test_a_subscript_bprog_cannot_bind_is_one_located_line(write_spec, capsys, expression, problem):
    spec = write_spec(HMM_BAD.replace("EXPR", expression))
    status, out, err = run_cli(capsys, "check", "--no-cache", str(spec))
    assert (status, out, err.count("\n")) == (2, "", 1), err
    assert err.startswith(f"bprog: {spec}:11: table of P(S1 | S0) p: {problem}"), err
    assert "NAME[i], NAME[i-1], NAME[i+2] (i the family's index, or t the step) or NAME[3]" in err


def test_a_gaussian_may_not_name_its_left_variable_nor_a_step_before_the_first(write_spec, capsys):
    spec = write_spec(ROBOT.replace('mean: "Loc[t]"', 'mean: "Seen[t]"'))
    status, _, err = run_cli(capsys, "check", "--no-cache", str(spec))
    assert status == 2 and err.startswith(
        f"bprog: {spec}:13: gaussian of P(Seen0 | Loc0) mean: Seen[t] in 'Seen[t]' is Seen0 at t = 0, the Left "
        "variable of the term;"), err
    spec = write_spec(ROBOT.replace("Loc[t-1] + Move[t]", "Loc[t-2] + Move[t]"))
    status, _, err = run_cli(capsys, "check", "--no-cache", str(spec))
    assert status == 2 and err.count("\n") == 1 and err.startswith(
        f"bprog: {spec}:12: deterministic P(Loc1 | Loc0 Move1): Loc[t-2] in 'min(max(Loc[t-2] + Move[t], 0), 4)' is "
        "Loc[-1] at t = 1, out of range: Loc has the indices 0..3;"), err


def test_a_table_p_that_names_its_left_variable_gives_each_of_its_values():
    prog = bprog.read_spec("variables:\n  A: {range: [0, 2]}\n  W: {range: [0, 2]}\ndecomposition: [P(A), P(W | A)]\n"
                           "forms:\n  P(A): uniform\n  P(W | A): {table: {p: \"0.6 if W == A else "
                           "(0.3 if W == (A + 1) % 3 else 0.1)\"}}\n", "plain.yaml")
    table = np.exp(prog.term_for("W").log_table)  # [W, A]
    assert np.allclose(table[:, 1], [0.1, 0.6, 0.3], atol=1e-15)
    assert np.allclose(table[:, 2], [0.3, 0.1, 0.6], atol=1e-15)
    with pytest.raises(bprog.SpecError, match=r"p of 0 is -0.25 \(must be >= 0\) at A=2"):
        bprog.read_spec("variables:\n  A: {range: [0, 2]}\n  W: {range: [0, 2]}\ndecomposition: [P(A), P(W | A)]\n"
                        "forms:\n  P(A): uniform\n  P(W | A): {table: {p: \"0.25 + 0.25*(W - A)\"}}\n", "bad.yaml")
