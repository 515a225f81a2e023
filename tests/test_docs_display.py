"""docs/display.md runs from the repository's root, and its pictures are what bprog draw writes today."""

from __future__ import annotations

import re

import pytest

import bprog
from bprog.drawing import to_svg
from bprog.graph import layout, structure_of
from conftest import ROOT
from docrunner import run_doc

DOC = ROOT / "docs" / "display.md"
PICTURES = {"proximity_map.svg": "specs/koala/proximity_map.yaml", "both.svg": "specs/examples/maps/both.yaml",
            "dice.svg": "specs/examples/dice.yaml", "hmm.svg": "specs/examples/hmm.yaml"}


def test_doc_examples_run_from_the_root_and_write_nothing_there(tmp_path):
    assert run_doc(DOC, tmp_path) == 4  # two python blocks, two commands; run_doc checks the repository is untouched


def test_doc_shows_every_picture_it_has():
    shown = re.findall(r"!\[[^]]*\]\(images/([^)]+)\)", DOC.read_text())
    assert sorted(shown) == sorted(PICTURES)


@pytest.mark.parametrize("name", sorted(PICTURES))
def test_doc_pictures_are_what_bprog_draw_writes(name):
    program = bprog.load(ROOT / PICTURES[name])
    assert (ROOT / "docs" / "images" / name).read_text() == to_svg(layout(structure_of(program)))
