"""The :class:`Robot` protocol and :class:`KoalaRobot`, which speaks it over a transport.

The control loop only ever sees a :class:`Robot`. :class:`KoalaRobot` turns
each call into one protocol exchange (command line out, reply line in) over a
:class:`~koala.transport.Transport`: a real serial port or the simulated
firmware, so the same bytes flow in both cases.
"""

from __future__ import annotations

from typing import Protocol, cast, runtime_checkable

import numpy as np

from koala import protocol
from koala.errors import ReplyTimeout
from koala.transport import Transport


@runtime_checkable
class Robot(Protocol):
    """What a controller needs from a Koala: sensors in, wheel speeds out."""

    def read_proximity(self) -> np.ndarray:
        """The 16 proximity readings (0..1023, higher when closer), as int64 array.

        :returns: the readings.
        """

    def read_ambient(self) -> np.ndarray:
        """The 16 ambient-light readings (0..1023, lower when brighter), as int64 array.

        :returns: the readings.
        """

    def set_speeds(self, left: int, right: int) -> None:
        """Command the left and right wheel speeds, in speed units.

        :param left: the left wheel's speed, in speed units.
        :param right: the right wheel's speed.
        """

    def close(self) -> None:
        """Release the robot (the link; motors are the caller's business)."""


class KoalaRobot:
    """A Koala driven through the K-Team ASCII protocol.

    Each method sends one command and decodes its reply; any fault raises a
    :class:`~koala.errors.ProtocolError` subclass.

    :param transport: the byte link (a :class:`SerialTransport`, or a :class:`SimulatedKoala`).
    :param timeout: the time allowed for one reply line, in seconds.
    :param terminator: the bytes that end a command line.
    :raises ValueError: if ``timeout`` is not positive.
    """

    def __init__(self, transport: Transport, *, timeout: float = 0.5, terminator: bytes = b"\r") -> None:
        if timeout <= 0:
            raise ValueError(f"timeout must be positive, got {timeout}")
        self.transport = transport
        self.timeout = timeout
        self.terminator = terminator

    def query(self, letter: str, *args: int) -> protocol.Reply:
        """Send one command and return its decoded reply (its type follows the letter).

        :param letter: the command's letter (``"N"``).
        :param args: its integer arguments.
        :returns: the decoded reply.
        :raises CommandError: if the command cannot be encoded.
        :raises ProtocolError: if the reply is missing, late or malformed.
        """
        line = protocol.encode_command(letter, *args, terminator=self.terminator)
        self.transport.discard_input()  # a late reply to an earlier command must not pass for this one
        self.transport.write(line)
        data = self.transport.read_line(self.timeout)
        if not data:
            raise ReplyTimeout(f"no reply to {letter} within {self.timeout} s", command=letter)
        return protocol.decode_reply(data, letter)

    def version(self) -> protocol.Version:
        """``B``: firmware and protocol versions.

        :returns: the versions.
        :raises ProtocolError: if the reply is missing, late or malformed.
        """
        return cast(protocol.Version, self.query("B"))

    def set_speeds(self, left: int, right: int) -> None:
        """``D,l,r``: wheel speeds in speed units.

        :param left: the left wheel's speed, in speed units.
        :param right: the right wheel's speed.
        """
        self.query("D", int(left), int(right))

    def read_speeds(self) -> protocol.Speeds:
        """``E``: current wheel speeds.

        :returns: the speeds.
        :raises ProtocolError: if the reply is missing, late or malformed.
        """
        return cast(protocol.Speeds, self.query("E"))

    def set_counters(self, left: int, right: int) -> None:
        """``G,l,r``: set the wheel position counters.

        :param left: the left counter's new value, in pulses.
        :param right: the right counter's.
        """
        self.query("G", int(left), int(right))

    def read_counters(self) -> protocol.Counters:
        """``H``: wheel position counters, in pulses.

        :returns: the counters.
        :raises ProtocolError: if the reply is missing, late or malformed.
        """
        return cast(protocol.Counters, self.query("H"))

    def read_proximity(self) -> np.ndarray:
        """``N``: the 16 proximity readings.

        :returns: the readings, as int64.
        :raises ProtocolError: if the reply is missing, late or malformed.
        """
        return self._sensors("N")

    def read_ambient(self) -> np.ndarray:
        """``O``: the 16 ambient-light readings.

        :returns: the readings, as int64.
        :raises ProtocolError: if the reply is missing, late or malformed.
        """
        return self._sensors("O")

    def close(self) -> None:
        """Close the transport."""
        self.transport.close()

    def _sensors(self, letter: str) -> np.ndarray:
        reply = cast(protocol.SensorValues, self.query(letter))
        return np.array(reply.values, dtype=np.int64)
