"""Run a peer's call that may blow up in a forked child, under a memory limit and a timeout.

pgmpy's map_query builds the joint of the searched variables and its
rejection sampler draws 1/P(evidence) times more rows than asked: either
can take the machine down. The child inherits the parent's objects (fork,
no pickling of models), limits its address space, times its own work and
sends back a small result; the parent kills it (by its pid) at the timeout.
"""

from __future__ import annotations

import multiprocessing
import os
import resource
import traceback
from dataclasses import dataclass
from typing import Any, Callable

GIB = 1024**3


@dataclass(frozen=True)
class Outcome:
    value: Any = None
    error: str = ""  # empty when the call returned

    @property
    def ok(self) -> bool:
        return not self.error


def _address_space() -> int:
    """This process's virtual size in bytes (the child's limit is set above it)."""
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    return 0


def _child(fn: Callable[[], Any], extra_memory: int, conn) -> None:
    try:
        limit = _address_space() + extra_memory
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        conn.send(Outcome(fn()))
    except MemoryError:
        conn.send(Outcome(error=f"out of memory (limit {extra_memory / GIB:g} GiB above the parent's size)"))
    except BaseException as exc:  # the peer's failure is a result to report, whatever it is
        last = traceback.extract_tb(exc.__traceback__)[-1:]
        where = f" ({os.path.basename(last[0].filename)}:{last[0].lineno})" if last else ""
        conn.send(Outcome(error=f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}{where}"))
    finally:
        conn.close()


def guarded(fn: Callable[[], Any], timeout: float, extra_memory: int = 4 * GIB) -> Outcome:
    """``fn()`` in a forked child; its value, or why it gave none (error, memory limit, timeout)."""
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)
    child = context.Process(target=_child, args=(fn, extra_memory, send), daemon=True)
    child.start()
    send.close()
    try:
        if receive.poll(timeout):
            try:
                return receive.recv()
            except EOFError:
                pass
        else:
            return Outcome(error=f"timed out after {timeout:g} s")
    finally:
        if child.is_alive():
            child.kill()
        child.join()
        receive.close()
    return Outcome(error=f"the child died (exit code {child.exitcode}; memory limit "
                         f"{extra_memory / GIB:g} GiB above the parent's size)")
