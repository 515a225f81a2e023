"""Loading a spec and the one-shot CLI, against pyAgrum, in paired runs (issue 14).

Run by hand (not in CI), from the repository root, with the interop extra:

    .venv/bin/python bench/load.py                          # -> bench/results/load.md
    .venv/bin/python bench/load.py --networks alarm --runs 5 --no-write

- ``load``: each network's .bif (from pgmpy's bnlearn files) converted to a
  spec by ``bprog convert``; then, in this process and in turn, pyAgrum's
  ``loadBN`` of the .bif, ``bprog.load`` of the spec without the cache
  (``cache=False``: read, validate, build) and with it warm (the program cache
  in a temporary folder, bprog.cache). Each is the median of ``--repeat`` calls; the ratios are
  of those medians.
- ``cli``: ``bprog ask alarm.yaml "P(VENTALV | CVP=HIGH SAO2=LOW)"`` (cache warm) against a
  Python script that does the same with pyAgrum (load the .bif, LazyPropagation, evidence, posterior),
  each a fresh process; the two alternate, ``--runs`` pairs, and the table gives the medians and the
  median of the pairs' ratios. Bytecode caching is on for these runs (PYTHONDONTWRITEBYTECODE is
  removed from their environment): startup is what is measured.
"""

from __future__ import annotations

import argparse
import gzip
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from bench.report_file import cell, fmt, merge, table, write_atomically  # noqa: E402
from bench.timing import median_time  # noqa: E402

RESULTS = ROOT / "bench" / "results" / "load.md"
TITLE = "# Loading a spec and the one-shot CLI, bprog vs pyAgrum"
NETWORKS = "alarm,insurance,pathfinder,munin"
QUESTION = ("alarm", "VENTALV", {"CVP": "HIGH", "SAO2": "LOW"})
MS = 1e3

PYAGRUM_SCRIPT = """\
import sys
import pyagrum as gum
bn = gum.loadBN(sys.argv[1])
engine = gum.LazyPropagation(bn)
engine.setEvidence({evidence!r})
engine.makeInference()
print(engine.posterior({target!r}))
"""


def convert(name: str, folder: Path) -> tuple[Path, Path]:
    """The network's plain .bif and the spec ``bprog convert`` writes from it."""
    from bprog.interop import example_network

    bif, spec = folder / f"{name}.bif", folder / f"{name}.yaml"
    bif.write_bytes(gzip.decompress(example_network(name).read_bytes()))
    run = subprocess.run([sys.executable, "-m", "bprog.cli", "convert", str(bif), "--out", str(spec),
                          "--max", "network_bytes=64M", "--no-cache"], capture_output=True, text=True)
    if run.returncode != 0:
        raise SystemExit(f"bprog convert {bif.name} failed: {run.stderr.strip()}")
    return bif, spec


def measure_loads(names: list[str], folder: Path, repeat: int) -> list[list[str]]:
    import bprog
    from bprog.interop import libraries

    gum = libraries.pyagrum()
    rows = []
    for name in names:
        bif, spec = convert(name, folder)
        gum.loadBN(str(bif))
        bprog.load(spec)  # warms the cache (and the imports)
        agrum = median_time(lambda: gum.loadBN(str(bif)), repeat)
        fresh = median_time(lambda: bprog.load(spec, cache=False), repeat)
        cached = median_time(lambda: bprog.load(spec), repeat)
        rows.append([name, fmt(agrum, MS, 2), fmt(fresh, MS, 2), fmt(cached, MS, 2),
                     f"{fresh / agrum:.2f}x", f"{cached / agrum:.2f}x"])
        print(f"{name}: pyAgrum {agrum * MS:.2f} ms, bprog uncached {fresh * MS:.2f}, cached {cached * MS:.2f}",
              file=sys.stderr)
    return rows


