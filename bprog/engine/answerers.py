"""The answerers: one per way of answering a question, and the one rule (:func:`choose`) that picks them.

Every answerer takes evidence as checked domain indices (:mod:`bprog.engine.evidence`) and gives
:class:`~bprog.distribution.Distribution` answers (or, for rows, their probabilities):

* :class:`TablesOnce` — one answer straight from the model's tables (:mod:`bprog.engine.once`): nothing bound,
  nothing compiled;
* :class:`RowAnswerer` — the bound answer plan compiled into a row program (:mod:`bprog.engine.rows`): a few
  numpy calls a row;
* :class:`Tabulated` — every answer computed once (:mod:`bprog.engine.tabulate`), then one lookup a row;
* :class:`Executor` — the bound plan run on all rows at once under its semiring (:mod:`bprog.engine.execute`):
  batches, and soft evidence;
* :class:`Approximate` — loopy belief propagation or sampling (:mod:`bprog.engine.approximate`).

:func:`choose` is the rule, decided once per question and occasion (never per call):

1. soft evidence (``likelihood=``): the executor, for one row or many;
2. ``tabulate=True``: tabulated, the table built when the question is compiled;
3. the first call: from the tables once when the plan is small enough (:func:`~bprog.engine.once.runs_once`)
   and linear or mixed space allowed (not ``log_space``), else the row program: so the first call on the
   default path costs what it costs with ``tabulate=False``;
4. reuse — a second call, a batch (but a first batch of fewer rows than the table has: the executor answers
   it, and the table waits for the next reuse), ``draw_at`` / ``best_at``, or reading ``answers``: with the
   default ``tabulate`` (None), tabulated when the table is small (:data:`~bprog.engine.tabulate.MAX_ENTRIES`
   answers, within the budget) and cheap to build (:data:`~bprog.engine.tabulate.MAX_WORK` additions);
5. otherwise the row program for calls and the executor for batches.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import TYPE_CHECKING, Callable, Literal, Mapping, Protocol, Sequence

import numpy as np

from ..distribution import Distribution, value_at
from ..errors import ImpossibleEvidence
from ..logspace import log_normalise
from ..variables import Value, Variable
from .budget import check, table_bytes
from .compiler import Compiler
from .evidence import EvidenceReader
from .model import Model
from .once import answer_once, mixed_answer_once, runs_once
from .semiring import LINEAR
from .tabulate import MAX_ENTRIES, MAX_WORK, AnswerTable, tabulate

if TYPE_CHECKING:
    from .labels import LabelRows
    from .rows import RowProgram

Kind = Literal["tables once", "row program", "tabulated", "executor"]
Occasion = Literal["first call", "reuse", "batch", "small first batch", "soft evidence"]
TABLES_ONCE: Kind = "tables once"
ROW_PROGRAM: Kind = "row program"
TABULATED: Kind = "tabulated"
EXECUTOR: Kind = "executor"
_add, _maximum = np.add.reduce, np.maximum.reduce  # without the array methods' Python wrappers
MAX_LISTED = 1 << 12  # answers up to this size list their values once (draw_at, best_at)


def choose(compiler: Compiler, tabulate: bool | None, occasion: Occasion) -> Kind:
    """Which answerer answers a question on ``occasion`` (the rule of the module's docstring, in order)."""
    if occasion == "soft evidence":
        return EXECUTOR
    if tabulate:
        return TABULATED
    if occasion == "first call":
        return TABLES_ONCE if compiler.fits and not compiler.log_space and runs_once(compiler.plan) else ROW_PROGRAM
    if occasion != "small first batch" and tabulate is None and tabulates(compiler):
        return TABULATED
    return ROW_PROGRAM if occasion == "reuse" else EXECUTOR


def describe(compiler: Compiler, tabulate: bool | None) -> str:
    """The rule's choices for a question, in words (a Question's repr and explain say them)."""
    occasions: tuple[Occasion, ...] = ("first call", "reuse", "batch", "small first batch")
    kinds = [choose(compiler, tabulate, occasion) for occasion in occasions]
    small = f" (a first batch of fewer rows than the table's: {kinds[3]})" if kinds[3] != kinds[2] else ""
    return f"first call {kinds[0]}, then {kinds[1]}, batches {kinds[2]}{small}, soft evidence {EXECUTOR}"


def tabulates(compiler: Compiler) -> bool:
    """Whether the default tabulates on reuse: a small table, within the budget, cheap to build (the joint's plan,
    which may build it cheaper, is planned only when the answer plan on every configuration costs too much)."""
    planned = compiler.plan
    entries = planned.configurations * planned.answer_size
    return (entries <= MAX_ENTRIES and compiler.fits and table_bytes(entries) <= compiler.memory
            and (compiler.row_by_row_work <= MAX_WORK or compiler.tabulation_work() <= MAX_WORK))


class Answerer(Protocol):
    """Answers one row of evidence, given as checked domain indices in the question's Known order."""

    kind: Kind

    def at(self, index: Sequence[int]) -> Distribution:
        """The answer."""


class Normaliser:
    """Answers from unnormalised weights (probabilities, or logs), raising on impossible evidence."""

    __slots__ = ("search", "known", "evidence", "shape")  # (slots: what a call reads, in the object itself)

    def __init__(self, search: tuple[Variable, ...], evidence: EvidenceReader) -> None:
        self.search, self.known, self.evidence = search, evidence.known, evidence
        self.shape = tuple(v.card for v in search)

    def distribution(self, weights: np.ndarray, log: bool, index: Sequence[int]) -> Distribution:
        """One answer from its unnormalised weights."""
        probs, log_weights = self.probabilities(weights, log, index)
        return Distribution(self.search, probs, evidence=(self.known, index), log_weights=log_weights)

    def probabilities(self, weights: np.ndarray, log: bool,
                      index: Sequence[int]) -> tuple[np.ndarray, tuple[np.ndarray, float] | None]:
        """The probabilities of one answer, and in log space (shifted log-weights, log of their total)."""
        if not log:
            total = _add(weights, axis=None)
            if not total > 0:
                raise ImpossibleEvidence(self.evidence.values(index))
            return weights / total, None
        top = _maximum(weights, axis=None)
        if top == -np.inf:
            raise ImpossibleEvidence(self.evidence.values(index))
        shifted = weights - top
        probs = np.exp(shifted)
        total = float(_add(probs, axis=None))
        probs /= total
        return probs, (shifted, math.log(total))

    def rows(self, log_weights: np.ndarray, evidence_of: Callable[[int], dict[str, Value]]) -> np.ndarray:
        """Rows of answers (rows, searched size) from their log-weights; raises on the first impossible row."""
        log_probs, possible = log_normalise(log_weights)
        bad = np.flatnonzero(~possible)
        if bad.size:
            raise ImpossibleEvidence(evidence_of(int(bad[0])), int(bad[0]) if len(log_probs) > 1 else None)
        with np.errstate(under="ignore"):
            return np.exp(log_probs).reshape(len(log_probs), -1)


class TablesOnce:
    """One answer from the model's tables, each sliced by the evidence, one einsum a step (nothing compiled)."""

    kind: Kind = TABLES_ONCE

    def __init__(self, compiler: Compiler, normaliser: Normaliser) -> None:
        self.compiler, self.normaliser = compiler, normaliser

    def weights(self, index: Sequence[int]) -> tuple[np.ndarray, bool]:
        """The unnormalised answer, and whether it is in logs (where linear space could underflow)."""
        compiler = self.compiler
        planned, terms, shapes = compiler.plan, compiler.model.tables, compiler.model.term_shapes
        linear, evidence = (lambda i: terms.encoded(i, LINEAR)), dict(zip(compiler.known, index))
        if compiler.cannot_underflow(planned):
            return answer_once(planned, linear, shapes, evidence), False
        return mixed_answer_once(planned, linear, terms.log, terms.smallest, shapes, evidence), True

    def at(self, index: Sequence[int]) -> Distribution:
        return self.normaliser.distribution(*self.weights(index), index)


class RowAnswerer:
    """The bound answer plan compiled for one row of indices (compiled when made; raises over the budget)."""

    kind: Kind = ROW_PROGRAM
    __slots__ = ("program", "normaliser", "_log", "_search", "_known")

    def __init__(self, compiler: Compiler, normaliser: Normaliser) -> None:
        from .rows import compile_row  # compiled on reuse: a question asked once never imports it

        self.program: RowProgram = compile_row(compiler.compiled(None).bound, list(compiler.known))
        self.normaliser, self._log = normaliser, self.program.log
        self._search, self._known = normaliser.search, normaliser.known

    def at(self, index: Sequence[int]) -> Distribution:
        weights = self.program(index)
        if not self._log:  # the common case inline (a question's call is a few microseconds)
            total = _add(weights, axis=None)
            if total > 0:
                return Distribution.exact(self._search, weights / total, (self._known, index))
        return self.normaliser.distribution(weights, self._log, index)

    def probabilities(self, index: Sequence[int]) -> np.ndarray:
        """The answer's probabilities (no Distribution built)."""
        return self.normaliser.probabilities(self.program(index), self._log, index)[0]


class Tabulated:
    """Every answer computed once, for every Known configuration; an answer is then a lookup."""

    kind: Kind = TABULATED
    __slots__ = ("table", "_strides", "_possible", "_probs", "_log_probs", "_all_possible", "labels", "normaliser",
                 "_search", "_known", "_cumulative")

    def __init__(self, compiler: Compiler, normaliser: Normaliser) -> None:
        planned, known = compiler.plan, normaliser.known
        check(f"{compiler.text}, tabulated for all {planned.configurations:,} Known configurations",
              planned.configurations * planned.answer_size, compiler.memory, "ask with tabulate=False")
        self.table: AnswerTable = tabulate(known, compiler.every_log_weight(known))
        rows = (len(self.table.probs),) + normaliser.shape  # every answer already shaped: a lookup is one view
        self._strides, self._possible = self.table.strides, self.table.possible.tolist()
        self._probs, self._log_probs = self.table.probs.reshape(rows), self.table.log_probs.reshape(rows)
        self._all_possible = bool(self.table.possible.all())
        from .labels import LabelRows

        self.labels: LabelRows | None = LabelRows.of(known, self.table.strides)  # labels straight to rows
        self.normaliser, self._search, self._known = normaliser, normaliser.search, known
        self._cumulative: np.ndarray | None = None

    def row(self, index: Sequence[int]) -> int:
        """The table row of checked indices; raises if that evidence is impossible."""
        row = 0
        for i, stride in zip(index, self._strides):
            row += i * stride
        if not self._possible[row]:
            raise ImpossibleEvidence(self.normaliser.evidence.values(index))
        return row

    def at(self, index: Sequence[int]) -> Distribution:
        row = self.row(index)
        return Distribution.exact(self._search, self._probs[row], (self._known, index), self._log_probs[row])

    def probabilities(self, index: Sequence[int]) -> np.ndarray:
        return self._probs[self.row(index)]

    def cumulative(self, index: Sequence[int]) -> np.ndarray:
        """The answer's cumulative distribution (every answer's computed once, as Distribution.draw has it)."""
        if self._cumulative is None:
            from ..distribution import cumulative_rows

            with np.errstate(invalid="ignore", divide="ignore"):  # an impossible row (all 0) is never drawn from
                self._cumulative = cumulative_rows(self._probs)
        return self._cumulative[self.row(index)]

    def rows(self, flat: np.ndarray, evidence_of: Callable[[int], dict[str, Value]]) -> np.ndarray:
        """The answers of table rows ``flat``; raises on the first impossible one."""
        if not self._all_possible:
            impossible = np.flatnonzero(~self.table.possible[flat])
            if impossible.size:
                row = int(impossible[0])
                raise ImpossibleEvidence(evidence_of(row), row if len(flat) > 1 else None)
        return self.table.probs.take(flat, 0)  # take: a seventh of the time of fancy indexing rows


class Executor:
    """The bound plan run on rows of evidence under its semiring (:mod:`bprog.engine.execute`): batches and soft
    evidence."""

    kind: Kind = EXECUTOR

    def __init__(self, compiler: Compiler, normaliser: Normaliser) -> None:
        self.compiler, self.normaliser = compiler, normaliser

    def at_soft(self, index: Sequence[int], soft: Mapping[str, np.ndarray]) -> Distribution:
        """One answer with soft evidence (weights (1, card) per variable)."""
        from .execute import run_one

        compiled = self.compiler.compiled(None, tuple(sorted(soft)))
        out, _ = run_one(compiled.bound, dict(zip(self.compiler.known, index)), soft)
        return self.normaliser.distribution(out[0].reshape(self.normaliser.shape), compiled.bound.semiring.log, index)

    def rows(self, indices: Mapping[str, np.ndarray], count: int, soft: Mapping[str, np.ndarray] | None,
             evidence_of: Callable[[int], dict[str, Value]]) -> np.ndarray:
        """The answers (count, searched size) of rows of evidence indices; raises on the first impossible row."""
        return self.normaliser.rows(self.compiler.log_weights(indices, count, soft), evidence_of)


class Approximate:
    """An approximate answer (``method`` one of :data:`bprog.engine.approximate.METHODS`) on the model's terms."""

    def __init__(self, model: Model, search: tuple[Variable, ...], method: str, samples: int | None,
                 rng: np.random.Generator | None) -> None:
        self.model, self.search, self.method, self.samples, self.rng = model, search, method, samples, rng

    def answer(self, evidence: Mapping[str, int], soft: Mapping[str, np.ndarray],
               known: dict[str, Value]) -> Distribution:
        """P(search | evidence, soft) by the method, in a Distribution that says how good it is."""
        from .approximate import approximate

        try:
            result = approximate(self.model.variables, self.model.terms, [v.name for v in self.search], evidence,
                                 soft, method=self.method, samples=self.samples, rng=self.rng)
        except ImpossibleEvidence:
            raise ImpossibleEvidence(known) from None  # named by values, not indices
        return Distribution(self.search, result.probs, known, method=self.method, stderr=result.stderr,
                            converged=result.converged, change=result.change, samples=result.samples,
                            effective_samples=result.effective_samples)


Answer = Callable[[Sequence[int]], Distribution]
Reusable = RowAnswerer | Tabulated  # the answerers of reuse: they also give one answer's probabilities


class Schedule:
    """A question's answerers as :func:`choose` installs them: :attr:`at` answers its next call.

    The first call's answerer puts the reuse answerer in its place (built on the second call: the row
    program compiled, or the table of every answer built); a batch or a reading of the answers that builds
    the table puts its lookup there too. So a call never asks the rule: it calls :attr:`at`.
    """

    __slots__ = ("compiler", "normaliser", "tabulate", "rows", "tabulated", "reused", "batched", "batch_kind",
                 "executor", "at", "__dict__")  # (__dict__: the values listed once)

    def __init__(self, compiler: Compiler, normaliser: Normaliser, tabulate: bool | None) -> None:
        self.compiler, self.normaliser, self.tabulate = compiler, normaliser, tabulate
        self.rows: RowAnswerer | None = None  # the row program, compiled when first needed
        self.tabulated: Tabulated | None = None  # every answer, built when first needed
        self.reused: Reusable | None = None  # the answerer of reuse (one of the two above), once chosen
        self.batched = False  # whether a batch (without soft evidence) was asked
        self.batch_kind: Kind | None = None  # the answerer of the batches after the first, once decided
        self.executor: Executor | None = None
        self.at: Answer = self._first_call
        if choose(compiler, tabulate, "first call") == TABULATED:
            self.at = self.reusable().at

    def _first_call(self, index: Sequence[int]) -> Distribution:
        self.at = self._reuse
        if choose(self.compiler, self.tabulate, "first call") == TABLES_ONCE:
            return TablesOnce(self.compiler, self.normaliser).at(index)
        return self.reusable("first call").at(index)  # (the row program)

    def _reuse(self, index: Sequence[int]) -> Distribution:
        self.at = self.reusable().at
        return self.at(index)

    def reusable(self, occasion: Occasion = "reuse") -> Reusable:
        """The answerer of reuse: tabulated (built once) or the row program (compiled once); also the first
        call's when that is the row program."""
        if occasion == "reuse" and self.reused is not None:
            return self.reused
        found: Reusable
        if choose(self.compiler, self.tabulate, occasion) == TABULATED:
            found = self._table()
        else:
            if self.rows is None:
                self.rows = RowAnswerer(self.compiler, self.normaliser)
            found = self.rows
        if occasion == "reuse":
            self.reused = found
        return found

    def for_rows(self, soft: bool, rows: int) -> Tabulated | Executor:
        """The answerer of a batch of ``rows`` (``soft``: with soft evidence): tabulated (built once) or the
        executor; a first batch of fewer rows than the table has does not pay for the table."""
        if not soft and self.tabulated is not None:  # the table answers every batch once it is built
            return self.tabulated
        if not soft and self.batched:  # a later batch: decided once, on the second
            if self.batch_kind is None:
                self.batch_kind = choose(self.compiler, self.tabulate, "batch")
            return self._table() if self.batch_kind == TABULATED else self._executor()
        occasion: Occasion = "soft evidence" if soft else "batch"
        if not soft and rows < self.compiler.plan.configurations:
            occasion = "small first batch"
        self.batched = self.batched or not soft
        return self._table() if choose(self.compiler, self.tabulate, occasion) == TABULATED else self._executor()

    def _executor(self) -> Executor:
        if self.executor is None:
            self.executor = Executor(self.compiler, self.normaliser)
        return self.executor

    def _table(self) -> Tabulated:
        if self.tabulated is None:
            self.tabulated = Tabulated(self.compiler, self.normaliser)
            self.at = self.tabulated.at  # every call from now on is a lookup
        return self.tabulated

    def table(self) -> AnswerTable | None:
        """Every answer, if the rule tabulates (reading them is a reuse: the table is built now)."""
        if self.tabulated is None and choose(self.compiler, self.tabulate, "reuse") == TABULATED:
            self._table()
        return self.tabulated.table if self.tabulated is not None else None

    def describe(self) -> str:
        """The rule's choices in words, and whether the table is built."""
        return describe(self.compiler, self.tabulate) + ("; tabulated now" if self.tabulated is not None else "")

    def value_at(self, flat: int) -> Value | tuple[Value, ...]:
        """The searched value at a flat index of the answer (listed once for an answer of up to MAX_LISTED)."""
        listed = self._listed
        return listed[flat] if listed is not None else value_at(self.normaliser.search, flat)

    @cached_property
    def _listed(self) -> tuple[Value | tuple[Value, ...], ...] | None:
        size = self.compiler.plan.answer_size
        search = self.normaliser.search
        return tuple(value_at(search, flat) for flat in range(size)) if size <= MAX_LISTED else None
