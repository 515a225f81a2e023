"""``koala reproduce``: every phase of the experiment, then the report.

Results go to ``OUT/results.json`` and ``OUT/report.md`` with PNG figures;
the data recorded go to ``OUT/data/`` and the learned maps to
``OUT/learned/`` so that ``bprog ask`` and the REPL can question them. Each
phase below is one function of the config and the run's generator, called in
a fixed order (the generator's draws, and so the results, depend on it); the
run's measures are gathered once into an
:class:`~koala.experiment.results.ExperimentResults`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

import bprog
from bprog.learn import find_term
from bprog.outputs import open_stream
from bprog.progress import Progress

from koala.behaviours.spec import load_behaviour
from koala.recording import CsvRecorder, Run
from koala.experiment.config import ExperimentConfig
from koala.experiment.exploration import coverage, learning_series, run_exploration
from koala.experiment.hierarchy import run_hierarchy
from koala.experiment.prediction import (learn_prediction, paper_literal, records_for, seam_toward_goal,
                                         unchanged_fraction)
from koala.experiment.report import write_report
from koala.experiment.results import (BehaviourSummary, Coverage, ExperimentResults, GoalSummary, Localisation,
                                      LocalisationTrack, PredictionSettings)
from koala.dropout import drop_cells, dropout_rng
from koala.experiment.sensor import SENSORS, learn_sensor_model, record_sensor_data
from koala.experiment.trials import BehaviourRun, arena_named, goal_summary, run_behaviour, turn_to_goal_tracked
from koala.view import page

BEHAVIOURS = ("obstacle_avoidance", "wall_following_right", "wall_following_left", "ball_pushing",
              "ball_avoidance", "ball_orbiting")
KINDS = ("plain", "circular")  # the map with Dir as in the paper, and with Dir circular
CONTROL_MS = 100  # the control period: the lag a filter predicts over, one step

Maps = dict[str, bprog.Program]  # by kind
Bar = Callable[[str, int], Progress]


def reproduce(config: ExperimentConfig, out: Path, progress: bool | None = None) -> ExperimentResults:
    """Run the experiment; write results.json, report.md, figures, data and learned maps under ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    for sub in ("data", "learned", "figures", "replay"):
        (out / sub).mkdir(exist_ok=True)
    rng = np.random.default_rng(config.seed)
    started = time.perf_counter()
    bar: Bar = lambda label, total: Progress(label, total, enabled=progress)  # noqa: E731
    sensed = _sensor_model(config, rng, out, bar)
    series, localisation = _exploration(config, sensed, rng, out, bar)
    learned, fig7, records = _prediction_terms(config, series, sensed, bar)
    main = {kind: learned[kind][config.main_dt_ms] for kind in KINDS}
    _save_maps(main, out / "learned", config)
    turns = _turn_to_goal(config, learned, sensed, series, rng, bar)
    behaviours, behaviours_circular, runs = _behaviours(config, main, rng, out, bar)
    hierarchy, hierarchy_runs = None, None
    if config.hierarchy:  # 5. The hierarchy (Section V-B): light map, superposition, abstraction.
        with bar("hierarchy of maps", 1):
            hierarchy, hierarchy_runs = run_hierarchy(config, main["plain"], rng, out / "learned")
    results = ExperimentResults(
        localisation=localisation, fig7=fig7, records=records,
        prediction_trimmed={kind: _prediction_settings(program) for kind, program in main.items()},
        **turns,
        behaviours=behaviours, behaviours_circular=behaviours_circular,
        coverage=_coverage(config, series, runs["obstacle_avoidance"]), hierarchy=hierarchy,
        seconds=time.perf_counter() - started)
    if config.figures:
        from koala.experiment.figures import draw_figures

        with bar("figures", 1):
            results = replace(results, figures=draw_figures(out / "figures", main, results, runs, hierarchy_runs,
                                                            config))
    _write_results(out, config, results)
    write_report(out / "report.md", results, config)
    return results


