"""The paper's data-gathering runs in the simulator.

* :func:`explore`: the initial "random" behaviour of Section III-C. Rot is
  drawn uniformly from {-1, 0, +1} and held for 1 s, samples every 100 ms,
  zero translation, one phase per Prox value with the robot placed at that
  Prox's nominal distance from a long wall. Everything goes through the
  protocol (simulated firmware, :class:`~koala.robot.KoalaRobot`,
  :func:`~koala.adapter.run_loop`), exactly as on the robot.
* :func:`record_placement` / :func:`record_placements`: the supervised
  sensor-model data (50 readings per (Dir, Prox) placement).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from koala.adapter import Action, Readings, SimulatedClock, run_loop
from koala.errors import PlacementError
from koala.firmware import SimulatedKoala
from koala.motion import DEFAULT_ROT_GAIN, ROT_VALUES, wheel_speeds
from koala.recording import CsvRecorder
from koala.robot import KoalaRobot
from koala.sim import DIR_VALUES, PROX_VALUES, Arena, KoalaParams, LocationBins, Simulator


class RandomRotPolicy:
    """Draw Rot uniformly every ``hold_steps`` control steps (1 s by default) and hold it."""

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


def explore(
    steps: int,
    *,
    rng: np.random.Generator | int = 0,
    prox_values: Sequence[int] = PROX_VALUES,
    recorder: CsvRecorder | None = None,
    params: KoalaParams | None = None,
    bins: LocationBins | None = None,
    hold_steps: int = 10,
    translation: int = 0,
    ambient: bool = False,
    rot_gain: int = DEFAULT_ROT_GAIN,
) -> int:
    """Run one random-exploration phase of ``steps`` control steps per Prox value; return rows recorded.

    Each phase starts with the wall in a random Dir sector at the phase's
    nominal distance. Records hold ``phase, t, rot, trans, left, right,
    px0..px15`` and the ground truth ``dir, prox, distance, bearing, x, y,
    heading, collisions`` at the time of the readings.
    """
    generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    for prox in prox_values:
        if prox not in PROX_VALUES:
            raise ValueError(f"Prox values are 0, 1, 2; got {prox!r}")
    rows = 0
    for phase, prox in enumerate(prox_values):
        sim_rng, policy_rng = generator.spawn(2)
        sim = Simulator(Arena.single_wall(), rng=sim_rng, params=params, bins=bins)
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
            observe=lambda sim=sim, phase=phase: {"phase": phase, **ground_truth_columns(sim)},
        )
        rows += steps
    return rows


def ground_truth_columns(sim: Simulator) -> dict[str, object]:
    """The simulator's ground truth and pose, as log columns."""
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


def record_placement(sim: Simulator, direction: int, prox: int, samples: int = 50, **placement: float) -> np.ndarray:
    """Place the robot at (Dir, Prox) from wall 0 and take ``samples`` readings, 100 ms apart.

    ``placement`` goes to :meth:`Simulator.place_at_location` (``along``,
    ``bearing_offset``, ``distance_offset``...). Returns an int array
    (samples, 16). Raises :class:`~koala.errors.PlacementError` if another obstacle makes the
    ground truth differ from the request.
    """
    if samples < 1:
        raise ValueError("samples must be at least 1")
    truth = sim.place_at_location(direction, prox, **placement)
    if (truth.dir, truth.prox) != (direction, prox):
        raise PlacementError(f"placement for Dir={direction}, Prox={prox} gives Dir={truth.dir}, Prox={truth.prox}")
    sim.set_speeds(0, 0)
    readings = np.empty((samples, 16), dtype=np.int64)
    for k in range(samples):
        readings[k] = sim.read_proximity()
        sim.advance()
    return readings


def record_placements(
    sim: Simulator,
    samples: int = 50,
    directions: Iterable[int] = DIR_VALUES,
    prox_values: Iterable[int] = PROX_VALUES,
) -> dict[tuple[int, int], np.ndarray]:
    """:func:`record_placement` for every (Dir, Prox) pair: the supervised sensor-model data."""
    return {(d, p): record_placement(sim, d, p, samples) for p in prox_values for d in directions}