def wall(argv: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    run = subprocess.run(argv, env=env, capture_output=True, text=True)
    took = time.perf_counter() - start
    if run.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed: {run.stderr.strip()}")
    return took


def measure_cli(folder: Path, runs: int) -> tuple[list[list[str]], str]:
    name, target, evidence = QUESTION
    bif, spec = convert(name, folder)
    script = folder / "pyagrum_ask.py"
    script.write_text(PYAGRUM_SCRIPT.format(evidence=evidence, target=target))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["BPROG_CACHE_DIR"] = str(folder / "cache")
    question = f"P({target} | {' '.join(f'{k}={v}' for k, v in evidence.items())})"
    bprog_argv = [str(Path(sys.executable).with_name("bprog")), "ask", str(spec), question]
    agrum_argv = [sys.executable, str(script), str(bif)]
    for argv in (bprog_argv, agrum_argv):  # warm: the cache entry, the bytecode, the file system's cache
        wall(argv, env)
    pairs = []
    for i in range(runs):
        order = (bprog_argv, agrum_argv) if i % 2 == 0 else (agrum_argv, bprog_argv)
        took = {id(argv): wall(argv, env) for argv in order}
        pairs.append((took[id(bprog_argv)], took[id(agrum_argv)]))
    ours = statistics.median(p[0] for p in pairs)
    theirs = statistics.median(p[1] for p in pairs)
    ratios = [p[0] / p[1] for p in pairs]
    ratio = statistics.median(ratios)
    low, _, high = statistics.quantiles(ratios, n=4) if len(ratios) > 1 else (ratio, ratio, ratio)
    print(f"cli: bprog ask {ours:.3f} s, pyAgrum script {theirs:.3f} s, ratio {ratio:.2f} (quartiles {low:.2f}-"
          f"{high:.2f})", file=sys.stderr)
    rows = [[cell(f"`bprog ask {name}.yaml \"{question}\"` (cache warm)"), f"{ours:.3f}", f"{theirs:.3f}", f"{ratio:.2f}x",
             f"{low:.2f}-{high:.2f}"]]
    return rows, question


def header(runs_line: str) -> str:
    import numpy

    from bprog.interop import libraries

    return (f"`{runs_line}` — {time.strftime('%Y-%m-%d %H:%M')}, {platform.machine()}, {os.cpu_count()} cores, "
            f"load average at the end {' '.join(f'{x:.1f}' for x in os.getloadavg())}; numpy {numpy.__version__}, "
            f"pyAgrum {libraries.pyagrum().__version__}, Python {platform.python_version()}")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--networks", default=NETWORKS, help=f"comma-separated (default {NETWORKS})")
    parser.add_argument("--repeat", type=int, default=15, help="calls per in-process load timing (median)")
    parser.add_argument("--runs", type=int, default=21, help="paired CLI runs (median)")
    parser.add_argument("--sections", default="load,cli", help="load, cli or both (default)")
    parser.add_argument("--no-write", action="store_true", help="print the report instead of writing it")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    sections = args.sections.split(",")
    command = "python bench/load.py " + " ".join(argv if argv is not None else sys.argv[1:])
    new: dict[str, str] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        os.environ["BPROG_CACHE_DIR"] = str(folder / "cache")  # never the user's cache
        if "load" in sections:
            rows = measure_loads(args.networks.split(","), folder, args.repeat)
            new["load"] = "\n".join([
                header(command.strip()), "",
                f"Median of {args.repeat} calls each, in one process, in turn per network; the spec is the "
                "network converted by `bprog convert`. pyAgrum's BIF reader keeps single precision.", "",
                table(["network", "pyAgrum loadBN (.bif), ms", "bprog.load uncached, ms", "bprog.load cached, ms",
                       "uncached / pyAgrum", "cached / pyAgrum"], rows), ""])
        if "cli" in sections:
            rows, _ = measure_cli(folder, args.runs)
            new["cli"] = "\n".join([
                header(command.strip()), "",
                f"Wall time of a fresh process, {args.runs} pairs run alternately (which goes first alternates), "
                "bytecode caching on; seconds, medians, and the median of the pairs' ratios with their quartiles "
                "(how much the machine's load moves them). The pyAgrum "
                "script loads the .bif, builds a LazyPropagation, sets the evidence and prints the posterior.", "",
                table(["command", "bprog, s", "pyAgrum script, s", "bprog / pyAgrum", "ratio quartiles"], rows), ""])
    text = merge(RESULTS.read_text() if RESULTS.exists() else "", TITLE, new, ["load", "cli"])
    if args.no_write:
        print(text)
    else:
        write_atomically(RESULTS, text)
        print(f"wrote {RESULTS.relative_to(ROOT)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
