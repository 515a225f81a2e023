"""The command-line options of where work runs, apart from the executors (which import multiprocessing):
a command adds them to its parser at no cost, and :func:`where_from_args` checks them before anything starts.

``--scheduler`` is parsed here, never by dask: ``tcp://HOST:PORT`` (HOST a name, an IPv4 address or an IPv6
address in brackets, PORT 1 to 65535); ``--workers`` is a whole number from 1 to :func:`max_workers`;
``--connect-timeout`` a number of seconds from 0.1 to :data:`MAX_CONNECT_TIMEOUT`. Each mistake is one line.
"""

from __future__ import annotations

import argparse
import ipaddress
import os
import re
from dataclasses import dataclass

from ..errors import BprogError, excerpt

CLUSTER_EXTRA = "bprog[cluster]"
PROTOCOLS = ("tcp",)  # dask's tls, ws, wss, ucx and inproc need settings bprog does not pass (or a library)
CONNECT_TIMEOUT = 5.0  # seconds to reach the scheduler and read its greeting, by default
MAX_CONNECT_TIMEOUT = 600.0
WORKERS_PER_CPU = 4  # --workers takes up to this many local processes a CPU
_HOST = re.compile(r"^(?=.{1,253}$)[A-Za-z0-9_](?:[A-Za-z0-9_-]{0,61}[A-Za-z0-9_])?"
                   r"(?:\.[A-Za-z0-9_](?:[A-Za-z0-9_-]{0,61}[A-Za-z0-9_])?)*\.?$")


class OptionError(BprogError):
    """An option of where work runs is malformed or out of its range."""


class ClusterError(BprogError):
    """The cluster cannot be used: a malformed address, the extra not installed, the scheduler not reached."""


@dataclass(frozen=True)
class Scheduler:
    """A dask scheduler's address, checked: ``tcp://HOST:PORT``."""

    protocol: str
    host: str
    port: int

    @property
    def text(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"{self.protocol}://{host}:{self.port}"


@dataclass(frozen=True)
class Where:
    """Where work runs: ``workers`` local processes (None: the CPU count), or the cluster at ``scheduler``."""

    workers: int | None = None
    scheduler: Scheduler | None = None
    connect_timeout: float = CONNECT_TIMEOUT


def add_executor_arguments(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """``--workers N | --scheduler ADDRESS`` (mutually exclusive), and ``--connect-timeout SECONDS``."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", default=None, metavar="N",
                       help=f"local worker processes, 1 to {WORKERS_PER_CPU} x the CPU count (default: the CPU "
                            "count; 1 runs serially)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help=f"run on a dask.distributed cluster, tcp://HOST:PORT (needs {CLUSTER_EXTRA})")
    parser.add_argument("--connect-timeout", default=None, metavar="SECONDS",
                        help=f"seconds to reach the --scheduler and read its greeting (default {CONNECT_TIMEOUT:g})")


def max_workers() -> int:
    """The most local worker processes ``--workers`` takes: WORKERS_PER_CPU a CPU."""
    return WORKERS_PER_CPU * (os.cpu_count() or 1)


def where_from_args(args: argparse.Namespace) -> Where:
    """The checked ``--workers``, ``--scheduler`` and ``--connect-timeout`` of a parsed command line."""
    timeout = getattr(args, "connect_timeout", None)
    if timeout is not None and args.scheduler is None:
        raise OptionError("--connect-timeout goes with --scheduler ADDRESS")
    workers = None if args.workers is None else parse_workers(str(args.workers))
    scheduler = None if args.scheduler is None else parse_scheduler(args.scheduler)
    return Where(workers, scheduler, CONNECT_TIMEOUT if timeout is None else parse_timeout(str(timeout)))


def parse_workers(text: str) -> int:
    """``--workers N``: a whole number from 1 to :func:`max_workers`, refused before any process starts."""
    most = max_workers()
    if not re.fullmatch(r"\s*\d{1,20}\s*", text):
        raise OptionError(f"--workers {excerpt(repr(text))}: expected a whole number from 1 to {most}")
    count = int(text)
    if not 1 <= count <= most:
        raise OptionError(f"--workers {excerpt(str(count))}: expected a whole number from 1 to {most} "
                          f"({WORKERS_PER_CPU} x the {most // WORKERS_PER_CPU} CPUs)")
    return count


def parse_timeout(text: str) -> float:
    """``--connect-timeout SECONDS``: from 0.1 to MAX_CONNECT_TIMEOUT."""
    try:
        seconds = float(text)
    except ValueError:
        seconds = float("nan")
    if not 0.1 <= seconds <= MAX_CONNECT_TIMEOUT:  # (NaN too)
        raise OptionError(f"--connect-timeout {excerpt(repr(text))}: expected seconds from 0.1 to "
                          f"{MAX_CONNECT_TIMEOUT:g}")
    return seconds


def parse_scheduler(text: str) -> Scheduler:
    """``--scheduler tcp://HOST:PORT`` checked before any connection: protocol, host and port."""
    shown = excerpt(repr(text))
    protocol, sep, rest = text.partition("://")
    if not sep:
        raise ClusterError(f"--scheduler {shown}: expected a scheduler address tcp://HOST:PORT")
    if protocol.lower() not in PROTOCOLS:
        raise ClusterError(f"--scheduler {shown}: protocol {excerpt(repr(protocol))} is not supported; supported: "
                          f"{', '.join(p + '://' for p in PROTOCOLS)}")
    host, port = _host_and_port(rest, shown)
    return Scheduler(protocol.lower(), host, port)


def _host_and_port(rest: str, shown: str) -> tuple[str, int]:
    if rest.startswith("["):
        inside, closed, after = rest[1:].partition("]")
        if not closed:
            raise ClusterError(f"--scheduler {shown}: an IPv6 address opened with [ is never closed with ]")
        host, port_text = inside, after[1:] if after.startswith(":") else None
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise ClusterError(f"--scheduler {shown}: {excerpt(repr(host))} is not an IPv6 address") from None
    else:
        host, colon, port_text = rest.rpartition(":")
        if not colon:
            host, port_text = rest, None
        if not _HOST.match(host):
            raise ClusterError(f"--scheduler {shown}: {excerpt(repr(host))} is not a host name or an IPv4 address "
                              "(an IPv6 address is written in brackets, tcp://[::1]:8786)")
    if port_text is None or not re.fullmatch(r"\d{1,5}", port_text) or not 1 <= int(port_text) <= 65535:
        raise ClusterError(f"--scheduler {shown}: expected a port from 1 to 65535 after the host "
                          f"(tcp://HOST:PORT), got {excerpt(repr(port_text or ''))}")
    return host, int(port_text)
