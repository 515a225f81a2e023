"""Failures of a behaviour run, flagged from its trace (docs/koala-experiment.md, "Failures").

Four kinds, each with its threshold:

- ``stuck``: the robot's centre stayed within ``STUCK_RADIUS_M`` of where it was for ``STUCK_SECONDS`` in a row;
- ``spinning``: it turned the same way on at least ``SPINNING_SHARE`` of its steps while its whole path stayed
  inside a ``SPINNING_PATCH_M`` square (circling on the spot instead of going anywhere);
- ``collisions``: a behaviour the paper ran "for a long time without colliding" (obstacle avoidance, wall
  following) collided at least once;
- ``lost``: a behaviour that aims to hold a location (wall following, ball pushing and orbiting; an avoidance
  behaviour only passes through its goal) had the true (Dir, Prox) there under ``LOST_SHARE`` of the time.

:func:`failures_of` takes a run's columns (``x``, ``y``, ``rot``) and its summary numbers, so a crafted trace
tests each kind.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from koala.experiment.results import Part

STEP_S = 0.1
STUCK_SECONDS, STUCK_RADIUS_M = 20.0, 0.05
SPINNING_SHARE, SPINNING_PATCH_M = 0.75, 0.6
LOST_SHARE = 0.10
COLLISION_FREE = ("obstacle_avoidance", "wall_following_right", "wall_following_left")
HOLDING = ("wall_following_right", "wall_following_left", "ball_pushing", "ball_orbiting")
KINDS = ("stuck", "spinning", "collisions", "lost")


@dataclass(frozen=True)
class Failure(Part):
    """One flagged failure: which run, which kind, the measure that flagged it and its threshold."""

    behaviour: str
    map: str  # plain (Dir as in the paper) or circular
    kind: str
    value: float  # stuck: how far (m) the centre moved in the window; else the share or count measured
    threshold: float
    start_s: float | None = None  # where in the run it begins (stuck), else None
    figure: str | None = None  # the trace figure's name, when drawn


def stuck_start(x: np.ndarray, y: np.ndarray, seconds: float = STUCK_SECONDS, radius: float = STUCK_RADIUS_M
                ) -> int | None:
    """The first step from which the centre stays within ``radius`` for ``seconds``; None if never."""
    window = int(round(seconds / STEP_S))
    points = np.column_stack([x, y])
    for start in range(0, len(points) - window + 1):
        span = points[start:start + window]
        if np.max(np.hypot(*(span - span[0]).T)) <= radius:
            return start
    return None


def spinning_share(rot: np.ndarray) -> float:
    """The share of steps turning the more frequent way (Rot -1 or +1)."""
    rot = np.asarray(rot)
    return max(float(np.mean(rot == -1)), float(np.mean(rot == 1))) if len(rot) else 0.0


def patch_size(x: np.ndarray, y: np.ndarray) -> float:
    """The larger side of the path's bounding box (m)."""
    return float(max(np.ptp(x), np.ptp(y))) if len(x) else 0.0


def failures_of(behaviour: str, kind_of_map: str, columns: Mapping[str, np.ndarray], collisions: int,
                at_intended_location: float) -> list[Failure]:
    """Every failure one run shows, in :data:`KINDS` order."""
    x, y, rot = (np.asarray(columns[k], dtype=float) for k in ("x", "y", "rot"))
    found = []
    start = stuck_start(x, y)
    if start is not None:
        span = np.column_stack([x, y])[start:start + int(round(STUCK_SECONDS / STEP_S))]
        moved = float(np.max(np.hypot(*(span - span[0]).T)))
        found.append(Failure(behaviour, kind_of_map, "stuck", moved, STUCK_RADIUS_M, start_s=start * STEP_S))
    share = spinning_share(rot)
    if share >= SPINNING_SHARE and patch_size(x, y) < SPINNING_PATCH_M:
        found.append(Failure(behaviour, kind_of_map, "spinning", share, SPINNING_SHARE))
    if behaviour in COLLISION_FREE and collisions >= 1:
        found.append(Failure(behaviour, kind_of_map, "collisions", float(collisions), 1.0))
    if behaviour in HOLDING and at_intended_location < LOST_SHARE:
        found.append(Failure(behaviour, kind_of_map, "lost", at_intended_location, LOST_SHARE))
    return found


def sentence(failure: Failure, columns: Mapping[str, np.ndarray]) -> str:
    """What the run did, in one sentence with its numbers."""
    who = f"{failure.behaviour.replace('_', ' ')} ({'Dir circular' if failure.map == 'circular' else 'Dir as in the paper'})"
    x, y = np.asarray(columns["x"], dtype=float), np.asarray(columns["y"], dtype=float)
    rot = np.asarray(columns["rot"])
    if failure.kind == "stuck":
        return (f"{who} was stuck: from {failure.start_s:.1f} s its centre moved {100 * failure.value:.2f} cm in "
                f"{STUCK_SECONDS:.0f} s (under {100 * STUCK_RADIUS_M:.0f} cm).")
    if failure.kind == "spinning":
        side = "left" if np.mean(rot == -1) >= np.mean(rot == 1) else "right"
        return (f"{who} was spinning: it turned {side} on {100 * failure.value:.0f}% of its steps, all within a "
                f"{np.ptp(x):.2f} x {np.ptp(y):.2f} m patch.")
    if failure.kind == "collisions":
        times = "once" if round(failure.value) == 1 else f"{failure.value:.0f} times"
        return f"{who} collided {times}, where the paper's ran without collision."
    return (f"{who} was lost: it spent {100 * failure.value:.1f}% of its time at the location its rule aims at "
            f"(under {100 * LOST_SHARE:.0f}%); it turned left on {100 * np.mean(rot == -1):.0f}% of its steps, right "
            f"on {100 * np.mean(rot == 1):.0f}%, over a {np.ptp(x):.2f} x {np.ptp(y):.2f} m patch.")
