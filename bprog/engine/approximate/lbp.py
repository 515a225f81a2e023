"""Loopy belief propagation (sum-product) on the factor graph of the needed terms.

One factor per term, the evidence sliced in; a likelihood is a factor on one
variable, whose message to it is itself, so it is kept as that variable's
unary weight. Messages are updated in parallel (flooding schedule), all at
once: the variable-to-factor messages of every edge in one numpy pass
(a leave-one-out sum of log messages that counts zeros apart, so a
deterministic factor's zero never turns into 0/0), the factor-to-variable
messages in one einsum per group of factors of the same shape and per axis.
Damping mixes each new factor message with the old one.

On a factor graph without loops (a polytree with its evidence) the
messages settle after as many iterations as the graph's diameter, on the
exact marginals. With loops the beliefs are approximations, and the
iteration may oscillate: ``converged`` says whether the largest change of a
message fell below the tolerance.
"""

from __future__ import annotations

import string
from dataclasses import dataclass

import numpy as np

from .answer import ApproximateAnswer
from .model import ApproximationError, Model, sliced_log_table


@dataclass(frozen=True)
class FactorGroup:
    """Factors of one shape: their tables stacked (linear, each scaled to a maximum of 1) and their edges."""

    tables: np.ndarray  # (factors, *shape)
    edges: np.ndarray  # (factors, arity) edge ids, axis order


@dataclass(frozen=True)
class FactorGraph:
    variables: tuple[str, ...]
    cards: np.ndarray  # (variables,)
    unary: np.ndarray  # (variables, width) log unary weights (likelihoods), -inf padding
    edge_variable: np.ndarray  # (edges,) the variable at each edge, edges grouped by variable
    variable_starts: np.ndarray  # (variables,) first edge of each variable
    groups: tuple[FactorGroup, ...]
    factors: tuple[tuple[tuple[str, ...], np.ndarray, np.ndarray], ...]  # (names, log table, edge ids)

    @property
    def width(self) -> int:
        return self.unary.shape[1]


def belief_propagation(model: Model, max_iterations: int, tolerance: float, damping: float) -> ApproximateAnswer:
    """Beliefs of the searched variable (or of one factor holding all the searched variables)."""
    graph = factor_graph(model)
    holder = _holder(model, graph)
    log_f2v = np.where(np.arange(graph.width) < graph.cards[graph.edge_variable][:, None],
                       -np.log(graph.cards[graph.edge_variable])[:, None], -np.inf)
    change, converged = np.inf, False
    for _ in range(max_iterations):
        v2f = variable_messages(graph, log_f2v)
        new = factor_messages(graph, v2f)
        old = np.exp(log_f2v)
        mixed = (1.0 - damping) * new + damping * old
        change = float(np.abs(mixed - old).max())
        with np.errstate(divide="ignore"):
            log_f2v = np.log(mixed)
        if change < tolerance:
            converged = True
            break
    probs = _beliefs(model, graph, log_f2v, holder)
    return ApproximateAnswer(probs.reshape(model.search_shape), "lbp", converged=converged, change=change)


def factor_graph(model: Model) -> FactorGraph:
    """Edges grouped by variable; factors grouped by shape."""
    names = model.hidden
    position = {n: i for i, n in enumerate(names)}
    cards = np.array([model.cards[n] for n in names], dtype=np.intp)
    width = int(cards.max())
    unary = np.where(np.arange(width) < cards[:, None], 0.0, -np.inf)
    for name, log_w in model.log_likelihood.items():
        if name in position:
            unary[position[name], : cards[position[name]]] += log_w
    sliced = [sliced_log_table(form, model.evidence) for form in model.terms]
    sliced = [(axes, table) for axes, table in sliced if axes]
    # edge ids grouped by variable: number the (factor, axis) pairs in variable order
    pairs = sorted(((position[n], f, a) for f, (axes, _) in enumerate(sliced) for a, n in enumerate(axes)))
    edge_of = {(f, a): e for e, (_, f, a) in enumerate(pairs)}
    edge_variable = np.array([v for v, _, _ in pairs], dtype=np.intp)
    # every hidden variable has an edge (to its own term), as the reductions over starts need
    starts = np.searchsorted(edge_variable, np.arange(len(names)))
    factors = tuple((axes, table, np.array([edge_of[(f, a)] for a in range(len(axes))], dtype=np.intp))
                    for f, (axes, table) in enumerate(sliced))
    by_shape: dict[tuple[int, ...], list[int]] = {}
    for f, (_, table, _) in enumerate(factors):
        by_shape.setdefault(table.shape, []).append(f)
    groups = tuple(FactorGroup(np.stack([_linear(factors[f][1]) for f in members]),
                               np.stack([factors[f][2] for f in members])) for members in by_shape.values())
    return FactorGraph(names, cards, unary, edge_variable, starts, groups, factors)


