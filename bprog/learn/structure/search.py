"""Score search over DAGs: greedy hill climbing and tabu search, by adding, removing and reversing one arc.

The gain of every move is kept in three matrices (``add[u, v]``: the gain of
the arc u -> v; ``remove`` and ``reverse`` for an arc u -> v that is there),
and a move changes the parents of one child (two for a reversal), so only
those children's columns are scored again -- through :class:`FamilyScores`,
which counts each (child, parent set) once. An arc that would close a cycle is
never taken: the transitive closure of the graph is kept (updated in place
after an addition, recomputed after a removal), and a reversal u -> v is
checked for another path from u to v.

Ties (moves whose gains differ by less than a relative 1e-9, as adding u -> v
and v -> u to an empty graph do under BIC) are broken by a random order of the
moves drawn once from the search's generator, so a seed fixes the result.
Hill climbing stops when no move gains; tabu search takes the best move not
made tabu (the inverse of one of its last ``tabu_length`` moves), gaining or
not, and returns the best graph seen once ``patience`` moves in a row have not
improved on it.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Iterable

import numpy as np

from .scores import FamilyScores

if TYPE_CHECKING:
    from ...progress import Progress

ADD, REMOVE, REVERSE = 0, 1, 2
MOVE_NAMES = ("add", "remove", "reverse")
TIE = 1e-9  # gains closer than this (relative to the score) are ties
MAX_STEPS = 100_000
MAX_FAMILY_TABLE = 1 << 20  # entries (parent configurations x child values) of a table a move may make


@dataclass(frozen=True)
class Constraints:
    """Arcs as (parent, child) column pairs; ``max_parents`` None for no bound; ``max_table``: the largest
    family table (parent configurations x child values) a move may make."""

    required: frozenset[tuple[int, int]] = frozenset()
    forbidden: frozenset[tuple[int, int]] = frozenset()
    max_parents: int | None = None
    max_table: int = MAX_FAMILY_TABLE


@dataclass(frozen=True)
class Climb:
    parents: tuple[frozenset[int], ...]
    score: float
    steps: int


@dataclass(frozen=True)
class Moves:
    """How the search moves: ``tabu_length`` 0 is hill climbing."""

    tabu_length: int = 0
    patience: int = 0
    max_steps: int = MAX_STEPS


class _Graph:
    """The search's current DAG, its family scores, the gain of every move and its transitive closure."""

    def __init__(self, scores: FamilyScores, constraints: Constraints, start: list[set[int]]) -> None:
        self.scores, self.constraints = scores, constraints
        self.cards = scores.coded.cards
        self.n = n = len(self.cards)
        self.parents = [set(p) for p in start]
        self._card_array = np.array(self.cards, dtype=np.int64)
        self._forbidden = np.zeros((n, n), dtype=bool)
        for u, v in constraints.forbidden:
            self._forbidden[u, v] = True
        self.base = np.zeros(n)
        self.add = np.full((n, n), -np.inf)
        self.remove = np.full((n, n), -np.inf)
        self.reach = _closure(self._adjacency())
        for v in range(n):
            self._rescore(v)

    @property
    def total(self) -> float:
        return float(self.base.sum())

    def _adjacency(self) -> np.ndarray:
        arcs = np.zeros((self.n, self.n), dtype=bool)
        for v, parents in enumerate(self.parents):
            arcs[list(parents), v] = True
        return arcs

    def _allowed_parents(self, v: int) -> list[int]:
        """The variables that may become a parent of ``v`` (acyclicity aside): not one yet, not forbidden, and
        within --max-parents and the largest family table."""
        c, here = self.constraints, self.parents[v]
        if c.max_parents is not None and len(here) >= c.max_parents:
            return []
        size = self.cards[v] * math.prod(self.cards[p] for p in here)
        if size > c.max_table:  # required arcs may have made it so: then no more parents
            return []
        allowed = (self._card_array * size <= c.max_table) & ~self._forbidden[:, v]
        allowed[v] = False
        allowed[list(here)] = False
        return np.flatnonzero(allowed).tolist()

    def _rescore(self, v: int) -> None:
        """The gains of every move that changes the parents of ``v``."""
        here = frozenset(self.parents[v])
        self.base[v] = self.scores(v, here)
        self.add[:, v] = -np.inf
        self.remove[:, v] = -np.inf
        added = self._allowed_parents(v)
        self.add[added, v] = np.array(self.scores.with_each(v, here, added)) - self.base[v]
        for u in here:
            if (u, v) not in self.constraints.required:
                self.remove[u, v] = self.scores(v, here - {u}) - self.base[v]

    def clone(self) -> "_Graph":
        """An independent copy (the family scores shared)."""
        twin = object.__new__(_Graph)
        twin.__dict__.update(self.__dict__)
        twin.parents = [set(p) for p in self.parents]
        twin.base, twin.add, twin.remove = self.base.copy(), self.add.copy(), self.remove.copy()
        twin.reach = self.reach.copy()
        return twin

    def gains(self) -> np.ndarray:
        """Every move's gain, shape (3, n, n); a move that would close a cycle by adding an arc is -inf."""
        add = np.where(self.reach.T, -np.inf, self.add)  # u -> v closes a cycle when v reaches u
        return np.stack([add, self.remove, self.remove + self.add.T])

    def reversible(self, u: int, v: int) -> bool:
        """Whether u -> v can turn into v -> u: no other path from u to v."""
        return not path_exists(u, v, lambda node: [c for c in self._children(node) if (node, c) != (u, v)])

    def _children(self, u: int) -> list[int]:
        return [c for c in range(self.n) if u in self.parents[c]]

    def apply(self, move: int, u: int, v: int) -> None:
        if move == ADD:
            self.parents[v].add(u)
            ancestors, descendants = self.reach[:, u].copy(), self.reach[v, :].copy()
            ancestors[u] = descendants[v] = True
            self.reach |= np.outer(ancestors, descendants)
        else:
            self.parents[v].discard(u)
            if move == REVERSE:
                self.parents[u].add(v)
            self.reach = _closure(self._adjacency())
        self._rescore(v)
        if move == REVERSE:
            self._rescore(u)

    def frozen(self) -> tuple[frozenset[int], ...]:
        return tuple(frozenset(p) for p in self.parents)


