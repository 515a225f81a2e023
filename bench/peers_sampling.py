"""The sampling section of bench/peers.py: N joint draws, without and with evidence.

Without evidence: bprog's ``program.sample`` (ancestral) against pyAgrum's
``BNDatabaseGenerator.drawSamples`` and pgmpy's ``forward_sample``. With 5
evidence values drawn from the network: bprog's ``q.sample`` over every other
variable (exact: forward filtering, backward sampling) against pgmpy's
``rejection_sample`` (run only when about N / P(evidence) forward draws stay
under a limit) and ``likelihood_weighted_sample``. pgmpy runs in a forked child
under a memory limit and a timeout (bench/guard.py), with one job.

Every engine's draws are checked against exact answers (bench/checks.py): the
marginals of a few seeded variables and the joints of each with a parent,
each frequency within 5 standard errors plus one draw (likelihood weighting:
over its effective sample size).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from bench.checks import sampling_failures
from bench.guard import guarded
from bench.peers_exact import evidence_sets, plan_search_all, refusal_note, search_all
from bench.report_file import cell, fmt, ratio, table
from bench.timing import best_of, timed
from bprog.engine.budget import MemoryBudgetError
from bprog.engine.oracle import naive_elimination
from bprog.engine.semiring import SUM

WEIGHT = "_weight"  # pgmpy's column of likelihood weights
MS = 1e3
JOINT = ("bprog", "pyAgrum", "pgmpy")
CONDITIONAL = ("bprog", "pgmpy rejection", "pgmpy likelihood weighting")


@dataclass
class Draws:
    """One engine's timed draws: seconds, or why there are none, and what the check found."""

    seconds: float = math.nan
    repeated: float = math.nan  # bprog with evidence: sampling again on the compiled question
    failure: str = ""
    check: str = ""


@dataclass
class SamplingResult:
    network: str
    variables: int
    n: int
    groups: list[tuple[str, ...]] = field(default_factory=list)
    joint: dict[str, Draws] = field(default_factory=dict)
    evidence: dict = field(default_factory=dict)
    p_evidence: float = math.nan
    conditional: dict[str, Draws] = field(default_factory=dict)
    refusal: str = ""


def run_sampling(name: str, program, bn, pgmpy_model, args) -> SamplingResult:
    n = args.samples
    result = SamplingResult(name, len(program.variables), n)
    result.groups = check_groups(program, [], args.check_vars, args.seed)
    result.joint["bprog"] = _bprog_joint(program, n, result.groups, args)
    result.joint["pyAgrum"] = _pyagrum_joint(program, bn, n, result.groups, args)
    result.joint["pgmpy"] = _pgmpy(program, lambda s: s.forward_sample(size=n, seed=args.seed, show_progress=False,
                                                                        n_jobs=1), pgmpy_model, result.groups, {}, args)
    result.evidence = evidence_sets(program, args.mpe_questions, args.seed)[0]  # the first MPE question's
    known = list(result.evidence)
    groups = check_groups(program, known, args.check_vars, args.seed)
    log_z = naive_elimination(program, {k: program.variables[k].index(v) for k, v in result.evidence.items()})
    result.p_evidence = math.exp(log_z)
    result.conditional["bprog"] = _bprog_conditional(program, result, groups, args)
    states = _states(result.evidence)
    draws = n / result.p_evidence if result.p_evidence > 0 else math.inf
    if draws > args.rejection_draws:
        result.conditional["pgmpy rejection"] = Draws(
            failure=f"skipped (P(evidence) = {result.p_evidence:.2g}: about {draws:.2g} forward draws)")
    else:
        result.conditional["pgmpy rejection"] = _pgmpy(
            program, lambda s: s.rejection_sample(evidence=states(), size=n, seed=args.seed, show_progress=False),
            pgmpy_model, groups, result.evidence, args)
    result.conditional["pgmpy likelihood weighting"] = _pgmpy(
        program, lambda s: s.likelihood_weighted_sample(evidence=states(), size=n, seed=args.seed,
                                                        show_progress=False, n_jobs=1),
        pgmpy_model, groups, result.evidence, args)
    return result


