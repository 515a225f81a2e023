"""Map roles: which variables of a program are perception, location, next location and action.

A Bayesian map is a program with these roles whose decomposition lets it
answer three questions: localisation P(L | P), prediction P(L' | A L) and
behaviour P(A | L L'), where L' (``next``) is the location at t + dt. Roles
are checked on the structure alone (no numbers are computed): the names exist,
the roles are disjoint and non-empty, each next variable has the domain of its
location variable, and each question can depend on what it is asked about
(the variables are not d-separated, see :mod:`bprog.maps.graph`).

Named behaviours are goals for the next location (``phototaxis: {goal:
{LightDir_next: 0}}``); in an abstraction a behaviour names the sub-map it
runs (``{map: corner, goal: {...}}``, the goal in that sub-map's names).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping, Sequence

from ..errors import BprogError, EvidenceError
from ..program import Program, unknown_name_message
from ..variables import Value
from ..engine.structure import d_separated

ROLE_KEYS = ("perception", "location", "next", "action")
MAP_KEYS = ROLE_KEYS + ("behaviours",)


class MapError(BprogError):
    """A program cannot serve as a Bayesian map, or maps cannot be combined as asked."""


@dataclass(frozen=True)
class Behaviour:
    """A named goal: values of next-location variables; ``map``: the sub-map it runs (abstractions)."""

    name: str
    goal: tuple[tuple[str, Value], ...] = ()
    map: str | None = None

    def to_spec(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.map is not None:
            out["map"] = self.map
        if self.goal:
            out["goal"] = dict(self.goal)
        return out


@dataclass(frozen=True)
class Roles:
    perception: tuple[str, ...]
    location: tuple[str, ...]
    next: tuple[str, ...]
    action: tuple[str, ...]
    behaviours: tuple[Behaviour, ...] = ()

    def of(self, key: str) -> tuple[str, ...]:
        return getattr(self, key)

    @property
    def names(self) -> tuple[str, ...]:
        return self.perception + self.location + self.next + self.action

    def to_spec(self) -> dict[str, Any]:
        out: dict[str, Any] = {key: list(self.of(key)) for key in ROLE_KEYS}
        if self.behaviours:
            out["behaviours"] = {b.name: b.to_spec() for b in self.behaviours}
        return out

    def behaviour(self, name: str) -> Behaviour:
        for b in self.behaviours:
            if b.name == name:
                return b
        valid = ", ".join(b.name for b in self.behaviours) or "(none declared)"
        raise MapError(f"no behaviour named {name!r}; behaviours: {valid}")

    # The three questions, as text.
    def localisation_text(self) -> str:
        return question_text(self.location, self.perception)

    def prediction_text(self) -> str:
        return question_text(self.next, self.action + self.location)

    def behaviour_text(self, goal: Sequence[str] | None = None) -> str:
        return question_text(self.action, self.location + tuple(self.next if goal is None else goal))


def question_text(search: Iterable[str], known: Iterable[str]) -> str:
    search, known = " ".join(search), " ".join(known)
    return f"P({search} | {known})" if known else f"P({search})"


def make_roles(perception: Sequence[str], location: Sequence[str], next: Sequence[str], action: Sequence[str],
               behaviours: Mapping[str, Mapping[str, Any]] | Sequence[Behaviour] = ()) -> Roles:
    """Roles from plain sequences (names are checked against a program by :func:`check_roles`)."""
    parts = {"perception": perception, "location": location, "next": next, "action": action}
    for key, names in parts.items():
        if isinstance(names, str) or not all(isinstance(n, str) for n in names):
            raise MapError(f"map: {key} is a list of variable names, got {names!r}")
    if isinstance(behaviours, Mapping):
        behaviours = tuple(_behaviour(name, raw) for name, raw in behaviours.items())
    elif not all(isinstance(b, Behaviour) for b in behaviours):
        raise MapError(f"map: behaviours is a mapping of names to {{goal: {{NEXT_VARIABLE: VALUE}}}}, got {behaviours!r}")
    return Roles(tuple(perception), tuple(location), tuple(next), tuple(action), tuple(behaviours))


def _behaviour(name: str, raw: Mapping[str, Any]) -> Behaviour:
    if not isinstance(raw, Mapping) or set(raw) - {"goal", "map"}:
        raise MapError(f"map: behaviours: {name}: expected {{goal: {{NEXT_VARIABLE: VALUE, ...}}}} "
                       "(and map: NAME in an abstraction)")
    goal = raw.get("goal") or {}
    if not isinstance(goal, Mapping):
        raise MapError(f"map: behaviours: {name}: goal is a mapping of next-location variables to values")
    place = raw.get("map")
    return Behaviour(str(name), tuple((str(k), v) for k, v in goal.items()), None if place is None else str(place))


def roles_problems(program: Program, roles: Roles) -> list[tuple[str, str]]:
    """Everything wrong with ``roles`` for ``program``, as (map key, message); empty when they are fine."""
    problems = _name_problems(program, roles)
    if problems:
        return problems
    problems = _next_problems(program, roles)
    problems += _question_problems(program, roles)
    problems += _behaviour_problems(program, roles)
    return problems


def _name_problems(program: Program, roles: Roles) -> list[tuple[str, str]]:
    out: list[tuple[str, str]] = []
    owner: dict[str, str] = {}
    for key in ROLE_KEYS:
        names = roles.of(key)
        if not names:
            out.append((key, f"map: {key} is empty; give at least one variable"))
        for name in names:
            if name not in program.variables:
                out.append((key, f"map: {key}: " + unknown_name_message(name, list(program.variables))))
            elif name in owner:
                where = "twice" if owner[name] == key else f"both {owner[name]} and {key}"
                out.append((key, f"map: {name} is {where}; the roles must be disjoint"))
            else:
                owner[name] = key
    return out


def _next_problems(program: Program, roles: Roles) -> list[tuple[str, str]]:
    if len(roles.next) != len(roles.location):
        return [("next", f"map: next has {len(roles.next)} variables but location has {len(roles.location)}; "
                         "next holds the location variables at t + dt, one each, in the same order")]
    out = []
    for now, later in zip(roles.location, roles.next):
        a, b = program.variables[now], program.variables[later]
        if a.values != b.values:
            out.append(("next", f"map: next variable {later} ({b.describe()}) does not have the values of "
                                f"location variable {now} ({a.describe()})"))
    return out


def _question_problems(program: Program, roles: Roles) -> list[tuple[str, str]]:
    terms, out = program.terms, []
    names = lambda vs: " ".join(vs)  # noqa: E731
    if d_separated(terms, roles.location, roles.perception):
        out.append(("perception", f"map: the localisation question {roles.localisation_text()} cannot use the "
                                  f"perception: {names(roles.perception)} and {names(roles.location)} are "
                                  "d-separated (no chain of terms links them), so the answer is the prior "
                                  "whatever is perceived"))
    if d_separated(terms, roles.next, roles.action + roles.location):
        out.append(("next", f"map: the prediction question {roles.prediction_text()} cannot depend on the "
                            f"action or the location: {names(roles.next)} is d-separated from "
                            f"{names(roles.action + roles.location)}"))
    elif d_separated(terms, roles.action, roles.next, roles.location):
        out.append(("action", f"map: the behaviour question {roles.behaviour_text()} cannot depend on the goal: "
                              f"{names(roles.action)} is d-separated from {names(roles.next)} given "
                              f"{names(roles.location)} (no term of the decomposition has the action on its "
                              "Right side on a path to the next location), so every goal gives the same answer"))
    return out


def _behaviour_problems(program: Program, roles: Roles) -> list[tuple[str, str]]:
    out = []
    seen: set[str] = set()
    for b in roles.behaviours:
        where = f"map: behaviours: {b.name}"
        if b.name in seen:
            out.append(("behaviours", f"{where}: named twice"))
        seen.add(b.name)
        if b.map is not None:
            continue  # a sub-map's behaviour: its goal is in the sub-map's names
        for name, value in b.goal:
            if name not in roles.next:
                out.append(("behaviours", f"{where}: goal {name!r} is not a next variable; "
                                          f"next: {', '.join(roles.next)}"))
                continue
            try:
                program.variables[name].index(value)
            except EvidenceError as exc:
                out.append(("behaviours", f"{where}: {exc}"))
    return out


def canonical(program: Program, roles: Roles) -> Roles:
    """Goal values as the domain holds them (``1`` read from YAML as the label '1', say)."""
    fixed = []
    for b in roles.behaviours:
        if b.map is None:
            goal = tuple((n, program.variables[n].values[program.variables[n].index(v)]) for n, v in b.goal)
            b = Behaviour(b.name, goal)
        fixed.append(b)
    return Roles(roles.perception, roles.location, roles.next, roles.action, tuple(fixed))


def with_roles(program: Program, roles: Roles) -> Program:
    """A new program carrying checked map roles (``MapError`` naming what is wrong)."""
    problems = roles_problems(program, roles)
    if problems:
        raise MapError(f"{program.name}: " + problems[0][1])
    roles = canonical(program, roles)
    return program.replace_terms({}, extras={**program.extras, "map": roles.to_spec()})


def behaviour_questions(program: Program) -> dict[str, str]:
    """The named behaviours of a map that can be asked by name: name -> P(A | L [L' = goal]).

    A behaviour is askable when its goal is on this map's next variables: the
    location stays unbound (the answer is a table over it, or give it as
    evidence). A named question of the spec with the same name wins. An
    abstraction's behaviours run a sub-map (``map:``): they are values of its
    action, not questions to it, so they are not listed here.
    """
    if "map" not in program.extras:
        return {}
    roles = roles_of(program)
    return {b.name: goal_question(roles, b) for b in roles.behaviours
            if b.map is None and b.goal and b.name not in program.questions}


def goal_question(roles: Roles, behaviour: Behaviour) -> str:
    """The question a named behaviour asks: P(A | L L'=goal), the next variables without a goal summed out."""
    return question_text(roles.action, roles.location + tuple(f"{n}={v}" for n, v in behaviour.goal))


def named_question(program: Program, text: str) -> str:
    """``text``, or the question it names: a named question of the spec, or a named behaviour of a map.

    A behaviour that runs a sub-map (in an abstraction) is refused with what to ask instead.
    """
    name = text.strip()
    if name in program.questions:
        return program.questions[name]
    if "map" not in program.extras or "(" in name:
        return text
    asked = behaviour_questions(program)
    if name in asked:
        return asked[name]
    roles = roles_of(program)
    for b in roles.behaviours:
        if b.name == name:
            if b.map is not None:
                raise MapError(f"behaviour {name!r} of {program.name!r} runs the sub-map {b.map!r}: it is a value of "
                               f"the action {' '.join(roles.action)}, not a question; ask e.g. "
                               f"{question_text(roles.next, (f'{roles.action[0]}={name}',) + roles.location)}, "
                               f"or ask the sub-map {b.map!r} for {name!r}")
            raise MapError(f"behaviour {name!r} of {program.name!r} has no goal to ask about")
    return text


def roles_of(program: Program) -> Roles:
    """The map roles a program carries (from its ``map:`` section or an operator)."""
    raw = program.extras.get("map")
    if raw is None:
        raise MapError(f"program {program.name!r} has no map roles; give its spec a section "
                       "map: {perception: [...], location: [...], next: [...], action: [...]}")
    return make_roles(raw["perception"], raw["location"], raw["next"], raw["action"], raw.get("behaviours") or {})
