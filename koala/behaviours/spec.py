"""Behaviour specs read and checked: a goal rule over a Bayesian map's behaviour question, as a frozen ``Behaviour``.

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

import bprog
from bprog import LMap, SpecError, load_yaml
from bprog.shipped import Shipped

from koala.errors import BehaviourError

KEYS = ("behaviour", "description", "map", "localisation", "question", "translation", "choose", "localise",
        "action", "params", "goal", "arena", "sensors")
READINGS = ("proximity", "ambient")
DEFAULT_SENSORS = (("Px", "proximity"), ("Amb", "ambient"))
CHOICES = ("draw", "best")  # how the action is chosen (``choose``)
LOCALISE = ("draw", "best", "filter")  # how the location is taken (``localise``): from P(L | P) now, or a filter
# The maps and behaviours koala ships, always allowed: package data in a wheel (koala/_specs/), the repository's
# specs/koala/ in a checkout (bprog.shipped).
SHIPPED_SPECS = Shipped("koala", "_specs", "specs/koala").folder()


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
    """A loaded behaviour spec (immutable); :class:`koala.behaviours.policy.BehaviourPolicy` binds it to a map."""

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
        """The map the spec names, as it is written (unlearned), through the spec's file policy."""
        return bprog.load(self.map_path, allow_paths=self.allow_paths)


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


def _line(container: Any, key: Any) -> int:
    """The line of ``container[key]``: each mapping and list bprog's YAML reader makes knows the lines of its
    items (``LMap.line_of``)."""
    return int(container.line_of(key))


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
