"""A Bayesian map: a program seen through its roles, with its three questions compiled."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Sequence

from ..distribution import Distribution
from ..errors import EvidenceError
from ..program import Program
from ..question import Question
from ..variables import Value
from .roles import Behaviour, MapError, Roles, make_roles, roles_of, with_roles


@dataclass(frozen=True, eq=False)
class BayesianMap:
    """``program`` with map ``roles``. Build with :meth:`of` (roles from the spec) or :meth:`with_roles`.

    ::

        m = BayesianMap.of(bprog.load("robot.yaml"))
        m.localisation()(Px0=3, Px1=1)              # P(L | P)
        m.behave({"Dir_next": 0}, Dir=2)              # P(A | [L = 2] [L' = 0])

    :param program: the program.
    :param roles: its variables' roles: perception, location, next location, action; its behaviours.
    """

    program: Program
    roles: Roles

    @classmethod
    def of(cls, program: Program) -> "BayesianMap":
        """The map a program declares with its ``map:`` section.

        :param program: the program.
        :returns: the map.
        :raises SpecError: if the program declares no roles, or they do not fit it.
        """
        return cls(program, roles_of(program))

    @classmethod
    def with_roles(cls, program: Program, perception: Sequence[str], location: Sequence[str],
                   next: Sequence[str], action: Sequence[str],
                   behaviours: Mapping[str, Mapping[str, Any]] | None = None) -> "BayesianMap":
        """Declare roles on a program (checked as a ``map:`` section is).

        :param program: the program.
        :param perception: the perceived variables.
        :param location: the location variables.
        :param next: the location variables one step later.
        :param action: the action variables.
        :param behaviours: named behaviours: each a goal over the next location (as a ``map:`` section has).
        :returns: the map.
        :raises SpecError: if a role names an unknown variable, a variable has two roles, or the
            decomposition does not give the roles their terms.
        """
        return cls.of(with_roles(program, make_roles(perception, location, next, action, behaviours or {})))

    @property
    def name(self) -> str:
        """The program's name."""
        return self.program.name

    def localisation(self) -> Question:
        """P(L | P).

        :returns: the compiled localisation question.
        """
        return self.program.question(self.roles.location, self.roles.perception)

    def prediction(self) -> Question:
        """P(L' | A L).

        :returns: the compiled prediction question.
        """
        return self.program.question(self.roles.next, self.roles.action + self.roles.location)

    def behaviour(self, goal: Sequence[str] | None = None) -> Question:
        """P(A | L L'), or with goals on some next variables only: P(A | L goal) (the others summed out).

        :param goal: the next variables the goal is on (default: all of them).
        :returns: the compiled behaviour question.
        :raises bprog.maps.roles.MapError: if ``goal`` names a variable that is not a next location variable, or none.
        """
        goal = tuple(self.roles.next if goal is None else goal)
        stray = [n for n in goal if n not in self.roles.next]
        if stray or not goal:
            raise MapError(f"{self.name}: a goal is on next variables ({', '.join(self.roles.next)}); "
                           f"got {', '.join(goal) or 'none'}")
        return self.program.question(self.roles.action, self.roles.location + goal)

    def locate(self, **perceived: Value) -> Distribution:
        """P(L | P = perceived).

        :returns: the location's distribution.
        :raises EvidenceError: if a perceived value is missing or not in its domain.
        """
        return self.localisation()(**perceived)

    def behave(self, goal: Mapping[str, Value] | str, **location: Value) -> Distribution:
        """P(A | [L = location] [L' = goal]).

        :param goal: {next variable: value}, or the name of one of the map's behaviours.
        :returns: the action's distribution.
        :raises bprog.maps.roles.MapError: if the named behaviour runs a sub-map (ask that map).
        :raises EvidenceError: if a location value is missing or not in its domain.
        """
        if isinstance(goal, str):
            named = self.roles.behaviour(goal)
            if named.map is not None:
                raise MapError(f"{self.name}: behaviour {goal!r} runs sub-map {named.map!r}; ask that map "
                               "(see sub_behaviour), or give this map's goal as {NEXT: value}")
            goal = dict(named.goal)
        missing = [n for n in self.roles.location if n not in location]
        if missing:
            raise EvidenceError(f"{self.name}: behave needs the location: no value for {', '.join(missing)}")
        return self.behaviour(tuple(goal))(**location, **goal)

    def sub_behaviour(self, name: str) -> Behaviour:
        """For an abstraction: the named behaviour, i.e. the sub-map (``map``) to run and its goal.

        :param name: the behaviour's name.
        :returns: the behaviour.
        :raises bprog.maps.roles.MapError: if the map has no behaviour of that name (the message lists those it has).
        """
        return self.roles.behaviour(name)
