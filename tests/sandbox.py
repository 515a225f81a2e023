"""Run bprog on hostile input in a child process with memory and time limits, and measure it.

``run_limited(argv, cwd)`` runs one ``bprog`` command line; ``run_batch(cases, cwd)``
runs many in one child (one interpreter start for all), each with its own
time limit. Both children run under ``RLIMIT_AS`` = :data:`MEMORY` (1 GiB of
address space: a stricter bound than 1 GiB of resident memory, and enough
for numpy, scipy and pgmpy, whose imports reserve about 350 MB) and an
``RLIMIT_CPU``; the peak resident memory is measured by the child itself
(``VmHWM`` of /proc/self/status: ``ru_maxrss`` would keep the resident size
of the test process it was forked from, 750 MB late in the suite) and returned.

Run as a script, this file is the child: ``sandbox.py REPORT one ARGV...`` or
``sandbox.py REPORT batch CASES.json``.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import resource
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

MEMORY = 1 << 30  # bytes of address space
CPU_SECONDS = 120  # a guard against a runaway child, not a measure of speed
HANG_SECONDS = 60  # wall time after which a child (or one case of a batch) is called hung
SCRIPT = Path(__file__).resolve()


@dataclass(frozen=True)
class Run:
    status: int
    out: str
    err: str
    peak_kb: int  # peak resident memory of the child (its VmHWM)
    seconds: float  # wall time of the command (or of the case, in a batch)


def _limits() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))
    resource.setrlimit(resource.RLIMIT_CPU, (CPU_SECONDS, CPU_SECONDS))


def _child(args: list[str], cwd: Path, stdin: str | None, env: dict[str, str] | None) -> tuple[int, str, str, dict]:
    with tempfile.TemporaryDirectory(prefix="bprog-sandbox-") as folder:
        report = Path(folder) / "report.json"
        full_env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", **(env or {})}
        done = subprocess.run([sys.executable, str(SCRIPT), str(report), *args], cwd=cwd, input=stdin,
                              capture_output=True, text=True, timeout=HANG_SECONDS * 4, preexec_fn=_limits,
                              env=full_env)
        measured = json.loads(report.read_text()) if report.exists() else {}
    return done.returncode, done.stdout, done.stderr, measured


def run_limited(argv: Sequence[str], cwd: Path, stdin: str | None = None,
                env: dict[str, str] | None = None) -> Run:
    """``bprog ARGV`` in a limited child; stdin is ``stdin`` (or empty)."""
    status, out, err, measured = _child(["one", *argv], cwd, stdin or "", env)
    return Run(status, out, err, measured.get("peak_kb", -1), measured.get("seconds", -1.0))


def run_batch(cases: Sequence[tuple[Sequence[str], str]], cwd: Path, env: dict[str, str] | None = None) -> list[Run]:
    """Each (argv, stdin) in one limited child, in turn; a case that hangs gets status -1."""
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as handle:
        json.dump([[list(argv), stdin] for argv, stdin in cases], handle)
    try:
        status, out, err, measured = _child(["batch", handle.name], cwd, "", env)
    finally:
        os.unlink(handle.name)
    if status != 0 or "runs" not in measured:
        raise AssertionError(f"the batch child failed (status {status}): {err[-2000:]}")
    return [Run(r["status"], r["out"], r["err"], measured["peak_kb"], r["seconds"]) for r in measured["runs"]]


# -- the child -------------------------------------------------------------------
class Hung(BaseException):
    """A case ran past HANG_SECONDS (a BaseException: bprog's last-resort handler must not take it)."""


def _on_alarm(signum, frame):
    raise Hung()


def _run_one(argv: list[str], stdin: str) -> dict:
    from bprog.cli import main

    out, err = io.StringIO(), io.StringIO()
    started = time.perf_counter()
    signal.signal(signal.SIGALRM, _on_alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_SECONDS)
    old_stdin = sys.stdin
    sys.stdin = io.StringIO(stdin)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                status = main(argv)
            except SystemExit as exc:  # argparse refusing the command line
                status = exc.code if isinstance(exc.code, int) else 2
    except Hung:
        status = -1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        sys.stdin = old_stdin
    return {"status": status, "out": out.getvalue(), "err": err.getvalue(), "seconds": time.perf_counter() - started}


def _peak_kb() -> int:
    """This process's peak resident memory since it started its program (its own, not its parent's)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1])
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


def _child_main(report: str, mode: str, rest: list[str]) -> int:
    if mode == "one":
        started = time.perf_counter()
        from bprog.cli import main

        try:
            status = main(rest)
        finally:
            Path(report).write_text(json.dumps({"peak_kb": _peak_kb(), "seconds": time.perf_counter() - started}))
        return status
    cases = json.loads(Path(rest[0]).read_text())
    runs = [_run_one(argv, stdin) for argv, stdin in cases]
    Path(report).write_text(json.dumps({"runs": runs, "peak_kb": _peak_kb()}))
    return 0


if __name__ == "__main__":
    sys.exit(_child_main(sys.argv[1], sys.argv[2], sys.argv[3:]))
