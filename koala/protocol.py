"""The Koala serial protocol as pure encode/decode functions.

K-Team's ASCII protocol: a command is an upper-case letter, optionally
followed by comma-separated integer arguments, and a line terminator (CR, LF
or CRLF are all accepted). The reply starts with the same letter in lower
case, followed by comma-separated values, and ends in CRLF. A command the
robot does not understand is answered ``z,Protocol error``.

Nothing here touches a port: the robot side (:mod:`koala.robot`) and the
simulated firmware (:mod:`koala.firmware`) both speak through these functions.

>>> encode_command("D", 10, -10)
b'D,10,-10\\r'
>>> decode_reply(b"e,10,-10\\r\\n", "E")
Speeds(left=10, right=-10)
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Final, NamedTuple, Union

from koala.errors import (
    CommandError,
    CommandRejected,
    MalformedReply,
    PartialReply,
    WrongReplyLetter,
    WrongValueCount,
)

#: Line settings of the Koala's RS232 port (K-Team Koala manual).
BAUDRATE: Final = 38400
BYTESIZE: Final = 8
PARITY: Final = "N"
STOPBITS: Final = 2

N_SENSORS: Final = 16
SENSOR_MAX: Final = 1023
#: The signed range accepted for speeds and counters on the wire.
INT_MIN: Final = -(2**31)
INT_MAX: Final = 2**31 - 1

ERROR_LETTER: Final = "z"
ERROR_TEXT: Final = "Protocol error"

_INT = re.compile(rb"-?[0-9]{1,11}")
_TOKEN = re.compile(rb"[!-+\--~]{1,32}")  # printable ASCII without space and comma
SHOWN_BYTES = 64  # a reply quoted in an error is cut here: a flooding peer must not flood the log


@dataclass(frozen=True)
class CommandSpec:
    """What one command takes and what its reply carries.

    ``reply`` is ``"version"`` (two text tokens), ``"ack"`` (no values),
    ``"pair"`` (two signed integers) or ``"sensors"`` (16 values 0..1023).
    """

    letter: str
    n_args: int
    reply: str
    summary: str


COMMANDS: Final[dict[str, CommandSpec]] = {
    spec.letter: spec
    for spec in (
        CommandSpec("B", 0, "version", "read firmware version"),
        CommandSpec("D", 2, "ack", "set wheel speeds (speed units)"),
        CommandSpec("E", 0, "pair", "read wheel speeds"),
        CommandSpec("G", 2, "ack", "set position counters"),
        CommandSpec("H", 0, "pair", "read position counters"),
        CommandSpec("N", 0, "sensors", "read 16 proximity sensors"),
        CommandSpec("O", 0, "sensors", "read 16 ambient-light sensors"),
    )
}


class Version(NamedTuple):
    """Reply to ``B`` (``protocol`` is empty when the firmware sends a single token)."""

    firmware: str
    protocol: str


class Ack(NamedTuple):
    """Reply to a command that returns no values (``D``, ``G``)."""

    letter: str


class Speeds(NamedTuple):
    """Reply to ``E``: wheel speeds in speed units."""

    left: int
    right: int


class Counters(NamedTuple):
    """Reply to ``H``: wheel position counters in pulses."""

    left: int
    right: int


class SensorValues(NamedTuple):
    """Reply to ``N`` or ``O``: 16 readings, 0..1023."""

    letter: str
    values: tuple[int, ...]


Reply = Union[Version, Ack, Speeds, Counters, SensorValues]


def command_spec(letter: str) -> CommandSpec:
    """Look up a command; an unknown letter lists the known ones."""
    try:
        return COMMANDS[letter]
    except KeyError:
        known = ", ".join(COMMANDS)
        raise CommandError(f"unknown Koala command {letter!r}; known: {known}") from None


def encode_command(letter: str, *args: int, terminator: bytes = b"\r") -> bytes:
    """Encode a command line, e.g. ``encode_command("D", 20, 20) == b"D,20,20\\r"``."""
    spec = command_spec(letter)
    if len(args) != spec.n_args:
        raise CommandError(f"command {letter} takes {spec.n_args} arguments, got {len(args)}")
    for value in args:
        if isinstance(value, bool) or not isinstance(value, int):
            raise CommandError(f"command {letter}: argument {value!r} is not an integer")
        if not INT_MIN <= value <= INT_MAX:
            raise CommandError(f"command {letter}: argument {value} out of range")
    if terminator not in (b"\r", b"\n", b"\r\n"):
        raise CommandError(f"terminator must be CR, LF or CRLF, got {terminator!r}")
    return ",".join([letter, *map(str, args)]).encode("ascii") + terminator


def split_lines(buffer: bytes) -> tuple[list[bytes], bytes]:
    """Split a byte stream into complete lines (terminators removed) and the rest.

    CR, LF and CRLF each end a line; empty lines (the LF of a CRLF seen
    separately) are dropped.
    """
    lines: list[bytes] = []
    start = 0
    for i, byte in enumerate(buffer):
        if byte in (0x0D, 0x0A):
            if i > start:
                lines.append(buffer[start:i])
            start = i + 1
    return lines, buffer[start:]


def parse_command(line: bytes) -> tuple[str, tuple[int, ...]]:
    """Parse one command line (terminator optional), as the robot's firmware does."""
    text = line.rstrip(b"\r\n")
    parts = text.split(b",")
    head = parts[0]
    if len(head) != 1 or not (0x41 <= head[0] <= 0x5A):
        raise CommandError(f"not a command: {line!r}")
    letter = head.decode("ascii")
    spec = command_spec(letter)
    args = parts[1:]
    if len(args) != spec.n_args:
        raise CommandError(f"command {letter} takes {spec.n_args} arguments, got {len(args)}")
    if not all(_INT.fullmatch(a) for a in args):
        raise CommandError(f"command {letter}: arguments must be integers: {line!r}")
    values = tuple(int(a) for a in args)
    if not all(INT_MIN <= v <= INT_MAX for v in values):
        raise CommandError(f"command {letter}: argument out of range: {line!r}")
    return letter, values


