"""The graph of a decomposition (bprog.graph, bprog.drawing): nodes, families, roles, marks, layout, SVG and PNG."""

from __future__ import annotations

import itertools
import math
import struct
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import bprog
from bprog.drawing import png_scale, to_png, to_svg
from bprog.graph import GAP, LAYER_GAP, LEGEND_H, MARGIN, NODE_H, Layout, layout, structure_of
from conftest import SPECS, run_cli

SVG = "{http://www.w3.org/2000/svg}"
CHAIN = """
variables: {X0: [a, b], X1: [a, b], X2: [a, b]}
decomposition: [P(X0), P(X1 | X0), P(X2 | X1)]
forms: {P(X0): uniform, P(X1 | X0): uniform, P(X2 | X1): uniform}
"""


def laid(program: bprog.Program) -> Layout:
    return layout(structure_of(program))


def node(lay: Layout, label: str):
    return next(n for n in lay.nodes if n.label == label)


def arrows(lay: Layout) -> set[tuple[str, str]]:
    return {(a.source, a.target) for a in lay.arrows}


def expected_arrows(program: bprog.Program, label_of=lambda name: name) -> set[tuple[str, str]]:
    """An arrow from each Right variable to each Left variable of every term."""
    return {(label_of(r.name), label_of(left.name))
            for t in program.terms for r in t.scope.right for left in t.scope.left}


def svg_tree(text: str) -> ET.Element:
    root = ET.fromstring(text)
    assert root.tag == f"{SVG}svg"
    return root


def labels(root: ET.Element) -> list[str]:
    return [t.text for t in root.iter(f"{SVG}text") if t.get("class") == "label"]


def png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def segments_cross(p: tuple, q: tuple, r: tuple, s: tuple) -> bool:
    """Whether the open segments pq and rs cross (a shared end point is no crossing)."""
    def side(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))
    return side(p, q, r) * side(p, q, s) < 0 and side(r, s, p) * side(r, s, q) < 0


def crossings(lay: Layout) -> int:
    segs = [(a, seg) for a in lay.arrows for seg in zip(a.points, a.points[1:])]
    return sum(1 for (a, s), (b, t) in itertools.combinations(segs, 2) if a is not b and segments_cross(*s, *t))


def test_sprinkler_has_a_node_per_variable_and_an_arrow_per_right_left_pair():
    prog = bprog.load(SPECS / "examples" / "sprinkler.yaml")
    lay = laid(prog)
    assert [n.label for n in lay.nodes] == list(prog.variables)
    assert arrows(lay) == expected_arrows(prog) == {("Cloudy", "Rain"), ("Cloudy", "Sprinkler"),
                                                    ("Rain", "Wet"), ("Sprinkler", "Wet")}
    # layers by depth: Cloudy, then Rain and Sprinkler, then Wet
    assert node(lay, "Cloudy").y < node(lay, "Rain").y == node(lay, "Sprinkler").y < node(lay, "Wet").y
    assert crossings(lay) == 0


def on_border(n, x: float, y: float) -> bool:
    """Whether (x, y) lies on the border of node n's box."""
    top_or_bottom = abs(abs(y - n.y) - NODE_H / 2) < 1e-9 and abs(x - n.x) <= n.width / 2 + 1e-9
    side = abs(abs(x - n.x) - n.width / 2) < 1e-9 and abs(y - n.y) <= NODE_H / 2 + 1e-9
    return top_or_bottom or side


def test_every_arrow_points_down_and_starts_and_ends_on_its_nodes_borders():
    prog = bprog.load(SPECS / "examples" / "maps" / "both.yaml")
    lay = laid(prog)
    assert arrows(lay) == expected_arrows(prog)
    for arrow in lay.arrows:
        source, target = node(lay, arrow.source), node(lay, arrow.target)
        assert source.y < target.y
        (x0, y0), (x1, y1) = arrow.points[0], arrow.points[-1]
        assert on_border(source, x0, y0) and on_border(target, x1, y1), arrow


