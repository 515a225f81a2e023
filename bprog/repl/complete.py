"""Tab completion: pure functions from (line so far, word) to candidates, plus the readline hook.

Candidates that finish a word end with a blank, as Python's readline adds
none. Word delimiters are blanks, ``(``, ``|`` and ``,`` (not ``=``), so ``Wet=w``
is one word and completes to ``Wet=wet``.
"""

from __future__ import annotations

import glob
import os
import re
from typing import TYPE_CHECKING

from .table import CommandTable, prefixed

if TYPE_CHECKING:
    from .session import Session

DELIMITERS = " \t\n(|,"
_QUESTION_START = re.compile(r"^\s*P\s*\(")


def line_candidates(session: "Session", table: CommandTable, before: str, text: str) -> list[str]:
    """Candidates for ``text``, the word being completed; ``before`` is the line up to it."""
    if _QUESTION_START.match(before):
        return question_candidates(session, before, text)
    words = before.split()
    if not words:
        return words_done(prefixed(text, table.names() + list(_questions(session))))
    command = table.find(words[0])
    if command is None:
        return []
    args_before = before.lstrip()[len(words[0]):].lstrip()
    try:
        return command.completer(session, args_before, text)
    except Exception:  # a completer must never break line editing
        return []


def question_candidates(session: "Session", before: str, text: str) -> list[str]:
    """Inside ``P(...)``: variable names on the left of ``|``, ``NAME=VALUE`` on its right."""
    inside = before[before.rfind("(") + 1:] if "(" in before else before
    if "|" in inside:
        return assignment_candidates(session, text)
    return words_done(variable_candidates(session, text))


def complete_question(session: "Session", before: str, text: str) -> list[str]:
    """The argument of ``best``/``explain``/``ask``: a question name, or inside ``P(...)``."""
    if "(" in before:
        return question_candidates(session, before, text)
    return words_done(prefixed(text, _questions(session)))


def variable_candidates(session: "Session", text: str) -> list[str]:
    return prefixed(text, _variables(session))


def assignment_candidates(session: "Session", text: str) -> list[str]:
    """``We`` -> ``Wet=dry Wet=wet`` when one variable matches (so ``Wet=`` is inserted), else ``NAME=``."""
    if "=" in text:
        name, _, start = text.partition("=")
        variables = _variables(session)
        if name not in variables:
            return []
        return words_done([f"{name}={v}" for v in variables[name].values if str(v).startswith(start)])
    names = prefixed(text, _variables(session))
    if len(names) == 1:
        return assignment_candidates(session, names[0] + "=")
    return [f"{n}=" for n in names]


def path_candidates(text: str) -> list[str]:
    found = sorted(glob.glob(os.path.expanduser(text) + "*"))
    return [p + "/" if os.path.isdir(p) else p + " " for p in found]


def words_done(candidates: list[str]) -> list[str]:
    """Complete words end with a blank (Python's readline appends nothing itself)."""
    return [c + " " for c in candidates]


def _variables(session: "Session") -> dict:
    return dict(session.programs[session.current].variables) if session.current else {}


def _questions(session: "Session") -> dict:
    return session.named()


class ReadlineCompleter:
    """The ``complete(text, state)`` function readline calls."""

    def __init__(self, session: "Session", table: CommandTable, readline_module) -> None:
        self.session = session
        self.table = table
        self.readline = readline_module
        self.matches: list[str] = []

    def __call__(self, text: str, state: int) -> str | None:
        if state == 0:
            line = self.readline.get_line_buffer()
            before = line[: self.readline.get_begidx()]
            self.matches = line_candidates(self.session, self.table, before, text)
        return self.matches[state] if state < len(self.matches) else None
