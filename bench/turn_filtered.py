"""Turn to goal at 900 ms, instantaneous and filtered localisation, as `koala reproduce` measures it, for some seeds.

    .venv/bin/python bench/turn_filtered.py --seeds 0-4 [--quick] [--out FILE.json]

Runs only what the turn-to-goal figures at the main dt need, in `koala reproduce`'s order of draws (sensor
placements, exploration, localised series, then the trials' seed), so each seed's numbers are those of
`koala reproduce --seed S` (full, or `--quick`): results.json's `turn_to_goal` at the main dt,
`turn_to_goal_literal`, `turn_to_goal_filtered`, `turn_to_goal_literal_filtered` and
`turn_to_goal_localisation`, `turn_to_goal_seam_toward_goal`. Besides, the literal estimator's behaviour with a filter that predicts with the
specs' estimator at 100 ms (``literal_plain_specs_filter``), to tell what the literal 100 ms prediction term does,
and with the location drawn from the filter's belief instead of its best value (``literal_plain_filter_draw``), to
tell what taking the best value does. ``--runs`` picks some of them (default: all).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from contextlib import nullcontext
from dataclasses import replace
from pathlib import Path
from unittest.mock import patch

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bprog  # noqa: E402
from koala.behaviours.policy import BehaviourPolicy  # noqa: E402
from koala.behaviours.spec import load_behaviour  # noqa: E402
from koala.experiment import trials  # noqa: E402
from koala.experiment.config import ExperimentConfig, quick  # noqa: E402
from koala.experiment.exploration import learning_series, run_exploration  # noqa: E402
from koala.experiment.prediction import learn_prediction, paper_literal, records_for, seam_toward_goal  # noqa: E402
from koala.experiment.sensor import learn_sensor_model, record_sensor_data  # noqa: E402
from koala.experiment.trials import goal_summary, turn_to_goal_tracked  # noqa: E402


def seeds_of(text: str) -> list[int]:
    lo, _, hi = text.partition("-")
    return list(range(int(lo), int(hi or lo) + 1))


class DrawnFilterPolicy(BehaviourPolicy):
    """The filtered policy, but the location drawn from the belief (a diagnostic: koala takes the best value)."""

    def _locate(self, perception):
        if self._done is not None:
            self._filter.predict(**self._done)
        return self._filter.update(**perception).draw(self.rng)  # the location's values (Dir, Prox)


def one_seed(config: ExperimentConfig, names: set[str] | None = None) -> dict:
    rng = np.random.default_rng(config.seed)
    sensor_data = record_sensor_data(config, rng)
    sensed = {"plain": learn_sensor_model(bprog.load(config.map_spec), sensor_data),
              "circular": learn_sensor_model(bprog.load(config.circular_map_spec), sensor_data)}
    log = run_exploration(config, rng)
    series, _ = learning_series(sensed["plain"], log, rng, config.localise)
    seed = rng.integers(1 << 62) + config.main_dt_ms
    main, control = records_for(series, config.lag_of(config.main_dt_ms)), records_for(series, config.lag_of(100))
    turn = load_behaviour(config.behaviours / "turn_to_goal.yaml")
    filtered = replace(turn, localise="filter")
    specs = {dt: learn_prediction(sensed["plain"], r) for dt, r in (("main", main), ("control", control))}
    literal = {kind: {dt: learn_prediction(paper_literal(sensed[kind]), r) for dt, r in
                      (("main", main), ("control", control))} for kind in sensed}
    runs = {
        "specs_plain_instantaneous": (specs["main"], turn, None),
        "specs_plain_filtered": (specs["main"], filtered, specs["control"]),
        "literal_plain_instantaneous": (literal["plain"]["main"], turn, None),
        "literal_plain_filtered": (literal["plain"]["main"], filtered, literal["plain"]["control"]),
        "literal_circular_instantaneous": (literal["circular"]["main"], turn, None),
        "literal_circular_filtered": (literal["circular"]["main"], filtered, literal["circular"]["control"]),
        "literal_plain_specs_filter": (literal["plain"]["main"], filtered, specs["control"]),
        "literal_plain_filter_draw": (literal["plain"]["main"], filtered, literal["plain"]["control"]),
    }
    out: dict = {"seam_toward_goal": {"specs": seam_toward_goal(specs["main"]),
                                      "literal": seam_toward_goal(literal["plain"]["main"])}}
    for name, (program, behaviour, filter_map) in runs.items():
        if names and name not in names:
            continue
        # the trials build a BehaviourPolicy; this one run swaps in the diagnostic policy for it
        drawn = patch.object(trials, "BehaviourPolicy", DrawnFilterPolicy) if name.endswith("_draw") else nullcontext()
        with drawn:
            outcomes, track = turn_to_goal_tracked(program, behaviour, config.goals_per_dt, config.goal_period_steps,
                                                   np.random.default_rng(seed), filter_map=filter_map)
        out[name] = {"goals": goal_summary(outcomes).to_json(), "localisation": track.to_json()}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-4")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path)
    parser.add_argument("--runs", default="", help="comma-separated run names (default: all)")
    args = parser.parse_args()
    results = {}
    for seed in seeds_of(args.seeds):
        config = ExperimentConfig(seed=seed, figures=False, hierarchy=False)
        started = time.perf_counter()
        names = set(filter(None, args.runs.split(",")))
        results[str(seed)] = one_seed(quick(config) if args.quick else config, names)
        row = results[str(seed)]
        print(f"seed {seed}: " + ", ".join(f"{k} {100 * v['goals']['success']:.0f}%" for k, v in row.items()
                                           if k != "seam_toward_goal")
              + f" ({time.perf_counter() - started:.0f} s)", flush=True)
    if args.out:
        bprog.atomic_write(args.out, json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
