"""Sensor models of the simulated Koala: IR proximity and ambient light.

Both take world-frame sensor poses and return readings; the simulator owns
the robot's pose and the random generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from koala.sim.arena import Arena
from koala.sim.geometry import cast_rays_circle, cast_rays_segments, segments_intersect
from koala.sim.params import AmbientParams, IRParams, KoalaParams


def ir_response(distance: np.ndarray | float, cos_incidence: np.ndarray | float, params: IRParams) -> np.ndarray:
    """The noise-free echo of one ray, in 0..1 before gain and reflectivity.

    ``cos(incidence) / (1 + (d / half_distance) ** exponent)``, zero beyond
    ``max_range``. Smooth and strictly decreasing in distance.
    """
    d = np.asarray(distance, dtype=float)
    with np.errstate(over="ignore", invalid="ignore"):
        echo = np.asarray(cos_incidence, dtype=float) / (1.0 + (d / params.half_distance) ** params.exponent)
    return np.where(d <= params.max_range, echo, 0.0)


@dataclass(frozen=True)
class SensorRays:
    """The ray fan of all 16 sensors in the robot frame, flattened to (16 * n_rays, 2)."""

    origins: np.ndarray
    directions: np.ndarray
    weights: np.ndarray  # (n_rays,), sums to 1
    sensor_positions: np.ndarray  # (16, 2)
    sensor_directions: np.ndarray  # (16, 2)

    @classmethod
    def of(cls, params: KoalaParams) -> SensorRays:
        ir = params.ir
        offsets = np.linspace(-ir.half_aperture, ir.half_aperture, ir.n_rays) if ir.n_rays > 1 else np.zeros(1)
        weights = np.exp(-0.5 * (offsets / ir.ray_sigma) ** 2)
        weights /= weights.sum()
        positions = np.array([(m.x, m.y) for m in params.sensors])
        angles = np.array([m.angle for m in params.sensors])
        ray_angles = (angles[:, None] + offsets[None, :]).ravel()
        return cls(
            origins=np.repeat(positions, ir.n_rays, axis=0),
            directions=np.column_stack([np.cos(ray_angles), np.sin(ray_angles)]),
            weights=weights,
            sensor_positions=positions,
            sensor_directions=np.column_stack([np.cos(angles), np.sin(angles)]),
        )


def proximity_echo(
    origins: np.ndarray,
    directions: np.ndarray,
    weights: np.ndarray,
    arena: Arena,
    ball_center: np.ndarray | None,
    params: IRParams,
) -> np.ndarray:
    """Noise-free weighted echo (0..1) of each of the 16 sensors, from world-frame rays."""
    seg = arena.segments
    dist, cos_inc, index = cast_rays_segments(origins, directions, seg.start, seg.end)
    refl = seg.reflectivity[index] if len(seg) else np.zeros(len(origins))
    refl = np.where(index >= 0, refl, 0.0)
    if ball_center is not None and arena.ball is not None:
        b_dist, b_cos = cast_rays_circle(origins, directions, ball_center, arena.ball.radius)
        nearer = b_dist < dist
        dist = np.where(nearer, b_dist, dist)
        cos_inc = np.where(nearer, b_cos, cos_inc)
        refl = np.where(nearer, arena.ball.reflectivity, refl)
    echo = refl * ir_response(dist, cos_inc, params)
    return echo.reshape(-1, len(weights)) @ weights


# The sensors in order round the body (0..7 down the left from the nose, then 15..8 back up the right): each one's
# neighbours on the ring are the two whose emitters' light it can catch (crosstalk).
_RING = (*range(8), *range(15, 7, -1))
RING_NEIGHBOURS = tuple(
    (_RING[(k - 1) % 16], _RING[(k + 1) % 16]) for k in sorted(range(16), key=lambda k: _RING[k])
)


def with_crosstalk(echo: np.ndarray, crosstalk: float) -> np.ndarray:
    """Each sensor's echo plus ``crosstalk`` times each ring neighbour's (its emitter's light reaching them)."""
    neighbours = np.asarray(RING_NEIGHBOURS)
    return echo + crosstalk * (echo[neighbours[:, 0]] + echo[neighbours[:, 1]])


def proximity_readings(echo: np.ndarray, params: IRParams, rng: np.random.Generator | None,
                       light: np.ndarray | None = None) -> np.ndarray:
    """Turn echoes into 0..1023 integer readings: gain, offset, noise, rounding, clipping.

    ``light``: the ambient light at each sensor (lamp units), for a realistic robot: it lowers the echo's gain
    (the receiver nears saturation), leaks into the reading and adds noise. None: the ideal robot's readings.
    """
    if light is not None:
        echo = echo / (1.0 + light / params.ambient_saturation)
    offset = params.offset if params.offsets is None else np.asarray(params.offsets)
    value = offset + params.max_value * np.asarray(params.gains) * echo
    if light is not None:
        value = value + params.ambient_leak * light
    if rng is not None:
        value = value * (1.0 + params.multiplicative_noise * rng.standard_normal(len(value)))
        value = value + params.additive_noise * rng.standard_normal(len(value))
        if light is not None and params.ambient_noise:
            value = value + params.ambient_noise * light * rng.standard_normal(len(value))
    return np.clip(np.rint(value), 0, params.max_value).astype(np.int64)


def ambient_light(positions: np.ndarray, directions: np.ndarray, arena: Arena, params: AmbientParams) -> np.ndarray:
    """The lamps' light at each sensor (lamp units): ``intensity * cos(incidence) / d**2`` per lamp, zero when
    behind the sensor's field of view or hidden by a wall."""
    light = np.zeros(len(positions))
    seg = arena.segments
    for lamp in arena.lights:
        vector = np.asarray(lamp.position) - positions
        d = np.maximum(np.hypot(*vector.T), 0.05)
        cos_inc = np.einsum("ij,ij->i", vector, directions) / d
        visible = cos_inc > np.cos(params.half_aperture)
        if len(seg):
            lamp_points = np.broadcast_to(np.asarray(lamp.position, dtype=float), positions.shape)
            # A ray that reaches the lamp at a segment's end is not blocked: shorten it slightly.
            target = positions + 0.999 * (lamp_points - positions)
            blocked = segments_intersect(positions, target, seg.start, seg.end).any(axis=1)
            visible &= ~blocked
        light += np.where(visible, lamp.intensity * np.clip(cos_inc, 0, 1) / d**2, 0.0)
    return light


def ambient_readings(
    positions: np.ndarray,
    directions: np.ndarray,
    arena: Arena,
    params: AmbientParams,
    rng: np.random.Generator | None,
    hall: float = 0.0,
) -> np.ndarray:
    """The 16 ambient-light readings: ``dark`` in the dark, falling as light rises (the lamps', and ``hall``)."""
    light = ambient_light(positions, directions, arena, params)
    if hall:
        light = light + hall
    value = params.dark - params.scale * light
    if rng is not None:
        value = value + params.noise * rng.standard_normal(len(value))
    return np.clip(np.rint(value), 0, 1023).astype(np.int64)
