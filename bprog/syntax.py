"""The small text syntax of terms and questions: ``P(S1 S2 | K1=v K2)``.

Commas between names are optional. In a question a Known variable may carry a
value (``Wet=wet``) or not (``Dir``: the answer is then the whole conditional
table). Indexed names (``Px[i]``, ``Y[0..T-1]``) and for-clauses are read by
:mod:`bprog.indexing`, which turns them into plain names before these parsers see them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Hashable, Iterable, Sequence, TypeVar

from .errors import QuestionError, excerpt

Item = TypeVar("Item", bound=Hashable)

NAME = r"[A-Za-z_][A-Za-z0-9_']*"
_NAME_RE = re.compile(rf"^{NAME}$")
_SHAPE = re.compile(r"^\s*P\s*\((?P<body>.*)\)\s*$", re.S)
_KNOWN = re.compile(rf"({NAME})(?:\s*=\s*([^\s,|()]+))?")


@dataclass(frozen=True)
class QuestionText:
    """A parsed question: names searched, and Known names with their value text (or None)."""

    search: tuple[str, ...]
    known: tuple[tuple[str, str | None], ...]

    @property
    def known_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.known)


def repeated(items: Iterable[Item]) -> list[Item]:
    """The items that appear more than once, in the order of their second appearance (one pass)."""
    seen: set[Item] = set()
    twice: dict[Item, None] = {}
    for item in items:
        if item in seen:
            twice[item] = None
        seen.add(item)
    return list(twice)


def split_sides(text: str) -> tuple[str, str | None]:
    match = _SHAPE.match(text)
    if not match:
        raise QuestionError(f"expected the form P(Search | Known), got {excerpt(repr(text))}")
    body = match.group("body")
    if body.count("|") > 1:
        raise QuestionError(f"more than one '|' in {excerpt(repr(text))}")
    if "|" in body:
        left, right = body.split("|")
        return left, right
    return body, None


def _names(part: str, text: str) -> tuple[str, ...]:
    names = tuple(tok for tok in re.split(r"[\s,]+", part.strip()) if tok)
    for name in names:
        if not _NAME_RE.match(name):
            raise QuestionError(f"{excerpt(repr(name))} is not a variable name in {excerpt(repr(text))}")
    return names


def parse_term(text: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``P(A B | C)`` -> (("A", "B"), ("C",))."""
    left, right = split_sides(text)
    left_names = _names(left, text)
    if not left_names:
        raise QuestionError(f"no variable on the left of {excerpt(repr(text))}")
    right_names = _names(right, text) if right is not None else ()
    if right is not None and not right_names:
        raise QuestionError(f"nothing after '|' in {excerpt(repr(text))}")
    return left_names, right_names


def parse_question(text: str) -> QuestionText:
    """``P(S | K=v L)`` -> QuestionText(("S",), (("K", "v"), ("L", None)))."""
    left, right = split_sides(text)
    search = _names(left, text)
    if not search:
        raise QuestionError(f"nothing to search on the left of {excerpt(repr(text))}")
    known: list[tuple[str, str | None]] = []
    if right is not None:
        rest = right.strip()
        pos = 0
        while pos < len(rest):
            if rest[pos] in " \t\n,":
                pos += 1
                continue
            match = _KNOWN.match(rest, pos)
            if not match or match.end() == pos:
                raise QuestionError(f"cannot read {excerpt(repr(rest[pos:]))} in {excerpt(repr(text))}")
            known.append((match.group(1), match.group(2)))
            pos = match.end()
            if pos < len(rest) and rest[pos] not in " \t\n,":
                raise QuestionError(f"cannot read {excerpt(repr(rest[match.start():]))} in {excerpt(repr(text))}")
        if not known:
            raise QuestionError(f"nothing after '|' in {excerpt(repr(text))}")
    twice = repeated(list(search) + [name for name, _ in known])
    if twice:
        raise QuestionError(f"{twice[0]} appears twice in {excerpt(repr(text))}")
    return QuestionText(search, tuple(known))


SHOWN_NAMES = 3  # a list of more names is shown by its first ones and a count
_QUESTION_IN_TEXT = re.compile(r"P\((?P<body>[^()]*)\)")


def few_names(names: Sequence[str], shown: int = SHOWN_NAMES) -> str:
    """``names`` as a message shows them: all of them, or, when there are two more than ``shown`` or over, the
    first ``shown`` and a count of the rest (``A B C and 37 more``); each name cut to a short excerpt.

    :param names: variable names, in the order to show them.
    :param shown: how many names are shown of a longer list.
    :returns: the names, space-separated, perhaps ending in ``and N more``.
    """
    if len(names) <= shown + 1:  # "and 1 more" would be no shorter than the name
        return " ".join(excerpt(name, 40) for name in names)
    return " ".join(excerpt(name, 40) for name in names[:shown]) + f" and {len(names) - shown} more"


def abbreviated(text: str) -> str:
    """``text`` with the names of every question in it cut by :func:`few_names` on each side
    (``P(A B C D E | F)`` becomes ``P(A B C and 2 more | F)``): a message about a question on 40 variables
    names it in one short phrase.

    :param text: a message's subject, such as ``P(A B C D E | F)`` or ``10 draws of P(A B)``.
    :returns: the text with each question abbreviated; a text without questions is unchanged.
    """
    def question(match: re.Match[str]) -> str:
        return "P(" + " | ".join(few_names(part.split()) for part in match["body"].split("|")) + ")"

    return _QUESTION_IN_TEXT.sub(question, text)
