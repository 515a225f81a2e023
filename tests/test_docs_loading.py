"""docs/loading.md: its Python example holds (a cached load is the same program; an edited spec is rebuilt)."""

from __future__ import annotations

from conftest import ROOT
from docrunner import run_doc


def test_loading_doc_examples_run(tmp_path, monkeypatch):
    (tmp_path / "specs").symlink_to(ROOT / "specs")
    monkeypatch.setenv("BPROG_CACHE_DIR", str(tmp_path / "unused"))  # restored after: the example sets its own
    assert run_doc(ROOT / "docs" / "loading.md", tmp_path) == 1
