"""A look at a dask scheduler's address before dask connects to it, bounded in time and in memory.

dask reads a peer's first message by its 8-byte length, allocating that many bytes before they arrive, and
retries a refused connection until its timeout: a wrong address (nothing listening, a web server, a bogus
peer claiming a message of 8 GiB) costs seconds and memory before a traceback. So bprog first opens a plain
socket itself: a dask scheduler greets a new connection at once with a short message (58 bytes from
distributed 2026.8), whose length is read and bounded by :data:`GREETING_BYTES` before any of it is. Only an
address that answers so is handed to dask.

This guards against a wrong address, not a hostile scheduler: the scheduler is trusted with the work
(dask unpickles what it sends), as docs/security.md says.
"""

from __future__ import annotations

import socket
import struct
import time

from .options import ClusterError

GREETING_BYTES = 64 * 1024  # the longest first message accepted from a scheduler
_LENGTH = struct.Struct("<Q")  # dask's frame header: the message's length, 8 bytes little-endian


def probe(host: str, port: int, address: str, timeout: float) -> None:
    """Connect to ``host:port`` and read a dask greeting within ``timeout`` seconds in all, or refuse in one line
    naming ``address``."""
    deadline = time.monotonic() + timeout
    try:
        with socket.create_connection((host, port), timeout=timeout) as connection:
            (length,) = _LENGTH.unpack(_receive(connection, _LENGTH.size, deadline, address, timeout))
            if not 0 < length <= GREETING_BYTES:
                raise ClusterError(f"--scheduler {address}: the peer's first message claims {length:,} bytes, where "
                                   f"a dask scheduler's greeting takes at most {GREETING_BYTES:,}: not a dask "
                                   "scheduler")
            _receive(connection, length, deadline, address, timeout)
    except OSError as exc:  # refused, unreachable, a name that does not resolve
        reason = exc.strerror or type(exc).__name__
        raise ClusterError(f"cannot reach the dask scheduler at {address}: {reason}") from None


def _receive(connection: socket.socket, count: int, deadline: float, address: str, timeout: float) -> bytes:
    """``count`` bytes (at most GREETING_BYTES) read before ``deadline``."""
    received = bytearray()
    while len(received) < count:
        left = deadline - time.monotonic()
        if left <= 0:
            raise _silent(address, timeout, received)
        connection.settimeout(left)
        try:
            chunk = connection.recv(min(count - len(received), GREETING_BYTES))
        except socket.timeout:
            raise _silent(address, timeout, received) from None
        if not chunk:
            raise ClusterError(f"--scheduler {address}: the peer closed the connection before greeting as a dask "
                               "scheduler does")
        received += chunk
    return bytes(received)


def _silent(address: str, timeout: float, received: bytearray) -> ClusterError:
    what = "no greeting" if not received else f"only {len(received)} bytes of a greeting"
    return ClusterError(f"--scheduler {address}: {what} within the connect timeout of {timeout:g} s: not a dask "
                        "scheduler, or one too busy (--connect-timeout SECONDS waits longer)")
