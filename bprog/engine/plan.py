"""Plan a question from structure alone: scopes, cardinalities, who is searched, known and free.

A plan never sees a number of a table. It prunes barren terms, decides how
each kept term enters (a constant, a slice by the Known values, a group of
slices gathered at once, or a soft-evidence weight vector supplied per row),
picks an elimination order by greedy min-fill (ties by min-weight), and lists
the steps with their sizes, so the largest table a question needs is known
before anything is allocated. :mod:`bprog.engine.bind` turns it into arrays;
:mod:`bprog.engine.execute` runs it under a semiring.

Planning is most of a question's first answer, so it works on bit masks of the
program's variable ids (in name order) and term indices, which the program's
:class:`~bprog.engine.structure.Decomposition` makes once: a question ORs its
variables' terms' ancestors, reads its interaction graph off each variable's
neighbours and holding terms, finds the parts the evidence cuts off on that
graph, and takes each term's :class:`Source` ready-made. The plans are those of
the plain way on names, field for field (``tests/test_engine_plan_reference.py``).

What happens to the searched variables is the plan's ``searched`` reduction
(:mod:`bprog.engine.semiring`), and the same machinery serves all three:

* ``None``: sum out the free variables, keep a table over the searched ones (an answer);
* :data:`~bprog.engine.semiring.MAX`: sum out the free variables, then max out the searched ones
  (marginal MAP; plain MPE when nothing is free), recording argmax tables;
* :data:`~bprog.engine.semiring.SUM`: sum out the free variables, then the searched ones, recording each
  searched variable's table (forward filtering, for exact backward sampling;
  its result is log P(evidence)).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from functools import cached_property
from itertools import chain, filterfalse
from types import MappingProxyType
from typing import Callable, Mapping, Sequence

from .semiring import MAX, SUM, Reduction
from .structure import Decomposition, Source, TermShape, bits


@dataclass(frozen=True)
class Step:
    """Combine factors ``inputs`` over ``union``; reduce ``eliminate`` by ``reduce`` (or keep all)."""

    inputs: tuple[int, ...]
    union: tuple[str, ...]
    input_vars: tuple[tuple[str, ...], ...]  # per input: its variables
    union_cards: tuple[int, ...]
    eliminate: str | None
    reduce: Reduction | None  # how ``eliminate`` goes: SUM or MAX (None: nothing eliminated)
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

    searched: Reduction | None  # what happens to the searched variables: None keeps them (an answer)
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


# Up to this many vertices to eliminate, min-fill finds each smallest key by scanning them (min() over a dict of
# keys) rather than keeping a heap and skipping its outdated entries
SCAN_UP_TO = 24


class _Graph:
    """The interaction graph of the live factors, with greedy min-fill elimination.

    Variables are integer ids in name order (so that the smallest id breaks a tie as the name does) and
    their neighbours a bit mask. Each vertex that may be eliminated keeps the number of edges among its
    neighbours and the size of its clique (the product of the cardinalities), updated edge by edge as
    vertices are eliminated: its fill-in is then ``degree * (degree - 1) / 2 - edges`` without looking at
    its neighbours again, and only the vertices whose numbers changed get a new key (the smallest is found
    by a scan of the keys, or a heap above :data:`SCAN_UP_TO` vertices). The order is that of recomputing
    every key after every elimination (``tests/test_engine_ordering.py`` checks it against that).
    """

    def __init__(self, scopes: Sequence[Sequence[str]], card: Mapping[str, int]) -> None:
        """The graph of factors over ``scopes`` (by name); every vertex may be eliminated."""
        names = sorted({v for scope in scopes for v in scope})
        ids = {v: i for i, v in enumerate(names)}
        near = [0] * len(names)
        for scope in scopes:
            joined = 0
            for v in scope:
                joined |= 1 << ids[v]
            for v in scope:
                near[ids[v]] |= joined
        everything = (1 << len(names)) - 1
        self._setup(names, ids, [card[v] for v in names], [m & ~(1 << i) for i, m in enumerate(near)], everything,
                    everything)

    @classmethod
    def of(cls, names: Sequence[str], ids: Mapping[str, int], card: list[int], near: list[int], present: int,
           eliminable: int) -> _Graph:
        """The graph over ids ``0 .. len(names) - 1`` given by each vertex's neighbours (a mask; 0 for a vertex not
        ``present``); the numbers min-fill reads are kept for the ``eliminable`` vertices only."""
        graph = object.__new__(cls)
        graph._setup(names, ids, card, near, present, eliminable)
        return graph

    def _setup(self, names: Sequence[str], ids: Mapping[str, int], card: list[int], near: list[int], present: int,
               eliminable: int) -> None:
        self.names, self.ids, self.card, self.mask, self.present = names, ids, card, near, present
        self.edges = edges = [0] * len(near)  # among each vertex's neighbours
        self.clique = clique = [0] * len(near)
        self._keys: dict[int, tuple[int, int, int]] | None = {}  # each eliminable vertex's first key
        self._eliminable = eliminable = eliminable & present
        keys = self._keys
        for v in bits(eliminable):
            m = near[v]
            count, size = 0, card[v]
            for a in bits(m):
                count += (m & near[a]).bit_count()
                size *= card[a]
            d = m.bit_count()
            edges[v], clique[v] = count // 2, size
            keys[v] = (d * (d - 1) // 2 - count // 2, size, v)

    def order(self, eliminate: Sequence[str]) -> list[str]:
        """Eliminate ``eliminate`` greedily (fewest fill-in edges, then smallest clique, then name); the graph
        is updated. The variables not in the graph are left out."""
        ids, todo = self.ids, 0
        for v in eliminate:
            if v in ids:
                todo |= 1 << ids[v]
        names = self.names
        return [names[v] for v in self.eliminate(todo & self.present)]

    def eliminate(self, todo: int) -> list[int]:
        """:meth:`order` by ids: ``todo`` a mask of eliminable vertices of the graph."""
        mask, edges, clique, card = self.mask, self.edges, self.clique, self.card
        current = self._keys  # each pending vertex's key, as last pushed
        if current is None or todo != self._eliminable:  # not the first elimination of all that may be
            current = {}
            for v in bits(todo):
                d = mask[v].bit_count()
                current[v] = (d * (d - 1) // 2 - edges[v], clique[v], v)
        self._keys = None
        heap = list(current.values())
        scan = len(heap) <= SCAN_UP_TO  # few vertices: the smallest key found by min(), without a heap
        if not scan:
            heapq.heapify(heap)
        pop, push = heapq.heappop, heapq.heappush
        pending, order = todo, []
        while current:
            if scan:
                key = min(current.values())
            else:
                key = pop(heap)
                if current.get(key[2]) is not key:  # an older key of that vertex, or one eliminated
                    continue
            v = key[2]
            del current[v]
            order.append(v)
            pending ^= 1 << v
            near, keep, cv = mask[v], ~(1 << v), card[v]
            mask[v] = 0
            rest = near
            while rest:  # v taken out of the graph
                low = rest & -rest
                rest ^= low
                u = low.bit_length() - 1
                mu = mask[u] = mask[u] & keep
                edges[u] -= (mu & near).bit_count()  # the edges from v to u's other neighbours
                clique[u] //= cv
            changed = near
            if key[0]:  # fill-in: v's neighbours become a clique, each missing pair a < b linked once
                changed |= self._link(near)
            rest = changed & pending
            while rest:
                low = rest & -rest
                rest ^= low
                u = low.bit_length() - 1
                d = mask[u].bit_count()
                key = current[u] = (d * (d - 1) // 2 - edges[u], clique[u], u)
                if not scan:
                    push(heap, key)
        return order

    def _link(self, near: int) -> int:
        """Make the vertices ``near`` a clique; the vertices whose numbers changed besides them."""
        mask, edges, clique, card = self.mask, self.edges, self.clique, self.card
        changed = 0
        for a in bits(near):
            missing = near & ~mask[a] & -(2 << a)
            while missing:
                low = missing & -missing
                missing ^= low
                b = low.bit_length() - 1
                common = mask[a] & mask[b]  # the vertices (besides a and b) whose neighbours a-b links
                shared = common.bit_count()
                edges[a] += shared
                edges[b] += shared
                changed |= common
                while common:
                    w = common & -common
                    common ^= w
                    edges[w.bit_length() - 1] += 1
                mask[a] |= low
                mask[b] |= 1 << a
                clique[a] *= card[b]
                clique[b] *= card[a]
        return changed


def _sources(index: Decomposition, kept: Sequence[int], known_mask: int, cards: Mapping[str, int]) -> list[Source]:
    """One source per kept term; then terms sliced by one Known variable over the same free axes are grouped."""
    single: list[Source] = []
    groups: dict[tuple[object, ...], list[int]] = {}
    defaults, masks = index.sources, index.term_masks
    for ti in kept:
        sliced = masks[ti] & known_mask
        if not sliced:  # most terms of a question on a large program: taken as they are
            single.append(defaults[ti])
            continue
        src = index.sliced(ti, sliced)
        if len(src.known) == 1:
            groups.setdefault((src.vars, cards[src.known[0]]), []).append(len(single))
        single.append(src)
    merged: dict[int, Source] = {}
    dropped: set[int] = set()
    for members in groups.values():
        if len(members) < 2:
            continue
        merged[members[0]] = Source(tuple(single[i].terms[0] for i in members), tuple(single[i].perms[0] for i in members),
                                    tuple(single[i].known[0] for i in members), single[members[0]].vars)
        dropped.update(members[1:])
    if not merged:
        return single
    return [merged.get(i, src) for i, src in enumerate(single) if i not in dropped]


_new = object.__new__


def _graph(index: Decomposition, kept: int, known: int, present: int,
           cards: Mapping[str, int]) -> tuple[list[int], list[int]]:
    """Each variable's neighbours in the interaction graph of the ``kept`` terms sliced by the ``known``
    variables (a mask of ids; 0 for a variable not ``present``), and each present variable's cardinality."""
    holders, near, masks, names = index.holders, index.near, index.term_masks, index.names
    adjacency, card = [0] * len(names), [1] * len(names)
    for v in bits(present):
        held = holders[v]
        if held & kept == held:  # every term over v is kept (the common case): its neighbours in all the terms
            adjacency[v] = near[v] & ~known
        else:
            joined = 0
            for t in bits(held & kept):
                joined |= masks[t]
            adjacency[v] = joined & ~known & ~(1 << v)
        card[v] = cards[names[v]]
    return adjacency, card


