"""bprog learn from many files in parallel: the learned spec is the serial one, to the bit."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.data import iter_csv
from bprog.learn import learning
from bprog.writing import dump_spec
from bprog.scale import SerialExecutor
from bprog.scale.learn import expand_data, learn_files

from conftest import ROOT, bprog_cli

ROBOT = ROOT / "specs" / "examples" / "robot.yaml"
LAG = ("--lag", "9", "--state", "Dir", "Prox", "--action", "Rot", "--segment", "run")



@pytest.fixture
def logs(tmp_path: Path) -> Path:
    """The robot example's exploration series cut into five log files (named so that sorted order is not
    the order of creation), beside a copy of the robot spec and its sensor data."""
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "sensor.csv").write_text((ROOT / "specs/examples/data/sensor.csv").read_text())
    (tmp_path / "robot.yaml").write_text(ROBOT.read_text())
    with open(ROOT / "specs/examples/data/exploration.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    (tmp_path / "logs").mkdir()
    for k, name in enumerate(["d", "b", "e", "a", "c"]):
        with open(tmp_path / "logs" / f"{name}.csv", "w", newline="") as f:
            csv.writer(f).writerows([header, *body[k * 1700:(k + 1) * 1700 + 37 * k]])
    return tmp_path


def test_parallel_learn_equals_serial_learn_bit_for_bit(logs):
    serial = bprog_cli("learn", "robot.yaml", "--data", "logs/*.csv", *LAG, "--out", "serial.yaml", "--workers", "1",
                       cwd=logs)
    parallel = bprog_cli("learn", "robot.yaml", "--data", "logs/*.csv", *LAG, "--out", "parallel.yaml",
                         "--workers", "2", cwd=logs)
    assert serial.returncode == 0 and parallel.returncode == 0, serial.stderr + parallel.stderr
    assert (logs / "serial.yaml").read_bytes() == (logs / "parallel.yaml").read_bytes()
    assert serial.stdout.replace("serial", "parallel") == parallel.stdout


def test_a_glob_is_its_files_in_sorted_path_order(logs):
    files = expand_data([str(logs / "logs" / "*.csv"), str(logs / "robot.yaml")])
    assert [Path(f).name for f in files] == ["a.csv", "b.csv", "c.csv", "d.csv", "e.csv", "robot.yaml"]
    with pytest.raises(bprog.DataError, match=r"--data '.*nothing\*.csv': no file matches the pattern"):
        expand_data([str(logs / "nothing*.csv")])
    by_glob = bprog_cli("learn", "robot.yaml", "--data", "logs/*.csv", *LAG, "--workers", "1", cwd=logs)
    named = bprog_cli("learn", "robot.yaml", *(a for n in "abcde" for a in ("--data", f"logs/{n}.csv")), *LAG,
                      cwd=logs)
    assert by_glob.returncode == 0 and named.returncode == 0, by_glob.stderr + named.stderr
    # the same spec but for its header line, which names the data as given
    assert by_glob.stdout.split("\n", 1)[1] == named.stdout.split("\n", 1)[1]


def test_lagged_records_pair_samples_within_a_file_never_across_two(tmp_path):
    (tmp_path / "pred.yaml").write_text(
        "program: pred\nvariables:\n  S: {range: [0, 3]}\n  A: {range: [0, 1]}\n  S_next: {like: S}\n"
        "decomposition: [P(S), P(A), P(S_next | S A)]\n"
        "forms: {P(S): uniform, P(A): uniform, 'P(S_next | S A)': {learn: {form: table, prior: none}}}\n")
    (tmp_path / "one.csv").write_text("S,A\n0,1\n1,1\n2,1\n")
    (tmp_path / "two.csv").write_text("S,A\n3,1\n0,1\n")
    (tmp_path / "joined.csv").write_text("S,A\n0,1\n1,1\n2,1\n3,1\n0,1\n")
    lag = ("--lag", "1", "--state", "S", "--action", "A")
    apart = bprog_cli("learn", "pred.yaml", "--data", "one.csv", "--data", "two.csv", *lag, "--out", "apart.yaml",
                      "--workers", "2", cwd=tmp_path)
    joined = bprog_cli("learn", "pred.yaml", "--data", "joined.csv", *lag, "--out", "joined.yaml", cwd=tmp_path)
    assert apart.returncode == 0 and joined.returncode == 0, apart.stderr + joined.stderr
    assert "3 rows" in apart.stdout  # (0,1), (1,2) in one.csv; (3,0) in two.csv
    assert "4 rows" in joined.stdout  # joined, the pair (2, 3) spans the two files' seam
    learned = bprog.load(tmp_path / "apart.yaml")
    assert learned.ask("P(S_next | S=3 A=1)")[0] == 1.0
    row = learned.ask("P(S_next | S=2 A=1)")  # never seen within a file: uniform
    assert [row[v] for v in range(4)] == [0.25] * 4
    assert bprog.load(tmp_path / "joined.yaml").ask("P(S_next | S=2 A=1)")[3] == 1.0


def _read_in_small_batches(session, path, lag):
    """A file reader that cuts each file into batches of 50 rows (as a big file is cut into chunks)."""
    for chunk in iter_csv(path, session.raw_columns(), chunk_lines=50):
        session = session.update(chunk)
    return session


GAUSSIAN = """program: g
variables:
  C: [a, b]
  X: {values: [0.1, 0.7, 1.3, 2.9, 3.3, 4.1, 5.7, 6.1]}
decomposition: [P(C), P(X | C)]
forms:
  P(C): uniform
  P(X | C): {learn: {form: gaussian}}
"""


def test_merging_keeps_every_batch_apart_so_many_batch_files_add_up_as_serially(tmp_path):
    # Float sums are not associative: adding a file's batches one by one to the running total is not the same
    # as adding the file's total. The merge adds every batch in order, as a serial learn does.
    (tmp_path / "g.yaml").write_text(GAUSSIAN)
    program = bprog.load(tmp_path / "g.yaml")
    rng = np.random.default_rng(11)
    values = [0.1, 0.7, 1.3, 2.9, 3.3, 4.1, 5.7, 6.1]
    files = []
    for k in range(3):
        path = tmp_path / f"s{k}.csv"
        rows = zip(rng.integers(0, 2, 230), rng.integers(0, 8, 230))
        path.write_text("C,X\n" + "".join(f"{'ab'[c]},{values[x]}\n" for c, x in rows))
        files.append(str(path))
    serial = learning(program)
    for path in files:
        serial = _read_in_small_batches(serial, path, None)
    parallel = learn_files(learning(program), str(tmp_path / "g.yaml"), None, files, None, _read_in_small_batches,
                           SerialExecutor())
    (a,), (b,) = serial.terms, parallel.terms
    assert a.sources == b.sources and len(a.sources) == 15  # 5 batches a file
    for name in ("count", "sums", "outer"):
        assert np.array_equal(getattr(a.stats, name), getattr(b.stats, name))
    assert dump_spec(serial.finalize()) == dump_spec(parallel.finalize())
    # what the test guards against: merging each file's total instead gives other bits
    by_file = learning(program)
    for path in files:
        by_file = by_file.merge(_read_in_small_batches(learning(program), path, None))
    assert not np.array_equal(by_file.terms[0].stats.sums, a.stats.sums)
