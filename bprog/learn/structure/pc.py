"""The PC algorithm (PC-stable): a skeleton from conditional-independence tests, then orientations.

Test of X _||_ Y | Z on the counts n[z, x, y] (one ``bincount``), with
``e = n_xz n_yz / n_z``: the G statistic ``2 sum n ln(n / e)`` or Pearson's
``sum (n - e)^2 / e``, against a chi-square whose degrees of freedom are
``sum_z (x values seen in z - 1)(y values seen in z - 1)`` (a stratum without
data adds none); p = ``scipy.stats.chi2.sf``. Zero degrees of freedom give
p = 1: the data cannot tell the two apart.

Skeleton: from the complete graph (less the pairs both of whose arcs are
forbidden), for sizes 0, 1, 2, ... of the conditioning set, every pair still
adjacent is tested given each set of that size drawn from the neighbours of
one end as they were when the size began (so the order of the variables does
not matter); p > alpha removes the edge and keeps the set as its separating
set. A required pair is never removed. ``max_condition`` bounds the size.

Orientation: required arcs first (a forbidden direction orients the other
way), then each v-structure x -> z <- y (x, y apart and z not in their
separating set), then Meek's rules 1-3 to a fixed point; an orientation that
would close a directed cycle is skipped. What stays undirected is oriented
into a DAG by Dor and Tarsi's extension (a sink whose undirected neighbours
are adjacent to all its neighbours first; any sink when no such node is left).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.stats import chi2

from ...errors import LimitError
from .coded import Coded
from .search import Constraints, path_exists

if TYPE_CHECKING:
    from ...progress import Progress

MAX_TESTS = 500_000  # independence tests one search may run


@dataclass(frozen=True)
class Independence:
    coded: Coded
    test: str = "g"

    def p_value(self, x: int, y: int, given: tuple[int, ...]) -> float:
        counts = self.coded.family((x, y), given).counts
        n = counts.reshape(-1, self.coded.cards[x], self.coded.cards[y]).astype(float)
        n = n[n.sum(axis=(1, 2)) > 0]
        n_xz, n_yz = n.sum(axis=2, keepdims=True), n.sum(axis=1, keepdims=True)
        expected = n_xz * n_yz / n.sum(axis=(1, 2), keepdims=True)
        dof = int((((n_xz[:, :, 0] > 0).sum(axis=1) - 1) * ((n_yz[:, 0, :] > 0).sum(axis=1) - 1)).sum())
        if dof <= 0:
            return 1.0
        seen = n > 0
        if self.test == "g":
            statistic = 2.0 * float((n[seen] * np.log(n[seen] / expected[seen])).sum())
        else:
            positive = expected > 0
            statistic = float(((n[positive] - expected[positive]) ** 2 / expected[positive]).sum())
        return float(chi2.sf(statistic, dof))


@dataclass(frozen=True)
class Skeleton:
    adjacent: frozenset[frozenset[int]]
    separated: dict[frozenset[int], tuple[int, ...]]
    tests: int


def skeleton(independence: Independence, constraints: Constraints, alpha: float, max_condition: int | None,
             progress: Progress | None = None) -> Skeleton:
    n = len(independence.coded.variables)
    required = {frozenset(arc) for arc in constraints.required}
    edges = {frozenset((a, b)) for a, b in itertools.combinations(range(n), 2)
             if not ((a, b) in constraints.forbidden and (b, a) in constraints.forbidden)}
    separated: dict[frozenset[int], tuple[int, ...]] = {}
    tests, size = [0], 0
    while max_condition is None or size <= max_condition:
        neighbours = {v: {u for e in edges if v in e for u in e if u != v} for v in range(n)}
        if all(len(neighbours[v]) - 1 < size for v in range(n)):
            break
        for edge in sorted(edges - required, key=sorted):
            given = _separating_set(independence, edge, neighbours, size, alpha, tests)
            if given is not None:
                edges.discard(edge)
                separated[edge] = given
        if progress is not None:
            progress.advance(1, note=f"conditioning sets of {size}, {len(edges)} edges, {tests[0]} tests")
        size += 1
    return Skeleton(frozenset(edges), separated, tests[0])


def _separating_set(independence: Independence, edge: frozenset[int], neighbours: dict[int, set[int]], size: int,
                    alpha: float, tests: list[int]) -> tuple[int, ...] | None:
    """The first set of ``size`` neighbours of either end given which the ends test independent; ``tests[0]``
    counts the tests run."""
    x, y = sorted(edge)
    seen: set[tuple[int, ...]] = set()
    for given in itertools.chain(itertools.combinations(sorted(neighbours[x] - {y}), size),
                                 itertools.combinations(sorted(neighbours[y] - {x}), size)):
        if given in seen:
            continue
        seen.add(given)
        tests[0] += 1
        if tests[0] > MAX_TESTS:
            raise LimitError(f"the PC search needs more than {MAX_TESTS} independence tests; bound the "
                             "conditioning sets with --max-parents K, or use --method hill")
        if independence.p_value(x, y, given) > alpha:
            return given
    return None


class _Pattern:
    """A partially directed graph: ``arcs`` directed, ``links`` undirected (as frozensets)."""

    def __init__(self, n: int, adjacent: frozenset[frozenset[int]]) -> None:
        self.n = n
        self.links = set(adjacent)
        self.arcs: set[tuple[int, int]] = set()

    def adjacent(self, a: int, b: int) -> bool:
        return frozenset((a, b)) in self.links or (a, b) in self.arcs or (b, a) in self.arcs

    def orient(self, a: int, b: int) -> bool:
        """a -> b, if a - b is undirected and the arc closes no directed cycle."""
        link = frozenset((a, b))
        if link not in self.links or path_exists(b, a, lambda node: [c for p, c in self.arcs if p == node]):
            return False
        self.links.discard(link)
        self.arcs.add((a, b))
        return True

    def undirected(self, a: int) -> set[int]:
        return {b for link in self.links if a in link for b in link if b != a}


def orient(n: int, found: Skeleton, constraints: Constraints) -> list[set[int]]:
    """The parents of each node of a DAG in the equivalence class the skeleton and separating sets give."""
    pattern = _Pattern(n, found.adjacent)
    for a, b in sorted(constraints.required):
        pattern.orient(a, b)
    for a, b in sorted(constraints.forbidden):
        pattern.orient(b, a)
    for z in range(n):
        for x, y in itertools.combinations(sorted(pattern.undirected(z) | {p for p, c in pattern.arcs if c == z}), 2):
            if not pattern.adjacent(x, y) and z not in found.separated.get(frozenset((x, y)), ()):
                pattern.orient(x, z)  # each does nothing if that side is oriented already
                pattern.orient(y, z)
    while _meek(pattern):
        pass
    return _extension(pattern)


def _meek(pattern: _Pattern) -> bool:
    """One pass of Meek's rules 1-3; whether any edge was oriented."""
    changed = False
    for link in sorted(pattern.links, key=sorted):
        for b, c in (tuple(sorted(link)), tuple(sorted(link))[::-1]):
            if link in pattern.links and _implied(pattern, b, c):
                changed |= pattern.orient(b, c)
    return changed


