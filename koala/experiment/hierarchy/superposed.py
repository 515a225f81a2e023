"""The superposition of the proximity and light maps, and its behaviours measured against single-map ones.

``bprog.superpose`` gives the map P(Dir Prox) P(LightDir) P(Rot) ∏ P(Px_i | Dir Prox) ∏ P(Amb_i | LightDir)
P(Dir' Prox' | Rot Dir Prox) P(LightDir' | Rot LightDir), every term a question to its learned sub-map;
behaviours with joint goals then follow P(Rot | ...) ∝ P(Dir' Prox' | Rot Dir Prox) P(LightDir' | Rot LightDir).

Two measurements, each over seeded trials from the same starts for every behaviour compared:

* **reaching the lamp** (within ``reach_m``) before a time limit, from the west of the arena with the box
  between the robot and the lamp: time to reach it, success rate (95% Wilson interval), collisions per minute;
* **following walls with the light on the left**: the fraction of steps near a wall (true Prox 1 or 2) with the
  lamp on the robot's left (true LightDir in -5..-1), and collisions per minute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

import bprog

from koala.behaviours.policy import BehaviourPolicy
from koala.behaviours.spec import Behaviour
from koala.errors import PlacementError
from koala.sim import Simulator
from koala.sim.profile import IDEAL, SimProfile
from koala.experiment.hierarchy.light import ReadingAmbient, lamp_arena, lamp_distance, observe_light
from koala.experiment.results import LampSummary, WallLightSummary
from koala.experiment.trials import run_policy, wilson

def superpose_maps(proximity: bprog.Program, light: bprog.Program) -> bprog.Program:
    """The two maps share only Rot (Dir and LightDir are distinct names), so no renaming is needed."""
    return bprog.superpose(proximity, light, name="koala_proximity_light")


@dataclass(frozen=True)
class Contender:
    """A behaviour and the map it runs on."""

    behaviour: Behaviour
    program: bprog.Program

    @property
    def name(self) -> str:
        return self.behaviour.name


def west_start(sim: Simulator, rng: np.random.Generator, tries: int = 200) -> None:
    """A random pose in the west of the room (x in 0.35..0.8 m), so the box lies between robot and lamp."""
    for _ in range(tries):
        x, y = rng.uniform(0.35, 0.8), rng.uniform(0.35, 1.65)
        try:
            sim.place(x, y, rng.uniform(-math.pi, math.pi))
        except PlacementError:
            continue
        return
    raise PlacementError(f"could not place the robot in the west of the arena in {tries} tries")


def run_trial(contender: Contender, steps: int, seed: int, stop_within: float | None = None,
              profile: SimProfile = IDEAL) -> dict[str, Any]:
    """One trial from the start drawn with ``seed`` (the same for every contender); the records as columns."""
    start_rng, run_rng = np.random.default_rng(seed).spawn(2)
    sim = profile.simulator(lamp_arena(), rng=np.random.default_rng(seed + 1))
    west_start(sim, start_rng)
    policy = ReadingAmbient(BehaviourPolicy(contender.behaviour, contender.program, run_rng))
    if stop_within is None:
        columns = run_policy(sim, policy, steps, observe=observe_light)
    else:
        columns = _run_until_lamp(sim, policy, steps, stop_within)
    return {"columns": columns, "collisions": int(sim.collisions), "steps": len(columns["x"])}


def _run_until_lamp(sim: Simulator, policy: ReadingAmbient, steps: int, within: float,
                    chunk: int = 20) -> dict[str, np.ndarray]:
    """Run in chunks of ``chunk`` steps until the lamp is within ``within`` metres (or ``steps`` are done)."""
    parts: list[dict[str, np.ndarray]] = []
    done = 0
    while done < steps:
        n = min(chunk, steps - done)
        parts.append(run_policy(sim, policy, n, observe=observe_light))
        done += n
        if np.min(parts[-1]["lamp_distance"]) < within or lamp_distance(sim) < within:
            break
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def lamp_trials(contenders: list[Contender], trials: int, steps: int, reach_m: float, seed: int,
                profile: SimProfile = IDEAL) -> tuple[dict[str, LampSummary], dict[str, list[np.ndarray]]]:
    """Time to reach the lamp, success before ``steps``, collisions per minute; and each trial's path."""
    seeds = [seed + 1000 * k for k in range(trials)]
    summary: dict[str, LampSummary] = {}
    paths: dict[str, list[np.ndarray]] = {}
    for contender in contenders:
        times, distances, collisions, minutes = [], [], 0, 0.0
        paths[contender.name] = []
        for s in seeds:
            run = run_trial(contender, steps, s, stop_within=reach_m, profile=profile)
            cols = run["columns"]
            hits = np.flatnonzero(cols["lamp_distance"] < reach_m)
            times.append(None if hits.size == 0 else float(hits[0]) * 0.1)
            distances.append(float(np.mean(cols["lamp_distance"])))
            collisions += run["collisions"]
            minutes += run["steps"] * 0.1 / 60
            paths[contender.name].append(np.stack([cols["x"], cols["y"]], axis=1))
        summary[contender.name] = _lamp_summary(times, collisions, minutes, steps, float(np.mean(distances)))
    return summary, paths


def _lamp_summary(times: list[float | None], collisions: int, minutes: float, steps: int,
                  mean_distance: float) -> LampSummary:
    reached = [t for t in times if t is not None]
    n = len(times)
    low, high = wilson(len(reached), n)
    return LampSummary(trials=n, success=len(reached) / n if n else 0.0, ci95=(low, high),
                       median_seconds_to_lamp=float(np.median(reached)) if reached else None,
                       mean_seconds_to_lamp=float(np.mean(reached)) if reached else None,
                       time_limit_s=steps * 0.1, collisions=collisions,
                       collisions_per_min=collisions / minutes if minutes else 0.0, seconds_to_lamp=tuple(times),
                       mean_lamp_distance_m=mean_distance)


def wall_light_trials(contenders: list[Contender], trials: int, steps: int, seed: int,
                      profile: SimProfile = IDEAL) -> tuple[dict[str, WallLightSummary], dict[str, np.ndarray]]:
    """Fraction of steps near a wall with the light on the left, collisions per minute; one path each."""
    seeds = [seed + 1000 * k for k in range(trials)]
    summary: dict[str, WallLightSummary] = {}
    paths: dict[str, np.ndarray] = {}
    for contender in contenders:
        near_left, near, left, collisions = [], [], [], 0
        for s in seeds:
            run = run_trial(contender, steps, s, profile=profile)
            cols = run["columns"]
            wall = cols["prox"] >= 1
            light_left = (cols["light_dir"] <= -1) & (cols["light_dir"] >= -5)
            near_left.append(float(np.mean(wall & light_left)))
            near.append(float(np.mean(wall)))
            left.append(float(np.mean(light_left)))
            collisions += run["collisions"]
            paths.setdefault(contender.name, np.stack([cols["x"], cols["y"]], axis=1))
        minutes = trials * steps * 0.1 / 60
        summary[contender.name] = WallLightSummary(
            trials=trials, minutes=minutes, near_wall_light_left=float(np.mean(near_left)),
            near_wall=float(np.mean(near)), light_left=float(np.mean(left)),
            collisions=collisions, collisions_per_min=collisions / minutes if minutes else 0.0)
    return summary, paths