def _reach(adjacency: Sequence[int], start: int) -> int:
    """The variables joined to ``start`` (a mask of ids) in the graph ``adjacency``, ``start`` included."""
    reached = todo = start
    while todo:
        low = todo & -todo
        new = adjacency[low.bit_length() - 1] & ~reached
        reached |= new
        todo = (todo ^ low) | new
    return reached


def _without_detached(index: Decomposition, adjacency: Sequence[int], kept: int, known: int, present: int,
                      anchors: int, positive: Callable[[int], bool]) -> tuple[int, int]:
    """``kept`` (terms) and ``present`` (variables) without the parts of the program that the Known variables
    cut off from every anchor (a searched or soft-evidence variable), when their terms are all positive.

    Slicing the Known variables splits the kept terms into parts joined by their other variables; a part
    with no anchor multiplies every answer by the same number per evidence row (it is d-separated from the
    searched variables). A term over Known variables only is a part of its own. Parts go by lowest term.
    """
    holders, masks = index.holders, index.term_masks
    rest = 0  # the kept terms of no anchored part: over a variable the anchors do not reach, or over Known ones only
    for v in bits(present & ~_reach(adjacency, anchors & present)):
        rest |= holders[v]
    for v in bits(known):
        for ti in bits(holders[v] & kept & ~rest):
            if not masks[ti] & ~known:
                rest |= 1 << ti
    rest &= kept
    while rest:
        part = rest & -rest
        free = masks[part.bit_length() - 1] & ~known
        joined = _reach(adjacency, free) if free else 0
        for v in bits(joined):
            part |= holders[v] & rest
        rest &= ~part
        if all(positive(ti) for ti in bits(part)):
            kept &= ~part
            present &= ~joined
    return kept, present


