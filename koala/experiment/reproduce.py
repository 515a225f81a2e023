"""``koala reproduce``: every phase of the experiment, then the report.

Results go to ``OUT/results.json`` and ``OUT/report.md`` with PNG figures;
the data recorded go to ``OUT/data/`` and the learned maps to
``OUT/learned/`` so that ``bprog ask`` and the REPL can question them.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

import bprog
from bprog.learn import find_term

from koala.behaviour import load_behaviour
from koala.progress import Progress
from koala.recording import CsvRecorder
from koala.experiment.config import ExperimentConfig
from koala.experiment.exploration import coverage, learning_series, run_exploration
from koala.experiment.prediction import learn_prediction, paper_literal, records_for, unchanged_fraction
from koala.experiment.sensor import learn_sensor_model, record_sensor_data
from koala.experiment.trials import run_behaviour, turn_to_goal, wilson

BEHAVIOURS = ("obstacle_avoidance", "wall_following_right", "wall_following_left", "ball_pushing",
              "ball_avoidance", "ball_orbiting")


def reproduce(config: ExperimentConfig, out: Path, progress: bool | None = None) -> dict[str, Any]:
    """Run the experiment; write results.json, report.md, figures, data and learned maps under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    for sub in ("data", "learned", "figures"):
        (out / sub).mkdir(exist_ok=True)
    rng = np.random.default_rng(config.seed)
    started = time.perf_counter()
    results: dict[str, Any] = {"config": _config_json(config)}
    bar = lambda label, total: Progress(label, total, enabled=progress)  # noqa: E731

    # 1. Sensor model, supervised.
    with bar("sensor model", 1):
        sensor_data = record_sensor_data(config, rng)
        _write_csv(out / "data" / "sensor_placements.csv", sensor_data)
        maps = {"plain": bprog.load(config.map_spec), "circular": bprog.load(config.circular_map_spec)}
        sensed = {kind: learn_sensor_model(prog, sensor_data) for kind, prog in maps.items()}

    # 2. Random exploration, localised as the robot does.
    with bar("random exploration", 1):
        log = run_exploration(config, rng, out / "data" / "exploration.csv")
        series, confusion = learning_series(sensed["plain"], log, rng, config.localise)
        _write_csv(out / "data" / "exploration_series.csv", series)
    results["localisation"] = confusion
    results["localisation_accuracy"] = confusion["accuracy"]

    # 3. Prediction terms for every dt, and Fig. 7.
    learned: dict[str, dict[int, bprog.Program]] = {"plain": {}, "circular": {}}
    results["fig7"] = {}
    results["records"] = {}
    with bar("learning prediction terms", len(config.dts_ms)) as b:
        for dt in config.dts_ms:
            records = records_for(series, config.lag_of(dt))
            results["fig7"][str(dt)] = unchanged_fraction(records)
            results["records"][str(dt)] = records.rows
            for kind in learned:
                learned[kind][dt] = learn_prediction(sensed[kind], records)
            b.advance()
    main = {kind: learned[kind][config.main_dt_ms] for kind in learned}
    results["prediction_trimmed"] = {kind: _prediction_settings(program) for kind, program in main.items()}
    _save_maps(main, out / "learned", config)

    # 4a. Turn to a goal, for every dt, plain and circular Dir; at the main dt also with the paper's literal
    # estimator (a covariance per cell, no trimming), to show what the specs' tied covariance and trim change.
    turn = load_behaviour(config.behaviours / "turn_to_goal.yaml")
    results["turn_to_goal"], results["turn_to_goal_circular"], results["turn_to_goal_literal"] = {}, {}, {}
    trial_seed = rng.integers(1 << 62)
    main_records = records_for(series, config.lag_of(config.main_dt_ms))
    literal = {kind: learn_prediction(paper_literal(sensed[kind]), main_records) for kind in learned}
    with bar("turn to goal", 2 * len(config.dts_ms) + 2) as b:
        for dt in config.dts_ms:
            for kind, key in (("plain", "turn_to_goal"), ("circular", "turn_to_goal_circular")):
                outcomes = turn_to_goal(learned[kind][dt], turn, config.goals_per_dt, config.goal_period_steps,
                                        np.random.default_rng(trial_seed + dt))  # same goals for both maps
                results[key][str(dt)] = _goal_summary(outcomes)
                b.advance()
        for kind, program in literal.items():
            outcomes = turn_to_goal(program, turn, config.goals_per_dt, config.goal_period_steps,
                                    np.random.default_rng(trial_seed + config.main_dt_ms))
            results["turn_to_goal_literal"][kind] = {"dt_ms": config.main_dt_ms, **_goal_summary(outcomes)}
            b.advance()

    # 4b. Behaviours with translation, on the maps learned at the main dt (same start and seed for both).
    results["behaviours"], results["behaviours_circular"] = {}, {}
    runs: dict[str, dict[str, Any]] = {}
    with bar("behaviours", 2 * len(BEHAVIOURS)) as b:
        for name in BEHAVIOURS:
            behaviour = load_behaviour(config.behaviours / f"{name}.yaml")
            steps = config.ball_steps if name.startswith("ball") else config.behaviour_steps
            seed = rng.integers(1 << 62)
            with CsvRecorder(out / "data" / f"{name}.csv") as csv:
                run = run_behaviour(main["plain"], behaviour, steps, np.random.default_rng(seed), recorder=csv)
            runs[name] = run
            results["behaviours"][name] = _behaviour_summary(run)
            b.advance()
            circular = run_behaviour(main["circular"], behaviour, steps, np.random.default_rng(seed))
            results["behaviours_circular"][name] = _behaviour_summary(circular)
            b.advance()

    # 4c. Coverage of the sensorimotor space: random exploration vs obstacle avoidance.
    oa = runs["obstacle_avoidance"]["columns"]
    steps = min(config.coverage_steps, len(oa["rot"]))
    phase0 = series["phase"] == 0
    results["coverage"] = {
        "random": coverage(series["Dir"][phase0], series["Prox"][phase0], series["Rot"][phase0]),
        "random_all_phases": coverage(series["Dir"], series["Prox"], series["Rot"]),
        "obstacle_avoidance": coverage(oa["est_dir"][:steps], oa["est_prox"][:steps], oa["rot"][:steps]),
        "minutes": steps * 0.1 / 60,
    }
    # 5. The hierarchy (Section V-B): light map, superposition, abstraction.
    hierarchy_runs: dict[str, Any] = {}
    if config.hierarchy:
        from koala.experiment.hierarchy import run_hierarchy

        with bar("hierarchy of maps", 1):
            hierarchy, hierarchy_runs = run_hierarchy(config, main["plain"], rng, out / "learned")
        results.update(hierarchy)
    results["seconds"] = time.perf_counter() - started

    figures: dict[str, str] = {}
    if config.figures:
        from koala.experiment.figures import draw_figures

        with bar("figures", 1):
            figures = draw_figures(out / "figures", main, results, runs, config)
            if hierarchy_runs:
                from koala.experiment.figures import draw_hierarchy_figures

                figures.update(draw_hierarchy_figures(out / "figures", results, hierarchy_runs))
    results["figures"] = figures
    from koala.experiment.report import write_report

    bprog.atomic_write(out / "results.json", json.dumps(results, indent=2, default=_plain) + "\n")
    write_report(out / "report.md", results, config)
    return results


