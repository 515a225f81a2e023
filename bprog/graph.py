"""A program's decomposition as a graph: one layout, computed once from the structure, drawn as SVG or PNG.

A node per variable, an arrow from each Right variable to each Left variable
of a term. An indexed family (``Px: {count: 16}``, members ``Px0 .. Px15``) is
one node with its count when its members are interchangeable in the
structure (same domain, same role, same Right side, same kind of term, and
on the Right side of the same terms, all or none). Map roles colour the
nodes; deterministic terms get a double border, sub-question terms (the
``question`` form, and the operators' terms) a dashed one and dashed arrows.

The layout is layered (Sugiyama style): a node's layer is its depth in the
DAG (the longest chain of terms above it), an arrow spanning several layers
bends through a point in each layer it crosses, the order within each layer
is improved by barycentre sweeps (the order with the fewest crossings is
kept), and each node is pulled towards its neighbours without changing the
order. Everything is deterministic: the same program gives the same picture,
byte for byte. The SVG is written by hand (:func:`to_svg`); the PNG goes
through matplotlib (:func:`to_png`, extra ``figures``).
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .errors import BprogError, printable
from .variables import Variable

if TYPE_CHECKING:
    from .program import Program

MARKED = ("deterministic", "question")  # term kinds marked on their Left nodes and arrows
ROLE_ORDER = ("perception", "location", "next", "action")  # as in a map: section
NODE_H, LAYER_GAP, GAP, DUMMY_GAP, MARGIN = 28.0, 72.0, 22.0, 10.0, 16.0
CHAR_W, PAD, MIN_W = 7.0, 12.0, 44.0  # label width estimate for 12 px sans-serif
STACK = 6.0  # how far a family's cards stand out behind it
COUNT_W = 4 * CHAR_W  # room for a family's count
SWEEPS = 8
TRANSPOSE_WORK = 400_000  # node and arrow pairs the passes of neighbour swaps may compare in all (see _transpose)
MAX_NODES = 5_000  # variables drawn at most (a larger network is refused before laying it out)
_INDEXED = re.compile(r"^(.*?)(\d+)$")


@dataclass(frozen=True)
class Term:
    """One term's structure: P(left | right) and its form's kind."""

    left: tuple[str, ...]
    right: tuple[str, ...]
    kind: str

    def text(self) -> str:
        return f"P({' '.join(self.left)} | {' '.join(self.right)})" if self.right else f"P({' '.join(self.left)})"


@dataclass(frozen=True)
class Structure:
    """What the picture shows of a program: its variables, terms and map roles (names only)."""

    name: str
    variables: Mapping[str, Variable]
    terms: tuple[Term, ...]
    roles: Mapping[str, str]  # variable -> perception, location, next or action

    @cached_property
    def owner(self) -> dict[str, Term]:
        """The term whose Left side holds each variable."""
        return {name: term for term in self.terms for name in term.left}


@dataclass(frozen=True)
class Node:
    label: str
    members: tuple[str, ...]  # the variables it stands for (several for a family)
    role: str | None
    mark: str | None  # the kind of its term when marked (deterministic, question)
    detail: str  # its domain and term(s), for the tooltip
    x: float
    y: float
    width: float

    @property
    def family(self) -> bool:
        return len(self.members) > 1


@dataclass(frozen=True)
class Arrow:
    source: str  # the labels of the nodes it joins
    target: str
    points: tuple[tuple[float, float], ...]  # from the source's border to the target's, through bends
    mark: str | None


@dataclass(frozen=True)
class Layout:
    name: str
    nodes: tuple[Node, ...]
    arrows: tuple[Arrow, ...]
    width: int
    height: int
    legend_y: float  # where the legend's row starts


def structure_of(program: "Program") -> Structure:
    terms = tuple(Term(tuple(v.name for v in t.scope.left), tuple(v.name for v in t.scope.right), t.kind)
                  for t in program.terms)
    raw = program.extras.get("map") or {}
    roles = {name: role for role in ROLE_ORDER for name in (raw.get(role) or ())}
    return Structure(program.name, program.variables, terms, roles)


# -- nodes: variables and families ---------------------------------------------
def families(s: Structure) -> dict[str, tuple[str, ...]]:
    """Indexed families drawn as one node: base name -> members in index order."""
    by_base: dict[str, dict[int, str]] = {}
    for name in s.variables:
        m = _INDEXED.match(name)
        if m and m.group(1) and name == f"{m.group(1)}{int(m.group(2))}":
            by_base.setdefault(m.group(1), {})[int(m.group(2))] = name
    found = {}
    for base, members in by_base.items():
        names = tuple(members[i] for i in sorted(members))
        if len(names) > 1 and sorted(members) == list(range(len(names))) and _interchangeable(s, names):
            found[base] = names
    return found


def _interchangeable(s: Structure, names: tuple[str, ...]) -> bool:
    group = set(names)
    owners = [s.owner[n] for n in names]
    first = s.variables[names[0]]
    return (all(set(t.left) <= group for t in owners)
            and len({(frozenset(t.right), t.kind) for t in owners}) == 1 and not group & set(owners[0].right)
            and all(len(group & set(t.right)) in (0, len(group)) for t in s.terms)
            and all((s.variables[n].values, s.variables[n].circular) == (first.values, first.circular) for n in names)
            and len({s.roles.get(n) for n in names}) == 1)


def _node_detail(s: Structure, members: tuple[str, ...], base: str | None) -> tuple[str, str]:
    """(label, tooltip) of the node standing for ``members``."""
    owners = [s.owner[n] for n in members]
    var = s.variables[members[0]]
    role = s.roles.get(members[0])
    if base is None:
        label, names = members[0], members[0]
    else:
        label, names = f"{base}[0..{len(members) - 1}]", ", ".join(members)
    if base is not None and all(t.left == (n,) for t, n in zip(owners, members)):
        right = " ".join(owners[0].right)
        terms = f"P({base}[i]{' | ' + right if right else ''}) for i in 0..{len(members) - 1}"
    else:
        terms = " ".join(dict.fromkeys(t.text() for t in owners))
    what = f" ({role})" if role else ""
    return label, f"{names}{what}: {printable(var.describe())}\n{terms}, {owners[0].kind}"  # one line per part


# -- layering and ordering ---------------------------------------------------
def _layers(count: int, edges: Sequence[tuple[int, int]]) -> list[int]:
    """Each node's depth: 0 for roots, else 1 + the deepest of its parents (Kahn's order, stable)."""
    parents: list[list[int]] = [[] for _ in range(count)]
    children: list[list[int]] = [[] for _ in range(count)]
    for a, b in edges:
        parents[b].append(a)
        children[a].append(b)
    waiting = [len(p) for p in parents]
    depth = [0] * count
    ready = deque(i for i in range(count) if not waiting[i])
    while ready:
        node = ready.popleft()
        for child in children[node]:
            depth[child] = max(depth[child], depth[node] + 1)
            waiting[child] -= 1
            if not waiting[child]:
                ready.append(child)
    if any(waiting):
        raise ValueError("the decomposition has a cycle")  # never for a loaded program: the reader refuses one
    return depth


def _crossings(order: list[list[int]], down: list[list[int]]) -> int:
    """The arrows that cross between adjacent layers: pairs (u, w), (u', w') with u left of u' and w right of w'."""
    total = 0
    for upper, lower in zip(order, order[1:]):
        pos_l = {v: i for i, v in enumerate(lower)}
        # arrows in the upper layer's order, each node's sorted by their lower end: a crossing is an inversion
        ends = [end for v in upper for end in sorted(pos_l[w] for w in down[v] if w in pos_l)]
        total += _inversions(ends, len(lower))
    return total


def _inversions(values: list[int], size: int) -> int:
    """Pairs i < j with values[i] > values[j] (values in 0..size-1), in O(n log size): a Fenwick tree of the
    values seen so far. (Comparing every pair of arrows cost n**2 in time and memory: 216 MB for a star of 3000.)"""
    tree = [0] * (size + 1)
    inversions = 0
    for seen, value in enumerate(values):
        at, not_above = value + 1, 0
        while at > 0:  # how many values seen so far are <= value
            not_above += tree[at]
            at -= at & -at
        inversions += seen - not_above
        at = value + 1
        while at <= size:
            tree[at] += 1
            at += at & -at
    return inversions


def _sweep(order: list[list[int]], neighbours: list[list[int]], rows: range) -> None:
    for i in rows:
        previous = order[i - 1] if rows.step > 0 else order[i + 1]
        where = {v: k for k, v in enumerate(previous)}
        keys = {}
        for k, v in enumerate(order[i]):
            near = [where[w] for w in neighbours[v] if w in where]
            keys[v] = sum(near) / len(near) if near else float(k)
        order[i].sort(key=keys.__getitem__)


def _pair_crossings(a: int, b: int, neighbours: list[list[int]], where: dict[int, int]) -> int:
    """Crossings between the arrows of ``a`` and ``b`` to one adjacent layer, ``a`` left of ``b``."""
    return sum(1 for u in neighbours[a] if u in where for w in neighbours[b] if w in where and where[u] > where[w])


def _transpose(order: list[list[int]], down: list[list[int]], up: list[list[int]], passes: int = SWEEPS) -> None:
    """Swap neighbours in a layer while that removes crossings (the adjacent-exchange step of dot).

    At most ``passes`` passes (see :func:`_ordered`).
    """
    for _ in range(passes):
        improved = False
        for i, row in enumerate(order):
            sides = [(up, {v: k for k, v in enumerate(order[i - 1])} if i else {}),
                     (down, {v: k for k, v in enumerate(order[i + 1])} if i + 1 < len(order) else {})]
            for k in range(len(row) - 1):
                a, b = row[k], row[k + 1]
                now = sum(_pair_crossings(a, b, nb, where) for nb, where in sides)
                swapped = sum(_pair_crossings(b, a, nb, where) for nb, where in sides)
                if swapped < now:
                    row[k], row[k + 1] = b, a
                    improved = True
        if not improved:
            return


def _transpose_work(order: list[list[int]], down: list[list[int]], up: list[list[int]]) -> int:
    degree = [len(d) + len(u) for d, u in zip(down, up)]
    return 1 + sum(1 + degree[a] * degree[b] for row in order for a, b in zip(row, row[1:]))


def _ordered(layer_of: list[int], down: list[list[int]], up: list[list[int]]) -> list[list[int]]:
    """Nodes per layer, in an order found by barycentre sweeps (the one with the fewest crossings)."""
    order: list[list[int]] = [[] for _ in range(max(layer_of) + 1)]
    for v, layer in enumerate(layer_of):
        order[layer].append(v)
    best, fewest = [list(r) for r in order], _crossings(order, down)
    # A pass of neighbour swaps compares each pair of adjacent nodes, at the product of their arrow counts: in
    # all, at most TRANSPOSE_WORK such comparisons, so none for thousands of nodes with long arrows (which keep
    # the barycentre order alone: a 3000-variable network laid out in seconds, where it took 15).
    passes = min(SWEEPS, TRANSPOSE_WORK // (SWEEPS * _transpose_work(order, down, up)))
    for _ in range(SWEEPS):
        if fewest == 0:
            break
        _sweep(order, up, range(1, len(order)))
        _sweep(order, down, range(len(order) - 2, -1, -1))
        _transpose(order, down, up, passes)
        count = _crossings(order, down)
        if count < fewest:
            best, fewest = [list(r) for r in order], count
    return best


# -- coordinates -----------------------------------------------------------
def _spread(desired: list[float], widths: list[float], gaps: list[float]) -> list[float]:
    """Positions closest to ``desired`` that keep the order and the gaps (mean of a left and a right pass)."""
    n = len(desired)
    need = [(widths[i] + widths[i + 1]) / 2 + gaps[i] for i in range(n - 1)]
    left, right = list(desired), list(desired)
    for i in range(1, n):
        left[i] = max(left[i], left[i - 1] + need[i - 1])
    for i in range(n - 2, -1, -1):
        right[i] = min(right[i], right[i + 1] - need[i])
    return [(a + b) / 2 for a, b in zip(left, right)]


def _coordinates(order: list[list[int]], widths: list[float], dummy: list[bool],
                 neighbours: list[list[int]]) -> list[float]:
    x = [0.0] * len(widths)
    for row in order:
        at = 0.0
        for v in row:
            x[v] = at + widths[v] / 2
            at += widths[v] + (DUMMY_GAP if dummy[v] else GAP)
    widest = max(x[row[-1]] + widths[row[-1]] / 2 for row in order)
    for row in order:  # centre each layer under the widest
        shift = (widest - (x[row[-1]] + widths[row[-1]] / 2)) / 2
        for v in row:
            x[v] += shift
    for sweep in range(SWEEPS):
        rows = order if sweep % 2 == 0 else order[::-1]
        for row in rows:
            desired = [sum(x[w] for w in neighbours[v]) / len(neighbours[v]) if neighbours[v] else x[v] for v in row]
            gaps = [DUMMY_GAP if dummy[a] or dummy[b] else GAP for a, b in zip(row, row[1:])]
            for v, at in zip(row, _spread(desired, [widths[v] for v in row], gaps)):
                x[v] = at
    return x


def _clip(centre: tuple[float, float], toward: tuple[float, float], half_w: float,
          stack: float = 0.0) -> tuple[float, float]:
    """Where the segment from a node's centre towards a point leaves the node's box.

    ``stack``: a family's cards behind it reach this far up and to the right.
    """
    (cx, cy), dx, dy = centre, toward[0] - centre[0], toward[1] - centre[1]
    across = half_w + (stack if dx > 0 else 0.0)  # to the side the segment leaves by
    along = NODE_H / 2 + (stack if dy < 0 else 0.0)
    t = min(across / abs(dx) if dx else np.inf, along / abs(dy) if dy else np.inf)
    return cx + t * dx, cy + t * dy


@dataclass(frozen=True)
class _Drawn:
    """A node before it has a place: what it shows and how wide it is."""

    label: str
    members: tuple[str, ...]
    detail: str
    kind: str
    width: float


def _drawn_nodes(s: Structure) -> tuple[list[_Drawn], dict[str, int]]:
    """The nodes in declaration order (a family where its first member is), and each variable's node."""
    grouped = families(s)
    base_of = {members[0]: base for base, members in grouped.items()}
    later = {n for members in grouped.values() for n in members[1:]}
    drawn: list[_Drawn] = []
    node_of: dict[str, int] = {}
    for name in s.variables:
        if name in later:
            continue
        members = grouped[base_of[name]] if name in base_of else (name,)
        label, detail = _node_detail(s, members, base_of.get(name))
        kind = s.owner[name].kind
        width = max(MIN_W, CHAR_W * len(label) + 2 * PAD + (COUNT_W if len(members) > 1 else 0.0))
        node_of.update(dict.fromkeys(members, len(drawn)))
        drawn.append(_Drawn(label, members, detail, kind, width))
    return drawn, node_of


