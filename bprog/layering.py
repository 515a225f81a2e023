"""Layers and orders of a directed acyclic graph on nodes 0..n-1, as a layered (Sugiyama style) drawing needs them.

A node's layer is its depth (the longest chain of arrows above it); the order within each layer is improved by
barycentre sweeps and swaps of neighbours (the order with the fewest crossings between adjacent layers is kept).
:mod:`bprog.graph` lays out a program's decomposition with them.
"""

from __future__ import annotations

from collections import deque
from typing import Sequence

SWEEPS = 8
TRANSPOSE_WORK = 400_000  # node and arrow pairs the passes of neighbour swaps may compare in all (see _transpose)


def layers(count: int, edges: Sequence[tuple[int, int]]) -> list[int]:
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
    values seen so far (comparing every pair of arrows costs n**2 in time and memory; see
    bench/results/source-figures.md)."""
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

    At most ``passes`` passes (see :func:`ordered`).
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


def ordered(layer_of: list[int], down: list[list[int]], up: list[list[int]]) -> list[list[int]]:
    """Nodes per layer, in an order found by barycentre sweeps (the one with the fewest crossings)."""
    order: list[list[int]] = [[] for _ in range(max(layer_of) + 1)]
    for v, layer in enumerate(layer_of):
        order[layer].append(v)
    best, fewest = [list(r) for r in order], _crossings(order, down)
    # A pass of neighbour swaps compares each pair of adjacent nodes, at the product of their arrow counts: in
    # all, at most TRANSPOSE_WORK such comparisons, so none for thousands of nodes with long arrows (which keep
    # the barycentre order alone; bench/results/source-figures.md).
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
