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
from dataclasses import dataclass
from typing import Callable, Literal, Mapping, Sequence

from .structure import TermShape, detached, prune_barren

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
    perms: tuple[tuple[int, ...], ...]  # per input: its axes put in union order
    shapes: tuple[tuple[int, ...], ...]  # per input: the union shape with 1 where it lacks a variable
    eliminate: str | None
    reduce: Literal["sum", "max"] | None
    output: int
    size: int  # entries of the union table, per evidence row
    record: bool = False  # keep the union table (sampling) or the argmax (max)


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
    """The interaction graph of the live factors, with greedy min-fill elimination."""

    def __init__(self, scopes: Sequence[Sequence[str]], card: Mapping[str, int]) -> None:
        self.nb: dict[str, set[str]] = {}
        for scope in scopes:
            for v in scope:
                self.nb.setdefault(v, set()).update(u for u in scope if u != v)
        self.log_card = {v: math.log(card[v]) for v in self.nb}

    def _key(self, v: str, rank: Mapping[str, int]) -> tuple[int, float, int]:
        nb = self.nb[v]
        fill = 0
        if len(nb) > 1:  # pairs of neighbours not yet linked: per neighbour, the others it lacks (set ops, in C)
            graph = self.nb
            fill = (sum(len(nb - graph[a]) for a in nb) - len(nb)) // 2
        log_card = self.log_card
        weight = log_card[v] + sum(log_card[u] for u in nb)
        return fill, round(weight, 9), rank[v]

    def order(self, eliminate: Sequence[str]) -> list[str]:
        """Eliminate ``eliminate`` greedily (fewest fill-in edges, then smallest clique); the graph is updated."""
        todo = [v for v in eliminate if v in self.nb]
        rank = {v: i for i, v in enumerate(sorted(todo))}
        stamp = dict.fromkeys(todo, 0)
        heap = [(self._key(v, rank), 0, v) for v in todo]
        heapq.heapify(heap)
        order: list[str] = []
        while heap:
            key, version, v = heapq.heappop(heap)
            if v not in stamp or version != stamp[v]:
                continue
            order.append(v)
            del stamp[v]
            nb = self.nb.pop(v)
            for u in nb:
                self.nb[u].discard(v)
                self.nb[u].update(nb - {u})
            touched = set(nb)
            for u in nb:
                touched.update(self.nb[u])
            for u in touched:
                if u in stamp:
                    stamp[u] += 1
                    heapq.heappush(heap, (self._key(u, rank), stamp[u], u))
        return order


def _sources(terms: Sequence[TermShape], kept: Sequence[int], known: set[str],
             cards: Mapping[str, int]) -> list[Source]:
    """One source per kept term; then terms sliced by one Known variable over the same free axes are grouped."""
    single: list[Source] = []
    for ti in kept:
        names = terms[ti].names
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
    perms, shapes = [], []
    position = {v: i for i, v in enumerate(union)}
    for fid in inputs:
        vars_ = factor_vars[fid]
        perms.append(tuple(sorted(range(len(vars_)), key=lambda i: position[vars_[i]])))
        present = set(vars_)
        shapes.append(tuple(cards[v] if v in present else 1 for v in union))
    size = math.prod(cards[v] for v in union)
    return Step(inputs, union, tuple(perms), tuple(shapes), eliminate, reduce, output, size, record)


def plan(terms: Sequence[TermShape], cards: Mapping[str, int], search: Sequence[str], known: Sequence[str] = (),
         soft: Sequence[str] = (), mode: Mode = "answer", positive: Callable[[int], bool] | None = None) -> Plan:
    """Plan P(search | known [, soft evidence on ``soft``]) from the terms' structure and the cardinalities.

    ``positive(i)`` says whether term ``i``'s table has no zero: the one question the planner asks of the
    numbers. In ``answer`` mode a part of the program that the evidence cuts off from the searched
    variables only scales the answer, so it is dropped when all its terms are positive (it can then never
    make the evidence impossible, which keeping it would report).
    """
    search, known, soft = tuple(search), tuple(known), tuple(soft)
    search_set, known_set = set(search), set(known)
    free = tuple(n for n in cards if n not in search_set and n not in known_set)
    kept, pruned = prune_barren(terms, set(free) - set(soft))
    if mode == "answer" and positive is not None:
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

    live = {fid: set(vs) for fid, vs in factor_vars.items()}
    graph = _Graph(list(live.values()), cards)
    in_use = {v for vs in live.values() for v in vs}
    order = graph.order([v for v in free if v in in_use])
    phases = [(v, "sum") for v in order]
    if mode != "answer":
        searched = graph.order([v for v in search if v in in_use])
        order += searched
        phases += [(v, mode) for v in searched]

    steps: list[Step] = []
    next_id = len(sources)
    holding: dict[str, dict[int, None]] = {}  # variable -> live factors over it, in creation order
    for fid, vs in live.items():
        for v in vs:
            holding.setdefault(v, {})[fid] = None
    for var, reduce in phases:
        inputs = tuple(holding.pop(var, {}))
        union = _union(inputs, factor_vars)
        out_vars = tuple(v for v in union if v != var)
        if mode != "answer":  # large recorded tables: max and argmax run fastest over the last, contiguous axis
            union = out_vars + (var,)
        record = reduce != "sum" or mode == "sum" and var in search_set
        steps.append(_step(inputs, union, var, reduce, next_id, factor_vars, cards, record))
        factor_vars[next_id] = out_vars
        for fid in inputs:
            live.pop(fid)
            for v in factor_vars[fid]:
                if v != var:
                    holding[v].pop(fid, None)
        live[next_id] = set(out_vars)
        for v in out_vars:
            holding[v][next_id] = None
        next_id += 1
    final_vars = search if mode == "answer" else ()
    steps.append(_step(tuple(live), final_vars, None, None, next_id, factor_vars, cards, False))
    factor_vars[next_id] = final_vars
    largest = max(s.size for s in steps)
    cost = sum(s.size * max(len(s.inputs), 1) for s in steps)
    return Plan(mode, search, known, free, soft, dict(cards), sources, factor_vars, tuple(order), tuple(steps),
                next_id, tuple(kept), tuple(pruned), largest, cost)


def _union(inputs: tuple[int, ...], factor_vars: Mapping[int, tuple[str, ...]]) -> tuple[str, ...]:
    seen: dict[str, None] = {}
    for fid in inputs:
        for v in factor_vars[fid]:
            seen.setdefault(v, None)
    return tuple(seen)
