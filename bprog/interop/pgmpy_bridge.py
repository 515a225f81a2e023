"""pgmpy's DiscreteBayesianNetwork to and from a bprog program."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import BprogError
from ..program import Program
from . import libraries
from .networks import Node, domain, nodes_of, program_from_nodes


def from_pgmpy(model: Any, name: str | None = None, source: str = "<pgmpy>") -> Program:
    """A program with one table term per CPD of a pgmpy ``DiscreteBayesianNetwork``.

    Variable names, state names (as labels; numbers stay numbers) and
    probabilities are kept exactly; variables keep the model's node order.

    :param model: the pgmpy network.
    :param name: the program's name (default: the model's).
    :param source: where it came from, for messages.
    :returns: the program.
    :raises BprogError: if ``model`` is not a pgmpy network, or a CPD does not fit its variables.
    """
    if not hasattr(model, "get_cpds") or not hasattr(model, "nodes"):
        raise BprogError(f"from_pgmpy takes a pgmpy DiscreteBayesianNetwork, got {type(model).__name__}")
    name = name or _model_name(model)
    return program_from_nodes(name, pgmpy_nodes(model), source)


def pgmpy_nodes(model: Any) -> list[Node]:
    cpds = {}
    for cpd in model.get_cpds():
        if not hasattr(cpd, "state_names") or not hasattr(cpd, "values"):
            raise BprogError(f"from_pgmpy handles tabular CPDs only, got {type(cpd).__name__}")
        cpds[cpd.variables[0]] = cpd
    missing = [str(n) for n in model.nodes() if n not in cpds]
    if missing:
        raise BprogError("from_pgmpy: no CPD for " + ", ".join(missing[:10]))
    own_states = {var: list(cpd.state_names[var]) for var, cpd in cpds.items()}
    nodes = []
    for var in model.nodes():
        cpd = cpds[var]
        parents = [str(p) for p in cpd.variables[1:]]
        values = np.asarray(cpd.values, dtype=np.float64)  # axes: var, parents...
        for axis, parent in enumerate(cpd.variables[1:], start=1):
            values = _align_states(values, axis, cpd.state_names[parent], own_states.get(parent), var, parent)
        probs = np.moveaxis(values, 0, -1)
        nodes.append(Node(str(var), domain(str(var), own_states[var]), tuple(parents), probs))
    return nodes


def _align_states(values: np.ndarray, axis: int, listed: list, own: list | None, var: Any, parent: Any) -> np.ndarray:
    """Reorder a parent axis if the child's CPD lists the parent's states in another order than its own CPD."""
    if own is None or list(listed) == list(own):
        return values
    if sorted(map(str, listed)) != sorted(map(str, own)):
        raise BprogError(f"from_pgmpy: the CPD of {var} lists states {list(listed)} for {parent}, "
                         f"whose own CPD has {list(own)}")
    order = [list(listed).index(state) for state in own]
    return np.take(values, order, axis=axis)


def _model_name(model: Any) -> str:
    name = getattr(model, "name", None)
    return name if isinstance(name, str) and name and name != "unknown" else "network"


def to_pgmpy(program: Program) -> Any:
    """A pgmpy ``DiscreteBayesianNetwork`` with one TabularCPD per term of ``program``.

    Every term must have a single variable on its left side. Table forms pass
    their float64 probabilities unchanged; other forms give their tables.

    :param program: the program.
    :returns: the pgmpy network.
    :raises bprog.interop.MissingExtra: without pgmpy (the ``interop`` extra).
    :raises BprogError: if a term has more than one variable on its left side, or is not a probability table.
    """
    models = libraries.pgmpy_models("to_pgmpy")
    cpd_module = libraries.pgmpy_cpds("to_pgmpy")
    nodes = nodes_of(program, "pgmpy")
    model = models.DiscreteBayesianNetwork()
    model.add_nodes_from(node.name for node in nodes)
    model.add_edges_from((parent, node.name) for node in nodes for parent in node.parents)
    states = {node.name: list(node.states) for node in nodes}
    cpds = []
    for node in nodes:
        card = len(node.states)
        values = np.moveaxis(node.probs, -1, 0).reshape(card, -1)  # pgmpy's 2-D layout: node x parents
        cpds.append(cpd_module.TabularCPD(
            node.name, card, values,
            evidence=list(node.parents) or None,
            evidence_card=[len(states[p]) for p in node.parents] or None,
            state_names={n: states[n] for n in (node.name, *node.parents)},
        ))
    model.add_cpds(*cpds)
    model.name = program.name
    return model
