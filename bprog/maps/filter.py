"""A Bayesian filter over a map's location: the belief P(L_t | P_0..t, A_0..t-1), kept step by step.

A map (a program with ``map:`` roles) gives the three pieces of a filter:
the prior P(L), the sensor model P(P | L) and the prediction P(L' | A L).
:class:`BayesFilter` asks the map for each of them once, as log tables over
the location cells (plan from structure, bind once), and then every step is
constant work in log space:

- ``update(**perception)``: for each group of perception variables
  independent of the others given L (one group per sensor term in a map whose
  terms are P(Px_i | L)), gather the row of log P(group | L) for the values
  perceived, add the rows to the log belief, normalise (logsumexp);
- ``predict(**action)``: log P(L' | A = a, L) plus the log belief, summed over
  L (logsumexp), the result read as the new belief over L.

It is exact: after ``reset()``, ``update(P_0)``, then ``predict(A_0)``,
``update(P_1)``, ... ``update(P_T)``, the belief is the answer of the program
unrolled over T steps to P(L_T | P_0..T, A_0..T-1). A perception impossible
everywhere the belief allows raises :class:`ImpossiblePerception` (an
``ImpossibleEvidence``) and leaves the belief as it was.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..distribution import Distribution
from ..engine.structure import independent_groups
from ..engine.tabulate import configurations
from ..errors import BprogError, EvidenceError, ImpossibleEvidence
from ..logspace import log_normalise, logsumexp
from ..program import Program
from ..variables import Value, Variable
from .roles import MapError, roles_of

MAX_TABLE = 1 << 24  # entries of one precomputed table (a sensor group's or the transition's), checked before work


class ImpossiblePerception(ImpossibleEvidence):
    """A perception (or an action) with probability zero wherever the belief puts mass; the belief is unchanged."""

    def __init__(self, evidence: Mapping[str, Value], why: str) -> None:
        super().__init__(dict(evidence))
        shown = " ".join(f"{k}={v}" for k, v in evidence.items())
        BprogError.__init__(self, f"impossible evidence for the filter: {shown} {why}; the belief is left unchanged")


class BayesFilter:
    """The belief over a map's location variables, updated by perceptions and moved by actions.

    ::

        f = BayesFilter(bprog.load("specs/examples/maps/obstacle.yaml"))
        f.update(Obs_sensor="near")          # P(L_0 | P_0)
        f.predict(Rot="left")                # P(L_1 | P_0, A_0)
        f.belief                             # a Distribution over the location variables
        f.reset()                            # back to the map's P(L) (or reset(prior=...))

    :param program: a Bayesian map: a program with a ``map:`` section (its roles).
    :raises SpecError: if the program has no map roles, or they do not fit its decomposition.
    """

    def __init__(self, program: Program) -> None:
        roles = roles_of(program)
        self.program = program
        self.location: tuple[Variable, ...] = tuple(program.variable(n) for n in roles.location)
        self.perception: tuple[Variable, ...] = tuple(program.variable(n) for n in roles.perception)
        self.action: tuple[Variable, ...] = tuple(program.variable(n) for n in roles.action)
        self._shape = tuple(v.card for v in self.location)
        self.cells = math.prod(self._shape)
        self._groups = _sensor_groups(program, roles.perception, roles.location)
        self._group_of = {name: g for g in self._groups for name in g.names}
        self._sensor = {g.names: self._log_table(g.variables, "the sensor model") for g in self._groups}
        self._transition, self._blocked = self._log_transition(roles.next, roles.action)
        prior = program.question(roles.location, (), tabulate=False, log_space=True)
        self._prior = prior.log_weights({}, 1).reshape(-1)
        self._prior = self._prior - logsumexp(self._prior, 0)
        self._log_belief = self._prior.copy()

    # -- the tables, built once ------------------------------------------------
    def _log_table(self, search: tuple[Variable, ...], what: str) -> np.ndarray:
        """log P(search | L) as (search configurations, cells); -inf columns where P(L) = 0."""
        size = math.prod(v.card for v in search)
        _check_size(f"{what} P({' '.join(v.name for v in search)} | {' '.join(v.name for v in self.location)})",
                    size * self.cells)
        q = self.program.question([v.name for v in search], [v.name for v in self.location], tabulate=False,
                                  log_space=True)
        count, columns = configurations(self.location)
        log_probs, _ = log_normalise(q.log_weights(columns, count))
        return np.ascontiguousarray(log_probs.reshape(self.cells, size).T)

    def _log_transition(self, next_names: tuple[str, ...], action_names: tuple[str, ...]
                        ) -> tuple[np.ndarray, np.ndarray]:
        """log P(L' | A L) as (action configurations, cells L, cells L'), and which (a, l) the map rules out."""
        actions = math.prod(v.card for v in self.action)
        _check_size(f"the prediction P({' '.join(next_names)} | {' '.join(action_names)} "
                    f"{' '.join(v.name for v in self.location)})", actions * self.cells * self.cells)
        q = self.program.question(next_names, action_names + tuple(v.name for v in self.location), tabulate=False,
                                  log_space=True)
        count, columns = configurations(self.action + self.location)
        log_probs, possible = log_normalise(q.log_weights(columns, count))
        table = log_probs.reshape(actions, self.cells, self.cells)
        return table, ~possible.reshape(actions, self.cells)

    # -- the belief --------------------------------------------------------------
    @property
    def belief(self) -> Distribution:
        """P(L | everything perceived and done since the last reset), over the location variables."""
        log_probs = self._log_belief.reshape(self._shape)
        with np.errstate(under="ignore"):
            probs = np.exp(log_probs)
        return Distribution(self.location, probs, {}, log_probs.copy())

    def reset(self, prior: Distribution | Any = None) -> None:
        """Back to the map's own P(L), or to ``prior``.

        :param prior: a Distribution over the location variables, or weights shaped like the location's domains.
        :raises EvidenceError: if the prior's variables or shape do not match, or its weights are not finite
            and non-negative with a positive sum.
        """
        self._log_belief = self._prior.copy() if prior is None else self._checked_prior(prior)

    def update(self, **perception: Value) -> Distribution:
        """The belief times P(perception | L), normalised; perception variables left out are summed out.

        :returns: the new belief.
        :raises EvidenceError: if a perception variable is unknown or its value is not in its domain.
        :raises bprog.maps.filter.ImpossiblePerception: if the perception is impossible wherever the belief allows.
        """
        evidence = self._indices(perception)
        log_like = np.zeros(self.cells)
        for names, index in evidence:
            log_like += self._sensor[names][index]
        posterior = self._log_belief + log_like
        top = posterior.max()
        if top == -np.inf:
            why = ("is impossible at every location" if np.max(log_like) == -np.inf
                   else "is possible only at locations the belief rules out")
            raise ImpossiblePerception(perception, why)
        self._log_belief = _normalised(posterior, top)
        return self.belief

    def predict(self, **action: Value) -> Distribution:
        """The belief moved one lag by the action: sum over L of P(L' | action L) P(L), read as the new P(L).

        :returns: the new belief.
        :raises EvidenceError: unless exactly the action variables are given, with values in their domains.
        """
        names = [v.name for v in self.action]
        if set(action) != set(names):
            raise EvidenceError(f"predict needs exactly the action {', '.join(names)}; got {', '.join(action) or 'none'}")
        a = 0
        for var in self.action:
            a = a * var.card + var.index(action[var.name])
        held = self._log_belief > -np.inf
        if (held & self._blocked[a]).any():
            raise ImpossiblePerception(action, "has probability zero under the map at a location the belief holds")
        moved = logsumexp(self._log_belief[:, None] + self._transition[a], 0)
        self._log_belief = _normalised(moved, moved.max())
        return self.belief

    # -- checks ------------------------------------------------------------------
    def _indices(self, perception: Mapping[str, Value]) -> list[tuple[tuple[str, ...], int]]:
        """(group, flat index of its values) for every group given; a group is given whole or not at all."""
        stray = [n for n in perception if n not in self._group_of]
        if stray:
            valid = ", ".join(v.name for v in self.perception)
            raise EvidenceError(f"update: {stray[0]} is not a perception variable of {self.program.name}; "
                                f"perception: {valid}")
        out = []
        for group in self._groups:
            given = [v for v in group.variables if v.name in perception]
            if not given:
                continue
            if len(given) != len(group.variables):
                raise EvidenceError(f"update: {', '.join(group.names)} depend on one another given the location; "
                                    "give all of them or none")
            index = 0
            for var in group.variables:
                index = index * var.card + var.index(perception[var.name])
            out.append((group.names, index))
        return out

    def _checked_prior(self, prior: Any) -> np.ndarray:
        names = tuple(v.name for v in self.location)
        if isinstance(prior, Distribution):
            if prior.names != names:
                raise EvidenceError(f"reset: the prior is over {' '.join(prior.names)}; the filter's location is "
                                    f"{' '.join(names)}")
            weights = np.asarray(prior.probs, dtype=float)
        else:
            try:
                weights = np.asarray(prior, dtype=float)
            except (TypeError, ValueError):
                raise EvidenceError(f"reset: the prior is a Distribution over {' '.join(names)} or "
                                    f"{self.cells} weights shaped {self._shape}") from None
        if weights.size != self.cells or (weights.shape != self._shape and weights.ndim != 1):
            raise EvidenceError(f"reset: the prior has shape {weights.shape}; the location {' '.join(names)} "
                                f"needs {self._shape}")
        weights = weights.reshape(-1)
        if not np.isfinite(weights).all() or (weights < 0).any() or not weights.sum() > 0:
            raise EvidenceError("reset: the prior's weights must be finite, non-negative and not all zero")
        with np.errstate(divide="ignore"):
            log_w = np.log(weights)
        return _normalised(log_w, log_w.max())


class _Group:
    """Perception variables that depend on one another given the location (one per sensor term, typically)."""

    def __init__(self, variables: tuple[Variable, ...]) -> None:
        self.variables = variables
        self.names = tuple(v.name for v in variables)


def _sensor_groups(program: Program, perception: tuple[str, ...], location: tuple[str, ...]) -> tuple[_Group, ...]:
    groups = independent_groups(program.terms, perception, location)
    return tuple(_Group(tuple(program.variable(n) for n in g)) for g in groups)


def _check_size(what: str, entries: int) -> None:
    if entries > MAX_TABLE:
        raise MapError(f"the filter would tabulate {what}: {entries:,} entries, more than {MAX_TABLE:,}; "
                       "use a map with fewer location cells, or perception variables independent given the "
                       "location (one sensor term each)")


def _normalised(log_weights: np.ndarray, top: float) -> np.ndarray:
    with np.errstate(under="ignore"):
        return log_weights - (top + math.log(np.exp(log_weights - top).sum()))