def _sensor_model(config: ExperimentConfig, rng: np.random.Generator, out: Path, bar: Bar) -> Maps:
    """1. The sensor model, supervised: both maps with their 16 sensor terms learned from placements."""
    with bar("sensor model", 1):
        sensor_data = record_sensor_data(config, rng)
        if config.sensor_dropout:  # readings lost as on the exploration log; learned through by EM
            sensor_data = drop_cells(sensor_data, SENSORS, config.sensor_dropout, dropout_rng(config.seed))
        _write_csv(out / "data" / "sensor_placements.csv", sensor_data)
        maps = {"plain": bprog.load(config.map_spec), "circular": bprog.load(config.circular_map_spec)}
        named = bprog.Data(sensor_data, "data/sensor_placements.csv")  # the saved maps' comments name the file
        return {kind: learn_sensor_model(prog, named, bool(config.sensor_dropout)) for kind, prog in maps.items()}


def _exploration(config: ExperimentConfig, sensed: Maps, rng: np.random.Generator, out: Path, bar: Bar
                 ) -> tuple[dict[str, np.ndarray], Localisation]:
    """2. Random exploration, localised as the robot does: the series learned from, and how well it localised."""
    with bar("random exploration", 1):
        log = run_exploration(config, rng, out / "data" / "exploration.csv")
        series, confusion = learning_series(sensed["plain"], log, rng, config.localise)
        _write_csv(out / "data" / "exploration_series.csv", series)
    return series, confusion


def _prediction_terms(config: ExperimentConfig, series: dict[str, np.ndarray], sensed: Maps, bar: Bar
                      ) -> tuple[dict[str, dict[int, bprog.Program]], dict[str, float], dict[str, int]]:
    """3. Prediction terms for every dt (by kind, then dt), and Fig. 7: the unchanged fraction and the records."""
    learned: dict[str, dict[int, bprog.Program]] = {kind: {} for kind in KINDS}
    fig7: dict[str, float] = {}
    counts: dict[str, int] = {}
    with bar("learning prediction terms", len(config.dts_ms)) as b:
        for dt in config.dts_ms:
            records = records_for(bprog.Data(series, "data/exploration_series.csv"), config.lag_of(dt))
            fig7[str(dt)] = unchanged_fraction(records)
            counts[str(dt)] = records.rows
            for kind in learned:
                learned[kind][dt] = learn_prediction(sensed[kind], records)
            b.advance()
    return learned, fig7, counts


