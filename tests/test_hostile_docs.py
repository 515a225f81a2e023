"""docs/security.md stays true: its examples run, and its tables list every limit with its default."""

from __future__ import annotations

import re
from dataclasses import fields

from conftest import ROOT
from docrunner import run_doc

from bprog import errors, limits
from bprog.learn.structure import coded, learner, pc, search
from koala import protocol

DOC = ROOT / "docs" / "security.md"


def test_the_examples_run(tmp_path):
    assert run_doc(DOC, tmp_path) >= 4


def size(name: str, value: int) -> str:
    """A limit as the tables write it: bytes and characters in binary units, large powers of two as 2^k."""
    if name.endswith(("_bytes", "_chars", "_string")):
        for unit, shown in ((1 << 40, "TiB"), (limits.GiB, "GiB"), (limits.MiB, "MiB"), (limits.KiB, "KiB")):
            if value >= unit and value % unit == 0:
                return f"{value // unit} {shown}"
    elif value >= 1 << 16 and value & (value - 1) == 0:
        return f"2^{value.bit_length() - 1}"
    return f"{value:,}"


def test_every_limit_is_in_the_table_with_its_default_and_maximum():
    rows = {name: (default, maximum) for name, default, maximum in
            re.findall(r"^\| `(\w+)` \| ([^|]+) \| ([^|]+) \|", DOC.read_text(), re.M)}
    for field in fields(limits.Limits):
        default, maximum = rows.get(field.name, ("", ""))
        assert default.strip() == size(field.name, field.default), field.name
        assert maximum.strip() == size(field.name, limits.MAXIMA[field.name]), field.name
    assert set(rows) == {f.name for f in fields(limits.Limits)}


def test_every_fixed_budget_is_in_the_table_with_its_value():
    rows = dict(re.findall(r"^\| `([\w.]+)` \| ([^|]+) \|", DOC.read_text(), re.M))
    budgets = {"bprog.limits.TABLE_ENTRIES": "2^24", "bprog.limits.SUB_QUESTION_ANSWERS": "2^22",
               "bprog.limits.TRIM_STATISTICS": f"{limits.TRIM_STATISTICS:,}",
               "bprog.errors.MESSAGE_CHARS": str(errors.MESSAGE_CHARS),
               "bprog.errors.SHOWN_CHARS": str(errors.SHOWN_CHARS),
               "koala.protocol.SHOWN_BYTES": str(protocol.SHOWN_BYTES),
               "bprog.learn.structure.learner.MAX_VARIABLES": str(learner.MAX_VARIABLES),
               "bprog.learn.structure.coded.MAX_VALUES": f"{coded.MAX_VALUES:,}",
               "bprog.learn.structure.search.MAX_FAMILY_TABLE": "2^20",
               "bprog.learn.structure.pc.MAX_TESTS": f"{pc.MAX_TESTS:,}"}
    assert search.MAX_FAMILY_TABLE == 2 ** 20
    assert limits.TABLE_ENTRIES == 2 ** 24 and limits.SUB_QUESTION_ANSWERS == 2 ** 22
    for name, value in budgets.items():
        assert rows.get(name, "").strip() == value, name


def test_the_readme_links_the_page():
    assert "- [Security: the file policy, the limits, what is executed](docs/security.md)" in \
        (ROOT / "README.md").read_text()
