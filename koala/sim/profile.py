"""Simulation profiles: the ideal Koala of the first reproduction, and a realistic one as rough as the real robot.

A profile is the robot's parameters and the wall materials it dresses an arena with. ``ideal`` is the world the
reproduction was first built in, number for number (:class:`~koala.sim.params.KoalaParams` at its defaults, every
wall a white board). ``realistic`` adds a motor acceleration limit, the serial link's command latency,
turn-rate-dependent skid-steer slip, a wider spread of sensor gains and offsets, an IR response that depends on
the ambient light, crosstalk, a lit hall, and walls of three materials. Every number, its source and its range are
in docs/koala.md ("Simulation profiles").

>>> profile_named("ideal").params == KoalaParams()
True
>>> round(serial_latency() * 1000)
29
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from koala import protocol
from koala.errors import CommandLineError
from koala.motion import DEFAULT_ROT_GAIN
from koala.sim.arena import Arena
from koala.sim.params import KoalaParams, MotorParams

PROFILES = ("realistic", "ideal")
DEFAULT_PROFILE = "realistic"

# Relative IR reflectances near 900 nm, white board = 1 (engineering estimates; docs/koala.md gives their ranges).
WHITE_BOARD, PAINTED_WALL, CARDBOARD = 1.0, 0.7, 0.45
BITS_PER_CHAR = 1 + protocol.BYTESIZE + protocol.STOPBITS  # start bit, 8 data bits, no parity, 2 stop bits
FIRMWARE_TURNAROUND = 0.002  # s per command, the robot's parsing and sensor sampling (estimate, 1-5 ms)
HOST_COMPUTE = 0.003  # s, the controller's localisation and question between the two commands (measured order)


def serial_latency(baudrate: int = protocol.BAUDRATE, reading: int = 999) -> float:
    """Seconds from the robot sampling its sensors to it applying the speed command decided from them.

    The control loop sends ``N``, reads the 16-value reply, decides, and sends ``D``: the reply and the ``D`` line
    cross the link at ``baudrate`` (``BITS_PER_CHAR`` bits a character), plus the firmware's turnaround for each
    command and the host's computing. ``reading``: a typical value, for the reply's length (three digits).
    """
    reply = protocol.encode_reply("N", (reading,) * protocol.N_SENSORS)
    command = protocol.encode_command("D", -DEFAULT_ROT_GAIN, DEFAULT_ROT_GAIN)
    chars = len(reply) + len(command)
    return chars * BITS_PER_CHAR / baudrate + 2 * FIRMWARE_TURNAROUND + HOST_COMPUTE


@dataclass(frozen=True)
class SimProfile:
    """A robot (its parameters) and the materials its arenas' walls are made of."""

    name: str
    params: KoalaParams = field(default_factory=KoalaParams)
    wall_materials: tuple[float, ...] = ()  # reflectivity of wall k is wall_materials[k % len]; (): as built
    box_material: float | None = None  # every box's reflectivity; None: as built

    def dress(self, arena: Arena) -> Arena:
        """The arena with this profile's materials (the ideal profile returns it unchanged)."""
        if not self.wall_materials and self.box_material is None:
            return arena
        walls = tuple(replace(w, reflectivity=self.wall_materials[k % len(self.wall_materials)])
                      if self.wall_materials else w for k, w in enumerate(arena.walls))
        boxes = tuple(replace(b, reflectivity=self.box_material) if self.box_material is not None else b
                      for b in arena.boxes)
        return replace(arena, walls=walls, boxes=boxes)

    def simulator(self, arena: Arena, rng: np.random.Generator | int = 0, **kwargs):
        """A :class:`~koala.sim.simulator.Simulator` of this robot in the arena, dressed with this profile."""
        from koala.sim.simulator import Simulator

        return Simulator(self.dress(arena), rng=rng, params=self.params, **kwargs)


