"""The MPE section of bench/peers.py: the most probable configuration of every non-evidence variable.

Per network, a few seeded questions with 5 evidence values drawn from the
network. bprog: ``q.best`` by max-product, timed as "first" (compile and
answer, a fresh question) and "repeated" (answer on a compiled question).
pyAgrum: ``LazyPropagation.mpe()`` with the evidence set ("first" a fresh
engine, "repeated" the same engine with the evidence set again). pgmpy:
``VariableElimination.map_query``, which builds the joint of the searched
variables: run only when that joint is small, in a forked child under a memory
limit and a timeout (bench/guard.py).

Every answer is checked (bench/checks.py): bprog's configuration against
naive elimination, its p against log P(evidence), local optimality; a peer's
configuration must not have a higher joint than bprog's.
"""

from __future__ import annotations

import math
import statistics
import warnings
from dataclasses import dataclass, field

from bench.checks import close, mpe_check
from bench.guard import guarded
from bench.peers_exact import evidence_sets, indices, plan_search_all, refusal_note, search_all
from bench.report_file import big, cell, fmt, ratio, table
from bench.timing import best_of, profiled, timed
from bprog.engine.budget import MemoryBudgetError
from bprog.engine.oracle import log_joint
from bprog.engine.semiring import MAX

ACCEPTANCE = ("andes", "munin", "pathfinder")
PEERS = ("pyAgrum", "pgmpy")
MS = 1e3


@dataclass
class PeerAnswer:
    first: float = math.nan
    repeated: float = math.nan
    failure: str = ""
    verdict: str = ""  # "same", "tie", "worse by ...", "BETTER by ..." (a bprog bug)


@dataclass
class MpeQuestion:
    evidence: dict
    searched: int
    largest: int = 0
    cost: int = 0
    compile: float = math.nan
    first: float = math.nan
    repeated: float = math.nan
    log_p: float = math.nan
    configuration: dict[str, int] = field(default_factory=dict)  # value indices
    problems: list[str] = field(default_factory=list)
    refusal: str = ""
    peers: dict[str, PeerAnswer] = field(default_factory=dict)


@dataclass
class MpeResult:
    network: str
    variables: int
    questions: list[MpeQuestion] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    profile: str = ""  # where bprog's time goes (--profile)


def run_mpe(name: str, program, bn, pgmpy_model, args) -> MpeResult:
    result = MpeResult(name, len(program.variables))
    for evidence in evidence_sets(program, args.mpe_questions, args.seed):
        question = _bprog(program, evidence, args)
        result.questions.append(question)
        if question.problems and math.isnan(question.first):
            continue
        ours = question.configuration
        question.peers["pyAgrum"] = _verdict(program, evidence, _pyagrum(bn, evidence, args), ours)
        question.peers["pgmpy"] = _verdict(program, evidence, _pgmpy(pgmpy_model, program, evidence, args), ours)
    return result


def _bprog(program, evidence: dict, args) -> MpeQuestion:
    known = list(evidence)
    out = MpeQuestion(evidence, len(program.variables) - len(known))
    try:
        planned = plan_search_all(program, known, MAX)
    except MemoryBudgetError as exc:
        out.problems.append(f"max plan over the default budget: {exc}")
        return out
    out.largest, out.cost, out.refusal = planned.largest, planned.cost, planned.refusal

    def first():
        compiled, q = timed(lambda: search_all(program, planned.search, known))
        return compiled, q, q.best(**evidence)

    firsts = [timed(first) for _ in range(args.mpe_repeat)]
    out.first = min(seconds for seconds, _ in firsts)
    out.compile = min(compiled for _, (compiled, _, _) in firsts)
    q, best = firsts[0][1][1], firsts[0][1][2]
    out.repeated = best_of(lambda: q.best(**evidence), args.mpe_repeat)
    out.configuration = indices(program, best.values)
    out.log_p = best.log_p
    out.problems += mpe_check(program, indices(program, evidence), out.configuration, best.log_p).problems()
    return out


