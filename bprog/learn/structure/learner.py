"""Learning a Bayesian network's structure and tables from complete discrete data.

``learn_structure(data, StructureConfig(...))`` codes the columns (:mod:`.coded`),
finds a DAG -- by score search (:mod:`.search`: ``hill`` or ``tabu``, under a
decomposable score of :mod:`.scores`) or by independence tests (:mod:`.pc`)
-- and learns one table P(X | parents) per variable from the same counts, with
the chosen prior: Laplace's (alpha 1), none (maximum likelihood) or BDeu's
pseudo-counts ``ess / (q r)``, the default under ``score='bdeu'``. The
result's ``program`` is an ordinary program (its terms are learned tables) that
saves as a spec.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ...data import DataLike, as_data
from ...errors import DataError, LimitError, shown
from ...forms.base import Scope
from ...limits import TABLE_ENTRIES
from ...program import Program
from ...progress import Progress  # at run time: the reference manual resolves the signature's names
from ...variables import Variable
from ..config import LearnConfig
from ..table import TableLearner, TableStats
from .coded import Coded, code
from .scores import FamilyScores, NetworkScore, Scoring, network_score
from .search import Constraints, Moves, restarted


METHODS = ("hill", "tabu", "pc")
TESTS = ("g", "chi2")  # PC's statistics (bprog.learn.structure.pc)
PRIORS = ("laplace", "none", "bdeu")
MAX_VARIABLES = 200  # a search's first sweep scores variables**2 families
_ARC = re.compile(r"^\s*([^\s<>-]+)\s*->\s*([^\s<>-]+)\s*$")


@dataclass(frozen=True)
class StructureConfig:
    """How to learn a structure; every field is checked when the configuration is made.

    :raises DataError: for an unknown score, method, test or prior, a negative ``max_parents`` or ``restarts``,
        an ``alpha`` outside (0, 1), ``ess`` not positive, or an arc both required and forbidden.
    """

    score: str = "bic"
    """What the search maximises: ``bic``, ``bdeu``, ``aic`` or ``loglik`` (bprog.learn.structure.scores)."""
    method: str = "tabu"
    """``hill`` (greedy hill climbing), ``tabu`` (tabu search) or ``pc`` (the PC algorithm's tests)."""
    max_parents: int | None = None
    """At most this many parents per variable (``pc``: conditioning sets of at most this many); None: no bound."""
    require: tuple[tuple[str, str], ...] = ()
    """Arcs (parent, child) the network must have."""
    forbid: tuple[tuple[str, str], ...] = ()
    """Arcs (parent, child) it must not have."""
    seed: int = 0
    """The seed of the random orders in which the searches break ties."""
    ess: float = 1.0
    """BDeu's equivalent sample size (its score and its tables' pseudo-counts)."""
    prior: str | None = None
    """The tables' prior: ``laplace``, ``none`` or ``bdeu``; None: ``bdeu`` under the BDeu score, else ``laplace``."""
    alpha: float = 0.05
    """PC: the significance level of its independence tests."""
    test: str = "g"
    """PC: the statistic, ``g`` (G test) or ``chi2`` (Pearson's)."""
    tabu_length: int = 10
    """Tabu search: the inverse of each of its last this many moves is tabu."""
    patience: int = 10
    """Tabu search: it stops after this many moves without a better network."""
    restarts: int = 7
    """Hill and tabu: more searches from the start, each breaking ties in its own order; the best is kept."""

    def __post_init__(self) -> None:
        Scoring(self.score, self.ess)
        _one_of("method", self.method, METHODS)
        _one_of("test", self.test, TESTS)
        if self.prior is not None:
            _one_of("prior", self.prior, PRIORS)
        if self.max_parents is not None and (not isinstance(self.max_parents, int) or self.max_parents < 0):
            raise DataError(f"--max-parents must be a whole number >= 0, got {self.max_parents!r}")
        if not 0 < self.alpha < 1:
            raise DataError(f"--alpha (the tests' significance level) must be between 0 and 1, got {self.alpha!r}")
        if not isinstance(self.restarts, int) or self.restarts < 0:
            raise DataError(f"--restarts must be a whole number >= 0, got {self.restarts!r}")
        if self.tabu_length < 1 or self.patience < 0:
            raise DataError(f"tabu search needs tabu_length >= 1 and patience >= 0, got {self.tabu_length} and "
                            f"{self.patience}")
        twice = set(self.require) & set(self.forbid)
        if twice:
            a, b = sorted(twice)[0]
            raise DataError(f"--require '{a}->{b}' and --forbid '{a}->{b}' name the same arc")

    @property
    def table_prior(self) -> str:
        """The prior the tables are learned with (``prior``, or the default it stands for)."""
        return self.prior or ("bdeu" if self.score == "bdeu" else "laplace")


def _one_of(what: str, value: str, valid: Sequence[str]) -> None:
    if value not in valid:
        raise DataError(f"unknown {what} {shown(value)}; valid: {', '.join(valid)}")


def parse_arc(text: str, flag: str = "--require") -> tuple[str, str]:
    """``'A->B'`` -> ("A", "B")."""
    match = _ARC.match(text)
    if not match:
        raise DataError(f"{flag} {shown(text)}: expected an arc PARENT->CHILD, e.g. 'Rain->Wet'")
    return match.group(1), match.group(2)


@dataclass(frozen=True)
class Structure:
    """A learned structure: ``parents`` of each variable (data order), every score of it, and its ``program``."""

    program: Program
    parents: Mapping[str, tuple[str, ...]]
    score: NetworkScore
    config: StructureConfig
    steps: int  # moves made (hill, tabu) or independence tests run (pc)
    families: int  # distinct families counted (hill, tabu)

    @property
    def arcs(self) -> tuple[tuple[str, str], ...]:
        return tuple((p, child) for child, parents in self.parents.items() for p in parents)

    def describe(self) -> str:
        c = self.config
        how = f"{c.method}, {c.score}" if c.method != "pc" else f"pc, {c.test} tests at alpha {c.alpha:g}"
        return (f"{len(self.arcs)} arcs ({how}) from {self.score.rows} rows; {c.score} "
                f"{self.score.value(c.score):.3f}; tables: prior {c.table_prior}")


def learn_structure(data: DataLike, config: StructureConfig = StructureConfig(),
                    variables: Mapping[str, Variable] | None = None, progress: Progress | None = None,
                    name: str | None = None) -> Structure:
    """Learn a DAG and its tables from complete discrete data.

    :param data: the records: a CSV path, a :class:`~bprog.Data`, or a mapping of column names to arrays.
    :param config: how to search (default: tabu search under BIC, tables with Laplace's prior).
    :param variables: the variables to learn over, by name, with their domains (each must be a column; the
        other columns are left out); None: every column, its domain its distinct values, sorted.
    :param progress: counts the moves (or PC's rounds of tests) as the search makes them.
    :param name: the learned program's name (default: the data file's stem).
    :returns: the arcs, every score of the DAG on the data, and the program (one learned table per variable).
    :raises DataError: for an arc naming an unknown variable, required arcs that make a cycle or give a
        variable more parents than ``max_parents``, an empty cell, a column that is not a valid name, or a value
        outside a given domain.
    :raises LimitError: past a fixed budget: more than 200 variables, a column of more than 1,000 values, PC
        needing more than 500,000 tests, or a learned table of more than 2**24 entries.
    """
    records = as_data(data)
    count = len(variables) if variables is not None else len(records.names)
    if count > MAX_VARIABLES:
        raise LimitError(f"{records.source}: {count} variables, more than the {MAX_VARIABLES} a structure search "
                         "takes; choose some with --variables SPEC.yaml (bprog.learn_structure(..., variables=))")
    coded = code(records, variables)
    constraints = _constraints(coded, config)
    rng = np.random.default_rng(config.seed)
    families = 0
    if config.method == "pc":
        from .pc import Independence, orient, skeleton  # scipy.stats: imported for the tests only

        found = skeleton(Independence(coded, config.test), constraints, config.alpha, config.max_parents, progress)
        parents, steps = orient(len(coded.variables), found, constraints), found.tests
    else:
        scores = FamilyScores(coded, Scoring(config.score, config.ess))
        moves = Moves(config.tabu_length, config.patience) if config.method == "tabu" else Moves()
        climb = restarted(scores, constraints, _required_parents(coded, constraints), rng, moves, config.restarts,
                          progress)
        parents, steps, families = [set(p) for p in climb.parents], climb.steps, scores.computed
    program = _program(coded, parents, config, name or _program_name(coded.source))
    named = {coded.names[v]: tuple(coded.names[p] for p in sorted(ps)) for v, ps in enumerate(parents)}
    score = network_score(coded, [((v,), sorted(ps)) for v, ps in enumerate(parents)], config.ess)
    return Structure(program, named, score, config, steps, families)


def _constraints(coded: Coded, config: StructureConfig) -> Constraints:
    def arcs(pairs: tuple[tuple[str, str], ...], flag: str) -> frozenset[tuple[int, int]]:
        out = set()
        for a, b in pairs:
            if a == b:
                raise DataError(f"{flag} '{a}->{b}': an arc needs two different variables")
            for n in (a, b):
                if n not in coded.names:
                    raise DataError(f"{flag} '{a}->{b}': {shown(n)} is not a variable of {coded.source}; "
                                    f"variables: {', '.join(coded.names)}")
            out.add((coded.position(a), coded.position(b)))
        return frozenset(out)

    required, forbidden = arcs(config.require, "--require"), arcs(config.forbid, "--forbid")
    _check_acyclic(coded, required)
    for child in {b for _, b in required}:
        count = sum(1 for _, b in required if b == child)
        if config.max_parents is not None and count > config.max_parents:
            raise DataError(f"--require gives {coded.names[child]} {count} parents, more than --max-parents "
                            f"{config.max_parents}")
    return Constraints(required, forbidden, config.max_parents)


def _check_acyclic(coded: Coded, required: frozenset[tuple[int, int]]) -> None:
    parents = {b: {a for a, c in required if c == b} for _, b in required}
    left = {n for arc in required for n in arc}
    while True:
        roots = {n for n in left if not parents.get(n, set()) & left}
        if not roots:
            break
        left -= roots
    if left:  # every node left has a parent left: walk up the parents until one repeats
        path = [min(left)]
        while (up := min(parents[path[-1]] & left)) not in path:
            path.append(up)
        loop = path[path.index(up):] + [up]
        raise DataError("--require: the required arcs make a cycle: "
                        + " -> ".join(coded.names[i] for i in reversed(loop)))


def _required_parents(coded: Coded, constraints: Constraints) -> list[set[int]]:
    parents: list[set[int]] = [set() for _ in coded.variables]
    for a, b in constraints.required:
        parents[b].add(a)
    return parents


def _program(coded: Coded, parents: list[set[int]], config: StructureConfig, name: str) -> Program:
    terms = []
    for child in _topological(parents):
        right = sorted(parents[child])
        scope = Scope((coded.variables[child],), tuple(coded.variables[p] for p in right))
        size = math.prod(v.card for v in scope.variables)
        if size > TABLE_ENTRIES:
            raise LimitError(f"the learned table of {scope.text()} would have {size} entries, more than "
                             f"{TABLE_ENTRIES}; bound the parents with --max-parents K")
        counts = coded.table_counts(child, right)
        learner = TableLearner(scope, _table_config(config, size))
        terms.append(learner.finalize(TableStats(counts, 1, coded.rows), (coded.source,)))
    return Program(name, {v.name: v for v in coded.variables}, tuple(terms), source=coded.source)


def _table_config(config: StructureConfig, size: int) -> LearnConfig:
    prior = config.table_prior
    if prior == "bdeu":
        return LearnConfig("table", alpha=config.ess / size, prior=None)
    return LearnConfig("table", alpha=1.0 if prior == "laplace" else 0.0, prior=prior)


def _topological(parents: list[set[int]]) -> list[int]:
    """The nodes, each after its parents; among the nodes ready, the first in data order."""
    done: list[int] = []
    placed: set[int] = set()
    while len(done) < len(parents):
        ready = next(v for v in range(len(parents)) if v not in placed and parents[v] <= placed)
        done.append(ready)
        placed.add(ready)
    return done


def _program_name(source: str) -> str:
    stem = Path(source).stem
    return stem if re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", stem) else "learned"
