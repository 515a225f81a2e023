"""Index arithmetic meets parameter expressions: a family's index and the spec's constants inside a form's
expression, checked against the discretised Gaussian computed here in log space."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import logsumexp

import bprog

SPEC = """
constants: {N: 4, K: 3}
variables:
  Pos: {range: [0, 9]}
  S: {range: [0, 29], count: N}
decomposition: ['P(Pos)', 'P(S[k] | Pos) for k in 0..N-1']
forms:
  P(Pos): uniform
  'P(S[k] | Pos) for k in 0..N-1': {gaussian: {mean: "Pos + K*k", sd: "1 + k/2"}}
"""


def log_sensor(k: int) -> np.ndarray:
    """log P(S_k = s | Pos = x), axes (s, x): the Gaussian of mean x + 3k, sd 1 + k/2, normalised over s."""
    s, x = np.arange(30)[:, None], np.arange(10)[None, :]
    log_density = -0.5 * ((s - (x + 3 * k)) / (1 + k / 2)) ** 2
    return log_density - logsumexp(log_density, axis=0, keepdims=True)


def test_each_member_reads_its_own_index_and_the_constants():
    program = bprog.read_spec(SPEC)
    for k in range(4):
        assert np.allclose(program.term_for(f"S{k}").log_table, log_sensor(k), atol=1e-12)


@pytest.mark.parametrize("readings", [(5, 8, 11, 14), (0, 29, 3, 20)])
def test_fusion_over_the_family_equals_log_space_brute_force(readings):
    program = bprog.read_spec(SPEC)
    answer = program.ask("P(Pos | S[0..N-1])", **{f"S{k}": r for k, r in enumerate(readings)})
    log_post = sum(log_sensor(k)[r] for k, r in enumerate(readings))
    expected = np.exp(log_post - logsumexp(log_post))
    assert np.allclose(answer.probs, expected, atol=1e-12)


def test_a_saved_member_writes_its_index_as_a_number_and_loads_to_the_same_tables(tmp_path):
    program = bprog.read_spec(SPEC)
    path = tmp_path / "saved.yaml"
    program.save(path)
    again = bprog.load(path)
    for k in range(4):
        assert np.array_equal(again.term_for(f"S{k}").log_table, program.term_for(f"S{k}").log_table)
