"""The Koala simulator: differential drive, collisions, a pushable ball, sensors, ground truth.

Time advances in control periods of 100 ms (``KoalaParams.control_period``),
each integrated in 10 ms substeps. Wheel speeds are held over a period, as
the robot's motor controller holds the last ``D`` command.

>>> sim = Simulator(Arena.single_wall(), rng=0)
>>> sim.place_at_location(0, 0)
Location(dir=0, prox=0, distance=0.44, bearing=0.0)
>>> sim.step(-29, 29)  # Rot = -1: turn left for 100 ms
>>> round(sim.time, 3)
0.1
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from koala.errors import ArenaError, PlacementError
from koala.sim import geometry as geo
from koala.sim.arena import Arena
from koala.sim.location import Location, LocationBins, bearing_of_dir, clockwise_bearing, dir_of_bearing, pose_facing_wall
from koala.sim.motor import period_motion
from koala.sim.params import KoalaParams
from koala.sim.sensors import (SensorRays, ambient_light, ambient_readings, proximity_echo, proximity_readings,
                               with_crosstalk)


class Pose(NamedTuple):
    """Robot pose in the world frame: metres, and heading in radians, counter-clockwise from +x."""

    x: float
    y: float
    heading: float


def make_rng(rng: np.random.Generator | int) -> np.random.Generator:
    """A Generator from a seed, or the Generator itself."""
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        return np.random.default_rng(int(rng))
    raise TypeError(f"rng must be a numpy Generator or an integer seed, got {type(rng).__name__}")


class Simulator:
    """One simulated Koala in an :class:`~koala.sim.arena.Arena`.

    ``rng`` (a seed or a ``numpy.random.Generator``) drives all noise; the
    same seed and the same calls give the same run.
    """

    def __init__(
        self,
        arena: Arena,
        rng: np.random.Generator | int = 0,
        params: KoalaParams | None = None,
        bins: LocationBins | None = None,
    ) -> None:
        self.arena = arena
        self.params = params or KoalaParams()
        self.bins = bins or LocationBins()
        self._rng = make_rng(rng)
        self._rays = SensorRays.of(self.params)
        self._body = self.params.body_polygon()
        self._axes, self._extents = geo.separating_axes(self._body)
        self._radius = self.params.body_radius()
        self._nearby = np.arange(len(arena.segments))  # segments the narrow phase must test
        self._free_ticks = 1 << 30  # substeps since the last blocked one
        self._pose = Pose(0.0, 0.0, 0.0)
        self._speeds = (0, 0)
        self._ticks = 0
        self._collisions = 0
        self._in_contact = False
        self._counters = np.zeros(2)
        self._ball = None if arena.ball is None else np.array(arena.ball.center, dtype=float)
        self._ball_velocity = np.zeros(2)
        # A realistic robot's state (koala.sim.profile): the wheels' actual speeds (m/s), the command in force
        # before the latest one, and the hall's light for this session. The ideal robot draws nothing for these.
        self._wheels = np.zeros(2)
        self._in_force = (0, 0)
        self._hall = float(self._rng.uniform(*self.params.ambient.hall)) if self.params.ambient.lit_hall else 0.0

    # -- state -----------------------------------------------------------

    @property
    def pose(self) -> Pose:
        return self._pose

    @property
    def time(self) -> float:
        """Simulated seconds since construction."""
        return self._ticks * self.params.substep

    @property
    def speeds(self) -> tuple[int, int]:
        """The wheel speeds being applied, in speed units (after clamping)."""
        return self._speeds

    @property
    def collisions(self) -> int:
        """How many times the robot has run into something (contact onsets)."""
        return self._collisions

    @property
    def in_contact(self) -> bool:
        """Whether the robot was blocked by an obstacle during the last control period."""
        return self._in_contact

    @property
    def ball(self) -> tuple[float, float] | None:
        """The ball's centre, or None if the arena has no ball."""
        return None if self._ball is None else (float(self._ball[0]), float(self._ball[1]))

    @property
    def counters(self) -> tuple[int, int]:
        """Wheel position counters, in pulses (one pulse = a speed unit times 10 ms)."""
        return int(round(self._counters[0])), int(round(self._counters[1]))

    def set_counters(self, left: int, right: int) -> None:
        self._counters = np.array([left, right], dtype=float)

    def body_outline(self) -> np.ndarray:
        """The body polygon in world coordinates, (8, 2)."""
        return geo.transform(self._body, *self._pose)

    # -- placing ---------------------------------------------------------

    def place(self, x: float, y: float, heading: float) -> None:
        """Put the robot at a pose (stopping nothing else: speeds are kept)."""
        pose = Pose(float(x), float(y), _wrap(float(heading)))
        if self._hits_walls(pose) or self._ball_depth(pose, self._ball) > 0:
            raise PlacementError(f"robot at {pose} would overlap an obstacle")
        self._pose = pose
        self._in_contact = False
        self._free_ticks = 1 << 30

    def place_at_location(
        self,
        direction: int,
        prox: int,
        *,
        wall: int = 0,
        along: float = 0.5,
        side: int = 1,
        bearing_offset: float = 0.0,
        distance_offset: float = 0.0,
    ) -> Location:
        """Place the robot so that wall ``wall`` is at (Dir, Prox), and return the ground truth.

        The robot stands at the nominal distance of ``prox`` (plus
        ``distance_offset``) from the point at fraction ``along`` of the wall,
        and sees it at the centre of sector ``direction`` (plus
        ``bearing_offset`` radians, clockwise). The returned ground truth
        differs from the request when another obstacle is nearer.
        """
        target = self.arena.walls[wall]
        x, y, heading = pose_facing_wall(
            target,
            bearing_of_dir(direction) + bearing_offset,
            self.bins.distance(prox) + distance_offset,
            along=along,
            side=side,
        )
        self.place(x, y, heading)
        return self.ground_truth()

    # -- motion ----------------------------------------------------------

    def set_speeds(self, left: int, right: int) -> None:
        """Command wheel speeds (speed units), clamped to ``±max_wheel_speed``, held until changed."""
        limit = self.params.max_wheel_speed
        for value in (left, right):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"wheel speeds are integers (speed units), got {value!r}")
        self._speeds = (max(-limit, min(limit, int(left))), max(-limit, min(limit, int(right))))

    def step(self, left: int, right: int) -> None:
        """Apply wheel speeds for one control period (100 ms)."""
        self.set_speeds(left, right)
        self.advance()

    def advance(self, periods: int = 1) -> None:
        """Advance time by whole control periods at the current wheel speeds."""
        if periods < 0:
            raise ValueError("cannot advance a negative number of periods")
        for _ in range(periods):
            self._advance_period()

    def _advance_period(self) -> None:
        p = self.params
        noise = 1.0 + p.wheel_noise * self._rng.standard_normal(2) if p.wheel_noise else np.ones(2)
        if not p.motor.ideal:
            self._advance_realistic(noise)
            return
        v_left, v_right = np.asarray(self._speeds, dtype=float) * noise * p.speed_unit
        v = 0.5 * (v_left + v_right)
        omega = (v_right - v_left) / p.wheel_base
        n = p.substeps_per_period
        self._move_over([v] * n, [omega] * n, [np.array([v_left, v_right])] * n, abs(v))

    def _advance_realistic(self, noise: np.ndarray) -> None:
        """One control period with latency, an acceleration limit and skid-steer slip (koala.sim.motor)."""
        p = self.params
        slip_draw = float(self._rng.standard_normal()) if p.motor.turn_slip_noise else 0.0
        unit = p.speed_unit
        motion = period_motion(p, self._wheels, np.asarray(self._in_force, dtype=float) * unit,
                               np.asarray(self._speeds, dtype=float) * unit, noise, slip_draw)
        self._move_over(motion.forward.tolist(), motion.turn.tolist(), motion.wheels,
                        float(np.abs(motion.forward).max()))
        self._wheels = motion.wheels[-1]
        self._in_force = self._speeds

    def _move_over(self, forward, turn, wheels, top_speed: float) -> None:
        """Move through one period's substeps at forward speed ``forward[k]``, turn rate ``turn[k]`` and wheel
        speeds ``wheels[k]`` (for the counters); ``top_speed``: the fastest forward speed, for the broad phase."""
        p = self.params
        ball_speed = float(np.hypot(*self._ball_velocity))
        reach = self._radius + (top_speed + ball_speed) * p.control_period + 1e-3
        free = self._select_nearby(reach)
        pulse = p.speed_unit * 0.01
        contact = False
        for v, omega, speeds in zip(forward, turn, wheels):
            if self._ball is not None and self._ball_velocity.any():
                self._roll_ball(p.substep)
            if free:
                self._pose = _integrate(self._pose, v, omega, p.substep)
                self._free_ticks += 1
            else:
                contact |= self._move_with_contacts(v, omega, p.substep)
            self._counters += speeds * p.substep / pulse
            self._ticks += 1
        self._in_contact = contact

    def _select_nearby(self, reach: float) -> bool:
        """Broad phase: keep the segments within ``reach``; report whether nothing at all is in reach.

        Every point of the body stays within ``body_radius`` of the centre, and
        the centre moves at most ``|v| * period`` in a period, so obstacles
        farther than that cannot be touched.
        """
        centre = np.array(self._pose[:2])
        seg = self.arena.segments
        near_ball = False
        if self._ball is not None:
            near_ball = float(np.hypot(*(self._ball - centre))) - self._ball_radius <= reach
        if len(seg):
            dist, _ = geo.closest_points_on_segments(centre, seg.start, seg.end)
            self._nearby = np.flatnonzero(dist <= reach)
        return not (len(self._nearby) or near_ball)

    def _move_with_contacts(self, v: float, omega: float, dt: float) -> bool:
        """One substep near obstacles; return whether the full motion was blocked.

        Tries the full motion, else the rotation alone, else the rotation with
        the body nudged away from the obstacle (a skid-steered robot pivoting
        against a wall is pushed off it), else the translation alone. A
        blocked substep after at least one free control period counts as a
        new collision.
        """
        blocked = not self._accept(_integrate(self._pose, v, omega, dt), dt)
        if not blocked:
            self._free_ticks += 1
            return False
        for candidate in self._fallbacks(v, omega, dt):
            if self._accept(candidate, dt):
                break
        if self._free_ticks >= self.params.substeps_per_period:
            self._collisions += 1
        self._free_ticks = 0
        return True

    def _fallbacks(self, v: float, omega: float, dt: float) -> list[Pose]:
        candidates = []
        if omega:
            turned = _integrate(self._pose, 0.0, omega, dt)
            candidates.append(turned)
            _, point = self._nearest()
            if point is not None:
                away = np.array(self._pose[:2]) - point
                norm = float(np.hypot(*away))
                if norm > 0:
                    nudge = away / norm * (self._radius * abs(omega) * dt + 1e-4)
                    candidates.append(Pose(turned.x + float(nudge[0]), turned.y + float(nudge[1]), turned.heading))
        if v:
            candidates.append(_integrate(self._pose, v, 0.0, dt))
        return candidates

    def _accept(self, pose: Pose, dt: float) -> bool:
        """Move to ``pose`` if it is free, pushing the ball out of the way; report success."""
        if self._hits_walls(pose, only_nearby=True):
            return False
        if self._ball is not None:
            depth, normal = geo.circle_polygon_contact(self._ball, self._ball_radius, geo.transform(self._body, *pose))
            if depth > 0:
                pushed = self._ball + normal * (depth + 1e-6)
                if self._ball_wall_depth(pushed) > 0:
                    return False  # the ball is jammed against a wall
                self._ball_velocity = (pushed - self._ball) / dt
                self._ball = pushed
        self._pose = pose
        return True

    @property
    def _ball_radius(self) -> float:
        """The radius of the arena's ball (asked only where there is one)."""
        if self.arena.ball is None:
            raise ArenaError("this arena has no ball")
        return self.arena.ball.radius

    def _roll_ball(self, dt: float) -> None:
        """Slide the ball with friction, bouncing off walls and the robot."""
        if self._ball is None:
            return
        speed = float(np.hypot(*self._ball_velocity))
        new_speed = max(0.0, speed - self.params.ball_friction * dt)
        if new_speed == 0.0:
            self._ball_velocity = np.zeros(2)
            return
        self._ball_velocity *= new_speed / speed
        position = self._ball + self._ball_velocity * dt
        radius = self._ball_radius
        seg = self.arena.segments
        if len(seg):
            dist, closest = geo.closest_points_on_segments(position, seg.start, seg.end)
            k = int(np.argmin(dist))
            if dist[k] < radius:
                normal = (position - closest[k]) / max(dist[k], 1e-12)
                position = position + normal * (radius - dist[k] + 1e-6)
                self._bounce(normal)
        depth, normal = geo.circle_polygon_contact(position, radius, self.body_outline())
        if depth > 0:
            position = position + normal * (depth + 1e-6)
            self._bounce(normal)
        if self._ball_wall_depth(position) <= 0:
            self._ball = position
        else:
            self._ball_velocity = np.zeros(2)

    def _bounce(self, normal: np.ndarray) -> None:
        along = float(self._ball_velocity @ normal)
        if along < 0:
            self._ball_velocity = self._ball_velocity - (1 + self.params.ball_restitution) * along * normal

    # -- geometry queries --------------------------------------------------

    def _hits_walls(self, pose: Pose, only_nearby: bool = False) -> bool:
        seg = self.arena.segments
        start, end = (seg.start[self._nearby], seg.end[self._nearby]) if only_nearby else (seg.start, seg.end)
        if len(start) == 0:
            return False
        # Into the robot's frame, where the body and its separating axes are constant.
        c, s = math.cos(pose.heading), math.sin(pose.heading)
        to_local = np.array([[c, -s], [s, c]])
        origin = np.array([pose.x, pose.y])
        return geo.convex_overlaps_segments(
            self._body, self._axes, self._extents, (start - origin) @ to_local, (end - origin) @ to_local
        )

    def _ball_depth(self, pose: Pose, ball: np.ndarray | None) -> float:
        if ball is None:
            return 0.0
        return geo.circle_polygon_contact(ball, self._ball_radius, geo.transform(self._body, *pose))[0]

    def _ball_wall_depth(self, ball: np.ndarray) -> float:
        seg = self.arena.segments
        if not len(seg):
            return 0.0
        dist, _ = geo.closest_points_on_segments(ball, seg.start, seg.end)
        return self._ball_radius - float(dist.min())

    def _nearest(self) -> tuple[float, np.ndarray | None]:
        centre = np.array(self._pose[:2])
        best, point = math.inf, None
        seg = self.arena.segments
        if len(seg):
            dist, closest = geo.closest_points_on_segments(centre, seg.start, seg.end)
            k = int(np.argmin(dist))
            best, point = float(dist[k]), closest[k]
        if self._ball is not None:
            offset = self._ball - centre
            norm = float(np.hypot(*offset))
            d_ball = norm - self._ball_radius
            if d_ball < best and norm > 0:
                best, point = d_ball, centre + offset / norm * d_ball
        return best, point

    # -- sensors and ground truth -------------------------------------------

    def read_proximity(self) -> np.ndarray:
        """The 16 IR proximity readings (int64, 0..1023, higher when closer)."""
        ir = self.params.ir
        echo = self.proximity_echo()
        if ir.crosstalk:
            echo = with_crosstalk(echo, ir.crosstalk)
        lit = ir.ambient_saturation != math.inf or ir.ambient_leak or ir.ambient_noise
        return proximity_readings(echo, ir, self._rng, self.ambient_light() if lit else None)

    def ambient_light(self) -> np.ndarray:
        """The light (lamp units) at each of the 16 sensors: the lamps' and the hall's."""
        x, y, heading = self._pose
        positions = geo.transform(self._rays.sensor_positions, x, y, heading)
        directions = geo.transform(self._rays.sensor_directions, 0.0, 0.0, heading)
        return ambient_light(positions, directions, self.arena, self.params.ambient) + self._hall

    def proximity_echo(self) -> np.ndarray:
        """The noise-free echoes (0..1) behind the readings, for calibration and tests."""
        rays = self._rays
        x, y, heading = self._pose
        origins = geo.transform(rays.origins, x, y, heading)
        directions = geo.transform(rays.directions, 0.0, 0.0, heading)
        return proximity_echo(origins, directions, rays.weights, self.arena, self._ball, self.params.ir)

    def read_ambient(self) -> np.ndarray:
        """The 16 ambient-light readings (int64, 0..1023, lower when brighter)."""
        x, y, heading = self._pose
        positions = geo.transform(self._rays.sensor_positions, x, y, heading)
        directions = geo.transform(self._rays.sensor_directions, 0.0, 0.0, heading)
        return ambient_readings(positions, directions, self.arena, self.params.ambient, self._rng, self._hall)

    def ground_truth(self) -> Location:
        """Dir, Prox, distance (m) and clockwise bearing (rad) of the nearest obstacle (the ball counts)."""
        distance, point = self._nearest()
        if point is None:
            raise ValueError("the arena has no obstacle: Dir and Prox are undefined")
        x, y, heading = self._pose
        bearing = clockwise_bearing(heading, point[0] - x, point[1] - y)
        return Location(dir_of_bearing(bearing), self.bins.prox(distance), distance, bearing)


