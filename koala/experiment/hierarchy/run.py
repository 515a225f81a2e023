"""Phase 5 as one function: learn the light map, superpose, measure, abstract; results and figure data."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

import bprog

from koala.behaviours.spec import Behaviour, load_behaviour
from koala.experiment.config import ExperimentConfig
from koala.experiment.hierarchy import light as lt
from koala.experiment.hierarchy.places import PlaceTrial, run_abstraction
from koala.experiment.hierarchy.superposed import Contender, lamp_trials, superpose_maps, wall_light_trials
from koala.experiment.results import Hierarchy, LagQuality, LightMapSummary, Superposition

LAG_CHOICES = (1, 2, 3, 5, 9)


@dataclass(frozen=True)
class HierarchyRuns:
    """What the hierarchy's figures draw: the trials' paths, by behaviour (and by choice for the abstraction)."""

    lamp_paths: dict[str, list[np.ndarray]]
    wall_paths: dict[str, np.ndarray]
    abstract_trials: dict[str, list[PlaceTrial]]  # best, uniform


def run_hierarchy(config: ExperimentConfig, proximity: bprog.Program, rng: np.random.Generator,
                  learned_dir: Path | None = None) -> tuple[Hierarchy, HierarchyRuns]:
    """The hierarchy's results and figure data; saves the learned maps to ``learned_dir``."""
    behaviour = lambda name: load_behaviour(config.behaviours / f"{name}.yaml")  # noqa: E731
    light, light_info, columns = learn_light_map(config, proximity, behaviour("obstacle_avoidance"), rng)
    both = superpose_maps(proximity, light)
    saved = _save(light, both, learned_dir, config)
    seed = int(rng.integers(1 << 30))
    lamp = [Contender(behaviour("phototaxis"), light), Contender(behaviour("photophobia"), light),
            Contender(behaviour("obstacle_avoidance"), proximity), Contender(behaviour("phototaxis_avoiding"), both)]
    lamp_summary, lamp_paths = lamp_trials(lamp, config.lamp_trials, config.lamp_steps, config.lamp_reach_m, seed,
                                           config.profile)
    walls = [Contender(behaviour("wall_following_right"), proximity),
             Contender(behaviour("wall_following_left"), proximity),
             Contender(behaviour("wall_following_light_left"), both)]
    wall_summary, wall_paths = wall_light_trials(walls, config.wall_light_trials, config.wall_light_steps, seed,
                                                 config.profile)
    superposition = Superposition(light_map=light_info, saved=saved, reach_lamp=lamp_summary,
                                  reach_m=config.lamp_reach_m, wall_light_left=wall_summary,
                                  variables=tuple(both.variables), terms=len(both.terms))
    abstraction, abstract_trials = run_abstraction(config, proximity, light, both, rng, data=columns)
    return Hierarchy(superposition, abstraction), HierarchyRuns(lamp_paths, wall_paths, abstract_trials)


def learn_light_map(config: ExperimentConfig, proximity: bprog.Program, avoidance: Behaviour,
                    rng: np.random.Generator) -> tuple[bprog.Program, LightMapSummary, dict[str, np.ndarray]]:
    """Gather data during obstacle avoidance, learn the sensor terms (supervised) and the prediction term.

    Returns the learned map, its summary and the recorded columns.
    """
    columns = lt.gather_light_data(proximity, avoidance, config.light_steps, config.light_runs, rng,
                                   profile=config.profile)
    sensed = lt.learn_light_sensors(bprog.load(config.light_spec), columns)
    localised = lt.localise_light(sensed, columns, rng, config.localise)
    series = lt.light_series(localised, columns)
    lags = {}
    for lag in LAG_CHOICES:
        records = lt.light_records(series, lag)
        quality = phototaxis_agreement(lt.learn_light_prediction(sensed, records)) if records.rows else None
        lags[str(lag)] = LagQuality(records=records.rows, phototaxis_agreement=quality)
    learned = lt.learn_light_prediction(sensed, lt.light_records(series, config.light_lag))
    truth = columns["light_dir"].astype(int)
    info = LightMapSummary(
        samples=int(len(truth)), runs=config.light_runs, minutes=len(truth) * 0.1 / 60,
        collisions_during_data=int(sum(columns["collisions"][columns["run"] == r][-1]
                                       for r in range(config.light_runs))),
        light_dir_counts=tuple(np.bincount(truth + 5, minlength=12).tolist()),
        localisation=lt.localisation_accuracy(localised, truth),
        lag=config.light_lag, lags=lags,
        phototaxis_agreement=phototaxis_agreement(learned),
        answers=light_answers(learned),
    )
    return learned, info, columns


def phototaxis_agreement(program: bprog.Program) -> float:
    """Mean over LightDir = d (d not 0 or 6) of P(Rot = sign(d) | LightDir = d, LightDir' = 0): turning towards it."""
    question = program.question(["Rot"], ["LightDir", "LightDir_next"])
    rots = list(program.variable("Rot").values)
    probs = [question(LightDir=d, LightDir_next=0).probs[rots.index(1 if d > 0 else -1)]
             for d in range(-5, 6) if d != 0]
    return float(np.mean(probs))


def light_answers(program: bprog.Program) -> dict[str, tuple[float, ...]]:
    """P(Rot | LightDir LightDir') for a few cases the report shows."""
    question = program.question(["Rot"], ["LightDir", "LightDir_next"])
    cases = {"ahead_to_ahead": (0, 0), "right_to_ahead": (2, 0), "left_to_ahead": (-2, 0), "ahead_to_behind": (0, 6)}
    return {name: tuple(question(LightDir=d, LightDir_next=g).probs.tolist()) for name, (d, g) in cases.items()}


def _save(light: bprog.Program, both: bprog.Program, folder: Path | None, config: ExperimentConfig) -> dict[str, str]:
    """The learned light map, and the superposition as a compose spec over the learned maps' files.

    Saving the superposition with its terms inlined writes sixteen 1024 x 36 tables (slow, megabytes); beside the
    learned proximity map (saved by phase 3) a two-line compose spec loads to the same program.
    """
    if folder is None:
        return {}
    light.save(folder / "light_map.yaml", header=(
        f"The Koala light map learned by `koala reproduce` (seed {config.seed}): sensor terms from the true "
        f"LightDir (supervised), prediction term from the localised series with a lag of {config.light_lag}."))
    saved = {"light_map": "learned/light_map.yaml"}
    if (folder / "proximity_map.yaml").exists():
        bprog.atomic_write(folder / "superposition.yaml", SUPERPOSITION_SPEC)
        saved["superposition"] = "learned/superposition.yaml"
    return saved


SUPERPOSITION_SPEC = """\
# The superposition of the learned proximity and light maps (docs/operators.md), written by `koala reproduce`.
program: koala_proximity_light
compose:
  superposition: [proximity_map.yaml, light_map.yaml]
"""
