"""Small programs for the approximate-inference tests: random DAGs, polytrees, virtual-evidence nodes."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from bprog.engine.approximate import approximate
from bprog.forms import Scope, Table
from bprog.program import Program
from bprog.variables import Variable


def table(scope: Scope, rng: np.random.Generator, floor: float = 0.0) -> Table:
    """A random conditional table over ``scope`` (probs axes right..., left...), each entry at least ``floor``
    before the rows are normalised."""
    right = tuple(v.card for v in scope.right)
    left = tuple(v.card for v in scope.left)
    raw = rng.random(right + (int(np.prod(left)),)) + floor
    probs = (raw / raw.sum(axis=-1, keepdims=True)).reshape(right + left)
    probs.setflags(write=False)
    return Table(scope, probs)


def program_of(variables: dict[str, Variable], scopes: list[tuple[tuple[str, ...], tuple[str, ...]]],
               rng: np.random.Generator, floor: float = 0.0) -> Program:
    terms = tuple(table(Scope(tuple(variables[n] for n in left), tuple(variables[n] for n in right)), rng, floor)
                  for left, right in scopes)
    return Program("test", variables, terms)


@st.composite
def positive_programs(draw, polytree: bool = False) -> Program:
    """Random DAGs of 2-7 variables (2-4 values), some joint Left sides unless ``polytree``, every
    probability at least about 0.02 (deterministic terms are measured apart: see bench/approximate.py).

    A polytree's undirected skeleton is a forest: each new variable takes its parents from different
    connected components."""
    n = draw(st.integers(2, 7))
    variables = {f"V{i}": Variable(f"V{i}", tuple(range(draw(st.integers(2, 4))))) for i in range(n)}
    names = list(variables)
    component = list(range(n))
    scopes = []
    i = 0
    while i < n:
        width = 1 if polytree or i + 1 == n else draw(st.integers(1, 2))
        candidates = names[:i]
        parents: list[str] = []
        for name in draw(st.lists(st.sampled_from(candidates), unique=True, max_size=min(3, i))) if i else []:
            if polytree:
                root = component[names.index(name)]
                if root in {component[names.index(p)] for p in parents}:
                    continue
            parents.append(name)
        if polytree:
            joined = {component[names.index(p)] for p in parents}
            for k in range(n):
                if component[k] in joined:
                    component[k] = component[i]
        scopes.append((tuple(names[i:i + width]), tuple(parents)))
        i += width
    seed = draw(st.integers(0, 2**32 - 1))
    return program_of(variables, scopes, np.random.default_rng(seed), floor=0.05)


@st.composite
def questions(draw, program: Program, most_search: int = 1) -> tuple[list[str], dict[str, int], dict[str, np.ndarray]]:
    """(search, evidence as indices, likelihoods) on ``program``: roles drawn per variable."""
    names = list(program.variables)
    search = draw(st.lists(st.sampled_from(names), min_size=1, max_size=most_search, unique=True))
    rest = [n for n in names if n not in search]
    known = draw(st.lists(st.sampled_from(rest), unique=True, max_size=len(rest))) if rest else []
    evidence = {n: draw(st.integers(0, program.variables[n].card - 1)) for n in known}
    soft = draw(st.lists(st.sampled_from(names), unique=True, max_size=2))
    likelihood = {n: np.array([draw(st.floats(0.05, 1.0)) for _ in range(program.variables[n].card)]) for n in soft}
    return search, evidence, likelihood


def with_virtual_evidence(program: Program, likelihood: dict[str, np.ndarray]) -> tuple[Program, dict[str, int]]:
    """The program with one observed child per likelihood, P(obs = 1 | X = x) = w(x) / max w: conditioning on
    obs = 1 weighs every configuration by w(X), as soft evidence does."""
    variables = dict(program.variables)
    terms = list(program.terms)
    observed = {}
    for name, weights in likelihood.items():
        obs = Variable(f"obs_{name}", (0, 1))
        variables[obs.name] = obs
        yes = np.asarray(weights, dtype=float) / np.max(weights)
        probs = np.stack([1.0 - yes, yes], axis=1)  # axes: X, obs
        probs.setflags(write=False)
        terms.append(Table(Scope((obs,), (program.variables[name],)), probs))
        observed[obs.name] = 1
    return Program(program.name + "+virtual", variables, tuple(terms)), observed


def ask(program: Program, search, evidence, likelihood=None, **options):
    return approximate(program.variables, program.terms, search, evidence, likelihood or {}, **options)


def within(answer, exact: np.ndarray, errors: float) -> bool:
    """Every probability within ``errors`` standard errors of the exact one, give or take one sample's weight
    (a probability below 1/samples cannot be resolved: its estimate and standard error may both be 0)."""
    slack = errors * answer.stderr + 1.0 / answer.samples
    return bool(np.all(np.abs(answer.probs - exact) <= slack))