def test_nodes_of_a_layer_do_not_overlap():
    path = SPECS / "koala" / "proximity_map.yaml"
    for prog in (bprog.load(path), bprog.load(SPECS / "examples" / "maps" / "both.yaml")):
        lay = laid(prog)
        for a, b in itertools.combinations(lay.nodes, 2):
            if a.y == b.y:
                assert abs(a.x - b.x) >= (a.width + b.width) / 2 + GAP - 1e-6, (a.label, b.label)


def test_a_family_is_one_node_with_its_count(write_spec):
    prog = bprog.load(SPECS / "koala" / "proximity_map.yaml")
    lay = laid(prog)
    family = node(lay, "Px[0..15]")
    assert family.members == tuple(f"Px{i}" for i in range(16)) and family.family
    assert family.role == "perception"
    assert "P(Px[i] | Dir Prox) for i in 0..15" in family.detail
    label_of = lambda name: "Px[0..15]" if name.startswith("Px") else name  # noqa: E731
    assert arrows(lay) == expected_arrows(prog, label_of)
    assert sorted(n.label for n in lay.nodes) == sorted(["Dir", "Prox", "Rot", "Dir_next", "Prox_next", "Px[0..15]"])
    root = svg_tree(to_svg(lay))
    group = next(g for g in root.iter(f"{SVG}g") if g.get("data-variables", "").startswith("Px0 "))
    assert group.get("data-variables").split() == list(family.members)
    assert [t.text for t in group.iter(f"{SVG}text") if t.get("class") == "count"] == ["×16"]
    tooltip = group.find(f"{SVG}title").text
    assert all(f"Px{i}" in tooltip.split("(")[0].replace(",", " ").split() for i in range(16))


def test_members_that_differ_are_not_a_family(write_spec):
    text = """
variables: {Dir: [a, b], Prox: [a, b], Px: {labels: [lo, hi], count: 3}}
decomposition: [P(Dir), P(Prox), P(Px0 | Dir Prox), P(Px1 | Dir Prox), P(Px2 | Dir)]
forms:
  P(Dir): uniform
  P(Prox): uniform
  P(Px0 | Dir Prox): uniform
  P(Px1 | Dir Prox): uniform
  P(Px2 | Dir): uniform
"""
    lay = laid(bprog.load(write_spec(text)))
    assert sorted(n.label for n in lay.nodes) == ["Dir", "Prox", "Px0", "Px1", "Px2"]
    assert not any(n.family for n in lay.nodes)


def test_members_on_the_right_of_different_terms_are_not_a_family(write_spec):
    text = """
variables: {D: [a, b], S: {labels: [lo, hi], count: 2}, Z: [a, b]}
decomposition:
  - P(D)
  - P(S[i] | D) for i in 0..1
  - P(Z | S0)
forms:
  P(D): uniform
  P(S[i] | D): uniform
  P(Z | S0): uniform
"""
    lay = laid(bprog.load(write_spec(text)))
    assert sorted(n.label for n in lay.nodes) == ["D", "S0", "S1", "Z"]
    both = text.replace("P(Z | S0)", "P(Z | S0 S1)")
    assert both.count("P(Z | S0 S1)") == 2
    lay = laid(bprog.load(write_spec(both)))
    assert sorted(n.label for n in lay.nodes) == ["D", "S[0..1]", "Z"]
    assert arrows(lay) == {("D", "S[0..1]"), ("S[0..1]", "Z")}


