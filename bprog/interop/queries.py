"""Seeded sets of questions on a network, for comparing engines on the same work.

Evidence comes from rows drawn from the network itself (ancestral
sampling), so every evidence combination has nonzero probability.

Compare engines on :func:`normalised` programs: the bnlearn files print
rows such as 0.3333333 0.3333333 0.3333333 (alarm's HREKG and HRSAT), and
when rows miss 1 engines that drop barren variables (bprog, pgmpy) and
engines that keep their mass (pyAgrum's LazyPropagation) differ by about
that much times a probability (2.6e-9 on alarm's P(HR | BP=HIGH)).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import networkx as nx
import numpy as np

from ..errors import BprogError
from ..forms import Table
from ..program import Program
from ..variables import Value


@dataclass(frozen=True)
class Query:
    """P(target | evidence), the evidence as {name: value}."""

    target: str
    evidence: Mapping[str, Value]

    def text(self) -> str:
        known = " ".join(f"{k}={v}" for k, v in self.evidence.items())
        return f"P({self.target} | {known})" if known else f"P({self.target})"


def sample_rows(program: Program, rows: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``rows`` joint draws from the program: {name: value indices}. Every term needs one Left variable."""
    graph: nx.DiGraph[str] = nx.DiGraph()
    term_of = {}
    for form in program.terms:
        if len(form.scope.left) != 1:
            raise BprogError(f"sampling needs one variable per term; {form.scope.text()} has several")
        name = form.scope.left[0].name
        term_of[name] = form
        graph.add_node(name)
        graph.add_edges_from((parent.name, name) for parent in form.scope.right)
    drawn: dict[str, np.ndarray] = {}
    for name in nx.lexicographical_topological_sort(graph):
        form = term_of[name]
        parents = tuple(drawn[v.name] for v in form.scope.right)
        with np.errstate(under="ignore"):
            probs = np.exp(form.log_table)[(slice(None),) + parents]  # (card, rows) or (card,)
        probs = np.broadcast_to(probs.reshape(probs.shape[0], -1).T, (rows, probs.shape[0]))
        cumulative = np.cumsum(probs, axis=1)
        u = rng.random(rows) * cumulative[:, -1]
        drawn[name] = np.minimum((cumulative <= u[:, None]).sum(axis=1), probs.shape[1] - 1).astype(np.intp)
    return drawn


def random_queries(program: Program, count: int, seed: int = 0, max_evidence: int = 5) -> list[Query]:
    """``count`` questions: a random target and 0..max_evidence evidence variables set to drawn values."""
    rng = np.random.default_rng(seed)
    names = list(program.variables)
    draws = sample_rows(program, count, rng)
    queries = []
    for row in range(count):
        target = names[rng.integers(len(names))]
        others = [n for n in names if n != target]
        k = int(rng.integers(0, min(max_evidence, len(others)) + 1))
        chosen = sorted(rng.choice(len(others), size=k, replace=False)) if k else []
        evidence = {others[i]: program.variables[others[i]].values[draws[others[i]][row]] for i in chosen}
        queries.append(Query(target, evidence))
    return queries


def evidence_rows(program: Program, names: list[str], rows: int, seed: int = 0) -> dict[str, np.ndarray]:
    """Columns of ``rows`` drawn values for the variables ``names`` (a batch workload)."""
    draws = sample_rows(program, rows, np.random.default_rng(seed))
    return {n: np.asarray(program.variables[n].values, dtype=object)[draws[n]] for n in names}


def normalised(program: Program) -> Program:
    """The program with every table row rescaled to sum to 1 (other forms kept)."""
    replacements = {}
    for index, form in enumerate(program.terms):
        if isinstance(form, Table):
            probs = form.probs / form.probs.sum(axis=-1, keepdims=True)
            probs.setflags(write=False)
            replacements[index] = Table(form.scope, probs)
    return program.replace_terms(replacements)
