"""The light map (seed paper, Section V-B): data gathered during the learned obstacle avoidance, then learning.

The robot runs the obstacle avoidance of the learned proximity map in a lamp
room with a box obstacle, reading its 16 ambient sensors at every 100 ms
step; the simulator's true light direction (LightDir, the lamp's bearing in
the same 12 sectors as Dir) is recorded beside them. The sensor terms
P(Amb_i | LightDir) are learned *supervised* from that ground truth, as the
paper's proximity sensor terms are from supervised placements; the robot
then localises LightDir with them, and the prediction term
P(LightDir' | LightDir Rot) is learned from the localised series with a
short lag (obstacle avoidance redraws Rot every step, so a long lag with
"the same Rot over the span" leaves few records; phase 5 counts them for
every lag it tries, :data:`koala.experiment.hierarchy.run.LAG_CHOICES`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

import bprog
from bprog import Data, lagged, learn

from koala.control import Action, Readings
from koala.behaviours.policy import BehaviourPolicy
from koala.behaviours.spec import Behaviour
from koala.errors import ArenaError
from koala.sim import Arena, Box, Light, Simulator
from koala.sim.profile import IDEAL, SimProfile
from koala.sim.location import clockwise_bearing, dir_of_bearing
from koala.experiment.results import LightLocalisation
from koala.experiment.sensor import draw_rows
from koala.experiment.trials import random_start, run_policy

AMBIENT = tuple(f"Amb{i}" for i in range(16))
LIGHT_VALUES = tuple(range(-5, 7))
# The simulated lamp is a point the robot can drive over; within this distance its body hides the lamp from every
# (outward-facing) sensor and all read dark, which no real lamp allows. Such records are left out of learning.
UNDER_LAMP_M = 0.2


BOX = Box((1.45, 1.0), (0.3, 0.3))
# Lamp positions for the light-map data: the room's interior and near each wall. Obstacle avoidance circles the
# room one way round, so a lamp inside its loop is always on the same side; lamps near the walls show the other.
DATA_LAMPS = ((2.25, 1.0), (2.9, 1.0), (1.5, 0.1), (0.1, 1.0), (1.5, 1.9), (0.75, 1.0))


def lamp_arena(lamp: tuple[float, float] = (2.25, 1.0)) -> Arena:
    """The hierarchy's arena: the 3 x 2 m lamp room with a 0.3 m box at (1.45, 1.0), west of the default lamp."""
    return Arena.lamp_room(lamp=Light(lamp)).with_boxes(BOX)


def lamp_of(sim: Simulator) -> Light:
    if not sim.arena.lights:
        raise ArenaError("the arena has no lamp: the light direction is undefined")
    return sim.arena.lights[0]


def light_dir(sim: Simulator) -> int:
    """The true LightDir: the first lamp's bearing from the heading, clockwise positive, in 12 sectors."""
    x, y, heading = sim.pose
    lx, ly = lamp_of(sim).position
    return dir_of_bearing(clockwise_bearing(heading, lx - x, ly - y))


def lamp_distance(sim: Simulator) -> float:
    x, y, _ = sim.pose
    return float(math.dist((x, y), lamp_of(sim).position))


def observe_light(sim: Simulator) -> dict[str, Any]:
    """Extra columns for ``run_policy(..., observe=...)``: the true light direction and the lamp's distance."""
    return {"light_dir": light_dir(sim), "lamp_distance": lamp_distance(sim)}


class ReadingAmbient:
    """Wraps a behaviour policy so that the loop reads (and records) the ambient sensors too.

    A goal variable that a rule leaves free is logged as NaN, so that every record has the same columns.
    """

    needs_ambient = True

    def __init__(self, inner: BehaviourPolicy) -> None:
        self.inner = inner
        self._goal_keys = tuple(f"goal_{name.lower()}" for name in inner.goal_vars)

    def __call__(self, readings: Readings, t: float) -> Action:
        action = self.inner(readings, t)
        info = dict(action.info)
        for key in self._goal_keys:
            info.setdefault(key, math.nan)
        return Action(action.left, action.right, info)


def gather_light_data(proximity: bprog.Program, avoidance: Behaviour, steps: int, runs: int,
                      rng: np.random.Generator, lamps: tuple[tuple[float, float], ...] = DATA_LAMPS,
                      profile: SimProfile = IDEAL) -> dict[str, np.ndarray]:
    """``runs`` runs of ``steps`` steps of the learned obstacle avoidance, from random starts.

    Run k has its lamp at ``lamps[k % len(lamps)]``. Columns: the records (``amb0``.., ``rot``, ground truth,
    ``light_dir``, ``lamp_distance``) and ``run``.
    """
    parts = []
    for run in range(runs):
        sim = profile.simulator(lamp_arena(lamps[run % len(lamps)]), rng=rng.spawn(1)[0])
        random_start(sim, rng)
        policy = ReadingAmbient(BehaviourPolicy(avoidance, proximity, rng))
        columns = run_policy(sim, policy, steps, observe=observe_light)
        columns["run"] = np.full(steps, run)
        parts.append(columns)
    return {name: np.concatenate([p[name] for p in parts]) for name in parts[0]}


def ambient_of(columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {name: columns[f"amb{i}"].astype(np.int64) for i, name in enumerate(AMBIENT)}


def learn_light_sensors(program: bprog.Program, columns: dict[str, np.ndarray]) -> bprog.Program:
    """P(Amb_i | LightDir) from the ground-truth light direction (supervised), records under the lamp left out."""
    keep = columns["lamp_distance"] >= UNDER_LAMP_M
    columns = {k: v[keep] for k, v in columns.items()}
    data = {"LightDir": columns["light_dir"].astype(np.int64), **ambient_of(columns)}
    return learn(program, data, terms=list(AMBIENT))


def localise_light(program: bprog.Program, columns: dict[str, np.ndarray], rng: np.random.Generator,
                   mode: str = "draw") -> np.ndarray:
    """LightDir for each record, drawn from P(LightDir | Amb0..Amb15) (or its best value)."""
    probs = program.question(["LightDir"], list(AMBIENT)).batch(ambient_of(columns))
    index = probs.argmax(axis=1) if mode == "best" else draw_rows(probs, rng)
    return np.array(LIGHT_VALUES)[index]


def light_series(localised: np.ndarray, columns: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return {"LightDir": localised, "Rot": columns["rot"].astype(np.int64), "run": columns["run"]}


def light_records(series: dict[str, np.ndarray], lag: int) -> Data:
    """(LightDir, Rot, LightDir_next) records ``lag`` samples apart, same Rot over the span, never across runs."""
    return lagged(series, ["LightDir"], ["Rot"], lag=lag, segment="run")


def learn_light_prediction(program: bprog.Program, records: Data) -> bprog.Program:
    return learn(program, records, terms=["LightDir_next"])


def localisation_accuracy(estimated: np.ndarray, truth: np.ndarray) -> LightLocalisation:
    off = np.abs(((estimated - truth + 6) % 12) - 6)
    return LightLocalisation(accuracy=float(np.mean(off == 0)), within_one=float(np.mean(off <= 1)),
                             samples=int(len(truth)))
