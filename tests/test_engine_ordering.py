"""The planner's fast parts against their plain versions: the elimination order, barren pruning, the answers.

The elimination order is kept incrementally (degrees, edges among neighbours, clique sizes, updated
edge by edge); here it is checked against greedy min-fill written plainly, every key recomputed from
the neighbour sets after every elimination. Barren pruning walks up from the question's variables
through the program's :class:`~bprog.engine.structure.Decomposition`; it is checked against
:func:`~bprog.engine.structure.prune_barren`, the worklist over the whole decomposition. Answers of
plans made that way are checked against the log-space oracle on random networks larger than those
of test_engine_properties.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog.engine.oracle import enumerate_log_answer
from bprog.engine.plan import _Graph, plan
from bprog.engine.structure import Decomposition, TermShape, prune_barren
from bprog.forms import Scope, Table
from bprog.program import Program
from bprog.variables import Variable


def plain_min_fill(scopes, cards, phases) -> list[str]:
    """Greedy min-fill, ties by the clique's entries then by name, every key recomputed at every step."""
    nb: dict[str, set[str]] = {}
    for scope in scopes:
        for v in scope:
            nb.setdefault(v, set()).update(u for u in scope if u != v)
    order = []
    for phase in phases:
        todo = {v for v in phase if v in nb}
        while todo:
            def key(v):
                links = nb[v]
                fill = sum(1 for a in links for b in links if a < b and b not in nb[a])
                return fill, math.prod(cards[u] for u in links | {v}), v
            v = min(todo, key=key)
            todo.discard(v)
            order.append(v)
            links = nb.pop(v)
            for u in links:
                nb[u].discard(v)
                nb[u] |= links - {u}
    return order


@st.composite
def graphs(draw):
    """Random factor scopes over up to 14 variables, the variables split into two phases (free, searched)."""
    n = draw(st.integers(1, 14))
    names = [f"X{i:02d}" for i in range(n)]
    cards = {v: draw(st.integers(1, 5)) for v in names}
    scopes = draw(st.lists(st.lists(st.sampled_from(names), min_size=1, max_size=4, unique=True),
                           min_size=1, max_size=16))
    phase = [draw(st.integers(0, 2)) for _ in names]  # 0 first, 1 second, 2 never eliminated (known)
    return scopes, cards, [[v for v, p in zip(names, phase) if p == k] for k in (0, 1)]


@settings(max_examples=300, deadline=None)
@given(graphs())
def test_order_equals_plain_min_fill(case):
    scopes, cards, phases = case
    graph = _Graph(scopes, cards)
    fast = graph.order(phases[0]) + graph.order(phases[1])  # one graph, as plan() eliminates free then searched
    assert fast == plain_min_fill(scopes, cards, phases)


def test_order_of_a_cycle_picks_the_smallest_fill_then_clique_then_name():
    # A-B-C-D-A: every vertex has fill 1; A's clique is 2*3*5 = 30, B's 3*2*7 = 42, C's 7*3*5 = 105, D's 5*2*7 = 70
    cards = {"A": 2, "B": 3, "C": 7, "D": 5}
    graph = _Graph([("A", "B"), ("B", "C"), ("C", "D"), ("D", "A")], cards)
    # A first (30); then B-C-D is a triangle: fill 0 each, cliques B 3*7*5 = 105 = C = D, so by name
    assert graph.order(["A", "B", "C", "D"]) == ["A", "B", "C", "D"]


