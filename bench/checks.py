"""Correctness checks the benchmarks run on every answer they time (usable by tests too).

- :func:`mpe_check`: a most probable configuration against the independent
  reference (:func:`bprog.engine.oracle.naive_elimination`), its reported
  probability against log P(evidence), and local optimality (no single-variable
  change raises the joint);
- :func:`sampling_failures`: drawn values against exact marginals (and joints of
  pairs), each frequency within 5 standard errors plus one draw, the bound the
  engine's property tests use.

Everything is in value indices and log space, so nothing underflows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np

from bprog.engine.oracle import log_joint, naive_elimination

if TYPE_CHECKING:
    from bprog.program import Program

RELATIVE = 1e-9


def close(a: float, b: float, rel: float = RELATIVE) -> bool:
    """``a`` equals ``b`` to ``rel`` relative (absolute below 1)."""
    return a == b or abs(a - b) <= rel * max(1.0, abs(a), abs(b))


@dataclass(frozen=True)
class MpeCheck:
    """What :func:`mpe_check` found about one most probable configuration."""

    log_joint: float  # log P(configuration, evidence)
    reference: float  # naive_elimination's log max
    log_evidence: float  # naive_elimination's log P(evidence)
    log_p: float  # the engine's log P(configuration | evidence)
    improvements: tuple[str, ...]  # single-variable changes that raise the joint ("Var: a -> b (+d)")

    @property
    def matches_reference(self) -> bool:
        return close(self.log_joint, self.reference)

    @property
    def p_consistent(self) -> bool:
        return close(self.log_p + self.log_evidence, self.log_joint)

    @property
    def ok(self) -> bool:
        return self.matches_reference and self.p_consistent and not self.improvements

    def problems(self) -> list[str]:
        out = []
        if not self.matches_reference:
            out.append(f"log joint {self.log_joint!r} != naive elimination's max {self.reference!r}")
        if not self.p_consistent:
            out.append(f"log_p {self.log_p!r} + log P(evidence) {self.log_evidence!r} != log joint {self.log_joint!r}")
        out += [f"not locally optimal: {change}" for change in self.improvements[:3]]
        return out


def mpe_check(program: "Program", evidence: Mapping[str, int], configuration: Mapping[str, int],
              log_p: float) -> MpeCheck:
    """Check a most probable configuration of every non-evidence variable (value indices) and its log_p."""
    assignment = {**configuration, **evidence}
    searched = [n for n in program.variables if n not in evidence]
    return MpeCheck(log_joint(program, assignment), naive_elimination(program, evidence, maximise=searched),
                    naive_elimination(program, evidence), log_p,
                    tuple(single_change_improvements(program, assignment, searched)))


def single_change_improvements(program: "Program", assignment: Mapping[str, int],
                               names: Sequence[str]) -> list[str]:
    """Every change of one variable in ``names`` to another value that raises the log joint (beyond rounding).

    Only the terms whose scope holds the changed variable are evaluated again.
    """
    touching: dict[str, list] = {}
    for form in program.terms:
        for v in form.scope.variables:
            touching.setdefault(v.name, []).append(form)
    current = dict(assignment)
    found = []
    for name in names:
        forms = touching.get(name, [])
        scopes = [tuple(v.name for v in form.scope.variables) for form in forms]

        def local(value: int) -> float:
            current[name] = value
            return sum(float(form.log_table[tuple(current[n] for n in scope)]) for form, scope in zip(forms, scopes))

        here = assignment[name]
        base = local(here)
        for value in range(program.variables[name].card):
            if value != here:
                gain = local(value) - base
                if gain > 0 and not close(base + gain, base):
                    var = program.variables[name]
                    found.append(f"{name}: {var.values[here]} -> {var.values[value]} (+{gain:.3g})")
        current[name] = here
    return found


def frequencies(indices: Sequence[np.ndarray], cards: Sequence[int],
                weights: np.ndarray | None = None) -> np.ndarray:
    """(Weighted) frequency of every joint value of the given index columns, shaped by ``cards``."""
    flat = np.ravel_multi_index(tuple(np.asarray(ix, dtype=np.intp) for ix in indices), tuple(cards))
    counts = np.bincount(flat, weights=weights, minlength=math.prod(cards))
    return (counts / counts.sum()).reshape(tuple(cards))


def sampling_bound(expected: np.ndarray, n: float) -> np.ndarray:
    """How far a frequency over ``n`` draws may stray from its probability: 5 standard errors plus one draw."""
    return 5 * np.sqrt(expected * (1 - expected) / n) + 1.0 / n


def frequency_failure(freq: np.ndarray, expected: np.ndarray, n: float) -> str | None:
    """None when every frequency is within :func:`sampling_bound` and impossible values were never drawn."""
    excess = np.abs(freq - expected) - sampling_bound(expected, n)
    if (freq[expected == 0] != 0).any():
        return "an impossible value was drawn"
    if (excess > 0).any():
        at = np.unravel_index(int(np.argmax(excess)), freq.shape)
        return f"frequency {freq[at]:.4g} against probability {expected[at]:.4g} at {tuple(map(int, at))}"
    return None


def sampling_failures(program: "Program", drawn: Mapping[str, np.ndarray], groups: Sequence[Sequence[str]],
                      evidence: Mapping[str, object] | None = None, weights: np.ndarray | None = None) -> list[str]:
    """Each group of variables' (weighted) frequencies in ``drawn`` (values) against the exact P(group | evidence).

    With ``weights`` (likelihood weighting), the bound uses the effective sample size.
    """
    evidence = dict(evidence or {})
    n = len(next(iter(drawn.values())))
    if weights is not None:
        n = float(weights.sum() ** 2 / (weights ** 2).sum())
    failures = []
    for group in groups:
        variables = [program.variables[name] for name in group]
        indices = [np.array([v.index(value) for value in _plain(drawn[v.name])]) for v in variables]
        freq = frequencies(indices, [v.card for v in variables], weights)
        expected = program.question(list(group), list(evidence), tabulate=False)(**evidence).probs
        failure = frequency_failure(freq, expected, n)
        if failure:
            failures.append(f"P({' '.join(group)}): {failure}")
    return failures


def _plain(values: np.ndarray) -> list:
    return [v.item() if hasattr(v, "item") else v for v in values]
