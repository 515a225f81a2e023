"""Structure learning on alarm: bprog structure against pyAgrum's and pgmpy's hill climbing, whole processes.

Run by hand: ``python bench/learn_structure.py [--rows 5000] [--seed 1] [--rounds 3] [--no-pgmpy]``. The rows are
sampled from alarm (bprog's exact ancestral sampler, seeded) into a CSV file; then, as a user runs them, each
tool is one process that reads that file, learns a DAG under BIC (pyAgrum: ``useGreedyHillClimbing``,
``useScoreBIC``, ``useNoPrior``; pgmpy: ``HillClimbSearch(...).estimate(scoring_method="bic-d")``), learns the
tables (smoothing prior 1 where the tool needs a prior) and writes the network to a file. The processes take
turns, ``--rounds`` times (pgmpy's, which takes minutes, runs once); the wall time of each is its median.

Every DAG is scored by bprog's BIC (natural logarithms; pyAgrum's own is the same divided by ln 2, pgmpy's is
the same) on the same rows, and compared with alarm's DAG by the structural Hamming distance: the pairs of
variables whose arc differs (missing, extra or reversed each count 1). The figures go to the "structure"
section of bench/results/learning.md (``--no-write``: print only).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bprog  # noqa: E402
from bench.report_file import merge, table, write_atomically  # noqa: E402
from bprog.api import load_any  # noqa: E402
from bprog.interop import example_network  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "learning.md"
TITLE = "# Learning benchmarks"
SECTION = "structure"

PYAGRUM = """
import sys, warnings
warnings.simplefilter("ignore")
import pyagrum as gum
learner = gum.BNLearner(sys.argv[1])
learner.useGreedyHillClimbing(); learner.useScoreBIC(); learner.useNoPrior()
dag = learner.learnDAG()
learner.useSmoothingPrior(1)  # the tables: without a prior, a configuration never seen has no distribution
gum.saveBN(learner.learnParameters(dag), sys.argv[2])
"""
PGMPY = """
import json, sys, warnings
warnings.simplefilter("ignore")
import pandas as pd
from pgmpy.estimators import HillClimbSearch
from pgmpy.models import DiscreteBayesianNetwork
from pgmpy.parameter_estimator import DiscreteBayesianEstimator
data = pd.read_csv(sys.argv[1], dtype=str)
dag = HillClimbSearch(data).estimate(scoring_method="bic-d", show_progress=False)
model = DiscreteBayesianNetwork(dag.edges())
model.add_nodes_from(data.columns)
model.fit(data, estimator=DiscreteBayesianEstimator(prior_type="K2"))  # smoothing prior 1
json.dump(sorted(map(list, dag.edges())), open(sys.argv[2], "w"))
"""


def sample(rows: int, seed: int, path: Path) -> bprog.Program:
    network = load_any(example_network("alarm"))
    drawn = network.sample(rows, np.random.default_rng(seed))
    names = list(network.variables)
    with path.open("w", newline="") as out:
        writer = csv.writer(out)
        writer.writerow(names)
        writer.writerows(zip(*(drawn[n].tolist() for n in names)))
    return network


def wall(name: str, argv: list[str]) -> tuple[float, float]:
    """The wall time of one process, and the CPU time (user + system) it and its threads used."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{name}: exit {done.returncode}: {done.stderr[-400:]}")
    return seconds, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def bprog_command() -> list[str]:
    script = Path(sys.executable).with_name("bprog")
    return [str(script)] if script.exists() else [sys.executable, "-m", "bprog.cli"]


def parents_of(program: bprog.Program) -> dict[str, tuple[str, ...]]:
    return {t.scope.left[0].name: tuple(v.name for v in t.scope.right) for t in program.terms}


def from_arcs(names, arcs) -> dict[str, tuple[str, ...]]:
    return {n: tuple(p for p, c in arcs if c == n) for n in names}


def hamming(found: dict[str, tuple[str, ...]], truth: dict[str, tuple[str, ...]]) -> int:
    arcs = [{(p, c) for c, ps in g.items() for p in ps} for g in (found, truth)]
    pairs = {frozenset(a) for a in arcs[0] | arcs[1]}
    return sum(1 for pair in pairs if {a for a in arcs[0] if set(a) == pair} != {a for a in arcs[1] if set(a) == pair})


def bic(parents: dict[str, tuple[str, ...]], data_path: Path, variables) -> float:
    """bprog's BIC of a DAG, through the spec bprog compare would read (uniform forms: only the structure counts)."""
    from bprog.learn.structure import structure_score

    lines = ["variables:"] + [f"  {n}: {{labels: {json.dumps(list(map(str, v.values)))}}}"
                              for n, v in variables.items()]
    terms = [f"P({c} | {' '.join(ps)})" if ps else f"P({c})" for c, ps in parents.items()]
    lines += ["decomposition: [" + ", ".join(terms) + "]", "forms:"] + [f"  {t}: uniform" for t in terms]
    return structure_score(bprog.read_spec("\n".join(lines)), bprog.read_csv(data_path)).bic


def processes(args, work: Path, data: Path, truth) -> tuple[dict, dict]:
    """Each learner as a whole process, taking turns: (wall, CPU) times and the DAGs they wrote."""
    methods = args.methods.split(",")
    runs = {f"bprog structure --method {m}": bprog_command() + ["structure", str(data), "--out",
                                                                str(work / f"{m}.yaml"), "--method", m, "--quiet"]
            for m in methods}
    runs["pyAgrum greedy hill climbing"] = [sys.executable, "-c", PYAGRUM, str(data), str(work / "agrum.bif")]
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, argv in runs.items():
            times[name].append(wall(name, argv))
    dags = {f"bprog structure --method {m}": parents_of(bprog.load(work / f"{m}.yaml")) for m in methods}
    dags["pyAgrum greedy hill climbing"] = parents_of(load_any(work / "agrum.bif"))
    if not args.no_pgmpy:
        name = "pgmpy HillClimbSearch"
        times[name] = [wall(name, [sys.executable, "-c", PGMPY, str(data), str(work / "pgmpy.json")])]
        dags[name] = from_arcs(truth, [tuple(a) for a in json.loads((work / "pgmpy.json").read_text())])
    return times, dags