def _turn_to_goal(config: ExperimentConfig, learned: dict[str, dict[int, bprog.Program]], sensed: Maps,
                  series: dict[str, np.ndarray], rng: np.random.Generator, bar: Bar) -> dict[str, Any]:
    """4a. Turn to a goal for every dt, plain and circular Dir (by dt); at the main dt also with the paper's literal
    estimator (a covariance per cell, no trimming; by kind), to show what the specs' tied covariance and trim change;
    then at the main dt with filtered localisation (:func:`_filtered_turn_to_goal`). The results' turn-to-goal fields.
    """
    turn = load_behaviour(config.behaviours / "turn_to_goal.yaml")
    trial_seed = int(rng.integers(1 << 62))
    main, main_seed = config.main_dt_ms, trial_seed + config.main_dt_ms
    literal = {kind: learn_prediction(paper_literal(sensed[kind]), records_for(series, config.lag_of(main)))
               for kind in learned}
    by_dt: dict[str, dict[str, GoalSummary]] = {kind: {} for kind in KINDS}
    by_kind: dict[str, GoalSummary] = {}
    tracks: dict[str, dict[str, dict[str, LocalisationTrack]]] = {"specs": {"plain": {}}, "literal": {}}
    with bar("turn to goal", 2 * len(config.dts_ms) + 2) as b:
        for dt in config.dts_ms:
            for kind in KINDS:
                outcomes, track = turn_to_goal_tracked(learned[kind][dt], turn, config.goals_per_dt,
                                                       config.goal_period_steps,
                                                       np.random.default_rng(trial_seed + dt))  # same goals for both maps
                by_dt[kind][str(dt)] = goal_summary(outcomes)
                if dt == main and kind == "plain":
                    tracks["specs"]["plain"]["instantaneous"] = track
                b.advance()
        for kind, program in literal.items():
            outcomes, track = turn_to_goal_tracked(program, turn, config.goals_per_dt, config.goal_period_steps,
                                                   np.random.default_rng(main_seed))
            by_kind[kind] = goal_summary(outcomes, dt_ms=main)
            tracks["literal"][kind] = {"instantaneous": track}
            b.advance()
    filtered, literal_filtered = _filtered_turn_to_goal(config, learned, literal, sensed, series, main_seed, tracks,
                                                        bar)
    return {"turn_to_goal": by_dt["plain"], "turn_to_goal_circular": by_dt["circular"],
            "turn_to_goal_literal": by_kind, "turn_to_goal_filtered": filtered,
            "turn_to_goal_literal_filtered": literal_filtered, "turn_to_goal_localisation": tracks,
            "turn_to_goal_seam_toward_goal": {"specs": seam_toward_goal(learned["plain"][main]),
                                              "literal": seam_toward_goal(literal["plain"])}}


def _filtered_turn_to_goal(config: ExperimentConfig, learned: dict[str, dict[int, bprog.Program]], literal: Maps,
                           sensed: Maps, series: dict[str, np.ndarray], seed: int,
                           tracks: dict[str, dict[str, dict[str, LocalisationTrack]]], bar: Bar
                           ) -> tuple[dict[str, GoalSummary], dict[str, GoalSummary]]:
    """Turn to goal at the main dt, the location from a Bayes filter (``localise: filter``) that predicts with the
    same estimator learned at the control period (100 ms) and updates with the 16 readings; same goals and seed as
    the instantaneous trials. Plain Dir with the specs' estimator (by dt), both kinds with the literal one (by kind).
    """
    turn = replace(load_behaviour(config.behaviours / "turn_to_goal.yaml"), localise="filter")
    lag = config.lag_of(CONTROL_MS)
    control_records = records_for(series, lag)
    control = learned["plain"].get(CONTROL_MS) or learn_prediction(sensed["plain"], control_records)
    runs = {("specs", "plain"): (learned["plain"][config.main_dt_ms], control)}
    for kind, program in literal.items():
        runs[("literal", kind)] = (program, learn_prediction(paper_literal(sensed[kind]), control_records))
    summaries: dict[tuple[str, str], GoalSummary] = {}
    with bar("turn to goal, filtered", len(runs)) as b:
        for (estimator, kind), (program, filter_map) in runs.items():
            outcomes, track = turn_to_goal_tracked(program, turn, config.goals_per_dt, config.goal_period_steps,
                                                   np.random.default_rng(seed), filter_map=filter_map)
            summaries[estimator, kind] = goal_summary(outcomes, dt_ms=None if estimator == "specs" else
                                                      config.main_dt_ms)
            tracks[estimator][kind]["filtered"] = track
            b.advance()
    literal_filtered = {kind: summaries["literal", kind] for kind in literal}
    return {str(config.main_dt_ms): summaries["specs", "plain"]}, literal_filtered


