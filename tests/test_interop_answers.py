"""bprog's answers equal pyAgrum's (exact junction-tree inference) on seeded questions, to 1e-9.

On normalised tables: alarm's rows 0.3333333 x 3 make engines that drop
barren variables and engines that keep them differ by ~1e-9 (see queries.py).
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

import bprog
from bprog.interop import example_network
from bprog.interop.queries import evidence_rows, random_queries
from bprog.api import load_any
from conftest import network

REASON = "needs the optional extra: pip install 'bprog[interop]'"
with warnings.catch_warnings():  # pyAgrum's SWIG layer warns on import (and crashes if that is an error)
    warnings.filterwarnings("ignore", r"builtin type \w+ has no __module__", DeprecationWarning)
    gum = pytest.importorskip("pyagrum", reason=REASON)
    pytest.importorskip("pgmpy", reason=REASON)

NETWORKS = ("asia", "child", "insurance", "alarm", "hailfinder")


@functools.lru_cache(maxsize=None)
def network_and_pyagrum(name: str):
    program = network(name)
    return program, bprog.to_pyagrum(program)


def pyagrum_answer(engine, query) -> np.ndarray:
    engine.eraseAllEvidence()
    engine.setEvidence({name: str(value) for name, value in query.evidence.items()})
    engine.makeInference()
    return np.asarray(engine.posterior(query.target).toarray())


@pytest.mark.parametrize("name", NETWORKS)
def test_answers_equal_pyagrums_on_seeded_questions(name):
    program, bn = network_and_pyagrum(name)
    engine = gum.LazyPropagation(bn)
    queries = random_queries(program, 25, seed=6)
    assert any(len(q.evidence) == 5 for q in queries) and any(not q.evidence for q in queries)
    for query in queries:
        answer = program.question([query.target], list(query.evidence))(**query.evidence)
        np.testing.assert_allclose(answer.probs, pyagrum_answer(engine, query), rtol=0, atol=1e-9,
                                   err_msg=f"{name}: {query.text()}")


def test_a_batch_of_rows_answers_as_each_row_alone():
    program, bn = network_and_pyagrum("alarm")
    known = ["HRBP", "CVP", "PCWP", "HISTORY"]
    rows = evidence_rows(program, known, 40, seed=2)
    question = program.question(["HYPOVOLEMIA"], known)
    batch = question.batch(rows)
    engine = gum.LazyPropagation(bn)
    engine.setEvidence({n: str(rows[n][0]) for n in known})
    for i in range(40):
        for n in known:
            engine.chgEvidence(n, str(rows[n][i]))
        np.testing.assert_allclose(batch[i], engine.posterior("HYPOVOLEMIA").toarray(), rtol=0, atol=1e-9)


def test_unnormalised_rows_are_why_engines_differ_by_1e_9():
    raw = load_any(example_network("alarm"))
    assert np.abs(raw.term_for("HRSAT").probs.sum(-1) - 1).max() == pytest.approx(1e-7)
    engine = gum.LazyPropagation(bprog.to_pyagrum(raw))
    engine.setEvidence({"BP": "HIGH"})
    ours = raw.question(["HR"], ["BP"])(BP="HIGH").probs
    assert 1e-9 < np.abs(ours - engine.posterior("HR").toarray()).max() < 1e-8
