"""Drawing big programs (issue 24, item 8): thousands of variables drawn as SVG in seconds, a PNG refused over a
documented size with a message suggesting the SVG, and the crossing count the layout minimises still exact."""

from __future__ import annotations

import itertools
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from bprog import drawing, graph
from bprog.drawing import MAX_PNG_NODES
from bprog.graph import _crossings

from conftest import ROOT, run_cli

SVG = "{http://www.w3.org/2000/svg}"


def chain_spec(n: int) -> str:
    """X0 -> X1 -> ... -> X(n-1), each binary and uniform."""
    terms = ["P(X0)"] + [f"P(X{i} | X{i - 1})" for i in range(1, n)]
    return ("variables:\n" + "".join(f"  X{i}: [a, b]\n" for i in range(n))
            + f"decomposition: [{', '.join(terms)}]\nforms:\n" + "".join(f"  {t}: uniform\n" for t in terms))


def brute_crossings(order: list[list[int]], down: list[list[int]]) -> int:
    """Every pair of arrows between adjacent layers, compared: they cross when their ends are in opposite order."""
    total = 0
    for upper, lower in zip(order, order[1:]):
        pos_u, pos_l = {v: i for i, v in enumerate(upper)}, {v: i for i, v in enumerate(lower)}
        arrows = [(pos_u[v], pos_l[w]) for v in upper for w in down[v] if w in pos_l]
        total += sum(1 for (a, b), (c, d) in itertools.combinations(arrows, 2) if (a - c) * (b - d) < 0)
    return total


@pytest.mark.parametrize("seed", range(6))
def test_the_crossing_count_is_the_pairs_that_cross(seed):
    rng = np.random.default_rng(seed)
    sizes = rng.integers(1, 9, size=4)
    order, start = [], 0
    for size in sizes:
        order.append(list(rng.permutation(np.arange(start, start + size)).tolist()))
        start += size
    down: list[list[int]] = [[] for _ in range(start)]
    for upper, lower in zip(order, order[1:]):
        for v in upper:
            down[v] = sorted(rng.choice(lower, size=int(rng.integers(0, len(lower) + 1)), replace=False).tolist())
    assert _crossings(order, down) == brute_crossings(order, down)


def test_a_3000_variable_chain_draws_as_svg_and_its_png_is_refused_suggesting_the_svg(tmp_path, capsys):
    spec = tmp_path / "chain.yaml"
    spec.write_text(chain_spec(3000))
    status, out, err = run_cli(capsys, "draw", str(spec), "-o", str(tmp_path / "chain.svg"), "--no-cache")
    assert (status, err) == (0, ""), err
    assert out == f"wrote {tmp_path / 'chain.svg'}: 3000 variables, 3000 terms\n"
    root = ET.parse(tmp_path / "chain.svg").getroot()
    assert len([g for g in root.iter(f"{SVG}g") if g.get("class") == "node"]) == 3000
    assert len([g for g in root.iter(f"{SVG}g") if g.get("class") == "arrow"]) == 2999
    status, out, err = run_cli(capsys, "draw", str(spec), "-o", str(tmp_path / "chain.png"), "--no-cache")
    assert (status, out) == (2, "")
    assert err == (f"bprog: chain: 3,000 nodes to draw; a PNG shows at most {MAX_PNG_NODES:,} "
                   "(draw it as FILE.svg: any size, in about a second for thousands of nodes)\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chain.svg", "chain.yaml"]


def test_the_drawing_budgets_in_docs_security_are_the_code_s():
    rows = dict(re.findall(r"^\| `([\w.]+)` \| ([^|]+) \|", (ROOT / "docs" / "security.md").read_text(), re.M))
    for module, name in ((graph, "MAX_NODES"), (graph, "TRANSPOSE_WORK"), (drawing, "MAX_PNG_NODES"),
                         (drawing, "MAX_PNG_PIXELS")):
        assert rows[f"{module.__name__}.{name}"].strip() == f"{getattr(module, name):,}", name
