"""The REPL's ``learn [TERM ...] from FILE.csv [rename OLD=NEW ...] [missing em] [latent VAR ...]``: learn terms
of the current program (``missing em``: through missing cells and latent variables, by EM).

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

LEARN_USAGE = "learn [TERM ...] from FILE.csv [rename OLD=NEW ...] [missing em] [latent VAR ...]"
KEYWORDS = ("rename", "missing", "latent")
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
    options = _options(more)
    rename = renames(options.get("rename", []), "rename")
    missing = options.get("missing", ["error"])
    if missing not in (["error"], ["em"]) or ("latent" in options and missing != ["em"]):
        raise ReplError(f"expected: {LEARN_USAGE} (latent goes with missing em)")
    allowed = session.typed_path(path, "learn")  # before any work
    if missing == ["em"]:
        return _learn_em(session, terms, allowed, rename, options.get("latent"))
    started = learning(session.program, terms)
    learned = learn_file(started, allowed, None, session.files, rename)
    session.update(learned.finalize())
    return Reply("\n".join(summary(learned)))


def _options(words: list[str]) -> dict[str, list[str]]:
    """``rename A=B missing em latent H`` -> {"rename": ["A=B"], "missing": ["em"], "latent": ["H"]}."""
    options: dict[str, list[str]] = {}
    for word in words:
        if word in KEYWORDS and word not in options:
            options[word] = []
            current = options[word]
        elif not options:
            raise ReplError(f"expected: {LEARN_USAGE}")
        else:
            current.append(word)
    if any(not values for values in options.values()):
        raise ReplError(f"expected: {LEARN_USAGE}")
    return options


def _learn_em(session: "Session", terms: list[str] | None, path, rename: dict[str, str],
              latent: list[str] | None) -> Reply:
    from ..commands.learn_em import em_summary, learn_em_files
    from ..learn.em import settings_for

    settings = settings_for(session.program, latent=latent)
    result = learn_em_files(session.program, terms, [path], session.files, settings, rename)
    session.update(result.program)
    return Reply("\n".join(em_summary(result)))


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
        return words_done([k for k in KEYWORDS if k.startswith(text)]) if len(words) >= words.index("from") + 2 else []
    return words_done(variable_candidates(session, text) + (["from"] if "from".startswith(text) else []))
