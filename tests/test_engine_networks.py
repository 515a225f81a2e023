"""The engine's new modes on the bnlearn networks pgmpy ships: MPE against an independent max-product,
soft evidence against pyAgrum, exact samples against exact marginals.

pyAgrum's ``mpe()`` fails with "Empty tensor" on most of these networks and pgmpy's ``map_query`` builds the
joint, so the MPE reference is :func:`bprog.engine.oracle.naive_elimination` (standard variable elimination,
written apart from the engine), plus a check that no single-variable change improves the answer.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import bprog
from bprog.engine.oracle import log_joint, naive_elimination
from bprog.interop.queries import random_queries
from conftest import network

REASON = "needs the optional extra: pip install 'bprog[interop]'"
with warnings.catch_warnings():  # pyAgrum's SWIG layer warns on import (and crashes if that is an error)
    warnings.filterwarnings("ignore", r"builtin type \w+ has no __module__", DeprecationWarning)
    gum = pytest.importorskip("pyagrum", reason=REASON)



def indices(program: bprog.Program, values: dict) -> dict[str, int]:
    return {n: program.variables[n].index(v) for n, v in values.items()}


def assert_locally_optimal(program: bprog.Program, assignment: dict[str, int], fixed: set[str]) -> None:
    """No change of one non-evidence variable makes the joint more probable."""
    top = log_joint(program, assignment)
    for name, var in program.variables.items():
        if name in fixed:
            continue
        for other in range(var.card):
            if other != assignment[name]:
                changed = log_joint(program, {**assignment, name: other})
                assert changed <= top + 1e-12 * abs(top), (name, other)


@pytest.mark.parametrize("name", ["asia", "alarm", "hailfinder", "win95pts"])
def test_mpe_equals_an_independent_max_product(name):
    program = network(name)
    questions = [q for q in random_queries(program, 40, seed=3) if len(q.evidence) >= 3][:4]
    assert questions
    for query in questions:
        search = [n for n in program.variables if n not in query.evidence]
        best = program.question(search, list(query.evidence), tabulate=False).best(**query.evidence)
        evidence = indices(program, query.evidence)
        assignment = {**evidence, **indices(program, best.values)}
        reference = naive_elimination(program, evidence, maximise=search)
        assert log_joint(program, assignment) == pytest.approx(reference, rel=1e-9)
        log_evidence = naive_elimination(program, evidence)
        assert best.log_p == pytest.approx(reference - log_evidence, rel=1e-9, abs=1e-12)
        assert_locally_optimal(program, assignment, set(evidence))


def test_marginal_map_on_alarm_equals_an_independent_computation():
    """A few searched variables, the rest summed first: naive elimination maximising only those."""
    program = network("alarm")
    evidence = {"HRBP": "HIGH", "CVP": "LOW"}
    search = ["HYPOVOLEMIA", "LVFAILURE", "STROKEVOLUME"]
    best = program.question(search, list(evidence)).best(**evidence)
    reference = naive_elimination(program, indices(program, evidence), maximise=search)
    assert best.log_p == pytest.approx(reference - naive_elimination(program, indices(program, evidence)), rel=1e-9)
    answer = program.question(search, list(evidence))(**evidence)  # small enough to check against the joint
    assert best.p == pytest.approx(answer.probs.max(), rel=1e-9)
    assert answer[tuple(best.values[n] for n in search)] == pytest.approx(best.p, rel=1e-9)


def pyagrum_soft(bn, target: str, hard: dict, soft: dict[str, list[float]]) -> np.ndarray:
    engine = gum.LazyPropagation(bn)
    engine.setEvidence({**{n: str(v) for n, v in hard.items()}, **soft})
    engine.makeInference()
    return np.asarray(engine.posterior(target).toarray())


def test_soft_evidence_equals_pyagrums_virtual_evidence_on_alarm():
    program = network("alarm")
    bn = bprog.to_pyagrum(program)
    rng = np.random.default_rng(11)
    names = list(program.variables)
    checked = 0
    for query in random_queries(program, 20, seed=12, max_evidence=3):
        free = [n for n in names if n not in query.evidence]
        soft_names = [free[i] for i in rng.choice(len(free), size=2, replace=False)]
        soft = {n: list(rng.uniform(0.05, 1.0, program.variables[n].card)) for n in soft_names}
        ours = program.question([query.target], list(query.evidence))(likelihood=soft, **query.evidence)
        theirs = pyagrum_soft(bn, query.target, query.evidence, soft)
        np.testing.assert_allclose(ours.probs, theirs, rtol=0, atol=1e-9, err_msg=query.text())
        checked += 1
    assert checked == 20


def test_exact_samples_follow_the_exact_marginals_on_alarm():
    program = network("alarm")
    evidence = {"HRBP": "HIGH", "CVP": "LOW", "PAP": "NORMAL"}
    search = ["HYPOVOLEMIA", "LVFAILURE", "HISTORY", "STROKEVOLUME"]
    n = 20000
    drawn = program.question(search, list(evidence)).sample(n, np.random.default_rng(5), **evidence)
    for name in search:
        exact = program.question([name], list(evidence))(**evidence)
        var = program.variables[name]
        freq = np.array([np.mean(drawn[name] == value) for value in var.values])
        bound = 5 * np.sqrt(exact.probs * (1 - exact.probs) / n) + 1 / n
        assert (np.abs(freq - exact.probs) <= bound).all(), name
    whole = program.sample(n, np.random.default_rng(6))
    prior = program.question(["HYPOVOLEMIA"])()
    freq = np.mean(whole["HYPOVOLEMIA"] == "TRUE")
    assert freq == pytest.approx(prior["TRUE"], abs=5 * math.sqrt(prior["TRUE"] * (1 - prior["TRUE"]) / n))
