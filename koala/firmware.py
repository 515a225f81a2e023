"""An in-process simulated Koala that speaks the serial protocol's bytes.

:class:`SimulatedKoala` is a :class:`~koala.transport.Transport`: bytes
written to it are parsed line by line, as the robot's firmware would, and
drive a :class:`~koala.sim.Simulator`; the replies wait in an output buffer
for :meth:`read_line`. Time does not pass here: the caller's clock advances
the simulator (see :class:`koala.sim.SimulatedClock`).
"""

from __future__ import annotations

from collections import deque

from koala import protocol
from koala.errors import CommandError, TransportError
from koala.sim import Simulator

FIRMWARE_VERSION = "sim-1"
PROTOCOL_VERSION = "1"


class SimulatedKoala:
    """The firmware of a simulated Koala, as a byte transport: the command lines written are executed on the
    simulator at once, and their replies wait to be read.

    :param simulator: the simulated robot and arena (a :class:`~koala.sim.Simulator`).
    :param version: the firmware and protocol versions the ``B`` command answers.
    """

    def __init__(self, simulator: Simulator, *, version: tuple[str, str] = (FIRMWARE_VERSION, PROTOCOL_VERSION)) -> None:
        self.simulator = simulator
        self.version = version
        self._incoming = b""
        self._replies: deque[bytes] = deque()
        self._closed = False
        self.commands_seen = 0

    def write(self, data: bytes) -> None:
        """Execute each complete command line in ``data`` (a partial line waits for the rest).

        :param data: the bytes sent.
        :raises TransportError: if the link is closed.
        """
        self._check_open()
        lines, self._incoming = protocol.split_lines(self._incoming + data)
        for line in lines:
            self.commands_seen += 1
            self._replies.append(self.execute(line))

    def read_line(self, timeout: float) -> bytes:
        """The oldest reply not yet read (the firmware answers at once: no wait).

        :param timeout: unused: there is never anything to wait for.
        :returns: the reply line, or ``b""`` if none is waiting.
        :raises TransportError: if the link is closed.
        """
        self._check_open()
        return self._replies.popleft() if self._replies else b""

    def discard_input(self) -> None:
        """Drop the replies not yet read."""
        self._replies.clear()

    def close(self) -> None:
        """Close the link: a later write or read raises :class:`TransportError`."""
        self._closed = True

    def execute(self, line: bytes) -> bytes:
        """The firmware's reply to one command line (without terminator).

        :param line: the command line.
        :returns: the reply line (``z`` for a command it does not understand).
        """
        try:
            letter, args = protocol.parse_command(line)
        except CommandError:
            return protocol.encode_error_reply()
        sim = self.simulator
        if letter == "B":
            return protocol.encode_reply("B", self.version)
        if letter == "D":
            sim.set_speeds(*args)
            return protocol.encode_reply("D")
        if letter == "E":
            return protocol.encode_reply("E", sim.speeds)
        if letter == "G":
            sim.set_counters(*args)
            return protocol.encode_reply("G")
        if letter == "H":
            return protocol.encode_reply("H", _wrap32(sim.counters))
        if letter == "N":
            return protocol.encode_reply("N", tuple(int(v) for v in sim.read_proximity()))
        if letter == "O":
            return protocol.encode_reply("O", tuple(int(v) for v in sim.read_ambient()))
        return protocol.encode_error_reply()  # a command in the table but not in this firmware

    def _check_open(self) -> None:
        if self._closed:
            raise TransportError("simulated Koala link is closed")


def _wrap32(values: tuple[int, int]) -> tuple[int, int]:
    """Counters wrap around as 32-bit signed integers, as on the robot."""
    return tuple(((v + 2**31) % 2**32) - 2**31 for v in values)  # type: ignore[return-value]
