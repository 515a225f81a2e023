"""bprog against pgmpy and pyAgrum on the bnlearn networks pgmpy ships, side by side in one process.

Run by hand (not in CI), from the repository root, with the interop extra:

    .venv/bin/python bench/peers.py                      # asia ... andes, pathfinder, munin -> bench/results/peers.md
    .venv/bin/python bench/peers.py --networks asia,alarm --queries 50 --no-write
    .venv/bin/python bench/peers.py --networks alarm --profile alarm  # adds where bprog's time goes
    .venv/bin/python bench/peers.py --sections mpe,sampling  # only those; the file keeps the other sections

Three sections (``--sections``, default all), each rewritten alone in the
results file (bench/report_file.py), which is replaced atomically:

- ``questions``, below;
- ``mpe``: the most probable configuration of every non-evidence variable given
  5 evidence values, bprog's ``q.best`` against pyAgrum's ``LazyPropagation.mpe``
  and pgmpy's ``map_query``, every answer checked (bench/peers_mpe.py);
- ``sampling``: N joint draws, and N draws given 5 evidence values, against
  pyAgrum's and pgmpy's samplers, the draws checked against exact marginals
  (bench/peers_sampling.py).

Questions: for each network, a seeded set of questions (a random target, 0-5 evidence
variables set to values drawn from the network, so never impossible), each
answered by bprog, pyAgrum's LazyPropagation (one engine, evidence and
target re-set per question) and pgmpy's VariableElimination (one engine);
all answers must agree to 1e-9. Engines run on the network with its rows
rescaled to sum to 1 (see bprog.interop.queries.normalised), the only way
engines that drop barren variables and engines that keep them can agree to
1e-9 on files that print 0.3333333 three times.

Timings are best-of-``--repeat`` per question, then the median over the
questions; each engine runs alone, its passes going through all questions in
turn, so no engine sees the same evidence twice in a row. bprog is timed twice: as it runs by default
(a question asked again answers from a table of all its answers, built on
its second use when that is small enough) and with ``tabulate=False`` (the
compiled plan executed on every call).
"""

from __future__ import annotations

import argparse
import gzip
import os
import platform
import resource
import statistics
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import bprog  # noqa: E402
from bprog.files import FilePolicy  # noqa: E402
from bprog.limits import DEFAULT_LIMITS  # noqa: E402
from bench import peers_mpe, peers_sampling  # noqa: E402
from bench.report_file import fmt, merge, ratio, table, write_atomically  # noqa: E402
from bench.timing import now, profiled, timed  # noqa: E402
from bprog.interop import example_network, libraries  # noqa: E402
from bprog.interop.queries import Query, evidence_rows, normalised, random_queries  # noqa: E402
from bprog.api import load_any  # noqa: E402
from bprog.question import Question  # noqa: E402
from bprog.engine.structure import Decomposition  # noqa: E402
from bprog.writing import dump_spec  # noqa: E402

# pathfinder and munin are larger than the default network_bytes limit (pgmpy parses about 1 MB in 20 s)
FILES = FilePolicy.make((), replace(DEFAULT_LIMITS, network_bytes=64 * 1024**2))
DEFAULT_NETWORKS = "asia,child,insurance,alarm,hailfinder,win95pts,water,andes,pathfinder,munin"
AGREEMENT = 1e-9
US, MS = 1e6, 1e3


# -- engines -----------------------------------------------------------------
class Bprog:
    def __init__(self, program, tabulate: bool | None, label: str) -> None:
        self.program, self.tabulate, self.name = program, tabulate, label
        self.compiled: dict[int, Question] = {}

    def compile(self, i: int, query: Query) -> Question:
        if i not in self.compiled:
            self.compiled[i] = Question(self.program, [query.target], list(query.evidence), tabulate=self.tabulate)
        return self.compiled[i]

    def ask(self, i: int, query: Query) -> np.ndarray:
        return self.compiled[i](**query.evidence).probs

    def first(self, query: Query) -> np.ndarray:
        return Question(self.program, [query.target], list(query.evidence), tabulate=self.tabulate)(
            **query.evidence).probs

    def batch(self, target: str, rows: dict[str, np.ndarray], limit: float) -> tuple[float, int, np.ndarray]:
        """The first call on a freshly compiled question (the median over FRESH compilations, as one
        call is at the mercy of the scheduler); its construction (which may build its answer table) is
        kept in ``self.construction``, the next call, as a controller loop makes it, in ``self.steady``."""
        constructions, firsts = [], []
        for _ in range(FRESH):  # each a first call, on a question compiled just before
            construction, question = timed(lambda: Question(self.program, [target], list(rows), tabulate=self.tabulate))
            seconds, out = timed(lambda: question.batch(rows))
            constructions.append(construction)
            firsts.append(seconds)
        self.construction = statistics.median(constructions)
        self.steady = min(timed(lambda: question.batch(rows))[0] for _ in range(3))
        return statistics.median(firsts), len(out), out


