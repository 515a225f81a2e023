"""A behaviour bound to a map, run at every control step: localise, pick the goal, ask, act.

:class:`BehaviourPolicy` binds a :class:`~koala.behaviours.spec.Behaviour` to
a map (it checks that the spec's rules fit the map's questions) and is the
control loop's policy: from the readings it takes the perception, localises
(a draw or the best value of P(L | P), or a Bayes filter's belief), picks the
goal with the spec's rules, asks the behaviour question P(A | L L') and turns
the action into wheel speeds. :meth:`BehaviourPolicy.decide` is one step on
perception values, as a :class:`Decision`.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

import bprog

from koala.behaviours.spec import Behaviour
from koala.control import Action, Readings
from koala.errors import BehaviourError
from koala.motion import DEFAULT_ROT_GAIN, wheel_speeds

MAX_REMEMBERED = 4096  # (location, parameters) whose goal and action evidence a policy keeps


@dataclass(frozen=True, slots=True)  # slots: made at every control step, so made as fast as a frozen class can be
class Decision:
    """One step of a behaviour: the location it took, the goal its rule gave (the goal variables the rule sets)
    and the action it chose."""

    location: Mapping[str, Any]
    goal: Mapping[str, Any]
    action: Any


class BehaviourPolicy:
    """The control-loop policy of a behaviour on a map; ``params`` are the values of the spec's ``params``.

    With ``localise: filter``, the filter predicts with ``filter_map``'s prediction term (learned at the control
    period; default ``program``'s own)."""

    def __init__(self, behaviour: Behaviour, program: bprog.Program, rng: np.random.Generator,
                 params: Mapping[str, Any] | None = None, rot_gain: int = DEFAULT_ROT_GAIN,
                 filter_map: bprog.Program | None = None) -> None:
        self.behaviour = behaviour
        self.rng = rng
        self.params = dict(params or {})  # a goal schedule changes them between steps
        self.rot_gain = rot_gain
        loc = program.parse(behaviour.localisation)
        beh = program.parse(behaviour.question)
        self.location_vars = loc.search
        self.perception = loc.known_names
        self.localisation = program.question(loc.search, loc.known_names)
        self.question = program.question(beh.search, beh.known_names)
        check_binding(behaviour, self.location_vars, beh.search, beh.known_names)
        self.goal_vars = tuple(n for n in beh.known_names if n not in self.location_vars)
        self._program, self._search = program, beh.search
        self._sources = tuple(_reading_of(name, behaviour) for name in self.perception)
        self._groups = _reading_groups(self.perception, self._sources)
        self._log_keys = {**{n: f"est_{n.lower()}" for n in self.location_vars},  # the record's columns
                          **{n: f"goal_{n.lower()}" for n in self.goal_vars}}
        self._filter = _filter_for(behaviour, filter_map or program, self.location_vars) \
            if behaviour.localise == "filter" else None
        self._done: dict[str, Any] | None = None  # the action of the last step, which the filter predicts with
        self._draw_action, self._draw_location = behaviour.choose == "draw", behaviour.localise == "draw"
        self._steps: dict[tuple, tuple[Mapping[str, Any], Mapping[str, Any], bprog.Question, tuple[int, ...]]] = {}
        self.explaining = False  # keep each step's belief and decision (for a recording): see explanation()
        self._explained: dict[str, dict[str, Any]] | None = None

    @property
    def needs_ambient(self) -> bool:
        """Whether the perception includes ambient-light readings (the loop must read ``O``)."""
        return any(kind == "ambient" for kind, _ in self._sources)

    def _question_for(self, goal_vars: tuple[str, ...]) -> bprog.Question:
        """P(A | location, the goal variables a rule sets); the others are free (compiled once each)."""
        if goal_vars == self.goal_vars:
            return self.question
        return self._program.question(self._search, self.location_vars + goal_vars)

    def decide(self, perception: Mapping[str, Any]) -> Decision:
        """One step from perception values: the location, the goal and the action."""
        location, goal, question, index = self._step_from(self._locate(perception))
        action = question.draw_at(index, self.rng) if self._draw_action else question.best_at(index)
        if self._filter is not None:
            self._done = {self.behaviour.action: action}
        if self.explaining and self._explained is not None:
            self._explained["decision"] = {**posterior(question.at(index)), "chosen": _plain(action)}
        return Decision(location, goal, action)

    def explanation(self) -> dict[str, dict[str, Any]] | None:
        """The last step's ``belief`` (the location posterior it localised from: P(L | P), or the filter's) and
        ``decision`` (P(action | location, goal), and the action chosen), when :attr:`explaining`; the
        answers are asked only then, and draw nothing, so a run explained is the run unexplained."""
        return self._explained

    def _step_from(self, located: tuple) -> tuple[Mapping[str, Any], Mapping[str, Any], bprog.Question,
                                                  tuple[int, ...]]:
        """For the location's values: the location and its goal (read-only: they are kept), the behaviour
        question for that goal and its evidence indices (the location and the goal). They depend only on the
        location and the parameters, so each pair is worked out once."""
        names = self.behaviour.params
        key = (*located, *map(self.params.get, names)) if names else located
        found = self._steps.get(key)
        if found is None:
            location = dict(zip(self.location_vars, located))
            goal = self.behaviour.goal(location, self.params)  # raises when no rule matches or a parameter is missing
            question = self._question_for(tuple(goal))
            found = (MappingProxyType(location), MappingProxyType(goal), question,
                     question.index_of(**location, **goal))
            if len(self._steps) < MAX_REMEMBERED:
                self._steps[key] = found
        return found

    def _locate(self, perception: Mapping[str, Any]) -> tuple:
        """The location's values: drawn from P(L | P) or its best value; or, filtered, the best value of the
        belief P(L_t | P_0..t, A_0..t-1) after predicting with the last action and updating with the perception."""
        if self._filter is None:
            where = self.localisation
            index = where.index_array(perception)
            try:
                loc = where.draw_at(index, self.rng) if self._draw_location else where.best_at(index)
            except bprog.EvidenceError:  # an index outside its domain: said again in terms of the values given
                where.index_of(**perception)
                raise
            if self.explaining:
                self._explained = {"belief": posterior(where.at(index))}
        else:
            if self._done is not None:
                self._filter.predict(**self._done)
            belief = self._filter.update(**perception)
            loc = belief.best()
            if self.explaining:
                self._explained = {"belief": posterior(belief)}
        return loc if type(loc) is tuple else (loc,)

    def _perceive(self, readings: Readings) -> dict[str, int]:
        """The perception values (Python ints) from the readings: one gather per kind of reading."""
        perception: dict[str, int] = {}
        for kind, positions, names in self._groups:
            chosen = np.asarray(getattr(readings, kind))[positions]
            perception.update(zip(names, chosen.tolist() if chosen.dtype.kind in "iu" else map(int, chosen)))
        if len(self._groups) > 1:  # in the order of the localisation's Known variables
            perception = {name: perception[name] for name in self.perception}
        return perception

    def __call__(self, readings: Readings, t: float) -> Action:
        decision = self.decide(self._perceive(readings))
        rot = int(decision.action)
        left, right = wheel_speeds(rot, self.behaviour.translation, self.rot_gain)
        keys = self._log_keys
        info = {keys[k]: v for k, v in decision.location.items()}
        info.update({keys[k]: v for k, v in decision.goal.items()})
        info.update({"rot": rot, "trans": self.behaviour.translation})
        return Action(left, right, info)


