"""Behaviours as specs: a goal rule over a Bayesian map's behaviour question.

A behaviour file names the map, its localisation and behaviour questions, the
translation speed, how the action is chosen (``draw``, as the paper does, or
``best``) and the rule that picks the goal location from the current one::

    behaviour: obstacle_avoidance
    map: ../proximity_map.yaml
    localisation: localisation          # P(Dir Prox | Px0 ... Px15)
    question: behaviour                 # P(Rot | Dir Prox Dir_next Prox_next)
    translation: 20
    choose: draw
    goal:                               # first matching rule wins
      - when: {Dir: {range: [-5, 0]}}
        set: {Dir_next: -5, Prox_next: 0}
      - when: {Dir: {range: [1, 6]}}
        set: {Dir_next: 6, Prox_next: 0}

``localise`` says where the location comes from at each step: ``draw`` (the
default, as the paper does) or ``best`` from the localisation question
P(L | P) on the current readings, or ``filter``: the best value of a
``bprog.BayesFilter``'s belief P(L_t | P_0..t, A_0..t-1), which predicts
with the action applied at the last step (through the prediction term of
the map given as ``filter_map``, learned at the control period) and updates
with the readings.

The rules are data: ``when`` tests current location values (a value,
``{range: [lo, hi]}`` inclusive, or ``{in: [...]}``; no ``when`` matches
always); ``set`` gives each goal variable a number, ``{same: Var}`` (the
current value of a location variable), ``{param: name}`` (a value supplied
when the behaviour runs, declared under ``params``) or ``free`` (no goal for
that variable: it is summed out, so a rule can aim at part of the next
location, e.g. only the light's direction in a superposed map).

Files are read through bprog's file policy (docs/security.md): the ``map:``
must be in the behaviour's folder or below, in koala's own specs folder
(:data:`SHIPPED_SPECS`: the shipped behaviours name ``../proximity_map.yaml``),
or in a folder given in ``allow_paths``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

import bprog
from bprog import LMap, SpecError, load_yaml
from bprog.shipped import Shipped

from koala.control import Action, Readings
from koala.errors import BehaviourError
from koala.motion import DEFAULT_ROT_GAIN, wheel_speeds

KEYS = ("behaviour", "description", "map", "localisation", "question", "translation", "choose", "localise",
        "action", "params", "goal", "arena", "sensors")
READINGS = ("proximity", "ambient")
DEFAULT_SENSORS = (("Px", "proximity"), ("Amb", "ambient"))
CHOICES = ("draw", "best")  # how the action is chosen (``choose``)
LOCALISE = ("draw", "best", "filter")  # how the location is taken (``localise``): from P(L | P) now, or a filter
# The maps and behaviours koala ships, always allowed: package data in a wheel (koala/_specs/), the repository's
# specs/koala/ in a checkout (bprog.shipped).
SHIPPED_SPECS = Shipped("koala", "_specs", "specs/koala").folder()
MAX_REMEMBERED = 4096  # (location, parameters) whose goal and action evidence a policy keeps


@dataclass(frozen=True)
class Condition:
    variable: str
    values: frozenset

    def holds(self, location: Mapping[str, Any]) -> bool:
        return location[self.variable] in self.values


@dataclass(frozen=True)
class Rule:
    when: tuple[Condition, ...]
    set: tuple[tuple[str, str, Any], ...]  # (goal variable, "value" | "same" | "param", argument)
    line: int

    def matches(self, location: Mapping[str, Any]) -> bool:
        return all(c.holds(location) for c in self.when)

    def goal(self, location: Mapping[str, Any], params: Mapping[str, Any]) -> dict[str, Any]:
        out = {}
        for name, kind, arg in self.set:
            if kind != "free":
                out[name] = arg if kind == "value" else location[arg] if kind == "same" else params[arg]
        return out


@dataclass(frozen=True)
class Behaviour:
    """A loaded behaviour spec (immutable); bind it to a map with :meth:`policy`."""

    name: str
    description: str
    map_path: Path
    localisation: str
    question: str
    translation: int
    choose: str
    localise: str
    action: str
    params: tuple[str, ...]
    rules: tuple[Rule, ...]
    arena: str
    source: str
    sensors: tuple[tuple[str, str], ...] = DEFAULT_SENSORS  # perception name prefix -> reading kind
    allow_paths: tuple[Path, ...] = (SHIPPED_SPECS,)  # the folders the map may name files in, besides its own

    def goal(self, location: Mapping[str, Any], params: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The goal location for the current one: the first rule that matches."""
        params = params or {}
        missing = [p for p in self.params if p not in params]
        if missing:
            raise BehaviourError(f"behaviour {self.name} needs the parameter(s) {', '.join(missing)}", self.source)
        for rule in self.rules:
            if rule.matches(location):
                return rule.goal(location, params)
        shown = " ".join(f"{k}={v}" for k, v in location.items())
        raise BehaviourError(f"no goal rule of {self.name} matches {shown}", self.source)

    def load_map(self) -> bprog.Program:
        return bprog.load(self.map_path, allow_paths=self.allow_paths)

    def policy(self, program: bprog.Program, rng: np.random.Generator, params: Mapping[str, Any] | None = None,
               rot_gain: int = DEFAULT_ROT_GAIN, filter_map: bprog.Program | None = None) -> "BehaviourPolicy":
        """The control-loop policy on ``program``; with ``localise: filter``, the filter predicts with
        ``filter_map``'s prediction term (learned at the control period; default ``program``'s own)."""
        return BehaviourPolicy(self, program, rng, dict(params or {}), rot_gain, filter_map)


