"""The state of one REPL session: loaded programs, the current one, evidence, options.

Everything here goes through the public API (``load_any``, ``Program.parse``,
``Program.ask``, ``Program.question``); the session only decides which
evidence a question receives.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Mapping, Sequence, cast

import numpy as np

from ..distribution import ConditionalTable, Distribution, MostProbable
from ..errors import ImpossibleEvidence
from ..files import REPL_RULE, FilePolicy
from ..api import load_any
from ..maps import behaviour_questions, named_question
from ..program import Program, with_memory
from ..question import Question, soft_weights
from ..syntax import QuestionText
from ..variables import Value
from .table import ReplError

DEFAULT_SEED = 0
DEFAULT_LIMIT = 40
MAX_DRAWS = 100_000  # draws shown (or printed as JSON) by one ``draw``


@dataclass(frozen=True)
class Options:
    """Output options, fixed for the session by the command line."""

    json: bool = False
    limit: int | None = DEFAULT_LIMIT
    echo: bool = False


@dataclass
class Session:
    """Programs by alias, the current alias, and each program's standing evidence.

    Evidence belongs to a program (its variables are that program's), so
    ``use other`` brings back whatever evidence ``other`` had.
    """

    options: Options = field(default_factory=Options)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(DEFAULT_SEED))
    files: FilePolicy = field(default_factory=FilePolicy)  # the folders allowed and the limits (--allow-path, --max)
    folders: tuple[Path, ...] = ()  # the folders of the specs given on the command line
    loader: Callable[[str, FilePolicy], Program] = load_any
    memory: int | None = None  # the budget of every question asked here (--memory); None: each program's own
    programs: dict[str, Program] = field(default_factory=dict)
    evidence_by_alias: dict[str, dict[str, Value]] = field(default_factory=dict)
    soft_by_alias: dict[str, dict[str, dict[Value, float]]] = field(default_factory=dict)
    current: str | None = None

    # -- programs ----------------------------------------------------------
    def load(self, path: str, alias: str | None = None) -> str:
        """Load a file under ``alias`` (default: the program's name), make it current."""
        program = self.loader(path, self.files)
        if self.memory is not None:
            program = with_memory(program, self.memory)
        name = alias or program.name
        self.add(name, program)
        return name

    def typed_path(self, text: str, what: str = "load") -> str:
        """A file named in a REPL line, if it is in the working folder, the folder of a spec given on the
        command line or an allowed folder (a script from elsewhere must not read the user's files, nor
        write over them)."""
        here = Path(os.path.realpath(Path.cwd()))
        policy = replace(self.files, root=here, allow=self.files.allow + self.folders)
        return str(policy.reference(text, Path(), None, None, what, REPL_RULE))

    def add(self, alias: str, program: Program) -> None:
        """Register (or replace) a program under ``alias`` and make it current; its evidence starts empty."""
        self.programs[alias] = program
        self.evidence_by_alias[alias] = {}
        self.soft_by_alias[alias] = {}
        self.current = alias

    def update(self, program: Program) -> None:
        """Replace the current program (learned, say) under its alias; its evidence stays if still possible."""
        alias = self.current
        if alias is None:
            raise ReplError("no program loaded; use: load FILE [as NAME]")
        self.programs[alias] = program
        try:
            check_possible(program, self.evidence, self.soft)
        except ImpossibleEvidence:
            self.evidence_by_alias[alias], self.soft_by_alias[alias] = {}, {}

    def use(self, alias: str) -> None:
        if alias not in self.programs:
            loaded = ", ".join(sorted(self.programs)) or "(none)"
            raise ReplError(f"no program called {alias!r}; loaded: {loaded}")
        self.current = alias

    def named(self) -> dict[str, str]:
        """What can be asked by name here: the current program's named questions and its map's behaviours."""
        if self.current is None:
            return {}
        return {**self.program.questions, **behaviour_questions(self.program)}

    @property
    def program(self) -> Program:
        if self.current is None:
            raise ReplError("no program loaded; use: load FILE [as NAME]")
        return self.programs[self.current]

    # -- evidence ----------------------------------------------------------
    @property
    def evidence(self) -> Mapping[str, Value]:
        if self.current is None:
            return {}
        return dict(self.evidence_by_alias[self.current])

    @property
    def soft(self) -> Mapping[str, dict[Value, float]]:
        """Standing soft evidence: variable -> {value: weight}."""
        if self.current is None:
            return {}
        return dict(self.soft_by_alias[self.current])

    def give(self, assignments: list[tuple[str, str]], soft: Sequence[tuple[str, dict[str, float]]] = ()) -> None:
        """Add evidence ``NAME=VALUE`` and soft evidence ``NAME~{value: weight, ...}`` (values as written);
        refuse it whole if impossible. A variable holds a value or a likelihood: the newer replaces the older."""
        program = self.program  # raises if no program is loaded
        current = cast(str, self.current)
        merged = dict(self.evidence)
        likelihood = dict(self.soft)
        for name, text in assignments:
            merged[name] = program.variable(name).parse(text)
            likelihood.pop(name, None)
        for name, weights in soft:
            var = program.variable(name)
            parsed = {var.parse(text): w for text, w in weights.items()}
            soft_weights(var, parsed)  # finite, non-negative, not all zero: or a clear error
            likelihood[name] = parsed
            merged.pop(name, None)
        check_possible(program, merged, likelihood)
        self.evidence_by_alias[current] = merged
        self.soft_by_alias[current] = likelihood

    def clear(self, names: list[str]) -> None:
        """Drop the named evidence, or all of it."""
        kept = dict(self.evidence)
        for name in names:
            if name not in kept and name not in self.soft:
                given = list(kept) + list(self.soft)
                raise ReplError(f"no evidence on {name!r}; given: {', '.join(given) or '(none)'}")
            kept.pop(name, None)
        soft = dict(self.soft)
        for name in names:
            soft.pop(name, None)
        if self.current is not None:
            self.evidence_by_alias[self.current] = kept if names else {}
            self.soft_by_alias[self.current] = soft if names else {}

    # -- questions ---------------------------------------------------------
    def merged(self, text: str) -> tuple[QuestionText, str, dict[str, Value]]:
        """The question with the standing evidence added: (parsed, text for ask, evidence kwargs).

        A variable the question names itself (searched, or known with or
        without a value) is not taken from the evidence: the question wins.
        """
        parsed = self.program.parse(named_question(self.program, text))
        if text.strip() in behaviour_questions(self.program):  # a named behaviour's location: the evidence's
            parsed = replace(parsed, known=tuple((n, v) for n, v in parsed.known
                                                 if v is not None or n not in self.evidence))
        named = set(parsed.search) | set(parsed.known_names)
        extra = {n: v for n, v in self.evidence.items() if n not in named}
        known = [f"{n}={v}" if v is not None else n for n, v in parsed.known] + list(extra)
        search = " ".join(parsed.search)
        full = f"P({search} | {' '.join(known)})" if known else f"P({search})"
        return parsed, full, extra

    def likelihood(self, parsed: QuestionText) -> dict[str, dict[Value, float]]:
        """The standing soft evidence a question receives: all of it but on variables it names as Known."""
        return {n: w for n, w in self.soft.items() if n not in parsed.known_names}

    def ask(self, text: str) -> Distribution | ConditionalTable:
        parsed, full, extra = self.merged(text)
        return self.program.ask(full, likelihood=self.likelihood(parsed) or None, **extra)

    def question(self, text: str) -> Question:
        """The compiled question (for ``explain``), evidence names included."""
        parsed, _, extra = self.merged(text)
        return self.program.question(parsed.search, parsed.known_names + tuple(extra), tabulate=False)

    def _bound(self, text: str, command: str) -> tuple[Question, dict[str, Value], dict]:
        """The compiled question, every Known value (or a ReplError naming the missing ones), soft evidence."""
        parsed, _, extra = self.merged(text)
        missing = [n for n, v in parsed.known if v is None and n not in extra]
        if missing:
            raise ReplError(f"{command} needs a value for every Known variable; no value for: {' '.join(missing)}")
        values = {n: self.program.variable(n).parse(v) for n, v in parsed.known if v is not None}
        return self.question(text), {**values, **extra}, self.likelihood(parsed)

    def best(self, text: str) -> MostProbable:
        """The most probable values by max-product, never the joint of the searched variables."""
        question, evidence, likelihood = self._bound(text, "best")
        return question.best(likelihood=likelihood or None, **evidence)

    def draw(self, count: int, text: str) -> tuple[Question, dict[str, Value], dict[str, np.ndarray]]:
        """``count`` exact joint draws (forward filtering, backward sampling) from the session's generator."""
        if count > MAX_DRAWS:
            raise ReplError(f"draw: at most {MAX_DRAWS:,} draws at a time, asked for {count:,}")
        question, evidence, likelihood = self._bound(text, "draw")
        return question, evidence, question.sample(count, self.rng, likelihood=likelihood or None, **evidence)


def check_possible(program: Program, evidence: Mapping[str, Value],
                   likelihood: Mapping[str, dict[Value, float]] | None = None) -> None:
    """Raise ImpossibleEvidence if P(evidence) = 0, by asking the program one question.

    With a variable left free, asking P(free | evidence) raises by itself; with
    every variable given, P(last | the others) must give ``last`` its value a
    probability above zero.
    """
    if not evidence and not likelihood:
        return
    free = [n for n in program.variables if n not in evidence]
    if free:
        known = f" | {' '.join(evidence)}" if evidence else ""
        program.ask(f"P({free[0]}{known})", likelihood=likelihood or None, **evidence)
        return
    *others, last = list(evidence)
    known = f" | {' '.join(others)}" if others else ""
    answer = program.ask(f"P({last}{known})", **{n: evidence[n] for n in others})
    if answer[evidence[last]] == 0.0:
        raise ImpossibleEvidence(dict(evidence))
