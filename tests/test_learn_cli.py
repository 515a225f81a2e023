"""bprog learn and bprog compare as a user runs them: a subprocess, one-line errors, exit 2."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import bprog
from conftest import bprog_cli

SPEC = """
program: walker
variables:
  Mode: [walk, turn]
  Rot: {range: [-1, 1]}
decomposition: [P(Mode), P(Rot | Mode)]
forms:
  P(Mode): {learn: {form: table}}
  P(Rot | Mode): {learn: {form: table, prior: none}}
"""
LOG = "Mode,Rot,extra\nwalk,0,a\nwalk,0,b\nturn,1,c\nturn,-1,d\nturn,1,e\n"



@pytest.fixture
def work(tmp_path: Path) -> Path:
    (tmp_path / "walker.yaml").write_text(SPEC)
    (tmp_path / "log.csv").write_text(LOG)
    return tmp_path


def test_learn_writes_a_spec_that_answers_like_the_api(work):
    done = bprog_cli("learn", "walker.yaml", "--data", "log.csv", "--out", "learned.yaml", cwd=work)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        "learned P(Mode) (table, prior laplace, unseen uniform): 5 rows, 1 cells",
        "learned P(Rot | Mode) (table, prior none, unseen uniform): 5 rows, 2 cells",
        "wrote learned.yaml",
    ]
    text = (work / "learned.yaml").read_text()
    assert text.startswith("# learned by `bprog learn` from walker.yaml with data log.csv\n")
    from_cli = bprog.load(work / "learned.yaml")
    from_api = bprog.learn(bprog.load(work / "walker.yaml"), work / "log.csv")
    np.testing.assert_array_equal(from_cli.ask("P(Rot | Mode=turn)").probs, from_api.ask("P(Rot | Mode=turn)").probs)
    np.testing.assert_allclose(from_cli.ask("P(Rot | Mode=turn)").probs, [1 / 3, 0, 2 / 3])


def test_learn_without_out_prints_the_spec_and_term_chooses(work):
    done = bprog_cli("learn", "walker.yaml", "--data", "log.csv", "--term", "Mode", cwd=work)
    assert done.returncode == 0, done.stderr
    assert "P(Mode): {table: [0.42857142857142855, 0.5714285714285714]}" in done.stdout  # (2+1)/7, (3+1)/7
    assert "\n  P(Rot | Mode): {learn: {form: table, prior: none}}\n" in done.stdout  # not learned: kept as written


def test_learn_lagged_from_a_series(work):
    (work / "series.csv").write_text("S,A\n0,1\n1,1\n2,1\n2,0\n1,0\n0,0\n")
    (work / "pred.yaml").write_text("""
variables:
  S: {range: [0, 2]}
  S_next: {like: S}
  A: {range: [0, 1]}
decomposition: [P(S), P(A), P(S_next | S A)]
forms: {P(S): uniform, P(A): uniform, 'P(S_next | S A)': {learn: {form: table, prior: none}}}
""")
    done = bprog_cli("learn", "pred.yaml", "--data", "series.csv", "--lag", "2", "--state", "S", "--action", "A",
                     "--out", "p.yaml", cwd=work)
    assert done.returncode == 0, done.stderr
    # rows t and t+1 with the same action: t = 0 (0 -> 2, A=1), t = 1 (1 -> 2, A=1), t = 3 (2 -> 0, A=0);
    # t = 2 is dropped (A changes from 1 to 0 after it)
    assert "3 rows, 6 cells, 3 without data" in done.stdout
    learned = bprog.load(work / "p.yaml")
    assert learned.ask("P(S_next | S=0 A=1)")[2] == 1.0
    assert learned.ask("P(S_next | S=1 A=1)")[2] == 1.0
    assert learned.ask("P(S_next | S=2 A=0)")[0] == 1.0


@pytest.mark.parametrize("log, message", [
    ("Mode,extra\nwalk,a\n", "bprog: log.csv: missing column 'Rot' (needed by P(Rot | Mode); --term learns the other terms "
     "without it); columns: Mode, extra"),  # P(Mode) does not read Rot
    ("Mode,Rot\nwalk,0\nwalk,2\n", "bprog: log.csv:3: column Rot: 2 is not a value of Rot; valid: -1, 0, 1"),
    ("", "bprog: log.csv: the file is empty (expected a header line naming the columns)"),
    ("Mode,Rot\nwalk,zero\n", "bprog: log.csv:2: column Rot: 'zero' is not a number; Rot takes -1, 0, 1"),
    ("Mode,Rot\nwalk,0\nrun,0\n", "bprog: log.csv:3: column Mode: 'run' is not a value of Mode; valid: walk, turn"),
])
def test_bad_data_is_one_line_and_exit_2(work, log, message):
    (work / "log.csv").write_text(log)
    done = bprog_cli("learn", "walker.yaml", "--data", "log.csv", "--out", "learned.yaml", cwd=work)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [message]
    assert "Traceback" not in done.stderr and not (work / "learned.yaml").exists()


def test_unlearned_term_through_ask_is_one_line(work):
    done = bprog_cli("ask", "walker.yaml", "P(Rot | Mode=walk)", cwd=work)
    assert done.returncode == 2
    assert re.match(r"^bprog: walker.yaml:\d+: (P\(Mode\)|P\(Rot \| Mode\)) must be learned before it can be used",
                    done.stderr), done.stderr  # located at the term's line
    assert len(done.stderr.splitlines()) == 1


def test_compare_with_training_and_json(work):
    (work / "held.csv").write_text("Mode,Rot\nturn,1\nwalk,0\nturn,-1\n")
    done = bprog_cli("compare", "walker.yaml", "--train", "log.csv", "--data", "held.csv",
                     "--question", "P(Rot | Mode)", "--json", cwd=work)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    # learned with prior none: P(Rot=1 | turn) = 2/3, P(Rot=0 | walk) = 1, P(Rot=-1 | turn) = 1/3
    assert result["scores"][0]["loglik"] == pytest.approx(np.log(2 / 3) + np.log(1) + np.log(1 / 3))
    assert result["best_loglik"] == "walker.yaml"


def test_compare_lags_prints_a_table(work):
    (work / "series.csv").write_text("S,A\n" + "".join(f"{t % 3},{(t // 4) % 2}\n" for t in range(40)))
    (work / "pred.yaml").write_text("""
