"""The prediction term's estimator on records worked by hand: the paper's seam failure, and what the specs change.

Records: every (Dir, Prox, Rot) cell moves exactly one sector per 900 ms
(Rot = -1 turns left, so Dir goes up; Rot = +1 down; Rot = 0 stays), ten
records each, wrapping 6 -> -5. One more record in the cell (Dir -5, Prox 1,
Rot +1), whose other records all go to 6, reads -5: a localisation draw on
the wrong side of the seam.
"""

from __future__ import annotations

import numpy as np
import pytest

import bprog
from conftest import SPECS
from koala.experiment.prediction import learn_prediction, paper_literal

DIRS = range(-5, 7)


def wrap(d: int) -> int:
    return (d + 5) % 12 - 5


def records() -> dict[str, np.ndarray]:
    rows = [(d, p, r, wrap(d - r), p) for d in DIRS for p in (0, 1, 2) for r in (-1, 0, 1) for _ in range(10)]
    rows.append((-5, 1, 1, -5, 1))  # the seam record
    return dict(zip(("Dir", "Prox", "Rot", "Dir_next", "Prox_next"), map(np.array, zip(*rows))))


def learned(spec: str, literal: bool) -> bprog.Program:
    program = bprog.load(SPECS / "koala" / spec)
    return learn_prediction(paper_literal(program) if literal else program, records())


def best_rot(program: bprog.Program, goal: int) -> int:
    answer = program.ask(f"P(Rot | Dir=-5 Prox=1 Dir_next={goal} Prox_next=1)")
    return int(answer.variables[0].values[int(np.argmax(answer.probs))])


def test_the_papers_estimator_fails_at_the_seam_by_hand():
    program = learned("proximity_map.yaml", literal=True)
    term = program.terms[-1]
    # cell (-5, 1, +1): ten records at 6 and one at -5 -> mean 55/11 = 5, variance (10 * 1 + 100) / 11 = 10
    assert term.mean[0, 1, 2, 0] == pytest.approx(5.0)
    assert term.cov[0, 1, 2, 0, 0] == pytest.approx(10.0)
    # its neighbour cells are exact, floored at min_sd 0.5: that one wide cell wins every distant goal,
    # so from -5 the robot turns right (towards 6) for goal 0, which is five sectors away on its left
    assert term.cov[0, 1, 0, 0, 0] == pytest.approx(0.25)
    assert best_rot(program, 0) == 1
    assert best_rot(program, -3) == -1  # a near goal still compares correctly


def test_the_specs_estimator_ties_the_covariance_and_trims_the_seam_record():
    program = learned("proximity_map.yaml", literal=False)
    term = program.terms[-1]
    assert term.provenance.trimmed == 1  # 11 sectors from its cell's median (6), more than trim 3
    assert term.mean[0, 1, 2, 0] == pytest.approx(6.0)
    np.testing.assert_allclose(term.cov.reshape(-1, 2, 2), np.broadcast_to(np.diag([0.25, 0.09]), (108, 2, 2)))
    # equal widths compare by distance: from -5, goal 0 is 4 from the left turn's mean (-4), 6 from 6 (right)
    assert best_rot(program, 0) == -1
    assert best_rot(program, 3) == 1  # 3 from 6, 7 from -4
    assert best_rot(program, -5) == 0


def test_circular_dir_needs_neither_for_the_seam_record():
    program = learned("proximity_map_circular.yaml", literal=True)
    term = program.terms[-1]
    assert term.provenance.trimmed == 0
    # the seam record is one sector from 6 around the circle (-5 = 7): circular mean of ten 6s and one 7,
    # wrapped variance about 0.08, below the floor 0.25
    angles = 2 * np.pi * np.array([6] * 10 + [7]) / 12
    mean = np.angle(np.exp(1j * angles).sum()) * 12 / (2 * np.pi) % 12  # written within the span -5.5..6.5
    assert term.mean[0, 1, 2, 0] == pytest.approx(mean) and 6.05 < mean < 6.1
    assert term.cov[0, 1, 2, 0, 0] == pytest.approx(0.25)
    assert best_rot(program, 0) == -1
