"""Where parallel work runs: one ``concurrent.futures.Executor``-shaped interface, three places.

- :class:`SerialExecutor` runs each task at once, in this process (``--workers 1``).
- :class:`LocalExecutor` runs tasks on N local worker processes (``--workers N``,
  the default with N the CPU count). Each worker is its own one-process pool fed
  from one shared queue, so a lost worker process fails only the task it was
  running (with :class:`WorkerLost`) and the next task gets a fresh process.
- :func:`cluster_executor` runs tasks on an existing dask.distributed cluster
  (``--scheduler tcp://HOST:PORT``). dask.distributed is the optional extra
  ``bprog[cluster]``, imported only here, only when asked for; dask itself
  reschedules the task of a lost worker on another one.

Tasks must be picklable module-level functions of picklable arguments, and
must not start process pools of their own (dask's worker processes are
daemonic and cannot have children).
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import queue
import threading
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable

from ..errors import BprogError, excerpt

from .options import (CLUSTER_EXTRA, CONNECT_TIMEOUT, ClusterError, add_executor_arguments,  # noqa: F401
                      max_workers, parse_scheduler, parse_workers, where_from_args)
from .probe import probe


class WorkerLost(BprogError):
    """The worker process running a task died before the task finished."""


class SerialExecutor(Executor):
    """Runs each task when it is submitted, in this process; its future is already done."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        future.set_running_or_notify_cancel()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # the caller sees it through the future, as with any executor
            future.set_exception(exc)
        return future


class LocalExecutor(Executor):
    """``workers`` local processes (started with ``spawn``), each fed from one shared queue of tasks."""

    def __init__(self, workers: int, start_method: str = "spawn") -> None:
        if not 1 <= workers <= max_workers():  # each is a thread and, once it has work, a process
            raise BprogError(f"--workers: expected a whole number from 1 to {max_workers()}, got {workers}")
        self.workers = workers
        self._context = multiprocessing.get_context(start_method)
        self._tasks: queue.SimpleQueue = queue.SimpleQueue()
        self._closed = False
        self._threads = [threading.Thread(target=self._serve, name=f"bprog-worker-{k}", daemon=True)
                         for k in range(workers)]
        for thread in self._threads:
            thread.start()

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        if self._closed:
            raise RuntimeError("cannot submit to an executor that was shut down")
        future: Future = Future()
        self._tasks.put((future, fn, args, kwargs))
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._closed = True
        if cancel_futures:
            while True:
                try:
                    task = self._tasks.get_nowait()
                except queue.Empty:
                    break
                if task is not None:
                    task[0].cancel()
        for _ in self._threads:
            self._tasks.put(None)
        if wait:
            for thread in self._threads:
                thread.join()

    def _serve(self) -> None:
        """One worker: its own one-process pool, replaced when its process dies."""
        pool: ProcessPoolExecutor | None = None
        try:
            while (task := self._tasks.get()) is not None:
                future, fn, args, kwargs = task
                if not future.set_running_or_notify_cancel():
                    continue
                if pool is None:
                    pool = ProcessPoolExecutor(1, mp_context=self._context)
                try:
                    future.set_result(pool.submit(fn, *args, **kwargs).result())
                except BrokenProcessPool:
                    pool.shutdown(wait=False)
                    pool = None
                    future.set_exception(WorkerLost(f"a worker process died while running {_name(fn)}"))
                except BaseException as exc:
                    future.set_exception(exc)
        finally:
            if pool is not None:
                pool.shutdown()


class DaskExecutor(Executor):
    """A dask.distributed client's executor; shutting it down closes the client."""

    def __init__(self, client: Any) -> None:
        self.client = client
        self._executor = client.get_executor(pure=False)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        return self._executor.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._executor.shutdown(wait=wait)
        self.client.close()


def cluster_executor(address: str, timeout: float = CONNECT_TIMEOUT) -> DaskExecutor:
    """An executor on the dask.distributed scheduler at ``address`` (``tcp://HOST:PORT``): the address checked,
    then probed (:mod:`.probe`), then connected to, each within ``timeout`` seconds and in one line if it fails."""
    scheduler = parse_scheduler(address)
    try:
        from distributed import Client
    except ImportError:
        raise ClusterError(f"--scheduler needs dask.distributed: install the extra, pip install '{CLUSTER_EXTRA}'"
                           ) from None
    probe(scheduler.host, scheduler.port, scheduler.text, timeout)
    try:
        client = Client(scheduler.text, timeout=timeout, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - dask's errors (OSError, TimeoutError, its own) as one line
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise ClusterError(f"cannot use the dask scheduler at {scheduler.text}: {excerpt(detail)}") from None
    return DaskExecutor(client)


def executor(workers: int | None = None, scheduler: str | None = None,
             connect_timeout: float = CONNECT_TIMEOUT) -> Executor:
    """Where to run: a dask cluster if ``scheduler`` is given, else ``workers`` local processes
    (default: the CPU count; 1 runs serially, in this process), 1 to :func:`max_workers`."""
    if scheduler is not None:
        if workers is not None:
            raise BprogError("give --workers or --scheduler, not both")
        return cluster_executor(scheduler, connect_timeout)
    count = (os.cpu_count() or 1) if workers is None else parse_workers(str(workers))
    return SerialExecutor() if count == 1 else LocalExecutor(count)


def executor_from_args(args: argparse.Namespace) -> Executor:
    where = where_from_args(args)
    scheduler = None if where.scheduler is None else where.scheduler.text
    return executor(where.workers, scheduler, where.connect_timeout)


def _name(fn: Callable[..., Any]) -> str:
    return getattr(fn, "__qualname__", None) or type(fn).__name__