def posterior(answer: bprog.Distribution) -> dict[str, Any]:
    """An answer as JSON: its variables, their values and the probabilities over them, row-major."""
    return {"variables": [v.name for v in answer.variables],
            "values": [[_plain(x) for x in v.values] for v in answer.variables],
            "probabilities": [float(p) for p in np.asarray(answer.probs).ravel()]}


def _plain(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def _filter_for(behaviour: Behaviour, program: bprog.Program, location: tuple[str, ...]) -> bprog.BayesFilter:
    """A filter over ``program``'s map roles, which must have the localisation's location and the action."""
    try:
        filtered = bprog.BayesFilter(program)
    except bprog.BprogError as exc:
        raise BehaviourError(f"localise: filter needs a map: {exc.message}", behaviour.source) from None
    names = tuple(v.name for v in filtered.location)
    actions = tuple(v.name for v in filtered.action)
    if names != location or actions != (behaviour.action,):
        raise BehaviourError(f"localise: filter: the map's location is {' '.join(names)} and its action "
                             f"{' '.join(actions)}; the behaviour localises {' '.join(location)} and acts on "
                             f"{behaviour.action}", behaviour.source)
    return filtered


def _reading_groups(names: tuple[str, ...], sources: tuple[tuple[str, int], ...]
                    ) -> tuple[tuple[str, np.ndarray, tuple[str, ...]], ...]:
    """(kind of reading, its sensor indices, the perception names they feed) for each kind, in first-use order."""
    kinds = tuple(dict.fromkeys(kind for kind, _ in sources))
    return tuple((kind, np.array([i for k, i in sources if k == kind], dtype=np.intp),
                  tuple(n for n, (k, _) in zip(names, sources) if k == kind)) for kind in kinds)


def _reading_of(name: str, behaviour: Behaviour) -> tuple[str, int]:
    """Which reading feeds a perception variable: ``Px3`` -> (proximity, 3), ``Amb12`` -> (ambient, 12)."""
    for prefix, kind in behaviour.sensors:
        rest = name[len(prefix):]
        if name.startswith(prefix) and rest.isdigit() and int(rest) < 16:
            return kind, int(rest)
    shown = ", ".join(f"{p}0..{p}15 ({k})" for p, k in behaviour.sensors)
    raise BehaviourError(f"perception variable {name} is not a Koala reading; valid: {shown}", behaviour.source)


def check_binding(behaviour: Behaviour, location: tuple[str, ...], search: tuple[str, ...],
                  known: tuple[str, ...]) -> None:
    """The rules must test location variables and set exactly the behaviour question's goal variables."""
    goal_vars = {n for n in known if n not in location}
    where = behaviour.source
    if search != (behaviour.action,):
        raise BehaviourError(f"the behaviour question must search the action {behaviour.action}, "
                             f"not {' '.join(search)}", where)
    for rule in behaviour.rules:
        for cond in rule.when:
            if cond.variable not in location:
                raise BehaviourError(f"goal: 'when' tests {cond.variable}, not a location variable; valid: "
                                     f"{', '.join(location)}", where, rule.line)
        set_vars = {name for name, _, _ in rule.set}
        if set_vars != goal_vars or all(kind == "free" for _, kind, _ in rule.set):
            raise BehaviourError(f"goal: 'set' must give exactly {', '.join(sorted(goal_vars))} (a value, or "
                                 f"free), not all free; got {', '.join(sorted(set_vars)) or 'nothing'}", where,
                                 rule.line)
        for name, kind, arg in rule.set:
            if kind == "same" and arg not in location:
                raise BehaviourError(f"goal: {{same: {arg}}} is not a location variable; valid: "
                                     f"{', '.join(location)}", where, rule.line)
