"""A real dask.distributed cluster on 127.0.0.1 for tests: one ``dask scheduler`` and N ``dask worker`` processes.

Each process is a subprocess in its own session (so a worker's nanny and its
worker process are killed together), on random free ports of 127.0.0.1, with
its log in the test's folder. :meth:`LocalCluster.stop` tears it all down.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

DASK = str(Path(sys.executable).with_name("dask"))


@dataclass
class LocalCluster:
    folder: Path
    address: str = ""
    scheduler: subprocess.Popen | None = None
    workers: list[subprocess.Popen] = field(default_factory=list)
    logs: list = field(default_factory=list)

    def start(self, workers: int, timeout: float = 90) -> "LocalCluster":
        record = self.folder / "scheduler.json"
        self.scheduler = self._spawn("scheduler", ["scheduler", "--host", "127.0.0.1", "--port", "0",
                                                   "--no-dashboard", "--scheduler-file", str(record)])
        deadline = time.monotonic() + timeout
        while not self.address:
            if self.scheduler.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"the dask scheduler did not start: {self.log('scheduler')}")
            try:
                self.address = json.loads(record.read_text())["address"]
            except (OSError, ValueError, KeyError):
                time.sleep(0.1)
        for _ in range(workers):
            self.add_worker()
        self.wait_for_workers(workers, deadline - time.monotonic())
        return self

    def add_worker(self) -> None:
        name = f"worker-{len(self.workers)}"
        (self.folder / name).mkdir()
        self.workers.append(self._spawn(name, ["worker", self.address, "--host", "127.0.0.1", "--nthreads", "1",
                                               "--no-dashboard", "--name", name, "--local-directory",
                                               str(self.folder / name)]))

    def wait_for_workers(self, n: int, timeout: float = 90) -> None:
        from distributed import Client

        with Client(self.address, timeout=30, set_as_default=False) as client:
            client.wait_for_workers(n, timeout=timeout)

    def running_workers(self) -> int:
        from distributed import Client

        with Client(self.address, timeout=30, set_as_default=False) as client:
            return len(client.scheduler_info()["workers"])

    def kill_worker(self, k: int) -> None:
        """SIGKILL worker ``k`` and its nanny: a machine lost, not a worker shutting down."""
        os.killpg(self.workers[k].pid, signal.SIGKILL)
        self.workers[k].wait(30)

    def stop(self) -> None:
        for process in [*self.workers, self.scheduler]:
            if process is not None and process.poll() is None:
                os.killpg(process.pid, signal.SIGTERM)
        for process in [*self.workers, self.scheduler]:
            if process is None:
                continue
            try:
                process.wait(20)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait(20)
        for log in self.logs:
            log.close()

    def log(self, name: str) -> str:
        return (self.folder / f"{name}.log").read_text(errors="replace")[-3000:]

    def _spawn(self, name: str, argv: list[str]) -> subprocess.Popen:
        log = open(self.folder / f"{name}.log", "w")
        self.logs.append(log)
        env = {**os.environ, "DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__GIL__ENABLED": "false"}
        return subprocess.Popen([DASK, *argv], stdout=log, stderr=subprocess.STDOUT, cwd=self.folder,
                                start_new_session=True, stdin=subprocess.DEVNULL, env=env)
