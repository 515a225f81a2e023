"""Which form each term of the decomposition gets: the keys of ``forms:`` matched to terms, by name.

A key names one term (``P(C | A B)``, ``P(X[3] | X[2])``), the members of a
for-clause (``P(X[i] | X[i-1]) for i in 1..5``) or, written with an index and
no for-clause, every member of the family terms with the same names at the
same indices (``P(X[k] | X[k-1])``: matched by signature, whatever the index's
name and the names' order). The more specific key wins; two keys equally
specific for one term are an error. Each term's form is built on the scope as
the *key* writes it, so its parameters are read by name in the key's order,
never transposed to the decomposition's order; the reader notes the keys
whose order differs, and ``bprog check`` shows the notes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping, cast

from .errors import QuestionError, excerpt, shown
from .forms import Scope
from .indexing import Families, read_entry
from .syntax import parse_term
from .variables import Variable

if TYPE_CHECKING:
    from .spec import SpecReader

TERM, CLAUSE, FAMILY = 2, 1, 0  # how specific a key is


@dataclass(frozen=True)
class Member:
    """One term of the decomposition, expanded: its scope and line, and for a member of a family term its index."""

    scope: Scope
    line: int
    value: int | None = None


@dataclass(frozen=True)
class FormKey:
    """What a forms key gives one term: its scope as the key writes it, the index it binds, how specific it is."""

    key: str
    index: int  # the term's position in the decomposition
    scope: Scope
    rank: int  # TERM, CLAUSE or FAMILY
    binding: Mapping[str, int]


def choose_forms(reader: "SpecReader", raw: Any, members: list[Member], variables: Mapping[str, Variable],
                 constants: Mapping[str, int], line: int) -> list[FormKey]:
    """The key of each term, in the decomposition's order; located errors for keys that match nothing or collide."""
    exact = {_scope_key(m.scope): index for index, m in enumerate(members)}
    names = Families(variables)
    chosen: dict[int, FormKey] = {}
    for key in raw:
        at = raw.line_of(key)
        for target in _targets(reader, key, at, exact, members, variables, constants, names):
            before = chosen.get(target.index)
            if before is not None and before.rank == target.rank:
                raise reader.fail(f"forms: {members[target.index].scope.text()} has two forms: "
                                  f"{shown(before.key)} (line {raw.line_of(before.key)}) and {shown(key)}", at)
            if before is None or target.rank > before.rank:
                chosen[target.index] = target
    missing = [members[i].scope.text() for i in range(len(members)) if i not in chosen]
    if missing:
        raise reader.fail("forms: no form for " + ", ".join(missing[:5])
                          + (f" and {len(missing) - 5} more" if len(missing) > 5 else ""), line)
    return [chosen[i] for i in range(len(members))]


def _targets(reader: "SpecReader", key: Any, at: int, exact: dict[tuple, int], members: list[Member],
             variables: Mapping[str, Variable], constants: Mapping[str, int], names: Families) -> list[FormKey]:
    """The terms one key gives the form of, each with its scope as the key writes it."""
    if not isinstance(key, str):
        raise reader.fail(f"forms: {shown(key)} is not a term like 'P(A | B)'", at)
    where = f"forms: {excerpt(key)}" if "[" in key else "forms"
    with reader.located(where, at):
        read = read_entry(key, constants, reader.limits, free_index=True)
        if read.index is not None and read.hi < read.lo:  # a family key: the family terms it matches
            signature = read.term.signature(constants, read.index)
            if signature not in reader.families:
                raise QuestionError("matches no family term of the decomposition (same names, same indices)")
            found: list[tuple[int | None, int | None]] = [(i, members[i].value) for i in reader.families[signature]]
            texts = [read.term.render({**constants, read.index: cast(int, v)}, names, reader.limits)
                     for _, v in found]  # a family member's value is its index
            rank = FAMILY
        else:
            rendered = read.members(constants, names, reader.limits)
            found, texts = [(None, v) for _, v in rendered], [text for text, _ in rendered]
            rank = CLAUSE if read.index is not None else TERM
    out = []
    for (index, value), text in zip(found, texts):
        with reader.located(where, at):
            left, right = parse_term(text)
        written = reader.scope_of(left, right, variables, where, at)
        index = exact.get(_scope_key(written)) if index is None else index
        if index is None:
            terms = ", ".join(m.scope.text() for m in members[:8])
            raise reader.fail(f"{where}: {written.text()} is not a term of the decomposition; terms: {terms}"
                              + (" ..." if len(members) > 8 else ""), at)
        binding = {read.index: value} if read.index is not None and value is not None else {}
        out.append(FormKey(key, index, written, rank, binding))
    return out


def reordered_notes(chosen: list[FormKey], members: list[Member], raw: Any) -> list[str]:
    """A note for each key that names a term's variables in another order (its parameters follow the key)."""
    notes: dict[str, str] = {}
    for target, member in zip(chosen, members):
        if target.scope.names != member.scope.names and target.key not in notes:
            notes[target.key] = (f"forms: {excerpt(target.key)} (line {raw.line_of(target.key)}) names the variables "
                                 f"of {excerpt(member.scope.text())} in another order: its parameters are read by "
                                 "name, in the key's order")
    return list(notes.values())


def _scope_key(scope: Scope) -> tuple:
    return (frozenset(v.name for v in scope.left), frozenset(v.name for v in scope.right))
