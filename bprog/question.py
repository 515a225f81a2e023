"""A compiled question: P(search | known), planned once, answered by the engine's answerers.

``Question`` is a facade. The engine compiles it against the program's :class:`~bprog.engine.model.Model`
(:mod:`bprog.engine.compiler`: planned from structure, checked against the memory budget, bound to the tables
under a semiring), reads and checks its evidence (:mod:`bprog.engine.evidence`), and answers it with the
answerer its rule picks for each occasion (:func:`bprog.engine.answerers.choose`): the first call from the
tables, later calls by the row program or a table of every answer, batches and soft evidence by the
executor. The most probable configuration (:meth:`Question.best`) and exact joint samples
(:meth:`Question.sample`) come from a plan that also eliminates the searched variables, by max-product or
sum-product with a backward pass, so neither ever builds the joint of the searched variables.
"""

from __future__ import annotations

from functools import cached_property
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

from .distribution import ConditionalTable, Distribution, MostProbable, cumulative
from .engine.answerers import Executor, Normaliser, Schedule, Tabulated
from .engine.budget import parse_memory, show_bytes, table_bytes
from .engine.compiler import Compiler
from .engine.configurations import conditional_table, draws, most_probable
from .engine.evidence import EvidenceReader, Likelihood, draw_request, soft_weights
from .engine.plan import Plan
from .engine.tabulate import AnswerTable
from .errors import BprogError, QuestionError
from .variables import Value, Variable

if TYPE_CHECKING:
    from .program import Program

__all__ = ["Question", "draw_request", "soft_weights", "explain_plan"]


