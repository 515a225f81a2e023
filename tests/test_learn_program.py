"""The learn kind in specs, choosing terms, and save -> load round trips."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.errors import BprogError, DataError, QuestionError, SpecError
from bprog.forms import Gaussian, Table
from bprog.learn.forms import LearnedGaussian, LearnedTable, Unlearned

SPEC = """
program: walker
variables:
  Mode: [walk, turn]
  Rot: {range: [-1, 1]}
  Dir: {range: [-5, 6], circular: true}
  Dir_next: {like: Dir}
  Speed: {range: [0, 9]}
decomposition: [P(Mode), P(Rot | Mode), P(Dir), P(Dir_next Speed | Dir Rot)]
forms:
  P(Mode): {table: [0.5, 0.5]}
  P(Rot | Mode): {learn: {form: table, prior: laplace}}
  P(Dir): {learn: {form: gaussian, data: data/dirs.csv, min_sd: 0.5}}
  P(Dir_next Speed | Dir Rot): {learn: {form: gaussian, min_sd: 0.3}}
questions:
  turn: P(Rot | Mode=turn)
"""


@pytest.fixture
def spec_dir(tmp_path: Path) -> Path:
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "dirs.csv").write_text("Dir\n0\n1\n1\n6\n-5\n")
    (tmp_path / "walker.yaml").write_text(SPEC)
    rng = np.random.default_rng(7)
    n = 400
    rows = np.column_stack([rng.choice(2, n), rng.integers(-1, 2, n), rng.integers(-5, 7, n),
                            rng.integers(-5, 7, n), rng.integers(0, 10, n)])
    lines = ["Mode,Rot,Dir,Dir_next,Speed"] + [f"{['walk', 'turn'][r[0]]},{r[1]},{r[2]},{r[3]},{r[4]}" for r in rows]
    (tmp_path / "log.csv").write_text("\n".join(lines) + "\n")
    return tmp_path


def test_data_in_the_spec_is_learned_at_load_relative_to_the_spec(spec_dir):
    prog = bprog.load(spec_dir / "walker.yaml")
    term = prog.terms[2]
    assert isinstance(term, LearnedGaussian) and isinstance(term, Gaussian)
    direct = bprog.learn(bprog.load(spec_dir / "walker.yaml"), spec_dir / "data" / "dirs.csv", terms=["Dir"]).terms[2]
    np.testing.assert_array_equal(term.mean, direct.mean)
    np.testing.assert_array_equal(term.cov, direct.cov)
    assert isinstance(prog.terms[1], Unlearned) and isinstance(prog.terms[3], Unlearned)


def test_an_unlearned_term_loads_but_a_question_needing_it_says_so(spec_dir):
    prog = bprog.load(spec_dir / "walker.yaml")
    assert prog.ask("P(Mode)")["walk"] == 0.5  # P(Rot | Mode) and the prediction term are not needed
    with pytest.raises(bprog.NotLearnedError, match=r"P\(Rot \| Mode\) must be learned before it can be used.*"
                                                    r"bprog learn SPEC --data FILE.csv.*bprog.learn\(program, data\)"):
        prog.ask("turn")


def test_default_learns_the_unlearned_terms_and_leaves_the_others(spec_dir):
    prog = bprog.load(spec_dir / "walker.yaml")
    learned = bprog.learn(prog, spec_dir / "log.csv")
    assert isinstance(learned.terms[1], LearnedTable) and isinstance(learned.terms[3], LearnedGaussian)
    assert learned.terms[0] is prog.terms[0] and learned.terms[2] is prog.terms[2]
    again = bprog.learning(learned)  # everything learned: all declared terms again
    assert [t.index for t in again.terms] == [1, 2, 3]


def test_named_terms(spec_dir):
    prog = bprog.load(spec_dir / "walker.yaml")
    assert [t.index for t in bprog.learning(prog, ["P(Speed Dir_next | Rot Dir)"]).terms] == [3]
    assert [t.index for t in bprog.learning(prog, ["Rot", "P(Rot | Mode)"]).terms] == [1]
    learned = bprog.learn(prog, spec_dir / "log.csv", terms=["Mode"])  # a plain table: Laplace prior
    modes = np.loadtxt(spec_dir / "log.csv", dtype=str, delimiter=",", skiprows=1, usecols=0)
    walk = (modes == "walk").sum()
    np.testing.assert_allclose(learned.terms[0].probs, [(walk + 1) / (400 + 2), (400 - walk + 1) / (400 + 2)])
    with pytest.raises(QuestionError, match=r"'P\(Rot\)' is not a term of program 'walker'; terms: P\(Mode\)"):
        bprog.learning(prog, ["P(Rot)"])
    with pytest.raises(QuestionError, match=r"'Nope' is neither a term nor a variable"):
        bprog.learning(prog, ["Nope"])


def test_a_uniform_term_cannot_be_learned():
    prog = bprog.read_spec("variables: {A: [x, y]}\ndecomposition: [P(A)]\nforms: {P(A): uniform}\n")
    with pytest.raises(DataError, match=r"P\(A\) is a uniform term, which cannot be learned"):
        bprog.learning(prog, ["A"])
    with pytest.raises(BprogError, match=r"no term is declared 'learn'"):
        bprog.learning(prog)


def test_save_then_load_gives_identical_answers(spec_dir):
    learned = bprog.learn(bprog.load(spec_dir / "walker.yaml"), spec_dir / "log.csv")
    out = spec_dir / "learned.yaml"
    learned.save(out, header="learned for a test")
    loaded = bprog.load(out)
    assert isinstance(loaded.terms[1], Table) and not isinstance(loaded.terms[1], LearnedTable)
    for question in ["P(Rot | Mode)", "P(Dir_next Speed | Dir Rot)", "P(Dir)", "P(Mode | Dir_next=3 Speed=2)",
                     "P(Rot Mode | Speed=9)"]:
        a, b = learned.ask(question), loaded.ask(question)
        np.testing.assert_array_equal(a.probs, b.probs)
    for a, b in zip(learned.terms, loaded.terms):
        np.testing.assert_array_equal(a.log_table, b.log_table)


def test_saved_spec_is_ordinary_forms_with_comments(spec_dir):
    learned = bprog.learn(bprog.load(spec_dir / "walker.yaml"), spec_dir / "log.csv")
    learned.save(spec_dir / "learned.yaml")
    text = (spec_dir / "learned.yaml").read_text()
    assert "learn:" not in text
    assert "  # learned (table, prior laplace, unseen uniform) from " + str(spec_dir / "log.csv") + ": 400 rows" in text
    assert "  # samples per cell, over Mode = walk, turn: " in text
    assert "  # learned (gaussian, min_sd Dir 0.5, unseen uniform) from " in text
    assert "  #   Dir=-5: " in text  # cells of P(Dir_next Speed | Dir Rot), over Rot
    lines = text.splitlines()
    assert lines[lines.index("  P(Rot | Mode):") - 1].startswith("  # samples per cell")


def test_an_unlearned_program_saves_its_learn_declarations(spec_dir):
    prog = bprog.load(spec_dir / "walker.yaml")
    prog.save(spec_dir / "again.yaml")
    again = bprog.load(spec_dir / "again.yaml")
    assert isinstance(again.terms[1], Unlearned) and again.terms[1].config == prog.terms[1].config


def test_lagged_in_the_spec_equals_lagged_then_learn(tmp_path):
    (tmp_path / "series.csv").write_text("t,S,A\n" + "".join(f"{t},{t % 5},{(t // 3) % 2}\n" for t in range(30)))
    base = """
