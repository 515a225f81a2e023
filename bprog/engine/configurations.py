"""Beyond one answer: the most probable configuration, exact joint draws, and a table over Known configurations.

Each runs one of a question's plans (:class:`~bprog.engine.compiler.Compiler`): the most probable values by
max-product elimination with the free variables summed out first (``searched=MAX``), then a walk back
(:mod:`bprog.engine.backward`); draws by sum-product forward filtering (``searched=SUM``) and backward sampling;
the conditional table by the executor on every configuration of the unbound Known variables. None ever
builds the joint of the searched variables.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import numpy as np

from ..distribution import ConditionalTable, MostProbable
from ..errors import ImpossibleEvidence
from ..logspace import log_normalise
from ..syntax import few_names
from ..variables import Value, Variable
from .budget import check
from .compiler import Compiler
from .evidence import EvidenceReader
from .semiring import MAX, SUM
from .tabulate import configurations


def most_probable(compiler: Compiler, evidence: EvidenceReader, search: tuple[Variable, ...],
                  index: Sequence[int], soft: Mapping[str, np.ndarray] | None) -> MostProbable:
    """The most probable configuration of ``search`` given the evidence ``index`` (and ``soft``), with
    P(it | evidence); ties go to the first configuration in the elimination's order."""
    from .backward import most_probable as walk_back
    from .execute import run_one

    columns = dict(zip(compiler.known, index))
    log_z = compiler.log_evidence(columns, soft)
    if not np.isfinite(log_z):
        raise ImpossibleEvidence(evidence.values(index))
    compiled = compiler.compiled(MAX, tuple(sorted(soft)) if soft else ())
    top, records = run_one(compiled.bound, columns, soft)
    chosen = walk_back(compiled.plan, records, 1)
    values = {v.name: v.values[int(chosen[v.name][0])] for v in search}
    log_p = float(top.reshape(-1)[0]) - log_z
    return MostProbable(search, values, float(np.exp(log_p)), log_p, evidence.values(index))


def draws(compiler: Compiler, evidence: EvidenceReader, search: tuple[Variable, ...], index: Sequence[int],
          soft: Mapping[str, np.ndarray] | None, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` exact joint draws of ``search`` given the evidence: name -> array of ``n`` values."""
    from .backward import backward_sample
    from .execute import run_one

    compiled = compiler.compiled(SUM, tuple(sorted(soft)) if soft else ())
    check(f"{n:,} draws of {compiler.text}", n * (len(search) + max(v.card for v in search)),
          compiler.memory, "draw fewer at a time")
    log_z, records = run_one(compiled.bound, dict(zip(compiler.known, index)), soft)
    if not np.isfinite(log_z.reshape(-1)[0]):
        raise ImpossibleEvidence(evidence.values(index))
    drawn = backward_sample(compiled.plan, records, compiled.bound.semiring, n, rng)
    return {v.name: np.asarray(v.values, dtype=object if not v.numeric else None)[drawn[v.name]] for v in search}


def conditional_table(compiler: Compiler, evidence: EvidenceReader, search: tuple[Variable, ...],
                      bound: Mapping[str, Value]) -> ConditionalTable:
    """P(search | given, bound) for every configuration of the Known variables ``bound`` leaves unbound."""
    evidence.check_subset(bound)
    given = tuple(v for v in evidence.known if v.name not in bound)
    count = math.prod(v.card for v in given)
    check(f"{compiler.text} for all {count:,} configurations of {few_names([v.name for v in given])}",
          count * compiler.plan.answer_size, compiler.memory, "give values for more of the Known variables")
    count, columns = configurations(given)
    for var in evidence.known:
        if var.name in bound:
            columns[var.name] = np.full(count, var.index(bound[var.name]), dtype=np.intp)
    log_probs, possible = log_normalise(compiler.log_weights(columns, count))
    with np.errstate(under="ignore"):
        probs = np.exp(log_probs)
    known = {n: var.values[var.index(v)] for n, v in bound.items() for var in (evidence.variable(n),)}
    if not possible.any():
        raise ImpossibleEvidence(known)
    shape = tuple(v.card for v in given) + tuple(v.card for v in search)
    return ConditionalTable(given, search, probs.reshape(shape), possible.reshape(shape[: len(given)]), known)