def test_a_chain_of_names_is_drawn_in_layers_and_an_indexed_chain_is_one_node_with_a_loop(write_spec):
    lay = laid(bprog.load(write_spec(CHAIN.replace("X0", "A").replace("X1", "B").replace("X2", "C"))))
    assert [n.label for n in lay.nodes] == ["A", "B", "C"]
    assert node(lay, "A").y < node(lay, "B").y < node(lay, "C").y
    lay = laid(bprog.load(write_spec(CHAIN)))
    chain = node(lay, "X[0..2]")
    assert [n.label for n in lay.nodes] == ["X[0..2]"] and chain.members == ("X0", "X1", "X2")
    assert chain.detail == "X0, X1, X2: a, b\nP(X0); P(X[i] | X[i-1]) for i in 1..2, uniform"
    (loop,) = lay.arrows
    assert (loop.source, loop.target) == ("X[0..2]", "X[0..2]")
    right = chain.x + chain.width / 2
    assert loop.points[0][0] > right and loop.points[-1] == (right, chain.y + 8)  # out of the cards, into the node
    assert all(x <= lay.width - 16 for x, _ in loop.points)  # inside the picture, clear of its margin


def aligned(terms: list[str]) -> str:
    """D, X0..X3, Y0..Y3 and Z, binary, with these terms (each a uniform form)."""
    return ("variables: {D: [a, b], X: {labels: [lo, hi], count: 4}, Y: {labels: [lo, hi], count: 4}, Z: [a, b]}\n"
            "decomposition:\n" + "".join(f"  - {t}\n" for t in terms)
            + "forms:\n" + "".join(f"  '{t}': uniform\n" for t in terms))


def test_index_aligned_families_are_one_node_each_and_a_member_used_alone_undoes_its_chain(write_spec):
    terms = ["P(D)", "P(X[0] | D)", "P(X[i] | X[i-1] D) for i in 1..3", "P(Y[i] | X[i]) for i in 0..3",
             "P(Z | Y0 Y1 Y2 Y3)"]
    lay = laid(bprog.load(write_spec(aligned(terms))))
    assert sorted(n.label for n in lay.nodes) == ["D", "X[0..3]", "Y[0..3]", "Z"]
    assert arrows(lay) == {("D", "X[0..3]"), ("X[0..3]", "X[0..3]"), ("X[0..3]", "Y[0..3]"), ("Y[0..3]", "Z")}
    assert "\nP(Y[i] | X[i]) for i in 0..3, uniform" in node(lay, "Y[0..3]").detail
    assert "\nP(X0 | D); P(X[i] | X[i-1] D) for i in 1..3, uniform" in node(lay, "X[0..3]").detail
    # Z from Y2 alone: an arrow from Y[0..3] would claim all four, so Y is drawn member by member, and then X
    # too (an arrow from X[0..3] to Y0 would claim Y0 hangs from all four)
    lay = laid(bprog.load(write_spec(aligned(terms[:-1] + ["P(Z | Y2)"]))))
    assert sorted(n.label for n in lay.nodes) == ["D", "X0", "X1", "X2", "X3", "Y0", "Y1", "Y2", "Y3", "Z"]
    assert {("Y2", "Z"), ("X0", "Y0"), ("X0", "X1")} <= arrows(lay)
    # X2 from X0 (a step skipped) is no chain, and neither is Y, whose members then hang from different nodes
    skipped = ["P(D)", "P(X[0] | D)", "P(X1 | X0 D)", "P(X2 | X0 D)", "P(X3 | X2 D)"] + terms[3:]
    lay = laid(bprog.load(write_spec(aligned(skipped))))
    assert sorted(n.label for n in lay.nodes) == ["D", "X0", "X1", "X2", "X3", "Y0", "Y1", "Y2", "Y3", "Z"]
    # X[i] from Y[i-1] and Y[i] from X[i]: one node each would draw a cycle, so the chains are drawn in full
    crossed = ["P(D)", "P(X[0] | D)", "P(X[i] | Y[i-1]) for i in 1..3", "P(Y[i] | X[i]) for i in 0..3",
               "P(Z | Y0 Y1 Y2 Y3)"]
    lay = laid(bprog.load(write_spec(aligned(crossed))))
    assert not any(n.family for n in lay.nodes) and len(lay.nodes) == 10