@st.composite
def decompositions(draw):
    """Term shapes in spec order (Right variables defined earlier), sometimes broken: a variable on two Left
    sides, a Right variable no term defines, a term whose parent comes after it (a cycle of terms)."""
    n = draw(st.integers(1, 9))
    names = [f"V{i}" for i in range(n)]
    terms, i = [], 0
    while i < n:
        width = draw(st.integers(1, 2))
        left = tuple(names[i:i + width])
        right = tuple(draw(st.lists(st.sampled_from(names[:i] or ["U"]), unique=True, max_size=3)))
        terms.append(TermShape(left, tuple(r for r in right if r not in left)))
        i += width
    broken = draw(st.sampled_from(["none", "twice", "cycle"]))
    if broken == "twice":
        terms.append(TermShape((draw(st.sampled_from(names)),), ()))
    elif broken == "cycle" and len(terms) > 1:
        first = terms[0]
        terms[0] = TermShape(first.left, first.right + tuple(v for v in terms[-1].left if v not in first.right))
    asked = draw(st.lists(st.sampled_from(names + ["U"]), unique=True, max_size=4))
    return terms, set(names + ["U"]) - set(asked), asked


@settings(max_examples=400, deadline=None)
@given(decompositions())
def test_pruning_walk_equals_the_worklist(case):
    terms, free, asked = case
    assert Decomposition(terms).prune(asked) == tuple(map(list, prune_barren(terms, free)))


def test_pruning_keeps_the_ancestors_of_the_question_only():
    # A -> B -> C, A -> D: asking P(B) keeps P(A) and P(B | A); P(C | B) and P(D | A) are barren
    terms = [TermShape(("A",)), TermShape(("B",), ("A",)), TermShape(("C",), ("B",)), TermShape(("D",), ("A",))]
    assert Decomposition(terms).prune(["B"]) == ([0, 1], [2, 3])


@st.composite
def networks(draw):
    """Random Bayesian networks of 6-9 variables (2-3 values, up to 3 parents), with a question and evidence."""
    n = draw(st.integers(6, 9))
    variables = {f"N{i}": Variable(f"N{i}", tuple(range(draw(st.integers(2, 3))))) for i in range(n)}
    names = list(variables)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    terms = []
    for i, name in enumerate(names):
        parents = draw(st.lists(st.sampled_from(names[:i]), unique=True, max_size=3)) if i else []
        scope = Scope((variables[name],), tuple(variables[p] for p in parents))
        shape = tuple(v.card for v in scope.right) + (variables[name].card,)
        probs = rng.dirichlet(np.full(variables[name].card, 0.7), size=int(np.prod(shape[:-1]))).reshape(shape)
        terms.append(Table(scope, probs))
    program = Program("network", variables, tuple(terms))
    roles = [draw(st.sampled_from(["search", "known", "free", "free"])) for _ in names]
    roles[draw(st.integers(0, n - 1))] = "search"
    search = [v for v, r in zip(names, roles) if r == "search"][:2]
    known = [v for v, r in zip(names, roles) if r == "known" and v not in search]
    evidence = {v: draw(st.integers(0, variables[v].card - 1)) for v in known}
    return program, search, evidence


@pytest.mark.parametrize("log_space", [False, True], ids=["linear-if-safe", "log"])
@settings(max_examples=60, deadline=None)
@given(case=networks())
def test_answers_of_plans_on_larger_networks_equal_enumeration(case, log_space):
    program, search, evidence = case
    q = program.question(search, list(evidence), tabulate=False, log_space=log_space)
    try:
        expected = enumerate_log_answer(program, search, evidence)
    except bprog.ImpossibleEvidence:
        with pytest.raises(bprog.ImpossibleEvidence):
            q(**evidence)
        return
    got = q(**evidence)
    np.testing.assert_allclose(np.log(np.maximum(got.probs, 1e-300)), np.maximum(expected, np.log(1e-300)),
                               rtol=0, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(networks())
def test_a_program_plans_its_questions_as_a_plain_plan_does(case):
    program, search, evidence = case
    cards = {n: v.card for n, v in program.variables.items()}
    q = program.question(search, list(evidence), tabulate=False)
    plain = plan(program.model.term_shapes, cards, search, list(evidence), positive=program.model.tables.positive)
    assert (q.plan.kept, q.plan.pruned, q.plan.order, q.plan.cost) == (plain.kept, plain.pruned, plain.order,
                                                                       plain.cost)
