"""Replay of recorded traces, doctests, the public surface, localisability of the sensor model."""

from __future__ import annotations

import doctest
import importlib
import io
import math

import numpy as np
import pytest

import koala
from koala.control import run_loop
from koala.random_behaviour import explore
from koala.recording import CsvRecorder, read_log
from koala.replay import ReplayExhausted, ReplayRobot
from koala.robot import Robot
from koala.sim import DIR_VALUES, PROX_VALUES, Arena, SimulatedClock, Simulator, pose_facing_wall

MODULES = ["koala.protocol", "koala.motion", "koala.sim.location", "koala.sim.simulator"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples_run(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.attempted > 0 and result.failed == 0


def test_public_names_exist():
    for name in koala.__all__:
        assert hasattr(koala, name), name
    from koala import sim as ksim

    for name in ksim.__all__:
        assert hasattr(ksim, name), name


def test_replay_feeds_a_policy_the_recorded_readings():
    buffer = io.StringIO()
    explore(15, rng=2, prox_values=(0,), recorder=CsvRecorder(buffer))
    buffer.seek(0)
    log = read_log(buffer)
    robot = ReplayRobot(log)
    assert isinstance(robot, Robot) and len(robot) == 15
    seen = []

    def policy(readings, t):
        seen.append(readings.proximity)
        return (1, 2)

    sim = Simulator(Arena(), rng=0)  # only its clock is used
    run_loop(robot, policy, SimulatedClock(sim), steps=15)
    assert np.array_equal(np.array(seen), np.column_stack([log[f"px{i}"] for i in range(16)]))
    assert robot.commands == [(1, 2)] * 15 + [(0, 0)]
    with pytest.raises(ReplayExhausted):
        robot.read_proximity()


def test_replay_needs_proximity_columns():
    with pytest.raises(ValueError, match="px0"):
        ReplayRobot({"t": np.zeros(2)})


def test_dir_and_prox_can_be_read_off_the_16_readings():
    """The point of the IR model: a Gaussian sensor model from 50 readings per placement localises."""
    sim = Simulator(Arena.single_wall(), rng=1)
    keys, means, sds = [], [], []
    for d in DIR_VALUES:
        for p in PROX_VALUES:
            sim.place_at_location(d, p)
            readings = np.array([sim.read_proximity() for _ in range(50)], float)
            keys.append((d, p))
            means.append(readings.mean(0))
            sds.append(np.maximum(readings.std(0), 2.0))
    means, sds = np.array(means), np.array(sds)
    rng = np.random.default_rng(5)
    joint = within_one = 0
    trials = 300
    for _ in range(trials):
        x, y, heading = pose_facing_wall(sim.arena.walls[0], rng.uniform(-math.pi, math.pi), rng.uniform(0.22, 0.48))
        sim.place(x, y, heading)
        truth = sim.ground_truth()
        r = sim.read_proximity()
        loglik = (-0.5 * ((r - means) / sds) ** 2 - np.log(sds)).sum(1)
        d, p = keys[int(np.argmax(loglik))]
        joint += (d, p) == (truth.dir, truth.prox)
        within_one += abs((d - truth.dir + 6) % 12 - 6) <= 1
    assert joint / trials > 0.8  # uniform random poses, sector and bin boundaries included
    assert within_one / trials > 0.98