class BehaviourPolicy:
    """The control-loop policy of a behaviour: localise, pick the goal, ask, act."""

    def __init__(self, behaviour: Behaviour, program: bprog.Program, rng: np.random.Generator,
                 params: dict[str, Any], rot_gain: int = DEFAULT_ROT_GAIN,
                 filter_map: bprog.Program | None = None) -> None:
        self.behaviour = behaviour
        self.rng = rng
        self.params = params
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
        self._evidence = _PerceptionIndices(self.localisation)
        self._steps: dict[tuple, tuple[dict[str, Any], bprog.Question, tuple[int, ...]]] = {}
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

    def decide(self, perception: Mapping[str, Any]) -> dict[str, Any]:
        """One decision from perception values: location, goal and action (a dict of values)."""
        location = self._locate(perception)
        goal, question, index = self._step_from(location)
        action = question.draw_at(index, self.rng) if self.behaviour.choose == "draw" else question.best_at(index)
        self._done = {self.behaviour.action: action}
        if self.explaining:
            self._explained["decision"] = {**posterior(question.at(index)), "chosen": _plain(action)}
        return {"location": location, "goal": dict(goal), "action": action}

    def explanation(self) -> dict[str, dict[str, Any]] | None:
        """The last step's ``belief`` (the location posterior it localised from: P(L | P), or the filter's) and
        ``decision`` (P(action | location, goal), and the action chosen), when :attr:`explaining`; the
        answers are asked only then, and draw nothing, so a run explained is the run unexplained."""
        return self._explained

    def _step_from(self, location: dict[str, Any]) -> tuple[dict[str, Any], bprog.Question, tuple[int, ...]]:
        """The goal for ``location``, the behaviour question for it and its evidence indices (the location and
        the goal). They depend only on the location and the parameters, so each pair is worked out once."""
        key = (*location.values(), *[self.params.get(p) for p in self.behaviour.params])
        found = self._steps.get(key)
        if found is None:
            goal = self.behaviour.goal(location, self.params)  # raises when no rule matches or a parameter is missing
            question = self._question_for(tuple(goal))
            found = goal, question, question.index_of(**location, **goal)
            if len(self._steps) < MAX_REMEMBERED:
                self._steps[key] = found
        return found

    def _locate(self, perception: Mapping[str, Any]) -> dict[str, Any]:
        """The location: drawn from P(L | P) or its best value; or, filtered, the best value of the belief
        P(L_t | P_0..t, A_0..t-1) after predicting with the last action and updating with the perception."""
        if self._filter is None:
            where = self.localisation
            index = self._evidence.indices(perception)
            try:
                loc = where.draw_at(index, self.rng) if self.behaviour.localise == "draw" else where.best_at(index)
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
        return dict(zip(self.location_vars, loc if isinstance(loc, tuple) else (loc,)))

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
        rot = int(decision["action"])
        left, right = wheel_speeds(rot, self.behaviour.translation, self.rot_gain)
        keys = self._log_keys
        info = {keys[k]: v for k, v in decision["location"].items()}
        info.update({keys[k]: v for k, v in decision["goal"].items()})
        info.update({"rot": rot, "trans": self.behaviour.translation})
        return Action(left, right, info)