def _behaviours(config: ExperimentConfig, main: Maps, rng: np.random.Generator, out: Path, bar: Bar
                ) -> tuple[dict[str, BehaviourSummary], dict[str, BehaviourSummary], dict[str, BehaviourRun]]:
    """4b. Behaviours with translation, on the maps learned at the main dt (same start and seed for both kinds).

    Returns the summaries with Dir as in the paper and circular, and the plain map's runs (logged to ``data/``).
    """
    summaries: dict[str, dict[str, BehaviourSummary]] = {kind: {} for kind in KINDS}
    runs: dict[str, BehaviourRun] = {}
    with bar("behaviours", 2 * len(BEHAVIOURS)) as b:
        for name in BEHAVIOURS:
            behaviour = load_behaviour(config.behaviours / f"{name}.yaml")
            steps = config.ball_steps if name.startswith("ball") else config.behaviour_steps
            seed = rng.integers(1 << 62)
            with CsvRecorder(out / "data" / f"{name}.csv", opener=open_stream) as csv:
                run = run_behaviour(main["plain"], behaviour, steps, np.random.default_rng(seed), recorder=csv)
            runs[name] = run
            _write_replay(out / "replay" / f"{name}.html", name, run, behaviour.arena, config.seed)
            summaries["plain"][name] = run.summary()
            b.advance()
            circular = run_behaviour(main["circular"], behaviour, steps, np.random.default_rng(seed))
            summaries["circular"][name] = circular.summary()
            b.advance()
    return summaries["plain"], summaries["circular"], runs


def _write_replay(path: Path, name: str, run: BehaviourRun, arena: str, seed: int) -> None:
    """The run's replay page (koala view's), from the records in memory: what data/NAME.csv holds."""
    columns = run.columns
    names = tuple(columns)
    records = tuple(dict(zip(names, row)) for row in zip(*(columns[n].tolist() for n in names)))
    recorded = Run(f"data/{name}.csv", names, records)
    bprog.atomic_write(path, page(recorded, arena_named(arena), title=f"koala reproduce (seed {seed}): {name}"))


def _coverage(config: ExperimentConfig, series: dict[str, np.ndarray], avoidance: BehaviourRun) -> Coverage:
    """4c. Coverage of the sensorimotor space: random exploration vs obstacle avoidance."""
    oa = avoidance.columns
    steps = min(config.coverage_steps, len(oa["rot"]))
    phase0 = series["phase"] == 0
    return Coverage(
        random=coverage(series["Dir"][phase0], series["Prox"][phase0], series["Rot"][phase0]),
        random_all_phases=coverage(series["Dir"], series["Prox"], series["Rot"]),
        obstacle_avoidance=coverage(oa["est_dir"][:steps], oa["est_prox"][:steps], oa["rot"][:steps]),
        minutes=steps * 0.1 / 60,
    )


def _prediction_settings(program: bprog.Program) -> PredictionSettings:
    """How the prediction term was learned, and how many records its ``trim`` left out, of how many."""
    provenance = program.terms[find_term(program, "Dir_next")].provenance
    config = provenance.config
    return PredictionSettings(trimmed=provenance.trimmed, records=int(provenance.cell_counts.sum()),
                              settings=config.describe(), covariance=config.covariance, trim=dict(config.trim),
                              unseen=config.unseen, pool=tuple(config.pool))


def _write_results(out: Path, config: ExperimentConfig, measured: ExperimentResults) -> None:
    results = measured.to_json(_config_json(config))
    bprog.atomic_write(out / "results.json", json.dumps(results, indent=2, default=_plain) + "\n")


def _save_maps(main: dict[str, bprog.Program], folder: Path, config: ExperimentConfig) -> None:
    names = {"plain": "proximity_map.yaml", "circular": "proximity_map_circular.yaml"}
    for kind, program in main.items():
        program.save(folder / names[kind], header=(
            f"The Koala proximity map learned by `koala reproduce` (seed {config.seed}), dt = {config.main_dt_ms} ms.\n"
            "Sensor terms from data/sensor_placements.csv; prediction term from data/exploration_series.csv."))


def _write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    names = list(columns)
    with CsvRecorder(path, names, opener=open_stream) as csv:
        for row in zip(*(columns[n].tolist() for n in names)):
            csv.write({n: None if isinstance(v, float) and v != v else v for n, v in zip(names, row)})  # NaN: empty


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
