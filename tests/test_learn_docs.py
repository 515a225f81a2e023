"""docs/learning.md runs: its >>> examples as doctests, its $ commands as subprocesses, outputs compared."""

from __future__ import annotations

import doctest
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from docrunner import repository_state

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "learning.md"
CONSOLE = re.compile(r"```console\n(.*?)```", re.S)


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """The repository root, where a reader runs the examples; the page's /tmp/ is this test's own folder."""
    monkeypatch.chdir(ROOT)
    return tmp_path


def on_page(text: str, scratch: Path) -> str:
    """The page's text with its /tmp/ standing for ``scratch``."""
    return text.replace("/tmp/", f"{scratch}/")


def console_examples(text: str) -> list[tuple[str, str]]:
    """(command, expected output) for each ``$ command`` line of the console blocks."""
    examples = []
    for block in CONSOLE.findall(text):
        for chunk in re.split(r"^\$ ", block, flags=re.M)[1:]:
            command, _, output = chunk.partition("\n")
            examples.append((command, output))
    return examples


def test_python_examples(workdir):
    text = on_page(DOC.read_text(), workdir)
    test = doctest.DocTestParser().get_doctest(text, {}, DOC.name, str(DOC), 0)
    assert len(test.examples) > 20
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test, out=lambda message: pytest.fail(message, pytrace=False))
    assert runner.failures == 0


def test_console_examples(workdir):
    examples = console_examples(DOC.read_text())
    assert len(examples) == 8
    before = repository_state()
    for command, expected in examples:
        argv = shlex.split(on_page(command, workdir))
        assert argv[0] == "bprog"
        done = subprocess.run([sys.executable, "-m", "bprog.cli", *argv[1:]], cwd=ROOT, text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        assert done.stdout.replace(f"{workdir}/", "/tmp/") == expected, f"$ {command}"
    assert repository_state() == before  # the examples wrote under /tmp/ only
