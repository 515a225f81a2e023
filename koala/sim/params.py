"""Parameters of the simulated Koala: body, wheels, sensors, noise.

Units are SI (metres, radians, seconds) except readings and speeds, which are
in the robot's own units (0..1023 readings, speed units on the wire).

Frames: the world frame has x to the east, y to the north; a robot heading
``theta`` is measured counter-clockwise from +x. The robot frame has x
forward and y to the robot's **left**, so sensor mounting angles below are
counter-clockwise positive (+90° = left side). Only the paper's ``Dir`` and the
ground-truth ``bearing`` are clockwise positive (see :mod:`koala.sim.location`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from koala.motion import SPEED_UNIT_MPS


@dataclass(frozen=True)
class SensorMount:
    """One IR sensor: position (m) and facing (rad, CCW from forward) in the robot frame."""

    x: float
    y: float
    angle: float


def _mounts() -> tuple[SensorMount, ...]:
    """The 16 sensors: 0..7 down the left side from the nose, 8..15 mirrored on the right.

    Facings follow the Koala's layout (front sensors bunched near the nose,
    then front corner, two side, rear corner and rear): ±6°, ±12°, ±17°, ±46°,
    ±90°, ±90°, ±135°, 180°. The numbering is ours; see docs/koala.md before
    matching it to a real robot's.
    """
    half_l, half_w = 0.15, 0.14
    left = [
        (half_l, 0.02, 6.0),
        (half_l, 0.05, 12.0),
        (half_l, 0.08, 17.0),
        (0.125, 0.115, 46.0),
        (0.05, half_w, 90.0),
        (-0.05, half_w, 90.0),
        (-0.125, 0.115, 135.0),
        (-half_l, 0.04, 180.0),
    ]
    right = [(x, -y, -a if a != 180.0 else 180.0) for x, y, a in left]
    return tuple(SensorMount(x, y, math.radians(a)) for x, y, a in left + right)


def _default_gains() -> tuple[float, ...]:
    """Per-sensor gains, fixed for "our" robot (so every simulator run sees the same robot)."""
    rng = np.random.default_rng(20050802)
    return tuple(float(g) for g in np.round(rng.normal(1.0, 0.05, 16), 3))


@dataclass(frozen=True)
class IRParams:
    """The proximity-sensor model.

    One ray at distance ``d`` from the sensor, hitting a surface of
    reflectivity ``rho`` at incidence ``phi`` contributes
    ``rho * cos(phi) / (1 + (d / half_distance) ** exponent)``; the reading is
    ``offset + max_value * gain * sum_k(w_k * contribution_k)``, then noise,
    rounding and clipping to 0..max_value. Rays fan out over
    ``±half_aperture`` with Gaussian weights of spread ``ray_sigma``.
    """

    max_value: int = 1023
    half_distance: float = 0.12
    exponent: float = 3.0
    max_range: float = 0.6
    n_rays: int = 5
    half_aperture: float = math.radians(20.0)
    ray_sigma: float = math.radians(12.0)
    offset: float = 6.0
    multiplicative_noise: float = 0.03
    additive_noise: float = 5.0
    gains: tuple[float, ...] = field(default_factory=_default_gains)
    # The realistic profile's effects (koala.sim.profile; docs/koala.md, "Sim profiles"); these defaults are the
    # ideal robot, which reads exactly as it did before they existed.
    offsets: tuple[float, ...] | None = None  # per-sensor dark reading; None: ``offset`` for all 16
    crosstalk: float = 0.0  # share of each ring neighbour's echo a receiver also sees
    ambient_saturation: float = math.inf  # ambient light (lamp units) at which the echo's gain halves
    ambient_leak: float = 0.0  # reading units added per unit of ambient light (the lit/unlit difference leaks)
    ambient_noise: float = 0.0  # extra noise (reading units, sd) per unit of ambient light

    def __post_init__(self) -> None:
        if len(self.gains) != 16:
            raise ValueError(f"IRParams.gains needs 16 values, got {len(self.gains)}")
        if self.offsets is not None and len(self.offsets) != 16:
            raise ValueError(f"IRParams.offsets needs 16 values, got {len(self.offsets)}")
        if self.crosstalk < 0 or self.ambient_saturation <= 0 or self.ambient_noise < 0:
            raise ValueError("IRParams: crosstalk >= 0, ambient_saturation > 0 and ambient_noise >= 0 are required")
        if self.n_rays < 1 or self.half_distance <= 0 or self.max_range <= 0:
            raise ValueError("IRParams: n_rays >= 1, half_distance > 0 and max_range > 0 are required")


@dataclass(frozen=True)
class AmbientParams:
    """The ambient-light model: ``reading = dark - scale * sum(I * cos(inc) / d**2)``, clipped, plus noise."""

    dark: float = 500.0
    scale: float = 60.0
    half_aperture: float = math.radians(90.0)
    noise: float = 3.0
    # The hall's own light (lamp units), drawn once per simulator uniformly in this range (the day's light differs
    # from one session to the next); (0, 0): a dark hall, the ideal robot.
    hall: tuple[float, float] = (0.0, 0.0)

    @property
    def lit_hall(self) -> bool:
        return self.hall != (0.0, 0.0)


@dataclass(frozen=True)
class MotorParams:
    """How the wheels follow a speed command; the defaults are the ideal robot (instant, exact turns).

    ``acceleration``: the most a wheel's speed changes per second (m/s²); ``latency``: seconds from the readings to
    the command taking effect (the previous command holds meanwhile); the turn rate loses the share
    ``turn_slip + turn_slip_per_rad * |omega|`` to skid-steer slip, give or take ``turn_slip_noise`` (sd, drawn
    per control period).
    """

    acceleration: float = math.inf
    latency: float = 0.0
    turn_slip: float = 0.0
    turn_slip_per_rad: float = 0.0
    turn_slip_noise: float = 0.0

    def __post_init__(self) -> None:
        if self.acceleration <= 0 or self.latency < 0 or self.turn_slip_noise < 0:
            raise ValueError("MotorParams: acceleration > 0, latency >= 0 and turn_slip_noise >= 0 are required")
        if not 0 <= self.turn_slip < 1 or self.turn_slip_per_rad < 0:
            raise ValueError("MotorParams: 0 <= turn_slip < 1 and turn_slip_per_rad >= 0 are required")

    @property
    def ideal(self) -> bool:
        return self == MotorParams()


@dataclass(frozen=True)
class KoalaParams:
    """Everything the simulator needs to know about the robot.

    Numbers and their sources are listed in docs/koala.md.
    """

    body_length: float = 0.30
    body_width: float = 0.28
    chamfer: float = 0.05
    wheel_base: float = 0.30
    speed_unit: float = SPEED_UNIT_MPS
    max_wheel_speed: int = 300
    wheel_noise: float = 0.01
    control_period: float = 0.1
    substep: float = 0.01
    sensors: tuple[SensorMount, ...] = field(default_factory=_mounts)
    ir: IRParams = field(default_factory=IRParams)
    ambient: AmbientParams = field(default_factory=AmbientParams)
    motor: MotorParams = field(default_factory=MotorParams)
    ball_friction: float = 0.3
    ball_restitution: float = 0.5

    def __post_init__(self) -> None:
        if len(self.sensors) != 16:
            raise ValueError(f"KoalaParams.sensors needs 16 mounts, got {len(self.sensors)}")
        if self.substep <= 0 or self.control_period <= 0:
            raise ValueError("control_period and substep must be positive")
        ratio = self.control_period / self.substep
        if abs(ratio - round(ratio)) > 1e-9:
            raise ValueError("control_period must be a whole number of substeps")
        if not 0 <= 2 * self.chamfer < min(self.body_length, self.body_width):
            raise ValueError("chamfer must be smaller than half the body's shorter side")

    @property
    def substeps_per_period(self) -> int:
        return round(self.control_period / self.substep)

    def body_polygon(self) -> np.ndarray:
        """The body outline in the robot frame: an 8-gon (chamfered rectangle), CCW, shape (8, 2)."""
        hl, hw, c = self.body_length / 2, self.body_width / 2, self.chamfer
        return np.array(
            [
                (hl, -hw + c), (hl, hw - c), (hl - c, hw), (-hl + c, hw),
                (-hl, hw - c), (-hl, -hw + c), (-hl + c, -hw), (hl - c, -hw),
            ]
        )

    def body_radius(self) -> float:
        """Radius of the smallest centred circle containing the body."""
        return float(np.max(np.hypot(*self.body_polygon().T)))

    def noiseless(self) -> KoalaParams:
        """The same robot without sensor or wheel noise (for tests and calibration)."""
        from dataclasses import replace

        return replace(
            self,
            wheel_noise=0.0,
            ir=replace(self.ir, multiplicative_noise=0.0, additive_noise=0.0, ambient_noise=0.0),
            ambient=replace(self.ambient, noise=0.0),
            motor=replace(self.motor, turn_slip_noise=0.0),
        )
