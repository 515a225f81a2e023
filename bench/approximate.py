"""Approximate inference: time on a 40x40 grid, accuracy on a 12x12 grid, and the cases where the methods fail.

Run by hand (not in CI), from the repository root:

    .venv/bin/python bench/approximate.py              # -> bench/results/approximate.md
    .venv/bin/python bench/approximate.py --no-write   # print only

The grids are binary networks, each node with its left and upper neighbours
as parents, random tables from a seeded generator; evidence on 10 nodes set
to values drawn from the network (so never impossible). On the 40x40 grid
no exact answer is at hand (its treewidth is 40), so the methods are timed
and compared with each other; on the 12x12 grid the exact engine answers
too. The failure cases are small networks where the exact answer is known.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bprog.engine.approximate import ApproximateAnswer, ApproximationError, approximate  # noqa: E402
from bprog.errors import ImpossibleEvidence  # noqa: E402
from bprog.forms import Scope, Table  # noqa: E402
from bprog.interop.queries import sample_rows  # noqa: E402
from bprog.program import Program  # noqa: E402
from bprog.variables import Variable  # noqa: E402

BUDGET = 30.0  # seconds each method may take on the 40x40 grid


def node(i: int, j: int) -> str:
    return f"X{i}_{j}"


def grid_program(rows: int, cols: int, seed: int) -> Program:
    """Binary nodes X{i}_{j}, parents X{i}_{j-1} and X{i-1}_{j} where they exist, uniform random tables."""
    rng = np.random.default_rng(seed)
    variables = {node(i, j): Variable(node(i, j), (0, 1)) for i in range(rows) for j in range(cols)}
    terms = []
    for i in range(rows):
        for j in range(cols):
            parents = tuple(variables[node(a, b)] for a, b in ((i, j - 1), (i - 1, j)) if a >= 0 and b >= 0)
            raw = rng.random((2,) * len(parents) + (2,))
            probs = raw / raw.sum(axis=-1, keepdims=True)
            probs.setflags(write=False)
            terms.append(Table(Scope((variables[node(i, j)],), parents), probs))
    return Program(f"grid{rows}x{cols}", variables, tuple(terms))


def grid_question(program: Program, rows: int, cols: int, seed: int, known: int = 10) -> tuple[str, dict[str, int]]:
    """The last node (every other node is its ancestor, so none is left out as barren), and ``known`` other
    nodes set to values of one draw from the network."""
    rng = np.random.default_rng(seed)
    target = node(rows - 1, cols - 1)
    others = [n for n in program.variables if n != target]
    chosen = [others[k] for k in sorted(rng.choice(len(others), size=known, replace=False))]
    draw = sample_rows(program, 1, rng)
    return target, {n: int(draw[n][0]) for n in chosen}


def run(method: str, program: Program, target: str, evidence: dict[str, int], samples: int | None,
        seed: int = 0, **options) -> tuple[float, ApproximateAnswer]:
    kwargs = dict(options)
    if method != "lbp":
        kwargs.update(samples=samples, rng=np.random.default_rng(seed))
    start = time.perf_counter()
    answer = approximate(program.variables, program.terms, [target], evidence, method=method, **kwargs)
    return time.perf_counter() - start, answer


def describe(answer: ApproximateAnswer) -> str:
    if answer.method == "lbp":
        return f"converged {answer.converged}, last change {answer.change:.1e}"
    effective = "-" if answer.effective_samples is None else f"{answer.effective_samples:,.0f}"
    return f"{answer.samples:,} samples, effective {effective}"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(r) + " |" for r in rows]


# -- the grids ------------------------------------------------------------------------------------------------

def large_grid(args: argparse.Namespace) -> list[str]:
    program = grid_program(40, 40, args.seed)
    target, evidence = grid_question(program, 40, 40, args.seed)
    rows = []
    for method in ("lbp", "gibbs", "importance"):
        seconds, answer = run(method, program, target, evidence, args.samples, args.seed)
        stderr = f"{answer.stderr[1]:.4f}" if answer.stderr is not None else "-"
        ok = "yes" if seconds < BUDGET else "NO"
        rows.append([method, f"{seconds:.2f}", ok, f"{answer.probs[1]:.4f}", stderr, describe(answer)])
        print(f"40x40 {method}: {seconds:.2f} s", file=sys.stderr, flush=True)
    return [f"## 40x40 grid: P({target}=1 | 10 known nodes)", "",
            f"1,600 binary nodes; evidence {' '.join(f'{k}={v}' for k, v in evidence.items())}. "
            f"Sampling methods: {args.samples:,} samples. No exact answer (treewidth 40).", "",
            *table(["method", "seconds", f"under {BUDGET:g} s", "P(=1)", "stderr", "run"], rows), ""]


def small_grid(args: argparse.Namespace) -> list[str]:
    program = grid_program(12, 12, args.seed)
    rows = []
    errors: dict[str, list[float]] = {"lbp": [], "gibbs": [], "importance": []}
    zs: dict[str, list[float]] = {"gibbs": [], "importance": []}
    for q in range(args.grid_questions):
        target, evidence = grid_question(program, 12, 12, args.seed + q)
        exact = program.question([target], list(evidence))(**evidence).probs
        for method in errors:
            _, answer = run(method, program, target, evidence, args.samples, args.seed + q)
            error = float(np.abs(answer.probs - exact).max())
            errors[method].append(error)
            if answer.stderr is not None:
                beyond = np.maximum(np.abs(answer.probs - exact) - 1e-12, 0.0)  # rounding is not an error
                zs[method].append(float(np.max(beyond / np.maximum(answer.stderr, 1e-300))))
    for method, errs in errors.items():
        z = f"{max(zs[method]):.2f}" if method in zs else "-"
        rows.append([method, f"{np.median(errs):.1e}", f"{max(errs):.1e}", z])
    return ["## 12x12 grid against the exact answer", "",
            f"{args.grid_questions} questions (the bottom-right node, 10 known nodes drawn per question); "
            f"sampling methods: {args.samples:,} samples.", "",
            *table(["method", "median max abs error", "largest", "largest error / stderr"], rows), ""]


# -- where the methods fail ----------------------------------------------------------------------------------

def chain(epsilon: float, length: int = 12) -> tuple[Program, str, dict[str, int]]:
    """X0 -> X1 -> ... with P(X_{i+1} = X_i) = 1 - epsilon, P(X0 = 1) = 0.2; X_last = 1 known."""
    variables = {f"X{i}": Variable(f"X{i}", (0, 1)) for i in range(length)}
    copy = np.array([[1 - epsilon, epsilon], [epsilon, 1 - epsilon]])
    terms = [Table(Scope((variables["X0"],)), np.array([0.8, 0.2]))]
    terms += [Table(Scope((variables[f"X{i}"],), (variables[f"X{i - 1}"],)), copy) for i in range(1, length)]
    return Program("chain", variables, tuple(terms)), "X0", {f"X{length - 1}": 1}


def rare_cause(prior: float, children: int = 8) -> tuple[Program, str, dict[str, int]]:
    """A rare root R (P(R=1) = prior) and ``children`` noisy reports of it (0.9 / 0.1), all reporting 1."""
    r = Variable("R", (0, 1))
    variables = {"R": r, **{f"C{i}": Variable(f"C{i}", (0, 1)) for i in range(children)}}
    report = np.array([[0.9, 0.1], [0.1, 0.9]])
    terms = [Table(Scope((r,)), np.array([1 - prior, prior]))]
    terms += [Table(Scope((variables[f"C{i}"],), (r,)), report) for i in range(children)]
    return Program("rare", variables, tuple(terms)), "R", {f"C{i}": 1 for i in range(children)}


def xor_loop(epsilon: float) -> tuple[Program, str, dict[str, int]]:
    """A, B roots (P(=1) 0.3, 0.6); C = A xor B, D = A or B, each true with probability 1 - epsilon; C=1, D=1
    known: the evidence leaves two configurations, (A, B) = (1, 0) or (0, 1), apart by two flips."""
    a, b, c, d = (Variable(n, (0, 1)) for n in "ABCD")

    def noisy(truth: Callable[[int, int], bool]) -> np.ndarray:  # axes: A, B, child
        return np.array([[[epsilon, 1 - epsilon] if truth(x, y) else [1 - epsilon, epsilon] for y in (0, 1)]
                         for x in (0, 1)])

    terms = (Table(Scope((a,)), np.array([0.7, 0.3])), Table(Scope((b,)), np.array([0.4, 0.6])),
             Table(Scope((c,), (a, b)), noisy(lambda x, y: x != y)),
             Table(Scope((d,), (a, b)), noisy(lambda x, y: bool(x or y))))
    return Program("xor", {"A": a, "B": b, "C": c, "D": d}, terms), "A", {"C": 1, "D": 1}


@dataclass
class Failure:
    title: str
    build: Callable[[float], tuple[Program, str, dict[str, int]]]
    settings: tuple[float, ...]
    label: str


FAILURES = [
    Failure("Near-deterministic chain (12 nodes, X11=1 known, asking X0)", chain, (0.1, 0.01, 0.001, 0.0), "epsilon"),
    Failure("Unlikely evidence: a rare cause reported by 8 noisy children", rare_cause, (1e-2, 1e-4, 1e-6, 1e-9),
            "P(R=1)"),
    Failure("Deterministic loop: C = A xor B, D = A or B, both known true", xor_loop, (0.1, 0.01, 0.0), "epsilon"),
]


def failures(args: argparse.Namespace) -> list[str]:
    out = ["## Where the methods fail", "",
           f"Exact answer by the exact engine; sampling methods with {args.failure_samples:,} samples, seed "
           f"{args.seed}.", ""]
    for case in FAILURES:
        rows = []
        for setting in case.settings:
            program, target, evidence = case.build(setting)
            exact = program.question([target], list(evidence))(**evidence).probs
            for method in ("lbp", "gibbs", "importance"):
                try:
                    _, answer = run(method, program, target, evidence, args.failure_samples, args.seed)
                except ApproximationError as exc:
                    rows.append([f"{setting:g}", method, f"{exact[1]:.4g}", "error", "-", "-", str(exc)[:90]])
                    continue
                se = "-" if answer.stderr is None else f"{answer.stderr[1]:.2g}"
                rows.append([f"{setting:g}", method, f"{exact[1]:.4g}", f"{answer.probs[1]:.4g}",
                             f"{abs(answer.probs[1] - exact[1]):.1e}", se, describe(answer)])
        out += [f"### {case.title}", "", *table([case.label, "method", "exact P(=1)", "answer", "error", "stderr",
                                                 "run"], rows), ""]
    return out


def random_program(rng: np.random.Generator, zeros: float) -> Program:
    """A DAG of 6 variables (2-3 values, up to 2 parents); each table entry is 0 with probability ``zeros``
    (the first entry of a row stays positive, so every row has mass)."""
    variables = {f"V{i}": Variable(f"V{i}", tuple(range(int(rng.integers(2, 4))))) for i in range(6)}
    names = list(variables)
    terms = []
    for i, name in enumerate(names):
        parents = tuple(variables[names[k]] for k in sorted(rng.choice(i, size=min(i, int(rng.integers(0, 3))),
                                                                       replace=False))) if i else ()
        shape = tuple(v.card for v in parents) + (variables[name].card,)
        raw = rng.random(shape) * (rng.random(shape) >= zeros)
        raw[..., 0] += 1e-3
        probs = raw / raw.sum(axis=-1, keepdims=True)
        probs.setflags(write=False)
        terms.append(Table(Scope((variables[name],), parents), probs))
    return Program("random", variables, tuple(terms))


def random_with_zeros(args: argparse.Namespace) -> list[str]:
    """How often each method misses on small random programs, as tables get more zeros."""
    rows = []
    for zeros in (0.0, 0.2, 0.4, 0.6):
        rng = np.random.default_rng(args.seed)
        counts = {m: {"asked": 0, "refused": 0, "missed": 0, "worst": 0.0} for m in ("lbp", "gibbs", "importance")}
        for _ in range(args.random_programs):
            program = random_program(rng, zeros)
            names = list(program.variables)
            target = names[int(rng.integers(len(names)))]
            known = [n for n in names if n != target and rng.random() < 0.4]
            evidence = {n: int(rng.integers(program.variables[n].card)) for n in known}
            try:
                exact = program.question([target], known)(**evidence).probs
            except ImpossibleEvidence:  # not a question for an approximate method
                continue
            for method, count in counts.items():
                count["asked"] += 1
                try:
                    _, answer = run(method, program, target, evidence, 2_000, args.seed)
                except ApproximationError:
                    count["refused"] += 1
                    continue
                error = float(np.abs(answer.probs - exact).max())
                count["worst"] = max(count["worst"], error)
                if answer.stderr is None:
                    count["missed"] += error > 0.01
                else:
                    slack = 4 * answer.stderr + 1 / answer.samples
                    count["missed"] += bool(np.any(np.abs(answer.probs - exact) > slack))
        for method, count in counts.items():
            rows.append([f"{zeros:g}", method, str(count["asked"]), str(count["refused"]), str(count["missed"]),
                         f"{count['worst']:.3f}"])
    return ["### Random small programs with zeros in their tables", "",
            f"{args.random_programs} programs per row (6 variables, 2-3 values, up to 2 parents, about 40% of the "
            "variables known, values drawn at random; impossible evidence skipped); 2,000 samples. 'missed': "
            "sampling answers outside 4 standard errors (plus 1/samples), LBP answers more than 0.01 off; "
            "'refused': the method raised ApproximationError (no positive-weight sample, or vanished messages).", "",
            *table(["P(entry = 0)", "method", "asked", "refused", "missed", "largest error"], rows), ""]


def write_atomically(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, prefix=path.name + ".", delete=False) as tmp:
        tmp.write(text)
        tmp.flush()
        os.fsync(tmp.fileno())
    os.replace(tmp.name, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=20_000, help="samples of the sampling methods on the grids")
    parser.add_argument("--failure-samples", type=int, default=20_000)
    parser.add_argument("--grid-questions", type=int, default=10, help="questions on the 12x12 grid")
    parser.add_argument("--random-programs", type=int, default=200, help="small random programs per zero rate")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default=str(ROOT / "bench" / "results" / "approximate.md"))
    parser.add_argument("--no-write", action="store_true", help="print the report only")
    args = parser.parse_args(argv)
    head = ["# Approximate inference", "",
            f"`{' '.join(['python', 'bench/approximate.py', *sys.argv[1:]])}` — {time.strftime('%Y-%m-%d %H:%M')}, "
            f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, numpy {np.__version__}; "
            f"load average at the start {' '.join(f'{x:.1f}' for x in os.getloadavg())}", ""]
    body = large_grid(args) + small_grid(args) + failures(args) + random_with_zeros(args)
    end = [f"Load average at the end: {' '.join(f'{x:.1f}' for x in os.getloadavg())}.", ""]
    text = "\n".join(head + body + end)
    print(text)
    if not args.no_write:
        write_atomically(Path(args.out), text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
