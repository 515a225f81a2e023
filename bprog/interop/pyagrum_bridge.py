"""pyAgrum's BayesNet to and from a bprog program."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import BprogError
from ..program import Program
from ..variables import Value
from . import libraries
from .networks import Node, domain, nodes_of, program_from_nodes


def from_pyagrum(bn: Any, name: str | None = None, source: str = "<pyagrum>") -> Program:
    """A program with one table term per CPT of a pyAgrum ``BayesNet``.

    Labels become state labels; integer, range and numerical variables keep
    their numbers. Variables come in node-id order (a file's order).

    :param bn: the pyAgrum network.
    :param name: the program's name (default: the network's).
    :param source: where it came from, for messages.
    :returns: the program.
    :raises BprogError: if ``bn`` is not a pyAgrum BayesNet, or a CPT does not fit its variables.
    """
    if not hasattr(bn, "cpt") or not hasattr(bn, "nodes"):
        raise BprogError(f"from_pyagrum takes a pyAgrum BayesNet, got {type(bn).__name__}")
    name = name or _bn_name(bn)
    return program_from_nodes(name, pyagrum_nodes(bn), source)


def pyagrum_nodes(bn: Any) -> list[Node]:
    nodes = []
    for node_id in sorted(bn.nodes()):
        var = bn.variable(node_id)
        cpt = bn.cpt(node_id)
        sequence = [v.name() for v in cpt.variablesSequence()]  # the node, then its parents
        parents = tuple(n for n in sequence if n != var.name())
        # toarray() gives the axes in reverse sequence order (the first variable varies fastest).
        array = np.asarray(cpt.toarray(), dtype=np.float64)
        axes = sequence[::-1]
        probs = np.transpose(array, [axes.index(p) for p in parents] + [axes.index(var.name())])
        nodes.append(Node(var.name(), states_of(var), parents, probs))
    return nodes


def states_of(var: Any) -> tuple[Value, ...]:
    """The values of a pyAgrum variable: numbers for integer, range and numerical ones, labels otherwise."""
    gum = libraries.pyagrum()
    labels = list(var.labels())
    if var.varType() in (gum.VarType_INTEGER, gum.VarType_RANGE, gum.VarType_NUMERICAL):
        return domain(var.name(), [var.numerical(i) for i in range(len(labels))])
    return domain(var.name(), labels)


def _bn_name(bn: Any) -> str:
    name = bn.propertyWithDefault("name", "") if hasattr(bn, "propertyWithDefault") else ""
    return name if name and name != "unknown" else "network"


def to_pyagrum(program: Program) -> Any:
    """A pyAgrum ``BayesNet`` with one CPT per term of ``program`` (one Left variable each).

    Numeric domains in increasing order become integer or numerical
    variables (pyAgrum sorts their values); any other domain becomes labels.

    :param program: the program.
    :returns: the pyAgrum network.
    :raises bprog.interop.MissingExtra: without pyAgrum (the ``interop`` extra).
    :raises BprogError: if a term has more than one variable on its left side, or is not a probability table.
    """
    gum = libraries.pyagrum("to_pyagrum")
    nodes = nodes_of(program, "pyAgrum")
    bn = gum.BayesNet(program.name)
    for node in nodes:
        bn.add(_variable(gum, node.name, node.states))
    for node in nodes:
        for parent in node.parents:
            bn.addArc(parent, node.name)
    for node in nodes:
        cpt = bn.cpt(node.name)
        axes = [v.name() for v in cpt.variablesSequence()][::-1]
        order = list(node.parents) + [node.name]
        array = np.transpose(node.probs, [order.index(a) for a in axes])
        cpt.fillWith(np.ascontiguousarray(array).ravel().tolist())
    return bn


def _variable(gum: Any, name: str, states: tuple[Value, ...]) -> Any:
    numeric = all(isinstance(s, (int, float)) and not isinstance(s, bool) for s in states)
    increasing = all(a < b for a, b in zip(states, states[1:]))
    if numeric and increasing and all(isinstance(s, int) for s in states):
        return gum.IntegerVariable(name, name, [int(s) for s in states])
    if numeric and increasing:
        return gum.NumericalDiscreteVariable(name, name, [float(s) for s in states])
    return gum.LabelizedVariable(name, name, [str(s) for s in states])