def encode_reply(letter: str, values: tuple[int | str, ...] = ()) -> bytes:
    """Encode the firmware's reply to command ``letter``: lower-case letter, values, CRLF."""
    command_spec(letter)
    return ",".join([letter.lower(), *map(str, values)]).encode("ascii") + b"\r\n"


def encode_error_reply() -> bytes:
    """The reply the firmware gives to a command it cannot parse."""
    return f"{ERROR_LETTER},{ERROR_TEXT}\r\n".encode("ascii")


def decode_reply(data: bytes, letter: str) -> Reply:
    """Decode the reply to command ``letter`` from one line of bytes.

    ``data`` must end with its terminator (CRLF; a lone CR or LF is accepted).
    Raises only :class:`~koala.errors.ProtocolError` subclasses for bad data:
    :class:`PartialReply` (no terminator), :class:`MalformedReply`,
    :class:`WrongReplyLetter`, :class:`WrongValueCount`, :class:`CommandRejected`.
    """
    spec = command_spec(letter)
    if not data.endswith((b"\r", b"\n")):
        raise PartialReply(f"reply to {letter} cut short: {_shown(data)}", command=letter, raw=data)
    body = data.rstrip(b"\r\n")
    if b"\r" in body or b"\n" in body:
        raise MalformedReply(f"reply to {letter} holds several lines: {_shown(data)}", command=letter, raw=data)
    parts = body.split(b",")
    head = parts[0]
    if head == ERROR_LETTER.encode():
        raise CommandRejected(f"robot rejected command {letter}: {_shown(body)}", command=letter, raw=data)
    if head != letter.lower().encode():
        raise WrongReplyLetter(
            f"reply to {letter} should start with {letter.lower()!r}, got {head[:8]!r}",
            command=letter,
            raw=data,
        )
    return _decode_values(spec, parts[1:], data)


def _shown(data: bytes) -> str:
    """A reply as an error message quotes it: at most SHOWN_BYTES of it, and its length when cut."""
    if len(data) <= SHOWN_BYTES:
        return repr(data)
    return f"{data[:SHOWN_BYTES]!r}... ({len(data):,} bytes)"


def _decode_values(spec: CommandSpec, parts: list[bytes], raw: bytes) -> Reply:
    letter = spec.letter
    # B: "b,<firmware>,<protocol>"; some Koala firmwares answer one token ("b,A-02"), accepted too.
    expected = {"version": (1, 2), "ack": (0,), "pair": (2,), "sensors": (N_SENSORS,)}[spec.reply]
    if len(parts) not in expected:
        wanted = " or ".join(map(str, expected))
        raise WrongValueCount(
            f"reply to {letter} should carry {wanted} values, got {len(parts)}",
            command=letter,
            raw=raw,
        )
    if spec.reply == "ack":
        return Ack(letter)
    if spec.reply == "version":
        if not all(_TOKEN.fullmatch(p) for p in parts):
            raise MalformedReply(f"bad version reply: {_shown(raw)}", command=letter, raw=raw)
        return Version(parts[0].decode("ascii"), parts[1].decode("ascii") if len(parts) == 2 else "")
    if not all(_INT.fullmatch(p) for p in parts):
        raise MalformedReply(f"reply to {letter} holds a non-integer value: {_shown(raw)}", command=letter, raw=raw)
    values = tuple(int(p) for p in parts)
    if spec.reply == "pair":
        if not all(INT_MIN <= v <= INT_MAX for v in values):
            raise MalformedReply(f"reply to {letter}: value out of range: {_shown(raw)}", command=letter, raw=raw)
        return Speeds(*values) if letter == "E" else Counters(*values)
    if not all(0 <= v <= SENSOR_MAX for v in values):
        raise MalformedReply(f"reply to {letter}: reading outside 0..{SENSOR_MAX}: {_shown(raw)}", command=letter,
                             raw=raw)
    return SensorValues(letter, values)
