"""``bprog ask --likelihood``: soft evidence on the command line, equal to Python's ``likelihood=`` and to an oracle.

The oracle enumerates every configuration of the sprinkler program in log
space: sum of the terms' log tables, plus the log weights, conditioned on
the hard evidence and normalised with logsumexp.
"""

from __future__ import annotations

import csv
import itertools
import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.special import logsumexp

import bprog
from conftest import ROOT

SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
CLOUDY = {"yes": 0.9, "no": 0.1}
SPRINKLED = {"no": 0.3, "yes": 0.6}


def bprog_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bprog.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)


def oracle(program, target: str, hard: dict[str, str], soft: dict[str, dict[str, float]]) -> np.ndarray:
    """P(target | hard, soft) by enumerating the joint in log space."""
    names = list(program.variables)
    target_var = program.variable(target)
    logs = np.full(target_var.card, -np.inf)
    for combo in itertools.product(*(range(program.variable(n).card) for n in names)):
        at = dict(zip(names, combo))
        if any(at[n] != program.variable(n).index(v) for n, v in hard.items()):
            continue
        log_p = sum(float(t.log_table[tuple(at[v.name] for v in t.scope.variables)]) for t in program.terms)
        for n, weights in soft.items():
            weight = weights.get(program.variable(n).values[at[n]], 0.0)
            log_p += np.log(weight) if weight > 0 else -np.inf
        logs[at[target]] = np.logaddexp(logs[at[target]], log_p)
    return np.exp(logs - logsumexp(logs))


def probs_of(out: subprocess.CompletedProcess) -> np.ndarray:
    assert out.returncode == 0, out.stderr
    return np.array([row["p"] for row in json.loads(out.stdout)["rows"]])


def test_ask_with_likelihood_flags_equals_python_and_the_oracle():
    program = bprog.load(SPRINKLER)
    out = bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--json", "--likelihood", "Cloudy=yes:0.9,no:0.1",
                    "--likelihood", "Sprinkler=no:0.3,yes:0.6")
    soft = {"Cloudy": CLOUDY, "Sprinkler": SPRINKLED}
    python = program.ask("P(Rain | Wet=wet)", likelihood=soft).probs
    np.testing.assert_allclose(probs_of(out), python, rtol=1e-12)
    np.testing.assert_allclose(python, oracle(program, "Rain", {"Wet": "wet"}, soft), rtol=1e-12)
    plain = probs_of(bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--json"))
    assert abs(plain[1] - python[1]) > 0.01  # the soft evidence moved the answer


def test_a_json_likelihood_file_and_importance_sampling_take_the_same_soft_evidence(tmp_path):
    program = bprog.load(SPRINKLER)
    path = tmp_path / "soft.json"
    path.write_text(json.dumps({"Cloudy": CLOUDY}))
    exact = oracle(program, "Rain", {"Wet": "wet"}, {"Cloudy": CLOUDY})
    np.testing.assert_allclose(probs_of(bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--json",
                                                  "--likelihood", str(path))), exact, rtol=1e-12)
    out = bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--json", "--likelihood", str(path),
                    "--method", "importance", "--samples", "20000", "--seed", "1")
    data = json.loads(out.stdout)
    stderr = np.array([row["stderr"] for row in data["rows"]])
    assert (np.abs(probs_of(out) - exact) < 4 * stderr).all()
    assert data["samples"] == 20000 and 0 < data["effective_samples"] < 20000


def test_batch_with_a_likelihood_answers_each_row_as_python_does(tmp_path):
    program = bprog.load(SPRINKLER)
    evidence, answers = tmp_path / "evidence.csv", tmp_path / "answers.csv"
    evidence.write_text("Wet\nwet\ndry\nwet\n")
    out = bprog_cli("ask", SPRINKLER, "P(Rain | Wet)", "--batch", str(evidence), "--out", str(answers),
                    "--likelihood", "Cloudy=yes:0.9,no:0.1", "--quiet")
    assert out.returncode == 0, out.stderr
    with answers.open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == ["Rain=no", "Rain=yes"] and len(rows) == 4
    for wet, row in zip(["wet", "dry", "wet"], rows[1:]):
        want = oracle(program, "Rain", {"Wet": wet}, {"Cloudy": CLOUDY})
        np.testing.assert_allclose([float(x) for x in row], want, rtol=1e-12)


@pytest.mark.parametrize("given,message", [
    ("Cloudy=yes:0.9,nope:0.1", "--likelihood 'Cloudy=yes:0.9,nope:0.1': 'nope' is not a value of Cloudy; "
                                "valid: no, yes"),
    ("Cloudx=yes:1", "--likelihood 'Cloudx=yes:1': unknown variable 'Cloudx'"),
    ("Cloudy=yes:x", "--likelihood 'Cloudy=yes:x': the weight of yes must be a number, got 'x'"),
    ("Cloudy=yes:0,no:0", "--likelihood 'Cloudy=yes:0,no:0': likelihood for Cloudy: the weights are all zero"),
    ("Cloudy=yes:-1", "likelihood for Cloudy: weights must be finite and non-negative"),
    ("Cloudy", "--likelihood 'Cloudy': expected VAR=LABEL:WEIGHT,LABEL:WEIGHT or a FILE.json"),
])
def test_a_bad_likelihood_flag_is_one_located_line_and_exit_2(given, message):
    out = bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--likelihood", given)
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and message in out.stderr, out.stderr


def test_a_bad_likelihood_file_names_the_file_and_line(tmp_path):
    path = tmp_path / "soft.json"
    path.write_text('{\n  "Cloudy": {"yes": 0.9, "no": 0.1},\n  "Sprinkler": {"on": 1}\n}\n')
    out = bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--likelihood", str(path))
    assert out.returncode == 2 and out.stderr == f"bprog: {path}: line 3: 'on' is not a value of Sprinkler; " \
                                                 "valid: no, yes\n"
    path.write_text('{\n  "Cloudy": {"yes": 0.9,\n}\n')
    out = bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--likelihood", str(path), "--likelihood", "Rain=no:1")
    assert out.returncode == 2 and out.stderr.startswith(f"bprog: {path}: line 3, column 1: not JSON")
    path.write_text(json.dumps({"Cloudy": CLOUDY}))
    out = bprog_cli("ask", SPRINKLER, "P(Rain | Wet=wet)", "--likelihood", str(path), "--likelihood",
                    "Cloudy=yes:1")
    assert out.returncode == 2 and "soft evidence for Cloudy is given twice" in out.stderr
