"""The command-line options of where work runs, apart from the executors (which import multiprocessing):
a command adds them to its parser at no cost."""

from __future__ import annotations

import argparse

CLUSTER_EXTRA = "bprog[cluster]"


def add_executor_arguments(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--workers N | --scheduler ADDRESS`` (mutually exclusive)."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="local worker processes (default: the CPU count; 1 runs serially)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help=f"run on a dask.distributed cluster, e.g. tcp://HOST:8786 (needs {CLUSTER_EXTRA})")
