"""Brute-force inference by enumerating the joint: the test oracle.

Deliberately naive: loop over every configuration of every variable, add up
the terms' log-probabilities, keep the configurations that match the evidence,
and combine by searched values. Only for small programs.

Beside it, :func:`naive_elimination` is "standard variable elimination" on
named factors, written independently of the engine's planner and executor:
the reference for max-product (and sums) on networks too large to enumerate.

Everything stays in log space, so the oracle itself cannot underflow: a joint
configuration of probability 1e-302 * 1e-157 is a finite log-weight here,
where a product of plain floats would call it impossible.
"""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Any, Iterator, Mapping, Sequence

import numpy as np

from ..errors import ImpossibleEvidence

if TYPE_CHECKING:
    from ..program import Program


def log_joint(program: "Program", assignment: Mapping[str, int]) -> float:
    """log P(all variables = assignment), assignment given as value indices (-inf if impossible)."""
    total = 0.0
    for form in program.terms:
        index = tuple(assignment[v.name] for v in form.scope.variables)
        total += float(form.log_table[index])
    return total


def joint_probability(program: "Program", assignment: Mapping[str, int]) -> float:
    """P(all variables = assignment); may underflow to 0: prefer :func:`log_joint`."""
    return math.exp(log_joint(program, assignment))


def _matching(program: "Program", evidence: Mapping[str, Any]) -> Iterator[tuple[dict[str, int], float]]:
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


def enumerate_log_answer(program: "Program", search: Sequence[str], evidence: Mapping[str, Any]) -> np.ndarray:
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


def enumerate_answer(program: "Program", search: Sequence[str], evidence: Mapping[str, Any]) -> np.ndarray:
    """P(search | evidence) as an array with one axis per searched variable."""
    with np.errstate(under="ignore"):
        return np.exp(enumerate_log_answer(program, search, evidence))


def enumerate_log_evidence(program: "Program", evidence: Mapping[str, Any]) -> float:
    """log P(evidence), summing the joint over everything else (-inf when impossible)."""
    return _log_sum([lw for _, lw in _matching(program, evidence)])


def enumerate_best(program: "Program", search: Sequence[str],
                   evidence: Mapping[str, Any]) -> tuple[list[dict[str, int]], float]:
    """Every maximiser of P(search | evidence) (value indices; marginal MAP: free variables summed) and its log-probability."""
    log_answer = enumerate_log_answer(program, search, evidence)
    top = float(log_answer.max())
    winners = np.argwhere(log_answer >= top - 1e-12 * max(1.0, abs(top)))
    return [dict(zip(search, map(int, w))) for w in winners], top


def naive_elimination(program: "Program", evidence: Mapping[str, int], maximise: Sequence[str] = ()) -> float:
    """log of max over ``maximise`` of the sum over every other non-evidence variable of P(all, evidence).

    Factors are dicts from variable names to axes; variables are eliminated by
    smallest resulting factor (min-size), summed ones first, then maximised
    ones: an implementation independent of :mod:`bprog.engine.plan`.
    """
    factors: list[tuple[tuple[str, ...], np.ndarray]] = []
    for form in program.terms:
        names = form.scope.names
        table = np.asarray(form.log_table)
        index = tuple(evidence[n] if n in evidence else slice(None) for n in names)
        factors.append((tuple(n for n in names if n not in evidence), table[index]))
    card = {n: v.card for n, v in program.variables.items()}
    maximise = [n for n in maximise if n not in evidence]
    summed = [n for n in program.variables if n not in evidence and n not in set(maximise)]
    live = dict(enumerate(factors))
    touching: dict[str, set[int]] = {}
    for fid, (names, _) in live.items():
        for n in names:
            touching.setdefault(n, set()).add(fid)
    next_id = len(live)
    for group, reduce in ((summed, _log_sum_axis), (maximise, np.max)):
        todo = set(group)
        while todo:
            def cost(v: str) -> int:
                return math.prod(card[u] for u in {u for fid in touching.get(v, ()) for u in live[fid][0]})
            var = min(sorted(todo), key=cost)
            todo.discard(var)
            fids = touching.pop(var, set())
            if not fids:
                continue
            names, table = _join([live.pop(fid) for fid in fids])
            axis = names.index(var)
            out = names[:axis] + names[axis + 1:]
            live[next_id] = (out, reduce(table, axis=axis))
            for n in out:
                touching[n] = (touching[n] - fids) | {next_id}
            next_id += 1
    return float(sum(float(table) for _, table in live.values()))


def _log_sum_axis(table: np.ndarray, axis: int) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore", under="ignore"):
        top = np.max(table, axis=axis, keepdims=True)
        safe = np.where(np.isfinite(top), top, 0.0)
        return np.squeeze(safe + np.log(np.sum(np.exp(table - safe), axis=axis, keepdims=True)), axis=axis)


def _join(factors: list[tuple[tuple[str, ...], np.ndarray]]) -> tuple[tuple[str, ...], np.ndarray]:
    """The sum of log-factors over the union of their variables (broadcast by name)."""
    names: list[str] = []
    for vars_, _ in factors:
        names += [v for v in vars_ if v not in names]
    total = np.zeros((1,) * len(names))
    for vars_, table in factors:
        order = sorted(range(len(vars_)), key=lambda i: names.index(vars_[i]))
        arr = np.transpose(table, order) if vars_ else np.asarray(table)
        shape = [1] * len(names)
        for i in order:
            shape[names.index(vars_[i])] = table.shape[i]
        total = total + arr.reshape(shape)
    return tuple(names), total
