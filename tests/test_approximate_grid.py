"""The approximate methods on grid networks (bench/approximate.py builds them): they agree with each other
within their stated errors, and on a 12x12 grid with the exact answer."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from approximate_programs import within
from bprog.engine.approximate import approximate

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("bench_approximate", ROOT / "bench" / "approximate.py")
bench = sys.modules.setdefault(_spec.name, importlib.util.module_from_spec(_spec))
_spec.loader.exec_module(bench)

# LBP's largest error measured on the 12x12 grid's questions (bench/results/approximate.md: 2.1e-3 over 10
# questions): its error on loops has no bound to test against, so the test holds it to twice that.
LBP_GRID_ERROR = 5e-3


def answers(program, target, evidence, samples):
    out = {}
    for method in ("lbp", "gibbs", "importance"):
        options = {} if method == "lbp" else {"samples": samples, "rng": np.random.default_rng(1)}
        out[method] = approximate(program.variables, program.terms, [target], evidence, method=method, **options)
    return out


def agree(a, b, extra: float = 0.0) -> bool:
    """Two answers within 4 combined standard errors (plus ``extra`` and one sample's weight each)."""
    se = np.sqrt(sum(x.stderr**2 for x in (a, b) if x.stderr is not None))
    slack = sum(1.0 / x.samples for x in (a, b) if x.samples)
    return bool(np.all(np.abs(a.probs - b.probs) <= 4 * se + extra + slack))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_on_a_12x12_grid_every_method_agrees_with_the_exact_answer_and_the_others(seed):
    program = bench.grid_program(12, 12, seed)
    target, evidence = bench.grid_question(program, 12, 12, seed)
    assert len(evidence) == 10
    exact = program.question([target], list(evidence))(**evidence).probs
    got = answers(program, target, evidence, 10_000)
    assert got["lbp"].converged
    assert np.abs(got["lbp"].probs - exact).max() <= LBP_GRID_ERROR
    assert within(got["gibbs"], exact, 4.0) and within(got["importance"], exact, 4.0)
    assert agree(got["gibbs"], got["importance"])
    assert agree(got["lbp"], got["gibbs"], LBP_GRID_ERROR) and agree(got["lbp"], got["importance"], LBP_GRID_ERROR)


@pytest.mark.slow
def test_on_a_40x40_grid_every_method_answers_and_they_agree():
    """1,600 nodes, all ancestors of the bottom-right target (nothing barren to leave out); no exact answer.
    About 10 s (Gibbs' starting states alone take 32,768 likelihood-weighting draws); the 12x12 test covers
    agreement in the default run, bench/approximate.py the 40x40 grid."""
    program = bench.grid_program(40, 40, 0)
    target, evidence = bench.grid_question(program, 40, 40, 0)
    got = answers(program, target, evidence, 2_000)
    for answer in got.values():
        assert answer.probs.shape == (2,) and math.isclose(answer.probs.sum(), 1.0)
    assert got["lbp"].converged
    assert got["gibbs"].samples == 2_048 and got["importance"].samples == 2_000
    assert agree(got["gibbs"], got["importance"])
    assert agree(got["lbp"], got["gibbs"], LBP_GRID_ERROR) and agree(got["lbp"], got["importance"], LBP_GRID_ERROR)
