"""What every approximate method works on: the checked question and the terms it needs, in order.

A program's joint is the product of its terms, each P(Left | Right) normalised
over its Left variables. Terms whose Left variables are neither asked, known,
weighted by a likelihood, nor ancestors of one of those sum to one and are
left out (barren terms): exact, and it shortens the chains, loops and sample
paths of the methods. The kept terms come in topological order (each term
after the terms owning its Right variables), as ancestral sampling needs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from bprog.errors import BprogError, EvidenceError, ImpossibleEvidence, QuestionError
from bprog.forms import Form
from bprog.variables import Variable

# The largest joint search space answered (Gibbs keeps one probability per configuration and chain).
MAX_SEARCH_CONFIGURATIONS = 1 << 16


class ApproximationError(BprogError):
    """An approximate method could not answer (the evidence out of its reach, a question it does not take)."""


@dataclass(frozen=True)
class Model:
    """A question ready for an approximate method.

    ``terms``: the needed terms, topologically ordered. ``evidence``: value
    indices. ``log_likelihood``: log weights of the soft evidence, one vector
    per variable. ``cards``: the cardinality of every variable the kept terms
    mention.
    """

    terms: tuple[Form, ...]
    search: tuple[str, ...]
    evidence: Mapping[str, int]
    log_likelihood: Mapping[str, np.ndarray]
    cards: Mapping[str, int]

    @property
    def search_shape(self) -> tuple[int, ...]:
        return tuple(self.cards[n] for n in self.search)

    @property
    def hidden(self) -> tuple[str, ...]:
        """The variables without hard evidence, in term order (Left variables of each term in turn)."""
        return tuple(v.name for form in self.terms for v in form.scope.left if v.name not in self.evidence)

    def describe_evidence(self) -> str:
        hard = [f"{n}={i}" for n, i in self.evidence.items()]
        soft = [f"likelihood on {n}" for n in self.log_likelihood]
        return ", ".join(hard + soft) or "no evidence"


def build_model(variables: Mapping[str, Variable], terms: Sequence[Form], search: Sequence[str],
                evidence: Mapping[str, int], likelihood: Mapping[str, np.ndarray]) -> Model:
    """Check the question against the program, then keep and order the terms it needs."""
    search = tuple(search)
    _check_question(variables, search, evidence, likelihood)
    owner = _owners(terms)
    needed = set(search) | set(evidence) | set(likelihood)
    missing = sorted(needed - set(owner))
    if missing:
        raise BprogError(f"{missing[0]} is on the Left of no term; approximate methods need every variable "
                         "on the Left of exactly one term")
    kept = _ancestral_terms(terms, owner, needed)
    ordered = _topological(terms, kept, owner)
    cards = {v.name: v.card for i in ordered for v in terms[i].scope.variables}
    with np.errstate(divide="ignore"):
        log_likelihood = {n: np.log(np.asarray(w, dtype=float)) for n, w in likelihood.items()}
    return Model(tuple(terms[i] for i in ordered), search, {n: int(i) for n, i in evidence.items()},
                 log_likelihood, cards)


def _check_question(variables: Mapping[str, Variable], search: tuple[str, ...], evidence: Mapping[str, int],
                    likelihood: Mapping[str, np.ndarray]) -> None:
    if not search:
        raise QuestionError("a question needs at least one searched variable")
    for name in (*search, *evidence, *likelihood):
        if name not in variables:
            raise QuestionError(f"unknown variable {name!r}; known: {', '.join(variables)}")
    if len(set(search)) != len(search):
        raise QuestionError("a variable is named twice in the question")
    both = sorted(set(search) & set(evidence))
    if both:
        raise QuestionError(f"{both[0]} is both searched and known")
    for name, index in evidence.items():
        card = variables[name].card
        if not isinstance(index, (int, np.integer)) or not 0 <= index < card:
            raise EvidenceError(f"evidence on {name} must be a value index in 0..{card - 1}, got {index!r}")
    for name, weights in likelihood.items():
        w = np.asarray(weights, dtype=float)
        if w.shape != (variables[name].card,) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise EvidenceError(f"likelihood on {name} must be {variables[name].card} finite non-negative weights")
    size = math.prod(variables[n].card for n in search)
    if size > MAX_SEARCH_CONFIGURATIONS:
        raise QuestionError(f"the searched variables have {size:,} joint configurations; approximate methods "
                            f"answer at most {MAX_SEARCH_CONFIGURATIONS:,} (ask fewer variables at once)")


def _owners(terms: Sequence[Form]) -> dict[str, int]:
    """The term whose Left side holds each variable."""
    owner: dict[str, int] = {}
    for index, form in enumerate(terms):
        for var in form.scope.left:
            if var.name in owner:
                raise BprogError(f"{var.name} is on the Left of two terms; approximate methods need a "
                                 "product of conditionals (each variable on the Left of one term)")
            owner[var.name] = index
    return owner


def _ancestral_terms(terms: Sequence[Form], owner: Mapping[str, int], needed: set[str]) -> set[int]:
    """The terms owning a needed variable or an ancestor of one."""
    kept: set[int] = set()
    stack = [owner[n] for n in needed]
    while stack:
        index = stack.pop()
        if index in kept:
            continue
        kept.add(index)
        for var in terms[index].scope.right:
            if var.name not in owner:
                raise BprogError(f"{var.name} is on the Right of {terms[index].scope.text()} but on the Left of "
                                 "no term; approximate methods need every variable on the Left of one term")
            stack.append(owner[var.name])
    return kept


def _topological(terms: Sequence[Form], kept: set[int], owner: Mapping[str, int]) -> list[int]:
    """Kept terms, parents first (Kahn's algorithm, ties in program order)."""
    parents = {i: {owner[v.name] for v in terms[i].scope.right} - {i} for i in kept}
    if any(owner[v.name] == i for i in kept for v in terms[i].scope.right):
        raise BprogError("a term has a variable on both sides; approximate methods need a DAG of terms")
    order: list[int] = []
    done: set[int] = set()
    while len(order) < len(kept):
        ready = sorted(i for i in kept if i not in done and parents[i] <= done)
        if not ready:
            raise BprogError("the terms form a cycle; approximate methods need a DAG of terms")
        order.extend(ready)
        done.update(ready)
    return order


def sliced_log_table(form: Form, evidence: Mapping[str, int]) -> tuple[tuple[str, ...], np.ndarray]:
    """A term's log table with the evidence values fixed: (names of the remaining axes, table)."""
    names = form.scope.names
    index = tuple(evidence.get(n, slice(None)) for n in names)
    return tuple(n for n in names if n not in evidence), form.log_table[index]


def check_possible(model: Model) -> None:
    """Raise ImpossibleEvidence when a term or likelihood on known variables alone rules the evidence out."""
    for form in model.terms:
        names, table = sliced_log_table(form, model.evidence)
        if not names and table == -np.inf:
            raise ImpossibleEvidence(dict(model.evidence))
    for name, log_w in model.log_likelihood.items():
        if np.all(log_w == -np.inf) or (name in model.evidence and log_w[model.evidence[name]] == -np.inf):
            raise ImpossibleEvidence({**model.evidence, name: "likelihood 0"})
