"""Learning speed against pyAgrum and pgmpy, in one process: complete data, and EM through missing cells.

Run by hand: ``python bench/learn_em.py [--rows 50000 500000] [--write]``. Every
side reads the same CSV file (its reading is timed on both sides); each figure
is the best of ``--repeat`` runs, the sides alternated, so a ratio compares runs
made under the same load.

- complete: alarm's 37 tables (Laplace / smoothing prior 1) from N rows drawn
  from alarm: ``bprog.learn`` against pyAgrum's ``loadBN`` + ``BNLearner`` +
  ``learnParameters``.
- em seven: specs/examples/seven.yaml, 4000 rows, 20 % of cells missing at
  random, no prior, to a relative change of 1e-6: bprog's EM against
  pyAgrum's ``useEM``. pgmpy's ``ExpectationMaximization`` drops every row
  with a missing cell (it learns latent variables only), so it is not timed here.
- em alarm: alarm, 1000 rows, 20 % missing, Laplace / smoothing 1, five
  iterations on both sides (pyAgrum's EM takes seconds an iteration there).
- em latent: a latent class model (binary H, 6 binary children, 20000 rows):
  bprog's EM against pgmpy's ``ExpectationMaximization`` (latent_card 2), the
  same number of iterations.
"""

from __future__ import annotations

import argparse
import gzip
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bprog  # noqa: E402
from bprog.interop.examples import example_network  # noqa: E402
from bprog.learn.em import EMSettings, em  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "learning.md"
HEADING = "## Parameter learning and EM against pyAgrum and pgmpy (bench/learn_em.py)"


