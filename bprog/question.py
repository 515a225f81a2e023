"""A compiled question: planned from structure, bound to the program's tables, answered on evidence rows.

``P(search | known)`` is planned once (:mod:`bprog.engine.plan`), checked
against the memory budget, and bound to the terms' tables under a semiring
(linear space where nothing can underflow, log space otherwise). Answers come
from that one executor; the most probable configuration (:meth:`Question.best`)
and exact joint samples (:meth:`Question.sample`) from a plan that also
eliminates the searched variables, by max-product or sum-product with a
backward pass, so neither ever builds the joint of the searched variables.
Soft evidence (``likelihood=``) adds one weight factor per variable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any, Callable, Literal, Mapping, Sequence, cast

import numpy as np

from .distribution import ConditionalTable, Distribution, MostProbable, cumulative, cumulative_rows, value_at
from .engine.budget import check, parse_memory, rows_per_chunk, show_bytes, table_bytes
from .engine.once import answer_once, mixed_answer_once, runs_once
from .engine.plan import Plan, plan

Mode = Literal["answer", "max", "sum"]
from .engine.semiring import LINEAR, LOG, MAX, SUM
from .engine.steps import linear_is_safe
from .engine.tabulate import (JOINT_FROM, MAX_ENTRIES, MAX_WORK, AnswerTable, configurations,
                             tabulate as tabulate_answers)
from .errors import BprogError, EvidenceError, ImpossibleEvidence, QuestionError
from .logspace import log_normalise
from .variables import Value, Variable

if TYPE_CHECKING:
    from .engine.bind import Bound
    from .engine.labels import LabelRows
    from .engine.rows import RowProgram
    from .program import Program
# Binding, the executor, the row programs, the label lookup and the backward passes are imported where a
# question first needs them: a question asked once (``bprog ask``) answers from the tables (engine.once).

Likelihood = Mapping[str, Any]  # variable -> {label: weight}, a weight vector, or (batch) a (rows, card) array
# without the array methods' Python wrappers (one answer each)
_add, _maximum, _all = np.add.reduce, np.maximum.reduce, np.logical_and.reduce
MAX_DRAWS = 10_000_000  # joint samples drawn in one call
MAX_LISTED = 1 << 12  # answers up to this size list their values once (draw_at, best_at)
_INTP, _UINTP = np.dtype(np.intp), np.dtype(np.uintp)
ADVICE = ("ask for the most probable values instead (best / --best), fewer or smaller search variables, "
          "an approximate method (method= / --method), or a larger memory budget (memory= / --memory)")


@dataclass(frozen=True, eq=False)  # holds arrays: compared by identity (and no __eq__ to build at import)
class _Compiled:
    """One plan of a question, bound to the program's tables (built when first needed)."""

    plan: Plan
    bound: Bound


