"""The messages of a koala recording as JSON, with their JSON schemas: Foxglove's where it has one.

A recording (:mod:`koala.mcap_log`) has one channel per kind of message. Foxglove draws
``foxglove.PoseInFrame`` (the robot's pose in the ``arena`` frame) and ``foxglove.SceneUpdate`` (the
arena's walls, ball and lamps) by their schema names; the others are koala's own, plotted by field
(``/koala/proximity.readings[3]``). Every builder here is a pure function of plain values, so a recording
written during a run and one converted from its CSV log hold the same bytes.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from koala.sim.arena import Arena

FRAME = "arena"  # the world frame every pose and shape is given in
PROXIMITY, LIGHT, MOTORS, POSE, ARENA = "/koala/proximity", "/koala/light", "/koala/motors", "/koala/pose", "/koala/arena"
BELIEF, DECISION, STEP = "/koala/belief", "/koala/decision", "/koala/step"
ENTITIES = ("walls", "ball", "lamps")  # the arena's scene entities, by id

_INT = {"type": "integer"}
_NUMBER = {"type": "number"}
_READINGS = {"type": "array", "items": {"type": "integer", "minimum": 0, "maximum": 1023}, "minItems": 16,
             "maxItems": 16}
_TIME = {"type": "object", "title": "time", "properties": {"sec": {"type": "integer", "minimum": 0},
                                                              "nsec": {"type": "integer", "minimum": 0,
                                                                       "maximum": 999_999_999}}}
_VECTOR = {"type": "object", "properties": {k: _NUMBER for k in "xyz"}}
_QUATERNION = {"type": "object", "properties": {k: _NUMBER for k in "xyzw"}}
_POSE = {"type": "object", "title": "foxglove.Pose", "properties": {"position": _VECTOR, "orientation": _QUATERNION}}
_COLOR = {"type": "object", "title": "foxglove.Color", "properties": {k: _NUMBER for k in "rgba"}}
_SHAPE = {"type": "object", "properties": {"pose": _POSE, "size": _VECTOR, "color": _COLOR}}
_LINE = {"type": "object", "title": "foxglove.LinePrimitive", "properties": {
    "type": {"type": "integer", "description": "0 LINE_STRIP, 1 LINE_LOOP, 2 LINE_LIST"}, "pose": _POSE,
    "thickness": _NUMBER, "scale_invariant": {"type": "boolean"}, "points": {"type": "array", "items": _VECTOR},
    "color": _COLOR, "colors": {"type": "array", "items": _COLOR}, "indices": {"type": "array", "items": _INT}}}
_LIST = {"type": "array"}
_ENTITY = {"type": "object", "title": "foxglove.SceneEntity", "properties": {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"},
    "lifetime": {**_TIME, "title": "duration"}, "frame_locked": {"type": "boolean"}, "metadata": _LIST,
    "arrows": _LIST, "cubes": {"type": "array", "items": _SHAPE}, "spheres": {"type": "array", "items": _SHAPE},
    "cylinders": _LIST, "lines": {"type": "array", "items": _LINE}, "triangles": _LIST, "texts": _LIST,
    "models": _LIST}}
_POSTERIOR = {"variables": {"type": "array", "items": {"type": "string"}},
              "values": {"type": "array", "items": {"type": "array"}},
              "probabilities": {"type": "array", "items": _NUMBER,
                                "description": "over the variables' values, row-major (the last varies fastest)"}}

SCHEMAS: dict[str, tuple[str, dict[str, Any]]] = {  # topic -> (schema name, JSON schema)
    PROXIMITY: ("koala.Proximity", {"type": "object", "properties": {"readings": _READINGS},
                                    "required": ["readings"],
                                    "description": "the 16 IR proximity readings of one control step"}),
    LIGHT: ("koala.Light", {"type": "object", "properties": {"readings": _READINGS}, "required": ["readings"],
                            "description": "the 16 ambient-light readings of one control step"}),
    MOTORS: ("koala.Motors", {"type": "object", "properties": {"left": _INT, "right": _INT},
                              "required": ["left", "right"], "description": "the wheel speeds sent (speed units)"}),
    POSE: ("foxglove.PoseInFrame", {"type": "object", "title": "foxglove.PoseInFrame", "properties": {
        "timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE},
        "required": ["timestamp", "frame_id", "pose"]}),
    ARENA: ("foxglove.SceneUpdate", {"type": "object", "title": "foxglove.SceneUpdate", "properties": {
        "deletions": _LIST, "entities": {"type": "array", "items": _ENTITY}}, "required": ["deletions", "entities"]}),
    BELIEF: ("koala.Belief", {"type": "object", "properties": _POSTERIOR, "required": list(_POSTERIOR),
                              "description": "the location posterior the behaviour acted on"}),
    DECISION: ("koala.Decision", {"type": "object", "properties": {
        **_POSTERIOR, "chosen": {"description": "the action value taken"}},
        "required": [*_POSTERIOR, "chosen"], "description": "P(action | location, goal) and the action taken"}),
    STEP: ("koala.Step", {"type": "object", "additionalProperties": {"type": ["number", "string"]},
                          "description": "the log row's other columns (time, ground truth, estimates, goals)"}),
}


def stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose(x: float, y: float, heading: float) -> dict[str, Any]:
    return {"position": {"x": x, "y": y, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(heading / 2), "w": math.cos(heading / 2)}}


def pose_in_frame(x: float, y: float, heading: float, ns: int) -> dict[str, Any]:
    """The robot's pose (heading counter-clockwise from +x, a rotation about z) at log time ``ns``."""
    return {"timestamp": stamp(ns), "frame_id": FRAME, "pose": _pose(x, y, heading)}


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def _sphere(center: Sequence[float], diameter: float, color: dict[str, float]) -> dict[str, Any]:
    return {"pose": _pose(float(center[0]), float(center[1]), 0.0),
            "size": {"x": diameter, "y": diameter, "z": diameter}, "color": color}