def in_process(args, data: Path) -> dict[str, list[tuple[float, float]]]:
    """The learning alone, from the CSV file, in this process: bprog's searches and pgmpy's HillClimbSearch."""
    from bprog.learn.structure import StructureConfig, learn_structure

    contenders = {
        "bprog hill, one climb (--restarts 0)": StructureConfig(restarts=0),
        "bprog hill, 8 climbs (--method hill)": StructureConfig(),
        "bprog tabu, 8 searches (the default)": StructureConfig(method="tabu"),
    }
    runs = {name: (lambda c=config: learn_structure(bprog.read_csv(data), c)) for name, config in contenders.items()}
    if not args.no_pgmpy:
        import warnings

        warnings.simplefilter("ignore")
        import pandas as pd
        from pgmpy.estimators import HillClimbSearch

        runs["pgmpy HillClimbSearch(...).estimate (bic-d)"] = lambda: HillClimbSearch(pd.read_csv(
            data, dtype=str)).estimate(scoring_method="bic-d", show_progress=False)
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in runs}
    for _ in range(args.rounds):
        for name, run in runs.items():
            start, cpu = time.perf_counter(), time.process_time()
            run()
            times[name].append((time.perf_counter() - start, time.process_time() - cpu))
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=5000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--methods", default="hill,tabu")
    parser.add_argument("--no-pgmpy", action="store_true")
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        data = work / "alarm.csv"
        network = sample(args.rows, args.seed, data)
        truth = parents_of(network)
        times, dags = processes(args, work, data, truth)
        dags["alarm (the true DAG)"] = truth
        scores = {name: bic(d, data, network.variables) for name, d in dags.items()}
        alone = in_process(args, data)
    report(args, times, dags, scores, truth, alone)


def median(times: dict, name: str, which: int) -> float:
    return statistics.median(t[which] for t in times[name])


def process_table(times, dags, scores, truth) -> str:
    anchor = [median(times, "pyAgrum greedy hill climbing", i) for i in (0, 1)]
    rows = []
    for name, dag in dags.items():
        timed = name in times
        cells = [f"{median(times, name, i):.2f}" for i in (0, 1)] if timed else ["", ""]
        ratios = [f"{median(times, name, i) / anchor[i]:.2f}" for i in (0, 1)] if timed else ["", ""]
        rows.append([name, cells[0], ratios[0], cells[1], ratios[1], f"{scores[name]:.1f}",
                     str(sum(map(len, dag.values()))), str(hamming(dag, truth))])
    return table(["learner", "wall s", "/ pyAgrum", "CPU s", "/ pyAgrum", "BIC", "arcs", "SHD"], rows)


def alone_table(alone) -> str:
    peer = next((n for n in alone if n.startswith("pgmpy")), None)
    rows = [[name, f"{median(alone, name, 0):.3f}", f"{median(alone, name, 1):.3f}",
             f"{median(alone, peer, 1) / median(alone, name, 1):.1f}x" if peer else ""] for name in alone]
    return table(["learning from the CSV file, in one process", "wall s", "CPU s", "pgmpy CPU / this"], rows)


def report(args, times, dags, scores, truth, alone) -> None:
    peer = "pgmpy HillClimbSearch"
    ours = [f"bprog structure --method {m}" for m in args.methods.split(",")]
    speed = [f"whole processes, {peer} / {name}: {median(times, peer, 0) / median(times, name, 0):.1f}x wall, "
             f"{median(times, peer, 1) / median(times, name, 1):.1f}x CPU" for name in ours] if peer in times else []
    body = "\n".join([
        "## Structure", "",
        f"alarm, {args.rows} rows sampled with seed {args.seed}; `python bench/learn_structure.py --rows {args.rows} "
        f"--seed {args.seed} --rounds {args.rounds}`, {time.strftime('%Y-%m-%d %H:%M')}, {platform.machine()}, "
        f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores at the "
        "end. Each learner is a whole process (reading the CSV, learning the DAG and the tables, writing the "
        f"network): wall time and CPU time (user + system, all threads), medians of {args.rounds} turns (pgmpy: one "
        "run). BIC is bprog's (natural logarithms, higher is better) for every DAG on the same rows; SHD: "
        "structural Hamming distance to alarm's DAG (a missing, extra or reversed arc counts 1).", "",
        process_table(times, dags, scores, truth), "",
        *[f"- {r}" for r in speed],
        "- every (wall, CPU) time: " + "; ".join(f"{n}: {', '.join(f'({w:.2f}, {c:.2f})' for w, c in ts)}"
                                                 for n, ts in times.items()),
        "",
        f"The learning alone, in this process (reading the CSV included: bprog's reader, pandas' for pgmpy), "
        f"medians of {args.rounds} turns; pgmpy's HillClimbSearch is one climb (with its tabu list of 100):",
        "", alone_table(alone),
    ])
    print(body)
    if not args.no_write:
        old = RESULTS.read_text() if RESULTS.exists() else ""
        write_atomically(RESULTS, merge(old, TITLE, {SECTION: body}, [SECTION]))


if __name__ == "__main__":
    main()
