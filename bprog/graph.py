"""A program's decomposition as a graph: one layout, computed once from the structure, drawn as SVG or PNG.

A node per variable, an arrow from each Right variable to each Left variable
of a term. An indexed family (``Px: {count: 16}``, members ``Px0 .. Px15``) is
one node with its count when its members are interchangeable in the
structure (same domain, same role, same Right side, same kind of term, and
on the Right side of the same terms, all or none), or when they are a chain:
each member's Right side the same relative to its index (``P(X[i] | X[i-1])``,
``P(Y[i] | X[i])``, a time template's steps), the arrow from a member to the
next a loop on the node (see :func:`grouped`). Map roles colour the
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
from collections import Counter
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from .errors import BprogError, printable
from .layering import SWEEPS, layers, ordered
from .variables import Variable

if TYPE_CHECKING:
    from .program import Program

MARKED = ("deterministic", "question")  # term kinds marked on their Left nodes and arrows
ROLE_ORDER = ("perception", "location", "next", "action")  # as in a map: section
NODE_H, LAYER_GAP, GAP, DUMMY_GAP, MARGIN = 28.0, 72.0, 22.0, 10.0, 16.0
CHAR_W, PAD, MIN_W = 7.0, 12.0, 44.0  # label width estimate for 12 px sans-serif
STACK = 6.0  # how far a family's cards stand out behind it
LOOP_W = 18.0  # how far a chain's loop reaches right of its node
COUNT_W = 4 * CHAR_W  # room for a family's count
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
Ref = tuple[str, int | None]  # a Right variable as a family member sees it: (family, offset) or (name, None)


def families(s: Structure) -> dict[str, tuple[str, ...]]:
    """Indexed families drawn as one node: base name -> members in index order (see :func:`grouped`)."""
    alike, chains = grouped(s)
    return {**alike, **chains}


def grouped(s: Structure) -> tuple[dict[str, tuple[str, ...]], dict[str, tuple[str, ...]]]:
    """The indexed families drawn as one node: (interchangeable ones, chains), each base name -> members.

    Interchangeable members have the same Right side. A chain's members each have the same Right side relative
    to their index (``P(X[i] | X[i-1])``, ``P(Y[i] | X[i])``: a time series), but where the offset leaves the
    family (``P(X[0])``); a chain's own arrow is a loop on its node. Chains that would make the drawn graph
    cyclic (``X[i]`` from ``Y[i-1]`` and ``Y[i]`` from ``X[i-1]``) are drawn member by member.
    """
    candidates = _indexed(s)
    alike = {base: names for base, names in candidates.items() if _interchangeable(s, names)}
    chains = _chains(s, {b: n for b, n in candidates.items() if b not in alike}, alike)
    return (alike, chains) if _acyclic(s, {**alike, **chains}) else (alike, {})


def _indexed(s: Structure) -> dict[str, tuple[str, ...]]:
    """Base name -> members ``NAME0 .. NAME{n-1}`` (n > 1) with one domain and one map role."""
    by_base: dict[str, dict[int, str]] = {}
    for name in s.variables:
        m = _INDEXED.match(name)
        if m and m.group(1) and name == f"{m.group(1)}{int(m.group(2))}":
            by_base.setdefault(m.group(1), {})[int(m.group(2))] = name
    found = {}
    for base, members in by_base.items():
        names = tuple(members[i] for i in sorted(members))
        first = s.variables[names[0]]
        if (len(names) > 1 and sorted(members) == list(range(len(names)))
                and all((s.variables[n].values, s.variables[n].circular) == (first.values, first.circular)
                        for n in names) and len({s.roles.get(n) for n in names}) == 1):
            found[base] = names
    return found


def _chains(s: Structure, candidates: dict[str, tuple[str, ...]],
            alike: dict[str, tuple[str, ...]]) -> dict[str, tuple[str, ...]]:
    """The candidates that are chains, given each other: dropping one may undo another, so until none drops."""
    users: dict[str, list[Term]] = {}
    for term in s.terms:
        for name in term.right:
            users.setdefault(name, []).append(term)
    whole = {name: base for base, names in alike.items() for name in names}  # interchangeable: seen whole
    chosen = dict(candidates)
    while True:
        member_of = {name: (base, i) for base, names in chosen.items() for i, name in enumerate(names)}
        kept = {base: names for base, names in chosen.items()
                if _steady(s, names, member_of, whole, chosen) and _used_whole(names, users, member_of)}
        if kept == chosen:
            return kept
        chosen = kept


def _refs(term: Term, i: int, member_of: Mapping[str, tuple[str, int]], whole: Mapping[str, str]) -> tuple[Ref, ...]:
    """The Right side of member ``i``'s term as the member sees it: chain members by offset, families whole."""
    refs: dict[Ref, None] = {}
    for name in term.right:
        if name in member_of:
            refs[(member_of[name][0], member_of[name][1] - i)] = None
        else:
            refs[(whole.get(name, name), None)] = None
    return tuple(refs)