def _term_arrows(s: Structure, node_of: Mapping[str, int]) -> dict[tuple[int, int], str | None]:
    """(source node, target node) -> mark, for each Right and Left variable of each term, once."""
    edges: dict[tuple[int, int], str | None] = {}
    for term in s.terms:
        for right in term.right:
            for left in term.left:
                edges.setdefault((node_of[right], node_of[left]), term.kind if term.kind in MARKED else None)
    return edges


@dataclass
class _Bent:
    """The graph with a bend point (a dummy node) in each layer an arrow crosses; nodes first, then bends."""

    layer_of: list[int]
    widths: list[float]
    down: list[list[int]]
    up: list[list[int]]
    chains: list[tuple[list[int], str | None]]  # each arrow: its nodes from source to target, and its mark

    def bend(self, layer: int) -> int:
        self.layer_of.append(layer)
        self.widths.append(0.0)
        self.down.append([])
        self.up.append([])
        return len(self.widths) - 1


def _with_bends(drawn: Sequence[_Drawn], edges: Mapping[tuple[int, int], str | None]) -> _Bent:
    layer_of = _layers(len(drawn), list(edges))
    bent = _Bent(layer_of, [d.width for d in drawn], [[] for _ in drawn], [[] for _ in drawn], [])
    for (a, b), mark in edges.items():
        chain = [a] + [bent.bend(layer) for layer in range(layer_of[a] + 1, layer_of[b])] + [b]
        for u, v in zip(chain, chain[1:]):
            bent.down[u].append(v)
            bent.up[v].append(u)
        bent.chains.append((chain, mark))
    return bent


