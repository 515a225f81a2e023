"""Approximate answers: the engine's approximate methods behind ``Program.ask(method=...)``.

The methods themselves (loopy belief propagation, Gibbs sampling, importance
sampling) live in :mod:`bprog.engine.approximate`; this module checks the
question, converts its evidence to indices and its soft evidence to weight
vectors, and wraps the result in a :class:`Distribution` that says how good it is.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from .distribution import Distribution
from .engine.budget import parse_memory
from .errors import ImpossibleEvidence
from .question import soft_weights

if TYPE_CHECKING:
    from .program import Program


def ask_approximately(program: "Program", search: Sequence[str], bound: Mapping[str, Any],
                      likelihood: Mapping[str, Any] | None, method: str, samples: int | None,
                      rng: np.random.Generator | None) -> Distribution:
    from .engine.approximate import approximate

    search_vars = tuple(program.variable(n) for n in search)
    evidence = {n: program.variable(n).index(v) for n, v in bound.items()}
    soft = {n: soft_weights(program.variable(n), w)[0] for n, w in (likelihood or {}).items()}
    known = {n: program.variable(n).values[i] for n, i in evidence.items()}
    asked = (*search, *evidence, *soft)
    program.check_tables(f"P({' '.join(search)} | {' '.join(known)}) by {method}", asked,
                         parse_memory(program.memory))  # before any table is built
    try:
        result = approximate(program.variables, program.terms, search, evidence, soft, method=method,
                             samples=samples, rng=rng)
    except ImpossibleEvidence:
        raise ImpossibleEvidence(known) from None  # named by values, not indices
    return Distribution(search_vars, result.probs, known, method=method, stderr=result.stderr,
                        converged=result.converged, change=result.change, samples=result.samples,
                        effective_samples=result.effective_samples)
