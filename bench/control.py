"""The Koala control step: one decision of a behaviour on the learned proximity map, from recorded readings.

    .venv/bin/python bench/control.py [--run DIR] [--behaviour obstacle_avoidance] [--steps 2000]
                                      [--localise draw|best|filter]

``--run`` is the output folder of ``koala reproduce --quick`` (its learned/proximity_map.yaml and the
readings recorded in data/BEHAVIOUR.csv); without it, a quick reproduction is run into a temporary folder
first. Times ``BehaviourPolicy.decide`` (localise from the 16 readings, pick the goal, ask P(Rot | ...),
draw) per step; the whole loop step ``policy(readings, t)`` (the readings as the loop hands them over, to the
wheel speeds and the record's fields); the localisation question alone, as a ``Distribution``
(``q(**perception)``) and as the step draws from it (``q.draw_at(index, rng)``, the indices given); with
``--localise filter``: the behaviour's location from a Bayes filter on the same map, and its predict + update
alone (pyAgrum cannot be the peer here: its networks have one variable per table, and the map's location term
is P(Dir Prox)).
"""

from __future__ import annotations

import argparse
import csv
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bprog  # noqa: E402
from koala.behaviours.policy import BehaviourPolicy  # noqa: E402
from koala.behaviours.spec import load_behaviour  # noqa: E402
from koala.control import Readings  # noqa: E402


def readings(path: Path, limit: int) -> list[dict[str, int]]:
    with path.open() as f:
        rows = list(csv.DictReader(f))[:limit]
    return [{f"Px{i}": int(row[f"px{i}"]) for i in range(16)} for row in rows]


def per_call(fn, items, repeat: int = 5) -> list[float]:
    """Seconds per call for each item: the best of ``repeat`` passes over all items."""
    best = [float("inf")] * len(items)
    for _ in range(repeat):
        for i, item in enumerate(items):
            start = time.perf_counter()
            fn(item)
            best[i] = min(best[i], time.perf_counter() - start)
    return best


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", type=Path, default=None)
    parser.add_argument("--behaviour", default="obstacle_avoidance")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--localise", choices=("draw", "best", "filter"), default=None,
                        help="override the behaviour's localise (default: the spec's)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        run = args.run
        if run is None:
            run = Path(tmp) / "run"
            subprocess.run([sys.executable, "-m", "koala.cli", "reproduce", "--quick", "--out", str(run)],
                           check=True, capture_output=True)
        behaviour = load_behaviour(ROOT / "specs" / "koala" / "behaviours" / f"{args.behaviour}.yaml")
        if args.localise:
            behaviour = replace(behaviour, localise=args.localise)
        program = bprog.load(run / "learned" / "proximity_map.yaml")
        policy = BehaviourPolicy(behaviour, program, np.random.default_rng(0))
        rows = readings(run / "data" / f"{args.behaviour}.csv", args.steps)
        step = per_call(policy.decide, rows)
        loop = per_call(lambda r: policy(r, r.t), [Readings(0.0, np.array(list(r.values()))) for r in rows])
        localise = per_call(lambda r: policy.localisation(**r), rows)
        print(f"{args.behaviour} on {run}: {len(rows)} recorded steps")
        print(f"decide (one control step): median {statistics.median(step) * 1e6:.1f} us, "
              f"p90 {np.percentile(step, 90) * 1e6:.1f} us")
        print(f"  the loop's call, readings to wheel speeds: median {statistics.median(loop) * 1e6:.1f} us")
        print(f"  localisation question alone: median {statistics.median(localise) * 1e6:.1f} us")
        if hasattr(policy.localisation, "draw_at"):  # the fast path (not in a checkout from before it)
            draws = [(np.array(policy.localisation.index_of(**r), dtype=np.intp), np.random.default_rng(0))
                     for r in rows]
            drawn = per_call(lambda a: policy.localisation.draw_at(*a), draws)
            print(f"  its draw_at, from an index array: median {statistics.median(drawn) * 1e6:.1f} us")
        if behaviour.localise == "filter":
            belief = bprog.BayesFilter(program)
            filtered = per_call(lambda r: (belief.predict(Rot=0), belief.update(**r)), rows)
            print(f"  filter predict + update alone: median {statistics.median(filtered) * 1e6:.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