def _pyagrum(bn, evidence: dict, args) -> tuple[dict | None, PeerAnswer]:
    from bprog.interop import libraries

    gum = libraries.pyagrum()
    answer = PeerAnswer()
    labelled = {n: str(v) for n, v in evidence.items()}

    def ask(engine):
        engine.eraseAllEvidence()
        engine.setEvidence(labelled)
        return engine.mpe()

    try:
        answer.first, instantiation = timed(lambda: ask(gum.LazyPropagation(bn)))
        engine = gum.LazyPropagation(bn)
        ask(engine)
        answer.repeated = best_of(lambda: ask(engine), args.mpe_repeat)
    except Exception as exc:  # pyAgrum's failures ("Empty tensor") are results to report
        answer.failure = _short(exc)
        return None, answer
    labels = {instantiation.variable(i).name(): instantiation.variable(i).label(instantiation.val(i))
              for i in range(instantiation.nbrDim())}
    return labels, answer


def _pgmpy(model, program, evidence: dict, args) -> tuple[dict | None, PeerAnswer]:
    answer = PeerAnswer()
    search = [n for n in program.variables if n not in evidence]
    joint = math.prod(program.variables[n].card for n in search)
    if joint > args.pgmpy_joint:
        answer.failure = f"skipped (joint of {big(joint)} configurations)"
        return None, answer
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        from pgmpy.inference import VariableElimination

    def work():
        first, found = timed(lambda: VariableElimination(model).map_query(
            variables=search, evidence=dict(evidence), show_progress=False))
        engine = VariableElimination(model)
        repeated = min(timed(lambda: engine.map_query(variables=search, evidence=dict(evidence),
                                                      show_progress=False))[0] for _ in range(args.mpe_repeat))
        return first, repeated, {n: str(v) for n, v in found.items()}

    outcome = guarded(work, args.peer_timeout)
    if not outcome.ok:
        answer.failure = outcome.error
        return None, answer
    answer.first, answer.repeated, labels = outcome.value
    return labels, answer


def _verdict(program, evidence: dict, found: tuple[dict | None, PeerAnswer], ours: dict[str, int]) -> PeerAnswer:
    """How a peer's configuration (labels) compares with bprog's (indices), by their log joints."""
    labels, answer = found
    if labels is None:
        return answer
    by_label = {n: {str(value): i for i, value in enumerate(v.values)} for n, v in program.variables.items()}
    theirs = {n: by_label[n][label] for n, label in labels.items() if n not in evidence}
    if set(theirs) != set(ours):
        answer.verdict = f"incomplete: {len(theirs)} of {len(ours)} variables"
        return answer
    known = indices(program, evidence)
    mine, other = log_joint(program, {**known, **ours}), log_joint(program, {**known, **theirs})
    if close(other, mine):
        differing = sum(theirs.get(n) != i for n, i in ours.items())
        answer.verdict = "same" if not differing else f"tie ({differing} variables differ)"
    elif other < mine:
        answer.verdict = f"worse by {mine - other:.3g} (log)"
    else:
        answer.verdict = f"BETTER by {other - mine:.3g} (log): bprog is not optimal"
    return answer


def _short(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())[:120]}"


# -- where bprog's time goes -----------------------------------------------------
def profile_mpe(name: str, program, args) -> str:
    evidence = evidence_sets(program, args.mpe_questions, args.seed)
    searched = [plan_search_all(program, list(known), MAX).search for known in evidence]
    calls, body = profiled([lambda k=known, s=search: search_all(program, s, list(k)).best(**k)
                            for known, search in zip(evidence, searched)], 3.0, "cumulative", 24)
    return f"### {name}, MPE \"first\" (a fresh question compiled and answered): {calls} questions\n\n```\n{body.rstrip()}\n```\n"


