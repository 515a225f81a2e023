"""docs/spec-language.md: every example loads, and every command prints what the doc shows."""

from __future__ import annotations

import warnings

from conftest import ROOT
from docrunner import blocks, run_doc

import bprog

DOC = ROOT / "docs" / "spec-language.md"


def test_doc_examples_run(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert run_doc(DOC, tmp_path) >= 15


def test_every_yaml_example_is_a_valid_spec_except_the_broken_one(tmp_path):
    specs = [b for b in blocks(DOC.read_text()) if b.lang == "yaml"]
    assert len(specs) >= 6
    for block in specs:
        name = block.text.splitlines()[0].split(":", 1)[1].strip()
        if name == "/tmp/broken.yaml":
            continue
        bprog.read_spec(block.text, name)