class Question:
    """P(search | known), compiled once; evidence values arrive at each call."""

    def __init__(self, program: "Program", search: Sequence[str], known: Sequence[str],
                 tabulate: bool | None = None, log_space: bool = False, memory: int | str | None = None) -> None:
        """A compiled question; :meth:`Program.question` makes one (and keeps the most recent).

        :param program: the program asked.
        :param search: the searched variables' names (at least one).
        :param known: the Known variables' names; their values arrive at each call.
        :param tabulate: True tabulates every answer now, False never; None (default) tabulates on reuse (a
            second call, a batch) when the table is small (see :func:`bprog.engine.answerers.choose`).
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
        self.memory = parse_memory(program.memory if memory is None else memory)
        program.model.check_tables(self.text, search + known, self.memory)  # before planning reads any table
        self._evidence = EvidenceReader(self.known, program.variable, self.text)
        self._compiler = Compiler(program.model, search, known, self.memory, log_space, self.text)
        if self._compiler.fits:  # a term that cannot be used fails here, not on the first call; over the
            self._compiler.read_terms(self.plan)  # budget, answering is refused while best() and sample() may fit
        self._schedule = Schedule(self._compiler, Normaliser(self.search, self._evidence), tabulate)

    @property
    def plan(self) -> Plan:
        """The plan of the answers (structure only)."""
        return self._compiler.plan

    @property
    def answers(self) -> AnswerTable | None:
        """Every answer, if tabulated (``tabulate=True``, or by default a small table: reading it is a reuse)."""
        return self._schedule.table()

    @property
    def linear(self) -> bool:
        """True when answers are computed in linear space (a bound proves they cannot underflow)."""
        return self._compiler.linear

    @cached_property
    def text(self) -> str:
        """The question as text: ``P(Rain | Wet)``."""
        s = " ".join(v.name for v in self.search)
        k = " ".join(v.name for v in self.known)
        return f"P({s} | {k})" if k else f"P({s})"

    def __repr__(self) -> str:
        return f"<Question {self.text}: {self._schedule.describe()}>"

    def _repr_html_(self) -> str:
        """Its explanation (the plan), for notebooks."""
        from .html import text_html

        return text_html(self.text, self.explain())

    def explain(self) -> str:
        """The plan, in words: what is searched, known and summed out, the pruned terms, the elimination order,
        its cost, and how it executes (``bprog ask --explain`` prints it).

        :returns: the explanation, one fact a line.
        """
        if table_bytes(self.plan.largest) > self.memory:
            space = f"refused: over the memory budget of {show_bytes(self.memory)} (best and sample may still fit)"
        else:
            space = "linear space (cannot underflow), one einsum per step" if self.linear else "log space"
        return explain_plan(self.plan, self.program) + f"\nstrategy: {self._schedule.describe()}\nexecution: {space}"

    # -- answering -----------------------------------------------------------
    def __call__(self, likelihood: Likelihood | None = None, **evidence: Value) -> Distribution:
        index = self._evidence.indices_of(evidence)
        if likelihood:
            return Executor(self._compiler, self._schedule.normaliser).at_soft(index, self._evidence.soft(likelihood, 1))
        return self._schedule.at(index)

    def index_of(self, **evidence: Value) -> tuple[int, ...]:
        """The domain indices of the Known values, in the question's Known order (for :meth:`at`).

        :returns: the indices.
        :raises EvidenceError: if a Known value is missing, unknown, or not in its domain.
        """
        return tuple(self._evidence.indices_of(evidence))

    def index_array(self, evidence: Mapping[str, Value]) -> np.ndarray:
        """The domain indices of the Known values as one ``intp`` array, for :meth:`at`, :meth:`draw_at` and
        :meth:`best_at`, which check an array in one comparison (a control loop's lookup).

        When every Known variable is a range of consecutive integers and every value a Python int, each index is
        the value less its range's lowest, in one vectorised step, and a value outside its domain is refused
        where the index is used; otherwise the values are looked up and checked as :meth:`index_of` does.

        :param evidence: a value for each Known variable, by name.
        :returns: the indices, in the question's Known order.
        :raises EvidenceError: if a value is looked up and is missing, unknown, or not in its domain.
        """
        return self._evidence.index_array(evidence)

    def at(self, index: Sequence[int] | np.ndarray) -> Distribution:
        """The answer for evidence given as domain indices, one per Known variable in order (see :meth:`index_of`).

        The fast path for a caller that already holds indices: no label lookup, no dict per call.

        :param index: one domain index per Known variable, in order (a list, tuple or intp array).
        :returns: the answer.
        :raises EvidenceError: if an index is out of its variable's range, or there are not as many as Known
            variables.
        :raises ImpossibleEvidence: if that evidence has probability zero.
        """
        return self._schedule.at(tuple(self._evidence.checked(index)))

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
        index = self._evidence.checked(index)
        answerer = self._schedule.reused or self._schedule.reusable()
        cdf = answerer.cumulative(index) if isinstance(answerer, Tabulated) else cumulative(answerer.probabilities(index))
        return self._schedule.value_at(int(cdf.searchsorted(rng.random(), "right")))

    def best_at(self, index: Sequence[int] | np.ndarray) -> Value | tuple[Value, ...]:
        """The most probable value of the answer for evidence indices, first on ties: ``q.at(index).best()``.

        Not :meth:`best`, which maximises by max-product elimination and also gives the probability.

        :param index: one domain index per Known variable, in order.
        :returns: the value.
        :raises EvidenceError: if an index is out of its variable's range, or there are not as many as Known
            variables.
        :raises ImpossibleEvidence: if that evidence has probability zero.
        """
        index = self._evidence.checked(index)
        answerer = self._schedule.reused or self._schedule.reusable()
        return self._schedule.value_at(int(np.argmax(answerer.probabilities(index))))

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
        self._evidence.check_names(columns)

        def evidence_of(row: int) -> dict[str, Value]:
            return {v.name: _item(np.asarray(columns[v.name]).reshape(-1)[row]) for v in self.known}

        answerer = None if likelihood else self._schedule.for_rows(False, _rows(columns, self.known))
        if isinstance(answerer, Tabulated) and answerer.labels is not None:  # labels straight to table rows
            flat = answerer.labels.rows([columns[v.name] for v in self.known])
            if flat is not None:
                return answerer.rows(flat, evidence_of)
        indices = {v.name: v.indices(columns[v.name]) for v in self.known}
        return self._batch(indices, likelihood, evidence_of, answerer)

    def batch_at(self, columns: Mapping[str, Any], likelihood: Likelihood | None = None) -> np.ndarray:
        """:meth:`batch` for evidence given as domain indices: an integer column per Known variable
        (no label lookup; each column's range is checked).

        :param columns: an integer column per Known variable.
        :param likelihood: soft evidence, as for :meth:`batch`.
        :returns: the answers, one row each.
        :raises EvidenceError: if a column is not integers, or an index is out of range.
        :raises ImpossibleEvidence: at the first row whose evidence has probability zero.
        """
        indices = self._evidence.index_columns(columns)

        def evidence_of(row: int) -> dict[str, Value]:
            return {v.name: v.values[int(indices[v.name][row])] for v in self.known}

        return self._batch(indices, likelihood, evidence_of)

    def _batch(self, indices: dict[str, np.ndarray], likelihood: Likelihood | None,
               evidence_of: Callable[[int], dict[str, Value]], answerer: Tabulated | Executor | None = None) -> np.ndarray:
        """The answers for index columns (checked): a table lookup when tabulated, else the plan on all rows."""
        soft = self._evidence.soft(likelihood, None) if likelihood else None  # validated once; rows checked here
        rows = self._evidence.row_count(indices, soft)
        answerer = answerer or self._schedule.for_rows(bool(soft), rows)
        if isinstance(answerer, Tabulated):
            return answerer.rows(answerer.table.rows_of(indices), evidence_of)
        return answerer.rows(indices, rows, soft, evidence_of)

    def table(self, **bound: Value) -> ConditionalTable:
        """P(search | given, bound) for every configuration of the unbound known variables.

        :returns: the table.
        :raises EvidenceError: if a bound name is not a Known variable, or its value is not in its domain.
        :raises LimitError: if the table would not fit the budget.
        """
        return conditional_table(self._compiler, self._evidence, self.search, bound)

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
        soft = self._evidence.soft(likelihood, 1) if likelihood else None
        return most_probable(self._compiler, self._evidence, self.search, self._evidence.indices_of(evidence), soft)

    def sample(self, n: int, rng: np.random.Generator, likelihood: Likelihood | None = None,
               **evidence: Value) -> dict[str, np.ndarray]:
        """``n`` exact joint draws from P(search | evidence): name -> array of ``n`` values.

        Forward filtering (sum-product over the plan, keeping each searched variable's table),
        then backward sampling; the joint of the searched variables is never built.

        :param n: the number of draws (0 gives empty arrays).
        :param rng: the generator.
        :param likelihood: soft evidence, ``{"Var": {"label": weight}}``.
        :returns: one array of ``n`` values per searched variable, by name.
        :raises BprogError: if ``n`` is not a whole number within the limit, or ``rng`` is not a Generator.
        :raises EvidenceError: if a Known value is missing or not in its domain.
        :raises ImpossibleEvidence: if the evidence has probability zero.
        """
        n = draw_request(n, rng)
        index = self._evidence.indices_of(evidence)
        soft = self._evidence.soft(likelihood, 1) if likelihood else None
        return draws(self._compiler, self._evidence, self.search, index, soft, n, rng)

    def log_weights(self, indices: dict[str, np.ndarray], rows: int,
                    soft: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """Unnormalised log-weights of the searched values for rows of evidence indices.

        :param indices: an index column per Known variable (checked by the caller).
        :param rows: the number of rows.
        :param soft: soft-evidence weights per variable, (1 or rows, card) each.
        :returns: the log-weights, shape (rows, searched configurations), in chunks within the budget.
        """
        return self._compiler.log_weights(indices, rows, soft)

    def log_evidence(self, indices: dict[str, np.ndarray], rows: int) -> np.ndarray:
        """log P(known = row) for rows of Known indices (every other variable summed out), shape (rows,).

        :param indices: each Known variable's domain indices, one per row, by name.
        :param rows: how many rows.
        :returns: the log-probabilities of the rows' evidence, shape (rows,).
        """
        return self._compiler.log_evidence_rows(indices, rows)


def explain_plan(planned: Plan, program: "Program") -> str:
    """A plan in words, one fact a line (what :meth:`Question.explain` starts with)."""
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


def _rows(columns: Mapping[str, Any], known: tuple[Variable, ...]) -> int:
    """How many rows a batch's columns hold, as its first column says (0 if that has no length)."""
    try:
        return len(columns[known[0].name]) if known else 1
    except TypeError:
        return 0


def _item(value: Any) -> Any:
    return value.item() if hasattr(value, "item") else value