def check_groups(program, known: list[str], count: int, seed: int) -> list[tuple[str, ...]]:
    """``count`` seeded non-evidence variables, each alone and (if it has one) with a non-evidence parent."""
    rng = np.random.default_rng(seed)
    names = [n for n in program.variables if n not in known]
    chosen = [names[i] for i in sorted(rng.choice(len(names), size=min(count, len(names)), replace=False))]
    groups: list[tuple[str, ...]] = [(n,) for n in chosen]
    for name in chosen:
        parents = [v.name for v in program.term_for(name).scope.right if v.name not in known]
        if parents:
            groups.append((name, parents[0]))
    return groups


def _verdict(failures: list[str], groups) -> str:
    return f"ok ({len(groups)} marginals and pairs)" if not failures else "FAILED: " + "; ".join(failures[:2])


def _bprog_joint(program, n: int, groups, args) -> Draws:
    rng = np.random.default_rng(args.seed)
    drawn = program.sample(n, rng)
    seconds = best_of(lambda: program.sample(n, rng), args.sample_repeat)
    return Draws(seconds, check=_verdict(sampling_failures(program, drawn, groups), groups))


def _bprog_conditional(program, result: SamplingResult, groups, args) -> Draws:
    known, n = list(result.evidence), result.n
    rng = np.random.default_rng(args.seed)
    try:
        planned = plan_search_all(program, known, SUM)
    except MemoryBudgetError as exc:
        return Draws(failure=f"sum plan over the default budget: {exc}")
    result.refusal = planned.refusal

    def first():
        q = search_all(program, planned.search, known)
        return q, q.sample(n, rng, **result.evidence)

    seconds, (q, drawn) = timed(first)
    seconds = min([seconds] + [timed(first)[0] for _ in range(args.sample_repeat - 1)])
    repeated = best_of(lambda: q.sample(n, rng, **result.evidence), args.sample_repeat)
    return Draws(seconds, repeated, check=_verdict(sampling_failures(program, drawn, groups, result.evidence), groups))


def _pyagrum_joint(program, bn, n: int, groups, args) -> Draws:
    from bprog.interop import libraries

    gum = libraries.pyagrum()
    gum.initRandom(args.seed)

    def draw():
        generator = gum.BNDatabaseGenerator(bn)
        generator.drawSamples(n)
        return generator

    try:
        seconds, generator = timed(draw)
        seconds = min([seconds] + [timed(draw)[0] for _ in range(args.sample_repeat - 1)])
        frame = generator.to_pandas()
    except Exception as exc:  # a peer's failure is a result to report
        return Draws(failure=f"{type(exc).__name__}: {' '.join(str(exc).split())[:120]}")
    drawn = _columns(program, frame, groups)
    return Draws(seconds, check=_verdict(sampling_failures(program, drawn, groups), groups))


def _pgmpy(program, sample, model, groups, evidence: dict, args) -> Draws:
    """pgmpy's sampler ``sample(BayesianModelSampling)`` in a guarded child, checked there (only the verdict returns)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        from pgmpy.sampling import BayesianModelSampling

    def work():
        seconds, frame = timed(lambda: sample(BayesianModelSampling(model)))
        weights = np.asarray(frame[WEIGHT], dtype=float) if WEIGHT in frame else None
        failures = sampling_failures(program, _columns(program, frame, groups), groups, evidence, weights)
        return seconds, _verdict(failures, groups)

    outcome = guarded(work, args.peer_timeout)
    if not outcome.ok:
        return Draws(failure=outcome.error)
    seconds, check = outcome.value
    return Draws(seconds, check=check)


def _states(evidence: dict):
    def states():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            from pgmpy.factors.discrete import State
        return [State(name, value) for name, value in evidence.items()]
    return states


def _columns(program, frame, groups) -> dict[str, np.ndarray]:
    """The checked variables' columns of a peer's table of labels, as bprog's values."""
    names = sorted({n for group in groups for n in group})
    out = {}
    for name in names:
        by_label = {str(v): v for v in program.variables[name].values}
        out[name] = np.array([by_label[str(label)] for label in frame[name]], dtype=object)
    return out


