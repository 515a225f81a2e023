"""The ``bprog`` console script (pyproject's entry point), apart from :mod:`bprog.cli` so that it sets its
process up before the command line's imports run.

Two things a one-shot command does not need from the interpreter, each measured on a cached ``bprog ask``
(docs/loading.md; the figures: bench/results/source-figures.md):

- The cyclic garbage collector's young generation is collected every 700 allocations by default: the
  imports and start of a command allocate tens of thousands of objects and few cycles, and the collector
  ran for nothing. The process's first threshold is raised to :data:`START_THRESHOLD`
  for its whole life (a cycle is still collected, only later).
- The teardown: once a command that leaves nothing to finish (``Command.done_at_return``: a plain
  ``bprog ask``) has returned, the interpreter would free every module and object one by one. The
  script flushes standard output and error and leaves with the status instead.
"""

from __future__ import annotations

import gc
import os
import sys

__all__ = ["START_THRESHOLD", "raise_collection_threshold", "script"]

START_THRESHOLD = 100_000  # net allocations between two collections of the young generation


def script() -> None:
    """``bprog`` with the process's arguments, then the exit (see the module's doc)."""
    raise_collection_threshold()
    from .cli import run_command  # its imports, and the command's, run with the threshold raised

    status, done = run_command(sys.argv[1:])
    if done:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except (OSError, ValueError):
            sys.exit(status)  # an output that cannot be flushed: the usual exit reports it
        os._exit(status)
    sys.exit(status)


def raise_collection_threshold(threshold: int = START_THRESHOLD) -> None:
    """The collector's first threshold raised to ``threshold`` for the rest of the process (left as it is if
    it is higher, or 0: the collector off)."""
    first, *older = gc.get_threshold()
    if first:
        gc.set_threshold(max(threshold, first), *older)


if __name__ == "__main__":
    script()
