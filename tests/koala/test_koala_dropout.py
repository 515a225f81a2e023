"""Sensor dropouts: empty cells in the logs at the asked rate, the sensor model learned through them by EM, and a
missing reading no evidence when localising (checked against the map's own question on the readings present)."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

import bprog
from koala.dropout import drop_cells, dropout_rng
from koala.experiment.config import ExperimentConfig, quick
from koala.experiment.exploration import learning_series, readings_of, run_exploration
from koala.experiment.reproduce import _config_json, _write_csv
from koala.experiment.sensor import (SENSORS, learn_sensor_model, localisation_question_of, posterior_with_gaps,
                                     record_sensor_data)

TINY = replace(quick(ExperimentConfig(seed=4)), samples_per_placement=4, exploration_steps=200, sensor_dropout=0.2)


def koala_cli(*args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "koala.cli", *args], cwd=cwd, capture_output=True, text=True)


def test_sim_writes_dropped_readings_as_empty_cells_and_nothing_else_changes(tmp_path):
    done = koala_cli("sim", "--steps", "100", "--seed", "5", "--sensor-dropout", "0.2", "--out", "gaps.csv",
                     cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert koala_cli("sim", "--steps", "100", "--seed", "5", "--out", "full.csv", cwd=tmp_path).returncode == 0
    gaps = list(csv.DictReader(io.StringIO((tmp_path / "gaps.csv").read_text())))
    full = list(csv.DictReader(io.StringIO((tmp_path / "full.csv").read_text())))
    assert len(gaps) == len(full) == 300
    cells = [(g[f"px{i}"], f[f"px{i}"]) for g, f in zip(gaps, full) for i in range(16)]
    empty = sum(g == "" for g, _ in cells)
    assert 0.2 * 4800 - 4 * np.sqrt(4800 * 0.16) < empty < 0.2 * 4800 + 4 * np.sqrt(4800 * 0.16)  # binomial, 4 sd
    assert all(g == f for g, f in cells if g != "")  # the readings kept are the readings
    others = [k for k in full[0] if not k.startswith("px")]
    assert all(g[k] == f[k] for g, f in zip(gaps, full) for k in others)
    bad = koala_cli("sim", "--steps", "1", "--sensor-dropout", "1", "--out", "x.csv", cwd=tmp_path)
    assert bad.returncode == 2 and "expected a probability in [0, 1), got 1" in bad.stderr


@pytest.fixture(scope="module")
def sensed():
    """The plain map's sensor model learned by EM from placements with dropped readings."""
    data = record_sensor_data(TINY, np.random.default_rng(TINY.seed))
    dropped = drop_cells(data, SENSORS, TINY.sensor_dropout, dropout_rng(TINY.seed))
    return {"plain": learn_sensor_model(bprog.load(TINY.map_spec), dropped, through_gaps=True)}, data, dropped


def test_the_sensor_model_is_learned_by_em_through_the_missing_placement_readings(sensed, tmp_path):
    maps, data, dropped = sensed
    gone = np.isnan(np.stack([dropped[n] for n in SENSORS]))
    assert 0.15 < gone.mean() < 0.25
    form = maps["plain"].term_for("Px0")
    assert "by EM (" in form.comment and "converged" in form.comment
    # Dir and Prox are always known: at EM's fixed point each cell's mean is that of its readings kept and, for
    # each one dropped, the learned form's own mean over the sensor's domain (the discretised gaussian's)
    form = bprog.learn(maps["plain"], dropped, terms=["Px0"], missing="em", tol=1e-13).term_for("Px0")
    variable = maps["plain"].variable("Px0")
    expected_means = np.einsum("xdp,x->dp", np.exp(form.log_table), variable.points)  # axes Px0, Dir, Prox
    dirs, proxs = list(maps["plain"].variable("Dir").values), list(maps["plain"].variable("Prox").values)
    for d in range(len(dirs)):
        for p in range(len(proxs)):
            cell = (data["Dir"] == dirs[d]) & (data["Prox"] == proxs[p])
            values = dropped["Px0"][cell]
            seen = values[~np.isnan(values)]
            fixed = (seen.sum() + np.isnan(values).sum() * expected_means[d, p]) / len(values)
            assert form.mean[d, p, 0] == pytest.approx(fixed, abs=1e-6)
    assert _config_json(TINY)["sensor_dropout"] == 0.2
    _write_csv(tmp_path / "placements.csv", dropped)
    lines = (tmp_path / "placements.csv").read_text().splitlines()
    assert sum(line.count(",,") + line.endswith(",") for line in lines[1:]) > 0  # a dropped reading: an empty cell


def test_a_missing_reading_is_no_evidence_when_localising(sensed):
    program = sensed[0]["plain"]
    rng = np.random.default_rng(0)
    readings = rng.integers(0, 60, (5, 16)).astype(float)
    readings[0, [1, 4, 9]] = np.nan
    readings[1, :] = np.nan
    readings[2, 3:] = np.nan
    got = posterior_with_gaps(program, readings)
    for row in range(5):
        present = [name for name, value in zip(SENSORS, readings[row]) if not np.isnan(value)]
        values = {name: readings[row, SENSORS.index(name)] for name in present}
        expected = localisation_question_of(program, present).batch({n: [v] for n, v in values.items()}) \
            if present else localisation_question_of(program, []).batch({})
        np.testing.assert_allclose(got[row], expected.reshape(-1), rtol=1e-9, atol=1e-12)


def test_exploration_with_dropouts_is_localised_from_the_readings_left(sensed):
    program = sensed[0]["plain"]
    columns = run_exploration(TINY, np.random.default_rng(1))
    readings = readings_of(columns)
    assert 0.15 < np.isnan(readings).mean() < 0.25
    series, localisation = learning_series(program, columns, np.random.default_rng(2), "best")
    assert len(series["Dir"]) == len(readings) and 0 < localisation.accuracy <= 1
