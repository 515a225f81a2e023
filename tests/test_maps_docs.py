"""docs/operators.md: every example runs, and every command prints what the doc shows."""

from __future__ import annotations

from conftest import ROOT
from docrunner import blocks, run_doc

DOC = ROOT / "docs" / "operators.md"


def test_doc_examples_run(tmp_path):
    assert run_doc(DOC, tmp_path) >= 20


def test_the_doc_maps_are_the_example_maps_the_tests_use():
    """The runner checks each shown file against the repository's; here: the doc shows every example map."""
    shown = {b.text.splitlines()[0].split(":", 1)[1].strip() for b in blocks(DOC.read_text()) if b.lang == "yaml"
             and b.text.startswith("# file:")}
    assert {f"specs/examples/maps/{n}.yaml" for n in ("obstacle", "light", "wall", "deaf", "both", "places",
                                                      "copy")} <= shown