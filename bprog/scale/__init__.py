"""Scale-out: run work on local processes or a dask.distributed cluster behind one executor interface.

:mod:`.executors` (where work runs), :mod:`.batch` (``bprog ask --batch``),
:mod:`.learn` (``bprog learn`` from many files), :mod:`.atomic` (write then rename).
"""


__all__ = [
    "CLUSTER_EXTRA", "ClusterError", "DaskExecutor", "LocalExecutor", "SerialExecutor", "WorkerLost",
    "add_executor_arguments", "cluster_executor", "executor", "executor_from_args",
]


def __getattr__(name: str):
    # The executors import multiprocessing: loaded on first use, so a command that runs no work elsewhere
    # (`bprog ask` without --batch) does not pay for them.
    if name in __all__:
        from . import executors

        return getattr(executors, name)
    raise AttributeError(f"module 'bprog.scale' has no attribute {name!r}")
