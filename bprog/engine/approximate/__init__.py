"""Approximate answers to P(Search | evidence): loopy belief propagation, Gibbs sampling, likelihood weighting.

For programs too large to answer exactly. Each method works on the terms
the question needs (barren terms left out) and takes hard evidence as value
indices and soft evidence as weight vectors (pyAgrum's ``addEvidence``
semantics: the answer is proportional to sum_v weight(v) P(Search, v, hard
evidence)). For example, on a program ``prog``::

    answer = approximate(prog.variables, prog.terms, ["Rain"], {"Wet": 1},
                         method="importance", samples=10_000, rng=np.random.default_rng(0))
    answer.probs, answer.stderr, answer.effective_samples

Where they fail: every method here can miss a configuration that only
deterministic terms (tables with zeros) reach, and the sampling methods
lose accuracy as the evidence becomes unlikely; see ``bench/approximate.py``
for measured cases.
"""

from __future__ import annotations

import math
from typing import Mapping, Sequence, cast

import numpy as np

from bprog.errors import BprogError, QuestionError
from bprog.forms import Form
from bprog.variables import Variable

from .answer import ApproximateAnswer
from .gibbs import gibbs_sampling
from .importance import likelihood_weighting
from .lbp import belief_propagation
from .model import ApproximationError, build_model, check_possible

METHODS = ("lbp", "gibbs", "importance")
SAMPLING = ("gibbs", "importance")
DEFAULT_SAMPLES = 20_000
MAX_ITERATIONS = 500
TOLERANCE = 1e-10


def approximate(variables: Mapping[str, Variable], terms: Sequence[Form], search: Sequence[str],
                evidence: Mapping[str, int], likelihood: Mapping[str, np.ndarray] = {}, *,
                method: str, samples: int | None = None, rng: np.random.Generator | None = None,
                max_iterations: int = MAX_ITERATIONS, tolerance: float = TOLERANCE,
                damping: float = 0.0) -> ApproximateAnswer:
    """P(search | evidence, likelihood) by ``method``, one of :data:`METHODS`.

    Sampling methods (``gibbs``, ``importance``) need ``rng``, a
    ``numpy.random.Generator``, and take ``samples`` (default
    :data:`DEFAULT_SAMPLES`). ``lbp`` is deterministic: it takes
    ``max_iterations``, ``tolerance`` (on the largest change of a message) and
    ``damping`` (the weight of the old message in each update, in [0, 1)),
    and no samples; it answers one searched variable, or several that share
    a term.
    """
    _check_options(method, samples, rng, max_iterations, tolerance, damping)
    model = build_model(variables, terms, search, evidence, likelihood)
    check_possible(model)
    if method == "lbp":
        return belief_propagation(model, max_iterations, tolerance, damping)
    count = DEFAULT_SAMPLES if samples is None else samples
    generator = cast(np.random.Generator, rng)  # a sampling method: _check_options made sure
    if method == "importance":
        return likelihood_weighting(model, count, generator)
    return gibbs_sampling(model, count, generator)


def _check_options(method: str, samples: int | None, rng: object, max_iterations: int, tolerance: float,
                   damping: float) -> None:
    if method not in METHODS:
        raise QuestionError(f"unknown approximate method {method!r}; valid: {', '.join(METHODS)}")
    if method in SAMPLING:
        if not isinstance(rng, np.random.Generator):
            raise BprogError(f"method {method!r} samples: pass rng, a numpy.random.Generator "
                             f"(e.g. numpy.random.default_rng(0)), not {type(rng).__name__}")
        if samples is not None and (isinstance(samples, bool) or not isinstance(samples, (int, np.integer))
                                    or samples < 1):
            raise BprogError(f"samples must be a positive integer, not {samples!r}")
        return
    if samples is not None:
        raise BprogError("method 'lbp' does not sample: give no samples (it iterates to max_iterations or "
                         "tolerance)")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise BprogError(f"max_iterations must be a positive integer, not {max_iterations!r}")
    if not isinstance(tolerance, (int, float)) or not math.isfinite(tolerance) or tolerance <= 0:
        raise BprogError(f"tolerance must be a positive number, not {tolerance!r}")
    if not isinstance(damping, (int, float)) or not 0 <= damping < 1:
        raise BprogError(f"damping must be a number in [0, 1), not {damping!r}")


__all__ = ["METHODS", "ApproximateAnswer", "ApproximationError", "approximate"]
