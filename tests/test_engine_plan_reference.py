"""The planner against a plain one, field for field, on random decompositions and questions.

:func:`bprog.engine.plan.plan` works on bit masks of the program's variable ids and term indices
(:class:`~bprog.engine.structure.Decomposition`): each term's ancestors made once, the interaction graph
and the evidence-detached parts found on masks, min-fill by a scan or a heap. Here the same plan is made
the plain way, on names: barren terms by :func:`~bprog.engine.structure.prune_barren`'s worklist, the
detached parts by a union-find over names, the order by greedy min-fill with every key recomputed
(``plain_min_fill`` of test_engine_ordering.py), the steps by combining the factors that hold each variable,
every step's size from the cardinalities. Every field of the plan must be equal: sources, order, steps,
kept, pruned, largest, cost; with and without the program's structure, in the three modes, with soft
evidence, on decompositions that are not DAGs of terms, and with the walk up the parents and the heap
that larger programs use.
"""

from __future__ import annotations

import math
from unittest import mock

from hypothesis import given, settings
from hypothesis import strategies as st
from test_engine_ordering import decompositions, plain_min_fill

from bprog.engine import plan as planner
from bprog.engine import structure
from bprog.engine.plan import plan
from bprog.engine.semiring import MAX, SUM
from bprog.engine.structure import Decomposition, TermShape, bits, prune_barren


def plain_detached(terms, kept, known, anchors) -> list[list[int]]:
    """The kept terms' parts (joined by variables not known) with no anchor, by first term; union-find on names."""
    parent: dict[str, str] = {}

    def root(v: str) -> str:
        while parent.setdefault(v, v) != v:
            v = parent[v]
        return v

    for ti in kept:
        names = [n for n in terms[ti].names if n not in known]
        for other in names[1:]:
            parent[root(other)] = root(names[0])
    anchored = {root(v) for v in anchors}
    parts: dict[str, list[int]] = {}
    for ti in kept:
        names = [n for n in terms[ti].names if n not in known]
        key = root(names[0]) if names else f"#{ti}"
        if key not in anchored:
            parts.setdefault(key, []).append(ti)
    return list(parts.values())


def plain_sources(terms, kept, known, cards) -> list[tuple]:
    """(terms, perms, known, vars, soft) per factor: each kept term's axes known-first; the terms sliced by one
    Known variable over the same free variables (and Known cardinality) grouped at the first one's place."""
    single = []
    for ti in kept:
        names = terms[ti].names
        k_axes = [i for i, n in enumerate(names) if n in known]
        f_axes = [i for i, n in enumerate(names) if n not in known]
        single.append(((ti,), (tuple(k_axes + f_axes),), tuple(names[i] for i in k_axes),
                       tuple(names[i] for i in f_axes), None))
    groups: dict[tuple, list[int]] = {}
    for i, src in enumerate(single):
        if len(src[2]) == 1:
            groups.setdefault((src[3], cards[src[2][0]]), []).append(i)
    out = list(single)
    for members in groups.values():
        if len(members) > 1:
            out[members[0]] = (tuple(single[m][0][0] for m in members), tuple(single[m][1][0] for m in members),
                               tuple(single[m][2][0] for m in members), single[members[0]][3], None)
            for m in members[1:]:
                out[m] = None
    return [src for src in out if src is not None]


def plain_plan(terms, cards, search, known, soft, mode, positive) -> dict:
    """The plan's fields, planned on names."""
    free = [n for n in cards if n not in search and n not in known]
    kept, pruned = prune_barren(terms, set(free) - set(soft))
    if mode == "answer" and positive is not None and known:
        drop = {ti for part in plain_detached(terms, kept, set(known), set(search) | set(soft))
                if all(positive(ti) for ti in part) for ti in part}
        kept, pruned = [ti for ti in kept if ti not in drop], sorted(set(pruned) | drop)
    sources = plain_sources(terms, kept, set(known), cards) + [((), (), (), (n,), n) for n in soft]
    factor_vars = {fid: src[3] for fid, src in enumerate(sources)}
    scopes = list(factor_vars.values())
    in_graph = {v for scope in scopes for v in scope}
    phases = [[v for v in free if v in in_graph]] + ([[v for v in search if v in in_graph]] if mode != "answer" else [])
    order = plain_min_fill(scopes, cards, phases)
    steps, live, next_id = [], list(factor_vars), len(factor_vars)
    for var in order:
        inputs = tuple(fid for fid in live if var in factor_vars[fid])
        union = tuple(dict.fromkeys(v for fid in inputs for v in factor_vars[fid]))
        out_vars = tuple(v for v in union if v != var)
        if mode != "answer":
            union = out_vars + (var,)
        reduce = mode if mode != "answer" and var in search else "sum"
        record = reduce != "sum" or mode == "sum" and var in search
        steps.append((inputs, union, tuple(factor_vars[f] for f in inputs), tuple(cards[v] for v in union), var,
                      reduce, next_id, math.prod(cards[v] for v in union), record))
        live = [f for f in live if f not in inputs] + [next_id]
        factor_vars[next_id] = out_vars
        next_id += 1
    final_vars = tuple(search) if mode == "answer" else ()
    steps.append((tuple(live), final_vars, tuple(factor_vars[f] for f in live), tuple(cards[v] for v in final_vars),
                  None, None, next_id, math.prod(cards[v] for v in final_vars), False))
    factor_vars[next_id] = final_vars
    return {"sources": sources, "factor_vars": factor_vars, "order": tuple(order), "steps": steps, "final": next_id,
            "kept": tuple(kept), "pruned": tuple(pruned), "largest": max(s[7] for s in steps),
            "cost": sum(s[7] * max(len(s[0]), 1) for s in steps), "free": tuple(free)}