def summary(result: MpeResult) -> dict[str, float]:
    answered = [q for q in result.questions if not math.isnan(q.first)]
    return {key: statistics.median(getattr(q, key) for q in answered) if answered else math.nan
            for key in ("compile", "first", "repeated")}


# -- report ------------------------------------------------------------------------
def report(results: list[MpeResult], header: str, args) -> str:
    rows, detail = [], []
    for r in results:
        medians = summary(r)
        peer = {name: _peer_medians(r, name) for name in PEERS}
        answered = [q for q in r.questions if not math.isnan(q.first)]
        ok = sum(not q.problems for q in r.questions)
        rows.append([r.network, str(r.variables), str(r.questions[0].searched if r.questions else "-"),
                     f"{statistics.median(q.largest for q in answered):,.0f}" if answered else "-",
                     f"{statistics.median(q.cost for q in answered):,.0f}" if answered else "-",
                     *(fmt(medians[k], MS, 2) for k in ("compile", "first", "repeated")),
                     *(_peer_cell(r, name, peer[name][k]) for name in PEERS for k in (0, 1)),
                     *(_peer_ratio(r, name, key) for name in PEERS for key in ("first", "repeated")),
                     f"{ok}/{len(r.questions)} ok", cell(_verdicts(r))])
        for i, q in enumerate(r.questions):
            detail.append([r.network, str(i + 1), cell(" ".join(f"{k}={v}" for k, v in q.evidence.items())),
                           fmt(q.first, MS, 2), fmt(q.repeated, MS, 2), f"{q.log_p:.6g}",
                           *(cell(_peer_detail(q.peers.get(name))) for name in PEERS),
                           cell("; ".join(q.problems) or "ok")])
    out = ["## MPE: the most probable configuration of every non-evidence variable, ms", "", header, "",
           f"{args.mpe_questions} seeded questions per network (seed {args.seed}), each with 5 evidence values drawn "
           "from the network (never impossible); medians over the questions. bprog: `q.best` by max-product; "
           "\"first\" compiles a fresh question and answers (best of "
           f"{args.mpe_repeat}; \"compile\" is that construction alone), \"repeated\" answers on the compiled "
           f"question (best of {args.mpe_repeat}). pyAgrum: `LazyPropagation.mpe()` with the evidence set, "
           "\"first\" on a fresh engine, \"repeated\" on an engine that has answered. pgmpy: "
           "`VariableElimination.map_query` over every searched variable, which builds their joint: run only "
           f"when it has at most {args.pgmpy_joint:,.0f} configurations, in a forked child (4 GiB above the "
           f"parent, {args.peer_timeout:g} s). Checks on every bprog answer: its log joint equals "
           "`naive_elimination(..., maximise=all non-evidence)` to 1e-9 relative, log_p + log P(evidence) equals "
           "the log joint, and no single-variable change raises the joint; a peer's configuration must not have "
           "a higher joint than bprog's (\"same\": the same configuration; \"tie\": another one with the same "
           "joint). Plan: largest table (entries) and cost of the max-product plan. Ratios: the median, over the "
           "questions a peer answered, of its time over bprog's on the same question.", "",
           table(["network", "vars", "searched", "plan largest", "plan cost", "bprog compile", "bprog first",
                  "bprog repeated", "pyAgrum first", "pyAgrum repeated", "pgmpy first", "pgmpy repeated",
                  "pyAgrum / bprog first", "pyAgrum / bprog repeated", "pgmpy / bprog first",
                  "pgmpy / bprog repeated", "bprog checks", "peers' configurations"], rows), "",
           "## MPE per question, ms", "",
           table(["network", "#", "evidence", "bprog first", "bprog repeated", "bprog log_p", "pyAgrum",
                  "pgmpy", "bprog checks"], detail), "",
           "## MPE acceptance: 5 evidence values, under a second once loaded", "", *acceptance(results), ""]
    notes = _notes(results)
    if notes:
        out += ["## MPE notes", "", *notes, ""]
    profiles = [r.profile for r in results if r.profile]
    if profiles:
        out += ["## Where bprog's MPE time goes (cProfile, sorted by cumulative time)", "", *profiles]
    return "\n".join(out)