FRESH = 5  # compilations whose first batch call is timed


class PyAgrum:
    name = "pyAgrum"

    def __init__(self, program) -> None:
        self.gum = libraries.pyagrum()
        self.bn = bprog.to_pyagrum(program)
        self.engine = self.gum.LazyPropagation(self.bn)

    def _answer(self, engine, query: Query) -> np.ndarray:
        engine.eraseAllEvidence()
        engine.eraseAllTargets()
        engine.addTarget(query.target)  # a single target: pyAgrum's fastest way to one posterior
        engine.setEvidence({n: str(v) for n, v in query.evidence.items()})
        engine.makeInference()
        return np.asarray(engine.posterior(query.target).toarray())

    def ask(self, i: int, query: Query) -> np.ndarray:
        return self._answer(self.engine, query)

    def first(self, query: Query) -> np.ndarray:
        return self._answer(self.gum.LazyPropagation(self.bn), query)

    def batch(self, target: str, rows: dict[str, np.ndarray], limit: float) -> tuple[float, int, np.ndarray]:
        names = list(rows)
        n = len(rows[names[0]])
        out = np.empty((n, self.bn.variable(target).domainSize()))
        start = now()
        engine = self.gum.LazyPropagation(self.bn)
        engine.addTarget(target)
        engine.setEvidence({m: str(rows[m][0]) for m in names})
        done = 0
        for i in range(n):
            for m in names:
                engine.chgEvidence(m, str(rows[m][i]))
            engine.makeInference()
            out[i] = engine.posterior(target).toarray()
            done += 1
            if now() - start > limit:
                break
        return now() - start, done, out[:done]


class Pgmpy:
    name = "pgmpy"

    def __init__(self, program) -> None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)  # pgmpy announces its module renames on import
            from pgmpy.inference import VariableElimination
        self.ve_class = VariableElimination
        self.model = bprog.to_pgmpy(program)
        self.engine = VariableElimination(self.model)

    def _answer(self, engine, target: str, evidence: dict) -> np.ndarray:
        return np.asarray(engine.query([target], evidence=evidence, show_progress=False).values)

    def ask(self, i: int, query: Query) -> np.ndarray:
        return self._answer(self.engine, query.target, dict(query.evidence))

    def first(self, query: Query) -> np.ndarray:
        return self._answer(self.ve_class(self.model), query.target, dict(query.evidence))

    def batch(self, target: str, rows: dict[str, np.ndarray], limit: float) -> tuple[float, int, np.ndarray]:
        names = list(rows)
        n = len(rows[names[0]])
        answers = []
        start = now()
        for i in range(n):
            answers.append(self._answer(self.engine, target, {m: rows[m][i] for m in names}))
            if now() - start > limit:
                break
        return now() - start, len(answers), np.array(answers)


# -- one network ---------------------------------------------------------------
@dataclass
class Result:
    network: str
    variables: int
    queries: int
    load: dict[str, float] = field(default_factory=dict)
    first: dict[str, float] = field(default_factory=dict)  # median seconds
    per_question: dict[str, float] = field(default_factory=dict)  # median seconds
    per_pass: dict[str, list[float]] = field(default_factory=dict)  # median seconds of each pass
    answered: dict[str, int] = field(default_factory=dict)
    batch: dict[str, float] = field(default_factory=dict)  # seconds for all rows (extrapolated if cut)
    batch_done: dict[str, int] = field(default_factory=dict)
    batch_steady: dict[str, float] = field(default_factory=dict)  # bprog: the same question's next call
    batch_construction: dict[str, float] = field(default_factory=dict)  # bprog: compiling the batch's question
    batch_rows: int = 0
    batch_question: str = ""
    batch_cost: int = 0
    compile_median: float = 0.0
    compile_default_median: float = 0.0  # the default strategy's construction (tabulates when worth it)
    structure: float = 0.0  # seconds to index the program's structure (Program.model.structure), once per program
    costs: list[int] = field(default_factory=list)
    largest: list[int] = field(default_factory=list)
    disagreement: float = 0.0
    peak_rss_mb: float = 0.0
    notes: list[str] = field(default_factory=list)


