"""bprog learn --missing em as a user runs it (a subprocess), its REPL twin, and its one-line refusals."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.learn.em import EMSettings, em
from bprog.repl import Options, Session, Streams, default_table, run_lines
from test_learn_cli import bprog_cli

SPEC = """
program: flu
variables:
  Season: [winter, summer]
  Flu: [no, yes]
  Fever: [no, yes]
decomposition: [P(Season), P(Flu | Season), P(Fever | Flu)]
forms:
  P(Season): {learn: {form: table}}
  P(Flu | Season): {learn: {form: table, prior: none}}
  P(Fever | Flu): {learn: {form: table, prior: none}}
"""
LOG = ("Season,Flu,Fever\nwinter,yes,yes\nwinter,,yes\nsummer,no,no\nsummer,NA,no\nwinter,yes,?\n"
       "summer,no,yes\nwinter,no,no\n,yes,yes\n")
LATENT = """
variables: {H: [a, b], X: [0, 1], Y: [0, 1], Z: [0, 1]}
decomposition: [P(H), P(X | H), P(Y | H), P(Z | H)]
forms:
  P(H): {learn: {form: table, prior: none}}
  P(X | H): {learn: {form: table, prior: none}}
  P(Y | H): {learn: {form: table, prior: none}}
  P(Z | H): {learn: {form: table, prior: none}}
