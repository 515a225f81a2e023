"""Approximate answers: the engine's approximate methods behind ``Program.ask(method=...)``.

The methods themselves (loopy belief propagation, Gibbs sampling, importance
sampling) live in :mod:`bprog.engine.approximate`, behind the engine's approximate answerer
(:class:`bprog.engine.answerers.Approximate`); this module checks the question, converts its evidence to
indices and its soft evidence to weight vectors.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from .distribution import Distribution
from .engine.answerers import Approximate
from .engine.budget import parse_memory
from .engine.evidence import soft_weights

if TYPE_CHECKING:
    from .program import Program


def ask_approximately(program: "Program", search: Sequence[str], bound: Mapping[str, Any],
                      likelihood: Mapping[str, Any] | None, method: str, samples: int | None,
                      rng: np.random.Generator | None) -> Distribution:
    """P(search | bound, likelihood) by ``method`` (values checked and converted to indices here)."""
    search_vars = tuple(program.variable(n) for n in search)
    evidence = {n: program.variable(n).index(v) for n, v in bound.items()}
    soft = {n: soft_weights(program.variable(n), w)[0] for n, w in (likelihood or {}).items()}
    known = {n: program.variable(n).values[i] for n, i in evidence.items()}
    asked = (*search, *evidence, *soft)
    program.model.check_tables(f"P({' '.join(search)} | {' '.join(known)}) by {method}", asked,
                         parse_memory(program.memory))  # before any table is built
    return Approximate(program.model, search_vars, method, samples, rng).answer(evidence, soft, known)