variables:
  S: {range: [0, 4]}
  S_next: {like: S}
  A: {range: [0, 1]}
decomposition: [P(S), P(A), P(S_next | S A)]
forms:
  P(S): uniform
  P(A): uniform
  P(S_next | S A): {learn: {form: table, LEARN}}
"""
    (tmp_path / "a.yaml").write_text(base.replace("LEARN", "data: series.csv, lagged: {state: [S], action: [A], lag: 2}"))
    in_spec = bprog.load(tmp_path / "a.yaml").terms[2]
    records = bprog.lagged(tmp_path / "series.csv", ["S"], ["A"], lag=2)
    by_hand = bprog.learn(bprog.read_spec(base.replace(", LEARN", "")), records).terms[2]
    np.testing.assert_array_equal(in_spec.probs, by_hand.probs)
    assert in_spec.provenance.rows == records.rows == 19  # 10 blocks of 3 samples, 2 pairs each, but no t = 30
    also = bprog.learn(bprog.load(tmp_path / "a.yaml"), tmp_path / "series.csv", terms=["S_next"]).terms[2]
    np.testing.assert_array_equal(also.probs, by_hand.probs)  # the term builds its records from the series


@pytest.mark.parametrize("form, message", [
    ("{learn: {prior: laplace}}", r"'form' must be one of gaussian, table"),
    ("{learn: {form: tabel}}", r"'form' must be one of gaussian, table, got 'tabel'"),
    ("{learn: {form: table, min_sd: 1}}", r"unknown key 'min_sd' \(min_sd is for gaussian forms\)"),
    ("{learn: {form: table, prior: laplace, alpha: 2}}", r"give either prior \(laplace or none\) or alpha"),
    ("{learn: {form: table, alpha: -1}}", r"alpha must be a number >= 0, got -1"),
    ("{learn: {form: table, prior: jeffreys}}", r"prior must be one of laplace, none \(or give alpha\)"),
    ("{learn: {form: table, unseen: zero}}", r"unseen must be one of error, pooled, uniform \(or \{pooled: \[Right variables\]\}\), got 'zero'"),
    ("{learn: {form: table, data: 3}}", r"data is the path of a CSV file, got 3"),
    ("{learn: {form: table, data: none.csv}}", r".*none.csv: no such file"),
    ("{learn: {form: table, lagged: {lag: 2}}}", r"lagged: missing 'state'"),
    ("{learn: {form: table, lagged: {state: [A], lag: 0}}}", r"lagged: the lag is a number of samples, at least 1"),
    ("{learn: {form: table, lagged: {state: [A], every: 2}}}", r"lagged: unknown key 'every'"),
    ("{learn: table}", r"expected a mapping like \{form: table, prior: laplace\}"),
])
def test_learn_settings_errors_are_located(form, message):
    spec = f"variables: {{A: [x, y]}}\ndecomposition: [P(A)]\nforms:\n  P(A): {form}\n"
    with pytest.raises(SpecError, match=r"<string>:4: learn P\(A\): " + message):
        bprog.read_spec(spec)


def test_min_sd_errors():
    spec = "variables: {X: {range: [0, 3]}}\ndecomposition: [P(X)]\nforms:\n  P(X): {learn: {form: gaussian, MIN}}\n"
    with pytest.raises(SpecError, match=r"<string>:4: learn P\(X\): min_sd must be a positive number, got 0"):
        bprog.read_spec(spec.replace("MIN", "min_sd: 0"))
    with pytest.raises(SpecError, match=r"min_sd: 'Y' is not a Left variable; valid: X"):
        bprog.read_spec(spec.replace("MIN", "min_sd: {Y: 1}"))
