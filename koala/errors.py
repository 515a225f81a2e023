"""Typed errors of the koala package.

Every fault a caller may want to handle has its own class; all derive from
:class:`KoalaError`, and every fault of the serial conversation derives from
:class:`ProtocolError`, so a control loop can stop the motors on exactly those.
A fault in a file the user gave koala (a behaviour spec, a log) is a koala
error too; one in a bprog spec (a map) stays bprog's
:class:`bprog.BprogError`. The ``koala`` command prints either as one line.

Wrong arguments from calling code (a negative step count, 15 sensor mounts)
raise the builtin ``ValueError`` or ``TypeError``: they are the caller's bug,
not bad input, and the command reports them as a bug.
"""

from __future__ import annotations


class KoalaError(Exception):
    """Base class of every error raised on purpose by the koala package."""


class CommandError(KoalaError, ValueError):
    """A command cannot be encoded or parsed (bad letter, bad arguments)."""


class ProtocolError(KoalaError):
    """The robot's reply to a command is not what the protocol says.

    :param message: what is wrong with the reply.
    :param command: the upper-case letter of the command that was answered (None when unknown).
    :param raw: the bytes received.
    """

    def __init__(self, message: str, *, command: str | None = None, raw: bytes = b"") -> None:
        super().__init__(message)
        self.command = command
        self.raw = raw


class MalformedReply(ProtocolError):
    """A complete reply line that is not valid protocol (bad bytes, bad numbers)."""


class PartialReply(ProtocolError):
    """A reply without its line terminator: the line was cut short."""


class WrongReplyLetter(ProtocolError):
    """The reply starts with another letter than the command's lower-case letter."""


class WrongValueCount(ProtocolError):
    """The reply carries more or fewer values than the command returns."""


class ReplyTimeout(ProtocolError):
    """No reply byte arrived within the timeout."""


class CommandRejected(ProtocolError):
    """The robot answered ``z,...``: it did not understand the command."""


class TransportError(KoalaError):
    """The byte link itself failed: port cannot be opened, link closed."""


class PlacementError(KoalaError, ValueError):
    """The simulated robot cannot be placed where asked (it would overlap an obstacle, or no free pose is found)."""


class ArenaError(KoalaError, ValueError):
    """No arena of that name, or the arena lacks what a run needs (a lamp)."""


class LogError(KoalaError, ValueError):
    """A CSV log cannot be read back or replayed: no header, a ragged row, a missing column."""


class BehaviourError(KoalaError):
    """A behaviour spec is wrong, or does not fit the map it asks: carries the file and line where it is wrong.

    :param message: what is wrong.
    :param source: the behaviour spec's file.
    :param line: the line in it, if known.
    """

    def __init__(self, message: str, source: str = "<behaviour>", line: int | None = None) -> None:
        self.message = message
        self.source = source
        self.line = line
        where = f"{source}:{line}" if line is not None else source
        super().__init__(f"{where}: {message}")


class CommandLineError(KoalaError):
    """A ``koala`` command was given something it cannot use (no such behaviour, no learned map there yet)."""
