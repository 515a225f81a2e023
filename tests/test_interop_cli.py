"""bprog convert and bprog ask on network files, as a user runs them; and docs/interop.md, run as written."""

from __future__ import annotations

import doctest
import json
import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.cli import main
from bprog.api import load_any
from conftest import bprog_cli
from docrunner import repository_state

REASON = "needs the optional extra: pip install 'bprog[interop]'"
with warnings.catch_warnings():  # pyAgrum's SWIG layer warns on import (and crashes if that is an error)
    warnings.filterwarnings("ignore", r"builtin type \w+ has no __module__", DeprecationWarning)
    pytest.importorskip("pyagrum", reason=REASON)
    pytest.importorskip("pgmpy", reason=REASON)

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "interop.md"
BIN = Path(sys.executable).parent



def test_convert_writes_a_spec_that_loads_with_the_same_tables(tmp_path):
    network = bprog.example_network("alarm")
    done = bprog_cli("convert", str(network), "--out", "alarm.yaml", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip() == "alarm.yaml: 37 variables, 37 terms"
    text = (tmp_path / "alarm.yaml").read_text()
    assert text.startswith("# converted from alarm.bif.gz by bprog convert\nprogram: alarm\n")
    spec, original = bprog.load(tmp_path / "alarm.yaml"), load_any(network)
    assert spec.variables == original.variables
    for a, b in zip(spec.terms, original.terms):
        assert a.scope == b.scope and np.array_equal(a.probs, b.probs)  # floats written with repr: exact


def test_ask_answers_on_a_network_file_directly(tmp_path):
    done = bprog_cli("ask", str(bprog.example_network("alarm")), "P(HYPOVOLEMIA | HRBP=HIGH CVP=LOW)", "--json",
                     cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout)
    assert answer["known"] == {"HRBP": "HIGH", "CVP": "LOW"}
    assert [row["HYPOVOLEMIA"] for row in answer["rows"]] == ["TRUE", "FALSE"]
    assert answer["rows"][0]["p"] == pytest.approx(0.1158027, abs=1e-7)


def test_errors_are_one_line_without_traceback(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.bif").write_text("network x {")
    assert main(["ask", "bad.bif", "P(A)"]) == 2
    assert capsys.readouterr().err == "bprog: bad.bif: no variables in this network\n"
    assert main(["convert", "missing.xdsl"]) == 2
    assert capsys.readouterr().err == "bprog: missing.xdsl: no such file\n"


def test_convert_refuses_names_a_spec_cannot_write(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "odd.bif").write_text(
        "network odd {}\nvariable my-var { type discrete [ 2 ] { a, b }; }\n"
        "probability ( my-var ) { table 0.5, 0.5; }\n")
    assert main(["convert", "odd.bif"]) == 2
    assert "letters, digits and _ only; cannot write 'my-var'" in capsys.readouterr().err


def test_convert_prints_the_spec_without_out(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["convert", str(bprog.example_network("cancer"))]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("# converted from cancer.bif.gz by bprog convert\nprogram: cancer\n")
    assert bprog.read_spec(printed).variables == load_any(bprog.example_network("cancer")).variables


# -- the documentation, run as written ------------------------------------------
def console_examples(text: str) -> list[list[tuple[str, str]]]:
    """Each ```console block holding '$ ' commands, as (command, expected output) pairs."""
    blocks = []
    for body in re.findall(r"```console\n(.*?)```", text, flags=re.S):
        pairs: list[tuple[str, list[str]]] = []
        for line in body.splitlines():
            if line.startswith("$ "):
                pairs.append((line[2:], []))
            elif pairs:
                pairs[-1][1].append(line)
        if pairs:
            blocks.append([(command, "\n".join(lines)) for command, lines in pairs])
    return blocks


def test_the_console_examples_print_what_the_doc_shows(tmp_path):
    env = {**os.environ, "PATH": f"{BIN}{os.pathsep}{os.environ['PATH']}"}
    before = repository_state()
    for block in console_examples(DOC.read_text()):
        marker = "@@next-command@@"
        script = "\n".join(f"echo {marker}\n{command} 2>&1" for command, _ in block)
        script = script.replace("/tmp/", f"{tmp_path}/")  # run from the root as written; /tmp/ is this test's
        done = subprocess.run(["bash", "-c", "set -e\n" + script], cwd=ROOT, env=env, capture_output=True,
                              text=True)
        assert done.returncode == 0, done.stdout + done.stderr
        outputs = done.stdout.replace(f"{tmp_path}/", "/tmp/").split(marker + "\n")[1:]
        for (command, expected), got in zip(block, outputs):
            if expected.startswith("{"):  # JSON answers: the same to rounding, whatever the engine's last bits
                assert same_json(json.loads(got), json.loads(expected)), command
            else:
                assert got.rstrip("\n") == expected, command
    assert repository_state() == before  # the examples wrote under /tmp/ only


def same_json(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        return a == pytest.approx(b, rel=1e-12, abs=1e-15)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same_json(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same_json(x, y) for x, y in zip(a, b))
    return a == b


def test_the_python_examples_run_as_doctests(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = re.sub(r"^```.*$", "", DOC.read_text(), flags=re.M)  # a fence ends an expected output
    test = doctest.DocTestParser().get_doctest(text, {}, DOC.name, str(DOC), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.attempted > 10 and result.failed == 0