def measure_loads(name: str, folder: Path, result: Result) -> None:
    """Each library reading the same plain .bif file; bprog also reading the spec converted from it."""
    plain = folder / f"{name}.bif"
    plain.write_bytes(gzip.decompress(example_network(name).read_bytes()))
    readers = libraries.pgmpy_readers()
    gum = libraries.pyagrum()
    result.load["bprog (.bif)"], program = timed(lambda: load_any(plain, FILES))
    spec = folder / f"{name}.yaml"
    spec.write_text(dump_spec(program))
    result.load["bprog (spec)"], _ = timed(lambda: bprog.load(spec))
    result.load["pgmpy"], _ = timed(lambda: readers.BIFReader(str(plain)).get_model())
    try:
        result.load["pyAgrum"], _ = timed(lambda: gum.loadBN(str(plain)))
    except gum.GumException as exc:
        result.load["pyAgrum"] = float("nan")
        message = " ".join(str(exc).replace(str(plain), plain.name).split())
        result.notes.append(f"pyAgrum's BIF reader rejects the file: {message[:110]}")


ROUNDS = 2  # each engine's passes are run this many times, the rounds apart in time (see per_question)


def per_question(engines, queries, repeat: int, budget: float, result: Result, answers: dict) -> None:
    """Each engine alone (its code and data warm, as in a program that uses one), ``repeat`` passes over all
    the questions in turn, so consecutive calls never repeat the evidence; best pass per question.

    The engines' passes are run in :data:`ROUNDS` rounds, one engine after the other in each: the machine
    slows down in spells of a few hundred milliseconds, longer than all of bprog's passes over a network
    (200 questions x 3 passes x 5 us), so one round can fall in a spell for one engine and not another;
    each engine's best over the rounds is its time outside the spells."""
    best = {e.name: [float("inf")] * len(queries) for e in engines}
    spent = {e.name: 0.0 for e in engines}
    for engine in engines:
        result.per_pass[engine.name] = []
    for _ in range(ROUNDS):
        for engine in engines:
            for _ in range(repeat):
                this_pass = []
                for i, query in enumerate(queries):
                    if spent[engine.name] > budget:
                        break
                    seconds, out = timed(lambda: engine.ask(i, query))
                    spent[engine.name] += seconds
                    this_pass.append(seconds)
                    best[engine.name][i] = min(best[engine.name][i], seconds)
                    answers.setdefault(engine.name, {})[i] = out
                if this_pass:
                    result.per_pass[engine.name].append(statistics.median(this_pass))
    for engine in engines:
        times = [t for t in best[engine.name] if t < float("inf")]
        result.answered[engine.name] = len(times)
        result.per_question[engine.name] = statistics.median(times) if times else float("nan")
        if len(times) < len(queries):
            result.notes.append(f"{engine.name}: per-question time budget ({budget:g} s) reached after "
                                f"{len(times)} of {len(queries)} questions")


def first_questions(engines, queries, budget: float, result: Result) -> None:
    """Each question answered once by a fresh engine of each kind, the engines in turn question by question
    (a slow spell of the machine then falls on all of them alike); the median per engine."""
    times: dict[str, list[float]] = {e.name: [] for e in engines}
    for query in queries:
        for engine in engines:
            if sum(times[engine.name]) > budget:
                continue
            times[engine.name].append(timed(lambda: engine.first(query))[0])
    for engine in engines:
        if len(times[engine.name]) < len(queries):
            result.notes.append(f"{engine.name}: first-question budget reached after {len(times[engine.name])} "
                                "questions")
        result.first[engine.name] = statistics.median(times[engine.name]) if times[engine.name] else float("nan")


def check_agreement(answers: dict, reference: str, result: Result, queries) -> None:
    worst = 0.0
    for name, by_query in answers.items():
        for i, out in by_query.items():
            diff = float(np.max(np.abs(np.asarray(out).reshape(-1) - answers[reference][i].reshape(-1))))
            if diff > AGREEMENT:
                result.notes.append(f"DISAGREEMENT {name} vs {reference} on {queries[i].text()}: {diff:.3g}")
            worst = max(worst, diff)
    result.disagreement = worst


