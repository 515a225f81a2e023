"""Structure without numbers: what a decomposition's scopes alone say about a question.

A decomposition is a product of terms P(Left | Right), seen here by variable
names only (:class:`TermShape`). Planning uses barren-term pruning and the
parts of a program the evidence cuts off from the searched variables, on bit
masks that :class:`Decomposition` makes once per program (how a term enters a
plan is a :class:`Source`); the Bayesian-map operators use d-separation: to ask whether X and Y are
independent given Z, keep the terms that matter to X, Y and Z (a term matters
when one of its Left variables is an ancestor of the query: the others sum to
one and drop out), link the variables of each kept term, remove Z, and look
for a path from X to Y. No path: X and Y are d-separated by Z, and every
program with this decomposition, whatever its numbers, answers
P(X | Y Z) = P(X | Z).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import compress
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


@dataclass(frozen=True)
class Source:
    """How a factor of a plan enters: from terms (sliced or not), or from soft evidence.

    ``terms`` has one term index, or several for a group (same free variables,
    one Known variable each, stacked and gathered in one call). ``perms`` put
    each term's axes known-first. ``soft`` names the variable of a soft-evidence factor.
    """

    terms: tuple[int, ...]
    perms: tuple[tuple[int, ...], ...]
    known: tuple[str, ...]
    vars: tuple[str, ...]
    soft: str | None = None

    @property
    def grouped(self) -> bool:
        return len(self.terms) > 1

    @property
    def batched(self) -> bool:
        """True when the factor depends on the evidence row (sliced, or soft evidence)."""
        return bool(self.known) or self.soft is not None


class Decomposition:
    """A decomposition's structure indexed once, for the many questions asked of one program.

    Barren pruning keeps the terms of a question's variables and those above them: each term's
    ancestors (itself, the terms of its Right variables, theirs, ...) are a bit mask of term indices
    made once, so a question ORs a few of them (a decomposition of more than :data:`CLOSED_UP_TO` terms
    walks up the parents instead, over the terms it keeps only). A decomposition that is not a DAG of
    terms with one term per Left variable (which the spec reader guarantees, a program built by hand may
    not) is pruned by :func:`prune_barren`, the same answer either way.

    For the planner's bit-mask work, each variable (of the terms, and of ``names``: the program's others)
    has an id, its position in name order (so that ids break ties as names do), and a bit ``1 << id``; each
    term its variables as a mask of ids, its ancestors' variables, and the :class:`Source` it enters a plan
    by when no Known variable slices it (and, made when first needed, when one does); each variable the
    terms that hold it (a mask of term indices) and its neighbours in all the terms (a mask of ids).
    """

    def __init__(self, terms: Sequence[TermShape], names: Iterable[str] = ()) -> None:
        self.terms = tuple(terms)
        owner: dict[str, int] = {}
        simple = True
        for i, term in enumerate(self.terms):
            for name in term.left:
                simple = simple and name not in owner
                owner[name] = i
        self._owner = owner
        parents = [_mask(owner[n] for n in term.right if n in owner) for term in self.terms]
        ordered = _topological(parents) if simple else None
        self._simple = ordered is not None
        self._parents = parents
        self._closures: list[int] | None = None  # each term's ancestors and itself
        self.names = tuple(sorted({n for t in self.terms for n in t.names}.union(names)))
        self.ids = {n: i for i, n in enumerate(self.names)}
        self.bit = {n: 1 << i for i, n in enumerate(self.names)}
        self.term_masks = tuple(_mask(self.ids[n] for n in t.names) for t in self.terms)
        self._closure_vars: list[int] = []  # the variables of each term's ancestors and itself
        if ordered is not None and len(self.terms) <= CLOSED_UP_TO:
            closures, variables = [0] * len(self.terms), [0] * len(self.terms)
            for i in ordered:
                closed, over = 1 << i, self.term_masks[i]
                for p in bits(parents[i]):
                    closed |= closures[p]
                    over |= variables[p]
                closures[i], variables[i] = closed, over
            self._closures, self._closure_vars = closures, variables
        self.sources = tuple(Source((i,), (tuple(range(len(t.names))),), (), t.names) for i, t in enumerate(self.terms))
        self._sliced: list[dict[int, Source]] = [{} for _ in self.terms]  # by the one Known variable's bit
        holders, near = [0] * len(self.names), [0] * len(self.names)
        for i, term_mask in enumerate(self.term_masks):
            for v in bits(term_mask):
                holders[v] |= 1 << i
                near[v] |= term_mask
        self.holders = tuple(holders)
        self.near = tuple(m & ~(1 << v) for v, m in enumerate(near))
        self.every_term = (1 << len(self.terms)) - 1

    def sliced(self, term: int, known: int) -> Source:
        """How ``term`` enters a plan sliced by the Known variables ``known`` (a mask of ids, all the term's): its
        Known axes first. Made once per term and variable when one Known variable slices it (the common case)."""
        memo = self._sliced[term]
        found = memo.get(known)
        if found is None:
            names, bit = self.terms[term].names, self.bit
            k_axes = [i for i, n in enumerate(names) if bit[n] & known]
            f_axes = [i for i, n in enumerate(names) if not bit[n] & known]
            found = Source((term,), (tuple(k_axes + f_axes),), tuple(names[i] for i in k_axes),
                           tuple(names[i] for i in f_axes))
            if not known & (known - 1):
                memo[known] = found
        return found

    def prune(self, asked: Iterable[str]) -> tuple[list[int], list[int]]:
        """Kept and pruned terms for a question on ``asked`` (searched, known, soft evidence; every other
        variable free): the terms of ``asked`` and those above them, as :func:`prune_barren` keeps."""
        kept = self.kept(asked)
        return bits(kept), bits(self.every_term & ~kept)

    def kept(self, asked: Iterable[str]) -> int:
        """The terms :meth:`prune` keeps, as a mask of term indices."""
        return self.reach(asked)[0]

    def reach(self, asked: Iterable[str]) -> tuple[int, int]:
        """The terms :meth:`prune` keeps (a mask of term indices) and their variables (a mask of ids)."""
        owner, closures, variables = self._owner, self._closures, self._closure_vars
        if self._simple and closures is not None:
            kept = over = 0
            for n in asked:
                if n in owner:
                    kept |= closures[owner[n]]
                    over |= variables[owner[n]]
            return kept, over
        kept, over = self._walk(asked), 0
        for ti in bits(kept):
            over |= self.term_masks[ti]
        return kept, over

    def _walk(self, asked: Iterable[str]) -> int:
        """:meth:`kept` by walking up the parents (or by :func:`prune_barren`, not a DAG of terms)."""
        if not self._simple:
            asked = set(asked)
            return _mask(prune_barren(self.terms, {n for t in self.terms for n in t.names} - asked)[0])
        owner, kept, todo = self._owner, 0, 0
        for n in asked:
            if n in owner:
                todo |= 1 << owner[n]
        parents = self._parents
        while todo:  # a walk up the parents: each kept term visited once
            low = todo & -todo
            kept |= low
            todo = (todo ^ low) | parents[low.bit_length() - 1] & ~kept
        return kept


# Above this many terms a decomposition walks up its terms' parents for each question instead of keeping
# every term's ancestors (a mask of up to that many bits per term: 2 MiB at most)
CLOSED_UP_TO = 4096


def bits(mask: int) -> list[int]:
    """The positions of the set bits of ``mask``, lowest first."""
    count = mask.bit_count()
    if count > 6 and 8 * count > mask.bit_length():  # dense (a program's pruned terms): its binary digits, read in C
        digits = bin(mask)[:1:-1].encode().translate(_DIGITS)
        return list(compress(range(len(digits)), digits))
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


_DIGITS = bytes.maketrans(b"01", b"\x00\x01")


def _mask(positions: Iterable[int]) -> int:
    """The mask with the bits ``positions`` set."""
    out = 0
    for i in positions:
        out |= 1 << i
    return out


def _topological(parents: Sequence[int]) -> list[int] | None:
    """The terms ordered parents first (term ``i``'s parents: the mask ``parents[i]``), or None if their links
    have a cycle (Kahn's algorithm)."""
    children: list[list[int]] = [[] for _ in parents]
    waiting = [m.bit_count() for m in parents]
    for i, ps in enumerate(parents):
        for p in bits(ps):
            children[p].append(i)
    ready = [i for i, w in enumerate(waiting) if w == 0]
    ordered = []
    while ready:
        i = ready.pop()
        ordered.append(i)
        for c in children[i]:
            waiting[c] -= 1
            if waiting[c] == 0:
                ready.append(c)
    return ordered if len(ordered) == len(parents) else None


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