def best(run: Callable[[], object], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def duel(ours: Callable[[], object], theirs: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Best times, the two sides alternated."""
    a, b = [], []
    for _ in range(repeat):
        a.append(best(ours, 1))
        b.append(best(theirs, 1))
    return min(a), min(b)


def write_csv(path: Path, columns: dict[str, np.ndarray], blank: str = "") -> None:
    names = list(columns)
    cells = [np.where(columns[n] == "", blank, columns[n]) for n in names]
    path.write_text(",".join(names) + "\n" + "\n".join(",".join(r) for r in zip(*cells)) + "\n")


def drawn(program: bprog.Program, rows: int, missing: float, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    sample = program.sample(rows, rng)
    columns = {n: np.asarray(sample[n]).astype(str).astype(object) for n in program.variables}
    for name in columns:
        columns[name][rng.random(rows) < missing] = ""
    return columns


def alarm(folder: Path) -> tuple[bprog.Program, Path]:
    path = example_network("alarm")
    plain = folder / "alarm.bif"
    plain.write_bytes(gzip.open(path).read() if str(path).endswith(".gz") else path.read_bytes())
    return bprog.load_any(plain), plain


def complete(folder: Path, rows: int, repeat: int, gum) -> str:
    program, bif = alarm(folder)
    csv = folder / f"alarm{rows}.csv"
    write_csv(csv, drawn(program, rows, 0.0, seed=1))
    terms = [t.scope.text() for t in program.terms]

    def theirs():
        bn = gum.loadBN(str(bif))
        learner = gum.BNLearner(str(csv), bn)
        learner.useSmoothingPrior(1)
        learner.learnParameters(bn.dag())

    ours_s, theirs_s = duel(lambda: bprog.learn(program, csv, terms=terms), theirs, repeat)
    return f"| complete, alarm 37 tables, {rows:,} rows | {ours_s:.3f} | {theirs_s:.3f} pyAgrum | {ours_s / theirs_s:.2f} |"


def em_seven(folder: Path, repeat: int, gum) -> str:
    truth = bprog.load(ROOT / "specs" / "examples" / "seven.yaml")
    learnable = bprog.read_spec((ROOT / "specs" / "examples" / "seven.yaml").read_text().split("forms:")[0]
                                + "forms:\n" + "".join(f"  {t.scope.text()}: {{learn: {{form: table, prior: none}}}}\n"
                                                       for t in truth.terms))
    csv = folder / "seven.csv"
    write_csv(csv, drawn(truth, 4000, 0.2, seed=7), blank="?")
    template = bprog.to_pyagrum(truth)

    def theirs():
        learner = gum.BNLearner(str(csv), template, ["?"])
        learner.useEM(1e-6)
        learner.useNoPrior()
        learner.learnParameters(template.dag())

    ours_s, theirs_s = duel(lambda: em(learnable, csv, settings=EMSettings(symbols=("?",))), theirs, repeat)
    return f"| EM, seven variables, 4,000 rows, 20 % missing | {ours_s:.3f} | {theirs_s:.3f} pyAgrum | {ours_s / theirs_s:.2f} |"


def em_alarm(folder: Path, gum) -> str:
    program, bif = alarm(folder)
    csv = folder / "alarm_missing.csv"
    write_csv(csv, drawn(program, 1000, 0.2, seed=3), blank="?")
    terms = [t.scope.text() for t in program.terms]

    def theirs():
        bn = gum.loadBN(str(bif))
        learner = gum.BNLearner(str(csv), bn, ["?"])
        learner.useEM(1e-12)
        learner.EMsetMaxIter(5)
        learner.useSmoothingPrior(1)
        learner.learnParameters(bn.dag())

    ours_s, theirs_s = duel(lambda: em(program, csv, terms, EMSettings(iterations=5, tol=0, symbols=("?",))),
                            theirs, 1)
    return f"| EM, alarm, 1,000 rows, 20 % missing, 5 iterations | {ours_s:.3f} | {theirs_s:.3f} pyAgrum | {ours_s / theirs_s:.2f} |"


def em_latent(folder: Path, repeat: int) -> str:
    import pandas as pd
    from pgmpy.estimators import ExpectationMaximization
    from pgmpy.models import DiscreteBayesianNetwork

    children = [f"Y{i}" for i in range(1, 7)]
    spec = ("variables: {H: [0, 1], " + ", ".join(f"{c}: [0, 1]" for c in children) + "}\n"
            "decomposition: [P(H), " + ", ".join(f"P({c} | H)" for c in children) + "]\nforms:\n"
            + "".join(f"  {t}: {{learn: {{form: table, prior: none}}}}\n" for t in ["P(H)"] + [f"P({c} | H)" for c in children]))
    program = bprog.read_spec(spec)
    rng = np.random.default_rng(11)
    hidden = rng.random(20000) < 0.4
    yes = np.array([[0.9, 0.8, 0.2, 0.7, 0.1, 0.6], [0.2, 0.3, 0.85, 0.1, 0.7, 0.3]])
    columns = {c: (rng.random(20000) < yes[hidden.astype(int), i]).astype(int).astype(str) for i, c in enumerate(children)}
    csv = folder / "latent.csv"
    write_csv(csv, columns)
    iterations = em(program, csv, settings=EMSettings(latent=("H",), seed=1)).summary.iterations

    def theirs():
        model = DiscreteBayesianNetwork([("H", c) for c in children], latents={"H"})
        frame = pd.read_csv(csv)
        ExpectationMaximization(model, frame).get_parameters(latent_card={"H": 2}, max_iter=iterations,
                                                             show_progress=False, seed=1)

    ours_s, theirs_s = duel(lambda: em(program, csv, settings=EMSettings(latent=("H",), seed=1, iterations=iterations,
                                                                          tol=0)), theirs, repeat)
    return (f"| EM, latent class (H, 6 children), 20,000 rows, {iterations} iterations | {ours_s:.3f} | "
            f"{theirs_s:.3f} pgmpy | {ours_s / theirs_s:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, nargs="+", default=[50_000, 500_000])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sections", nargs="+", default=["complete", "seven", "alarm", "latent"])
    parser.add_argument("--write", action="store_true", help=f"add the table to {RESULTS.relative_to(ROOT)}")
    args = parser.parse_args()
    import pyagrum as gum

    lines = ["| case | bprog (s) | peer (s) | bprog / peer |", "|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if "complete" in args.sections:
            lines += [complete(folder, rows, args.repeat, gum) for rows in args.rows]
        if "seven" in args.sections:
            lines.append(em_seven(folder, args.repeat, gum))
        if "alarm" in args.sections:
            lines.append(em_alarm(folder, gum))
        if "latent" in args.sections:
            lines.append(em_latent(folder, args.repeat))
    table = "\n".join(lines)
    print(table)
    if args.write:
        stamp = time.strftime("%Y-%m-%d %H:%M")
        text = RESULTS.read_text() if RESULTS.exists() else "# Learning benchmarks\n"
        RESULTS.write_text(text.rstrip("\n") + f"\n\n{HEADING}\n\nRun {stamp}, `python bench/learn_em.py "
                           f"--rows {' '.join(map(str, args.rows))} --repeat {args.repeat}`:\n\n{table}\n")


if __name__ == "__main__":
    main()