def batch_workload(program, engines, rows: int, seed: int, budget: float, result: Result) -> None:
    rng = np.random.default_rng(seed)
    names = list(program.variables)
    target = names[rng.integers(len(names))]
    others = [n for n in names if n != target]
    known = [others[i] for i in sorted(rng.choice(len(others), size=min(5, len(others)), replace=False))]
    columns = evidence_rows(program, known, rows, seed=seed)
    result.batch_rows = rows
    result.batch_question = f"P({target} | {' '.join(known)})"
    result.batch_cost = Question(program, [target], known, tabulate=False).plan.cost
    reference = None
    for engine in engines:
        seconds, done, out = engine.batch(target, columns, budget)
        if hasattr(engine, "steady"):
            result.batch_steady[engine.name] = engine.steady
            result.batch_construction[engine.name] = engine.construction
        result.batch_done[engine.name] = done
        result.batch[engine.name] = seconds * rows / done
        if reference is None:
            reference = out
        elif done:
            diff = float(np.max(np.abs(out - reference[:done])))
            result.disagreement = max(result.disagreement, diff)
            if diff > AGREEMENT:
                result.notes.append(f"DISAGREEMENT on the batch, {engine.name}: {diff:.3g}")


def run_network(name: str, args) -> Result:
    with tempfile.TemporaryDirectory(prefix="bprog-peers-") as folder:
        raw = load_any(example_network(name), FILES)  # also warms pgmpy's reader up before it is timed
        result = Result(name, len(raw.variables), args.queries)
        measure_loads(name, Path(folder), result)
    program = normalised(raw)
    result.structure = timed(lambda: Decomposition(program.model.term_shapes, program.variables))[0]
    queries = random_queries(program, args.queries, seed=args.seed)
    unseen = random_queries(program, args.first, seed=args.seed + 1)  # for the first question: none compiled before
    default = Bprog(program, None, "bprog")
    plan_only = Bprog(program, False, "bprog (tabulate=False)")
    compile_times, default_times = [], []
    for i, query in enumerate(queries):
        compile_times.append(timed(lambda: plan_only.compile(i, query))[0])
        default_times.append(timed(lambda: default.compile(i, query))[0])
        for engine in (default, plan_only):  # the first call answers from the tables, the second compiles
            engine.ask(i, query)              # the row program (bprog.engine.once): asked twice, not timed
            engine.ask(i, query)
        result.costs.append(plan_only.compiled[i].plan.cost)
        result.largest.append(plan_only.compiled[i].plan.largest)
    result.compile_median = statistics.median(compile_times)
    result.compile_default_median = statistics.median(default_times)
    engines = [default, plan_only, PyAgrum(program), *([] if args.skip_pgmpy else [Pgmpy(program)])]
    answers: dict = {}
    per_question(engines, queries, args.repeat, args.budget, result, answers)
    check_agreement(answers, plan_only.name, result, queries)
    first_questions([plan_only, default, *engines[2:]], unseen, args.budget, result)
    default_first = result.first.pop(default.name)  # the default tabulate ("bprog"): the same first answer
    result.first["bprog"] = result.first.pop(plan_only.name)  # one answer: planning, no table
    result.first["bprog (default)"] = default_first
    batch_workload(program, engines, args.rows, args.seed, args.budget, result)
    result.peak_rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return result


# -- where bprog's time goes -----------------------------------------------------
def profile(name: str, args) -> str:
    program = normalised(load_any(example_network(name), FILES))
    queries = random_queries(program, args.queries, seed=args.seed)
    sections = []
    for label, tabulate in (("plan executed on every call (tabulate=False)", False),
                            ("default (answers tabulated from the second use)", None)):
        compiled = [Question(program, [q.target], list(q.evidence), tabulate=tabulate) for q in queries]
        for question, query in zip(compiled, queries):  # first and second use: tables get built here
            question(**query.evidence)
            question(**query.evidence)
        calls, body = profiled([lambda q=question, e=query.evidence: q(**e) for question, query in zip(compiled, queries)],
                               2.0, "tottime", 14)
        sections.append(f"### {name}, {label}: {calls} calls\n\n```\n{body}\n```\n")
    return "\n".join(sections)


