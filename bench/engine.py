"""Engine benchmark: per-question and per-batch-row time on the example specs.

Run by hand (``make bench`` or ``python bench/engine.py``). Times are medians
of repeated runs, for the default strategy (answers tabulated when the Known
configurations are few) and for per-row execution of the plan; every figure is also reported as a ratio against baselines
measured in the same process: the brute-force oracle (enumerating the joint)
and asking from text with a fresh compile each time.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bprog  # noqa: E402
from bprog.engine.oracle import enumerate_answer, enumerate_best  # noqa: E402
from bprog.program import Program  # noqa: E402
from bench.timing import median_time  # noqa: E402

CASES = [
    ("sprinkler.yaml", ["Rain"], {"Wet": "wet"}),
    ("sprinkler.yaml", ["Rain", "Sprinkler"], {"Wet": "wet"}),
    ("diagnosis.yaml", ["Disease"], {"Test": "positive"}),
    ("dice.yaml", ["A"], {"Sum": 4}),
    ("prediction.yaml", ["Rot"], {"Dir": 0, "Dir_next": 2, "Prox_next": 1}),
    ("sensors.yaml", ["Pos"], {"S0": 5, "S1": 6, "S2": 4, "S3": 9}),
]


def bench_case(spec: str, search: list[str], evidence: dict, repeat: int, rows: int) -> dict:
    prog = bprog.load(ROOT / "specs" / "examples" / spec)
    text = f"P({' '.join(search)} | " + " ".join(f"{k}={v}" for k, v in evidence.items()) + ")"
    q = prog.question(search, list(evidence))
    per_question = median_time(lambda: q(**evidence), repeat)
    q_rows = prog.question(search, list(evidence), tabulate=False)
    per_question_untabulated = median_time(lambda: q_rows(**evidence), repeat)
    fresh = median_time(lambda: Program(prog.name, prog.variables, prog.terms).ask(text), max(5, repeat // 20))
    oracle = median_time(lambda: enumerate_answer(prog, search, evidence), 3)
    rng = np.random.default_rng(0)
    columns = {}
    for name in evidence:
        var = prog.variables[name]
        columns[name] = np.asarray(var.values, dtype=object if not var.numeric else None)[
            rng.integers(0, var.card, rows)]
    try:
        q.batch(columns)
        per_row = median_time(lambda: q.batch(columns), 5) / rows
        per_row_untabulated = median_time(lambda: q_rows.batch(columns), 5) / rows
    except bprog.ImpossibleEvidence:
        per_row = per_row_untabulated = float("nan")
    # most probable values: max-product against the brute-force maximiser; samples: backward sampling
    # against drawing from the answer's own table (which needs the joint of the searched variables)
    best = median_time(lambda: q_rows.best(**evidence), repeat)
    oracle_best = median_time(lambda: enumerate_best(prog, search, evidence), 3)
    draws = 1000
    sample = median_time(lambda: q_rows.sample(draws, rng, **evidence), max(5, repeat // 20)) / draws
    table_draws = median_time(lambda: q_rows(**evidence).draw(rng, draws), max(5, repeat // 20)) / draws
    return dict(case=f"{spec} {text}", question=per_question, row=per_row, fresh=fresh, oracle=oracle,
                cost=q.plan.cost, question_rows=per_question_untabulated, row_rows=per_row_untabulated,
                best=best, oracle_best=oracle_best, sample=sample, table_draws=table_draws)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=300)
    parser.add_argument("--rows", type=int, default=10000)
    parser.add_argument("--out", type=Path, default=ROOT / "bench" / "results" / "engine.md")
    args = parser.parse_args()
    lines = [
        "| question | per question (µs) | per batch row (µs) | untabulated: per question (µs) "
        "| untabulated: per batch row (µs) | fresh compile+ask (µs) | oracle (µs) "
        "| vs fresh | vs oracle | plan cost |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    results = []
    for spec, search, evidence in CASES:
        r = bench_case(spec, search, evidence, args.repeat, args.rows)
        results.append(r)
        lines.append(
            f"| {r['case']} | {r['question'] * 1e6:.1f} | {r['row'] * 1e6:.3f} | "
            f"{r['question_rows'] * 1e6:.1f} | {r['row_rows'] * 1e6:.3f} | {r['fresh'] * 1e6:.0f} | "
            f"{r['oracle'] * 1e6:.0f} | {r['fresh'] / r['question']:.1f}x | {r['oracle'] / r['question']:.0f}x | "
            f"{r['cost']} |"
        )
    lines += ["", "Most probable values (`q.best`, max-product) and exact samples (`q.sample`, backward sampling), "
              "untabulated questions:", "",
              "| question | best (µs) | oracle best (µs) | vs oracle | sample, per draw of 1000 (µs) "
              "| draw from the answer, per draw of 1000 (µs) |", "|---|---:|---:|---:|---:|---:|"]
    for r in results:
        lines.append(f"| {r['case']} | {r['best'] * 1e6:.1f} | {r['oracle_best'] * 1e6:.0f} | "
                     f"{r['oracle_best'] / r['best']:.0f}x | {r['sample'] * 1e6:.3f} | {r['table_draws'] * 1e6:.3f} |")
    text = "\n".join(lines)
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    header = f"# Engine benchmark\n\n`python bench/engine.py` on {platform.machine()}, {os.cpu_count()} cores, " \
             f"load average {os.getloadavg()[0]:.1f} at the end of the run.\n\n"
    tmp = args.out.with_suffix(args.out.suffix + ".tmp")
    tmp.write_text(header + text + "\n")
    tmp.replace(args.out)  # written whole or not at all


if __name__ == "__main__":
    main()
