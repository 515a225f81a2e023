"""bprog ask --batch: every row of an evidence file, answered in chunks, equal to Question.batch on the same rows."""

from __future__ import annotations

import csv
import itertools
import subprocess
import sys
from concurrent.futures import Executor, Future
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.engine.oracle import enumerate_answer
from bprog.scale import SerialExecutor
from bprog.scale.batch import CHUNK_VALUES, answer_file, batch_task, chunk_rows_for

from conftest import ROOT

SPRINKLER = ROOT / "specs" / "examples" / "sprinkler.yaml"
QUESTION = "P(Rain Sprinkler | Wet Cloudy)"


def bprog_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bprog.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120)


def evidence_rows(n: int, seed: int = 0) -> list[tuple[str, str]]:
    rng = np.random.default_rng(seed)
    return [(("dry", "wet")[a], ("no", "yes")[b]) for a, b in rng.integers(0, 2, size=(n, 2))]


def write_evidence(path: Path, rows, header=("Wet", "Cloudy", "note")) -> Path:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(header)
        writer.writerows([(*row, f"n{k}") for k, row in enumerate(rows)] if len(header) == 3 else rows)
    return path


def read_answers(path: Path) -> tuple[list[str], list[list[str]]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def test_batch_answers_equal_question_batch_bit_for_bit_in_input_order(tmp_path):
    rows = evidence_rows(101)
    evidence = write_evidence(tmp_path / "ev.csv", rows)
    program = bprog.load(SPRINKLER)
    task = batch_task(program, SPRINKLER, QUESTION)
    count = answer_file(program, task, evidence, tmp_path / "out.csv", SerialExecutor(), chunk_rows=7)  # 15 chunks
    header, out = read_answers(tmp_path / "out.csv")
    assert count == 101 and len(out) == 101
    # one column per Search configuration, row-major over the searched domains
    assert header == ["Rain=no Sprinkler=no", "Rain=no Sprinkler=yes", "Rain=yes Sprinkler=no",
                      "Rain=yes Sprinkler=yes"]
    expected = program.question(("Rain", "Sprinkler"), ("Wet", "Cloudy"), tabulate=False).batch(
        {"Wet": np.array([r[0] for r in rows]), "Cloudy": np.array([r[1] for r in rows])})
    got = np.array([[float(x) for x in row] for row in out])
    assert np.array_equal(got, expected)  # exact: the text reads back as the same floats
    assert all(repr(float(x)) == x for row in out for x in row)  # and is Python's shortest round-tripping text
    for k in (0, 50, 100):  # and the answers are right, against brute-force enumeration
        oracle = enumerate_answer(program, ["Rain", "Sprinkler"], {"Wet": rows[k][0], "Cloudy": rows[k][1]})
        np.testing.assert_allclose(got[k], oracle.reshape(-1), rtol=1e-12)


def test_keep_columns_echoes_the_known_columns_and_a_numeric_variable_round_trips(tmp_path):
    spec = tmp_path / "num.yaml"
    spec.write_text("program: num\nvariables:\n  A: {range: [1, 3]}\n  B: [lo, hi]\n"
                    "decomposition: [P(A), P(B | A)]\nforms:\n  P(A): {table: [0.2, 0.3, 0.5]}\n"
                    "  P(B | A): {table: {1: [0.9, 0.1], 2: [0.5, 0.5], 3: [0.25, 0.75]}}\n")
    (tmp_path / "ev.csv").write_text("A\n3\n1\n2\n3\n")
    done = bprog_cli("ask", "num.yaml", "P(B | A)", "--batch", "ev.csv", "--out", "out.csv", "--keep-columns",
                     "--workers", "1", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "answered 4 rows -> out.csv\n"
    header, rows = read_answers(tmp_path / "out.csv")
    assert header == ["A", "B=lo", "B=hi"] and [r[0] for r in rows] == ["3", "1", "2", "3"]
    expected = bprog.load(spec).question(("B",), ("A",), tabulate=False).batch({"A": np.array([3, 1, 2, 3])})
    assert np.array_equal(np.array([[float(x) for x in r[1:]] for r in rows]), expected)
    np.testing.assert_allclose(expected, [[0.25, 0.75], [0.9, 0.1], [0.5, 0.5], [0.25, 0.75]], rtol=1e-12)


def test_a_bad_row_names_file_line_and_column_and_leaves_no_output(tmp_path):
    rows = evidence_rows(30)
    rows[22] = ("wet", "maybe")
    write_evidence(tmp_path / "ev.csv", rows)
    done = bprog_cli("ask", str(SPRINKLER), QUESTION, "--batch", "ev.csv", "--out", "out.csv", "--workers", "1",
                     cwd=tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr == "bprog: ev.csv:24: column Cloudy: 'maybe' is not a value of Cloudy; valid: no, yes\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ev.csv"]  # no answers, no temporary file


def test_an_impossible_row_is_located_too(tmp_path):
    spec = tmp_path / "det.yaml"
    spec.write_text("program: det\nvariables:\n  A: [x, y]\n  B: [x, y]\ndecomposition: [P(A), P(B | A)]\n"
                    "forms:\n  P(A): {table: [0.5, 0.5]}\n  P(B | A): {table: {x: [1.0, 0.0], y: [0.0, 1.0]}}\n")
    (tmp_path / "ev.csv").write_text("B\nx\ny\n\ny\n")
    program = bprog.load(spec)
    task = batch_task(program, spec, "P(A | B)")
    answer_file(program, task, tmp_path / "ev.csv", tmp_path / "ok.csv", SerialExecutor())
    assert (tmp_path / "ok.csv").read_text() == "A=x,A=y\n1.0,0.0\n0.0,1.0\n0.0,1.0\n"
    spec.write_text(spec.read_text().replace("y: [0.0, 1.0]", "y: [1.0, 0.0]"))  # now B=y is impossible
    program = bprog.load(spec)
    with pytest.raises(bprog.EvidenceError, match=r"ev.csv:3: impossible evidence: P\(B=y\) = 0"):
        answer_file(program, batch_task(program, spec, "P(A | B)"), tmp_path / "ev.csv", tmp_path / "no.csv",
                    SerialExecutor())
    assert not (tmp_path / "no.csv").exists()


class Counting(Executor):
    """Runs tasks serially, and counts how many results were submitted and not yet taken."""

    def __init__(self) -> None:
        self.outstanding = 0
        self.most = 0
        self.rows_per_chunk: list[int] = []

    def submit(self, fn, /, *args, **kwargs) -> Future:
        self.rows_per_chunk.append(args[1].rows)
        self.outstanding += 1
        self.most = max(self.most, self.outstanding)
        future: Future = Future()
        future.set_result(fn(*args, **kwargs))
        future.add_done_callback(lambda f: None)
        taken = future.result

        def result(timeout=None):
            self.outstanding -= 1
            return taken(timeout)

        future.result = result  # type: ignore[method-assign]
        return future


def test_memory_is_bounded_by_the_window_and_chunk_size_not_the_file_length(tmp_path):
    evidence = write_evidence(tmp_path / "ev.csv", evidence_rows(400))
    program = bprog.load(SPRINKLER)
    task = batch_task(program, SPRINKLER, QUESTION)
    counting = Counting()
    answer_file(program, task, evidence, tmp_path / "out.csv", counting, window=3, chunk_rows=10)
    assert len(counting.rows_per_chunk) == 40 and max(counting.rows_per_chunk) == 10
    assert counting.most == 3  # never more than the window in flight, however long the file
    # a chunk holds at most CHUNK_VALUES answer values, whatever the number of Search configurations
    wide = bprog.load(ROOT / "specs" / "examples" / "diagnosis.yaml")
    names = list(wide.variables)
    cards = [wide.variables[n].card for n in names]
    for k in range(1, len(names)):
        configs = int(np.prod(cards[:k]))
        wide_task = batch_task(wide, wide.source, f"P({' '.join(names[:k])} | {names[-1]})")
        assert chunk_rows_for(wide, wide_task) * configs <= max(CHUNK_VALUES, configs)


@pytest.mark.parametrize("args,message", [
    (("--batch", "ev.csv"), "--batch needs --out ANSWERS.csv"),
    (("--workers", "2"), "--out, --keep-columns, --quiet, --workers, --scheduler and --connect-timeout go with "
                         "--batch EVIDENCE.csv"),
    (("--batch", "ev.csv", "--out", "o.csv", "--best"), "--batch answers exactly"),
    (("--batch", "missing.csv", "--out", "o.csv"), "missing.csv: no such file"),
    (("--batch", "ev.csv", "--out", "nofolder/o.csv"), "nofolder/o.csv: cannot write: the folder nofolder does not exist"),
])
def test_batch_argument_errors_are_one_line(tmp_path, args, message):
    write_evidence(tmp_path / "ev.csv", evidence_rows(3))
    done = bprog_cli("ask", str(SPRINKLER), QUESTION, *args, cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1


def test_a_question_with_known_values_is_refused_for_batch(tmp_path):
    write_evidence(tmp_path / "ev.csv", evidence_rows(3))
    done = bprog_cli("ask", str(SPRINKLER), "P(Rain | Wet=wet Cloudy)", "--batch", "ev.csv", "--out", "o.csv",
                     cwd=tmp_path)
    assert done.returncode == 2
    assert "write the question without values (e.g. P(Rain | Wet Cloudy)); given a value: Wet" in done.stderr


def test_batch_on_local_workers_writes_the_same_file_as_serially(tmp_path):
    write_evidence(tmp_path / "ev.csv", evidence_rows(500, seed=3))
    for workers in ("1", "2"):
        done = bprog_cli("ask", str(SPRINKLER), QUESTION, "--batch", "ev.csv", "--out", f"out{workers}.csv",
                         "--keep-columns", "--workers", workers, cwd=tmp_path)
        assert done.returncode == 0, done.stderr
    assert (tmp_path / "out1.csv").read_bytes() == (tmp_path / "out2.csv").read_bytes()
    header, rows = read_answers(tmp_path / "out2.csv")
    assert header[:2] == ["Wet", "Cloudy"] and len(rows) == 500
    assert [tuple(r[:2]) for r in rows] == evidence_rows(500, seed=3)


def test_configurations_are_named_row_major():
    program = bprog.load(SPRINKLER)
    task = batch_task(program, SPRINKLER, "P(Sprinkler Rain | Wet)")
    from bprog.scale.batch import answer_columns

    assert answer_columns(program, task) == [f"Sprinkler={s} Rain={r}" for s, r in
                                             itertools.product(("no", "yes"), ("no", "yes"))]
