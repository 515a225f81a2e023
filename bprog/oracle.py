"""Brute-force inference by enumerating the joint: the test oracle.

Deliberately naive: loop over every configuration of every variable, add up
the terms' log-probabilities, keep the configurations that match the evidence,
and combine by searched values. Only for small programs.

Everything stays in log space, so the oracle itself cannot underflow: a joint
configuration of probability 1e-302 * 1e-157 is a finite log-weight here,
where a product of plain floats would call it impossible.
"""

from __future__ import annotations

import itertools
import math
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from .errors import ImpossibleEvidence
from .program import Program


def log_joint(program: Program, assignment: Mapping[str, int]) -> float:
    """log P(all variables = assignment), assignment given as value indices (-inf if impossible)."""
    total = 0.0
    for form in program.terms:
        index = tuple(assignment[v.name] for v in form.scope.variables)
        total += float(form.log_table[index])
    return total


def joint_probability(program: Program, assignment: Mapping[str, int]) -> float:
    """P(all variables = assignment); may underflow to 0: prefer :func:`log_joint`."""
    return math.exp(log_joint(program, assignment))


def _matching(program: Program, evidence: Mapping[str, Any]) -> Iterator[tuple[dict[str, int], float]]:
    """Every full assignment that agrees with the evidence, with its log-joint."""
    names = list(program.variables)
    cards = [program.variables[n].card for n in names]
    wanted = {n: program.variables[n].index(v) for n, v in evidence.items()}
    for combo in itertools.product(*(range(c) for c in cards)):
        assignment = dict(zip(names, combo))
        if any(assignment[n] != i for n, i in wanted.items()):
            continue
        yield assignment, log_joint(program, assignment)


def _log_sum(values: list[float]) -> float:
    """log(sum(exp(values))) in plain Python floats; -inf for no (or only impossible) terms."""
    finite = [v for v in values if v != -math.inf]
    if not finite:
        return -math.inf
    top = max(finite)
    return top + math.log(math.fsum(math.exp(v - top) for v in finite))


def enumerate_log_answer(program: Program, search: Sequence[str], evidence: Mapping[str, Any]) -> np.ndarray:
    """log P(search | evidence), one axis per searched variable; raises ImpossibleEvidence."""
    shape = tuple(program.variables[n].card for n in search)
    terms: dict[tuple[int, ...], list[float]] = {}
    for assignment, lw in _matching(program, evidence):
        terms.setdefault(tuple(assignment[n] for n in search), []).append(lw)
    out = np.full(shape, -np.inf)
    for key, values in terms.items():
        out[key] = _log_sum(values)
    log_z = _log_sum(list(out.reshape(-1)))
    if log_z == -math.inf:
        raise ImpossibleEvidence(dict(evidence))
    return out - log_z


def enumerate_answer(program: Program, search: Sequence[str], evidence: Mapping[str, Any]) -> np.ndarray:
    """P(search | evidence) as an array with one axis per searched variable."""
    with np.errstate(under="ignore"):
        return np.exp(enumerate_log_answer(program, search, evidence))


def enumerate_log_evidence(program: Program, evidence: Mapping[str, Any]) -> float:
    """log P(evidence), summing the joint over everything else (-inf when impossible)."""
    return _log_sum([lw for _, lw in _matching(program, evidence)])
