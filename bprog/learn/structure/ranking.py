"""Structures compared on data: each program's decomposition scored with :mod:`.scores`, whatever its numbers.

A term P(L | R) is one family (its Left variables counted as one joint child),
so a program written by hand and one ``bprog structure`` learned are scored by
the same definitions: the maximum-likelihood log-likelihood, its BIC and AIC,
and BDeu with equivalent sample size ``ess``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from ...data import DataLike, as_data
from ...errors import DataError
from ...program import Program  # at run time: the reference manual resolves the signature's names
from ..compare import aligned
from .coded import code
from .scores import SCORES, NetworkScore, network_score


TIE = 1e-9
COLUMNS = ("candidate", "records", "params", "log-lik", "BIC", "AIC", "BDeu")


def structure_score(program: Program, data: DataLike, ess: float = 1.0) -> NetworkScore:
    """Every score of ``program``'s decomposition on ``data``, whatever the numbers of its forms: a term
    P(L | R) is one family, its Left variables counted as one child.

    :param program: the structure to score.
    :param data: the records: a CSV path, a :class:`~bprog.Data`, or a mapping of column names to arrays, with a
        column for each of the program's variables.
    :param ess: BDeu's equivalent sample size.
    :returns: the log-likelihood of the maximum-likelihood tables, the free parameters, BIC, AIC and BDeu.
    :raises DataError: if a variable has no column, a value is outside its domain, or ``ess`` is not positive.
    """
    records = as_data(data)
    records.require(list(program.variables), "the structure's score")
    coded = code(records, program.variables)
    families = [([coded.position(v.name) for v in t.scope.left], [coded.position(v.name) for v in t.scope.right])
                for t in program.terms]
    return network_score(coded, families, ess)


@dataclass(frozen=True)
class Ranking:
    """Candidates' scores, best first by ``by`` (one of :data:`SCORES`)."""

    scores: Mapping[str, NetworkScore]
    by: str = "bic"

    def __post_init__(self) -> None:
        if self.by not in SCORES:
            raise DataError(f"unknown score {self.by!r}; scores: {', '.join(SCORES)}")
        if not self.scores:
            raise DataError("nothing to compare: give at least one program")

    @property
    def best(self) -> str:
        """The best by ``by``; of candidates within a relative 1e-9 of it (equivalent structures, whose scores
        differ by rounding only), the first."""
        top = max(s.value(self.by) for s in self.scores.values())
        return next(n for n, s in self.scores.items() if s.value(self.by) >= top - TIE * max(1.0, abs(top)))

    def table(self) -> str:
        rows = [[name, str(s.rows), str(s.params), *(f"{v:.3f}" for v in (s.loglik, s.bic, s.aic, s.bdeu))]
                for name, s in self.scores.items()]
        lines = aligned([list(COLUMNS), *rows])
        ess = next(iter(self.scores.values())).ess
        return "\n".join(lines + [f"best by {self.by}: {self.best} (BDeu with ess {ess:g})"])

    def to_json(self) -> dict[str, Any]:
        return {"scores": {name: s.to_json() for name, s in self.scores.items()}, "by": self.by, "best": self.best}


def rank(programs: Mapping[str, Program], data: DataLike, by: str = "bic", ess: float = 1.0) -> Ranking:
    records = as_data(data)
    return Ranking({name: structure_score(p, records, ess) for name, p in programs.items()}, by)
