"""A discrete Bayesian network as plain data, and the bprog program it is.

The converters of each library only translate to and from a list of
:class:`Node`; building and checking the :class:`Program` happens once, here.
A node's table keeps the axis order of bprog's table form (parents..., node),
so probabilities pass through as the same float64 numbers.
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import networkx as nx
import numpy as np

from ..errors import BprogError
from ..forms import Scope, Table
from ..forms.table import TOLERANCE
from ..program import Program
from ..syntax import NAME
from ..variables import Value, Variable, is_number

_NAME_RE = re.compile(rf"^{NAME}$")
RESCALE_LIMIT = 0.01  # rows off by more than the table form's tolerance, but less than this, are rescaled


class RescaledWarning(UserWarning):
    """Some rows of a network's tables did not sum to 1 and were rescaled (files written with few digits)."""


@dataclass(frozen=True, eq=False)
class Node:
    """One variable of a network: its states, its parents, and P(node | parents).

    ``probs`` has one axis per parent, in ``parents`` order, then one for the
    node's own states.
    """

    name: str
    states: tuple[Value, ...]
    parents: tuple[str, ...]
    probs: np.ndarray


def domain(name: str, states: Sequence[Any]) -> tuple[Value, ...]:
    """A variable's values from a library's state names: numbers stay numbers, anything else a label."""
    states = list(states)
    if states and all(is_number(s) for s in states):
        values: list[Value] = [int(s) if float(s).is_integer() else float(s) for s in states]
    else:
        values = [str(s) for s in states]
    if len(set(values)) != len(values):
        twice = sorted({str(v) for v in values if values.count(v) > 1})
        raise BprogError(f"variable {name}: state {twice[0]} appears twice")
    if not values:
        raise BprogError(f"variable {name}: no states")
    return tuple(values)


def program_from_nodes(name: str, nodes: Iterable[Node], source: str = "<network>") -> Program:
    """Check the nodes and build a program of table forms, one term per node, in the nodes' order."""
    nodes = list(nodes)
    if not nodes:  # pgmpy's readers give an empty model for a file they do not understand
        raise BprogError(f"{source}: no variables in this network")
    variables: dict[str, Variable] = {}
    for node in nodes:
        if node.name in variables:
            raise BprogError(f"{source}: variable {node.name} is defined twice")
        variables[node.name] = Variable(node.name, domain(node.name, node.states))
    terms = [_table(node, variables, source) for node in nodes]
    _check_acyclic(nodes, source)
    return Program(name, variables, tuple(terms), source=source)


def _table(node: Node, variables: dict[str, Variable], source: str) -> Table:
    for parent in node.parents:
        if parent not in variables:
            raise BprogError(f"{source}: P({node.name} | ...): unknown parent {parent!r}")
    if len(set(node.parents)) != len(node.parents) or node.name in node.parents:
        raise BprogError(f"{source}: P({node.name} | {' '.join(node.parents)}): a variable is named twice")
    scope = Scope((variables[node.name],), tuple(variables[p] for p in node.parents))
    probs = np.array(node.probs, dtype=np.float64)  # a copy the caller cannot change
    expected = tuple(v.card for v in scope.right) + (len(node.states),)
    where = f"{source}: {scope.text()}"
    if probs.shape != expected:
        raise BprogError(f"{where}: table has shape {probs.shape}, expected {expected}")
    if not np.isfinite(probs).all() or (probs < 0).any():
        raise BprogError(f"{where}: probabilities must be finite and non-negative")
    probs = _rows_summing_to_one(probs, scope, where)
    probs.setflags(write=False)
    return Table(scope, probs)


def _rows_summing_to_one(probs: np.ndarray, scope: Scope, where: str) -> np.ndarray:
    """The table as given when every row sums to 1 within the table form's tolerance.

    Rows a little further off (a file that prints six digits) are rescaled,
    with a warning; rows further still are an error.
    """
    sums = probs.sum(axis=-1, keepdims=True)
    off = np.abs(sums[..., 0] - 1.0)
    if not (off > TOLERANCE).any():
        return probs
    worst = np.unravel_index(int(np.argmax(off)), off.shape)
    total = float(sums[worst][0])
    if off[worst] > RESCALE_LIMIT:
        at = ", ".join(f"{v.name}={v.values[i]}" for v, i in zip(scope.right, worst))
        raise BprogError(f"{where}: probabilities sum to {total:.9g}, not 1" + (f" at {at}" if at else ""))
    bad = off > TOLERANCE
    warnings.warn(f"{where}: {int(bad.sum())} of {bad.size} rows do not sum to 1 within {TOLERANCE:g} "
                  f"(furthest: {total:.9g}); rescaled", RescaledWarning, stacklevel=5)
    return np.where(bad[..., None], probs / sums, probs)


def _check_acyclic(nodes: list[Node], source: str) -> None:
    graph: nx.DiGraph[str] = nx.DiGraph()
    graph.add_edges_from((parent, node.name) for node in nodes for parent in node.parents)
    try:
        cycle = nx.find_cycle(graph)
    except nx.NetworkXNoCycle:
        return
    path = " -> ".join([edge[0] for edge in cycle] + [cycle[0][0]])
    raise BprogError(f"{source}: the network has a cycle: {path}")


def nodes_of(program: Program, library: str) -> list[Node]:
    """The program as network nodes; every term must have one variable on its left side."""
    nodes = []
    for form in program.terms:
        if len(form.scope.left) != 1:
            raise BprogError(f"{library} networks have one variable per table; {form.scope.text()} has "
                             f"{len(form.scope.left)} on its left side")
        var = form.scope.left[0]
        if isinstance(form, Table):
            probs = np.asarray(form.probs, dtype=np.float64)  # exact: the numbers the program holds
        else:  # any other discrete form: its table, axes moved to (right..., left)
            with np.errstate(under="ignore"):
                probs = np.moveaxis(np.exp(form.log_table), 0, -1)
        nodes.append(Node(var.name, var.values, tuple(v.name for v in form.scope.right), probs))
    return nodes


def invalid_names(program: Program) -> list[str]:
    """Variable names a bprog spec or question cannot write (the spec syntax is letters, digits, _)."""
    return [name for name in program.variables if not _NAME_RE.match(name)]
