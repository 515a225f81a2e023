"""The robot example: its data are what the seeded script makes, and it learns what the paper describes."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np

import bprog
from bprog.learn.forms import LearnedGaussian, Unlearned

EXAMPLES = Path(__file__).resolve().parent.parent / "specs" / "examples"


def test_the_committed_data_are_what_the_script_makes(tmp_path):
    spec = importlib.util.spec_from_file_location("make_data", EXAMPLES / "data" / "make_data.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main(tmp_path)
    for name in ("sensor.csv", "exploration.csv", "exploration_test.csv", "survey.csv"):
        assert (tmp_path / name).read_bytes() == (EXAMPLES / "data" / name).read_bytes(), name


def test_robot_sensor_model_is_learned_from_fifty_readings_per_placement():
    robot = bprog.load(EXAMPLES / "robot.yaml")
    sensors = [t for t in robot.terms if isinstance(t, LearnedGaussian)]
    assert [t.scope.text() for t in sensors] == [f"P(Px{i} | Dir Prox)" for i in range(4)]
    assert all((t.provenance.cell_counts == 50).all() for t in sensors)
    readings = np.loadtxt(EXAMPLES / "data" / "sensor.csv", delimiter=",", skiprows=1)
    front_near_ahead = readings[(readings[:, 0] == 0) & (readings[:, 1] == 2), 2]  # Px0 at Dir=0 Prox=2
    assert sensors[0].mean[5, 2, 0] == front_near_ahead.mean()
    assert isinstance(robot.terms[-1], Unlearned)


def test_robot_prediction_term_after_lagged_learning():
    robot = bprog.load(EXAMPLES / "robot.yaml")
    records = bprog.lagged(EXAMPLES / "data" / "exploration.csv", ["Dir", "Prox"], ["Rot"], lag=9, segment="run")
    learned = bprog.learn(robot, records)
    # the paper's Fig. 4: from Dir=0 Prox=1, turning left (Rot=-1) puts the wall at Dir=1
    assert learned.ask("predict", Dir=0, Prox=1, Rot=-1).best() == (1, 1)
    assert learned.ask("predict", Dir=0, Prox=1, Rot=1).best() == (-1, 1)
    assert learned.ask("behaviour", Dir=0, Prox=1, Dir_next=1, Prox_next=1).best() == -1
