"""bprog on a real dask.distributed cluster (a scheduler and two workers on 127.0.0.1): the same bytes as serially."""

from __future__ import annotations

from pathlib import Path

from conftest import ROOT, bprog_cli
from test_scale_batch import QUESTION, SPRINKLER, evidence_rows, write_evidence
from test_scale_learn import LAG, logs  # noqa: F401  (a fixture)



def test_batch_on_the_cluster_writes_the_same_file_as_serially(tmp_path, dask_cluster):
    write_evidence(tmp_path / "ev.csv", evidence_rows(300, seed=5))
    serial = bprog_cli("ask", str(SPRINKLER), QUESTION, "--batch", "ev.csv", "--out", "serial.csv", "--workers", "1",
                       cwd=tmp_path)
    cluster = bprog_cli("ask", str(SPRINKLER), QUESTION, "--batch", "ev.csv", "--out", "cluster.csv",
                        "--scheduler", dask_cluster.address, cwd=tmp_path)
    assert serial.returncode == 0 and cluster.returncode == 0, serial.stderr + cluster.stderr
    assert (tmp_path / "serial.csv").read_bytes() == (tmp_path / "cluster.csv").read_bytes()
    assert (tmp_path / "cluster.csv").read_text().count("\n") == 301


def test_a_bad_row_on_the_cluster_is_the_same_located_error(tmp_path, dask_cluster):
    rows = evidence_rows(20)
    rows[9] = ("soaked", "no")
    write_evidence(tmp_path / "ev.csv", rows)
    done = bprog_cli("ask", str(SPRINKLER), QUESTION, "--batch", "ev.csv", "--out", "o.csv", "--scheduler",
                     dask_cluster.address, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr == "bprog: ev.csv:11: column Wet: 'soaked' is not a value of Wet; valid: dry, wet\n"
    assert not (tmp_path / "o.csv").exists()


def test_learning_on_the_cluster_equals_serial_learning_bit_for_bit(logs, dask_cluster):  # noqa: F811
    serial = bprog_cli("learn", "robot.yaml", "--data", "logs/*.csv", *LAG, "--out", "serial.yaml", "--workers", "1",
                       cwd=logs)
    cluster = bprog_cli("learn", "robot.yaml", "--data", "logs/*.csv", *LAG, "--out", "cluster.yaml",
                        "--scheduler", dask_cluster.address, cwd=logs)
    assert serial.returncode == 0 and cluster.returncode == 0, serial.stderr + cluster.stderr
    assert (logs / "serial.yaml").read_bytes() == (logs / "cluster.yaml").read_bytes()
    assert "learned P(Dir_next Prox_next | Dir Prox Rot)" in cluster.stdout
