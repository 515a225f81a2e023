"""The paper's initial "random" behaviour (Section III-C), and its exploration runs in the simulator.

:class:`RandomRotPolicy` draws Rot uniformly from {-1, 0, +1} and holds it
for 1 s. :func:`explore` runs it with samples every 100 ms, zero translation,
one phase per Prox value with the robot placed at that Prox's nominal
distance from a long wall. Everything goes through the protocol (simulated
firmware, :class:`~koala.robot.KoalaRobot`, :func:`~koala.control.run_loop`),
exactly as on the robot.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial

import numpy as np

from koala.control import Action, Readings, run_loop
from koala.firmware import SimulatedKoala
from koala.motion import DEFAULT_ROT_GAIN, ROT_VALUES, wheel_speeds
from koala.recording import Recorder
from koala.robot import KoalaRobot
from koala.sim import (DIR_VALUES, PROX_VALUES, Arena, KoalaParams, LocationBins, SimulatedClock, Simulator,
                       ground_truth_columns)
from koala.sim.profile import SimProfile


class RandomRotPolicy:
    """Draw Rot uniformly every ``hold_steps`` control steps (1 s by default) and hold it.

    A policy of the control loop: ``policy(readings, t)`` gives the :class:`Action`.

    :param rng: the generator Rot is drawn from.
    :param hold_steps: the control steps each Rot is held.
    :param translation: the translation speed, in speed units (the paper: 0).
    :param rot_gain: speed units per unit of Rot (:func:`wheel_speeds`).
    :raises ValueError: if ``hold_steps`` is less than 1.
    """

    def __init__(
        self,
        rng: np.random.Generator,
        *,
        hold_steps: int = 10,
        translation: int = 0,
        rot_gain: int = DEFAULT_ROT_GAIN,
    ) -> None:
        if hold_steps < 1:
            raise ValueError("hold_steps must be at least 1")
        self.rng = rng
        self.hold_steps = hold_steps
        self.translation = translation
        self.rot_gain = rot_gain
        self._step = 0
        self._rot = 0

    def __call__(self, readings: Readings, t: float) -> Action:
        if self._step % self.hold_steps == 0:
            self._rot = int(self.rng.choice(ROT_VALUES))
        self._step += 1
        left, right = wheel_speeds(self._rot, self.translation, self.rot_gain)
        return Action(left, right, {"rot": self._rot, "trans": self.translation})


def _phase_columns(sim: Simulator, phase: int) -> dict[str, object]:
    """The columns :func:`explore` adds to each record: the phase, then the ground truth."""
    return {"phase": phase, **ground_truth_columns(sim)}


def explore(
    steps: int,
    *,
    rng: np.random.Generator | int = 0,
    prox_values: Sequence[int] = PROX_VALUES,
    recorder: Recorder | None = None,
    params: KoalaParams | None = None,
    bins: LocationBins | None = None,
    hold_steps: int = 10,
    translation: int = 0,
    ambient: bool = False,
    rot_gain: int = DEFAULT_ROT_GAIN,
    profile: SimProfile | None = None,
) -> int:
    """Run one random-exploration phase of ``steps`` control steps per Prox value; return rows recorded.

    Each phase starts with the wall in a random Dir sector at the phase's
    nominal distance. Records hold ``phase, t, rot, trans, left, right,
    px0..px15`` and the ground truth ``dir, prox, distance, bearing, x, y,
    heading, collisions`` at the time of the readings.

    :param steps: control steps per phase.
    :param rng: the generator (or a seed) for the starting poses, the sensor noise and the Rot draws.
    :param prox_values: the phases, one per Prox value (0, 1, 2).
    :param recorder: where the records go, if anywhere.
    :param params: the simulated robot's parameters (default: the Koala's), when no ``profile`` is given.
    :param bins: how the ground truth is binned into Dir and Prox (default: the paper's).
    :param hold_steps: the control steps each Rot is held.
    :param translation: the translation speed, in speed units.
    :param ambient: whether to read and record the ambient-light sensors too.
    :param rot_gain: speed units per unit of Rot.
    :param profile: the simulated robot and its wall's material (koala.sim.profile; it replaces ``params``); None:
        ``params``, or the ideal robot.
    :returns: the number of rows recorded.
    :raises ValueError: if a Prox value is not 0, 1 or 2.
    :raises PlacementError: if the robot cannot be placed for a phase.
    """
    generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    for prox in prox_values:
        if prox not in PROX_VALUES:
            raise ValueError(f"Prox values are 0, 1, 2; got {prox!r}")
    rows = 0
    for phase, prox in enumerate(prox_values):
        sim_rng, policy_rng = generator.spawn(2)
        sim = (profile.simulator(Arena.single_wall(), rng=sim_rng, bins=bins) if profile is not None
               else Simulator(Arena.single_wall(), rng=sim_rng, params=params, bins=bins))
        sim.place_at_location(int(policy_rng.choice(DIR_VALUES)), prox)
        policy = RandomRotPolicy(policy_rng, hold_steps=hold_steps, translation=translation, rot_gain=rot_gain)
        robot = KoalaRobot(SimulatedKoala(sim))
        run_loop(
            robot,
            policy,
            SimulatedClock(sim),
            steps=steps,
            ambient=ambient,
            recorder=recorder,
            observe=partial(_phase_columns, sim, phase),
        )
        rows += steps
    return rows
