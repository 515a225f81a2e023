"""The Abstraction operator: a map whose locations are sub-maps.

Over maps c1 .. cn, the abstraction has a location variable L with one value
per sub-map (which sub-map describes the current sensorimotor data), its next
value L', an action A whose values are behaviours of the sub-maps, and as
perception the union P of the sub-maps' observed variables (their perception
by default). Its decomposition is

    P(L) P(A) P(P | L) P(L' | A L)

with P(L), P(A) uniform and the sensor term, for L = i, sub-map i's own joint
distribution over its observed variables Pi, uniform over the others:

    P(P | [L = i]) = P_i(Pi) / |P \\ Pi|

so localisation is Bayesian model recognition: P([L = i] | p) is proportional
to P_i(p_i) / |P \\ Pi|. The sensor term is written as one term per block of
variables (maps that observe common variables are in the same block), each a
``question`` form with one case per value of L. The prediction term
P(L' | A L) is declared ``learn``: it is learned by counting, in records
(L, A, L'), which sub-map the robot ends in after running a behaviour
(``transitions=``, or ``bprog.learn`` later). Abstract behaviours are the
inference P(A | [L = i] [L' = j]); running one means running its sub-map's
behaviour (``roles.behaviour(name)`` names the sub-map and the goal).

Limits: P_i(Pi) is tabulated as one joint over Pi, so the sub-maps' observed
variables must have few joint configurations (at most
:data:`bprog.maps.subquestion.MAX_ANSWERS`); observe a few summary variables
of a large map, not its raw sensors.
"""

from __future__ import annotations

import re
from typing import Any, Mapping, Sequence

from ..data import DataLike
from ..learn.builder import build_learn
from ..forms.base import BuildContext, Form, Scope
from ..forms.uniform import Uniform
from ..program import Program
from ..syntax import NAME
from ..variables import Variable
from .parts import Part, parts_of
from .roles import ROLE_KEYS, Behaviour, MapError, Roles, with_roles
from .subquestion import SubQuestionError, cases_form
from .superposition import map_questions

DEFAULT_PREDICTION = {"form": "table", "prior": "laplace"}
_NAME_RE = re.compile(rf"^{NAME}$")


def abstract(maps: Sequence[Any], behaviours: Sequence[str] | Mapping[str, Mapping[str, Any]] | None = None, *,
             name: str | None = None, places: Sequence[str] | None = None, location: str = "Place",
             action: str = "Behaviour", observe: Sequence[str] = ("perception",),
             prediction: Mapping[str, Any] | None = None, transitions: DataLike | None = None,
             rename: Sequence[Mapping[str, str]] | Mapping[str, Mapping[str, str]] | None = None) -> Program:
    """The abstraction over ``maps`` (programs with map roles, or BayesianMaps).

    :param maps: the sub-maps, one per place.
    :param behaviours: the values of the action, as names, or ``{name: {"map": place, "goal": {NEXT:
        value}}}`` (default: every named behaviour of the sub-maps).
    :param name: the abstraction's program name.
    :param places: the values of the location variable, one per map (default: the maps' program names).
    :param location: the name of the location variable (its next value is ``NAME_next``).
    :param action: the name of the action variable (the behaviour run).
    :param observe: which roles of the sub-maps make the abstraction's perception.
    :param prediction: the ``learn`` settings of P(L' | A L).
    :param transitions: records with columns L, A, L' to learn the prediction from now.
    :param rename: per map (a list, or a mapping by map name), its variable names -> names in the result
        (needed when two maps use the same name for different things).
    :returns: the abstraction, a program with map roles.
    :raises bprog.maps.roles.MapError: if no map is given, a name is not a valid variable name or clashes with a sub-map's, or
        a behaviour or place is unknown.
    :raises DataError: if the transitions cannot be learned from.
    """
    parts = parts_of(maps, rename)
    program = abstraction_of(parts, behaviours, name=name, places=places, location=location, action=action,
                             observe=observe, prediction=prediction)
    if transitions is not None:
        from ..learn import learn

        program = learn(program, transitions, terms=[f"{location}_next"])
    return program