@pytest.mark.parametrize("spec", ["hmm.yaml", "hmm_time.yaml"])
def test_a_30_step_hmm_is_drawn_as_two_chain_nodes_not_a_diagonal_of_60(spec, tmp_path, capsys):
    # index arithmetic and a time template alike; before, 60 nodes in 30 layers, 472 x 2220 px
    (tmp_path / spec).write_text((SPECS / "examples" / spec).read_text().replace("T: 50", "T: 30"))
    status, out, err = run_cli(capsys, "draw", str(tmp_path / spec), "-o", str(tmp_path / "hmm.svg"), "--no-cache")
    assert (status, err) == (0, "")
    root = svg_tree((tmp_path / "hmm.svg").read_text())
    groups = [g for g in root.iter(f"{SVG}g") if g.get("class") == "node"]
    assert [g.get("data-variables").split() for g in groups] == [[f"X{t}" for t in range(30)],
                                                                 [f"Y{t}" for t in range(30)]]
    assert labels(root) == ["X[0..29]", "Y[0..29]"]
    assert [t.text for t in root.iter(f"{SVG}text") if t.get("class") == "count"] == ["×30", "×30"]
    assert sorted((g.get("data-from"), g.get("data-to")) for g in root.iter(f"{SVG}g") if g.get("class") == "arrow") \
        == [("X[0..29]", "X[0..29]"), ("X[0..29]", "Y[0..29]")]
    # two layers: a node's height, the gap between layers and the legend's row, in margins; as wide as the legend
    lay = laid(bprog.load(tmp_path / spec))
    assert (int(root.get("width")), int(root.get("height"))) == (lay.width, lay.height)
    assert lay.height == math.ceil(MARGIN + NODE_H + LAYER_GAP + MARGIN + LEGEND_H + MARGIN) == 164
    assert lay.width < 250


def test_map_roles_colour_the_nodes():
    prog = bprog.load(SPECS / "examples" / "maps" / "obstacle.yaml")
    lay = laid(prog)
    roles = {n.label: n.role for n in lay.nodes}
    assert roles == {"Obs": "location", "Rot": "action", "IrL": "perception", "IrR": "perception", "Obs_next": "next"}
    root = svg_tree(to_svg(lay))
    fills = {}
    for group in root.iter(f"{SVG}g"):
        if group.get("class") == "node":
            fills[group.get("data-variables")] = group.find(f"{SVG}rect").get("fill")
    assert fills["IrL"] == fills["IrR"] != fills["Obs"] != fills["Rot"] != fills["Obs_next"] != fills["IrL"]
    legend = [t.text for t in root.iter(f"{SVG}text") if t.get("class") == "legend"]
    assert legend == ["perception", "location", "next", "action"]


def test_deterministic_and_sub_question_terms_are_marked():
    dice = laid(bprog.load(SPECS / "examples" / "dice.yaml"))
    assert {n.label: n.mark for n in dice.nodes} == {"A": None, "B": None, "Sum": "deterministic",
                                                      "Double": "deterministic"}
    assert all(a.mark == "deterministic" for a in dice.arrows)
    both = bprog.load(SPECS / "examples" / "maps" / "both.yaml")
    lay = laid(both)
    kinds = {t.scope.left[0].name: t.kind for t in both.terms}
    assert {n.label: n.mark for n in lay.nodes} == {name: ("question" if kind == "question" else None)
                                                     for name, kind in kinds.items()}
    assert kinds["Rot"] == "uniform" and kinds["IrL"] == "question"
    root = svg_tree(to_svg(lay))
    for group in root.iter(f"{SVG}g"):
        if group.get("class") == "node":
            dashed = group.find(f"{SVG}rect").get("stroke-dasharray") is not None
            assert dashed == (kinds[group.get("data-variables")] == "question")
    legend = [t.text for t in root.iter(f"{SVG}text") if t.get("class") == "legend"]
    assert legend[-1] == "question term"


