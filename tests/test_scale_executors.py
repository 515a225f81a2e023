"""Where work runs: serially, on local worker processes, on a dask cluster; dask only when asked for."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

import pytest

from bprog import BprogError
from bprog.scale import ClusterError, LocalExecutor, SerialExecutor, WorkerLost, executor

from conftest import ROOT


def test_the_serial_executor_runs_at_once_and_keeps_errors_in_the_future():
    serial = SerialExecutor()
    assert serial.submit(math.sqrt, 16.0).result() == 4.0
    failed = serial.submit(math.sqrt, -1.0)
    assert failed.done() and isinstance(failed.exception(), ValueError)
    assert list(serial.map(abs, [-1, 2, -3])) == [1, 2, 3]


def test_choosing_where_to_run():
    assert isinstance(executor(workers=1), SerialExecutor)
    with pytest.raises(BprogError, match="give --workers or --scheduler, not both"):
        executor(workers=2, scheduler="tcp://127.0.0.1:8786")
    with pytest.raises(BprogError, match=r"^--workers 0: expected a whole number from 1 to \d+ \(4 x the \d+ CPUs\)$"):
        executor(workers=0)
    with pytest.raises(ClusterError, match=r"--scheduler '127.0.0.1': expected a scheduler address tcp://HOST:PORT"):
        executor(scheduler="127.0.0.1")


def test_a_lost_local_worker_costs_only_its_own_task():
    with LocalExecutor(2) as local:
        slow = local.submit(time.sleep, 1.5)  # on one worker while the other dies
        lost = local.submit(os._exit, 3)
        with pytest.raises(WorkerLost, match="a worker process died while running _exit"):
            lost.result(timeout=60)
        after = [local.submit(math.factorial, n) for n in (5, 6, 7)]  # the lost worker's place gets a new process
        assert slow.result(timeout=60) is None
        assert [f.result(timeout=60) for f in after] == [120, 720, 5040]


def without_dask(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter where ``import distributed`` fails, as without the extra."""
    prelude = "import sys\nsys.modules['distributed'] = None\n"
    return subprocess.run([sys.executable, "-c", prelude + code], capture_output=True, text=True, cwd=ROOT,
                          timeout=120)


def test_without_the_extra_scheduler_fails_with_one_line_naming_it(tmp_path):
    (tmp_path / "ev.csv").write_text("Wet\nwet\n")
    bprog = without_dask("from bprog.cli import main\nsys.exit(main(['ask', 'specs/examples/sprinkler.yaml', "
                         f"'P(Rain | Wet)', '--batch', '{tmp_path}/ev.csv', '--out', '{tmp_path}/o.csv', "
                         "'--scheduler', 'tcp://127.0.0.1:8786']))")
    assert bprog.returncode == 2
    assert bprog.stderr == ("bprog: --scheduler needs dask.distributed: install the extra, "
                            "pip install 'bprog[cluster]'\n")
    koala = without_dask("from koala.cli import main\nsys.exit(main(['sweep', '--seeds', '0-1', '--out', "
                         f"'{tmp_path}/sweep', '--scheduler', 'tcp://127.0.0.1:8786']))")
    assert koala.returncode == 2
    assert koala.stderr == ("koala sweep: --scheduler needs dask.distributed: install the extra, "
                            "pip install 'bprog[cluster]'\n")
    assert not (tmp_path / "o.csv").exists() and not (tmp_path / "sweep").exists()


def test_dask_is_imported_only_when_asked_for(tmp_path):
    (tmp_path / "ev.csv").write_text("Wet\nwet\ndry\n")
    done = subprocess.run(
        [sys.executable, "-c", "import sys\nfrom bprog.cli import main\nimport koala.cli\n"
         f"main(['ask', 'specs/examples/sprinkler.yaml', 'P(Rain | Wet)', '--batch', '{tmp_path}/ev.csv', "
         f"'--out', '{tmp_path}/o.csv', '--workers', '1'])\n"
         "print(sorted(m for m in sys.modules if m.split('.')[0] in ('distributed', 'dask')))"],
        capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == "[]"


def test_an_unreachable_scheduler_is_one_error():
    import socket

    from bprog.scale import cluster_executor

    with socket.socket() as s:  # a free port on 127.0.0.1 that nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ClusterError, match=f"^cannot reach the dask scheduler at tcp://127.0.0.1:{port}: ") as caught:
        cluster_executor(f"tcp://127.0.0.1:{port}", timeout=1)
    assert "\n" not in str(caught.value)
