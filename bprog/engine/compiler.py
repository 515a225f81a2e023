"""A question compiled against a program's :class:`~bprog.engine.model.Model`: its plans, each bound when first needed.

A question P(search | known) plans its answer at once (structure only, nothing allocated); every other plan
— the most probable values (``MAX``), sampling's forward pass (``SUM``), log P(evidence), one per set of
soft-evidence variables, the joint P(Known Search) a tabulation may use — is planned when first asked for,
checked against the memory budget, and bound to the model's tables (:mod:`bprog.engine.bind`) in linear
space where nothing can underflow (:func:`~bprog.engine.steps.linear_is_safe`), log space otherwise. The
answerers (:mod:`bprog.engine.answerers`) run what it holds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Mapping

import numpy as np

from ..variables import Variable
from .budget import check, rows_per_chunk, table_bytes
from .model import Model
from .plan import Plan, plan
from .semiring import LINEAR, LOG, MAX, SUM, Reduction
from .steps import linear_is_safe
from .tabulate import JOINT_FROM, configurations

if TYPE_CHECKING:
    from .bind import Bound
# Binding and the executor are imported where a question first binds: a question asked once (``bprog ask``)
# answers from the tables (engine.once).

ADVICE = ("ask for the most probable values instead (best / --best), fewer or smaller search variables, "
          "an approximate method (method= / --method), or a larger memory budget (memory= / --memory)")
PlanKey = tuple[bool, "Reduction | None", tuple[str, ...]]  # (evidence only, what the searched get, soft evidence)


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity (and no __eq__ to build at import)
class Compiled:
    """One plan of a question, bound to the model's tables."""

    plan: Plan
    bound: Bound