# -- report ------------------------------------------------------------------------
def header(versions: dict[str, str]) -> str:
    """The command, when, the machine, its load and the versions, for a section of the report."""
    return (f"`{' '.join(['python', 'bench/peers.py', *sys.argv[1:]])}` — {time.strftime('%Y-%m-%d %H:%M')}, "
            f"{platform.processor() or platform.machine()}, {_cores()} cores, load average at the end "
            f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}; " + ", ".join(f"{k} {v}" for k, v in versions.items()))


def report(results: list[Result], args, profiles: str, versions: dict[str, str]) -> str:
    peers = ["pyAgrum", "pgmpy"]
    b, bp = "bprog", "bprog (tabulate=False)"
    out = [header(versions), "",
           f"{args.queries} seeded questions per network (seed {args.seed}; target random, 0-5 evidence variables "
           f"drawn from the network), best of {ROUNDS} rounds of {args.repeat} passes per question (each engine's "
           "passes in turn in each round), median over questions; bprog's "
           "questions asked twice before (a question's first call answers from the tables, its second compiles "
           "the row program the next calls run). "
           "pyAgrum: one LazyPropagation, evidence and single target re-set per question. "
           "pgmpy: one VariableElimination. All answers agree to 1e-9 on the rescaled tables (max difference in "
           "the last column).", "",
           "## Per question (plan cached), µs", "",
           table(["network", "vars", f"{b}", f"{bp}", *peers, f"pyAgrum / {b}", f"pgmpy / {b}",
                  f"pyAgrum / {bp}", f"pgmpy / {bp}", "max diff"],
                 [[r.network, str(r.variables), *(fmt(r.per_question.get(k, float("nan")), US) for k in (b, bp, *peers)),
                   ratio(r.per_question.get("pyAgrum", float("nan")), r.per_question[b]),
                   ratio(r.per_question.get("pgmpy", float("nan")), r.per_question[b]),
                   ratio(r.per_question.get("pyAgrum", float("nan")), r.per_question[bp]),
                   ratio(r.per_question.get("pgmpy", float("nan")), r.per_question[bp]),
                   f"{r.disagreement:.1e}"] for r in results]), "",
           "bprog by default builds the table of all a question's answers when the question is reused (its second "
           "call, or a batch), if the table is small (bprog.engine.answerers.choose), and looks answers up from then "
           "on; the median of each pass, µs:", "",
           table(["network", *(f"pass {k + 1}" for k in range(ROUNDS * args.repeat))],
                 [[r.network, *(fmt(s, US) for s in r.per_pass.get(b, []))] for r in results]), "",
           "## First question (planning included), ms", "",
           f"{args.first} other seeded questions (seed {args.seed + 1}), none of them compiled before, each with a "
           "fresh engine, the engines in turn question by question: bprog plans a question (tabulate=False) and answers it once, straight "
           "from the tables (bprog.engine.once; binding and the row program wait for a second call); pyAgrum "
           "builds a LazyPropagation; pgmpy a VariableElimination. bprog's compile alone is the median of "
           "constructing every question of the first section with tabulate=False; \"bprog compile (default)\" with "
           "the default strategy, which also tabulates the answers when the Known variables have few configurations. "
           "bprog indexes a program's structure once, for all its questions (\"structure, once\": "
           "Program.model.structure, built by the program's first question; not in the other columns). "
           "\"bprog (default)\" is the same first question asked with the default tabulate (no tabulate= given); "
           "\"default / bprog\" its time over bprog's (the default path must never be slower on a first call).", "",
           table(["network", "bprog", "bprog (default)", "default / bprog", "bprog compile", "bprog compile (default)",
                  "structure, once", *peers, "pyAgrum / bprog", "pgmpy / bprog"],
                 [[r.network, fmt(r.first["bprog"], MS, 2), fmt(r.first["bprog (default)"], MS, 2),
                   f"{r.first['bprog (default)'] / r.first['bprog']:.2f}", fmt(r.compile_median, MS, 2),
                   fmt(r.compile_default_median, MS, 2), fmt(r.structure, MS, 2),
                   *(fmt(r.first.get(k, float("nan")), MS, 2) for k in peers),
                   ratio(r.first.get("pyAgrum", float("nan")), r.first["bprog"]),
                   ratio(r.first.get("pgmpy", float("nan")), r.first["bprog"])] for r in results]), "",
           "## Load, ms", "",
           "bprog (.bif) reads through pgmpy's BIF reader (exact) and converts; bprog (spec) reads the converted "
           "YAML spec; pyAgrum's BIF reader keeps only single precision.", "",
           table(["network", "bprog (.bif)", "bprog (spec)", "pgmpy", "pyAgrum"],
                 [[r.network, *(fmt(r.load[k], MS) for k in ("bprog (.bif)", "bprog (spec)", "pgmpy", "pyAgrum"))]
                  for r in results]), "",
           f"## Batch: one question, {args.rows} evidence rows on the same 5 variables, ms", "",
           "bprog answers all rows in one `q.batch` call: its first call on a freshly compiled question (the median "
           f"over {FRESH} compilations), and its "
           "next call, as a controller loop asking the same question again makes it (best of 3); compiling is "
           "timed apart (\"compile\"): by default a batch is a reuse, so the first call builds the question's "
           "answer table when that pays (it was built by the compile before the default became lazy: compare "
           "compile + first call), and looks the rows up; the peers loop over the rows "
           "(pyAgrum changes the evidence on one engine). A peer cut by the time budget is extrapolated from "
           "the rows it did (count in brackets).", "",
           table(["network", "question", "plan cost", f"{b} compile", f"{b} first call", f"{b} next call",
                  f"{bp} next call",
                  *peers, f"pyAgrum / {b} first", f"pyAgrum / {b} next", f"pyAgrum / {bp} next",
                  f"pgmpy / {b} next"],
                 [[r.network, r.batch_question.replace("|", "\\|"), f"{r.batch_cost:,}",
                   fmt(r.batch_construction.get(b, float("nan")), MS, 2),
                   _batch_cell(r, b), fmt(r.batch_steady[b], MS, 2), fmt(r.batch_steady[bp], MS, 2),
                   *(_batch_cell(r, k) for k in peers),
                   ratio(r.batch.get("pyAgrum", float("nan")), r.batch[b]),
                   ratio(r.batch.get("pyAgrum", float("nan")), r.batch_steady[b]),
                   ratio(r.batch.get("pyAgrum", float("nan")), r.batch_steady[bp]),
                   ratio(r.batch.get("pgmpy", float("nan")), r.batch_steady[b])] for r in results]), "",
           "## Arithmetic of the plans", "",
           "`plan.cost`: additions in log space per evidence row, as the plan counts them; its time is bprog's "
           "per-question median with tabulate=False. ns per operation shows how far the execution is from the "
           "arithmetic (a core does about one such operation per ns).", "",
           table(["network", "median cost", "max cost", "median largest table", "bprog (tabulate=False) µs",
                  "ns per operation", "peak RSS (MB)"],
                 [[r.network, f"{statistics.median(r.costs):,.0f}", f"{max(r.costs):,}",
                   f"{statistics.median(r.largest):,.0f}", fmt(r.per_question[bp], US),
                   f"{r.per_question[bp] * 1e9 / max(statistics.median(r.costs), 1):,.0f}", f"{r.peak_rss_mb:,.0f}"]
                  for r in results]), "",
           "## Targets of issue 14", "", *targets_14(results), "",
           "## Targets of issue 6", "", *targets(results), ""]
    notes = [f"- {r.network}: {n}" for r in results for n in r.notes]
    if notes:
        out += ["## Notes", "", *notes, ""]
    if profiles:
        out += ["## Where bprog's time goes (cProfile, sorted by own time)", "", profiles]
    return "\n".join(out)


