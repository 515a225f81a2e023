"""The abstraction over maps of three parts of the arena, and an abstract behaviour that reaches a chosen part.

Places (ground truth, used only to label data and to judge): **lamp** (the lamp within ``LAMP_M``), **wall**
(otherwise, an obstacle nearer than 0.395 m: Prox 1 or 2), **open** (neither). Each place's sub-map is the
proximity-and-light map learned from that place's data (supervised, like the paper's placements); the
abstraction ``specs/koala/hierarchy/places.yaml`` keeps the sub-maps' shared location variables latent, so that
P(Place | Px Amb) ∝ P_Place(Px Amb) is computed exactly by variable elimination (the 32 readings' joint cannot
be tabulated, which ``bprog.abstract`` would need).

Its prediction term P(Place' | Behaviour Place) is counted from *abstract exploration*: from random starts the
robot runs a uniformly drawn sub-map behaviour for ``place_run_steps`` (10 s), localises its place before and
after (the robot's own localisation, as in the paper's learning), and so on. The abstract behaviour to a target
place then localises the place, asks P(Behaviour | Place, Place' = target), runs the best behaviour for the
fixed time, and repeats until it believes it is there; it succeeds if the ground truth agrees.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

import bprog
from bprog import learn

from koala.behaviours.policy import BehaviourPolicy
from koala.behaviours.spec import Behaviour, load_behaviour
from koala.sim import Simulator
from koala.sim.profile import IDEAL, SimProfile
from koala.experiment.config import SPECS, ExperimentConfig
from koala.experiment.hierarchy.light import AMBIENT, UNDER_LAMP_M, ReadingAmbient, lamp_arena, lamp_distance, observe_light
from koala.experiment.hierarchy.superposed import west_start
from koala.experiment.results import Abstraction, AbstractTrials, PlaceLocalisation
from koala.experiment.sensor import SENSORS
from koala.experiment.trials import random_start, run_policy, wilson

PLACES_SPEC = SPECS / "hierarchy" / "places.yaml"
PLACES = ("lamp", "wall", "open")
LAMP_M = 0.5
PERCEPTION = SENSORS + AMBIENT


def place_of(lamp_m: float, prox: int) -> str:
    """The true place of a pose: near the lamp first, then near a wall, else in the open."""
    return "lamp" if lamp_m < LAMP_M else "wall" if prox >= 1 else "open"


def place_labels(columns: Mapping[str, np.ndarray]) -> np.ndarray:
    return np.array([place_of(float(d), int(p)) for d, p in zip(columns["lamp_distance"], columns["prox"])])


def learn_place_sensors(program: bprog.Program, columns: Mapping[str, np.ndarray]) -> bprog.Program:
    """Every sub-map's terms from its place's records, with the true Dir, Prox, LightDir as labels."""
    keep = np.asarray(columns["lamp_distance"]) >= UNDER_LAMP_M
    columns = {k: np.asarray(v)[keep] for k, v in columns.items()}
    data = {"Place": place_labels(columns), "Dir": columns["dir"].astype(np.int64),
            "Prox": columns["prox"].astype(np.int64), "LightDir": columns["light_dir"].astype(np.int64)}
    data.update({f"Px{i}": columns[f"px{i}"].astype(np.int64) for i in range(16)})
    data.update({f"Amb{i}": columns[f"amb{i}"].astype(np.int64) for i in range(16)})
    terms = ["Dir", "LightDir", *PERCEPTION]
    return learn(program, data, terms=terms)


class PlaceLocaliser:
    """P(Place | Px0..15 Amb0..15), compiled once; the best place of the simulator's current readings."""

    def __init__(self, program: bprog.Program) -> None:
        self.question = program.question(["Place"], list(PERCEPTION))

    def probs(self, sim: Simulator) -> np.ndarray:
        values = [*map(int, sim.read_proximity()), *map(int, sim.read_ambient())]
        return self.question(None, **dict(zip(PERCEPTION, values))).probs

    def __call__(self, sim: Simulator) -> str:
        return PLACES[int(np.argmax(self.probs(sim)))]


