"""Importance sampling's standard errors are honest: p +- 2 SE covers the exact answer 90-99 % of the time.

The newcomer's question (issue 26, item 9): child, P(Disease | CO2Report
XrayReport GruntingReport), 400 seeded runs at 500, 2,000 and 10,000
samples, coverage counted per probability (six a run) against the exact
engine's answer. With the delta method's variance alone it was 74-89 % at
500 samples over the twenty evidence values; the normal suite asks the
evidence where it was worst (74 %, an effective sample size of about 29 of
500), the slow test asks all twenty.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from bprog.api import load_any
from bprog.interop import example_network

pytest.importorskip("pgmpy", reason="needs the optional extra: pip install 'bprog[interop]'")

RUNS = 400
SIZES = (500, 2_000, 10_000)
KNOWN = ("CO2Report", "XrayReport", "GruntingReport")
WORST = {"CO2Report": ">=7.5", "XrayReport": "Oligaemic", "GruntingReport": "yes"}


@functools.lru_cache(maxsize=None)
def child():
    return load_any(example_network("child"))


def question(evidence: dict[str, str]) -> str:
    return f"P(Disease | {' '.join(f'{n}={v}' for n, v in evidence.items())})"


def coverage(evidence: dict[str, str], samples: int) -> tuple[float, float]:
    """(share of probabilities within 2 SE of the exact answer over RUNS seeds, mean effective sample size)."""
    program, text = child(), question(evidence)
    exact = program.ask(text).probs
    covered, effective = [], []
    for seed in range(RUNS):
        answer = program.ask(text, method="importance", samples=samples, rng=np.random.default_rng(seed))
        covered.append(np.abs(answer.probs - exact) <= 2 * answer.stderr)
        effective.append(answer.effective_samples)
    return float(np.mean(covered)), float(np.mean(effective))


@pytest.mark.parametrize("samples", SIZES)
def test_two_standard_errors_cover_the_exact_answer_where_the_evidence_is_least_likely(samples):
    share, effective = coverage(WORST, samples)
    assert 0.90 <= share <= 0.99, f"{samples} samples: coverage {share:.3f}"
    assert 0.03 * samples < effective < 0.1 * samples  # the evidence is unlikely: few draws carry the answer


@pytest.mark.slow
def test_two_standard_errors_cover_the_exact_answer_for_every_evidence_value():
    program = child()
    values = [program.variable(n).values for n in KNOWN]
    shares = {}
    for combination in itertools.product(*values):
        for samples in SIZES:
            shares[combination, samples] = coverage(dict(zip(KNOWN, combination)), samples)[0]
    outside = {key: share for key, share in shares.items() if not 0.90 <= share <= 0.99}
    assert not outside, outside
    assert len(shares) == 20 * len(SIZES)


def test_the_answer_and_its_json_say_the_effective_sample_size():
    program = child()
    answer = program.ask(question(WORST), method="importance", samples=500, rng=np.random.default_rng(0))
    data = answer.to_json()
    assert answer.samples == data["samples"] == 500
    assert data["effective_samples"] == answer.effective_samples and 10 < answer.effective_samples < 60
    assert answer.quality().endswith(f"effective sample size {answer.effective_samples:.0f} of 500 samples")
    assert all(row["stderr"] > 0 for row in data["rows"])


def test_gibbs_answers_carry_their_sample_counts_too():
    answer = child().ask(question(WORST), method="gibbs", samples=2_000, rng=np.random.default_rng(0))
    data = answer.to_json()
    assert data["samples"] == answer.samples >= 2_000 and data["effective_samples"] == answer.effective_samples
    assert "effective sample size" in answer.quality()