def _batch_cell(r: Result, name: str) -> str:
    if name not in r.batch:
        return "-"
    cell = fmt(r.batch[name], MS, 2)
    return cell if r.batch_done[name] >= r.batch_rows else f"~{cell} ({r.batch_done[name]})"


def targets_14(results: list[Result]) -> list[str]:
    """Issue 14's acceptance on this run: untabulated >= 10x pyAgrum, the first question faster than a fresh
    pyAgrum engine, a batch of labels >= 200x pyAgrum's loop on the first call (compile excluded; by default the
    first call builds the answer table) and the next."""
    lines = []
    for r in results:
        if "pyAgrum" not in r.per_question:
            continue
        for label, value, goal in (
                ("untabulated question (tabulate=False), pyAgrum / bprog",
                 r.per_question["pyAgrum"] / r.per_question["bprog (tabulate=False)"], 10),
                ("first question, pyAgrum / bprog", r.first["pyAgrum"] / r.first["bprog"], 1),
                (f"batch of {r.batch_rows} labels, first call, pyAgrum / bprog", r.batch["pyAgrum"] / r.batch["bprog"], 200),
                (f"batch of {r.batch_rows} labels, next call, pyAgrum / bprog",
                 r.batch["pyAgrum"] / r.batch_steady["bprog"], 200)):
            ok = value > goal if goal == 1 else value >= goal
            lines.append(f"- [{'x' if ok else ' '}] {r.network}: {label}: {value:,.1f} (goal {'>' if goal == 1 else '≥'} {goal})")
    return lines


