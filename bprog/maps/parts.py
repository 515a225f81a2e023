"""What both operators share: the sub-maps they combine, renamed, with the file each one is."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence


from ..files import FilePolicy, text_digest
from ..errors import BprogError

from ..program import Program
from ..syntax import NAME
from ..variables import Variable
from .roles import Roles, MapError, question_text, roles_of

_NAME_RE = re.compile(rf"^{NAME}$")


@dataclass(frozen=True, eq=False)
class Part:
    """One sub-map: its program and roles (in its own names), its file, and ``rename`` (its name -> composite's).

    ``spec`` is the absolute path of a file that loads to exactly this program,
    or None when no file does (a program learned or built in memory): the
    composite's terms then keep their numbers when saved.
    """

    program: Program
    roles: Roles
    spec: str | None = None
    rename: Mapping[str, str] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.program.name

    def local(self, name: str) -> str:
        return self.rename.get(name, name)

    def local_names(self, names: Sequence[str]) -> tuple[str, ...]:
        return tuple(self.local(n) for n in names)

    def variable(self, name: str) -> Variable:
        """The sub-map's variable ``name`` under its composite name."""
        return self.program.variables[name].with_name(self.local(name))

    def variables(self, names: Sequence[str]) -> tuple[Variable, ...]:
        return tuple(self.variable(n) for n in names)

    def case(self, search: Sequence[str], known: Sequence[str] = ()) -> tuple[Program, str, Mapping[str, str], str | None]:
        """A question to this sub-map (in its names), as the sub-question builders take it."""
        return self.program, question_text(search, known), self.rename, self.spec


def part_of(item: Any, rename: Mapping[str, str] | None = None, spec: str | None | bool = True) -> Part:
    """A sub-map from a Program or a BayesianMap; ``spec=True``: find whether its source file is it."""
    program = getattr(item, "program", item)
    if not isinstance(program, Program):
        raise MapError(f"expected a program with map roles (or a BayesianMap), got {type(item).__name__}")
    roles = roles_of(program)
    rename = dict(rename or {})
    for old, new in rename.items():
        if old not in program.variables:
            raise MapError(f"rename: {old!r} is not a variable of {program.name!r}; "
                           f"variables: {', '.join(program.variables)}")
        if not isinstance(new, str) or not _NAME_RE.match(new):
            raise MapError(f"rename: {new!r} is not a valid variable name (letters, digits, _)")
    targets = [rename.get(n, n) for n in program.variables]
    twice = sorted({n for n in targets if targets.count(n) > 1})
    if twice:
        raise MapError(f"rename: {program.name!r} would have two variables named {twice[0]}")
    if spec is True:
        spec = file_of(program)
    return Part(program, roles, spec or None, rename)


def file_of(program: Program) -> str | None:
    """The absolute path of ``program.source`` if that file still holds exactly this program: the program
    was read from it unchanged (its ``origin``) and the file's text has not changed since."""
    if program.origin is None:
        return None
    path = Path(program.source)
    try:
        text = FilePolicy().read_text(path, "spec_bytes", "spec")
    except (BprogError, OSError):
        return None
    return str(path.resolve()) if text_digest(text) == program.origin else None


def parts_of(maps: Sequence[Any], rename: Sequence[Mapping[str, str]] | Mapping[str, Mapping[str, str]] | None) -> list[Part]:
    """Parts from maps and their renamings (one mapping per map, or keyed by program name)."""
    maps = list(maps)
    if rename is None:
        renames: list[Mapping[str, str]] = [{} for _ in maps]
    elif isinstance(rename, Mapping):
        names = [getattr(m, "program", m).name for m in maps]
        unknown = sorted(set(rename) - set(names))
        if unknown:
            raise MapError(f"rename: {unknown[0]!r} is not one of the maps: {', '.join(names)}")
        renames = [rename.get(n, {}) for n in names]
    else:
        renames = list(rename)
        if len(renames) != len(maps):
            raise MapError(f"rename: give one mapping per map ({len(maps)}), got {len(renames)}")
    return [part_of(m, r) for m, r in zip(maps, renames)]
