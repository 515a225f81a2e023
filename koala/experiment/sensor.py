"""Phase 1: the supervised sensor model P(Px_i | Dir Prox) and localisation (Section III-B).

The robot is placed at every (Dir, Prox) location in front of a wall and 50
readings of its 16 proximity sensors are recorded; each sensor term is a
Gaussian learned from them. Localisation draws (Dir, Prox) from
P(Dir Prox | Px0 .. Px15) at every step, directly from the readings.
"""

from __future__ import annotations

import math

import numpy as np

import bprog
from bprog import learn

from koala.errors import PlacementError
from koala.sim import DIR_VALUES, PROX_VALUES, Arena
from koala.experiment.config import ExperimentConfig
from koala.experiment.results import Localisation

SENSORS = tuple(f"Px{i}" for i in range(16))
LOCATIONS = tuple((d, p) for d in DIR_VALUES for p in PROX_VALUES)  # row-major as the map's P(Dir Prox)


def record_sensor_data(config: ExperimentConfig, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Columns Dir, Prox, Px0..Px15: ``samples_per_placement`` readings for every location."""
    sim = config.profile.simulator(Arena.single_wall(), rng=rng.spawn(1)[0])
    rows: list[list[int]] = []
    for prox in PROX_VALUES:
        for direction in DIR_VALUES:
            taken = 0
            while taken < config.samples_per_placement:
                bearing = math.radians(rng.uniform(-config.placement_jitter_deg, config.placement_jitter_deg))
                distance = rng.uniform(-config.placement_jitter_m, config.placement_jitter_m)
                try:
                    truth = sim.place_at_location(direction, prox, bearing_offset=bearing, distance_offset=distance)
                except PlacementError:
                    continue
                if (truth.dir, truth.prox) != (direction, prox):
                    continue  # a jittered pose that fell into the neighbouring cell
                sim.advance()
                rows.append([direction, prox, *map(int, sim.read_proximity())])
                taken += 1
    table = np.array(rows, dtype=np.int64)
    columns = {"Dir": table[:, 0], "Prox": table[:, 1]}
    columns.update({name: table[:, 2 + i] for i, name in enumerate(SENSORS)})
    return columns


def learn_sensor_model(program: bprog.Program, data: dict[str, np.ndarray]) -> bprog.Program:
    """The map with its 16 sensor terms learned from supervised data."""
    return learn(program, data, terms=list(SENSORS))


def localisation_question(program: bprog.Program) -> bprog.Question:
    return program.question(["Dir", "Prox"], list(SENSORS))


def localise(program: bprog.Program, readings: np.ndarray, rng: np.random.Generator, mode: str = "draw"
             ) -> tuple[np.ndarray, np.ndarray]:
    """(Dir, Prox) for each row of readings (N, 16): drawn from the posterior, or its best value."""
    probs = localisation_question(program).batch({name: readings[:, i] for i, name in enumerate(SENSORS)})
    if mode == "best":
        index = probs.argmax(axis=1)
    else:
        index = draw_rows(probs, rng)
    locations = np.array(LOCATIONS)
    return locations[index, 0], locations[index, 1]


def draw_rows(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One index drawn from each row of a (N, K) array of distributions."""
    cumulative = np.cumsum(probs, axis=1)
    u = rng.random(len(probs))[:, None] * cumulative[:, -1:]
    return np.minimum((cumulative < u).sum(axis=1), probs.shape[1] - 1)


def confusion(true_dir, true_prox, est_dir, est_prox) -> Localisation:
    """Confusion matrices of Dir (12 x 12) and Prox (3 x 3), rows = truth, and the accuracies."""
    dirs = list(DIR_VALUES)
    cd = np.zeros((12, 12), dtype=int)
    cp = np.zeros((3, 3), dtype=int)
    np.add.at(cd, (np.searchsorted(dirs, true_dir), np.searchsorted(dirs, est_dir)), 1)
    np.add.at(cp, (np.asarray(true_prox), np.asarray(est_prox)), 1)
    both = float(np.mean((np.asarray(true_dir) == est_dir) & (np.asarray(true_prox) == est_prox)))
    near = np.abs(((np.asarray(est_dir) - np.asarray(true_dir) + 6) % 12) - 6) <= 1
    return Localisation(
        accuracy=both,
        dir_accuracy=float(np.trace(cd) / cd.sum()),
        prox_accuracy=float(np.trace(cp) / cp.sum()),
        dir_within_one=float(np.mean(near)),
        dir_matrix=tuple(map(tuple, cd.tolist())),
        prox_matrix=tuple(map(tuple, cp.tolist())),
        samples=int(cd.sum()),
    )
