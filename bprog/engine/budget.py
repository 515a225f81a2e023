"""The memory budget: every question knows its largest table before it allocates one.

A plan lists the size of every table it will build (:attr:`Plan.largest`), so
a question over the budget is refused at compile time, in one line, before
any work. Batches are cut into chunks of rows that fit.
"""

from __future__ import annotations

import re

from ..errors import BprogError

DEFAULT_MEMORY = 2 * 1024**3  # 2 GiB
ENTRY_BYTES = 8  # float64
WORKING_COPIES = 3  # a step holds its union table, a shifted copy (log-sum-exp) and its output
_UNITS = {"": 1, "b": 1, "k": 1024, "kb": 1000, "kib": 1024, "m": 1024**2, "mb": 1000**2, "mib": 1024**2,
          "g": 1024**3, "gb": 1000**3, "gib": 1024**3, "t": 1024**4, "tb": 1000**4, "tib": 1024**4}
_MEMORY_RE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([a-zA-Z]*)\s*$")


class MemoryBudgetError(BprogError):
    """A question would need more memory than its budget allows; refused before any work."""


def parse_memory(value: int | str | None) -> int:
    """A budget in bytes from ``2147483648``, ``"512M"``, ``"2G"``, ``"1.5GiB"``, ``"800MB"`` (None: the default)."""
    if value is None:
        return DEFAULT_MEMORY
    if isinstance(value, bool):
        raise MemoryBudgetError(f"memory: expected a size such as 512M or 2G, got {value!r}")
    if isinstance(value, int):
        amount = value
    else:
        match = _MEMORY_RE.match(str(value))
        unit = match.group(2).lower() if match else None
        if match is None or unit not in _UNITS:
            raise MemoryBudgetError(f"memory: expected a size such as 512M, 2G or 1.5GiB, got {value!r} "
                                    f"(units: K, M, G, T; KB/MB/GB are powers of 1000, KiB/MiB/GiB of 1024)")
        amount = int(float(match.group(1)) * _UNITS[unit])
    if amount < 1024**2:
        raise MemoryBudgetError(f"memory: {value!r} is below the smallest budget, 1M")
    return amount


def show_bytes(n: int) -> str:
    if n >= 1024**5:
        return f"about 10^{len(str(int(n))) - 1} bytes"  # exact integers: no float overflow on 1e694
    for unit, size in (("TiB", 1024**4), ("GiB", 1024**3), ("MiB", 1024**2), ("KiB", 1024)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} bytes"


def show_count(n: int) -> str:
    """A count of entries, in full up to 10^15, as a power of ten beyond (a plan's joint can have 10^694)."""
    return f"{n:,}" if n < 10**15 else f"about 10^{len(str(int(n))) - 1}"


def table_bytes(entries: int, rows: int = 1) -> int:
    """What a table of ``entries`` per row costs while a step works on it."""
    return WORKING_COPIES * ENTRY_BYTES * entries * rows


def check(what: str, entries: int, memory: int, advice: str) -> None:
    """Refuse, in one line, a question whose table of ``entries`` (per row) does not fit ``memory``."""
    need = table_bytes(entries)
    if need > memory:
        raise MemoryBudgetError(
            f"{what} needs a table of {show_count(entries)} entries ({show_bytes(need)} with working copies), "
            f"over the memory budget of {show_bytes(memory)}; {advice}")


def check_tables(what: str, count: int, entries: int, memory: int) -> None:
    """Refuse, in one line and before any is built, ``count`` term tables of ``entries`` in all that do not fit
    ``memory`` together (building a table holds its working copies too)."""
    need = table_bytes(entries)
    if need > memory:
        raise MemoryBudgetError(
            f"{what} reads {count:,} term tables of {show_count(entries)} entries together ({show_bytes(need)} to "
            f"build them, with working copies), over the memory budget of {show_bytes(memory)}; ask about "
            "variables that need fewer terms, or give a larger memory budget (memory= / --memory)")


def rows_per_chunk(entries: int, memory: int) -> int:
    """How many evidence rows fit the budget at once for tables of ``entries`` per row."""
    return max(1, memory // max(table_bytes(entries), 1))