"""


@pytest.fixture
def work(tmp_path: Path) -> Path:
    (tmp_path / "flu.yaml").write_text(SPEC)
    (tmp_path / "log.csv").write_text(LOG)
    (tmp_path / "latent.yaml").write_text(LATENT)
    rng = np.random.default_rng(0)
    h = rng.random(300) < 0.5
    rows = ["X,Y,Z"] + [",".join(str(int(rng.random() < (0.85 if k else 0.2))) for _ in range(3)) for k in h]
    (tmp_path / "xyz.csv").write_text("\n".join(rows) + "\n")
    return tmp_path


def test_missing_em_writes_the_spec_the_api_learns_and_a_climbing_trace(work):
    done = bprog_cli("learn", "flu.yaml", "--data", "log.csv", "--missing", "em", "--em-tol", "1e-10",
                     "--out", "learned.yaml", "--trace", "trace.csv", cwd=work)
    assert done.returncode == 0, done.stderr
    api = em(bprog.load(work / "flu.yaml"), work / "log.csv", settings=EMSettings(tol=1e-10))
    summary = api.summary
    assert done.stdout.splitlines() == [
        "learned P(Season) (table, prior laplace, unseen uniform): 8 rows",
        "learned P(Flu | Season) (table, prior none, unseen uniform): 8 rows",
        "learned P(Fever | Flu) (table, prior none, unseen uniform): 8 rows",
        f"EM: (4 missing cells): {summary.iterations} iterations, final log-likelihood {summary.loglik:.6f}, "
        "converged (relative change < 1e-10)", "wrote learned.yaml"]
    learned = bprog.load(work / "learned.yaml")
    for a, b in zip(learned.terms, api.program.terms):
        np.testing.assert_allclose(a.probs, b.probs, rtol=0, atol=1e-15)
    text = (work / "learned.yaml").read_text()
    assert f"# by EM (4 missing cells): {summary.iterations} iterations, final log-likelihood" in text
    assert "# learned (table, prior none, unseen uniform) from log.csv: 8 rows" in text
    trace = list(csv.reader(io.StringIO((work / "trace.csv").read_text())))
    assert trace[0] == ["iteration", "loglik", "objective", "restart"]
    objective = [float(r[2]) for r in trace[1:]]
    assert [int(r[0]) for r in trace[1:]] == list(range(1, summary.iterations + 1))
    assert (np.diff(objective) >= -1e-12).all() and float(trace[-1][1]) == summary.loglik


def test_an_empty_cell_without_em_names_the_option(work):
    done = bprog_cli("learn", "flu.yaml", "--data", "log.csv", "--out", "learned.yaml", cwd=work)
    assert done.returncode == 2 and not (work / "learned.yaml").exists()
    assert done.stderr.splitlines() == [
        "bprog: log.csv:9: column Season: empty cell; Season takes winter, summer (to learn through missing cells: "
        "bprog learn --missing em, or bprog.learn(..., missing='em'))"]  # P(Season) is learned first


def test_latent_from_the_command_line_with_restarts(work):
    done = bprog_cli("learn", "latent.yaml", "--data", "xyz.csv", "--missing", "em", "--latent", "H",
                     "--restarts", "3", "--seed", "1", "--out", "learned.yaml", "--trace", "t.csv", cwd=work)
    assert done.returncode == 0, done.stderr
    learned = bprog.load(work / "learned.yaml")
    p_one = sorted(learned.terms[1].probs[:, 1])
    assert p_one == pytest.approx([0.2, 0.85], abs=0.12)  # 300 rows
    restarts = {line.split(",")[3] for line in (work / "t.csv").read_text().splitlines()[1:]}
    assert restarts == {"0", "1", "2"}
    assert "latent H, best of 3 restarts" in done.stdout


@pytest.mark.parametrize("args, message", [
    (["latent.yaml", "--data", "xyz.csv", "--missing", "em", "--latent", "X"],
     "bprog: xyz.csv: latent 'X' has a column in the data; a latent variable is one that is never observed "
     "(drop --latent X, or learn through its missing cells)"),
    (["latent.yaml", "--data", "xyz.csv", "--missing", "em", "--latent", "Q"],
     "bprog: latent 'Q' is not a variable of program 'latent'; variables: H, X, Y, Z"),
    (["latent.yaml", "--data", "xyz.csv", "--missing", "em", "--latent", "H", "--term", "P(H)"],
     "bprog: the terms learned (P(H)) read no column, only latent H; learn them with terms that read the data"),
    (["flu.yaml", "--data", "log.csv", "--missing", "em", "--latent", "Season", "--term", "Fever"],
     "bprog: latent 'Season' is read by none of the terms learned (P(Fever | Flu)); there is nothing to learn "
     "about it"),
    (["flu.yaml", "--data", "blank.csv", "--missing", "em"],
     "bprog: blank.csv: every cell of Season, Flu, Fever is missing in every row; there is nothing to learn from"),
    (["flu.yaml", "--data", "log.csv", "--latent", "Flu"], "bprog: --latent goes with --missing em"),
    (["flu.yaml", "--data", "log.csv", "--missing", "em", "--restarts", "0"],
     "bprog: EM: restarts must be a whole number >= 1, got 0"),
])
def test_bad_em_input_is_one_located_line_exit_2_and_no_output(work, args, message):
    (work / "blank.csv").write_text("Season,Flu,Fever\n,,\nNA,?,\n")
    done = bprog_cli("learn", *args, "--out", "learned.yaml", "--trace", "t.csv", cwd=work)
    assert (done.returncode, done.stderr.splitlines()) == (2, [message])
    assert not (work / "learned.yaml").exists() and not (work / "t.csv").exists()


def test_the_repl_learns_through_missing_cells_as_the_command_does(work, monkeypatch):
    monkeypatch.chdir(work)
    session = Session(options=Options())
    out, err = io.StringIO(), io.StringIO()
    run_lines(session, default_table(), ["load latent.yaml\n", "learn from xyz.csv missing em latent H\n"],
              Streams(out, err))
    assert err.getvalue() == ""
    api = em(bprog.load("latent.yaml"), "xyz.csv", settings=EMSettings(latent=("H",)))
    assert out.getvalue().splitlines()[-1] == f"EM: (latent H): {api.summary.iterations} iterations, final " \
        f"log-likelihood {api.summary.loglik:.6f}, converged (relative change < 1e-06)"
    for a, b in zip(session.program.terms, api.program.terms):
        assert np.array_equal(a.probs, b.probs)
    run_lines(session, default_table(), ["learn from xyz.csv latent H\n"], Streams(out, err))
    assert "latent goes with missing em" in err.getvalue()


def test_chunks_past_the_memory_limit_go_to_disk_and_give_the_same_result(work, monkeypatch):
    import importlib

    from bprog.commands.learn_em import learn_em_files
    from bprog.files import FilePolicy

    em_module = importlib.import_module("bprog.learn.em")
    program = bprog.load(work / "flu.yaml")
    settings = EMSettings(chunk_rows=3, tol=1e-10)
    kept = learn_em_files(program, None, [str(work / "log.csv")], FilePolicy(), settings)
    monkeypatch.setattr(em_module, "SPILL_CELLS", 10)  # past 10 cells: on disk
    spilled_data = []
    real_em = em_module.em
    monkeypatch.setattr(em_module, "em", lambda p, data, *rest: spilled_data.append(data) or real_em(p, data, *rest))
    spilled = learn_em_files(program, None, [str(work / "log.csv")], FilePolicy(), settings)
    assert [type(c).__name__ for c in spilled_data[0].chunks] == ["ndarray", "memmap", "memmap"]
    assert spilled.trace == kept.trace
    for a, b in zip(kept.program.terms, spilled.program.terms):
        assert np.array_equal(a.probs, b.probs)
