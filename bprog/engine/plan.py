"""Plan a question from structure alone: scopes, cardinalities, who is searched, known and free.

A plan never sees a number of a table. It prunes barren terms, decides how
each kept term enters (a constant, a slice by the Known values, a group of
slices gathered at once, or a soft-evidence weight vector supplied per row),
picks an elimination order by greedy min-fill (ties by min-weight), and lists
the steps with their sizes, so the largest table a question needs is known
before anything is allocated. :mod:`bprog.engine.bind` turns it into arrays;
:mod:`bprog.engine.execute` runs it under a semiring.

Three modes share the same machinery:

* ``answer``: sum out the free variables, keep a table over the searched ones;
* ``max``: sum out the free variables, then max out the searched ones
  (marginal MAP; plain MPE when nothing is free), recording argmax tables;
* ``sum``: sum out the free variables, then the searched ones, recording each
  searched variable's table (forward filtering, for exact backward sampling;
  its result is log P(evidence)).
"""

from __future__ import annotations

import heapq
import math
from types import MappingProxyType
from dataclasses import dataclass
from functools import cached_property
from typing import Callable, Literal, Mapping, Sequence

from .structure import Decomposition, TermShape, detached, prune_barren

Mode = Literal["answer", "max", "sum"]
MODES: tuple[str, ...] = ("answer", "max", "sum")


@dataclass(frozen=True)
class Source:
    """How a factor of the plan enters: from terms (sliced or not), or from soft evidence.

    ``terms`` has one term index, or several for a group (same free variables,
    one Known variable each, stacked and gathered in one call). ``perms`` put
    each term's axes known-first. ``soft`` names the variable of a soft-evidence factor.
    """

    terms: tuple[int, ...]
    perms: tuple[tuple[int, ...], ...]
    known: tuple[str, ...]
    vars: tuple[str, ...]
    soft: str | None = None

    @property
    def grouped(self) -> bool:
        return len(self.terms) > 1

    @property
    def batched(self) -> bool:
        """True when the factor depends on the evidence row (sliced, or soft evidence)."""
        return bool(self.known) or self.soft is not None


@dataclass(frozen=True)
class Step:
    """Combine factors ``inputs`` over ``union``; reduce ``eliminate`` by ``reduce`` (or keep all)."""

    inputs: tuple[int, ...]
    union: tuple[str, ...]
    input_vars: tuple[tuple[str, ...], ...]  # per input: its variables
    union_cards: tuple[int, ...]
    eliminate: str | None
    reduce: Literal["sum", "max"] | None
    output: int
    size: int  # entries of the union table, per evidence row
    record: bool = False  # keep the union table (sampling) or the argmax (max)

    @cached_property
    def perms(self) -> tuple[tuple[int, ...], ...]:
        """Per input: its axes put in union order (derived when a log-space step first combines)."""
        position = {v: i for i, v in enumerate(self.union)}
        out = []
        for names in self.input_vars:
            places = [position[v] for v in names]
            out.append(tuple(sorted(range(len(places)), key=places.__getitem__)))
        return tuple(out)

    @cached_property
    def shapes(self) -> tuple[tuple[int, ...], ...]:
        """Per input: the union shape with 1 where it lacks a variable."""
        out = []
        for names in self.input_vars:
            present = set(names)
            out.append(tuple(c if v in present else 1 for v, c in zip(self.union, self.union_cards)))
        return tuple(out)


@dataclass(frozen=True)
class Plan:
    """A frozen plan: factors' sources, elimination order, steps, and what they cost."""

    mode: Mode
    search: tuple[str, ...]
    known: tuple[str, ...]
    free: tuple[str, ...]
    soft: tuple[str, ...]
    cards: Mapping[str, int]
    sources: Mapping[int, Source]
    factor_vars: Mapping[int, tuple[str, ...]]
    order: tuple[str, ...]
    steps: tuple[Step, ...]
    final: int
    kept: tuple[int, ...]
    pruned: tuple[int, ...]  # barren terms, and parts cut off from the searched variables by the evidence
    largest: int
    cost: int

    @property
    def configurations(self) -> int:
        """How many joint configurations the Known variables have."""
        return math.prod(self.cards[n] for n in self.known)

    @property
    def answer_size(self) -> int:
        return math.prod(self.cards[n] for n in self.search)


