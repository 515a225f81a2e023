"""Byte links to a Koala: the :class:`Transport` protocol and the serial port.

A transport moves bytes and cuts the incoming stream into lines; it knows
nothing of the command set. :class:`SerialTransport` wraps pyserial (the
optional ``hardware`` extra, imported only when a port is opened);
:class:`koala.firmware.SimulatedKoala` is the in-process alternative.
"""

from __future__ import annotations

import time
from typing import Any, Protocol, runtime_checkable

from koala import protocol
from koala.errors import TransportError

_POLL = 0.005  # seconds: the serial port's read timeout, our polling interval


@runtime_checkable
class Transport(Protocol):
    """A bidirectional byte link to one robot."""

    def write(self, data: bytes) -> None:
        """Send bytes to the robot.

        :param data: the bytes (a command line).
        """

    def read_line(self, timeout: float) -> bytes:
        """Return the next reply line including its terminator.

        If no complete line arrives within ``timeout`` seconds, return what did
        arrive (possibly ``b""``); the caller decides whether that is a timeout
        or a partial reply.

        :param timeout: seconds to wait for a complete line.
        :returns: the line, or what arrived of it.
        """

    def discard_input(self) -> None:
        """Drop any bytes received but not yet read (stale replies)."""

    def close(self) -> None:
        """Release the link. Closing twice is harmless."""


class SerialTransport:
    """A Koala on a serial port, with the robot's line settings (38400 8N2).

    :param port: the serial device (``/dev/ttyUSB0``).
    :param baudrate: the line speed (the robot's: 38400).
    :param cr_grace: how long a lone CR waits for a following LF before it is taken as the end of the line
        (robots differ in the terminator they send), in seconds.
    :param serial_factory: replaces ``serial.Serial`` (for tests); by default pyserial is imported here,
        only when a port is actually opened.
    :raises TransportError: if the port cannot be opened, or pyserial is not installed (the ``hardware``
        extra).
    """

    def __init__(
        self,
        port: str,
        *,
        baudrate: int = protocol.BAUDRATE,
        cr_grace: float = 0.02,
        serial_factory: Any = None,
    ) -> None:
        if serial_factory is None:
            serial_factory = _pyserial_factory()
        try:
            self._port = serial_factory(
                port,
                baudrate=baudrate,
                bytesize=protocol.BYTESIZE,
                parity=protocol.PARITY,
                stopbits=protocol.STOPBITS,
                timeout=_POLL,
                write_timeout=1.0,
            )
        except Exception as exc:  # pyserial raises SerialException, ValueError or OSError
            raise TransportError(f"cannot open serial port {port}: {exc}") from exc
        self._buffer = b""
        self._cr_grace = cr_grace
        self.port = port

    def write(self, data: bytes) -> None:
        """Send bytes and flush them.

        :param data: the bytes.
        :raises TransportError: if the write fails.
        """
        try:
            self._port.write(data)
            self._port.flush()
        except Exception as exc:
            raise TransportError(f"write to {self.port} failed: {exc}") from exc

    def read_line(self, timeout: float) -> bytes:
        """The next line the robot sent, ended by LF, CR LF or a lone CR (see ``cr_grace``).

        :param timeout: seconds to wait for a complete line.
        :returns: the line with its terminator, or what arrived of it in time (possibly ``b""``).
        :raises TransportError: if the read fails.
        """
        deadline = time.monotonic() + timeout
        while True:
            line = self._take_line()
            if line is not None:
                return line
            if self._buffer.endswith(b"\r"):
                # Undecided: CR then LF, or a lone CR? Wait briefly for the LF.
                if not self._receive(self._cr_grace):
                    return self._cut(len(self._buffer))
                continue
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                return self._cut(len(self._buffer))
            self._receive(remaining)

    def discard_input(self) -> None:
        """Drop the bytes received but not read (stale replies).

        :raises TransportError: if the port cannot be flushed.
        """
        self._buffer = b""
        try:
            self._port.reset_input_buffer()
        except Exception as exc:
            raise TransportError(f"cannot flush {self.port}: {exc}") from exc

    def close(self) -> None:
        """Close the port (twice is harmless)."""
        port = getattr(self, "_port", None)
        if port is not None and port.is_open:
            port.close()

    def _take_line(self) -> bytes | None:
        """Cut the first complete line off the buffer, or return None."""
        for i, byte in enumerate(self._buffer):
            if byte == 0x0A:
                return self._cut(i + 1)
            if byte == 0x0D:
                if i + 1 == len(self._buffer):
                    return None
                return self._cut(i + 2 if self._buffer[i + 1] == 0x0A else i + 1)
        return None

    def _cut(self, end: int) -> bytes:
        line, self._buffer = self._buffer[:end], self._buffer[end:]
        return line

    def _receive(self, wait: float) -> bool:
        """Read what is available, waiting at most about ``wait`` s for the first byte.

        The port's own timeout stays at a short poll interval (changing it
        reconfigures the tty on every call), and we poll until ``wait`` is up.
        """
        deadline = time.monotonic() + wait
        try:
            while True:
                first = self._port.read(1)
                if first:
                    self._buffer += first + self._port.read(self._port.in_waiting or 0)
                    return True
                if time.monotonic() >= deadline:
                    return False
        except Exception as exc:
            raise TransportError(f"read from {self.port} failed: {exc}") from exc


def _pyserial_factory() -> Any:
    try:
        import serial  # optional dependency, imported only when a port is opened
    except ImportError as exc:
        raise TransportError("pyserial is needed for a real Koala: pip install 'bprog[hardware]'") from exc
    return serial.Serial
