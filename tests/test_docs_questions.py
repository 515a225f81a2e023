"""docs/questions.md: every example runs and every command prints what the doc shows."""

from __future__ import annotations

from conftest import ROOT
from docrunner import run_doc

DOC = ROOT / "docs" / "questions.md"


def test_doc_examples_run(tmp_path):
    assert run_doc(DOC, tmp_path) >= 12