def _goal_summary(outcomes) -> dict[str, Any]:
    n = len(outcomes)
    held = sum(o.held for o in outcomes)
    reached = sum(o.reached for o in outcomes)
    low, high = wilson(held, n)
    times = [o.steps_to_reach for o in outcomes if o.reached]
    by_prox = {str(p): [o.held for o in outcomes if o.prox == p] for p in sorted({o.prox for o in outcomes
                                                                                   if o.prox is not None})}
    return {"success": held / n if n else 0.0, "goals": n, "ci95": [low, high], "reached": reached / n if n else 0.0,
            "median_seconds_to_reach": float(np.median(times)) * 0.1 if times else None,
            "success_by_prox": {p: sum(h) / len(h) for p, h in by_prox.items()},
            "failures": [[o.start, o.goal] for o in outcomes if not o.held][:20]}


def _prediction_settings(program: bprog.Program) -> dict[str, Any]:
    """How the prediction term was learned, and how many records its ``trim`` left out, of how many."""
    provenance = program.terms[find_term(program, "Dir_next")].provenance
    config = provenance.config
    return {"trimmed": provenance.trimmed, "records": int(provenance.cell_counts.sum()),
            "settings": config.describe(), "covariance": config.covariance, "trim": dict(config.trim),
            "unseen": config.unseen, "pool": list(config.pool)}


def _behaviour_summary(run: dict[str, Any]) -> dict[str, Any]:
    keys = ("minutes", "collisions", "collisions_per_min", "at_intended_location", "ball_pushed_m")
    return {k: run[k] for k in keys if k in run}


def _save_maps(main: dict[str, bprog.Program], folder: Path, config: ExperimentConfig) -> None:
    names = {"plain": "proximity_map.yaml", "circular": "proximity_map_circular.yaml"}
    for kind, program in main.items():
        program.save(folder / names[kind], header=(
            f"The Koala proximity map learned by `koala reproduce` (seed {config.seed}), dt = {config.main_dt_ms} ms.\n"
            "Sensor terms from data/sensor_placements.csv; prediction term from data/exploration_series.csv."))


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    names = list(columns)
    with CsvRecorder(path, names) as csv:
        for row in zip(*(columns[n].tolist() for n in names)):
            csv.write(dict(zip(names, row)))


def _config_json(config: ExperimentConfig) -> dict[str, Any]:
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items()}


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON: {type(value).__name__}")
