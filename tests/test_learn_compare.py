"""Model comparison: log-likelihoods and BIC against hand computation."""

from __future__ import annotations

import math

import numpy as np
import pytest

import bprog
from bprog.errors import DataError, QuestionError
from bprog.forms.gaussian import Gaussian
from bprog.learn import Comparison, parameter_count

SPEC = """
program: two
variables:
  A: [x, y]
  B: [lo, mid, hi]
decomposition: [P(A), P(B | A)]
forms:
  P(A): {table: [0.25, 0.75]}
  P(B | A): {table: {x: [0.5, 0.25, 0.25], y: [0.1, 0.2, 0.7]}}
"""
FLAT = SPEC.replace("program: two", "program: flat").replace(
    "{x: [0.5, 0.25, 0.25], y: [0.1, 0.2, 0.7]}", "{x: [0.4, 0.3, 0.3], y: [0.3, 0.4, 0.3]}")
RECORDS = {"A": ["x", "y", "y"], "B": ["lo", "hi", "mid"]}


def test_joint_log_likelihood_by_hand():
    s = bprog.score(bprog.read_spec(SPEC), RECORDS)
    assert s.loglik == pytest.approx(math.log(0.25 * 0.5) + math.log(0.75 * 0.7) + math.log(0.75 * 0.2))
    assert s.records == 3 and s.question == "P(A B)"


def test_conditional_log_likelihood_by_hand():
    s = bprog.score(bprog.read_spec(SPEC), RECORDS, "P(B | A)")
    assert s.loglik == pytest.approx(math.log(0.5) + math.log(0.7) + math.log(0.2))
    # P(A | B) by Bayes: P(x | lo) = .25*.5 / (.25*.5 + .75*.1); P(y | hi) = .75*.7 / (.25*.25 + .75*.7) ...
    s = bprog.score(bprog.read_spec(SPEC), RECORDS, "P(A | B)")
    expected = (math.log(.125 / (.125 + .075)) + math.log(.525 / (.0625 + .525))
                + math.log(.15 / (.0625 + .15)))
    assert s.loglik == pytest.approx(expected)
    assert s.mean_loglik == pytest.approx(expected / 3)


def test_parameters_and_bic():
    prog = bprog.read_spec(SPEC)
    assert parameter_count(prog) == ((2 - 1) * 1 + (3 - 1) * 2, ())  # P(A): 1; P(B | A): 2 per value of A
    s = bprog.score(prog, RECORDS)
    assert s.bic == pytest.approx(s.loglik - 5 * math.log(3) / 2)
    gaussian = bprog.read_spec("variables: {X: {range: [0, 4]}, Y: {range: [0, 4]}, C: [a, b, c]}\n"
                               "decomposition: [P(C), P(X Y | C)]\n"
                               "forms: {P(C): uniform, P(X Y | C): {gaussian: {mean: [2, 2], sd: [1, 1]}}}\n")
    assert parameter_count(gaussian)[0] == 2 + 3  # mean and sd written once: the same for every value of C
    per_cell = gaussian.replace_terms({1: Gaussian(gaussian.terms[1].scope, np.array([[2, 2], [2, 2], [1, 2]]),
                                                   np.array([np.eye(2), np.eye(2), 2 * np.eye(2)]))})
    assert parameter_count(per_cell)[0] == 3 * (2 + 3)  # per value of C: 2 means, 3 covariances
    tied = gaussian.replace_terms({1: Gaussian(gaussian.terms[1].scope, np.array([[2, 2], [2, 2], [1, 2]]),
                                               np.array([np.eye(2)] * 3))})
    assert parameter_count(tied)[0] == 3 * 2 + 3


def test_compare_names_the_winners():
    result = bprog.compare({"two": bprog.read_spec(SPEC), "flat": bprog.read_spec(FLAT)}, RECORDS, "P(B | A)")
    flat = math.log(0.4) + math.log(0.3) + math.log(0.4)
    two = math.log(0.5) + math.log(0.7) + math.log(0.2)
    assert [s.loglik for s in result.scores] == pytest.approx([two, flat])
    winner = "two" if two > flat else "flat"
    assert result.best_loglik.name == result.best_bic.name == winner
    assert f"best by log-likelihood per record: {winner}" in result.table()
    assert result.to_json()["best_bic"] == winner


def test_a_learned_program_beats_a_wrong_one_on_held_out_data():
    rng = np.random.default_rng(3)
    n = 2000
    a = rng.choice(["x", "y"], n, p=[0.25, 0.75])
    b = np.where(a == "x", rng.choice(["lo", "mid", "hi"], n, p=[.5, .25, .25]),
                 rng.choice(["lo", "mid", "hi"], n, p=[.1, .2, .7]))
    data = bprog.Data({"A": a, "B": b})
    train, test = data.split(1500)
    learnable = SPEC.replace("{table: [0.25, 0.75]}", "{learn: {form: table}}").replace(
        "{table: {x: [0.5, 0.25, 0.25], y: [0.1, 0.2, 0.7]}}", "{learn: {form: table}}")
    learned = bprog.learn(bprog.read_spec(learnable), train)
    result = bprog.compare({"learned": learned, "flat": bprog.read_spec(FLAT)}, test)
    assert result.best_loglik.name == "learned"
    assert result.scores[0].records == 500


def test_scoring_errors():
    prog = bprog.read_spec(SPEC)
    with pytest.raises(QuestionError, match="a scoring question names variables only"):
        bprog.score(prog, RECORDS, "P(B | A=x)")
    with pytest.raises(DataError, match=r"missing column 'A' \(needed by the joint log-likelihood"):
        bprog.score(prog, {"B": ["lo"]})
    with pytest.raises(DataError, match="nothing to compare"):
        Comparison(())
    impossible = SPEC.replace("[0.25, 0.75]", "[0.0, 1.0]")
    with pytest.raises(DataError, match=r"<data> row 0: the known values have probability 0"):
        bprog.score(bprog.read_spec(impossible), RECORDS, "P(B | A)")