def accuracy(localiser: PlaceLocaliser, columns: Mapping[str, np.ndarray]) -> PlaceLocalisation:
    """Localisation of the place on recorded readings against the true place (a confusion matrix)."""
    batch = {f"Px{i}": columns[f"px{i}"].astype(np.int64) for i in range(16)}
    batch.update({f"Amb{i}": columns[f"amb{i}"].astype(np.int64) for i in range(16)})
    best = np.array(PLACES)[localiser.question.batch(batch).argmax(axis=1)]
    truth = place_labels(columns)
    matrix = tuple(tuple(int(np.sum((truth == t) & (best == e))) for e in PLACES) for t in PLACES)
    return PlaceLocalisation(accuracy=float(np.mean(best == truth)), matrix=matrix, places=PLACES,
                             samples=int(len(truth)))


class Executor:
    """Runs an abstract action: the named sub-map behaviour on its map, for a fixed number of steps."""

    def __init__(self, behaviours: Mapping[str, tuple[Behaviour, bprog.Program]], steps: int,
                 profile: SimProfile = IDEAL) -> None:
        self.behaviours, self.steps, self.profile = behaviours, steps, profile

    def run(self, sim: Simulator, name: str, rng: np.random.Generator) -> dict[str, np.ndarray]:
        behaviour, program = self.behaviours[name]
        return run_policy(sim, ReadingAmbient(BehaviourPolicy(behaviour, program, rng)), self.steps, observe=observe_light)