def _entity(name: str, ns: int, lines: list | None = None, spheres: list | None = None) -> dict[str, Any]:
    return {"timestamp": stamp(ns), "frame_id": FRAME, "id": name, "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": False, "metadata": [], "arrows": [], "cubes": [], "spheres": spheres or [],
            "cylinders": [], "lines": lines or [], "triangles": [], "texts": [], "models": []}


def scene_update(arena: Arena, ns: int) -> dict[str, Any]:
    """The arena as Foxglove entities: ``walls`` (every wall and box side, a line list), ``ball`` and ``lamps``
    (spheres; the ball where it starts)."""
    points = [{"x": float(p[0]), "y": float(p[1]), "z": 0.0}
              for start, end in zip(arena.segments.start, arena.segments.end) for p in (start, end)]
    walls = {"type": 2, "pose": _pose(0.0, 0.0, 0.0), "thickness": 0.02, "scale_invariant": False,
             "points": points, "color": _color(0.2, 0.2, 0.2), "colors": [], "indices": []}
    ball = [_sphere(arena.ball.center, 2 * arena.ball.radius, _color(0.9, 0.4, 0.1))] if arena.ball else []
    lamps = [_sphere(light.position, 0.08, _color(1.0, 0.85, 0.1)) for light in arena.lights]
    return {"deletions": [], "entities": [_entity("walls", ns, lines=[walls]), _entity("ball", ns, spheres=ball),
                                          _entity("lamps", ns, spheres=lamps)]}


def arena_shapes(update: Mapping[str, Any]) -> dict[str, list]:
    """The walls ``[[x0, y0, x1, y1], ...]``, balls and lamps ``[[x, y, diameter], ...]`` of a scene update
    written by :func:`scene_update` (entities of other ids are left out)."""
    shapes: dict[str, list] = {"walls": [], "ball": [], "lamps": []}
    for entity in update.get("entities", []):
        name = entity.get("id")
        if name not in shapes:
            continue
        for line in entity.get("lines", []):
            points = [(p["x"], p["y"]) for p in line["points"]]
            shapes[name] += [[*points[k], *points[k + 1]] for k in range(0, len(points) - 1, 2)]
        shapes[name] += [[s["pose"]["position"]["x"], s["pose"]["position"]["y"], s["size"]["x"]]
                         for s in entity.get("spheres", [])]
    return shapes