# -- report ------------------------------------------------------------------------
def report(results: list[SamplingResult], header: str, args) -> str:
    joint = [[r.network, str(r.variables), *(_time(r.joint[k]) for k in JOINT),
              *(ratio(r.joint[k].seconds, r.joint["bprog"].seconds) for k in JOINT[1:]),
              cell("; ".join(f"{k}: {r.joint[k].check or '-'}" for k in JOINT))] for r in results]
    conditional = [[r.network, cell(" ".join(f"{k}={v}" for k, v in r.evidence.items())), f"{r.p_evidence:.3g}",
                    _time(r.conditional["bprog"]), fmt(r.conditional["bprog"].repeated, MS, 1),
                    *(_time(r.conditional[k]) for k in CONDITIONAL[1:]),
                    *(ratio(r.conditional[k].seconds, r.conditional["bprog"].seconds) for k in CONDITIONAL[1:]),
                    cell("; ".join(f"{k}: {r.conditional[k].check or '-'}" for k in CONDITIONAL))] for r in results]
    out = [f"## Sampling: {args.samples:,} joint draws of every variable, ms", "", header, "",
           f"bprog: `program.sample(n, rng)` (ancestral), best of {args.sample_repeat}. pyAgrum: a "
           f"`BNDatabaseGenerator` and its `drawSamples(n)`, best of {args.sample_repeat}. pgmpy: "
           "`BayesianModelSampling.forward_sample` (one job), once, in a forked child "
           f"({args.peer_timeout:g} s). Checks on each engine's draws: the marginals of {args.check_vars} seeded "
           "variables and the joint of each with a parent against exact answers "
           "(`program.question([...])`), every frequency within 5 standard errors plus 1/n.", "",
           table(["network", "vars", *JOINT, "pyAgrum / bprog", "pgmpy / bprog", "checks"], joint), "",
           f"## Sampling with 5 evidence values: {args.samples:,} draws of every other variable, ms", "",
           "The network's first MPE evidence set. bprog: `q.sample(n, rng, **evidence)` over every non-evidence "
           "variable (exact: forward filtering, backward sampling), \"first\" compiles a fresh question and "
           f"draws (best of {args.sample_repeat}), \"repeated\" draws on the compiled question. pgmpy: "
           "`rejection_sample` (run only when about n / P(evidence) forward draws stay under "
           f"{args.rejection_draws:,.0f}) and `likelihood_weighted_sample` (one job), once each, in a forked "
           "child. Checks as above against P(... | evidence); likelihood weighting's frequencies are weighted and "
           "bounded over its effective sample size.", "",
           table(["network", "evidence", "P(evidence)", "bprog first", "bprog repeated", "pgmpy rejection",
                  "pgmpy likelihood weighting", "rejection / bprog first", "likelihood weighting / bprog first",
                  "checks"], conditional), ""]
    notes = [refusal_note([(r.network, r.refusal) for r in results])]
    notes += [f"- {r.network}, {k}: {cell(d.failure)}" for r in results for k, d in (*r.joint.items(),
              *r.conditional.items()) if d.failure and not d.failure.startswith("skipped")]
    notes = [n for n in notes if n]
    if notes:
        out += ["## Sampling notes", "", *notes, ""]
    return "\n".join(out)


def _time(draws: Draws) -> str:
    return fmt(draws.seconds, MS, 1) if not draws.failure else cell(draws.failure[:60])
