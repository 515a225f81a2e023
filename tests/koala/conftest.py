"""Fixtures of the Koala tests: a scripted peer on the master side of a pseudo-terminal."""

from __future__ import annotations

import os
import select
import threading
import time
from collections.abc import Callable

import pytest

from koala import protocol

Script = Callable[[bytes], list[bytes]]  # command line -> chunks to send back


class Peer:
    """A thread on the master side of a pty, answering each command line by a script."""

    def __init__(self, script: Script, *, chunk_delay: float = 0.0) -> None:
        self.master, self.slave = os.openpty()
        self.path = os.ttyname(self.slave)
        self.script = script
        self.chunk_delay = chunk_delay
        self.received: list[bytes] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        buffer = b""
        while not self._stop.is_set():
            ready, _, _ = select.select([self.master], [], [], 0.02)
            if not ready:
                continue
            try:
                buffer += os.read(self.master, 1024)
            except OSError:
                return
            lines, buffer = protocol.split_lines(buffer)
            for line in lines:
                self.received.append(line)
                for chunk in self.script(line):
                    os.write(self.master, chunk)
                    if self.chunk_delay:
                        time.sleep(self.chunk_delay)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        os.close(self.master)
        os.close(self.slave)


@pytest.fixture
def peer_factory():
    peers: list[Peer] = []

    def make(script: Script, **kwargs) -> Peer:
        peer = Peer(script, **kwargs)
        peers.append(peer)
        return peer

    yield make
    for peer in peers:
        peer.close()


