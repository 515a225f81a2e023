"""What the engine derives from a program's terms, once per program, for all its questions.

A :class:`Model` holds the terms' shapes (names only, as planning sees them), each variable's number of values,
the decomposition indexed as bit masks (:class:`~bprog.engine.structure.Decomposition`) and the terms' tables
as questions bind them (:class:`~bprog.engine.tables.TermTables`). A program makes one (``Program.model``) and
hands it to each :class:`bprog.Question`; each part is built when a question first needs it. It also
refuses, before any table is built, the tables a question would read when they cannot fit its budget.
"""

from __future__ import annotations

import math
from functools import cached_property
from types import MappingProxyType
from typing import Mapping, Sequence

from ..forms import Form
from ..variables import Variable
from .budget import check_tables, table_bytes
from .structure import Decomposition, TermShape, bits, shapes_of
from .tables import TermTables


class Model:
    """A program's terms as the engine uses them: shapes, cardinalities, structure and tables, each derived once."""

    def __init__(self, terms: Sequence[Form], variables: Mapping[str, Variable]) -> None:
        """:param terms: the program's decomposition, one form per term.
        :param variables: its variables by name (every one gets an id in :attr:`structure`, even one no term holds).
        """
        self.terms = tuple(terms)
        self.variables = variables

    @cached_property
    def term_shapes(self) -> tuple[TermShape, ...]:
        """The decomposition's structure, as planning sees it (names only)."""
        return shapes_of(self.terms)

    @cached_property
    def cards(self) -> Mapping[str, int]:
        """Each variable's number of values, by name, read-only (plans keep it without a copy)."""
        return MappingProxyType({n: v.card for n, v in self.variables.items()})

    @cached_property
    def structure(self) -> Decomposition:
        """The decomposition indexed once for planning (bit masks of variable ids and term indices)."""
        return Decomposition(self.term_shapes, self.variables)

    @cached_property
    def table_entries(self) -> tuple[int, ...]:
        """The entries of each term's table (the tables themselves are built when a question first needs them)."""
        return tuple(math.prod(t.scope.shape) for t in self.terms)

    @cached_property
    def all_entries(self) -> int:
        """The entries of all the terms' tables."""
        return sum(self.table_entries)

    def check_tables(self, what: str, asked: Sequence[str], memory: int) -> None:
        """Refuse, before any is built, the tables a question on ``asked`` reads when they do not fit ``memory``
        together (those of ``asked`` and of the terms above them).

        :param what: what reads the tables, as the message names it (``"P(A | B)"``, ``"sampling"``).
        :param asked: the variables asked about.
        :param memory: the memory budget, in bytes.
        :raises bprog.engine.budget.MemoryBudgetError: if the tables do not fit the budget together.
        """
        if table_bytes(self.all_entries) <= memory:  # every program of a sane size: nothing to walk
            return
        kept = bits(self.structure.kept(asked))
        check_tables(what, len(kept), sum(self.table_entries[i] for i in kept), memory)

    @cached_property
    def tables(self) -> TermTables:
        """The terms' tables as questions bind them (encoded, positivity, smallest entry), each derived once."""
        terms = self.terms
        return TermTables(lambda i: terms[i].log_table)
