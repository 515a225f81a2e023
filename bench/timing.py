"""Clocks for the benchmarks: one call timed, the best of several, calls profiled."""

from __future__ import annotations

import cProfile
import io
import pstats
import statistics
import time
from typing import Any, Callable, Sequence


def now() -> float:
    return time.perf_counter()


def timed(fn: Callable[[], Any]) -> tuple[float, Any]:
    """Seconds ``fn()`` took, and what it returned."""
    start = now()
    out = fn()
    return now() - start, out


def median_time(fn: Callable[[], Any], repeat: int) -> float:
    """The median of ``repeat`` calls, in seconds."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def best_of(fn: Callable[[], Any], repeat: int) -> float:
    """The fastest of ``repeat`` calls, in seconds."""
    return min(timed(fn)[0] for _ in range(max(1, repeat)))


def profiled(rounds: Sequence[Callable[[], Any]], seconds: float, sort: str, lines: int) -> tuple[int, str]:
    """Run the calls in turn under cProfile until ``seconds`` have passed (each at least once):
    how many calls ran, and the statistics table sorted by ``sort``."""
    profiler = cProfile.Profile()
    calls = 0
    start = now()
    profiler.enable()
    while now() - start < seconds or not calls:
        for call in rounds:
            call()
            calls += 1
    profiler.disable()
    stream = io.StringIO()
    pstats.Stats(profiler, stream=stream).strip_dirs().sort_stats(sort).print_stats(lines)
    body = stream.getvalue()
    return calls, (body[body.index("   ncalls"):] if "   ncalls" in body else body).rstrip()
