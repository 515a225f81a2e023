"""Approximate answers on the bnlearn networks pgmpy ships, against bprog's exact answers.

Questions are seeded (random_queries: a random target, 0-5 evidence
variables set to values drawn from the network, so never impossible) and
asked on the normalised tables, as the exact engine's interop tests do.
"""

from __future__ import annotations

import functools
import warnings

import numpy as np
import pytest

import bprog
from approximate_programs import within
from bprog.engine.approximate import approximate
from bprog.interop.queries import random_queries
from conftest import network

pytest.importorskip("pgmpy", reason="needs the optional extra: pip install 'bprog[interop]'")

NETWORKS = ("alarm", "water", "hailfinder")
SAMPLES = 20_000  # about 0.1 s a question for Gibbs (256 chains, 79 sweeps after 20 of burn-in) on alarm


@functools.lru_cache(maxsize=None)
def cases(name: str, count: int = 20, seed: int = 0):
    """(query, evidence as value indices, exact answer) for seeded questions."""
    program = network(name)
    out = []
    for query in random_queries(program, count, seed=seed):
        exact = program.question([query.target], list(query.evidence))(**query.evidence).probs
        evidence = {k: program.variables[k].index(v) for k, v in query.evidence.items()}
        out.append((query, evidence, exact))
    return tuple(out)


def sampled(name: str, method: str, samples: int, count: int = 20, seed: int = 0) -> list[str]:
    program = network(name)
    misses = []
    for i, (query, evidence, exact) in enumerate(cases(name, count, seed)):
        answer = approximate(program.variables, program.terms, [query.target], evidence, method=method,
                             samples=samples, rng=np.random.default_rng(i))
        if not within(answer, exact, 4.0):
            misses.append(f"{query.text()}: {answer.probs.round(5)} exact {exact.round(5)} "
                          f"stderr {answer.stderr.round(5)}")
    return misses


@pytest.mark.parametrize("method", ["importance", "gibbs"])
@pytest.mark.parametrize("name", NETWORKS)
def test_sampling_is_within_four_standard_errors_on_seeded_questions(name, method):
    """Every probability of every question, within 4 standard errors (plus 1/samples, below which a
    probability is not resolved)."""
    assert sampled(name, method, SAMPLES) == []


@pytest.mark.slow
@pytest.mark.parametrize("method", ["importance", "gibbs"])
@pytest.mark.parametrize("name", NETWORKS)
def test_sampling_is_within_four_standard_errors_on_many_questions(name, method):
    assert sampled(name, method, 4 * SAMPLES, count=100, seed=1) == []


def naive_lbp(program: bprog.Program, target: str, evidence: dict[str, int], tolerance: float = 1e-13) -> np.ndarray:
    """Flooding sum-product written plainly: one message at a time, every term kept (barren ones too)."""
    card = {n: v.card for n, v in program.variables.items()}
    factors = []
    for form in program.terms:
        names = form.scope.names
        table = np.exp(form.log_table[tuple(evidence.get(n, slice(None)) for n in names)])
        kept = [n for n in names if n not in evidence]
        if kept:
            factors.append((kept, table))
    edges = [(f, n) for f, (names, _) in enumerate(factors) for n in names]
    at = {n: [e for e in edges if e[1] == n] for n in card}
    f2v = {e: np.full(card[e[1]], 1.0 / card[e[1]]) for e in edges}
    for _ in range(5000):
        v2f = {}
        for f, n in edges:
            message = np.prod([f2v[e] for e in at[n] if e[0] != f], axis=0) * np.ones(card[n])
            v2f[(f, n)] = message / message.sum()
        new = {}
        for f, (names, table) in enumerate(factors):
            for i, n in enumerate(names):
                product = table
                for j, other in enumerate(names):
                    if j != i:
                        shape = [1] * len(names)
                        shape[j] = card[other]
                        product = product * v2f[(f, other)].reshape(shape)
                message = product.sum(axis=tuple(j for j in range(len(names)) if j != i))
                new[(f, n)] = message / message.sum()
        change = max(float(np.abs(new[e] - f2v[e]).max()) for e in edges)
        f2v = new
        if change < tolerance:
            break
    belief = np.prod([f2v[e] for e in at[target]], axis=0)
    return belief / belief.sum()


@pytest.mark.parametrize("name", NETWORKS)
def test_lbp_reaches_the_fixed_point_of_a_naive_implementation(name):
    program = network(name)
    for query, evidence, _ in cases(name)[:8]:
        answer = approximate(program.variables, program.terms, [query.target], evidence, method="lbp")
        assert answer.converged
        np.testing.assert_allclose(answer.probs, naive_lbp(program, query.target, evidence), rtol=0, atol=1e-8,
                                   err_msg=query.text())


# The largest LBP error measured on these 20 questions per network (max |p - exact|): alarm 0.053,
# water 0.0021, hailfinder 0.013; median 5e-5, 2e-16, 4e-4. LBP's error on a loopy network has no bound
# to test against, so the test holds it to these figures rounded up: a regression in the messages shows.
LBP_ERROR = {"alarm": 0.06, "water": 0.003, "hailfinder": 0.015}


@pytest.mark.parametrize("name", NETWORKS)
def test_lbp_is_close_to_the_exact_answers(name):
    program = network(name)
    errors = []
    for query, evidence, exact in cases(name):
        answer = approximate(program.variables, program.terms, [query.target], evidence, method="lbp")
        assert answer.converged and answer.change < 1e-10
        errors.append(float(np.abs(answer.probs - exact).max()))
    assert max(errors) <= LBP_ERROR[name]
    assert np.median(errors) < 1e-3


def test_lbp_agrees_with_pyagrums_loopy_belief_propagation_on_alarm():
    """pyAgrum's LBP on hailfinder stops after two iterations on some questions (its epsilon-rate
    criterion), so the comparison is made on alarm, where it runs to convergence."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", r"builtin type \w+ has no __module__", DeprecationWarning)
        gum = pytest.importorskip("pyagrum", reason="needs the optional extra: pip install 'bprog[interop]'")
    program = network("alarm")
    bn = bprog.to_pyagrum(program)
    for query, evidence, _ in cases("alarm"):
        engine = gum.LoopyBeliefPropagation(bn)
        engine.setEpsilon(1e-12)
        engine.setMaxIter(1000)
        engine.setEvidence({k: str(v) for k, v in query.evidence.items()})
        engine.makeInference()
        theirs = np.asarray(engine.posterior(query.target).toarray())
        ours = approximate(program.variables, program.terms, [query.target], evidence, method="lbp").probs
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-6, err_msg=query.text())