class Question:
    """P(search | known), compiled once; evidence values arrive at each call."""

    def __init__(self, program: "Program", search: Sequence[str], known: Sequence[str],
                 tabulate: bool | None = None, log_space: bool = False, memory: int | str | None = None) -> None:
        """A compiled question; :meth:`Program.question` makes one (and keeps the most recent).

        :param program: the program asked.
        :param search: the searched variables' names (at least one).
        :param known: the Known variables' names; their values arrive at each call.
        :param tabulate: True tabulates every answer now, False never; None (default) tabulates now when the
            Known variables have few configurations (see :mod:`bprog.engine.tabulate`).
        :param log_space: always execute in log space (by default a plan that cannot underflow runs in linear
            space, one einsum per step).
        :param memory: the budget (bytes, or ``"512M"``, ``"2G"``); default the program's, 2 GiB unless
            loaded with another.
        :raises QuestionError: if nothing is searched, a name is not a variable of the program, or a variable
            is named twice or both searched and known.
        :raises LimitError: if a table the question needs cannot fit the budget.
        """
        search, known = tuple(search), tuple(known)
        if not search:
            raise QuestionError("a question needs at least one searched variable")
        variables = [program.variable(name) for name in search + known]  # raises with the valid names
        both = sorted(set(search) & set(known))
        if both:
            raise QuestionError(f"{both[0]} is both searched and known")
        if len(set(search)) != len(search) or len(set(known)) != len(known):
            raise QuestionError("a variable is named twice in the question")
        self.program = program
        self.search: tuple[Variable, ...] = tuple(variables[:len(search)])
        self.known: tuple[Variable, ...] = tuple(variables[len(search):])
        self._names = tuple(v.name for v in self.known)
        self._name_set = frozenset(self._names)
        self._lookups = tuple(v._index.get for v in self.known)  # value -> index, None if it needs converting
        self.memory = parse_memory(program.memory if memory is None else memory)
        self._log_space = log_space
        self._shape = tuple(v.card for v in self.search)
        self._plans: dict[tuple[str, tuple[str, ...]] | str, Plan | None] = {}  # by (mode, soft-evidence variables)
        self._bound: dict[tuple[str, tuple[str, ...]], _Compiled] = {}
        # Compile the answers now when they fit the budget (so a term that cannot be used fails here);
        # otherwise answering is refused, while best() and sample() may still fit.
        fits = table_bytes(math.prod(self._shape)) <= self.memory and table_bytes(self.plan.largest) <= self.memory
        self._row: RowProgram | None = None  # the answer plan for one row of indices (compiled on the second call)
        self._once = fits  # the first call may answer straight from the tables (bprog.engine.once)
        if fits:
            self._read_terms(self.plan)  # a term that cannot be used fails here, not on the first call
        if tabulate is None:  # the default: tabulate a small answer table
            small = math.prod(v.card for v in self.search + self.known) <= MAX_ENTRIES
            tabulate = small and fits and self._tabulation_work() <= MAX_WORK
        self._tabulate = bool(tabulate)
        self._answers: AnswerTable | None = None
        self._all_possible = False  # tabulated, and no Known configuration is impossible
        self._tabulated: Any = None  # (strides, possible, probs, log probs), shaped for lookups; None: not tabulated
        self._label_rows: LabelRows | None = None  # tabulated, labelled Known variables: labels -> table rows
        if self._tabulate:
            check(f"{self.text}, tabulated for all {self.plan.configurations:,} Known configurations",
                  self.plan.configurations * self.plan.answer_size, self.memory, "ask with tabulate=False")
            self._answers = tabulate_answers(self.known, self._every_log_weight())
            rows = (len(self._answers.probs),) + self._shape  # every answer already shaped: a lookup is one view
            self._tabulated = (self._answers.strides, self._answers.possible.tolist(),
                               self._answers.probs.reshape(rows), self._answers.log_probs.reshape(rows))
            self._all_possible = bool(self._answers.possible.all())
            from .engine import labels

            self._label_rows = labels.LabelRows.of(self.known, self._answers.strides)

    # -- compiling ---------------------------------------------------------
    @property
    def plan(self) -> Plan:
        """The plan of the answers (structure only; planned when first needed)."""
        return self._planned("answer")

    def _planned(self, mode: Mode | Literal["evidence"], soft: tuple[str, ...] = ()) -> Plan:
        """The plan of one mode, from the program's structure alone (cheap; nothing allocated).

        ``evidence`` plans log P(evidence): nothing searched, so every term the evidence does not need is pruned.
        """
        key = (mode, soft)
        found = self._plans.get(key)
        if found is None:
            search = [] if mode == "evidence" else [v.name for v in self.search]
            found = plan(self.program.term_shapes, self.program.cards, search, self._names, soft,
                         {"answer": None, "max": MAX}.get(mode, SUM), positive=self.program.tables.positive,
                         structure=self.program.structure)
            self._plans[key] = found
        return found

    def _compiled(self, mode: Mode | Literal["evidence"], soft: tuple[str, ...] = ()) -> _Compiled:
        """The plan of one mode, checked against the memory budget and bound to the tables."""
        key = (mode, soft)
        found = self._bound.get(key)
        if found is None:
            planned = self._planned(mode, soft)
            check(self._what(mode), planned.largest, self.memory,
                  ADVICE if mode == "answer" else "ask about fewer variables")
            found = _Compiled(planned, self._bind(planned, mode == "answer"))
            self._bound[key] = found
        return found

    def _what(self, mode: Mode | Literal["evidence"]) -> str:
        """What a plan of ``mode`` computes, as a refusal names it."""
        if mode == "evidence":
            return f"P({' '.join(v.name for v in self.known)})"
        return self.text + {"answer": "", "max": " (most probable values)", "sum": " (sampling)"}[mode]

    def _bind(self, planned: Plan, may_be_linear: bool) -> Bound:
        """``planned`` bound to the program's tables, in linear space when allowed and nothing can underflow."""
        terms = self.program.tables
        self._read_terms(planned)
        linear = may_be_linear and not self._log_space and self._cannot_underflow(planned)
        from .engine.bind import bind

        semiring = LINEAR if linear else LOG
        # log space: the steps that read no evidence are folded in linear space where they alone cannot underflow
        folds = None if linear or self._log_space else {i: (terms.encoded(i, LINEAR), terms.smallest(i))
                                                        for i in planned.kept}
        return bind(planned, {i: terms.encoded(i, semiring) for i in planned.kept}, semiring, folds)

    def _read_terms(self, planned: Plan) -> None:
        """Each kept term's table computed (a term pruned away is never read; one that cannot be computed says
        why here)."""
        for i in planned.kept:
            self.program.tables.log(i)

    def _cannot_underflow(self, planned: Plan) -> bool:
        """Whether ``planned`` runs in linear space without underflowing (:func:`linear_is_safe` on its tables)."""
        terms = self.program.tables
        return linear_is_safe([terms.smallest(i) for i in planned.kept], planned)

    # -- tabulating ----------------------------------------------------------
    def _joint_plan(self) -> Plan | None:
        """The plan of P(Known Search) with no evidence, when building the answer table from it is cheaper
        than running the answer plan on every Known configuration (None otherwise).

        The row-by-row work is the configurations times the answer plan's cost; the joint's plan keeps the
        Known variables as axes instead, so what they share is computed once (munin's P(L_ADM_SF_DENSITY |
        5 variables): 14.4M additions row by row, 55k for the joint).
        """
        if "joint" not in self._plans:
            found = None
            if self.known and self._row_by_row_work > JOINT_FROM:
                joint = plan(self.program.term_shapes, self.program.cards, self._names + tuple(v.name for v in self.search),
                             positive=self.program.tables.positive, structure=self.program.structure)
                if joint.cost < self._row_by_row_work:
                    found = joint
            self._plans["joint"] = found
        return self._plans["joint"]

    @property
    def _row_by_row_work(self) -> int:
        """Additions spent tabulating by running the answer plan on every Known configuration."""
        return self.plan.configurations * max(self.plan.cost, 1)

    def _tabulation_work(self) -> int:
        """Additions spent building the answer table (see :meth:`_joint_plan`)."""
        joint = self._joint_plan()
        return joint.cost if joint is not None else self._row_by_row_work

    def _every_log_weight(self) -> np.ndarray:
        """Unnormalised log-weights (configurations, searched size) of every Known configuration, row-major."""
        joint = self._joint_plan()
        if joint is None or table_bytes(joint.largest) > self.memory:
            count, columns = configurations(self.known)
            return self.log_weights(columns, count).reshape(count, -1)
        from .engine.execute import run

        bound = self._bind(joint, True)
        out, _ = run(bound, {}, 1)
        return bound.semiring.to_log(out).reshape(self.plan.configurations, -1)

    @property
    def answers(self) -> AnswerTable | None:
        """Every answer, if tabulated (see ``tabulate`` in :meth:`Program.question`)."""
        return self._answers

    @property
    def linear(self) -> bool:
        """True when answers are computed in linear space (a bound proves they cannot underflow)."""
        return not self._compiled("answer").bound.semiring.log

    @property
    def text(self) -> str:
        """The question as text: ``P(Rain | Wet)``."""
        s = " ".join(v.name for v in self.search)
        k = " ".join(v.name for v in self.known)
        return f"P({s} | {k})" if k else f"P({s})"

    def __repr__(self) -> str:
        return f"<Question {self.text}>"

    def _repr_html_(self) -> str:
        """Its explanation (the plan), for notebooks."""
        from .html import text_html

        return text_html(self.text, self.explain())

    def explain(self) -> str:
        """The plan, in words: what is searched, known and summed out, the pruned terms, the elimination order,
        its cost, and how it executes (``bprog ask --explain`` prints it).

        :returns: the explanation, one fact a line.
        """
        strategy = ("answers tabulated for all Known configurations at compile time" if self._tabulate
                    else "answers computed per evidence row")
        if table_bytes(self.plan.largest) > self.memory:
            space = f"refused: over the memory budget of {show_bytes(self.memory)} (best and sample may still fit)"
        else:
            space = "linear space (cannot underflow), one einsum per step" if self.linear else "log space"
        return explain_plan(self.plan, self.program) + f"\nstrategy: {strategy}\nexecution: {space}"

    # -- answering -----------------------------------------------------------
    def __call__(self, likelihood: Likelihood | None = None, **evidence: Value) -> Distribution:
        index = self._indices_of(evidence)
        if likelihood:
            from .engine.execute import run_one

            soft = self._soft(likelihood, 1)
            compiled = self._compiled("answer", tuple(sorted(soft)))
            out, _ = run_one(compiled.bound, {v.name: i for v, i in zip(self.known, index)}, soft)
            return self._normalised(out[0].reshape(self._shape), compiled.bound.semiring.log, index)
        return self._at(index)

    def index_of(self, **evidence: Value) -> tuple[int, ...]:
        """The domain indices of the Known values, in the question's Known order (for :meth:`at`).

        :returns: the indices.
        :raises EvidenceError: if a Known value is missing, unknown, or not in its domain.
        """
        return tuple(self._indices_of(evidence))

    def at(self, index: Sequence[int] | np.ndarray) -> Distribution:
        """The answer for evidence given as domain indices, one per Known variable in order (see :meth:`index_of`).

        The fast path for a caller that already holds indices: no label lookup, no dict per call.

        :param index: one domain index per Known variable, in order (a list, tuple or intp array).
        :returns: the answer.
        :raises EvidenceError: if an index is out of its variable's range, or there are not as many as Known
            variables.
        :raises ImpossibleEvidence: if that evidence has probability zero.
        """
        return self._at(tuple(self._checked(index)))

    def _at(self, index: Sequence[int]) -> Distribution:
        """The answer for checked indices: a lookup when tabulated, else the row program."""
        tabulated = self._tabulated
        if tabulated is not None:
            row = self._table_row(index)
            return Distribution.exact(self.search, tabulated[2][row], (self.known, index), tabulated[3][row])
        row_program = self._row
        if row_program is None and self._once:
            self._once = False
            once = self._answered_once(index)
            if once is not None:
                return self._normalised(*once, index)
        row_program = row_program or self._row_program()
        weights = row_program(index)
        if not row_program.log:  # the common case inline (a question's call is a few microseconds)
            total = _add(weights, axis=None)
            if total > 0:
                return Distribution.exact(self.search, weights / total, (self.known, index))
        return self._normalised(weights, row_program.log, index)

    def _answered_once(self, index: Sequence[int]) -> tuple[np.ndarray, bool] | None:
        """The first call's unnormalised answer without binding or compiling, and whether it is in logs (None
        when ``log_space`` was asked for, or the plan is more than :func:`~bprog.engine.once.runs_once` allows)."""
        planned, terms = self.plan, self.program.tables
        if self._log_space or not runs_once(planned):
            return None
        linear, evidence = (lambda i: terms.encoded(i, LINEAR)), dict(zip(self._names, index))
        if self._cannot_underflow(planned):
            return answer_once(planned, linear, self.program.term_shapes, evidence), False
        return mixed_answer_once(planned, linear, terms.log, terms.smallest, self.program.term_shapes, evidence), True

    def _row_program(self) -> RowProgram:
        row_program = self._row
        if row_program is None:  # compiled on the second call (or over the budget, which this raises)
            from .engine.rows import compile_row

            row_program = self._row = compile_row(self._compiled("answer").bound, [v.name for v in self.known])
        return row_program

    def _table_row(self, index: Sequence[int]) -> int:
        """The row of the tabulated answers for checked indices; raises if that evidence is impossible."""
        strides, possible, _, _ = self._tabulated
        row = 0
        for i, stride in zip(index, strides):
            row += i * stride
        if not possible[row]:
            raise ImpossibleEvidence(self._known_values(index))
        return row

    def _checked(self, index: Sequence[int] | np.ndarray) -> Sequence[int]:
        """``index`` if it holds one domain index per Known variable, else the EvidenceError that says which not.

        An ``intp`` array is checked in one comparison: viewed as unsigned, a negative index is too large."""
        known = self.known
        if type(index) is np.ndarray and index.dtype == _INTP and index.shape == (len(known),):
            cards, unsigned = self._cards, index.view(_UINTP)
            if (_maximum(unsigned) < cards) if type(cards) is int else _all(unsigned < cards):
                return cast("Sequence[int]", index)  # an intp array indexes as a sequence of ints does
        if len(index) != len(known):
            raise EvidenceError(f"{self.text}: expected {len(known)} indices ({' '.join(v.name for v in known)}), "
                                f"got {len(index)}")
        for var, i in zip(known, index):
            if not (type(i) is int or isinstance(i, np.integer)) or not 0 <= i < var.card:
                raise EvidenceError(f"{self.text}: index {i!r} of {var.name} is not in 0..{var.card - 1}")
        return cast("Sequence[int]", index)

    @cached_property
    def _cards(self) -> int | np.ndarray:
        """The Known variables' sizes: one number when they are all the same size, else an array."""
        cards = {v.card for v in self.known}
        return cards.pop() if len(cards) == 1 else np.array([v.card for v in self.known], dtype=np.uintp)

    def _known_values(self, index: Sequence[int]) -> dict[str, Value]:
        return {v.name: v.values[i] for v, i in zip(self.known, index)}

    def _normalised(self, weights: np.ndarray, log: bool, index: Sequence[int]) -> Distribution:
        """One answer from its unnormalised weights (logs, or probabilities in linear space)."""
        probs, log_weights = self._probabilities(weights, log, index)
        return Distribution(self.search, probs, evidence=(self.known, index), log_weights=log_weights)

    def _probabilities(self, weights: np.ndarray, log: bool,
                       index: Sequence[int]) -> tuple[np.ndarray, tuple[np.ndarray, float] | None]:
        """The probabilities of one answer from its unnormalised weights, and in log space (shifted log-weights,
        log of their total); raises if they are all zero."""
        if not log:
            total = _add(weights, axis=None)
            if not total > 0:
                raise ImpossibleEvidence(self._known_values(index))
            return weights / total, None
        top = _maximum(weights, axis=None)
        if top == -np.inf:
            raise ImpossibleEvidence(self._known_values(index))
        shifted = weights - top
        probs = np.exp(shifted)
        total = float(_add(probs, axis=None))
        probs /= total
        return probs, (shifted, math.log(total))

    # -- one value of one answer (a control loop's step): no Distribution is built --------------
    def draw_at(self, index: Sequence[int] | np.ndarray, rng: np.random.Generator) -> Value | tuple[Value, ...]:
        """One value (a tuple for several searched variables) drawn from the answer for evidence indices
        (see :meth:`at`): the same value, from the same one uniform of ``rng``, as ``q.at(index).draw(rng)``.

        A tabulated question draws from each answer's cumulative distribution, computed once for all of them.

        :param index: one domain index per Known variable, in order.
        :param rng: the generator.
        :returns: the value drawn.
        :raises BprogError: if ``rng`` is not a numpy Generator.
        :raises EvidenceError: if an index is out of its variable's range, or there are not as many as Known
            variables.
        :raises ImpossibleEvidence: if that evidence has probability zero.
        """
        if not isinstance(rng, np.random.Generator):
            raise BprogError("draw needs a numpy.random.Generator, e.g. numpy.random.default_rng(0)")
        index = self._checked(index)
        if self._tabulated is not None:
            cdf = self._cumulative[self._table_row(index)]
        else:
            row_program = self._row or self._row_program()
            cdf = cumulative(self._probabilities(row_program(index), row_program.log, index)[0])
        return self._value_at(int(cdf.searchsorted(rng.random(), "right")))

    def best_at(self, index: Sequence[int] | np.ndarray) -> Value | tuple[Value, ...]:
        """The most probable value of the answer for evidence indices, first on ties: ``q.at(index).best()``.

        Not :meth:`best`, which maximises by max-product elimination and also gives the probability.

        :param index: one domain index per Known variable, in order.
        :returns: the value.
        :raises EvidenceError: if an index is out of its variable's range, or there are not as many as Known
            variables.
        :raises ImpossibleEvidence: if that evidence has probability zero.
        """
        index = self._checked(index)
        if self._tabulated is not None:
            probs = self._tabulated[2][self._table_row(index)]
        else:
            row_program = self._row or self._row_program()
            probs = self._probabilities(row_program(index), row_program.log, index)[0]
        return self._value_at(int(np.argmax(probs)))

    def _value_at(self, flat: int) -> Value | tuple[Value, ...]:
        """The searched value at a flat index of the answer (listed once for an answer of up to MAX_LISTED)."""
        listed = self._listed
        return listed[flat] if listed is not None else value_at(self.search, flat)

    @cached_property
    def _listed(self) -> tuple[Any, ...] | None:
        size = math.prod(self._shape)
        return tuple(value_at(self.search, flat) for flat in range(size)) if size <= MAX_LISTED else None

    @cached_property
    def _cumulative(self) -> np.ndarray:
        """Tabulated: each answer's cumulative distribution (rows, answer size), as :meth:`Distribution.draw` has it."""
        with np.errstate(invalid="ignore", divide="ignore"):  # an impossible row (all 0) is never drawn from
            return cumulative_rows(self._tabulated[2])

    def batch(self, columns: Mapping[str, Any], likelihood: Likelihood | None = None) -> np.ndarray:
        """Answer N evidence rows at once: shape ``(N, |S1| * ... * |Sk|)``, row-major over the searched domains.

        :param columns: each Known variable's values (labels or numbers), a column of N each, converted here
            one column at a time.
        :param likelihood: soft evidence: per variable a weight vector for every row, or an (N, card) array.
        :returns: the answers, one row each.
        :raises EvidenceError: if a column is missing, its values are not in the domain, or the columns'
            lengths differ.
        :raises ImpossibleEvidence: at the first row whose evidence has probability zero (the row named).
        """
        self._check_names(columns)

        def evidence_of(row: int) -> dict[str, Value]:
            return {v.name: _item(np.asarray(columns[v.name]).reshape(-1)[row]) for v in self.known}

        if self._label_rows is not None and not likelihood:  # tabulated: labels straight to table rows
            flat = self._label_rows.rows([columns[name] for name in self._names])
            if flat is not None:
                return self._looked_up(flat, evidence_of)
        indices = {v.name: v.indices(columns[v.name]) for v in self.known}
        return self._batch(indices, likelihood, evidence_of)

    def batch_at(self, columns: Mapping[str, Any], likelihood: Likelihood | None = None) -> np.ndarray:
        """:meth:`batch` for evidence given as domain indices: an integer column per Known variable
        (no label lookup; each column's range is checked).

        :param columns: an integer column per Known variable.
        :param likelihood: soft evidence, as for :meth:`batch`.
        :returns: the answers, one row each.
        :raises EvidenceError: if a column is not integers, or an index is out of range.
        :raises ImpossibleEvidence: at the first row whose evidence has probability zero.
        """
        self._check_names(columns)
        indices = {}
        for var in self.known:
            column = np.asarray(columns[var.name])
            if column.dtype.kind not in "iu" or column.ndim != 1:
                raise EvidenceError(f"{self.text}: the indices of {var.name} must be a column of integers, "
                                    f"got {column.dtype} of shape {column.shape}")
            if column.size and (column.min() < 0 or column.max() >= var.card):
                bad = int(column[(column < 0) | (column >= var.card)][0])
                raise EvidenceError(f"{self.text}: index {bad} of {var.name} is not in 0..{var.card - 1}")
            indices[var.name] = column.astype(np.intp, copy=False)

        def evidence_of(row: int) -> dict[str, Value]:
            return {v.name: v.values[int(indices[v.name][row])] for v in self.known}

        return self._batch(indices, likelihood, evidence_of)

    def _batch(self, indices: dict[str, np.ndarray], likelihood: Likelihood | None,
               evidence_of: Callable[[int], dict[str, Value]]) -> np.ndarray:
        """The answers for index columns (checked): a table lookup when tabulated, else the plan on all rows."""
        lengths = {len(ix) for ix in indices.values()}
        soft = self._soft(likelihood, None) if likelihood else None  # validated once; row counts checked here
        if soft:
            lengths |= {len(w) for w in soft.values() if len(w) > 1}
        if len(lengths) > 1:
            raise EvidenceError(f"evidence columns have different lengths: {sorted(lengths)}")
        rows = lengths.pop() if lengths else 1
        if self._answers is not None and not likelihood:
            return self._looked_up(self._answers.rows_of(indices), evidence_of)
        log_probs = self._answer(indices, rows, evidence_of, soft)
        with np.errstate(under="ignore"):
            return np.exp(log_probs).reshape(rows, -1)

    def _looked_up(self, flat: np.ndarray, evidence_of: Callable[[int], dict[str, Value]]) -> np.ndarray:
        """The tabulated answers of table rows ``flat``; raises on the first impossible one."""
        answers = cast(AnswerTable, self._answers)  # tabulated: each caller made sure
        if not self._all_possible:
            impossible = np.flatnonzero(~answers.possible[flat])
            if impossible.size:
                row = int(impossible[0])
                raise ImpossibleEvidence(evidence_of(row), row if len(flat) > 1 else None)
        return answers.probs.take(flat, 0)  # take: a seventh of the time of fancy indexing rows

    def table(self, **bound: Value) -> ConditionalTable:
        """P(search | given, bound) for every configuration of the unbound known variables.

        :returns: the table.
        :raises EvidenceError: if a bound name is not a Known variable, or its value is not in its domain.
        :raises LimitError: if the table would not fit the budget.
        """
        self._check_subset(bound)
        given = tuple(v for v in self.known if v.name not in bound)
        count = 1
        for v in given:
            count *= v.card
        check(f"{self.text} for all {count:,} configurations of {' '.join(v.name for v in given)}",
              count * self.plan.answer_size, self.memory, "give values for more of the Known variables")
        count, columns = configurations(given)
        for var in self.known:
            if var.name in bound:
                columns[var.name] = np.full(count, var.index(bound[var.name]), dtype=np.intp)
        log_probs, possible = log_normalise(self.log_weights(columns, count))
        with np.errstate(under="ignore"):
            probs = np.exp(log_probs)
        known = {n: self.program.variable(n).values[self.program.variable(n).index(v)] for n, v in bound.items()}
        if not possible.any():
            raise ImpossibleEvidence(known)
        shape = tuple(v.card for v in given) + tuple(v.card for v in self.search)
        return ConditionalTable(given, self.search, probs.reshape(shape), possible.reshape(shape[: len(given)]), known)

    def best(self, likelihood: Likelihood | None = None, **evidence: Value) -> MostProbable:
        """The most probable configuration of the searched variables and P(it | evidence).

        Max-product elimination with the free variables summed out first (exact marginal MAP);
        the joint of the searched variables is never built. Ties go to the first configuration
        in the elimination's order.

        :param likelihood: soft evidence, ``{"Var": {"label": weight}}``.
        :returns: the configuration and its probability.
        :raises EvidenceError: if a Known value is missing or not in its domain.
        :raises ImpossibleEvidence: if the evidence has probability zero.
        """
        index = self._indices_of(evidence)
        known = {v.name: v.values[i] for v, i in zip(self.known, index)}
        columns = {v.name: i for v, i in zip(self.known, index)}
        soft = self._soft(likelihood, 1) if likelihood else None
        names = tuple(sorted(soft)) if soft else ()
        log_z = self._log_evidence(columns, soft, names)
        if not np.isfinite(log_z):
            raise ImpossibleEvidence(known)
        from .engine.backward import most_probable
        from .engine.execute import run_one

        compiled = self._compiled("max", names)
        top, records = run_one(compiled.bound, columns, soft)
        chosen = most_probable(compiled.plan, records, 1)
        values = {v.name: v.values[int(chosen[v.name][0])] for v in self.search}
        log_p = float(top.reshape(-1)[0]) - log_z
        return MostProbable(self.search, values, float(np.exp(log_p)), log_p, known)

    def sample(self, n: int, rng: np.random.Generator, likelihood: Likelihood | None = None,
               **evidence: Value) -> dict[str, np.ndarray]:
        """``n`` exact joint draws from P(search | evidence): name -> array of ``n`` values.

        Forward filtering (sum-product over the plan, keeping each searched variable's table),
        then backward sampling; the joint of the searched variables is never built.

        :param n: the number of draws.
        :param rng: the generator.
        :param likelihood: soft evidence, ``{"Var": {"label": weight}}``.
        :returns: one array of ``n`` values per searched variable, by name.
        :raises BprogError: if ``n`` is not a whole number within the limit, or ``rng`` is not a Generator.
        :raises EvidenceError: if a Known value is missing or not in its domain.
        :raises ImpossibleEvidence: if the evidence has probability zero.
        """
        n = draw_request(n, rng)
        index = self._indices_of(evidence)
        known = {v.name: v.values[i] for v, i in zip(self.known, index)}
        columns = {v.name: i for v, i in zip(self.known, index)}
        soft = self._soft(likelihood, 1) if likelihood else None
        names = tuple(sorted(soft)) if soft else ()
        compiled = self._compiled("sum", names)
        check(f"{n:,} draws of {self.text}", n * (len(self.search) + max(v.card for v in self.search)),
              self.memory, "draw fewer at a time")
        from .engine.backward import backward_sample
        from .engine.execute import run_one

        log_z, records = run_one(compiled.bound, columns, soft)
        if not np.isfinite(log_z.reshape(-1)[0]):
            raise ImpossibleEvidence(known)
        drawn = backward_sample(compiled.plan, records, compiled.bound.semiring, n, rng)
        return {v.name: _values_at(v, drawn[v.name]) for v in self.search}

    def log_weights(self, indices: dict[str, np.ndarray], rows: int,
                    soft: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """Unnormalised log-weights of the searched values for rows of evidence indices.

        :param indices: an index column per Known variable (checked by the caller).
        :param rows: the number of rows.
        :param soft: soft-evidence weights per variable, (1 or rows, card) each.
        :returns: the log-weights, shape (rows, searched configurations), in chunks within the budget.
        """
        from .engine.execute import run

        names = tuple(sorted(soft)) if soft else ()
        compiled = self._compiled("answer", names)
        step = rows_per_chunk(compiled.plan.largest, self.memory)
        if rows <= step:
            out, _ = run(compiled.bound, indices, rows, soft)
            return compiled.bound.semiring.to_log(out)
        parts = []
        for start in range(0, rows, step):
            part = {n: ix[start:start + step] for n, ix in indices.items()}
            part_soft = {n: w if len(w) == 1 else w[start:start + step] for n, w in soft.items()} if soft else None
            out, _ = run(compiled.bound, part, min(step, rows - start), part_soft)
            parts.append(compiled.bound.semiring.to_log(out))
        return np.concatenate(parts)

    def _log_evidence(self, columns: dict[str, int], soft: Mapping[str, np.ndarray] | None,
                      names: tuple[str, ...]) -> float:
        """log P(evidence): every other variable summed out (barren ones pruned away)."""
        from .engine.execute import run_one

        compiled = self._compiled("evidence", names)
        log_z, _ = run_one(compiled.bound, columns, soft)
        return float(compiled.bound.semiring.to_log(log_z).reshape(-1)[0])

    def _answer(self, indices: dict[str, np.ndarray], rows: int, evidence_of: Callable[[int], dict[str, Value]],
                soft: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """Normalised log-probabilities (rows, *search cards); raises on impossible rows."""
        log_probs, possible = log_normalise(self.log_weights(indices, rows, soft))
        bad = np.flatnonzero(~possible)
        if bad.size:
            row = int(bad[0])
            raise ImpossibleEvidence(evidence_of(row), row if rows > 1 else None)
        return log_probs

    def _distribution(self, log_probs: np.ndarray, known: dict[str, Value]) -> Distribution:
        with np.errstate(under="ignore"):
            probs = np.exp(log_probs)
        return Distribution(self.search, probs, known, log_probs)

    # -- evidence ------------------------------------------------------------
    def _indices_of(self, evidence: Mapping[str, Value]) -> list[int]:
        """Domain indices of the Known values: dict lookups on the common path, full checks otherwise."""
        if len(evidence) != len(self.known):
            self._check_names(evidence)
        try:
            values = [evidence[name] for name in self._names]
        except KeyError:
            self._check_names(evidence)
            raise
        index = [lookup(x) for lookup, x in zip(self._lookups, values)]
        if None in index or bool in map(type, values):  # a value to convert (or refuse), or True/False (not 1/0)
            return [v.index(x) for v, x in zip(self.known, values)]
        return cast("list[int]", index)  # no None in it

    def _soft(self, likelihood: Likelihood, rows: int | None) -> dict[str, np.ndarray]:
        """Soft evidence as weight rows (1 or ``rows``, card) per variable, validated."""
        if not isinstance(likelihood, Mapping):
            raise EvidenceError("likelihood: expected a mapping of variable names to weights, e.g. "
                                "{'Var': {'a': 0.8, 'b': 0.2}}")
        known = {v.name for v in self.known}
        out = {}
        for name, weights in likelihood.items():
            var = self.program.variable(name)
            if name in known:
                raise EvidenceError(f"likelihood for {name}: {name} is hard evidence in {self.text}; "
                                    "a variable takes a value or a likelihood, not both")
            out[name] = soft_weights(var, weights, rows)
        return out

    def _check_names(self, given: Mapping[str, Any]) -> None:
        if given.keys() == self._name_set:  # the common case, in one comparison
            return
        expected = {v.name for v in self.known}
        missing = sorted(expected - set(given))
        extra = sorted(set(given) - expected)
        if missing:
            raise EvidenceError(f"{self.text}: missing evidence for {', '.join(missing)}")
        if extra:
            raise EvidenceError(f"{self.text}: {', '.join(extra)} not known in this question; known: {', '.join(sorted(expected)) or '(none)'}")

    def _check_subset(self, given: Mapping[str, Any]) -> None:
        extra = sorted(set(given) - {v.name for v in self.known})
        if extra:
            raise EvidenceError(f"{self.text}: {', '.join(extra)} not known in this question")


def draw_request(n: Any, rng: Any) -> int:
    """``n`` as a draw count, after checking it and the generator (one clear error for each)."""
    if not isinstance(rng, np.random.Generator):
        raise BprogError("sampling needs rng=numpy.random.default_rng(seed) (a numpy.random.Generator)")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= MAX_DRAWS:
        raise BprogError(f"sampling: the number of draws must be a whole number from 1 to {MAX_DRAWS:,}, got {n!r:.40}")
    return int(n)


def soft_weights(var: Variable, weights: Any, rows: int | None = None) -> np.ndarray:
    """Validated soft-evidence weights for ``var``: an array (1 or rows, card), finite, >= 0, no row all zero.

    ``weights`` is ``{value: weight}`` (values left out weigh 0), a sequence of ``card`` weights,
    or (for a batch of ``rows``) an array (rows, card).
    """
    if isinstance(weights, Mapping):
        arr: np.ndarray = np.zeros(var.card)
        for value, w in weights.items():
            arr[var.index(value)] = _weight(var, w)
        arr = arr[None, :]
    else:
        try:
            arr = np.array(weights, dtype=float)
        except (TypeError, ValueError):
            raise EvidenceError(f"likelihood for {var.name}: expected {{value: weight}} or {var.card} "
                                f"numbers, got {weights!r:.80}") from None
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != var.card or (rows is not None and arr.shape[0] not in (1, rows)):
            want = f"{var.card} weights" + (f" (or a ({rows}, {var.card}) array)" if rows and rows > 1 else "")
            raise EvidenceError(f"likelihood for {var.name}: expected {want}, got shape {arr.shape}")
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise EvidenceError(f"likelihood for {var.name}: weights must be finite and non-negative")
    if (arr.sum(axis=1) == 0).any():
        raise EvidenceError(f"likelihood for {var.name}: the weights are all zero"
                            + (f" (row {int(np.flatnonzero(arr.sum(axis=1) == 0)[0])})" if len(arr) > 1 else ""))
    return arr


def _weight(var: Variable, w: Any) -> float:
    if isinstance(w, bool) or not isinstance(w, (int, float, np.integer, np.floating)):
        raise EvidenceError(f"likelihood for {var.name}: a weight must be a number, got {w!r:.40}")
    return float(w)


def explain_plan(planned: Plan, program: "Program") -> str:
    def names(vs: Sequence[str]) -> str:
        return " ".join(vs) or "-"

    pruned = ", ".join(program.terms[i].scope.text() for i in planned.pruned)
    return "\n".join([
        f"search: {names(planned.search)}",
        f"known:  {names(planned.known)}",
        f"free:   {names(planned.free)}",
        f"pruned terms (barren, or cut off from the search by the evidence): {pruned or '-'}",
        f"elimination order: {names(planned.order)}",
        f"steps: {len(planned.steps)}",
        f"largest intermediate table: {planned.largest} entries",
        f"cost per evidence row: about {planned.cost} operations",
    ])


def _values_at(var: Variable, indices: np.ndarray) -> np.ndarray:
    return np.asarray(var.values, dtype=object if not var.numeric else None)[indices]


def _item(value: Any) -> Any:
    return value.item() if hasattr(value, "item") else value
