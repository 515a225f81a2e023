"""bprog draw SPEC -o FILE.svg|FILE.png: the pictures read back, and one clear line for each mistake."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET

import pytest

import bprog
from bprog.cli import main
from bprog.drawing import to_svg
from bprog.graph import layout, structure_of
from conftest import SPECS
from test_display_graph import SVG, labels, png_size

SPRINKLER = SPECS / "examples" / "sprinkler.yaml"
PROXIMITY = SPECS / "koala" / "proximity_map.yaml"


def test_draw_svg_has_a_text_element_per_variable(tmp_path, capsys):
    out = tmp_path / "sprinkler.svg"
    assert main(["draw", str(SPRINKLER), "-o", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}: 4 variables, 4 terms\n"
    root = ET.parse(out).getroot()
    assert root.tag == f"{SVG}svg"
    assert sorted(labels(root)) == sorted(bprog.load(SPRINKLER).variables)
    assert out.read_text() == to_svg(layout(structure_of(bprog.load(SPRINKLER))))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sprinkler.svg"]  # no temporary file left


def test_draw_svg_of_a_map_with_a_family(tmp_path):
    out = tmp_path / "map.svg"
    assert main(["draw", str(PROXIMITY), "-o", str(out)]) == 0
    root = ET.parse(out).getroot()
    prog = bprog.load(PROXIMITY)
    plain = [n for n in prog.variables if not n.startswith("Px")]
    assert sorted(labels(root)) == sorted(plain + ["Px[0..15]"])
    nodes = [g for g in root.iter(f"{SVG}g") if g.get("class") == "node"]
    listed = [name for g in nodes for name in g.get("data-variables").split()]
    assert sorted(listed) == sorted(prog.variables)  # every variable, once, in its node


def test_draw_png_reads_back(tmp_path, capsys):
    out = tmp_path / "sprinkler.png"
    assert main(["draw", str(SPRINKLER), "-o", str(out)]) == 0
    lay = layout(structure_of(bprog.load(SPRINKLER)))
    assert png_size(out.read_bytes()) == (2 * lay.width, 2 * lay.height)
    assert capsys.readouterr().out == f"wrote {out}: 4 variables, 4 terms\n"


def test_draw_replaces_an_existing_file_keeping_its_mode(tmp_path):
    out = tmp_path / "old.svg"
    out.write_text("old")
    out.chmod(0o640)
    assert main(["draw", str(SPRINKLER), "-o", str(out)]) == 0
    assert out.read_text().startswith("<svg") and out.stat().st_mode & 0o777 == 0o640


@pytest.mark.parametrize("target, message", [
    ("pic.jpg", "pic.jpg: unknown picture format '.jpg'; valid: .svg, .png"),
    ("pic", "pic: unknown picture format '(none)'; valid: .svg, .png"),
    ("missing/pic.svg", "missing/pic.svg: cannot write: the folder missing does not exist"),
])
def test_draw_refuses_a_bad_output_before_loading(tmp_path, monkeypatch, capsys, target, message):
    monkeypatch.chdir(tmp_path)
    assert main(["draw", "no-such-spec.yaml", "-o", target]) == 2  # the output is checked first
    assert capsys.readouterr().err == f"bprog: {message}\n"
    assert list(tmp_path.iterdir()) == []


def test_draw_a_single_variable(write_spec, tmp_path, capsys):
    spec = write_spec("variables: {A: [a, b]}\ndecomposition: [P(A)]\nforms: {P(A): uniform}\n")
    out = tmp_path / "one.svg"
    assert main(["draw", str(spec), "-o", str(out)]) == 0
    assert capsys.readouterr().out == f"wrote {out}: 1 variable, 1 term\n"
    root = ET.parse(out).getroot()
    assert labels(root) == ["A"] and not [g for g in root.iter(f"{SVG}g") if g.get("class") == "arrow"]


def test_draw_a_missing_spec_is_one_line(tmp_path, capsys):
    assert main(["draw", str(tmp_path / "nope.yaml"), "-o", str(tmp_path / "x.svg")]) == 2
    assert capsys.readouterr().err == f"bprog: {tmp_path / 'nope.yaml'}: no such file\n"


def test_draw_png_without_matplotlib_names_the_extra(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now raises ImportError
    assert main(["draw", str(SPRINKLER), "-o", str(tmp_path / "x.png")]) == 2
    assert capsys.readouterr().err == ("bprog: bprog draw FILE.png needs matplotlib: install the extra "
                                       "bprog[figures] (pip install 'bprog[figures]')\n")
    assert main(["draw", str(SPRINKLER), "-o", str(tmp_path / "x.svg")]) == 0  # SVG needs no extra
    assert [p.name for p in tmp_path.iterdir()] == ["x.svg"]
