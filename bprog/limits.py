"""The size limits on what bprog reads, with their defaults, checked before the work they bound.

A spec, a data file or a REPL line of a few megabytes must never make bprog
take more than a gigabyte or more than a few seconds before it answers or
refuses. Each limit below bounds one kind of work; every check runs before
that work starts (a ``range`` is counted before its values exist, a YAML alias
is counted as often as it is used before anything is expanded) and refuses
with one line naming the input, the place, the limit and how to raise it.

The defaults are in :class:`Limits` and in docs/security.md. The CLI and the
REPL change any of them with ``--max NAME=VALUE`` (``--max spec_bytes=64M``),
Python code with ``bprog.load(path, limits=bprog.Limits(spec_bytes=...))``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields, replace
from typing import Iterable

from .errors import LimitError

KiB, MiB, GiB = 1 << 10, 1 << 20, 1 << 30

# Fixed budgets of the computations built on specs (not changed by --max):
SUB_QUESTION_ANSWERS = 1 << 22  # Known x searched configurations kept for one sub-question
TRIM_STATISTICS = 20_000_000  # cells x values of the trimmed variables of a trimmed gaussian
TABLE_ENTRIES = 1 << 24  # entries of one term's table when it is computed (128 MB of float64)
# What evaluating an expression at one cell costs besides its operations (the cell's values looked up, the
# result checked), in operations: about 2 us against 0.25 us an operation, in one Python evaluation a cell
CELL_STEPS = 8
VECTORISED_SHARE = 64  # a parameter is evaluated by numpy over all cells at once: about 5 ns an operation and cell


@dataclass(frozen=True)
class Limits:
    """Every input limit; the field docs are the ones docs/security.md lists."""

    spec_bytes: int = 8 * MiB
    """Size of a spec file (YAML) or a behaviour file."""
    yaml_nodes: int = 1_000_000
    """Values (scalars, lists, mappings) in one YAML document; an alias counts as often as it is used."""
    yaml_depth: int = 64
    """Nesting of lists and mappings in a YAML document."""
    int_digits: int = 30
    """Digits of an integer written in a spec, or computed by an index expression or a constant."""
    domain_values: int = 1_000_000
    """Values of one variable (a range is counted before its values are made)."""
    family_count: int = 10_000
    """Variables of one family (``count:``) and terms of one indexed term (``for i in a..b``)."""
    expression_chars: int = 1_000
    """Characters of one expression (a deterministic form's, a parameter's, or an index expression)."""
    expression_depth: int = 40
    """Nesting of operations in one expression."""
    expression_string: int = 1_000
    """Characters of a string an expression computes."""
    expression_cells: int = 200_000
    """Configurations of the Right variables at which one expression is evaluated."""
    expression_steps: int = 5_000_000
    """Work of every expression of a program together: a deterministic form's (operations + 8) x cells, a
    parameter's operations x cells / 64."""
    program_variables: int = 20_000
    """Variables of a program, families and time templates unrolled (so also its terms: each has one)."""
    program_entries: int = 1 << 24
    """Entries of every term's table of a program together, families and time templates unrolled."""
    data_bytes: int = 4 * GiB
    """Size of a CSV data file."""
    csv_line_bytes: int = 1 * MiB
    """Bytes of one line of a CSV file."""
    csv_field_chars: int = 64 * KiB
    """Characters of one cell of a CSV file, in the columns read."""
    network_bytes: int = 256 * KiB
    """Size of a network file (.bif, .xmlbif, ...) as its reader sees it: after inflating a .gz."""
    repl_line_chars: int = 100_000
    """Characters of one REPL line."""

    def __post_init__(self) -> None:
        for name in NAMES:
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise LimitError(f"limit {name}: expected a positive whole number, got {value!r}")
            if value > MAXIMA[name]:
                raise LimitError(f"limit {name}: {value:,} is more than its maximum, {MAXIMA[name]:,} "
                                 f"(see docs/security.md)")

    def check(self, name: str, value: int, what: str, source: str | None = None, line: int | None = None) -> None:
        """Refuse ``value`` (of ``what``) if it is over the limit ``name``.

        :param name: the limit (a field name: ``"yaml_nodes"``).
        :param value: the size found.
        :param what: what was measured, for the message.
        :param source: the file it is in, if any.
        :param line: the line, if known.
        :raises LimitError: if ``value`` is over the limit (the message names the limit and how to raise it).
        """
        limit = getattr(self, name)
        if value > limit:
            raise LimitError(over(what, value, name, limit), source, line)

    def changed(self, settings: Iterable[str]) -> "Limits":
        """These limits with ``NAME=VALUE`` settings applied (the CLI's ``--max``); VALUE may end in K, M or G.

        :param settings: the settings, e.g. ``["spec_bytes=64M"]``.
        :returns: the new limits.
        :raises LimitError: for an unknown limit (the valid ones are listed) or a value that is not a size.
        """
        changes = {}
        for text in settings:
            name, _, value = text.partition("=")
            name = name.strip()
            if name not in NAMES:
                raise LimitError(f"--max {text}: unknown limit {name!r}; limits: {', '.join(NAMES)}")
            changes[name] = parse_size(value, f"--max {name}")
            if changes[name] > MAXIMA[name]:
                raise LimitError(f"--max {text}: {changes[name]:,} is more than the maximum of {name}, "
                                 f"{MAXIMA[name]:,} (see docs/security.md)")
        return replace(self, **changes)