def acceptance(results: list[MpeResult]) -> list[str]:
    lines = []
    for r in results:
        if r.network not in ACCEPTANCE:
            continue
        for key in ("first", "repeated"):
            times = [getattr(q, key) for q in r.questions]
            worst = max(times) if times and not any(math.isnan(t) for t in times) else math.nan
            lines.append(f"- [{'x' if worst < 1.0 else ' '}] {r.network}: bprog \"{key}\" under 1 s on all "
                         f"{len(times)} questions: slowest {fmt(worst, MS, 1)} ms")
    return lines


def _notes(results: list[MpeResult]) -> list[str]:
    notes = [refusal_note([(r.network, q.refusal) for r in results for q in r.questions])]
    failed: dict[tuple[str, str], dict[str, int]] = {}
    for r in results:
        for q in r.questions:
            for name, answer in q.peers.items():
                if answer.failure and not answer.failure.startswith("skipped"):
                    by_network = failed.setdefault((name, answer.failure), {})
                    by_network[r.network] = by_network.get(r.network, 0) + 1
    for (name, failure), by_network in failed.items():
        where = ", ".join(f"{n} ({k} of {len(next(r for r in results if r.network == n).questions)})"
                          for n, k in by_network.items())
        notes.append(f"- {name} failed with `{cell(failure)}` on: {where}")
    return [n for n in notes if n] + [note for r in results for note in r.notes]


def _peer_medians(r: MpeResult, name: str) -> tuple[float, float]:
    answered = [q.peers[name] for q in r.questions if name in q.peers and not q.peers[name].failure]
    if not answered:
        return math.nan, math.nan
    return statistics.median(a.first for a in answered), statistics.median(a.repeated for a in answered)


def _peer_ratio(r: MpeResult, name: str, key: str) -> str:
    """The median over the questions the peer answered of its time over bprog's on the same question."""
    ratios = [getattr(q.peers[name], key) / getattr(q, key) for q in r.questions
              if name in q.peers and not q.peers[name].failure]
    return ratio(statistics.median(ratios), 1.0) if ratios else "-"


def _peer_cell(r: MpeResult, name: str, seconds: float) -> str:
    if seconds == seconds:
        failed = sum(1 for q in r.questions if name in q.peers and q.peers[name].failure)
        return fmt(seconds, MS, 2) + (f" ({failed} failed)" if failed else "")
    failures = [q.peers[name].failure for q in r.questions if name in q.peers]
    return cell(_short_failure(failures[0])) if failures else "-"


def _short_failure(failure: str) -> str:
    if failure.startswith("skipped (joint of "):
        return "skipped (joint " + failure.split("joint of ")[1].split(" ")[0] + ")"
    return "failed: " + failure.split("Fatal error: ")[-1][:40]


def _peer_detail(answer: PeerAnswer | None) -> str:
    if answer is None:
        return "-"
    if answer.failure:
        return answer.failure[:70]
    return f"{fmt(answer.first, MS, 2)} / {fmt(answer.repeated, MS, 2)}: {answer.verdict}"


def _verdicts(r: MpeResult) -> str:
    parts = []
    for name in PEERS:
        counts: dict[str, int] = {}
        for q in r.questions:
            answer = q.peers.get(name)
            if answer is not None:
                key = answer.verdict or ("skipped" if answer.failure.startswith("skipped") else "failed")
                counts[key] = counts.get(key, 0) + 1
        if counts:
            parts.append(f"{name}: " + ", ".join(f"{k} {v}" for k, v in counts.items()))
    return "; ".join(parts) or "-"