def targets(results: list[Result]) -> list[str]:
    lines = []
    by = {r.network: r for r in results}
    order = ["asia", "child", "insurance", "alarm", "hailfinder", "win95pts", "water"]

    def check(label: str, value: float, goal: float, more: bool = True) -> None:
        ok = value >= goal if more else value <= goal
        lines.append(f"- [{'x' if ok else ' '}] {label}: {value:,.1f} (goal {'≥' if more else '≤'} {goal:g})")

    for bname in ("bprog", "bprog (tabulate=False)"):
        if "alarm" in by:
            r = by["alarm"]
            check(f"{bname}: per question, pyAgrum / bprog on alarm", r.per_question["pyAgrum"] / r.per_question[bname], 10)
        for n in order:
            if n in by and n != "alarm":
                r = by[n]
                check(f"{bname}: per question, pyAgrum / bprog on {n}", r.per_question["pyAgrum"] / r.per_question[bname], 5)
        for r in results:
            if "pgmpy" in r.per_question and r.per_question["pgmpy"] == r.per_question["pgmpy"]:
                check(f"{bname}: per question, pgmpy / bprog on {r.network}", r.per_question["pgmpy"] / r.per_question[bname], 20)
        for r in results:
            # the compile counts: since engine v2 it is where the default strategy builds its answer table
            check(f"{bname}: batch of {r.batch_rows} (compile + first call), pyAgrum / bprog on {r.network}",
                  r.batch["pyAgrum"] / (r.batch_construction[bname] + r.batch[bname]), 200)
            check(f"{bname}: batch of {r.batch_rows} (next call), pyAgrum / bprog on {r.network}",
                  r.batch["pyAgrum"] / r.batch_steady[bname], 200)
    if "alarm" in by:
        check("first question on alarm, ms", by["alarm"].first["bprog"] * MS, 10, more=False)
    if "andes" in by:
        r = by["andes"]
        lines.append(f"- [{'x' if r.answered['bprog (tabulate=False)'] == r.queries else ' '}] andes: bprog answered "
                     f"{r.answered['bprog (tabulate=False)']} of {r.queries} questions, peak RSS {r.peak_rss_mb:,.0f} MB")
    return lines


def _cores() -> int:
    return os.cpu_count() or 1


