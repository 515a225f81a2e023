"""A results file made of sections, each rewritten alone and the file replaced atomically.

A section sits between ``<!-- section: NAME -->`` and ``<!-- end: NAME -->``;
running some sections of a benchmark replaces those and keeps the others as
they were (each section's own header says when and on what it ran). A file
written before sections existed is taken whole as the section ``legacy`` names.
"""

from __future__ import annotations

import os
import re
import tempfile
from pathlib import Path

_SECTION = re.compile(r"<!-- section: (?P<name>[\w-]+) -->\n(?P<body>.*?)<!-- end: (?P=name) -->\n", re.S)


def read_sections(text: str, title: str, legacy: str) -> dict[str, str]:
    """Section name -> body, in the file's order (a file without sections: all of it under ``legacy``)."""
    found = {m.group("name"): m.group("body") for m in _SECTION.finditer(text)}
    if not found and text.strip():
        body = text.split("\n", 1)[1] if text.startswith(title) else text
        found[legacy] = body.strip("\n") + "\n"
    return found


def merge(old_text: str, title: str, new: dict[str, str], order: list[str]) -> str:
    """The file with the sections in ``new`` replaced (or added), the others kept, in ``order`` first.

    A file without sections is kept as the first section of ``order``.
    """
    sections = read_sections(old_text, title, order[0])
    sections.update({name: body.rstrip("\n") + "\n" for name, body in new.items()})
    names = [n for n in order if n in sections] + [n for n in sections if n not in order]
    parts = [title, ""]
    for name in names:
        parts += [f"<!-- section: {name} -->", sections[name].rstrip("\n"), f"<!-- end: {name} -->", ""]
    return "\n".join(parts)


def write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, flush, fsync, then rename it over ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "w") as out:
            out.write(text)
            out.flush()
            os.fsync(out.fileno())
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise


# -- tables -------------------------------------------------------------------------
def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" if i == 0 else "---:" for i in range(len(header))) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def fmt(seconds: float, unit: float, digits: int = 1) -> str:
    return "-" if seconds != seconds else f"{seconds * unit:,.{digits}f}"


def ratio(a: float, b: float) -> str:
    return "-" if a != a or b != b or b == 0 else f"{a / b:,.1f}x"


def cell(text: str) -> str:
    """Text safe inside a table cell."""
    return text.replace("|", "\\|")


def big(n: int) -> str:
    """An integer of any size in scientific notation (floats overflow past 1e308)."""
    if n < 10**15:
        return f"{n:.3g}"
    digits = str(n)
    return f"{digits[0]}.{digits[1:3]}e+{len(digits) - 1}"
