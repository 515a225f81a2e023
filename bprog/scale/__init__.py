"""Scale-out: run work on local processes or a dask.distributed cluster behind one executor interface.

:mod:`.executors` (where work runs), :mod:`.batch` (``bprog ask --batch``),
:mod:`.learn` (``bprog learn`` from many files), :mod:`.atomic` (write then rename).
"""

from .executors import (CLUSTER_EXTRA, ClusterError, DaskExecutor, LocalExecutor, SerialExecutor, WorkerLost,
                        add_executor_arguments, cluster_executor, executor, executor_from_args)

__all__ = [
    "CLUSTER_EXTRA", "ClusterError", "DaskExecutor", "LocalExecutor", "SerialExecutor", "WorkerLost",
    "add_executor_arguments", "cluster_executor", "executor", "executor_from_args",
]
