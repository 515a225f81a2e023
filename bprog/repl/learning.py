"""The REPL's ``learn [TERM ...] from FILE.csv [rename OLD=NEW ...]``: learn terms of the current program.

It reads the file as ``bprog learn`` does (the same reader, a chunk at a time),
and the learned program replaces the current one under its name, keeping its
evidence. ``TERM`` is ``P(Rot | Dir)`` or a Left variable (``Rot``); without
one, the terms declared ``learn`` that are not learned yet.
"""

from __future__ import annotations

import re
import shlex
from typing import TYPE_CHECKING

from ..commands.learn import learn_file, renames, summary
from ..learn import learning
from .complete import path_candidates, variable_candidates, words_done
from .table import Reply, ReplError

if TYPE_CHECKING:
    from .session import Session

LEARN_USAGE = "learn [TERM ...] from FILE.csv [rename OLD=NEW ...]"
_FROM = re.compile(r"^(?P<terms>.*?)(?:^|\s)from\s+(?P<rest>\S.*)$")
_TERM = re.compile(r"\s*(P\s*\([^()]*\)|[A-Za-z_][A-Za-z0-9_']*)\s*")


def learn_terms(session: "Session", args: str) -> Reply:
    """Learn the named terms (or the unlearned ones) of the current program from a CSV file."""
    match = _FROM.match(args.strip())
    if match is None:
        raise ReplError(f"expected: {LEARN_USAGE}")
    terms = _terms(match["terms"])
    try:
        words = shlex.split(match["rest"])
    except ValueError as exc:
        raise ReplError(f"cannot read {match['rest']!r}: {exc}") from None
    path, *more = words
    if more and more[0] != "rename" or more == ["rename"]:
        raise ReplError(f"expected: {LEARN_USAGE}")
    rename = renames(more[1:], "rename")
    allowed = session.typed_path(path, "learn")  # before any work
    started = learning(session.program, terms)
    learned = learn_file(started, allowed, None, session.files, rename)
    session.update(learned.finalize())
    return Reply("\n".join(summary(learned)))


def _terms(text: str) -> list[str] | None:
    """``P(Rot | Dir) Prox`` -> ["P(Rot | Dir)", "Prox"]; nothing -> None (the unlearned terms)."""
    found, at = [], 0
    while at < len(text):
        match = _TERM.match(text, at)
        if match is None or match.end() == at:
            raise ReplError(f"learn: expected terms like P(Rot | Dir) or Rot before 'from', got {text[at:]!r:.60}")
        found.append(match.group(1))
        at = match.end()
    return found or None


def complete_learn(session: "Session", before: str, text: str) -> list[str]:
    words = before.split()
    if words and words[-1] == "from":
        return path_candidates(text)
    if "from" in words:
        return words_done(["rename"]) if "rename".startswith(text) and len(words) == words.index("from") + 2 else []
    return words_done(variable_candidates(session, text) + (["from"] if "from".startswith(text) else []))
