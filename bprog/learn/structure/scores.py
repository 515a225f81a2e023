"""Decomposable scores of a network's structure on data: log-likelihood, BIC, AIC, BDeu (natural logarithms).

For one family -- a child X with r values, its parents with q configurations,
``n[j, k]`` rows with the parents in configuration j and X = k, n_j rows in j,
N rows in all:

- ``loglik = sum_jk n_jk ln(n_jk / n_j)`` (the maximum-likelihood tables' log-likelihood);
- ``params = (r - 1) q``, every parent configuration counted, seen or not;
- ``bic = loglik - params ln(N) / 2`` and ``aic = loglik - params`` (higher is better);
- ``bdeu = sum_j [lnG(a_j) - lnG(a_j + n_j)] + sum_jk [lnG(a_jk + n_jk) - lnG(a_jk)]``, with
  ``a_j = ess / q`` and ``a_jk = ess / (q r)`` (a configuration without rows adds 0).

A network's score is the sum over its families. These are the definitions
``bprog structure`` searches with and ``bprog compare --score`` reports:
pyAgrum's BIC is this one divided by ln 2, pgmpy's ``BIC`` (``BicScore``) is this one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from ...errors import DataError
from .coded import Coded, FamilyCounts

SCORES = ("bic", "bdeu", "aic", "loglik")


@dataclass(frozen=True)
class Scoring:
    """A score by name (:data:`SCORES`), with BDeu's equivalent sample size ``ess``."""

    name: str = "bic"
    ess: float = 1.0

    def __post_init__(self) -> None:
        if self.name not in SCORES:
            raise DataError(f"unknown score {self.name!r}; scores: {', '.join(SCORES)}")
        if not (self.ess > 0 and math.isfinite(self.ess)):
            raise DataError(f"the equivalent sample size (--ess) must be a positive number, got {self.ess!r}")

    def family(self, counts: FamilyCounts, rows: int) -> float:
        if self.name == "bdeu":
            return bdeu(counts, self.ess)
        return self.penalised(loglik(counts), params(counts), rows)

    def penalised(self, fit: float, free: int, rows: int) -> float:
        """The score of a family of log-likelihood ``fit`` with ``free`` parameters (not BDeu)."""
        if self.name == "loglik":
            return float(fit)
        return float(fit - free * (math.log(rows) / 2 if self.name == "bic" else 1.0))


def loglik(counts: FamilyCounts) -> float:
    return counts.sum_nlogn(counts.counts) - counts.sum_nlogn(counts.counts.sum(axis=1))


def params(counts: FamilyCounts) -> int:
    return (counts.child_values - 1) * counts.configurations


def bdeu(counts: FamilyCounts, ess: float) -> float:
    n = counts.counts
    a_j = ess / counts.configurations
    a_jk = a_j / counts.child_values
    seen = n[n > 0]
    cells = n.sum(axis=1)
    cells = cells[cells > 0]
    return float((gammaln(a_j) - gammaln(a_j + cells)).sum() + (gammaln(a_jk + seen) - gammaln(a_jk)).sum())


_LGAMMA = np.frompyfunc(math.lgamma, 1, 1)


def gammaln(x: np.ndarray | float) -> np.ndarray:
    """ln Gamma, elementwise (math.lgamma: scipy.special costs a quarter of a second to import)."""
    return np.asarray(_LGAMMA(x), dtype=float)


class FamilyScores:
    """The score of each family of one coded data set, computed once: (child, parent set) -> score."""

    def __init__(self, coded: Coded, scoring: Scoring) -> None:
        self.coded, self.scoring = coded, scoring
        self._known: dict[tuple[int, frozenset[int]], float] = {}

    @property
    def computed(self) -> int:
        """How many distinct families have been counted so far."""
        return len(self._known)

    def __call__(self, child: int, parents: Iterable[int]) -> float:
        key = (child, frozenset(parents))
        found = self._known.get(key)
        if found is None:
            counts = self.coded.family((child,), sorted(key[1]))
            found = self._known[key] = self.scoring.family(counts, self.coded.rows)
        return found

    def with_each(self, child: int, parents: frozenset[int], extra: Sequence[int]) -> list[float]:
        """The score of ``child`` given ``parents`` and each one of ``extra`` more: the families not met yet are
        counted together from the key of ``parents`` (BDeu's, one by one from it)."""
        coded, known = self.coded, self._known
        missing = [u for u in extra if (child, parents | {u}) not in known]
        if missing:
            base = coded.key(sorted(parents))
            configurations = math.prod(coded.cards[p] for p in parents)
            fits = None if self.scoring.name == "bdeu" else coded.logliks_with_each(child, base, configurations,
                                                                                    missing)
            for i, u in enumerate(missing):
                size = configurations * coded.cards[u]
                if fits is None:
                    counts = coded.counted((coded.codes[child], coded.cards[child]), coded.extended(*base, u), size)
                    found = self.scoring.family(counts, coded.rows)
                else:
                    found = self.scoring.penalised(fits[i], (coded.cards[child] - 1) * size, coded.rows)
                known[child, parents | {u}] = found
        return [known[child, parents | {u}] for u in extra]


@dataclass(frozen=True)
class NetworkScore:
    """Every score of one structure on one data set (:data:`SCORES`; ``params``: free parameters)."""

    rows: int
    loglik: float
    params: int
    bic: float
    aic: float
    bdeu: float
    ess: float = 1.0

    def value(self, name: str) -> float:
        return float(getattr(self, name))

    def to_json(self) -> dict[str, float | int]:
        return {"records": self.rows, "loglik": self.loglik, "params": self.params, "bic": self.bic,
                "aic": self.aic, "bdeu": self.bdeu, "ess": self.ess}


def network_score(coded: Coded, families: Sequence[tuple[Sequence[int], Sequence[int]]],
                  ess: float = 1.0) -> NetworkScore:
    """The scores of the structure whose families are ``(child columns, parent columns)``; a family with several
    child columns is scored as one child whose values are their configurations."""
    Scoring("bdeu", ess)  # the same check of ess as a search's
    fit, free, prior = 0.0, 0, 0.0
    for child, parents in families:
        counts = coded.family(tuple(child), tuple(parents))
        fit += loglik(counts)
        free += params(counts)
        prior += bdeu(counts, ess)
    penalty = free * math.log(coded.rows) / 2
    return NetworkScore(coded.rows, fit, free, fit - penalty, fit - free, prior, ess)