def path_exists(start: int, goal: int, children: Callable[[int], Iterable[int]]) -> bool:
    """Whether a path of one arc or more leads from ``start`` to ``goal``."""
    seen, todo = set(), list(children(start))
    while todo:
        node = todo.pop()
        if node == goal:
            return True
        if node not in seen:
            seen.add(node)
            todo.extend(children(node))
    return False


def _closure(arcs: np.ndarray) -> np.ndarray:
    """reach[a, b]: a path of one arc or more from a to b (repeated squaring, as floats for the matrix product)."""
    reach = arcs.astype(np.float64)
    while True:
        grown = ((reach + reach @ reach) > 0).astype(np.float64)
        if np.array_equal(grown, reach):
            return reach > 0
        reach = grown


def search(scores: FamilyScores, constraints: Constraints, start: list[set[int]], rng: np.random.Generator,
           moves: Moves = Moves(), progress: Progress | None = None) -> Climb:
    """The best DAG found from ``start`` (which must hold the required arcs and no cycle)."""
    return _search(_Graph(scores, constraints, start), rng, moves, progress)


def _search(graph: _Graph, rng: np.random.Generator, moves: Moves, progress: Progress | None) -> Climb:
    order = rng.permutation(3 * graph.n * graph.n).reshape(3, graph.n, graph.n)
    tabu: deque[tuple[int, int, int]] = deque(maxlen=moves.tabu_length or None)
    best, best_score, since, steps = graph.frozen(), graph.total, 0, 0
    while steps < moves.max_steps:
        chosen = _best_move(graph, order, tabu if moves.tabu_length else (), graph.total)
        if chosen is None or (not moves.tabu_length and chosen[1] <= TIE * max(1.0, abs(graph.total))):
            break
        (move, u, v), _ = chosen
        graph.apply(move, u, v)
        steps += 1
        tabu.append(_inverse(move, u, v))
        if graph.total > best_score + TIE * max(1.0, abs(best_score)):
            best, best_score, since = graph.frozen(), graph.total, 0
        else:
            since += 1
        if progress is not None:
            names = graph.scores.coded.names
            progress.advance(1, note=f"{MOVE_NAMES[move]} {names[u]}->{names[v]}, best score {best_score:.1f}")
        if moves.tabu_length and since > moves.patience:
            break
    return Climb(best, best_score, steps)


def restarted(scores: FamilyScores, constraints: Constraints, start: list[set[int]], rng: np.random.Generator,
              moves: Moves = Moves(), restarts: int = 0, progress: Progress | None = None) -> Climb:
    """The best of a search from ``start`` and ``restarts`` more from it, each breaking ties in its own random
    order; the family scores are shared, so a restart counts only the families it has not met."""
    first = _Graph(scores, constraints, start)
    best = _search(first.clone(), rng, moves, progress)
    steps = best.steps
    for _ in range(restarts):
        found = _search(first.clone(), rng, moves, progress)
        steps += found.steps
        if found.score > best.score + TIE * max(1.0, abs(best.score)):
            best = found
    return Climb(best.parents, best.score, steps)


def _inverse(move: int, u: int, v: int) -> tuple[int, int, int]:
    return (REMOVE, u, v) if move == ADD else (ADD, u, v) if move == REMOVE else (REVERSE, v, u)


def _best_move(graph: _Graph, order: np.ndarray, tabu, total: float) -> tuple[tuple[int, int, int], float] | None:
    gains = graph.gains()
    for move, u, v in tabu:
        gains[move, u, v] = -np.inf
    while True:
        top = gains.max()
        if not np.isfinite(top):
            return None
        tied = np.flatnonzero(gains.reshape(-1) >= top - TIE * max(1.0, abs(total)))
        pick = int(tied[np.argmin(order.reshape(-1)[tied])])
        move, u, v = np.unravel_index(pick, gains.shape)
        if move != REVERSE or graph.reversible(int(u), int(v)):
            return (int(move), int(u), int(v)), float(gains[move, u, v])
        gains[move, u, v] = -np.inf
