"""bprog map SPEC: a Bayesian map's roles, its three questions and its named behaviours."""

from __future__ import annotations

import argparse

from . import Command


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="a spec with a map: section, or a compose: spec")


def run(args: argparse.Namespace) -> int:
    from ..api import BayesianMap, load_any  # when the command runs, not when the parser is built

    m = BayesianMap.of(load_any(args.spec, args.files, cache=args.cache))
    roles = m.roles
    print(f"{args.spec}: map {m.name!r}")
    for key in ("perception", "location", "next", "action"):
        print(f"  {key + ':':<14}{' '.join(roles.of(key))}")
    print(f"  {'localisation:':<14}{roles.localisation_text()}")
    print(f"  {'prediction:':<14}{roles.prediction_text()}")
    print(f"  {'behaviour:':<14}{roles.behaviour_text()}")
    for b in roles.behaviours:
        goal = " ".join(f"{k}={v}" for k, v in b.goal) or "no goal given"
        runs = f"runs {b.map}: " if b.map is not None else "goal "
        print(f"  {'behaviour ' + b.name}: {runs}{goal}")
    return 0


COMMAND = Command("map", "show a Bayesian map's roles, questions and named behaviours", configure, run)