def plan(terms: Sequence[TermShape], cards: Mapping[str, int], search: Sequence[str], known: Sequence[str] = (),
         soft: Sequence[str] = (), searched: Reduction | None = None, positive: Callable[[int], bool] | None = None,
         structure: Decomposition | None = None) -> Plan:
    """Plan P(search | known [, soft evidence on ``soft``]) from the terms' structure and the cardinalities.

    ``positive(i)`` says whether term ``i``'s table has no zero: the one question the planner asks of the
    numbers. In an answer (``searched`` None) a part of the program that the evidence cuts off from the searched
    variables only scales the answer, so it is dropped when all its terms are positive (it can then never
    make the evidence impossible, which keeping it would report). ``structure`` is ``terms`` indexed
    (:class:`Decomposition`, kept by the program for all its questions; built here when not given): the
    planner works on bit masks of its variable ids and term indices.
    """
    search, known, soft = tuple(search), tuple(known), tuple(soft)
    index = structure
    if index is None or any(n not in index.ids for n in soft):  # (soft evidence on a variable no term has)
        index = Decomposition(terms, cards)
    search_set = set(search)
    asked = search_set.union(known)
    free = tuple(filterfalse(asked.__contains__, cards))
    bit, names = index.bit, index.names
    known_mask = search_mask = soft_mask = 0
    for name in known:
        known_mask |= bit.get(name, 0)
    for name in search:
        search_mask |= bit.get(name, 0)
    for name in soft:
        soft_mask |= bit[name]
    kept, present = index.reach(search + known + soft)
    present = present & ~known_mask | soft_mask  # the variables of the factors
    adjacency, card = _graph(index, kept, known_mask, present, cards)
    if searched is None and positive is not None and known:  # without evidence every kept term reaches the search
        kept, present = _without_detached(index, adjacency, kept, known_mask, present, search_mask | soft_mask,
                                          positive)
    kept_terms = bits(kept)

    sources: dict[int, Source] = dict(enumerate(_sources(index, kept_terms, known_mask, cards)))
    factor_vars: dict[int, tuple[str, ...]] = {fid: src.vars for fid, src in sources.items()}
    for name in soft:
        fid = len(sources)
        sources[fid], factor_vars[fid] = Source((), (), (), (name,), soft=name), (name,)

    eliminable = present & ~search_mask if searched is None else present
    graph = _Graph.of(names, index.ids, card, adjacency, present, eliminable)
    order = [names[v] for v in graph.eliminate(present & ~search_mask)]  # (variables no factor has: left out)
    reduced = [] if searched is None else [names[v] for v in graph.eliminate(present & search_mask)]
    steps, final, largest, cost = _steps(order, reduced, factor_vars, search, search_set, searched, cards)
    kept_cards = cards if isinstance(cards, MappingProxyType) else dict(cards)  # read-only already: no copy
    planned = _new(Plan)  # a frozen dataclass, without its __init__'s object.__setattr__ per field
    planned.__dict__.update({"searched": searched, "search": search, "known": known, "free": free, "soft": soft,
                             "cards": kept_cards, "sources": sources, "factor_vars": factor_vars,
                             "order": tuple(order + reduced), "steps": steps, "final": final,
                             "kept": tuple(kept_terms), "pruned": tuple(bits(index.every_term & ~kept)),
                             "largest": largest, "cost": cost})
    return planned


