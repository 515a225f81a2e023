"""The REPL's operator commands, ``superpose A B ... as C`` and ``abstract A B ... as C``.

Each is one entry of the REPL's command table (:mod:`bprog.repl.builtin`);
the handlers only look up loaded programs and call the operators.
"""

from __future__ import annotations

import shlex
from typing import TYPE_CHECKING

from ..program import Program
from ..maps.abstraction import abstract
from ..maps.roles import roles_of
from ..maps.superposition import superpose
from .table import Reply, ReplError, split_as

if TYPE_CHECKING:
    from ..repl.session import Session

SUPERPOSE_USAGE = "superpose A B ... as C"
ABSTRACT_USAGE = "abstract A B ... as C"


def superpose_maps(session: "Session", args: str) -> Reply:
    """Superpose loaded maps; the result is loaded as C and made current."""
    names, alias = _names_as(args, SUPERPOSE_USAGE, least=2)
    result = superpose(*_programs(session, names), name=alias)
    session.add(alias, result)
    return Reply(f"{alias}: superposition of {', '.join(names)}; " + _summary(result))


def abstract_maps(session: "Session", args: str) -> Reply:
    """The abstraction over loaded maps (places named by their aliases; behaviours: theirs)."""
    names, alias = _names_as(args, ABSTRACT_USAGE, least=1)
    result = abstract(_programs(session, names), places=names, name=alias)
    session.add(alias, result)
    return Reply(f"{alias}: abstraction over {', '.join(names)}; " + _summary(result)
                 + "; its prediction term is to be learned (bprog.learn)")


def _names_as(args: str, usage: str, least: int) -> tuple[list[str], str]:
    try:
        words = shlex.split(args)
    except ValueError as exc:
        raise ReplError(f"cannot read {args!r}: {exc}") from None
    names, alias = split_as(words, usage)
    if alias is None or len(names) < least:
        raise ReplError(f"expected: {usage}")
    return names, alias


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
