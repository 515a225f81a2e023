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
from koala.experiment.exploration import MIN_VISITS, coverage, learning_series, run_exploration
from koala.experiment.failures import Failure, failures_of
from koala.experiment.hierarchy import run_hierarchy
from koala.experiment.prediction import (learn_prediction, most_probable_next, paper_literal, records_for,
                                         seam_rot_shares, unchanged_fraction)
from koala.experiment.report import write_report
from koala.experiment.results import (BehaviourSummary, Coverage, CoverageWindow, ExperimentResults, GoalSummary,
                                      Localisation, LocalisationTrack, PredictionSettings)
from koala.experiment.sensor import learn_sensor_model, record_sensor_data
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
    series, localisation, log = _exploration(config, sensed, rng, out, bar)
    learned, fig7, records = _prediction_terms(config, series, sensed, bar)
    main = {kind: learned[kind][config.main_dt_ms] for kind in KINDS}
    _save_maps(main, out / "learned", config)
    turns = _turn_to_goal(config, learned, sensed, series, rng, bar)
    behaviours, behaviours_circular, runs, runs_circular = _behaviours(config, main, rng, out, bar)
    failures, failure_runs = _failures({"plain": runs, "circular": runs_circular})
    hierarchy, hierarchy_runs = None, None
    if config.hierarchy:  # 5. The hierarchy (Section V-B): light map, superposition, abstraction.
        with bar("hierarchy of maps", 1):
            hierarchy, hierarchy_runs = run_hierarchy(config, main["plain"], rng, out / "learned")
    results = ExperimentResults(
        localisation=localisation, fig7=fig7, records=records,
        prediction_trimmed={kind: _prediction_settings(program) for kind, program in main.items()},
        **turns,
        behaviours=behaviours, behaviours_circular=behaviours_circular,
        coverage=_coverage(config, series, log, runs["obstacle_avoidance"]), hierarchy=hierarchy,
        seconds=time.perf_counter() - started, failures=failures, failure_columns=failure_runs,
        fig4_most_probable=most_probable_next(main["plain"]))
    if config.figures:
        from koala.experiment.figures import draw_figures

        with bar("figures", 1):
            results = replace(results, figures=draw_figures(out / "figures", main, results, runs, hierarchy_runs,
                                                            config, failure_runs))
    _write_results(out, config, results)
    write_report(out / "report.md", results, config)
    return results


def _sensor_model(config: ExperimentConfig, rng: np.random.Generator, out: Path, bar: Bar) -> Maps:
    """1. The sensor model, supervised: both maps with their 16 sensor terms learned from placements."""
    with bar("sensor model", 1):
        sensor_data = record_sensor_data(config, rng)
        _write_csv(out / "data" / "sensor_placements.csv", sensor_data)
        maps = {"plain": bprog.load(config.map_spec), "circular": bprog.load(config.circular_map_spec)}
        named = bprog.Data(sensor_data, "data/sensor_placements.csv")  # the saved maps' comments name the file
        return {kind: learn_sensor_model(prog, named) for kind, prog in maps.items()}


def _exploration(config: ExperimentConfig, sensed: Maps, rng: np.random.Generator, out: Path, bar: Bar
                 ) -> tuple[dict[str, np.ndarray], Localisation, dict[str, np.ndarray]]:
    """2. Random exploration, localised as the robot does: the series learned from, how well it localised, and the
    log (readings and ground truth)."""
    with bar("random exploration", 1):
        log = run_exploration(config, rng, out / "data" / "exploration.csv")
        series, confusion = learning_series(sensed["plain"], log, rng, config.localise)
        _write_csv(out / "data" / "exploration_series.csv", series)
    return series, confusion, log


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
                                                       np.random.default_rng(trial_seed + dt),  # same goals for both
                                                       profile=config.profile)
                by_dt[kind][str(dt)] = goal_summary(outcomes)
                if dt == main and kind == "plain":
                    tracks["specs"]["plain"]["instantaneous"] = track
                b.advance()
        for kind, program in literal.items():
            outcomes, track = turn_to_goal_tracked(program, turn, config.goals_per_dt, config.goal_period_steps,
                                                   np.random.default_rng(main_seed), profile=config.profile)
            by_kind[kind] = goal_summary(outcomes, dt_ms=main)
            tracks["literal"][kind] = {"instantaneous": track}
            b.advance()
    filtered, literal_filtered = _filtered_turn_to_goal(config, learned, literal, sensed, series, main_seed, tracks,
                                                        bar)
    return {"turn_to_goal": by_dt["plain"], "turn_to_goal_circular": by_dt["circular"],
            "turn_to_goal_literal": by_kind, "turn_to_goal_filtered": filtered,
            "turn_to_goal_literal_filtered": literal_filtered, "turn_to_goal_localisation": tracks,
            **_seam_shares(learned["plain"][main], literal["plain"])}