variables:
  S: {range: [0, 2]}
  S_next: {like: S}
  A: {range: [0, 1]}
decomposition: [P(S), P(A), P(S_next | S A)]
forms: {P(S): uniform, P(A): uniform, 'P(S_next | S A)': {learn: {form: table}}}
""")
    done = bprog_cli("compare", "pred.yaml", "--train", "series.csv", "--data", "series.csv", "--lag", "1", "2",
                     "--state", "S", "--action", "A", "--question", "P(S_next | S A)", cwd=work)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].split() == ["candidate", "records", "log-lik", "per", "record", "params", "BIC", "score"]
    assert lines[1].startswith("pred.yaml lag=1") and lines[2].startswith("pred.yaml lag=2")
    assert lines[3].startswith("best by log-likelihood per record: pred.yaml lag=")


def test_lag_options_are_checked(work):
    done = bprog_cli("learn", "walker.yaml", "--data", "log.csv", "--lag", "2", cwd=work)
    assert (done.returncode, done.stderr.strip()) == (2, "bprog: --lag needs --state (the columns observed at t and t+K)")


def test_a_log_whose_columns_differ_in_case_is_learned_with_rename(tmp_path):
    """A koala log writes dir, prox where the map's variables are Dir, Prox: the error says how to rename."""
    (tmp_path / "spec.yaml").write_text("variables:\n  Dir: [a, b]\n  Prox: [0, 1, 2]\ndecomposition: [P(Dir), P(Prox | Dir)]\n"
                                        "forms:\n  P(Dir): {learn: {form: table, prior: none}}\n"
                                        "  P(Prox | Dir): {learn: {form: table, prior: none}}\n")
    (tmp_path / "log.csv").write_text("t,dir,prox\n" + "".join(f"{i},{'ab'[i % 2]},{i % 3}\n" for i in range(12)))
    refused = bprog_cli("learn", "spec.yaml", "--data", "log.csv", cwd=tmp_path)
    assert refused.returncode == 2
    assert "missing column 'Dir'" in refused.stderr and "give bprog learn --rename dir=Dir" in refused.stderr
    learned = bprog_cli("learn", "spec.yaml", "--data", "log.csv", "--rename", "dir=Dir", "--rename", "prox=Prox",
                        "--out", "learned.yaml", cwd=tmp_path)
    assert learned.returncode == 0, learned.stderr
    program = bprog.load(tmp_path / "learned.yaml")
    # Dir=a at even i (0, 2, 4, 6, 8, 10), whose Prox = i % 3 are 0, 2, 1, 0, 2, 1: counts 2, 2, 2 of 6
    assert program.ask("P(Dir)")["a"] == pytest.approx(6 / 12, abs=1e-12)
    assert program.ask("P(Prox | Dir=a)")[1] == pytest.approx(2 / 6, abs=1e-12)
    bad = bprog_cli("learn", "spec.yaml", "--data", "log.csv", "--rename", "dir", cwd=tmp_path)
    assert bad.returncode == 2 and "--rename: expected OLD=NEW" in bad.stderr