def posterior(answer: bprog.Distribution) -> dict[str, Any]:
    """An answer as JSON: its variables, their values and the probabilities over them, row-major."""
    return {"variables": [v.name for v in answer.variables],
            "values": [[_plain(x) for x in v.values] for v in answer.variables],
            "probabilities": [float(p) for p in np.asarray(answer.probs).ravel()]}


def _plain(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


class _PerceptionIndices:
    """Perception values to a question's evidence indices: when every Known variable is a range of integers (the
    Koala's readings: 0..1023) and every value a Python int, one array of value - lowest value, which the
    question's ``draw_at`` / ``best_at`` check; otherwise :meth:`bprog.Question.index_of`, which checks and says
    what is wrong."""

    def __init__(self, question: bprog.Question) -> None:
        self.question = question
        self.names = tuple(v.name for v in question.known)
        ranges = [_integer_range(v) for v in question.known]
        self.integers = None not in ranges
        low = np.array([r[0] if r else 0 for r in ranges], dtype=np.intp)
        self.low = low if low.any() else None  # None: every range starts at 0, the values are the indices

    def indices(self, perception: Mapping[str, Any]) -> np.ndarray | tuple[int, ...]:
        names = self.names
        if self.integers and len(perception) == len(names):
            values = list(map(perception.get, names))
            if set(map(type, values)) == {int}:  # not a float, a label, True (not 1 here, as in bprog) or missing
                try:
                    index = np.fromiter(values, np.intp, len(values))
                except OverflowError:  # an integer too large for an index is in no domain
                    return self.question.index_of(**perception)
                return index if self.low is None else index - self.low
        return self.question.index_of(**perception)


def _integer_range(var: bprog.Variable) -> tuple[int, int] | None:
    """(lowest value, number of values) when ``var``'s values are consecutive integers, else None."""
    values = var.values
    if all(type(v) is int for v in values) and values == tuple(range(values[0], values[0] + len(values))):
        return values[0], len(values)
    return None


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


def load_behaviour(path: str | Path, allow_paths: tuple[str | Path, ...] = ()) -> Behaviour:
    """Read and validate a behaviour spec; every fault in it is a located :class:`BehaviourError`.

    Its ``map:`` may name a file in its folder, in :data:`SHIPPED_SPECS` or in ``allow_paths``.
    """
    try:
        doc, path, files, allowed = _document(path, allow_paths)
    except SpecError as exc:  # the file cannot be read, or is not YAML (bprog's reader says where)
        raise BehaviourError(exc.message, exc.source or str(path), exc.line) from None
    return _read(doc, str(path), path.parent, files, allowed)


def _document(path: str | Path, allow_paths: tuple[str | Path, ...]) -> tuple[Any, Path, bprog.FilePolicy,
                                                                             tuple[Path, ...]]:
    """The behaviour file's YAML nodes (with their lines), read as bprog reads a spec: through its file policy."""
    path = Path(path)
    allowed = (SHIPPED_SPECS, *map(Path, allow_paths))
    files = bprog.FilePolicy.make(allowed).rooted(path.parent)
    text = files.read_text(path, "spec_bytes", "behaviour")
    doc = load_yaml(text, str(path))
    return doc, path, files, allowed


def _read(doc: Any, source: str, directory: Path, files: bprog.FilePolicy,
          allowed: tuple[Path, ...]) -> Behaviour:
    def fail(message: str, key: Any = None, container: Any = None) -> BehaviourError:
        container = doc if container is None else container
        line = container.line_of(key) if key is not None and hasattr(container, "line_of") else getattr(container, "line", None)
        return BehaviourError(message, source, line)

    if not isinstance(doc, LMap):
        raise BehaviourError("a behaviour is a mapping with keys: " + ", ".join(KEYS), source, 1)
    for key in doc:
        if key not in KEYS:
            raise fail(f"unknown key {key!r}; valid: {', '.join(KEYS)}", key)
    for key in ("behaviour", "map", "question", "goal"):
        if key not in doc:
            raise BehaviourError(f"missing key {key!r}", source, doc.line)
    translation = doc.get("translation", 0)
    if isinstance(translation, bool) or not isinstance(translation, int):
        raise fail("translation must be an integer number of speed units", "translation")
    for key, valid in (("choose", CHOICES), ("localise", LOCALISE)):
        if doc.get(key, "draw") not in valid:
            raise fail(f"{key} must be one of: {', '.join(valid)}", key)
    params = doc.get("params", [])
    if not isinstance(params, list) or not all(isinstance(p, str) for p in params):
        raise fail("params must be a list of names", "params")
    rules = doc["goal"]
    if not isinstance(rules, list) or not rules:
        raise fail("goal must be a list of rules, each {when: ..., set: ...}", "goal")
    parsed = tuple(_rule(rule, _line(rules, i), params, source) for i, rule in enumerate(rules))
    map_path = files.reference(str(doc["map"]), directory, source, doc.line_of("map"), "map")
    return Behaviour(
        name=str(doc["behaviour"]), description=str(doc.get("description", "")),
        map_path=Path(os.path.realpath(map_path)), localisation=str(doc.get("localisation", "localisation")),
        question=str(doc["question"]), translation=translation, choose=doc.get("choose", "draw"),
        localise=doc.get("localise", "draw"), action=str(doc.get("action", "Rot")), params=tuple(params),
        rules=parsed, arena=str(doc.get("arena", "box_room")), source=source,
        sensors=_sensors(doc, fail), allow_paths=allowed,
    )


def _sensors(doc: Any, fail) -> tuple[tuple[str, str], ...]:
    raw = doc.get("sensors")
    if raw is None:
        return DEFAULT_SENSORS
    if not isinstance(raw, dict) or not all(v in READINGS for v in raw.values()):
        raise fail(f"sensors maps a perception name prefix to one of: {', '.join(READINGS)}", "sensors")
    return tuple((str(k), str(v)) for k, v in raw.items())


def _line(container: Any, key: Any) -> int:
    """The line of ``container[key]``: each mapping and list bprog's YAML reader makes knows the lines of its
    items (``LMap.line_of``)."""
    return int(container.line_of(key))


def _rule(raw: Any, line: int, params: list[str], source: str) -> Rule:
    if not isinstance(raw, dict) or "set" not in raw or set(raw) - {"when", "set"}:
        raise BehaviourError("a goal rule is {when: {...}, set: {...}} (when may be left out)", source, line)
    when = raw.get("when") or {}
    if not isinstance(when, dict):
        raise BehaviourError("when: expected a mapping of location variables to values", source, line)
    conditions = tuple(Condition(str(k), _values(v, source, _line(when, k))) for k, v in when.items())
    setting = raw["set"]
    if not isinstance(setting, dict) or not setting:
        raise BehaviourError("set: expected a mapping of goal variables to values", source, line)
    out: list[tuple[str, str, Any]] = []  # (goal variable, kind, argument), as Rule.set holds them
    for name, value in setting.items():
        at = _line(setting, name)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            out.append((str(name), "value", value))
        elif value == "free":
            out.append((str(name), "free", None))
        elif isinstance(value, dict) and len(value) == 1 and next(iter(value)) in ("same", "param"):
            kind, arg = next(iter(value.items()))
            if kind == "param" and arg not in params:
                raise BehaviourError(f"set: parameter {arg!r} is not declared under params", source, at)
            out.append((str(name), kind, arg))
        else:
            raise BehaviourError(f"set: {name}: expected a number, {{same: Var}}, {{param: name}} or free, "
                                 f"got {value!r}", source, at)
    return Rule(conditions, tuple(out), line)


def _values(raw: Any, source: str, line: int) -> frozenset:
    if isinstance(raw, dict) and set(raw) == {"range"}:
        lo_hi = raw["range"]
        if not (isinstance(lo_hi, list) and len(lo_hi) == 2 and all(isinstance(x, int) for x in lo_hi)):
            raise BehaviourError("when: range is [low, high] with two integers", source, line)
        return frozenset(range(lo_hi[0], lo_hi[1] + 1))
    if isinstance(raw, dict) and set(raw) == {"in"} and isinstance(raw["in"], list):
        return frozenset(raw["in"])
    if isinstance(raw, (int, float, str)) and not isinstance(raw, bool):
        return frozenset([raw])
    raise BehaviourError(f"when: expected a value, {{range: [lo, hi]}} or {{in: [...]}}, got {raw!r}", source, line)