class Compiler:
    """P(search | known)'s plans against ``model``: planned from structure, checked, bound when first needed."""

    def __init__(self, model: Model, search: tuple[str, ...], known: tuple[str, ...], memory: int,
                 log_space: bool, text: str) -> None:
        self.model, self.search, self.known, self.memory = model, search, known, memory
        self.log_space, self.text = log_space, text
        self._plans: dict[PlanKey, Plan] = {}
        self._bound: dict[PlanKey, Compiled] = {}
        self._joint: list[Plan | None] = []  # [the joint's plan, or None when not worth it], once decided
        self.plan = self.planned(None)

    @property
    def fits(self) -> bool:
        """Whether the answers fit the budget (an answer, and the answer plan's largest table)."""
        return (table_bytes(self.plan.answer_size) <= self.memory
                and table_bytes(self.plan.largest) <= self.memory)

    def planned(self, searched: Reduction | None, soft: tuple[str, ...] = (), evidence: bool = False) -> Plan:
        """The plan of the answers (``searched`` None), of the most probable values (MAX) or of sampling (SUM),
        from the structure alone; ``evidence`` plans log P(evidence) instead: nothing searched, so every term
        the evidence does not need is pruned."""
        key = (evidence, searched, soft)
        found = self._plans.get(key)
        if found is None:
            model = self.model
            found = plan(model.term_shapes, model.cards, () if evidence else self.search, self.known, soft,
                         SUM if evidence else searched, positive=model.tables.positive, structure=model.structure)
            self._plans[key] = found
        return found

    def compiled(self, searched: Reduction | None, soft: tuple[str, ...] = (), evidence: bool = False) -> Compiled:
        """:meth:`planned`, checked against the memory budget and bound to the tables."""
        key = (evidence, searched, soft)
        found = self._bound.get(key)
        if found is None:
            planned = self.planned(searched, soft, evidence)
            answer = searched is None and not evidence
            check(self._what(searched, evidence), planned.largest, self.memory,
                  ADVICE if answer else "ask about fewer variables")
            found = Compiled(planned, self.bind(planned, answer))
            self._bound[key] = found
        return found

    def _what(self, searched: Reduction | None, evidence: bool) -> str:
        """What a plan computes, as a refusal names it."""
        if evidence:
            return f"P({' '.join(self.known)})"
        return self.text + ("" if searched is None else " (most probable values)" if searched is MAX else " (sampling)")

    def bind(self, planned: Plan, may_be_linear: bool) -> Bound:
        """``planned`` bound to the tables, in linear space when allowed and nothing can underflow."""
        terms = self.model.tables
        self.read_terms(planned)
        linear = may_be_linear and not self.log_space and self.cannot_underflow(planned)
        semiring = LINEAR if linear else LOG
        from .bind import bind

        # log space: the steps that read no evidence are folded in linear space where they alone cannot underflow
        folds = None if linear or self.log_space else {i: (terms.encoded(i, LINEAR), terms.smallest(i))
                                                       for i in planned.kept}
        return bind(planned, {i: terms.encoded(i, semiring) for i in planned.kept}, semiring, folds)

    def read_terms(self, planned: Plan) -> None:
        """Each kept term's table computed (a term pruned away is never read; one that cannot be computed says
        why here)."""
        for i in planned.kept:
            self.model.tables.log(i)

    def cannot_underflow(self, planned: Plan) -> bool:
        """Whether ``planned`` runs in linear space without underflowing (:func:`linear_is_safe` on its tables)."""
        terms = self.model.tables
        return linear_is_safe([terms.smallest(i) for i in planned.kept], planned)

    @property
    def linear(self) -> bool:
        """True when answers are computed in linear space."""
        return not self.compiled(None).bound.semiring.log

    # -- running ---------------------------------------------------------------
    def log_weights(self, indices: Mapping[str, np.ndarray], rows: int,
                    soft: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """Unnormalised log-weights (rows, searched size) for rows of evidence indices, in chunks within the
        budget (:mod:`bprog.engine.execute`)."""
        return self._in_chunks(self.compiled(None, tuple(sorted(soft)) if soft else ()), indices, rows, soft)

    def _in_chunks(self, compiled: Compiled, indices: Mapping[str, np.ndarray], rows: int,
                   soft: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """``compiled`` run on rows of evidence indices in log space, in chunks within the budget."""
        from .execute import run

        bound = compiled.bound
        step = rows_per_chunk(compiled.plan.largest, self.memory)
        if rows <= step:
            return bound.semiring.to_log(run(bound, indices, rows, soft)[0])
        parts = []
        for start in range(0, rows, step):
            part = {n: ix[start:start + step] for n, ix in indices.items()}
            part_soft = {n: w if len(w) == 1 else w[start:start + step] for n, w in soft.items()} if soft else None
            parts.append(bound.semiring.to_log(run(bound, part, min(step, rows - start), part_soft)[0]))
        return np.concatenate(parts)

    def log_evidence(self, columns: Mapping[str, int], soft: Mapping[str, np.ndarray] | None) -> float:
        """log P(evidence): every other variable summed out (barren ones pruned away)."""
        from .execute import run_one

        compiled = self.compiled(SUM, tuple(sorted(soft)) if soft else (), evidence=True)
        log_z, _ = run_one(compiled.bound, columns, soft)
        return float(compiled.bound.semiring.to_log(log_z).reshape(-1)[0])

    def log_evidence_rows(self, indices: Mapping[str, np.ndarray], rows: int) -> np.ndarray:
        """log P(known = row) for rows of Known indices (every other variable summed out), shape (rows,), in
        chunks within the budget."""
        return self._in_chunks(self.compiled(SUM, (), evidence=True), indices, rows).reshape(rows)

    # -- tabulating ----------------------------------------------------------
    @property
    def row_by_row_work(self) -> int:
        """Additions spent tabulating by running the answer plan on every Known configuration."""
        return self.plan.configurations * max(self.plan.cost, 1)

    def joint_plan(self) -> Plan | None:
        """The plan of P(Known Search) with no evidence, when building the answer table from it is cheaper
        than running the answer plan on every Known configuration (None otherwise).

        The joint's plan keeps the Known variables as axes, so what they share is computed once (munin's
        P(L_ADM_SF_DENSITY | 5 variables): 14.4M additions row by row, 55k for the joint).
        """
        if not self._joint:
            found = None
            if self.known and self.row_by_row_work > JOINT_FROM:
                model = self.model
                joint = plan(model.term_shapes, model.cards, self.known + self.search,
                             positive=model.tables.positive, structure=model.structure)
                if joint.cost < self.row_by_row_work:
                    found = joint
            self._joint.append(found)
        return self._joint[0]

    def tabulation_work(self) -> int:
        """Additions spent building the answer table (see :meth:`joint_plan`)."""
        joint = self.joint_plan()
        return joint.cost if joint is not None else self.row_by_row_work

    def every_log_weight(self, known: tuple[Variable, ...]) -> np.ndarray:
        """Unnormalised log-weights (configurations, searched size) of every Known configuration (``known``, the
        Known variables), row-major."""
        joint = self.joint_plan()
        if joint is None or table_bytes(joint.largest) > self.memory:
            count, columns = configurations(known)
            return self.log_weights(columns, count).reshape(count, -1)
        from .execute import run

        bound = self.bind(joint, True)
        out, _ = run(bound, {}, 1)
        return bound.semiring.to_log(out).reshape(self.plan.configurations, -1)
