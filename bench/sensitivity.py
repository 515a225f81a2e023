"""Each realism factor alone, over quick seeds: the sensitivity table of docs/koala-experiment.md.

    nice -n 19 .venv/bin/python bench/sensitivity.py --seeds 0-9 --out /tmp/koala-sensitivity [--write]

One ``koala sweep --quick`` (no hierarchy, no figures) per profile: ideal, realistic, and ideal+FACTOR for every
factor (koala.sim.profile.REALISM_FACTORS), serially on one core; a restarted run reuses the finished seeds.
``--write`` stores the extract in bench/results/sensitivity.json and prints the table to paste into
docs/koala-experiment.md (tests/koala/test_koala_sim_profile.py checks that the doc's table is this JSON's).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from bprog import atomic_write
from bprog.scale import SerialExecutor

from koala.experiment.sensitivity import PROFILES, extract, run_sensitivity, table_lines
from koala.experiment.sweep import parse_seeds

RESULTS = Path(__file__).resolve().parent / "results" / "sensitivity.json"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--out", required=True, help="folder for one sweep per profile")
    parser.add_argument("--profiles", nargs="+", default=list(PROFILES))
    parser.add_argument("--write", action="store_true", help="store bench/results/sensitivity.json")
    args = parser.parse_args()
    seeds = parse_seeds(args.seeds)
    measured = {}
    for profile in args.profiles:  # written after each profile: a run stopped early keeps what it finished
        measured.update(run_sensitivity(seeds, Path(args.out), SerialExecutor(), [profile]))
        data = extract(measured, seeds)
        if args.write:
            atomic_write(RESULTS, json.dumps(data, indent=1) + "\n")
    print("\n".join(table_lines(data)))


if __name__ == "__main__":
    main()