def layout(s: Structure) -> Layout:
    """Positions of every node and bend of ``s``'s graph (pixels, y downwards)."""
    if len(s.variables) > MAX_NODES:
        raise BprogError(f"{s.name}: {len(s.variables):,} variables; a graph is drawn for at most {MAX_NODES:,}")
    drawn, node_of = _drawn_nodes(s)
    bent = _with_bends(drawn, _term_arrows(s, node_of))
    dummy = [v >= len(drawn) for v in range(len(bent.widths))]
    order = _ordered(bent.layer_of, bent.down, bent.up)
    x = _coordinates(order, bent.widths, dummy, [d + u for d, u in zip(bent.down, bent.up)])
    left = min(at - w / 2 for at, w in zip(x, bent.widths))
    x = [at - left + MARGIN for at in x]
    y = [MARGIN + NODE_H / 2 + layer * LAYER_GAP for layer in bent.layer_of]
    nodes = tuple(Node(d.label, d.members, s.roles.get(d.members[0]), d.kind if d.kind in MARKED else None,
                       d.detail, x[i], y[i], d.width) for i, d in enumerate(drawn))
    arrows = tuple(_arrow(chain, mark, nodes, x, y) for chain, mark in bent.chains)
    legend_y = max(y) + NODE_H / 2 + MARGIN
    legend = legend_entries(nodes)
    width = max(max(at + w / 2 for at, w in zip(x, bent.widths)) + MARGIN,
                MARGIN + sum(_legend_width(text) for _, text in legend))
    height = legend_y + (LEGEND_H + MARGIN if legend else 0.0)
    return Layout(s.name, nodes, arrows, int(np.ceil(width)), int(np.ceil(height)), legend_y)