def abstraction_of(parts: Sequence[Part], behaviours: Any = None, *, name: str | None = None,
                   places: Sequence[str] | None = None, location: str = "Place", action: str = "Behaviour",
                   observe: Sequence[str] = ("perception",), prediction: Mapping[str, Any] | None = None,
                   ctx: BuildContext | None = None, source: str | None = None) -> Program:
    if not parts:
        raise MapError("abstraction: give at least one map")
    ctx = ctx or BuildContext("<abstraction>")
    places = _places(parts, places)
    observed = _observed(parts, observe)
    union = _union(parts, observed)
    named = _behaviours(parts, places, behaviours)
    for new in (location, action, f"{location}_next"):
        if not _NAME_RE.match(new):
            raise MapError(f"abstraction: {new!r} is not a valid variable name")
        if new in union:
            raise MapError(f"abstraction: {new} is already a variable of the sub-maps; choose another name")
    if location == action:
        raise MapError("abstraction: the location and the action need different names")
    place = Variable(location, tuple(places))
    place_next = place.with_name(f"{location}_next")
    act = Variable(action, tuple(b.name for b in named))
    terms: list[Form] = [Uniform(Scope((place,))), Uniform(Scope((act,)))]
    for block in _blocks(observed):
        left = tuple(union[n] for n in union if n in block)
        cases = {p: (part.case(obs) if set(part.local_names(obs)) <= block else None)
                 for p, part, obs in zip(places, parts, observed)}
        try:
            terms.append(cases_form(Scope(left, (place,)), location, cases))
        except SubQuestionError as exc:
            raise MapError(f"abstraction: {exc}: a sub-map's sensor term is its joint over the variables it "
                           "observes; observe fewer (e.g. observe=['location'])") from None
    params = dict(prediction or DEFAULT_PREDICTION)
    terms.append(build_learn(Scope((place_next,), (act, place)), params, ctx))
    variables = {v.name: v for v in (place, act, *union.values(), place_next)}
    roles = Roles(tuple(union), (location,), (place_next.name,), (action,), tuple(named))
    name = name or "abstraction of " + ", ".join(places)
    program = Program(name, variables, tuple(terms), map_questions(roles), source or f"<abstraction {name}>")
    return with_roles(program, roles)


def _places(parts: Sequence[Part], places: Sequence[str] | None) -> list[str]:
    names = [p.name for p in parts] if places is None else [str(p) for p in places]
    if len(names) != len(parts):
        raise MapError(f"abstraction: give one place per map ({len(parts)}), got {len(names)}")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise MapError(f"abstraction: two maps are called {twice[0]!r}; give places=[...] (one name per map)")
    return names


def _observed(parts: Sequence[Part], observe: Sequence[str]) -> list[tuple[str, ...]]:
    if isinstance(observe, str) or not observe or any(k not in ROLE_KEYS for k in observe):
        raise MapError(f"abstraction: observe lists roles of the sub-maps among {', '.join(ROLE_KEYS)}; "
                       f"got {observe!r}")
    return [tuple(n for k in observe for n in part.roles.of(k)) for part in parts]


def _union(parts: Sequence[Part], observed: Sequence[tuple[str, ...]]) -> dict[str, Variable]:
    union: dict[str, Variable] = {}
    owner: dict[str, str] = {}
    for part, names in zip(parts, observed):
        for var in part.variables(names):
            if var.name in union and union[var.name].values != var.values:
                raise MapError(f"abstraction: {var.name} has values {union[var.name].describe()} in "
                               f"{owner[var.name]!r} but {var.describe()} in {part.name!r}; rename one")
            union.setdefault(var.name, var)
            owner.setdefault(var.name, part.name)
    return union


def _blocks(observed_local: Sequence[tuple[str, ...]]) -> list[set[str]]:
    """Groups of variables linked by a map observing several of them (each map's variables in one block)."""
    blocks: list[set[str]] = []
    for names in observed_local:
        merged = set(names)
        for block in [b for b in blocks if b & merged]:
            merged |= block
            blocks.remove(block)
        blocks.append(merged)
    return blocks


def _behaviours(parts: Sequence[Part], places: Sequence[str], raw: Any) -> list[Behaviour]:
    by_place = dict(zip(places, parts))
    if raw is None:
        found = [(p, b) for p, part in zip(places, parts) for b in part.roles.behaviours if b.map is None]
        if not found:
            raise MapError("abstraction: give the behaviours (the values of the abstract action): the sub-maps "
                           "declare none")
        counts = [b.name for _, b in found]
        return [Behaviour(b.name if counts.count(b.name) == 1 else f"{p}_{b.name}", b.goal, p) for p, b in found]
    if isinstance(raw, Mapping):
        out = []
        for key, spec in raw.items():
            if not isinstance(spec, Mapping) or set(spec) - {"map", "goal"}:
                raise MapError(f"abstraction: behaviour {key!r}: expected {{map: PLACE, goal: {{NEXT: VALUE}}}}")
            place = spec.get("map")
            goal = dict(spec.get("goal") or {})
            if place is not None:
                _check_goal(key, by_place, place, goal)
            out.append(Behaviour(str(key), tuple(goal.items()), None if place is None else str(place)))
    elif isinstance(raw, (list, tuple)) and raw and all(isinstance(b, str) for b in raw):
        out = [Behaviour(b) for b in raw]
    else:
        raise MapError(f"abstraction: behaviours is a list of names or a mapping of names to "
                       f"{{map: PLACE, goal: {{...}}}}, got {raw!r}")
    names = [b.name for b in out]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise MapError(f"abstraction: behaviour {twice[0]!r} is named twice")
    return out


def _check_goal(key: str, by_place: Mapping[str, Part], place: Any, goal: dict) -> None:
    if place not in by_place:
        raise MapError(f"abstraction: behaviour {key!r}: map {place!r} is not a place; places: {', '.join(by_place)}")
    part = by_place[place]
    for var_name, value in goal.items():
        if var_name not in part.roles.next:
            raise MapError(f"abstraction: behaviour {key!r}: {var_name!r} is not a next variable of {part.name!r}; "
                           f"next: {', '.join(part.roles.next)}")
        part.program.variables[var_name].index(value)
        goal[var_name] = part.program.variables[var_name].values[part.program.variables[var_name].index(value)]
