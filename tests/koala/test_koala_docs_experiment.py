"""docs/koala-experiment.md: its commands print what it shows, its Python examples hold."""

from __future__ import annotations

from conftest import ROOT
from docrunner import run_doc


def test_experiment_doc_examples_run(tmp_path):
    assert run_doc(ROOT / "docs" / "koala-experiment.md", tmp_path) >= 4