def _steady(s: Structure, names: tuple[str, ...], member_of: Mapping[str, tuple[str, int]],
            whole: Mapping[str, str], chosen: Mapping[str, tuple[str, ...]]) -> bool:
    """Whether every member's term is the fullest one's, relative to its index, but for offsets out of the
    families (the first steps of a chain), which may also have a form of their own."""
    owners = [s.owner[n] for n in names]
    if any(t.left != (n,) for t, n in zip(owners, names)):
        return False
    refs = [frozenset(_refs(t, i, member_of, whole)) for i, t in enumerate(owners)]
    full = max(range(len(names)), key=lambda i: len(refs[i]))
    for i, (term, seen) in enumerate(zip(owners, refs)):
        inside = frozenset(r for r in refs[full] if r[1] is None or 0 <= i + r[1] < len(chosen[r[0]]))
        if seen != inside or (seen == refs[full] and term.kind != owners[full].kind):
            return False
    return True


def _used_whole(names: tuple[str, ...], users: Mapping[str, list[Term]],
                member_of: Mapping[str, tuple[str, int]]) -> bool:
    """Whether each term using a member, but a chain member's own, uses all members (an arrow from the node
    would otherwise claim more than the terms say)."""
    group = set(names)
    return all(group <= set(term.right) for name in names for term in users.get(name, ())
               if not all(left in member_of for left in term.left))


def _acyclic(s: Structure, grouped: Mapping[str, tuple[str, ...]]) -> bool:
    node_of = {name: base for base, names in grouped.items() for name in names}
    index = {node: i for i, node in enumerate(dict.fromkeys(node_of.get(n, n) for n in s.variables))}
    edges = {(index[node_of.get(r, r)], index[node_of.get(left, left)]) for t in s.terms for r in t.right
             for left in t.left}
    try:
        layers(len(index), [(a, b) for a, b in edges if a != b])
    except ValueError:
        return False
    return True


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
    alike, chains = grouped(s)
    families = {**alike, **chains}
    base_of = {members[0]: base for base, members in families.items()}
    later = {n for members in families.values() for n in members[1:]}
    drawn: list[_Drawn] = []
    node_of: dict[str, int] = {}
    for name in s.variables:
        if name in later:
            continue
        members = families[base_of[name]] if name in base_of else (name,)
        if base_of.get(name) in chains:
            label, detail = _chain_detail(s, members, base_of[name], chains)
            kind = Counter(s.owner[n].kind for n in members).most_common(1)[0][0]  # the steps', not the first's
        else:
            label, detail = _node_detail(s, members, base_of.get(name))
            kind = s.owner[name].kind
        width = max(MIN_W, CHAR_W * len(label) + 2 * PAD + (COUNT_W if len(members) > 1 else 0.0))
        node_of.update(dict.fromkeys(members, len(drawn)))
        drawn.append(_Drawn(label, members, detail, kind, width))
    return drawn, node_of


