"""Learning the terms of a program: a :class:`Learning` accumulates, ``finalize`` gives a new program.

::

    learned = bprog.learn(program, "log.csv")            # one shot
    session = bprog.learning(program)                    # or in chunks
    for chunk in bprog.iter_csv("big.csv"):
        session = session.update(chunk)
    learned = session.finalize()

The input program is never changed. A term whose ``learn`` settings include
``lagged`` receives the time series and builds its records itself.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Sequence

from ..data import DataLike, as_data
from ..errors import BprogError, DataError, QuestionError
from ..syntax import parse_term
from .fit import TermLearner, accumulate, config_of, learner_for
from .forms import Unlearned

if TYPE_CHECKING:
    from ..program import Program


@dataclass(frozen=True, eq=False)
class TermLearning:
    index: int
    learner: TermLearner
    stats: Any
    sources: tuple[str, ...] = ()


@dataclass(frozen=True, eq=False)
class Learning:
    """Sufficient statistics of the chosen terms of ``program`` so far; every method returns a new object.

    :func:`learning` makes an empty one; :meth:`update` adds rows, :meth:`merge` joins two (learned from
    different data), :meth:`finalize` makes the learned program.

    :param program: the program whose terms are learned.
    :param terms: each chosen term's learner and statistics.
    """

    program: "Program"
    terms: tuple[TermLearning, ...]

    @property
    def rows(self) -> int:
        """The most rows any term has learned from."""
        return max((t.stats.rows for t in self.terms), default=0)

    def update(self, data: DataLike) -> "Learning":
        """The statistics with one more batch of rows added.

        A term with ``lagged`` settings pairs rows within this batch only: give
        it a whole time series (or a series cut where a ``segment`` changes).

        :param data: the rows: a :class:`Data`, a mapping of columns, or a CSV file's path.
        :returns: the new statistics.
        :raises DataError: if a column is missing or holds a value outside its variable's domain.
        """
        data = as_data(data, self.raw_columns(), self.purpose())
        updated = []
        for term in self.terms:
            lag = term.learner.config.lag
            records = lag.apply(data) if lag is not None else data
            stats = accumulate(term.learner, term.stats, records)
            updated.append(replace(term, stats=stats, sources=term.sources + (records.source,)))
        return Learning(self.program, tuple(updated))

    def merge(self, other: "Learning") -> "Learning":
        """The statistics of both (learned from different data, for the same terms).

        :param other: a learning of the same terms.
        :returns: the merged statistics.
        :raises BprogError: if ``other`` learns other terms.
        """
        if [t.index for t in self.terms] != [t.index for t in other.terms]:
            raise BprogError("can only merge learnings of the same terms")
        merged = tuple(replace(a, stats=a.stats.merge(b.stats), sources=a.sources + b.sources)
                       for a, b in zip(self.terms, other.terms))
        return Learning(self.program, merged)

    def finalize(self) -> "Program":
        """A new program whose chosen terms are learned from all the rows seen.

        :returns: the learned program; the original is unchanged.
        :raises DataError: if a term cannot be learned from the rows seen (a gaussian cell with no rows and no
            ``unseen`` setting).
        """
        forms = {t.index: t.learner.finalize(t.stats, t.sources) for t in self.terms}
        return self.program.replace_terms(forms)

    def raw_columns(self) -> list[str]:
        """The columns the data must have (time-series columns for lagged terms).

        :returns: their names, in the terms' order.
        """
        names: dict[str, None] = {}
        for term in self.terms:
            names.update(dict.fromkeys(_read_columns(term)))
        return list(names)

    def purpose(self) -> "NeededBy":
        """What reads each column, for the errors about the data (a missing column's message names only the
        terms that read it).

        :returns: a :class:`NeededBy`; as text ``"P(A | B), P(C)"``.
        """
        return NeededBy(tuple((t.learner.scope.text(), tuple(_read_columns(t))) for t in self.terms))


def _read_columns(term: TermLearning) -> list[str]:
    lag = term.learner.config.lag
    if lag is not None:
        return list(lag.state) + list(lag.action) + ([lag.segment] if lag.segment else [])
    return [v.name for v in term.learner.scope.variables]


@dataclass(frozen=True)
class NeededBy:
    """The learned terms and the columns each reads: as text, all of them; called with a column, those that
    read it (and, if others do not, that ``--term`` learns them alone)."""

    terms: tuple[tuple[str, tuple[str, ...]], ...]

    def __str__(self) -> str:
        return ", ".join(text for text, _ in self.terms)

    def __call__(self, column: str) -> str:
        reading = [text for text, columns in self.terms if column in columns]
        if not reading or len(reading) == len(self.terms):
            return ", ".join(reading) or str(self)
        return f"{', '.join(reading)}; --term learns the other terms without it"


def learning(program: "Program", terms: Sequence[str] | None = None) -> Learning:
    """An empty :class:`Learning` of the chosen terms.

    :param program: the program whose terms are learned.
    :param terms: the terms to learn: ``"P(Rot | Dir)"`` or a Left variable's name; which may also be plain
        ``table`` or ``gaussian`` terms (learned with the defaults). None: every term declared ``learn`` that is
        not learned yet, or, if all are learned, every term declared ``learn`` (to learn them again).
    :returns: the learning, with no rows yet.
    :raises BprogError: if no term is chosen, or a term named cannot be learned.
    """
    chosen = choose_terms(program, terms)
    parts = []
    for index in chosen:
        config = config_of(program.terms[index])
        if config is None:  # choose_terms picks learnable terms only
            raise BprogError(f"{program.terms[index].scope.text()}: this form cannot be learned (a table or "
                             "gaussian term can)")
        learner = learner_for(program.terms[index].scope, config)
        parts.append(TermLearning(index, learner, learner.empty()))
    return Learning(program, tuple(parts))


def choose_terms(program: "Program", terms: Sequence[str] | None) -> list[int]:
    """Indices of the terms to learn.

    With ``terms`` None: every term declared ``learn`` that is not learned yet,
    or, if all are learned, every term declared ``learn`` (to learn them again).
    Otherwise the named terms -- ``"P(Rot | Dir)"`` or a Left variable's name --
    which may also be plain ``table`` or ``gaussian`` terms (learned with the
    defaults: Laplace prior; default ``min_sd``; ``unseen: uniform``).
    """
    if terms is None:
        unlearned = [i for i, f in enumerate(program.terms) if isinstance(f, Unlearned)]
        declared = [i for i, f in enumerate(program.terms) if _declared(f)]
        if not declared:
            raise BprogError(f"program {program.name!r}: no term is declared 'learn'; name the terms to learn "
                             "(terms=[...] or --term), e.g. a table or gaussian term")
        return unlearned or declared
    chosen = []
    for name in terms:
        index = find_term(program, name)
        if config_of(program.terms[index]) is None:
            raise DataError(f"{program.terms[index].scope.text()} is a {program.terms[index].kind} term, which "
                            "cannot be learned (learnable: learn, table and gaussian terms)")
        if index not in chosen:
            chosen.append(index)
    return chosen


def _declared(form: Any) -> bool:
    return isinstance(form, Unlearned) or hasattr(form, "provenance")


def find_term(program: "Program", name: str) -> int:
    """The index of a term written ``P(A B | C)`` (any order) or named by one of its Left variables."""
    texts = ", ".join(f.scope.text() for f in program.terms)
    if "(" in name:
        try:
            left, right = parse_term(name)
        except QuestionError as exc:
            raise QuestionError(f"{name!r}: {exc}") from None
        key = (frozenset(left), frozenset(right))
        for i, form in enumerate(program.terms):
            if (frozenset(v.name for v in form.scope.left), frozenset(v.name for v in form.scope.right)) == key:
                return i
        raise QuestionError(f"{name!r} is not a term of program {program.name!r}; terms: {texts}")
    for i, form in enumerate(program.terms):
        if name in (v.name for v in form.scope.left):
            return i
    raise QuestionError(f"{name!r} is neither a term nor a variable of program {program.name!r}; terms: {texts}")
