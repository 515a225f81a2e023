"""The REPL's command table: one :class:`ReplCommand` entry per command.

An entry carries everything about its command: name, argument syntax, help,
the handler that runs it and the completer that proposes its arguments.
Adding a command (e.g. ``superpose A B as C``) is adding one entry.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator

from ..errors import BprogError, shown

if TYPE_CHECKING:
    from .session import Session


class ReplError(BprogError):
    """A REPL command was used wrongly (bad syntax, unknown command or alias)."""


@dataclass(frozen=True)
class Reply:
    """What a command prints: ``text``, or ``data`` as one JSON object in ``--json`` mode."""

    text: str = ""
    data: dict[str, Any] | None = None


Handler = Callable[["Session", str], Reply]
# (session, the argument text before the word being completed, the word) -> candidates
Completer = Callable[["Session", str, str], list[str]]


def complete_nothing(session: "Session", before: str, text: str) -> list[str]:
    return []


@dataclass(frozen=True)
class ReplCommand:
    """One REPL command. ``syntax`` describes the arguments, e.g. ``"A B as C"``."""

    name: str
    syntax: str
    help: str
    handler: Handler
    completer: Completer = complete_nothing
    aliases: tuple[str, ...] = ()

    @property
    def usage(self) -> str:
        return f"{self.name} {self.syntax}".rstrip()


class CommandTable:
    """Commands by name (and alias); refuses duplicates, suggests close names."""

    def __init__(self, commands: Iterable[ReplCommand] = ()) -> None:
        self._commands: list[ReplCommand] = []
        self._by_name: dict[str, ReplCommand] = {}
        for command in commands:
            self.add(command)

    def add(self, command: ReplCommand) -> None:
        for name in (command.name, *command.aliases):
            if name in self._by_name:
                raise ValueError(f"REPL command {name!r} is already registered")
        self._commands.append(command)
        for name in (command.name, *command.aliases):
            self._by_name[name] = command

    def find(self, name: str) -> ReplCommand | None:
        return self._by_name.get(name)

    def get(self, name: str) -> ReplCommand:
        command = self.find(name)
        if command is None:
            close = difflib.get_close_matches(name[:40], self.names(), n=3)
            hint = f" (did you mean {', '.join(close)}?)" if close else ""
            raise ReplError(f"unknown command {shown(name)}{hint}; type 'help' for the list")
        return command

    def names(self) -> list[str]:
        """Every name and alias, sorted."""
        return sorted(self._by_name)

    def __iter__(self) -> Iterator[ReplCommand]:
        return iter(self._commands)


def split_as(words: list[str], usage: str) -> tuple[list[str], str | None]:
    """``[a, b, "as", c]`` -> ``([a, b], c)``; ``[a, b]`` -> ``([a, b], None)``."""
    if "as" not in words:
        return words, None
    at = words.index("as")
    if at != len(words) - 2 or at == 0:
        raise ReplError(f"expected: {usage}")
    return words[:at], words[-1]


def prefixed(text: str, choices: Iterable[str]) -> list[str]:
    """The choices that start with ``text``, sorted, without repeats."""
    return sorted({c for c in choices if c.startswith(text)})