REDUCTION = {"answer": None, "max": MAX, "sum": SUM}  # the plain planner's modes, as the planner takes them


def fields(p) -> dict:
    steps = [(s.inputs, s.union, s.input_vars, s.union_cards, s.eliminate, s.reduce and s.reduce.name.lower(),
              s.output, s.size, s.record)
             for s in p.steps]
    sources = [(s.terms, s.perms, s.known, s.vars, s.soft) for s in p.sources.values()]
    assert list(p.sources) == list(range(len(sources)))
    return {"sources": sources, "factor_vars": dict(p.factor_vars), "order": p.order, "steps": steps, "final": p.final,
            "kept": p.kept, "pruned": p.pruned, "largest": p.largest, "cost": p.cost, "free": p.free}


@st.composite
def questions(draw):
    """Term shapes in spec order (test_engine_ordering's: sometimes a variable on two Left sides, a Right
    variable U no term defines, a cycle of terms), renamed so that the names' order is not the terms';
    cardinalities (W in no term); a question with soft evidence; a mode; which terms are positive."""
    shapes, _, _ = draw(decompositions())
    before = sorted({n for t in shapes for n in t.names} - {"U"})
    rename = dict(zip(before, draw(st.permutations([f"X{i:02d}" for i in range(len(before))]))), U="U")
    terms = [TermShape(tuple(rename[n] for n in t.left), tuple(rename[n] for n in t.right)) for t in shapes]
    names = sorted(rename.values())
    everyone = [n for n in names if n != "U"] + ["U", "W"]
    cards = {v: draw(st.integers(1, 4)) for v in draw(st.permutations(everyone))}
    roles = {v: draw(st.sampled_from(["search", "known", "free", "free", "soft"])) for v in everyone}
    search = [v for v in everyone if roles[v] == "search"] or [terms[0].left[0]]
    known = [v for v in everyone if roles[v] == "known" and v not in search]
    soft = [v for v in everyone if roles[v] == "soft" and v not in search]
    mode = draw(st.sampled_from(["answer", "answer", "max", "sum"]))
    positive = set(draw(st.lists(st.integers(0, len(terms) - 1)))) if draw(st.booleans()) else set(range(len(terms)))
    return terms, cards, search, known, soft, mode, positive


@settings(max_examples=300, deadline=None)
@given(questions(), st.sampled_from(["as built", "walk and heap"]))
def test_plans_equal_the_plain_planner(case, variant):
    terms, cards, search, known, soft, mode, positive = case
    expected = plain_plan(terms, cards, search, known, soft, mode, positive.__contains__)
    small = 0 if variant == "walk and heap" else None  # the paths of programs above the limits
    with mock.patch.object(structure, "CLOSED_UP_TO", small if small is not None else structure.CLOSED_UP_TO), \
            mock.patch.object(planner, "SCAN_UP_TO", small if small is not None else planner.SCAN_UP_TO):
        indexed = Decomposition(terms, cards)  # as a program's: every variable has an id
        with_structure = plan(terms, cards, search, known, soft, REDUCTION[mode], positive.__contains__, structure=indexed)
        again = plan(terms, cards, search, known, soft, REDUCTION[mode], positive.__contains__, structure=indexed)
        terms_only = plan(terms, cards, search, known, soft, REDUCTION[mode], positive.__contains__,
                          structure=Decomposition(terms))  # W, in no term, has no id there
        alone = plan(terms, cards, search, known, soft, REDUCTION[mode], positive.__contains__)
    assert fields(with_structure) == expected
    assert fields(again) == expected  # planning leaves the structure as it was
    assert fields(terms_only) == expected
    assert fields(alone) == expected


@given(st.integers(0, 2**300))
def test_bits_of_sparse_and_dense_masks(mask):
    assert bits(mask) == [i for i in range(mask.bit_length()) if mask >> i & 1]


def test_a_part_cut_off_by_the_evidence_is_dropped_only_when_positive():
    # A -> B -> C with B known: P(A) and P(B | A) only scale P(C | B); kept when P(A) may be zero
    terms = [TermShape(("A",)), TermShape(("B",), ("A",)), TermShape(("C",), ("B",))]
    cards = {"A": 2, "B": 3, "C": 2}
    assert plan(terms, cards, ["C"], ["B"], positive=lambda i: True).kept == (2,)
    assert plan(terms, cards, ["C"], ["B"], positive=lambda i: i != 0).kept == (0, 1, 2)