def _steps(order: Sequence[str], searched: Sequence[str], factor_vars: dict[int, tuple[str, ...]],
           search: tuple[str, ...], search_set: set[str], searched_by: Reduction | None,
           cards: Mapping[str, int]) -> tuple[tuple[Step, ...], int, int, int]:
    """The steps summing out ``order``, then reducing ``searched`` by ``searched_by``, from the factors ``factor_vars``
    (extended here with each step's output), then the final product; the final factor's id, the largest
    step's size and the cost (each step's size times its inputs)."""
    steps: list[Step] = []
    next_id = len(factor_vars)
    live = (1 << next_id) - 1  # the factors not yet combined (by id: in creation order)
    holding: dict[str, int] = {}  # variable -> the live factors over it
    for fid, vs in factor_vars.items():
        mine = 1 << fid
        for v in vs:
            holding[v] = holding.get(v, 0) | mine
    largest = cost = 0
    answer = searched_by is None
    inputs: tuple[int, ...]
    input_vars: tuple[tuple[str, ...], ...]
    reduce: Reduction
    for var in chain(order, searched):
        held = holding.pop(var, 0)
        low = held & -held
        rest = held ^ low
        if rest and not rest & (rest - 1):  # two inputs, the most common step
            inputs = (low.bit_length() - 1, rest.bit_length() - 1)
            input_vars = (factor_vars[inputs[0]], factor_vars[inputs[1]])
            joined = dict.fromkeys(input_vars[0] + input_vars[1])  # the union in order of first appearance
        else:
            inputs = _ids(held)
            input_vars = tuple([factor_vars[fid] for fid in inputs])
            joined = dict.fromkeys(sum(input_vars, ()))
        union = tuple(joined)
        joined.pop(var, None)
        out_vars = tuple(joined)
        if answer:
            reduce, record = SUM, False
        else:  # large recorded tables: max and argmax run fastest over the last, contiguous axis
            union = out_vars + (var,)
            record = var in search_set  # a searched variable: its table (sampling) or its argmax (max) is kept
            reduce = MAX if record and searched_by is MAX else SUM
        step = _step(inputs, union, input_vars, var, reduce, next_id, cards, record)
        steps.append(step)
        if step.size > largest:
            largest = step.size
        cost += step.size * (len(inputs) or 1)
        factor_vars[next_id] = out_vars
        output = 1 << next_id
        live = live & ~held | output
        for v in out_vars:
            holding[v] = holding[v] & ~held | output
        next_id += 1
    inputs = _ids(live)
    final_vars = search if answer else ()
    step = _step(inputs, final_vars, tuple([factor_vars[fid] for fid in inputs]), None, None, next_id, cards, False)
    steps.append(step)
    factor_vars[next_id] = final_vars
    return tuple(steps), next_id, max(largest, step.size), cost + step.size * (len(inputs) or 1)


def _ids(mask: int) -> tuple[int, ...]:
    """The factor ids in ``mask``, lowest first (most steps combine two factors)."""
    low = mask & -mask
    rest = mask ^ low
    if rest & (rest - 1) == 0:
        return (low.bit_length() - 1, rest.bit_length() - 1) if rest else (low.bit_length() - 1,) if low else ()
    return tuple(bits(mask))


def _step(inputs: tuple[int, ...], union: tuple[str, ...], input_vars: tuple[tuple[str, ...], ...],
          eliminate: str | None, reduce: Reduction | None, output: int, cards: Mapping[str, int], record: bool) -> Step:
    sizes = tuple(map(cards.__getitem__, union))
    step = _new(Step)  # a frozen dataclass, without its __init__'s object.__setattr__ per field (a step per variable)
    step.__dict__.update({"inputs": inputs, "union": union, "input_vars": input_vars, "union_cards": sizes,
                          "eliminate": eliminate, "reduce": reduce, "output": output, "size": math.prod(sizes),
                          "record": record})
    return step
