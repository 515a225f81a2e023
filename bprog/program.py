"""The immutable Bayesian program: variables, decomposition terms, forms, questions."""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

from .distribution import ConditionalTable, Distribution
from .errors import QuestionError
from .forms import Form
from .question import Question
from .syntax import QuestionText, parse_question
from .variables import Variable


@dataclass(frozen=True, eq=False)
class Program:
    """A Bayesian program. Build with :func:`bprog.load`; never mutated.

    ``terms`` are forms bound to their scopes; together they define the joint
    distribution as the product of the terms. ``questions`` maps names to
    question texts. ``extras`` keeps sections other layers understand (map roles).
    """

    name: str
    variables: Mapping[str, Variable]
    terms: tuple[Form, ...]
    questions: Mapping[str, str] = field(default_factory=dict)
    source: str = "<program>"
    extras: Mapping[str, Any] = field(default_factory=dict)
    _compiled: dict = field(default_factory=dict, repr=False, compare=False)

    def variable(self, name: str) -> Variable:
        try:
            return self.variables[name]
        except KeyError:
            raise QuestionError(unknown_name_message(name, list(self.variables))) from None

    def term_for(self, name: str) -> Form:
        """The term whose Left side holds ``name``."""
        for form in self.terms:
            if name in (v.name for v in form.scope.left):
                return form
        raise QuestionError(unknown_name_message(name, list(self.variables)))

    def question(self, search: Sequence[str], known: Sequence[str] = (), tabulate: bool | None = None,
                 log_space: bool = False) -> Question:
        """Compile P(search | known) once (cached per program).

        ``tabulate`` (default: decided by size) keeps every answer from the
        second call on, when the Known variables have few configurations;
        ``log_space`` forces log-space execution (see :class:`Question`).
        """
        key = (tuple(search), tuple(known), tabulate, log_space)
        if key not in self._compiled:
            self._compiled[key] = Question(self, search, known, tabulate, log_space)
        return self._compiled[key]

    def parse(self, text: str) -> QuestionText:
        """Parse a question text, or a name from ``questions:``."""
        text = self.questions.get(text.strip(), text)
        return parse_question(text)

    def ask(self, text: str, **evidence: Any) -> Distribution | ConditionalTable:
        """Answer a question written as text (or a named question), e.g. ``P(Rain | Wet=wet)``.

        Extra evidence may be passed as keyword arguments for Known variables
        written without a value. If any Known variable stays unbound, the
        answer is the whole conditional table.
        """
        parsed = self.parse(text)
        bound: dict[str, Any] = {}
        for name, value in parsed.known:
            var = self.variable(name)
            if value is not None:
                bound[name] = var.parse(value)
        for name, value in evidence.items():
            if name not in parsed.known_names:
                raise QuestionError(f"{name} is not a Known variable of {text!r}")
            bound[name] = value
        q = self.question(parsed.search, parsed.known_names)
        if len(bound) == len(parsed.known):
            return q(**bound)
        return q.table(**bound)

    def replace_terms(self, replacements: Mapping[int, Form], **changes: Any) -> "Program":
        """A new program with some terms' forms replaced (same scopes)."""
        terms = list(self.terms)
        for index, form in replacements.items():
            if {v.name for v in form.scope.variables} != {v.name for v in terms[index].scope.variables}:
                raise ValueError(f"replacement for {terms[index].scope.text()} has scope {form.scope.text()}")
            terms[index] = form
        fields = dict(name=self.name, variables=self.variables, terms=tuple(terms), questions=self.questions,
                      source=self.source, extras=self.extras)
        fields.update(changes)
        return Program(**fields)

    def to_spec(self) -> dict[str, Any]:
        from .spec import program_to_spec

        return program_to_spec(self)

    def save(self, path: str | Path, header: str = "") -> None:
        """Write the program as a spec, atomically (a failed write leaves the old file as it was)."""
        from .files import atomic_write
        from .spec import dump_spec

        atomic_write(path, dump_spec(self, header))


def unknown_name_message(name: str, known: list[str]) -> str:
    close = difflib.get_close_matches(name, known, n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    shown = ", ".join(known) if len(known) <= 30 else ", ".join(known[:30]) + f", ... ({len(known)} in all)"
    return f"unknown variable {name!r}{hint}; known: {shown}"