def _chain_detail(s: Structure, members: tuple[str, ...], base: str,
                  chains: Mapping[str, tuple[str, ...]]) -> tuple[str, str]:
    """(label, tooltip) of a chain's node: its terms relative to the index, ``P(X[i] | X[i-1]) for i in 1..29``."""
    member_of = {name: (b, i) for b, names in chains.items() for i, name in enumerate(names)}
    texts = [_relative_text(s.owner[name], base, member_of, i) for i, name in enumerate(members)]
    runs, start = [], 0
    for i in range(1, len(members) + 1):
        if i == len(members) or texts[i] != texts[start]:  # a run of members with one relative term
            one = s.owner[members[start]].text()
            runs.append(one if i - start == 1 else f"{texts[start]} for i in {start}..{i - 1}")
            start = i
    kinds = ", ".join(dict.fromkeys(s.owner[n].kind for n in members))
    var, role = s.variables[members[0]], s.roles.get(members[0])
    what = f" ({role})" if role else ""
    return (f"{base}[0..{len(members) - 1}]",
            f"{', '.join(members)}{what}: {printable(var.describe())}\n{'; '.join(runs)}, {kinds}")


def _relative_text(term: Term, base: str, member_of: Mapping[str, tuple[str, int]], i: int) -> str:
    """``P(X[i] | X[i-1] U)``: member ``i``'s term, chain members written by their offset from ``i``."""
    def shown(name: str) -> str:
        if name not in member_of:
            return name
        family, at = member_of[name]
        return f"{family}[i{at - i:+d}]" if at != i else f"{family}[i]"

    right = " ".join(shown(name) for name in term.right)
    return f"P({base}[i] | {right})" if right else f"P({base}[i])"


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


def _with_bends(widths: Sequence[float], edges: Mapping[tuple[int, int], str | None]) -> _Bent:
    layer_of = layers(len(widths), list(edges))
    bent = _Bent(layer_of, list(widths), [[] for _ in widths], [[] for _ in widths], [])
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
    edges = _term_arrows(s, node_of)
    loops = {a: mark for (a, b), mark in edges.items() if a == b}  # a chain's own arrow: a loop on its node
    spacing = [d.width + (2 * LOOP_W if i in loops else 0.0) for i, d in enumerate(drawn)]  # room on both sides
    bent = _with_bends(spacing, {edge: mark for edge, mark in edges.items() if edge[0] != edge[1]})
    dummy = [v >= len(drawn) for v in range(len(bent.widths))]
    order = ordered(bent.layer_of, bent.down, bent.up)
    x = _coordinates(order, bent.widths, dummy, [d + u for d, u in zip(bent.down, bent.up)])
    left = min(at - w / 2 for at, w in zip(x, bent.widths))
    x = [at - left + MARGIN for at in x]
    y = [MARGIN + NODE_H / 2 + layer * LAYER_GAP for layer in bent.layer_of]
    nodes = tuple(Node(d.label, d.members, s.roles.get(d.members[0]), d.kind if d.kind in MARKED else None,
                       d.detail, x[i], y[i], d.width) for i, d in enumerate(drawn))
    arrows = tuple(_arrow(chain, mark, nodes, x, y) for chain, mark in bent.chains) + tuple(
        _loop(nodes[i], mark) for i, mark in loops.items())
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


def _loop(node: Node, mark: str | None) -> Arrow:
    """A chain's arrow from a member to the next: out of the node's right side (its cards) and back into it."""
    right, out = node.x + node.width / 2, node.x + node.width / 2 + LOOP_W
    points = ((right + STACK, node.y - 8.0), (out, node.y - 8.0), (out, node.y + 8.0), (right, node.y + 8.0))
    return Arrow(node.label, node.label, points, mark)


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
