"""Structure without numbers: what a decomposition's scopes alone say about a question.

A decomposition is a product of terms P(Left | Right), seen here by variable
names only (:class:`TermShape`). Planning uses barren-term pruning and the
parts of a program the evidence cuts off from the searched variables; the
Bayesian-map operators use d-separation: to ask whether X and Y are
independent given Z, keep the terms that matter to X, Y and Z (a term matters
when one of its Left variables is an ancestor of the query: the others sum to
one and drop out), link the variables of each kept term, remove Z, and look
for a path from X to Y. No path: X and Y are d-separated by Z, and every
program with this decomposition, whatever its numbers, answers
P(X | Y Z) = P(X | Z).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence


@dataclass(frozen=True)
class TermShape:
    """The structure of one term: its axes (Left then Right) by name."""

    left: tuple[str, ...]
    right: tuple[str, ...] = ()

    @property
    def names(self) -> tuple[str, ...]:
        return self.left + self.right


def shapes_of(terms: Sequence[Any]) -> tuple[TermShape, ...]:
    """The structure of terms given as forms (anything with a ``scope``) or already as shapes."""
    return tuple(t if isinstance(t, TermShape) else
                 TermShape(tuple(v.name for v in t.scope.left), tuple(v.name for v in t.scope.right)) for t in terms)


def prune_barren(terms: Sequence[TermShape], free: set[str]) -> tuple[list[int], list[int]]:
    """Indices of kept and pruned terms: drop terms whose Left is all free and used by no kept term.

    A worklist with use counts, so pruning is linear in the size of the decomposition.
    """
    uses: dict[str, int] = {}
    owner: dict[str, int] = {}
    for i, term in enumerate(terms):
        for name in term.right:
            uses[name] = uses.get(name, 0) + 1
        for name in term.left:
            owner[name] = i
    alive = set(range(len(terms)))
    pending = list(range(len(terms)))
    while pending:
        i = pending.pop()
        left = terms[i].left
        if i not in alive or not all(n in free for n in left) or any(uses.get(n, 0) for n in left):
            continue
        alive.discard(i)
        for name in terms[i].right:
            uses[name] -= 1
            if uses[name] == 0 and name in owner:
                pending.append(owner[name])
    kept = sorted(alive)
    return kept, sorted(set(range(len(terms))) - alive)


class Decomposition:
    """A decomposition's structure indexed once, for the many questions asked of one program.

    Each Left variable's term and each term's parents (the terms of its Right variables) make barren
    pruning a walk up from the question's variables, over the terms it keeps only, instead of a pass
    over the whole decomposition. A decomposition that is not a DAG of terms with one term per Left
    variable (which the spec reader guarantees, a program built by hand may not) is pruned by
    :func:`prune_barren`, the same answer either way.
    """

    def __init__(self, terms: Sequence[TermShape]) -> None:
        self.terms = tuple(terms)
        owner: dict[str, int] = {}
        simple = True
        for i, term in enumerate(self.terms):
            for name in term.left:
                simple = simple and name not in owner
                owner[name] = i
        self._owner = owner
        self._parents = {i: {owner[n] for n in term.right if n in owner} for i, term in enumerate(self.terms)}
        self._simple = simple and _acyclic(self._parents)

    def prune(self, asked: Iterable[str]) -> tuple[list[int], list[int]]:
        """Kept and pruned terms for a question on ``asked`` (searched, known, soft evidence; every other
        variable free): the terms of ``asked`` and those above them, as :func:`prune_barren` keeps."""
        asked = set(asked)
        if not self._simple:
            return prune_barren(self.terms, {n for t in self.terms for n in t.names} - asked)
        owner = self._owner
        kept = _reach(self._parents, [owner[n] for n in asked if n in owner])
        return sorted(kept), [i for i in range(len(self.terms)) if i not in kept]


def _acyclic(parents: Mapping[int, set[int]]) -> bool:
    """Whether the terms' parent links (term ``i``: ``parents[i]``, i in 0..n-1) have no cycle (Kahn's algorithm)."""
    children: list[list[int]] = [[] for _ in parents]
    waiting = [len(parents[i]) for i in range(len(parents))]
    for i, ps in parents.items():
        for p in ps:
            children[p].append(i)
    ready = [i for i, w in enumerate(waiting) if w == 0]
    seen = 0
    while ready:
        seen += 1
        for c in children[ready.pop()]:
            waiting[c] -= 1
            if waiting[c] == 0:
                ready.append(c)
    return seen == len(parents)


def detached(terms: Sequence[TermShape], kept: Sequence[int], known: set[str], search: set[str],
             soft: set[str]) -> list[list[int]]:
    """Groups of kept terms cut off from every searched variable by the evidence (d-separated from it).

    Slicing the Known variables splits the kept terms into parts joined by
    their other variables; a part with no searched variable (and no soft
    evidence) multiplies every answer by the same number per evidence row.
    """
    parent: dict[str, str] = {}

    def root(v: str) -> str:
        while parent.setdefault(v, v) != v:
            parent[v] = parent[parent[v]]
            v = parent[v]
        return v

    for ti in kept:
        names = [n for n in terms[ti].names if n not in known]
        for other in names[1:]:
            parent[root(other)] = root(names[0])
    anchored = {root(v) for v in search | soft}
    parts: dict[str, list[int]] = {}
    for ti in kept:
        names = [n for n in terms[ti].names if n not in known]
        key = root(names[0]) if names else f"#{ti}"  # a term over Known variables only is a part of its own
        if key not in anchored:
            parts.setdefault(key, []).append(ti)
    return list(parts.values())


def ancestral(terms: Sequence[TermShape], names: Iterable[str]) -> set[str]:
    """The variables in ``names`` and every variable on a Right side above them."""
    found = set(names)
    changed = True
    while changed:
        changed = False
        for term in terms:
            if found & set(term.left):
                new = set(term.right) - found
                if new:
                    found |= new
                    changed = True
    return found


def _neighbours(terms: Sequence[TermShape], keep: set[str], removed: set[str]) -> dict[str, set[str]]:
    links: dict[str, set[str]] = {name: set() for name in keep - removed}
    for term in terms:
        left = set(term.left) & keep
        if not left:
            continue
        clique = (left | set(term.right)) - removed
        for name in clique:
            links[name] |= clique - {name}
    return links


def _reach(links: Mapping[Any, set[Any]], start: Iterable[Any]) -> set[Any]:
    """``start`` (those among ``links``' keys) and everything ``links`` leads to from there."""
    seen = {s for s in start if s in links}
    todo = list(seen)
    while todo:
        for other in links[todo.pop()]:
            if other not in seen:
                seen.add(other)
                todo.append(other)
    return seen


def d_separated(terms: Sequence[Any], xs: Iterable[str], ys: Iterable[str], given: Iterable[str] = ()) -> bool:
    """True if every X is independent of every Y given ``given``, by the structure alone."""
    terms = shapes_of(terms)
    xs, ys, given = set(xs), set(ys), set(given)
    keep = ancestral(terms, xs | ys | given)
    links = _neighbours(terms, keep, given)
    return not (_reach(links, xs - given) & ys)


def independent_groups(terms: Sequence[Any], names: Sequence[str], given: Iterable[str] = ()) -> list[tuple[str, ...]]:
    """``names`` split into groups independent of one another given ``given`` (in the order of ``names``)."""
    terms = shapes_of(terms)
    given = set(given)
    keep = ancestral(terms, set(names) | given)
    links = _neighbours(terms, keep, given)
    groups: list[tuple[str, ...]] = []
    placed: set[str] = set()
    for name in names:
        if name in placed:
            continue
        component = _reach(links, [name])
        group = tuple(n for n in names if n in component)
        placed |= set(group)
        groups.append(group)
    return groups