def ground_truth_columns(sim: Simulator) -> dict[str, object]:
    """The simulator's ground truth and pose, as log columns.

    :param sim: the simulator.
    :returns: ``dir, prox, distance, bearing, x, y, heading, collisions`` by name.
    :raises: nothing.
    """
    truth = sim.ground_truth()
    x, y, heading = sim.pose
    return {
        "dir": truth.dir,
        "prox": truth.prox,
        "distance": round(truth.distance, 6),
        "bearing": round(truth.bearing, 6),
        "x": round(x, 6),
        "y": round(y, 6),
        "heading": round(heading, 6),
        "collisions": sim.collisions,
    }


def _integrate(pose: Pose, v: float, omega: float, dt: float) -> Pose:
    """Exact differential-drive motion over ``dt`` at forward speed v and CCW turn rate omega."""
    x, y, heading = pose
    v, omega = float(v), float(omega)
    if abs(omega) < 1e-12:
        return Pose(x + v * dt * math.cos(heading), y + v * dt * math.sin(heading), heading)
    new_heading = heading + omega * dt
    radius = v / omega
    return Pose(
        x + radius * (math.sin(new_heading) - math.sin(heading)),
        y - radius * (math.cos(new_heading) - math.cos(heading)),
        _wrap(new_heading),
    )


def _wrap(angle: float) -> float:
    """Scalar wrap to (-pi, pi] (the hot path; geometry.wrap_angle is the array version)."""
    if -math.pi < angle <= math.pi:
        return angle
    return math.pi - (math.pi - angle) % (2 * math.pi)