def explore_places(executor: Executor, localiser: PlaceLocaliser, runs: int, per_run: int,
                   rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Transitions (Place, Behaviour, Place_next) from abstract exploration: uniform behaviours, fixed time each."""
    names = list(executor.behaviours)
    rows: list[tuple[str, str, str, str, str]] = []
    for _ in range(runs):
        sim = executor.profile.simulator(lamp_arena(), rng=rng.spawn(1)[0])
        random_start(sim, rng)
        here = localiser(sim)
        truth = place_of(lamp_distance(sim), sim.ground_truth().prox)
        for _ in range(per_run):
            name = names[int(rng.integers(len(names)))]
            executor.run(sim, name, rng)
            there = localiser(sim)
            truth_there = place_of(lamp_distance(sim), sim.ground_truth().prox)
            rows.append((here, name, there, truth, truth_there))
            here, truth = there, truth_there
    table = np.array(rows, dtype=object).reshape(-1, 5)
    return {"Place": table[:, 0].astype(str), "Behaviour": table[:, 1].astype(str),
            "Place_next": table[:, 2].astype(str), "true_place": table[:, 3].astype(str),
            "true_place_next": table[:, 4].astype(str)}


@dataclass(frozen=True)
class PlaceTrial:
    """One trial of the abstract behaviour: the places localised, the behaviours run, where it really ended."""

    places: tuple[str, ...]
    behaviours: tuple[str, ...]
    believed: bool  # the robot localises itself at the target
    success: bool  # and the ground truth agrees
    true_end: str
    abstract_steps: int
    collisions: int
    path: np.ndarray  # the true (x, y), (steps, 2)


def reach_place(program: bprog.Program, executor: Executor, localiser: PlaceLocaliser, target: str,
                max_steps: int, seed: int, choose: str = "best") -> PlaceTrial:
    """One trial of the abstract behaviour to ``target`` from a west start (``choose``: best, or uniform)."""
    start_rng, run_rng = np.random.default_rng(seed).spawn(2)
    sim = executor.profile.simulator(lamp_arena(), rng=np.random.default_rng(seed + 1))
    west_start(sim, start_rng)
    question = program.question(["Behaviour"], ["Place", "Place_next"])
    names = list(program.variable("Behaviour").values)
    chosen: list[str] = []
    places, path = [localiser(sim)], [np.array([sim.pose[:2]])]
    while places[-1] != target and len(chosen) < max_steps:
        if choose == "best":
            name = str(question(Place=places[-1], Place_next=target).best())
        else:
            name = names[int(run_rng.integers(len(names)))]
        cols = executor.run(sim, name, run_rng)
        chosen.append(name)
        path.append(np.stack([cols["x"], cols["y"]], axis=1))
        places.append(localiser(sim))
    true_end = place_of(lamp_distance(sim), sim.ground_truth().prox)
    believed = places[-1] == target
    return PlaceTrial(places=tuple(places), behaviours=tuple(chosen), believed=believed,
                      success=believed and true_end == target, true_end=true_end, abstract_steps=len(chosen),
                      collisions=int(sim.collisions), path=np.concatenate(path))


def run_abstraction(config: ExperimentConfig, proximity: bprog.Program, light: bprog.Program,
                    both: bprog.Program, rng: np.random.Generator, data: Mapping[str, np.ndarray]
                    ) -> tuple[Abstraction, dict[str, list[PlaceTrial]]]:
    """Learn the places map, count its transitions, run the abstract behaviour to the lamp; results and trials.

    ``data`` are the light map's recorded columns (readings, ground truth): the places' sub-maps learn from them.
    """
    sensed = learn_place_sensors(bprog.load(PLACES_SPEC), data)
    localiser = PlaceLocaliser(sensed)
    maps = {"obstacle_avoidance": proximity, "wall_following_right": proximity, "phototaxis_avoiding": both,
            "photophobia": light}
    executor = Executor({n: (load_behaviour(config.behaviours / f"{n}.yaml"), p) for n, p in maps.items()},
                        config.place_run_steps, config.profile)
    transitions = explore_places(executor, localiser, config.place_runs, config.place_steps_per_run, rng)
    learned = learn(sensed, {k: transitions[k] for k in ("Place", "Behaviour", "Place_next")}, terms=["Place_next"])
    seed = int(rng.integers(1 << 30))
    trials = {kind: [reach_place(learned, executor, localiser, "lamp", config.abstract_steps, seed + 1000 * k, kind)
                     for k in range(config.abstract_trials)] for kind in ("best", "uniform")}
    results = Abstraction(
        places=PLACES, lamp_m=LAMP_M, localisation=accuracy(localiser, data),
        transitions=len(transitions["Place"]), seconds_per_abstract_step=config.place_run_steps * 0.1,
        transition_localisation_agreement=float(np.mean(transitions["Place_next"] == transitions["true_place_next"])),
        prediction=_prediction_table(learned),
        choice_for_lamp={p: str(learned.question(["Behaviour"], ["Place", "Place_next"])(
            Place=p, Place_next="lamp").best()) for p in PLACES},
        reach_lamp={kind: _trial_summary(runs) for kind, runs in trials.items()},
    )
    return results, trials


def _prediction_table(program: bprog.Program) -> dict[str, dict[str, tuple[float, ...]]]:
    question = program.question(["Place_next"], ["Behaviour", "Place"])
    return {b: {p: tuple(question(Behaviour=b, Place=p).probs.tolist()) for p in PLACES}
            for b in program.variable("Behaviour").values}


def _trial_summary(runs: list[PlaceTrial]) -> AbstractTrials:
    n = len(runs)
    wins = sum(r.success for r in runs)
    low, high = wilson(wins, n)
    steps = [r.abstract_steps for r in runs if r.success]
    return AbstractTrials(trials=n, success=wins / n if n else 0.0, ci95=(low, high),
                          believed=sum(r.believed for r in runs) / n if n else 0.0,
                          median_abstract_steps=float(np.median(steps)) if steps else None,
                          collisions=sum(r.collisions for r in runs),
                          sequences=tuple(" ".join(r.places) for r in runs)[:10])