NAMES = tuple(f.name for f in fields(Limits))
# The largest value each limit takes: past these the work no longer fits a machine, or Python refuses it first.
MAXIMA = {
    "spec_bytes": 1 * GiB, "yaml_nodes": 100_000_000,
    "yaml_depth": 200,  # the reader's tree is walked recursively in places: well within Python's 1,000 frames
    "int_digits": 4_000,  # Python converts at most 4,300 digits between text and integers
    "domain_values": TABLE_ENTRIES,  # a variable's values are a table's entries at least
    "family_count": 1_000_000, "expression_chars": 100_000,
    "expression_depth": 200,  # an expression is evaluated recursively (and Python's parser nests 200 parentheses)
    "expression_string": 64 * MiB, "expression_cells": TABLE_ENTRIES, "expression_steps": 1 << 40,
    "program_variables": 1_000_000, "program_entries": 1 << 36,
    "data_bytes": 1 << 40, "csv_line_bytes": 1 * GiB, "csv_field_chars": 1 * GiB, "network_bytes": 1 * GiB,
    "repl_line_chars": 1 * GiB,
}
DEFAULT_LIMITS = Limits()
_SIZE = re.compile(r"^\s*(\d{1,15})\s*([KMG]?)(i?B)?\s*$", re.I)


def parse_size(text: str, what: str) -> int:
    """``4096``, ``64K``, ``8M``, ``2G`` (binary multiples) as a number."""
    match = _SIZE.match(text)
    if not match or int(match[1]) < 1:
        raise LimitError(f"{what}: expected a positive whole number, optionally ending in K, M or G; got {text!r}")
    return int(match[1]) * {"": 1, "K": KiB, "M": MiB, "G": GiB}[match[2].upper()]


def table_too_large(term: str, entries: int) -> str:
    """The message for a term whose table would pass TABLE_ENTRIES."""
    return (f"the table of {term} would hold {entries:,} entries, more than the {TABLE_ENTRIES:,} a term's table "
            "may hold (use fewer or smaller variables)")


def over(what: str, value: int | None, name: str, limit: int) -> str:
    """The one-line message for ``value`` (None: not known, only that it is too many) over the limit ``name``."""
    amount = f"{value:,} is more" if value is not None else "more"
    return f"{what}: {amount} than the limit {name} = {limit:,} (see docs/security.md; raise it with --max {name}=N)"


class ProgramBudget:
    """What one load of a spec has used of the whole-program limits: its variables, its terms' table entries
    (their variables' values counted first: each variable heads a term, whose table holds them all) and its
    expressions' steps. Every charge is made, and refused in one line, before the work it stands for; the specs
    a load reads in turn (``question`` forms, compose parts) charge the same budget."""

    def __init__(self, limits: Limits) -> None:
        self.limits = limits
        self.variables = self.values = self.entries = self.steps = 0

    def charge_variables(self, count: int, card: int, what: str, source: str | None, line: int | None) -> None:
        """``count`` variables of ``card`` values each, about to be made."""
        self.variables += count
        self.limits.check("program_variables", self.variables, f"{what}: variables of the program (families and "
                          "time steps unrolled)", source, line)
        self.values += count * card
        self.limits.check("program_entries", self.values, f"{what}: values of the program's variables together "
                          "(each heads a term whose table holds them)", source, line)

    def charge_entries(self, entries: int, what: str, source: str | None, line: int | None) -> None:
        """A term's table of ``entries``, before any form is built."""
        self.entries += entries
        self.limits.check("program_entries", self.entries, f"{what}: entries of the program's tables together "
                          "(families and time steps unrolled)", source, line)

    def charge_steps(self, steps: int, what: str, source: str | None, line: int | None) -> None:
        """An expression about to be evaluated: its operations times its cells."""
        self.steps += steps
        self.limits.check("expression_steps", self.steps, f"{what}: steps of the program's expressions together "
                          "(operations x cells)", source, line)
