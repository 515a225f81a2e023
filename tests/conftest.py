"""Shared test set-up: paths, and a fixed hypothesis profile."""

from __future__ import annotations

import os
import select
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import settings

from koala import protocol

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"

settings.register_profile("bprog", deadline=None, derandomize=True, print_blob=True)
settings.load_profile("bprog")


def pytest_configure(config) -> None:
    """The program cache (bprog.cache) of the whole run, collection included, in a temporary folder: the suite
    never writes to the user's cache. Subprocesses inherit it; BPROG_CACHE=0 set outside is ignored here."""
    import os
    import tempfile

    config._bprog_cache = tempfile.mkdtemp(prefix="bprog-cache-")
    os.environ["BPROG_CACHE_DIR"] = config._bprog_cache
    os.environ.pop("BPROG_CACHE", None)


def pytest_unconfigure(config) -> None:
    import shutil

    folder = getattr(config, "_bprog_cache", None)
    if folder:
        shutil.rmtree(folder, ignore_errors=True)


def run_cli(capsys, *argv: str, stdin: str = "") -> tuple[int, str, str]:
    """``bprog ARGV`` in this process, with ``stdin`` as its standard input: (status, stdout, stderr)."""
    import io
    import sys

    from bprog.cli import main

    old, sys.stdin = sys.stdin, io.StringIO(stdin)
    try:
        status = main(list(argv))
    finally:
        sys.stdin = old
    captured = capsys.readouterr()
    return status, captured.out, captured.err


@pytest.fixture
def write_spec(tmp_path):
    """Write spec text to a file in a temporary folder and return its path."""

    def write(text: str, name: str = "spec.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.fixture(scope="session")
def learned_koala():
    """The Koala proximity map learned as the experiment does, from a shortened run (about 3 s)."""
    import numpy as np

    import bprog
    from koala.experiment.config import ExperimentConfig, quick
    from koala.experiment.exploration import learning_series, run_exploration
    from koala.experiment.prediction import learn_prediction, records_for
    from koala.experiment.sensor import learn_sensor_model, record_sensor_data

    # The ideal robot: the tests that use this map run it in the simulator's default (ideal) world and check its
    # figures; the realistic profile has tests of its own (tests/koala/test_koala_sim_profile.py).
    config = quick(ExperimentConfig(seed=7, sim_profile="ideal"))
    rng = np.random.default_rng(config.seed)
    sensor_data = record_sensor_data(config, rng)
    log = run_exploration(config, rng)
    out = {"config": config, "sensor_data": sensor_data, "log": log}
    for kind, spec in (("plain", config.map_spec), ("circular", config.circular_map_spec)):
        sensed = learn_sensor_model(bprog.load(spec), sensor_data)
        series, confusion = learning_series(sensed, log, rng)
        out[kind] = learn_prediction(sensed, records_for(series, config.lag_of(900)))
        out[f"{kind}_series"], out[f"{kind}_confusion"] = series, confusion
    return out


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory):
    """A dask.distributed scheduler and two workers on 127.0.0.1 (real processes), for the whole session."""
    from cluster import LocalCluster

    cluster = LocalCluster(tmp_path_factory.mktemp("dask-cluster"))
    try:
        yield cluster.start(workers=2)
    finally:
        cluster.stop()


# A scripted peer on the master side of a pseudo-terminal, for the real-serial path (pyserial).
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