def _linear(log_table: np.ndarray) -> np.ndarray:
    top = log_table.max()
    if top == -np.inf:
        return np.zeros_like(log_table)
    with np.errstate(under="ignore"):
        return np.exp(log_table - top)


def variable_messages(graph: FactorGraph, log_f2v: np.ndarray) -> np.ndarray:
    """Every variable-to-factor message (linear, normalised): the unary weight times the other factors' messages."""
    zero = np.isneginf(log_f2v)
    finite = np.where(zero, 0.0, log_f2v)
    finite_sum = np.add.reduceat(finite, graph.variable_starts, axis=0)[graph.edge_variable]
    zeros = np.add.reduceat(zero.astype(np.intp), graph.variable_starts, axis=0)[graph.edge_variable]
    others_zero = zeros - zero  # zero messages from the other factors
    log_v2f = np.where(others_zero > 0, -np.inf, finite_sum - finite) + graph.unary[graph.edge_variable]
    return _normalised(log_v2f, "a variable's messages")


def factor_messages(graph: FactorGraph, v2f: np.ndarray) -> np.ndarray:
    """Every factor-to-variable message (linear, normalised, padded with zeros), one einsum per group and axis."""
    out = np.zeros_like(v2f)
    for group in graph.groups:
        shape = group.tables.shape[1:]
        axes = string.ascii_letters[: len(shape)]
        incoming = [v2f[group.edges[:, i], : shape[i]] for i in range(len(shape))]
        for i in range(len(shape)):
            others = [j for j in range(len(shape)) if j != i]
            spec = ",".join([f"Z{axes}"] + [f"Z{axes[j]}" for j in others]) + f"->Z{axes[i]}"
            message = np.einsum(spec, group.tables, *(incoming[j] for j in others))
            out[group.edges[:, i], : shape[i]] = message
    total = out.sum(axis=1, keepdims=True)
    if np.any(total <= 0):
        raise ApproximationError("lbp: a factor's message vanished: the evidence is impossible (or its "
                                 "deterministic terms contradict it along a loop); ask exactly instead")
    return out / total


def _normalised(log_messages: np.ndarray, what: str) -> np.ndarray:
    top = log_messages.max(axis=1, keepdims=True)
    if np.any(np.isneginf(top)):
        raise ApproximationError(f"lbp: {what} vanished: the evidence is impossible (or its deterministic "
                                 "terms contradict it along a loop); ask exactly instead")
    with np.errstate(under="ignore"):
        linear = np.exp(log_messages - top)
    return linear / linear.sum(axis=1, keepdims=True)


def _holder(model: Model, graph: FactorGraph) -> int | None:
    """None for one searched variable (its belief answers); else a factor holding them all."""
    if len(model.search) == 1:
        return None
    for f, (axes, _, _) in enumerate(graph.factors):
        if set(model.search) <= set(axes):
            return f
    raise ApproximationError(f"lbp answers one searched variable at a time, or variables that share a term; "
                             f"{', '.join(model.search)} do not: ask them one at a time")


def _beliefs(model: Model, graph: FactorGraph, log_f2v: np.ndarray, holder: int | None) -> np.ndarray:
    if holder is None:
        v = graph.variables.index(model.search[0])
        span = slice(graph.variable_starts[v], graph.variable_starts[v] + _degree(graph, v))
        belief = graph.unary[v] + log_f2v[span].sum(axis=0)
        return _normalised(belief[None, : graph.cards[v]], "the belief")[0]
    axes, table, edges = graph.factors[holder]
    v2f = variable_messages(graph, log_f2v)  # the unary weights included
    joint = _linear(table)
    for a, edge in enumerate(edges):
        shape = [1] * len(axes)
        shape[a] = table.shape[a]
        joint = joint * v2f[edge, : table.shape[a]].reshape(shape)
    summed = joint.sum(axis=tuple(a for a, n in enumerate(axes) if n not in model.search))
    kept = [n for n in axes if n in model.search]
    ordered = np.transpose(summed, [kept.index(n) for n in model.search])
    total = ordered.sum()
    if total <= 0:
        raise ApproximationError("lbp: the belief vanished: the evidence is impossible; ask exactly instead")
    return ordered / total


def _degree(graph: FactorGraph, v: int) -> int:
    end = graph.variable_starts[v + 1] if v + 1 < len(graph.variables) else len(graph.edge_variable)
    return int(end - graph.variable_starts[v])
