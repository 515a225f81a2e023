"""What the engine derives from a program's terms, once per program, for all its questions.

A :class:`Model` holds the terms' shapes (names only, as planning sees them), each variable's number of values,
the decomposition indexed as bit masks (:class:`~bprog.engine.structure.Decomposition`) and the terms' tables
as questions bind them (:class:`~bprog.engine.tables.TermTables`). A program makes one (``Program.model``) and
hands it to each :class:`bprog.Question`; each part is built when a question first needs it.
"""

from __future__ import annotations

from functools import cached_property
from types import MappingProxyType
from typing import Mapping, Sequence

from ..forms import Form
from ..variables import Variable
from .structure import Decomposition, TermShape, shapes_of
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
    def tables(self) -> TermTables:
        """The terms' tables as questions bind them (encoded, positivity, smallest entry), each derived once."""
        terms = self.terms
        return TermTables(lambda i: terms[i].log_table)