def _implied(pattern: _Pattern, b: int, c: int) -> bool:
    """Whether b - c must be b -> c."""
    into_b = [a for a, t in pattern.arcs if t == b]
    if any(a != c and not pattern.adjacent(a, c) for a in into_b):  # rule 1
        return True
    if any((b, m) in pattern.arcs and (m, c) in pattern.arcs for m in range(pattern.n)):  # rule 2
        return True
    parents_of_c = [m for m in pattern.undirected(b) if (m, c) in pattern.arcs]  # rule 3
    return any(not pattern.adjacent(m1, m2) for m1, m2 in itertools.combinations(parents_of_c, 2))


def _extension(pattern: _Pattern) -> list[set[int]]:
    parents: list[set[int]] = [set() for _ in range(pattern.n)]
    for a, b in pattern.arcs:
        parents[b].add(a)
    left = set(range(pattern.n))
    links = set(pattern.links)
    arcs = set(pattern.arcs)
    while left:
        sinks = [x for x in sorted(left) if not any(p == x and c in left for p, c in arcs)]
        chosen = next((x for x in sinks if _clique_around(x, left, links, arcs)), sinks[0])
        for link in [e for e in links if chosen in e]:
            other = next(iter(link - {chosen}))
            parents[chosen].add(other)
            links.discard(link)
            arcs.add((other, chosen))
        left.discard(chosen)
    return parents


def _clique_around(x: int, left: set[int], links: set[frozenset[int]], arcs: set[tuple[int, int]]) -> bool:
    def adjacent(a: int, b: int) -> bool:
        return frozenset((a, b)) in links or (a, b) in arcs or (b, a) in arcs

    linked = [y for y in left if frozenset((x, y)) in links]
    around = [y for y in left if y != x and adjacent(x, y)]
    return all(adjacent(y, z) for y in linked for z in around if z != y)
