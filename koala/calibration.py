"""The supervised sensor-model data of Section III-B: readings taken with the robot placed at each (Dir, Prox).

``koala calibrate`` writes them to a CSV log. (The experiment's phase 1,
:mod:`koala.experiment.sensor`, places the robot with a jitter around each
location instead.)
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from koala.errors import PlacementError
from koala.sim import DIR_VALUES, PROX_VALUES, Simulator


def record_placement(sim: Simulator, direction: int, prox: int, samples: int = 50, **placement: Any) -> np.ndarray:
    """Place the robot at (Dir, Prox) from wall 0 and take ``samples`` readings, 100 ms apart.

    ``placement`` goes to the simulator's ``place_at_location`` (``along``, ``bearing_offset``,
    ``distance_offset``...).

    :param sim: the simulator (its arena's wall 0 is the one placed against).
    :param direction: the Dir sector of the wall, as the robot sees it.
    :param prox: the Prox distance bin.
    :param samples: the readings to take.
    :returns: an int array (samples, 16) of proximity readings.
    :raises ValueError: if ``samples`` is less than 1.
    :raises PlacementError: if the robot cannot be placed there, or another obstacle makes the ground truth
        differ from the request.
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
    """:func:`record_placement` for every (Dir, Prox) pair: the supervised sensor-model data.

    :param sim: the simulator.
    :param samples: the readings per pair.
    :param directions: the Dir sectors.
    :param prox_values: the Prox bins.
    :returns: the readings, by (Dir, Prox).
    :raises PlacementError: if a pair cannot be placed.
    """
    return {(d, p): record_placement(sim, d, p, samples) for p in prox_values for d in directions}