class _Graph:
    """The interaction graph of the live factors, with greedy min-fill elimination.

    Variables get integer ids and their neighbours a bit mask. Each vertex keeps its degree, the
    number of edges among its neighbours and the size of its clique (the product of the
    cardinalities), updated edge by edge as vertices are eliminated: its fill-in is then
    ``degree * (degree - 1) / 2 - edges`` without looking at its neighbours again, and only the
    vertices whose numbers changed are put back in the heap. The order is that of recomputing
    every key after every elimination (``tests/test_engine_ordering.py`` checks it against that).
    """

    def __init__(self, scopes: Sequence[Sequence[str]], card: Mapping[str, int]) -> None:
        ids: dict[str, int] = {}
        for scope in scopes:
            for v in scope:
                ids.setdefault(v, len(ids))
        self.ids = ids
        self.names = list(ids)
        self.card = [card[v] for v in self.names]
        mask = [0] * len(ids)
        for scope in scopes:
            bits = 0
            for v in scope:
                bits |= 1 << ids[v]
            for v in scope:
                mask[ids[v]] |= bits
        for i in range(len(mask)):
            mask[i] &= ~(1 << i)
        self.mask = mask
        self.degree = [m.bit_count() for m in mask]
        self.edges = []  # among each vertex's neighbours
        self.clique = []
        for i, m in enumerate(mask):
            near = _bits(m)
            self.edges.append(sum([(m & mask[a]).bit_count() for a in near]) // 2)
            self.clique.append(math.prod([self.card[a] for a in near], start=self.card[i]))

    def _key(self, v: int, rank: int, version: int) -> tuple[int, int, int, int, int]:
        d = self.degree[v]
        return d * (d - 1) // 2 - self.edges[v], self.clique[v], rank, version, v

    def _remove(self, v: int) -> tuple[list[int], int]:
        """Take ``v`` out of the graph; its neighbours, as a list and as a mask."""
        mask, edges, degree, clique, card = self.mask, self.edges, self.degree, self.clique, self.card
        near_mask, keep = mask[v], ~(1 << v)
        near = _bits(near_mask)
        for u in near:
            mask[u] &= keep
            edges[u] -= (mask[u] & near_mask).bit_count()  # the edges from v to u's other neighbours
            degree[u] -= 1
            clique[u] //= card[v]
        mask[v] = 0
        return near, near_mask

    def _link(self, a: int, b: int) -> int:
        """Add the edge a-b; the vertices (besides a and b) whose neighbours it links."""
        mask, edges = self.mask, self.edges
        common = mask[a] & mask[b]
        shared = common.bit_count()
        edges[a] += shared
        edges[b] += shared
        for w in _bits(common):
            edges[w] += 1
        mask[a] |= 1 << b
        mask[b] |= 1 << a
        self.degree[a] += 1
        self.degree[b] += 1
        self.clique[a] *= self.card[b]
        self.clique[b] *= self.card[a]
        return common

    def order(self, eliminate: Sequence[str]) -> list[str]:
        """Eliminate ``eliminate`` greedily (fewest fill-in edges, then smallest clique, then name); the graph
        is updated."""
        ids, mask = self.ids, self.mask
        todo = sorted({ids[v] for v in eliminate if v in ids}, key=self.names.__getitem__)
        rank = {v: i for i, v in enumerate(todo)}
        stamp = dict.fromkeys(todo, 0)
        pending = 0  # not yet eliminated
        for v in todo:
            pending |= 1 << v
        heap = [self._key(v, rank[v], 0) for v in todo]
        heapq.heapify(heap)
        pop, push, key = heapq.heappop, heapq.heappush, self._key
        order: list[int] = []
        while heap:
            entry = pop(heap)
            v = entry[4]
            if stamp.get(v) != entry[3]:
                continue
            order.append(v)
            del stamp[v]
            pending &= ~(1 << v)
            near, near_mask = self._remove(v)
            changed = near_mask
            for a in near:  # v's neighbours become a clique: each missing pair a < b linked once
                missing = near_mask & ~mask[a] & -(2 << a)
                if missing:
                    for b in _bits(missing):
                        changed |= self._link(a, b)
            changed &= pending
            while changed:
                low = changed & -changed
                changed ^= low
                u = low.bit_length() - 1
                stamp[u] = version = stamp[u] + 1
                push(heap, key(u, rank[u], version))
        names = self.names
        return [names[v] for v in order]


def _bits(mask: int) -> list[int]:
    """The positions of the set bits of ``mask``, lowest first."""
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def _sources(terms: Sequence[TermShape], kept: Sequence[int], known: set[str],
             cards: Mapping[str, int]) -> list[Source]:
    """One source per kept term; then terms sliced by one Known variable over the same free axes are grouped."""
    single: list[Source] = []
    for ti in kept:
        names = terms[ti].names
        if known.isdisjoint(names):  # most terms of a question on a large program: taken as they are
            single.append(Source((ti,), (tuple(range(len(names))),), (), names))
            continue
        k_axes = [i for i, n in enumerate(names) if n in known]
        f_axes = [i for i, n in enumerate(names) if n not in known]
        single.append(Source((ti,), (tuple(k_axes + f_axes),), tuple(names[i] for i in k_axes),
                             tuple(names[i] for i in f_axes)))
    groups: dict[tuple, list[int]] = {}
    for i, src in enumerate(single):
        if len(src.known) == 1:
            groups.setdefault((src.vars, cards[src.known[0]]), []).append(i)
    merged: dict[int, Source] = {}
    dropped: set[int] = set()
    for members in groups.values():
        if len(members) < 2:
            continue
        first = single[members[0]]
        merged[members[0]] = Source(tuple(single[i].terms[0] for i in members), tuple(single[i].perms[0] for i in members),
                                    tuple(single[i].known[0] for i in members), first.vars)
        dropped.update(members[1:])
    return [merged.get(i, src) for i, src in enumerate(single) if i not in dropped]


def _step(inputs: tuple[int, ...], union: tuple[str, ...], eliminate: str | None, reduce, output: int,
          factor_vars: Mapping[int, tuple[str, ...]], cards: Mapping[str, int], record: bool) -> Step:
    sizes = tuple([cards[v] for v in union])
    return Step(inputs, union, tuple([factor_vars[fid] for fid in inputs]), sizes, eliminate, reduce, output,
                math.prod(sizes), record)


def plan(terms: Sequence[TermShape], cards: Mapping[str, int], search: Sequence[str], known: Sequence[str] = (),
         soft: Sequence[str] = (), mode: Mode = "answer", positive: Callable[[int], bool] | None = None,
         structure: Decomposition | None = None) -> Plan:
    """Plan P(search | known [, soft evidence on ``soft``]) from the terms' structure and the cardinalities.

    ``positive(i)`` says whether term ``i``'s table has no zero: the one question the planner asks of the
    numbers. In ``answer`` mode a part of the program that the evidence cuts off from the searched
    variables only scales the answer, so it is dropped when all its terms are positive (it can then never
    make the evidence impossible, which keeping it would report). ``structure`` is ``terms`` indexed
    (:class:`Decomposition`, kept by the program for all its questions): pruning then walks only the kept terms.
    """
    search, known, soft = tuple(search), tuple(known), tuple(soft)
    search_set, known_set = set(search), set(known)
    free = tuple(n for n in cards if n not in search_set and n not in known_set)
    if structure is not None:
        kept, pruned = structure.prune(search + known + soft)
    else:
        kept, pruned = prune_barren(terms, set(free) - set(soft))
    if mode == "answer" and positive is not None and known:  # without evidence every kept term reaches the search
        drop = {ti for part in detached(terms, kept, known_set, search_set, set(soft))
                if all(positive(ti) for ti in part) for ti in part}
        if drop:
            kept, pruned = [ti for ti in kept if ti not in drop], sorted(set(pruned) | drop)

    sources: dict[int, Source] = {}
    factor_vars: dict[int, tuple[str, ...]] = {}
    for fid, src in enumerate(_sources(terms, kept, known_set, cards)):
        sources[fid], factor_vars[fid] = src, src.vars
    for name in soft:
        fid = len(sources)
        sources[fid], factor_vars[fid] = Source((), (), (), (name,), soft=name), (name,)

    graph = _Graph(list(factor_vars.values()), cards)
    order = graph.order(free)  # (the variables no factor has are left out)
    phases = [(v, "sum") for v in order]
    if mode != "answer":
        searched = graph.order(search)
        order += searched
        phases += [(v, mode) for v in searched]

    steps: list[Step] = []
    next_id = len(sources)
    live = dict.fromkeys(factor_vars)  # the factors not yet combined, in creation order
    holding: dict[str, dict[int, None]] = {}  # variable -> live factors over it, in creation order
    for fid, vs in factor_vars.items():
        for v in vs:
            holding.setdefault(v, {})[fid] = None
    for var, reduce in phases:
        inputs = tuple(holding.pop(var, ()))
        union = tuple(dict.fromkeys([v for fid in inputs for v in factor_vars[fid]]))
        out_vars = tuple([v for v in union if v != var])
        if mode != "answer":  # large recorded tables: max and argmax run fastest over the last, contiguous axis
            union = out_vars + (var,)
        record = reduce != "sum" or mode == "sum" and var in search_set
        steps.append(_step(inputs, union, var, reduce, next_id, factor_vars, cards, record))
        factor_vars[next_id] = out_vars
        for fid in inputs:
            del live[fid]
            for v in factor_vars[fid]:
                if v != var:
                    del holding[v][fid]
        live[next_id] = None
        for v in out_vars:
            holding[v][next_id] = None
        next_id += 1
    final_vars = search if mode == "answer" else ()
    steps.append(_step(tuple(live), final_vars, None, None, next_id, factor_vars, cards, False))
    factor_vars[next_id] = final_vars
    largest = max(s.size for s in steps)
    cost = sum(s.size * max(len(s.inputs), 1) for s in steps)
    kept_cards = cards if isinstance(cards, MappingProxyType) else dict(cards)  # read-only already: no copy
    return Plan(mode, search, known, free, soft, kept_cards, sources, factor_vars, tuple(order), tuple(steps),
                next_id, tuple(kept), tuple(pruned), largest, cost)
