"""The REPL's operator commands, ``superpose A B ... as C`` and ``abstract A B ... as C``, each with an
optional ``rename A.OLD=NEW ...`` (the REPL's form of the operators' ``rename=``).

Each is one entry of the REPL's command table (:mod:`bprog.repl.builtin`);
the handlers only look up loaded programs and call the operators.
"""

from __future__ import annotations

import re
import shlex
from typing import TYPE_CHECKING

from ..program import Program
from ..maps.abstraction import abstract
from ..maps.roles import roles_of
from ..maps.superposition import superpose
from .table import Reply, ReplError, split_as

if TYPE_CHECKING:
    from ..repl.session import Session

SUPERPOSE_USAGE = "superpose A B ... as C [rename A.OLD=NEW ...]"
ABSTRACT_USAGE = "abstract A B ... as C [rename A.OLD=NEW ...]"
_RENAME = re.compile(r"^(?P<map>[^.=\s]+)\.(?P<old>[^.=\s]+)=(?P<new>[^.=\s]+)$")


def superpose_maps(session: "Session", args: str) -> Reply:
    """Superpose loaded maps; the result is loaded as C and made current."""
    names, alias, rename = _names_as(args, SUPERPOSE_USAGE, least=2, session=session)
    result = superpose(*_programs(session, names), name=alias, rename=rename)
    session.add(alias, result)
    return Reply(f"{alias}: superposition of {', '.join(names)}; " + _summary(result))


def abstract_maps(session: "Session", args: str) -> Reply:
    """The abstraction over loaded maps (places named by their aliases; behaviours: theirs)."""
    names, alias, rename = _names_as(args, ABSTRACT_USAGE, least=1, session=session)
    result = abstract(_programs(session, names), places=names, name=alias, rename=rename)
    session.add(alias, result)
    learned = roles_of(result).next[0]
    return Reply(f"{alias}: abstraction over {', '.join(names)}; " + _summary(result)
                 + f"; its prediction term is to be learned (learn {learned} from FILE.csv)")


def _names_as(args: str, usage: str, least: int, session: "Session") -> tuple[list[str], str, list[dict[str, str]]]:
    """``A B as C rename A.X=Y``: the maps, the new name, and one renaming per map (by REPL or program name)."""
    try:
        words = shlex.split(args)
    except ValueError as exc:
        raise ReplError(f"cannot read {args!r}: {exc}") from None
    pairs: list[str] = []
    if "rename" in words:
        at = words.index("rename")
        words, pairs = words[:at], words[at + 1:]
        if not pairs:
            raise ReplError(f"expected: {usage}")
    names, alias = split_as(words, usage)
    if alias is None or len(names) < least:
        raise ReplError(f"expected: {usage}")
    rename: list[dict[str, str]] = [{} for _ in names]
    for pair in pairs:
        match = _RENAME.match(pair)
        if match is None:
            raise ReplError(f"rename: expected MAP.OLD=NEW (e.g. {names[-1]}.Dir=LightDir), got {pair!r:.60}")
        rename[_index(match["map"], names, session)][match["old"]] = match["new"]
    return names, alias, rename


def _index(key: str, names: list[str], session: "Session") -> int:
    """Which of the maps ``key`` names: a REPL name given, or a map's program name."""
    for i, name in enumerate(names):
        if key == name or (name in session.programs and session.programs[name].name == key):
            return i
    raise ReplError(f"rename: {key!r} is not one of the maps {', '.join(names)}")


def _programs(session: "Session", names: list[str]) -> list[Program]:
    missing = [n for n in names if n not in session.programs]
    if missing:
        loaded = ", ".join(sorted(session.programs)) or "(none)"
        raise ReplError(f"no program called {missing[0]!r}; loaded: {loaded}")
    return [session.programs[n] for n in names]


def _summary(program: Program) -> str:
    roles = roles_of(program)
    return (f"{len(program.variables)} variables, {len(program.terms)} terms; location {' '.join(roles.location)}, "
            f"action {' '.join(roles.action)}")
