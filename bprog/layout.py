"""Where a program was read from: its spec text and each term's ``forms:`` key, so saving can edit the source.

Kept apart from :mod:`bprog.roundtrip` (which edits the text, with PyYAML) so that reading a program, or
taking it from the cache, remembers its layout without importing the writer.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    from .program import Program


@dataclass(frozen=True)
class SourceLayout:
    """Where a program came from: the spec ``text``, the program ``read`` from it, and each term's ``forms:`` key."""

    text: str
    read: "Program"
    keys: tuple[str, ...]


def with_layout(program: "Program", text: str, keys: Sequence[str] | None) -> "Program":
    """``program`` remembering that it was read from ``text`` (``keys``: the forms key of each term; None when the
    document was not read section by section, as a ``compose`` spec)."""
    if keys is None or len(keys) != len(program.terms):
        return program
    return replace(program, layout=SourceLayout(text, program, tuple(keys)))