def _arrow(chain: list[int], mark: str | None, nodes: Sequence[Node], x: list[float], y: list[float]) -> Arrow:
    source, target = nodes[chain[0]], nodes[chain[-1]]
    points = [(x[v], y[v]) for v in chain]
    points[0] = _clip(points[0], points[1], source.width / 2, STACK if source.family else 0.0)
    points[-1] = _clip(points[-1], points[-2], target.width / 2, STACK if target.family else 0.0)
    return Arrow(source.label, target.label, tuple(points), mark)


# -- the legend --------------------------------------------------------------
ROLE_FILL = {"perception": "#d4ecd4", "location": "#d3e3f6", "next": "#e6daf3", "action": "#fbe0c4"}
PLAIN_FILL, STROKE, ARROW = "#f4f4f4", "#3b3b3b", "#555555"
LEGEND_H, SWATCH, LEGEND_TEXT = 16.0, 12.0, 9.0  # legend row height, swatch size, swatch-to-text gap


def legend_entries(nodes: Sequence[Node]) -> list[tuple[str, str]]:
    """(what, text) for each role and mark the picture uses: what is a role, a mark, or ``family``."""
    roles = {n.role for n in nodes}
    out = [(role, role) for role in ROLE_ORDER if role in roles]
    marks = {n.mark for n in nodes}
    out += [(mark, f"{mark} term") for mark in MARKED if mark in marks]
    if any(n.family for n in nodes):
        out.append(("family", "indexed family (count)"))
    return out


def _legend_width(text: str) -> float:
    return SWATCH + LEGEND_TEXT + CHAR_W * len(text) + 18


def legend_positions(layout: Layout) -> list[tuple[str, str, float]]:
    """(what, text, x) of each legend entry, left to right on one row."""
    out, at = [], MARGIN
    for what, text in legend_entries(layout.nodes):
        out.append((what, text, at))
        at += _legend_width(text)
    return out
