"""The immutable Bayesian program: variables, decomposition terms, forms, questions."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from .distribution import ConditionalTable, Distribution
from .engine.budget import parse_memory
from .engine.evidence import draw_request
from .engine.model import Model
from .errors import QuestionError
from .outputs import atomic_write
from .forms import Form
from .limits import DEFAULT_LIMITS
from .question import Question
from .syntax import QuestionText, parse_question
from .variables import Variable

if TYPE_CHECKING:
    from .indexing import Families
    from .layout import SourceLayout


COMPILED_QUESTIONS = 256  # the compiled questions a program keeps (the least recently asked go first)


class CompiledQuestions:
    """A program's memo of compiled questions, keyed by what was asked; bounded, least recently used out.

    It never changes an answer: a question dropped from it is compiled again when next asked.
    """

    def __init__(self, size: int = COMPILED_QUESTIONS) -> None:
        if size < 1:
            raise ValueError(f"a memo of compiled questions needs room for one, got {size}")
        self.size = size
        self._entries: OrderedDict[tuple[Any, ...], Question] = OrderedDict()

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, key: tuple[Any, ...], compile: Any) -> Question:
        """The question compiled for ``key``, compiling it with ``compile()`` if it is not kept."""
        found = self._entries.get(key)
        if found is not None:
            self._entries.move_to_end(key)
            return found
        question = compile()
        self._entries[key] = question
        if len(self._entries) > self.size:
            self._entries.popitem(last=False)
        return question


@dataclass(frozen=True, eq=False)
class Program:
    """A Bayesian program. Build with :func:`bprog.load`; never mutated.

    ``terms`` are forms bound to their scopes; together they define the joint
    distribution as the product of the terms. ``questions`` maps names to
    question texts. ``extras`` keeps sections other layers understand (map roles).
    ``memory`` is the budget of its questions in bytes (None: 2 GiB; see
    :mod:`bprog.engine.budget`). ``constants`` are the named integers question
    texts may use in indices (``P(X[T-1] | Y[0..T-1])``). ``origin`` is set by the reader: the digest
    of the file's text, so an operator can tell that a program is still
    exactly its file without reading it again through the reader; any new
    program built from this one (learned, replaced terms) has none. ``layout``
    is the source text it was read from (:class:`bprog.roundtrip.SourceLayout`),
    kept through ``replace_terms`` so that :meth:`save` rewrites only what changed.
    The program keeps its most recently compiled questions (``CompiledQuestions``),
    a bounded memo that never changes an answer.

    :param name: the program's name (the spec's ``program:``).
    :param variables: its variables by name, in declaration order.
    :param terms: the decomposition: one form per term, bound to its scope.
    :param questions: named question texts (``{"rain_given_wet": "P(Rain | Wet=wet)"}``).
    :param source: where it was read from (a file name), for messages.
    :param extras: sections other layers read (map roles, behaviours).
    :param memory: its questions' budget in bytes (None: 2 GiB).
    :param origin: the digest of the spec text it was read from (None once changed).
    :param constants: its spec's named integers (``T`` in ``X[T-1]``).
    :param notes: what its reader did that ``bprog check`` reports (reordered keys, unrolled time).
    :param layout: the spec text it was read from, which :meth:`save` edits in place.
    """

    name: str
    variables: Mapping[str, Variable]
    terms: tuple[Form, ...]
    questions: Mapping[str, str] = field(default_factory=dict)
    source: str = "<program>"
    extras: Mapping[str, Any] = field(default_factory=dict)
    memory: int | None = None
    origin: str | None = None  # the digest of the spec text it was read from, as read (None once changed)
    constants: Mapping[str, int] = field(default_factory=dict)  # its spec's named integers (``T`` in ``X[T-1]``)
    notes: tuple[str, ...] = ()  # what its reader did that ``bprog check`` reports (reordered keys, unrolled time)
    layout: SourceLayout | None = field(default=None, repr=False)  # the spec it was read from, kept by changes
    _compiled: CompiledQuestions = field(default_factory=CompiledQuestions, init=False, repr=False, compare=False)

    def variable(self, name: str) -> Variable:
        """The variable ``name``.

        :param name: a variable's name.
        :returns: the variable.
        :raises QuestionError: if the program has no such variable (close names are suggested).
        """
        try:
            return self.variables[name]
        except KeyError:
            raise QuestionError(unknown_name_message(name, list(self.variables))) from None

    def term_for(self, name: str) -> Form:
        """The term whose Left side holds ``name``.

        :param name: a variable's name.
        :returns: the term's form.
        :raises QuestionError: if no term has it on its Left side.
        """
        for form in self.terms:
            if name in (v.name for v in form.scope.left):
                return form
        raise QuestionError(unknown_name_message(name, list(self.variables)))

    @cached_property
    def model(self) -> Model:
        """What the engine derives from its terms (shapes, cardinalities, structure, tables), once for all its
        questions (:class:`bprog.engine.model.Model`)."""
        return Model(self.terms, self.variables)

    def question(self, search: Sequence[str], known: Sequence[str] = (), tabulate: bool | None = None,
                 log_space: bool = False, memory: int | str | None = None) -> Question:
        """Compile P(search | known) once (cached per program).

        :param search: the searched variables' names.
        :param known: the Known variables' names; their values arrive at each call.
        :param tabulate: True computes every answer now (one lookup per call after), False never, None
            (default) does when the Known variables have few configurations.
        :param log_space: always execute in log space.
        :param memory: the budget (bytes, or ``"512M"``); default the program's.
        :returns: the compiled question; ``question(Known=value)`` answers it.
        :raises QuestionError: for an unknown name, nothing searched, or a variable named twice.
        :raises LimitError: if a table it needs cannot fit the budget.
        """
        key = (tuple(search), tuple(known), tabulate, log_space, memory)
        return self._compiled.get(key, lambda: Question(self, search, known, tabulate, log_space, memory))

    def parse(self, text: str) -> QuestionText:
        """Parse a question text, or a name from ``questions:``; indexed names (``X[T-1]``, ``Y[0..4]``) expanded.

        :param text: ``P(Search | Known=value Known)``, or a question's name.
        :returns: the searched names and the Known names with their values (None for a Known without one).
        :raises QuestionError: if the text is not a question.
        """
        text = self.questions.get(text.strip(), text)
        if "[" in text:
            from .indexing import template  # (and below) only for indexed names: a plain ask never imports it

            text = template(text, DEFAULT_LIMITS, allow_values=True).render(self.constants, self._families,
                                                                            DEFAULT_LIMITS)
        return parse_question(text)

    @cached_property
    def _families(self) -> Families:
        from .indexing import Families

        return Families(self.variables)

    def ask(self, text: str, likelihood: Mapping[str, Any] | None = None, method: str | None = None,
            samples: int | None = None, rng: np.random.Generator | None = None,
            **evidence: Any) -> Distribution | ConditionalTable:
        """Answer a question written as text (or a named question), e.g. ``P(Rain | Wet=wet)``.

        Extra evidence may be passed as keyword arguments for Known variables
        written without a value. If any Known variable stays unbound, the
        answer is the whole conditional table. ``likelihood`` adds soft
        evidence ``{"Var": {"label": weight, ...}}`` on any variable that is not
        hard evidence. ``method`` ``"lbp"``, ``"gibbs"`` or ``"importance"``
        answers approximately (``samples`` and ``rng`` for the sampling methods).

        :param text: the question, ``P(Rain | Wet=wet)``, or a question's name from the spec.
        :param likelihood: soft evidence, ``{"Var": {"label": weight, ...}}``.
        :param method: ``"exact"`` (default), or an approximate method: ``"lbp"``, ``"gibbs"``, ``"importance"``.
        :param samples: the sampling methods' number of samples.
        :param rng: the sampling methods' generator.
        :returns: a :class:`Distribution` when every Known variable has a value, else the whole
            :class:`ConditionalTable`.
        :raises QuestionError: if the question is malformed, names an unknown variable, or evidence is given for
            a variable it does not know.
        :raises EvidenceError: if a value is not in its variable's domain.
        :raises ImpossibleEvidence: if the evidence has probability zero.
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
        if method not in (None, "exact"):
            if len(bound) != len(parsed.known):
                raise QuestionError(f"method={method!r} answers with every Known variable given a value")
            from .approximate import ask_approximately

            return ask_approximately(self, parsed.search, bound, likelihood, method, samples, rng)
        q = self.question(parsed.search, parsed.known_names, tabulate=False)
        if len(bound) == len(parsed.known):
            return q(likelihood=likelihood, **bound)
        if likelihood:
            raise QuestionError("soft evidence (likelihood=) needs every Known variable given a value")
        return q.table(**bound)

    def sample(self, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """``n`` joint draws of every variable from the program (ancestral sampling).

        :param n: the number of draws (0 gives empty arrays).
        :param rng: the generator (``numpy.random.default_rng(seed)``).
        :returns: one array of ``n`` values per variable, by name.
        :raises BprogError: if ``n`` is not a whole number within the limit, or ``rng`` is not a Generator.
        """
        from .engine.ancestral import ancestral_sample  # sampling: imported when a program first samples

        self.model.check_tables(f"{n:,} draws of the program", tuple(self.variables), parse_memory(self.memory))

        drawn = ancestral_sample(self.model.term_shapes, [t.log_table for t in self.terms], draw_request(n, rng), rng)
        return {name: np.asarray(var.values, dtype=None if var.numeric else object)[drawn[name]]
                for name, var in self.variables.items()}

    def replace_terms(self, replacements: Mapping[int, Form], **changes: Any) -> "Program":
        """A new program with some terms' forms replaced (same scopes).

        :param replacements: the new forms, by term index.
        :param changes: other fields of the new program (``name=...``).
        :returns: the new program; this one is unchanged.
        :raises ValueError: if a replacement has another scope than its term.
        """
        terms = list(self.terms)
        for index, form in replacements.items():
            if {v.name for v in form.scope.variables} != {v.name for v in terms[index].scope.variables}:
                raise ValueError(f"replacement for {terms[index].scope.text()} has scope {form.scope.text()}")
            terms[index] = form
        fields: dict[str, Any] = dict(name=self.name, variables=self.variables, terms=tuple(terms),
                                      questions=self.questions, source=self.source, extras=self.extras,
                                      memory=self.memory, constants=self.constants, layout=self.layout)
        fields.update(changes)
        return Program(**fields)

    def _repr_html_(self) -> str:
        """Variables, decomposition, named questions and the graph as inline SVG, for notebooks."""
        from .drawing import program_html

        return program_html(self)

    def to_spec(self) -> dict[str, Any]:
        """The program as a spec document, afresh (:meth:`save` keeps the source's layout instead).

        :returns: the document, ready for YAML.
        """
        from .writing import program_to_spec  # the writer imports PyYAML: only for programs that are written

        return program_to_spec(self)

    def save(self, path: str | Path, header: str = "") -> None:
        """Write the program as a spec, atomically (a failed write leaves the old file as it was).

        A program read from a spec keeps that spec's comments and layout; only what changed is rewritten.

        :param path: the file to write.
        :param header: a comment put at the top of the file.
        :raises FileError: if the file cannot be written.
        """
        from .roundtrip import spec_text  # (and yaml) when a program is saved, not when bprog starts

        atomic_write(path, spec_text(self, header))


def unknown_name_message(name: str, known: list[str]) -> str:
    import difflib  # an error message's suggestions: not on the way of a right name

    close = difflib.get_close_matches(name, known, n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    shown = ", ".join(known) if len(known) <= 30 else ", ".join(known[:30]) + f", ... ({len(known)} in all)"
    return f"unknown variable {name!r}{hint}; known: {shown}"


def with_memory(program: Program, memory: int | str) -> Program:
    """The program with another memory budget for its questions (checked and parsed here)."""
    return replace(program, memory=parse_memory(memory))  # a fresh memo: replace() builds a new program