SECTIONS = ("questions", "mpe", "sampling")
TITLE = "# bprog vs pyAgrum and pgmpy on the bnlearn networks"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sections", default=",".join(SECTIONS),
                        help=f"comma-separated, from {', '.join(SECTIONS)} (default all); the file keeps the others")
    parser.add_argument("--networks", default=DEFAULT_NETWORKS, help=f"comma-separated (default {DEFAULT_NETWORKS})")
    parser.add_argument("--queries", type=int, default=200, help="questions per network (default 200)")
    parser.add_argument("--first", type=int, default=30, help="questions timed with a fresh engine (default 30)")
    parser.add_argument("--repeat", type=int, default=3, help="passes over the questions (default 3)")
    parser.add_argument("--rows", type=int, default=1000, help="evidence rows in the batch workload (default 1000)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--budget", type=float, default=60.0,
                        help="seconds an engine may spend per network and phase before it is cut (default 60)")
    parser.add_argument("--skip-pgmpy", action="store_true", help="leave pgmpy out (it is slow on large networks)")
    parser.add_argument("--mpe-questions", type=int, default=3, help="MPE questions per network (default 3)")
    parser.add_argument("--mpe-repeat", type=int, default=3, help="timings per MPE figure, best kept (default 3)")
    parser.add_argument("--pgmpy-joint", type=float, default=1e7,
                        help="largest joint (configurations) pgmpy's map_query is run on (default 1e7)")
    parser.add_argument("--samples", type=int, default=10_000, help="draws per sampling figure (default 10000)")
    parser.add_argument("--sample-repeat", type=int, default=2, help="timings per bprog/pyAgrum sampling figure (default 2)")
    parser.add_argument("--check-vars", type=int, default=6, help="variables whose sampled frequencies are checked (default 6)")
    parser.add_argument("--rejection-draws", type=float, default=1e6,
                        help="run pgmpy's rejection sampler only under about this many forward draws (default 1e6)")
    parser.add_argument("--peer-timeout", type=float, default=120.0,
                        help="seconds a guarded pgmpy call may take (default 120)")
    parser.add_argument("--profile", default="", help="also profile bprog on this network (per question, MPE)")
    parser.add_argument("--out", default=str(ROOT / "bench" / "results" / "peers.md"))
    parser.add_argument("--no-write", action="store_true", help="print the report only")
    args = parser.parse_args(argv)
    args.sections = [n.strip() for n in args.sections.split(",") if n.strip()]
    unknown = [n for n in args.sections if n not in SECTIONS]
    if unknown or not args.sections:
        parser.error(f"--sections: unknown {', '.join(unknown) or '(none given)'}; valid: {', '.join(SECTIONS)}")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    versions = {"bprog": f"{_version('bprog')} ({_git_commit()})", "numpy": np.__version__, "pgmpy": _version("pgmpy"),
                "pyAgrum": libraries.pyagrum().__version__, "Python": platform.python_version()}
    networks = [n.strip() for n in args.networks.split(",") if n.strip()]
    sections = {}
    if "questions" in args.sections:
        sections["questions"] = run_questions(networks, args, versions)
    exact = [s for s in ("mpe", "sampling") if s in args.sections]
    if exact:
        sections.update(run_exact(networks, exact, args, versions))
    text = "\n\n".join(sections[name] for name in SECTIONS if name in sections)
    print(text)
    if not args.no_write:
        out = Path(args.out)
        write_atomically(out, merge(out.read_text() if out.exists() else "", TITLE, sections, list(SECTIONS)))
    return 0


def run_questions(networks: list[str], args, versions: dict[str, str]) -> str:
    results = []
    for name in networks:
        start = now()
        results.append(run_network(name, args))
        r = results[-1]
        print(f"{name}: {now() - start:.1f} s; per question µs "
              + ", ".join(f"{k} {v * US:.1f}" for k, v in r.per_question.items())
              + f"; max diff {r.disagreement:.1e}", file=sys.stderr, flush=True)
    profiles = profile(args.profile, args) if args.profile else ""
    return report(results, args, profiles, versions)


def run_exact(networks: list[str], sections: list[str], args, versions: dict[str, str]) -> dict[str, str]:
    """The MPE and sampling sections, each network loaded once for both."""
    mpe, sampling = [], []
    for name in networks:
        start = now()
        program = normalised(load_any(example_network(name), FILES))
        bn, model = bprog.to_pyagrum(program), bprog.to_pgmpy(program)
        if "mpe" in sections:
            mpe.append(peers_mpe.run_mpe(name, program, bn, model, args))
            m = peers_mpe.summary(mpe[-1])
            print(f"{name}: MPE bprog first {m['first'] * MS:.1f} ms, repeated {m['repeated'] * MS:.2f} ms; "
                  f"checks {sum(not q.problems for q in mpe[-1].questions)}/{len(mpe[-1].questions)}",
                  file=sys.stderr, flush=True)
            if name == args.profile:
                mpe[-1].profile = peers_mpe.profile_mpe(name, program, args)
        if "sampling" in sections:
            sampling.append(peers_sampling.run_sampling(name, program, bn, model, args))
        print(f"{name}: {now() - start:.1f} s", file=sys.stderr, flush=True)
    out = {}
    if mpe:
        out["mpe"] = peers_mpe.report(mpe, header(versions), args)
    if sampling:
        out["sampling"] = peers_sampling.report(sampling, header(versions), args)
    return out


def _git_commit() -> str:
    import subprocess

    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True).stdout.strip()

    commit = git("log", "-1", "--format=%h") or "unknown commit"
    return commit + (", bprog/ with uncommitted changes" if git("status", "--porcelain", "--", "bprog") else "")


def _version(package: str) -> str:
    from importlib.metadata import version

    return version(package)


if __name__ == "__main__":
    sys.exit(main())