def _spread(seed: int, centre: float, sd: float, digits: int) -> tuple[float, ...]:
    """16 fixed values for "our" robot (the same in every run), drawn once from a seeded generator."""
    rng = np.random.default_rng(seed)
    return tuple(float(v) for v in np.round(rng.normal(centre, sd, 16), digits))


def realistic_params() -> KoalaParams:
    """The realistic Koala (docs/koala.md, "Simulation profiles", gives each number's source)."""
    ideal = KoalaParams()
    ir = replace(ideal.ir, gains=_spread(20051226, 1.0, 0.15, 3),
                 offsets=tuple(max(0.0, v) for v in _spread(20051227, ideal.ir.offset, 4.0, 1)),
                 multiplicative_noise=0.06, additive_noise=8.0, crosstalk=0.04, ambient_saturation=3.0,
                 ambient_leak=3.0, ambient_noise=8.0)
    motor = MotorParams(acceleration=0.5, latency=serial_latency(), turn_slip=0.10, turn_slip_per_rad=0.20,
                        turn_slip_noise=0.05)
    return replace(ideal, ir=ir, ambient=replace(ideal.ambient, hall=(0.3, 1.5)), motor=motor, wheel_noise=0.02)


REALISM_FACTORS = ("acceleration", "latency", "turn_slip", "gain_spread", "ir_noise", "ambient_response",
                   "crosstalk", "hall_light", "materials")


def realism_only(factor: str) -> SimProfile:
    """The ideal robot with one realism factor of the realistic one (for sensitivity sweeps)."""
    real, ideal = REALISTIC, IDEAL.params
    p = {
        "acceleration": lambda: replace(ideal, motor=MotorParams(acceleration=real.params.motor.acceleration)),
        "latency": lambda: replace(ideal, motor=MotorParams(latency=real.params.motor.latency)),
        "turn_slip": lambda: replace(ideal, wheel_noise=real.params.wheel_noise, motor=replace(
            real.params.motor, acceleration=math.inf, latency=0.0)),
        "gain_spread": lambda: replace(ideal, ir=replace(ideal.ir, gains=real.params.ir.gains,
                                                         offsets=real.params.ir.offsets)),
        "ir_noise": lambda: replace(ideal, ir=replace(ideal.ir, multiplicative_noise=real.params.ir.multiplicative_noise,
                                                      additive_noise=real.params.ir.additive_noise)),
        "ambient_response": lambda: replace(ideal, ir=replace(
            ideal.ir, ambient_saturation=real.params.ir.ambient_saturation, ambient_leak=real.params.ir.ambient_leak,
            ambient_noise=real.params.ir.ambient_noise), ambient=real.params.ambient),
        "crosstalk": lambda: replace(ideal, ir=replace(ideal.ir, crosstalk=real.params.ir.crosstalk)),
        "hall_light": lambda: replace(ideal, ambient=real.params.ambient),
        "materials": lambda: ideal,
    }
    if factor not in p:
        raise CommandLineError(f"unknown realism factor {factor!r}; valid: {', '.join(REALISM_FACTORS)}")
    materials = (REALISTIC.wall_materials, REALISTIC.box_material) if factor == "materials" else ((), None)
    return SimProfile(f"ideal+{factor}", p[factor](), *materials)


IDEAL = SimProfile("ideal")
REALISTIC = SimProfile("realistic", realistic_params(), wall_materials=(WHITE_BOARD, PAINTED_WALL),
                       box_material=CARDBOARD)


def profile_named(name: str) -> SimProfile:
    """``realistic``, ``ideal``, or ``ideal+FACTOR`` (one realism factor alone); a clear error otherwise."""
    if name == "ideal":
        return IDEAL
    if name == "realistic":
        return REALISTIC
    if name.startswith("ideal+"):
        return realism_only(name.removeprefix("ideal+"))
    raise CommandLineError(f"unknown simulation profile {name!r}; valid: {', '.join(PROFILES)}, or ideal+FACTOR "
                           f"with FACTOR one of {', '.join(REALISM_FACTORS)}")
