"""The Superposition operator: one map out of maps that share their action.

For maps c1 .. cn with perception Pk, location Lk, next location Lk' and a
common action A, the superposition has location L = L1 ... Ln and the
decomposition

    P(L1) ... P(Ln) P(A) P(P1 | L1) ... P(Pn | Ln) P(L1' | A L1) ... P(Ln' | A Ln)

where every term except P(A) (uniform) is a question to its sub-map (the
location prior P(L1 ... Ln) is the product of the sub-maps' priors). A term
P(Pk | Lk) or P(Lk' | A Lk) is split into one term per group of variables the
sub-map makes independent given the Right side (d-separation), so that a map
with sixteen sensors gives sixteen small terms, not one huge one; the product
is the same. Localisation fuses the perceptions, and behaviours take joint
goals: P(A | L [L1' ... Ln' = goal]) is proportional to P(L1' | A L1) ... P(Ln' | A Ln).

With ``joint_prediction`` the separate prediction terms are replaced by one
term P(L1' ... Ln' | A L1 ... Ln), declared ``learn`` (to be learned from data
recorded with the superposed map, when the maps are not independent given A).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from ..learn.builder import build_learn
from ..forms.base import BuildContext, Form, Scope
from ..forms.uniform import Uniform
from ..program import Program
from ..engine.structure import independent_groups
from .parts import Part, parts_of
from .roles import Behaviour, MapError, Roles, make_roles, with_roles
from .subquestion import question_form

DEFAULT_JOINT = {"form": "table", "prior": "laplace"}


def superpose(*maps: Any, name: str | None = None,
              rename: Sequence[Mapping[str, str]] | Mapping[str, Mapping[str, str]] | None = None,
              joint_prediction: bool | Mapping[str, Any] | None = None,
              behaviours: Mapping[str, Mapping[str, Any]] | None = None) -> Program:
    """The superposition of two or more maps (programs with map roles, or BayesianMaps) sharing their action.

    :param maps: the maps (two or more).
    :param name: the superposition's program name.
    :param rename: per map (a list, or a mapping by map name), its variable names -> names in the result
        (needed when two maps use the same name for different things).
    :param joint_prediction: True or the ``learn`` settings (e.g. ``{"form": "table", "data": "log.csv"}``) of
        one joint prediction term instead of the maps' own.
    :param behaviours: named joint goals, ``{"name": {"goal": {NEXT: value}}}``.
    :returns: the superposition, a program with map roles whose terms are questions to the maps.
    :raises bprog.maps.roles.MapError: if fewer than two maps are given, they do not share their action, or a variable means
        different things in two maps without a rename.
    """
    return superposition_of(parts_of(maps, rename), name, joint_prediction, behaviours)


def superposition_of(parts: Sequence[Part], name: str | None = None,
                     joint_prediction: bool | Mapping[str, Any] | None = None,
                     behaviours: Mapping[str, Mapping[str, Any]] | None = None,
                     ctx: BuildContext | None = None, source: str | None = None) -> Program:
    if len(parts) < 2:
        raise MapError(f"superposition: give at least two maps, got {len(parts)}")
    ctx = ctx or BuildContext("<superposition>")
    if not (joint_prediction is None or isinstance(joint_prediction, (bool, Mapping))):
        raise MapError(f"superposition: joint_prediction is True or the learn settings of the joint term, "
                       f"got {joint_prediction!r}")
    action = _shared_action(parts)
    _check_clashes(parts, action)
    a_vars = parts[0].variables(parts[0].roles.action)
    ordered = [v for p in parts for v in p.variables(p.roles.location)] + list(a_vars)
    ordered += [v for key in ("perception", "next") for p in parts for v in p.variables(p.roles.of(key))]
    variables = {v.name: v for v in ordered}
    terms: list[Form] = [_term(p, p.roles.location, ()) for p in parts]
    terms.append(Uniform(Scope(a_vars)))
    for part in parts:
        terms += _split_terms(part, part.roles.perception, part.roles.location)
    if joint_prediction:
        terms.append(_joint_prediction(parts, a_vars, joint_prediction, ctx))
    else:
        for part in parts:
            terms += _split_terms(part, part.roles.next, part.roles.action + part.roles.location)
    joined = {key: [n for p in parts for n in p.local_names(p.roles.of(key))] for key in ("perception", "location", "next")}
    own = make_roles((), (), (), (), behaviours or {}).behaviours
    roles = make_roles(joined["perception"], joined["location"], joined["next"], [v.name for v in a_vars],
                       inherited_behaviours(parts, own) + own)
    name = name or "+".join(p.name for p in parts)
    program = Program(name, variables, tuple(terms), map_questions(roles), source or f"<superposition {name}>")
    return with_roles(program, roles)


def inherited_behaviours(parts: Sequence[Part], own: Sequence[Behaviour] = ()) -> tuple[Behaviour, ...]:
    """The sub-maps' named behaviours, kept by the superposition with their goals in its names.

    A goal on one sub-map's next variables is still a goal of the superposition
    (the other sub-maps' next variables are summed out, so it asks what that
    sub-map alone asks). Behaviours that run a sub-map of their own (an
    abstraction's) are not kept: their goal is in names the superposition does
    not have. A behaviour the superposition declares wins over an inherited one
    of the same name; two sub-maps' behaviours of the same name are kept as
    ``MAP_NAME`` (``obstacle_flee``), or ``NAME_K`` (the K-th map) if the maps have one name.
    """
    found = [(i, part, b) for i, part in enumerate(parts) for b in part.roles.behaviours if b.map is None and b.goal]
    names = [b.name for _, _, b in found]
    maps = [part.name for part in parts]
    declared = {b.name for b in own}
    kept = []
    for i, part, b in found:
        name = b.name if names.count(b.name) == 1 else \
            f"{part.name}_{b.name}" if maps.count(part.name) == 1 else f"{b.name}_{i + 1}"  # two maps of one name
        if name not in declared:
            kept.append(Behaviour(name, tuple((part.local(n), v) for n, v in b.goal)))
    return tuple(kept)


def map_questions(roles: Roles) -> dict[str, str]:
    """The three questions of a map, named."""
    return {"localisation": roles.localisation_text(), "prediction": roles.prediction_text(),
            "behaviour": roles.behaviour_text()}


def _term(part: Part, left: Sequence[str], right: Sequence[str]) -> Form:
    program, ask, rename, spec = part.case(left, right)
    return question_form(Scope(part.variables(left), part.variables(right)), program, ask, rename, spec)


def _split_terms(part: Part, left: Sequence[str], right: Sequence[str]) -> list[Form]:
    """P(left | right) of the sub-map as one term per group of ``left`` independent given ``right``."""
    return [_term(part, group, right) for group in independent_groups(part.program.terms, left, right)]


def _joint_prediction(parts: Sequence[Part], a_vars, settings: bool | Mapping[str, Any], ctx: BuildContext) -> Form:
    left = sum((p.variables(p.roles.next) for p in parts), ())
    right = a_vars + sum((p.variables(p.roles.location) for p in parts), ())
    params = dict(DEFAULT_JOINT) if isinstance(settings, bool) else dict(settings)  # True: the defaults
    return build_learn(Scope(left, right), params, ctx)


def _shared_action(parts: Sequence[Part]) -> tuple[str, ...]:
    first = parts[0]
    names = first.local_names(first.roles.action)
    for part in parts[1:]:
        other = part.local_names(part.roles.action)
        if set(other) != set(names):
            raise MapError(f"superposition: the maps must share their action; {first.name!r} has "
                           f"{', '.join(names)} and {part.name!r} has {', '.join(other)} (rename one)")
        for var in part.variables(part.roles.action):
            mine = first.variable(first.roles.action[names.index(var.name)])
            if mine.values != var.values:
                raise MapError(f"superposition: the action {var.name} must have the same values in every map; "
                               f"{first.name!r}: {mine.describe()}, {part.name!r}: {var.describe()}")
    return names


def _check_clashes(parts: Sequence[Part], action: tuple[str, ...]) -> None:
    owner: dict[str, str] = {}
    for index, part in enumerate(parts):
        for name in part.roles.perception + part.roles.location + part.roles.next:
            local = part.local(name)
            if local in action:
                raise MapError(f"superposition: {local} is the shared action but also a variable of "
                               f"{part.name!r}; rename it")
            if local in owner:
                raise MapError(f"superposition: {owner[local]!r} and {part.name!r} both have a variable {local}; "
                               f"rename one (rename={{{part.name!r}: {{{name!r}: 'NEW_NAME'}}}}; in a compose "
                               f"spec: {{spec: FILE, rename: {{{name}: NEW_NAME}}}}; in the REPL: superpose "
                               f"... as C rename {part.name}.{name}=NEW_NAME)")
            owner[local] = part.name