def test_the_order_within_layers_removes_crossings(write_spec):
    # Declared in an order that crosses: the children of A, B, C are declared as W, X, Y, children of C, B, A.
    text = """
variables: {A: [a, b], B: [a, b], C: [a, b], W: [a, b], X: [a, b], Y: [a, b]}
decomposition: [P(A), P(B), P(C), P(W | C), P(X | B), P(Y | A)]
forms: {P(A): uniform, P(B): uniform, P(C): uniform, P(W | C): uniform, P(X | B): uniform, P(Y | A): uniform}
"""
    lay = laid(bprog.load(write_spec(text)))
    top = sorted((n for n in lay.nodes if n.label in "ABC"), key=lambda n: n.x)
    bottom = sorted((n for n in lay.nodes if n.label in "XYW"), key=lambda n: n.x)
    child = {"A": "Y", "B": "X", "C": "W"}
    assert [child[n.label] for n in top] == [n.label for n in bottom]
    assert crossings(lay) == 0


def test_an_arrow_across_layers_bends_beside_the_nodes_between(write_spec):
    text = """
variables: {A: [a, b], B: [a, b], C: [a, b]}
decomposition: [P(A), P(B | A), P(C | A B)]
forms: {P(A): uniform, P(B | A): uniform, P(C | A B): uniform}
"""
    lay = laid(bprog.load(write_spec(text)))
    long = next(a for a in lay.arrows if (a.source, a.target) == ("A", "C"))
    assert len(long.points) == 3  # one bend, in B's layer
    b = node(lay, "B")
    bend = long.points[1]
    assert bend[1] == b.y and abs(bend[0] - b.x) >= b.width / 2


def test_the_same_program_gives_the_same_picture():
    path = SPECS / "koala" / "proximity_map.yaml"
    first, second = to_svg(laid(bprog.load(path))), to_svg(laid(bprog.load(path)))
    assert first == second
    assert to_png(laid(bprog.load(path))) == to_png(laid(bprog.load(path)))


def test_svg_has_a_label_per_variable_and_escapes_names(write_spec):
    text = """
program: "R&D <graph>"
variables: {Level: {labels: ["<5", "a&b"]}, Alarm: [off, on]}
decomposition: [P(Level), P(Alarm | Level)]
forms: {P(Level): uniform, P(Alarm | Level): uniform}
"""
    prog = bprog.load(write_spec(text))
    root = svg_tree(to_svg(laid(prog)))
    assert root.find(f"{SVG}title").text == "R&D <graph>"
    assert sorted(labels(root)) == ["Alarm", "Level"]
    titles = [t.text for t in root.iter(f"{SVG}title")]
    assert any("<5, a&b" in t for t in titles)
    arrows_drawn = [(g.get("data-from"), g.get("data-to")) for g in root.iter(f"{SVG}g") if g.get("class") == "arrow"]
    assert arrows_drawn == [("Level", "Alarm")]


def test_png_has_the_layout_size_and_draws_the_nodes_where_the_layout_says():
    from PIL import Image
    import io

    prog = bprog.load(SPECS / "examples" / "maps" / "obstacle.yaml")
    lay = laid(prog)
    data = to_png(lay)
    assert png_size(data) == (2 * lay.width, 2 * lay.height)
    image = np.asarray(Image.open(io.BytesIO(data)).convert("RGB")).astype(int)
    assert (image[2, 2] == 255).all()  # the background is white
    obs = node(lay, "Obs")
    inside = image[int(2 * obs.y), int(2 * (obs.x - obs.width / 2 + 4))]
    assert np.abs(inside - [0xd3, 0xe3, 0xf6]).max() <= 2  # the location colour, inside Obs's box
    between = image[int(2 * (obs.y - NODE_H / 2 - 6)), int(2 * obs.x)]
    assert (between == 255).all()


def test_a_huge_graph_gets_a_smaller_png_scale():
    lay = Layout("wide", (), (), 50_000, 400, 0.0)
    assert png_scale(lay) == pytest.approx(12_000 / 50_000)
    assert png_scale(Layout("small", (), (), 300, 200, 0.0)) == 2.0
