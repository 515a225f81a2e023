"""Shared test set-up: paths, and a fixed hypothesis profile."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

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

    config = quick(ExperimentConfig(seed=7))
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