def _seam_shares(specs: bprog.Program, literal: bprog.Program) -> dict[str, dict[str, float]]:
    """The behaviour question's mean P(Rot) toward the goal, still and away at the seam, by estimator."""
    shares = {"specs": seam_rot_shares(specs), "literal": seam_rot_shares(literal)}
    for s in shares.values():
        s["toward_goal"] = s.pop("toward")
    return {f"turn_to_goal_seam_{part}": {who: s[part] for who, s in shares.items()}
            for part in ("toward_goal", "still", "away")}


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
                                                   np.random.default_rng(seed), filter_map=filter_map,
                                                   profile=config.profile)
            summaries[estimator, kind] = goal_summary(outcomes, dt_ms=None if estimator == "specs" else
                                                      config.main_dt_ms)
            tracks[estimator][kind]["filtered"] = track
            b.advance()
    literal_filtered = {kind: summaries["literal", kind] for kind in literal}
    return {str(config.main_dt_ms): summaries["specs", "plain"]}, literal_filtered


def _behaviours(config: ExperimentConfig, main: Maps, rng: np.random.Generator, out: Path, bar: Bar
                ) -> tuple[dict[str, BehaviourSummary], dict[str, BehaviourSummary], dict[str, BehaviourRun],
                           dict[str, BehaviourRun]]:
    """4b. Behaviours with translation, on the maps learned at the main dt (same start and seed for both kinds).

    Returns the summaries with Dir as in the paper and circular, and the runs of both (the plain map's are logged
    to ``data/``).
    """
    summaries: dict[str, dict[str, BehaviourSummary]] = {kind: {} for kind in KINDS}
    runs: dict[str, BehaviourRun] = {}
    runs_circular: dict[str, BehaviourRun] = {}
    with bar("behaviours", 2 * len(BEHAVIOURS)) as b:
        for name in BEHAVIOURS:
            behaviour = load_behaviour(config.behaviours / f"{name}.yaml")
            steps = config.ball_steps if name.startswith("ball") else config.behaviour_steps
            seed = rng.integers(1 << 62)
            with CsvRecorder(out / "data" / f"{name}.csv", opener=open_stream) as csv:
                run = run_behaviour(main["plain"], behaviour, steps, np.random.default_rng(seed), recorder=csv,
                                    profile=config.profile)
            runs[name] = run
            _write_replay(out / "replay" / f"{name}.html", name, run, behaviour.arena, config.seed)
            summaries["plain"][name] = run.summary()
            b.advance()
            circular = run_behaviour(main["circular"], behaviour, steps, np.random.default_rng(seed),
                                     profile=config.profile)
            summaries["circular"][name] = circular.summary()
            runs_circular[name] = circular
            b.advance()
    return summaries["plain"], summaries["circular"], runs, runs_circular


def _write_replay(path: Path, name: str, run: BehaviourRun, arena: str, seed: int) -> None:
    """The run's replay page (koala view's), from the records in memory: what data/NAME.csv holds."""
    columns = run.columns
    names = tuple(columns)
    records = tuple(dict(zip(names, row)) for row in zip(*(columns[n].tolist() for n in names)))
    recorded = Run(f"data/{name}.csv", names, records)
    bprog.atomic_write(path, page(recorded, arena_named(arena), title=f"koala reproduce (seed {seed}): {name}"))


def _failures(runs: dict[str, dict[str, BehaviourRun]]) -> tuple[tuple[Failure, ...], dict[str, BehaviourRun]]:
    """4d. The failures every behaviour run shows (koala.experiment.failures), each naming its trace figure; and
    the flagged runs by figure name."""
    found: list[Failure] = []
    flagged: dict[str, BehaviourRun] = {}
    for kind, by_name in runs.items():
        for name, run in by_name.items():
            figure = f"failure_{kind}_{name}"
            these = failures_of(name, kind, run.columns, run.collisions, run.at_intended_location)
            found += [replace(f, figure=figure) for f in these]
            if these:
                flagged[figure] = run
    return tuple(found), flagged


def _coverage(config: ExperimentConfig, series: dict[str, np.ndarray], log: dict[str, np.ndarray],
              avoidance: BehaviourRun) -> Coverage:
    """4c. Coverage of the sensorimotor space, obstacle avoidance against one random-exploration phase (the
    first), in the same window: the shortest of ``coverage_steps``, the avoidance run and the phase."""
    oa = avoidance.columns
    phase0 = np.flatnonzero(series["phase"] == 0)
    steps = min(config.coverage_steps, len(oa["rot"]), len(phase0))
    window = phase0[:steps]
    cells = lambda d, p, r: coverage(d, p, r, MIN_VISITS)  # noqa: E731
    baseline = CoverageWindow(true_cells=cells(log["dir"][window], log["prox"][window], series["Rot"][window]),
                              localised_cells=cells(series["Dir"][window], series["Prox"][window],
                                                    series["Rot"][window]),
                              minutes=steps * 0.1 / 60)
    return Coverage(true_cells=cells(oa["dir"][:steps], oa["prox"][:steps], oa["rot"][:steps]),
                    localised_cells=cells(oa["est_dir"][:steps], oa["est_prox"][:steps], oa["rot"][:steps]),
                    minutes=steps * 0.1 / 60, baseline=baseline)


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
