"""koala sweep: the same per-seed results serially, on local workers and on a dask cluster that loses a worker;
a restart reuses finished seeds; the statistics across seeds."""

from __future__ import annotations

import io
import json
import shutil
import math
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest

from bprog.scale import LocalExecutor, SerialExecutor, cluster_executor
from koala.errors import CommandLineError
from koala.experiment.config import ExperimentConfig, quick
from koala.experiment.summary import is_non_negative, is_share, mean_interval, measurements, summarize
from koala.experiment.sweep import SweepError, parse_seeds, sweep

TINY = replace(quick(ExperimentConfig()), samples_per_placement=10, exploration_steps=300, dts_ms=(300, 900),
               goals_per_dt=3, goal_period_steps=30, behaviour_steps=60, ball_steps=30, coverage_steps=60,
               hierarchy=False, figures=False, sim_profile="ideal")  # a seed in about 2.5 s; seeds 4 and 9 differ
SEEDS = (4, 9)


def results_of(out: Path, seed: int) -> dict:
    """A seed's results.json without its wall-clock time."""
    results = json.loads((out / f"seed-{seed}" / "results.json").read_text())
    results.pop("seconds")
    return results


@pytest.fixture(scope="module")
def serial_sweep(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("sweep") / "serial"
    sweep(TINY, SEEDS, out, SerialExecutor(), stream=io.StringIO())
    return out


def test_parse_seeds():
    assert parse_seeds("0-3") == [0, 1, 2, 3]
    assert parse_seeds("5,1,2-3,1") == [5, 1, 2, 3]
    for bad in ("a-b", "3-1", "-2", ""):
        with pytest.raises(CommandLineError, match="--seeds"):
            parse_seeds(bad)


def test_a_sweep_writes_each_seed_as_reproduce_does_and_the_statistics(serial_sweep):
    for seed in SEEDS:
        assert (serial_sweep / f"seed-{seed}" / "report.md").read_text().count(f"(seed {seed};") == 1
        assert results_of(serial_sweep, seed)["config"]["seed"] == seed
    summary = json.loads((serial_sweep / "summary.json").read_text())
    assert summary["seeds"] == list(SEEDS)
    per_seed = [measurements(results_of(serial_sweep, s)) for s in SEEDS]
    assert set(summary["measurements"]) == set(per_seed[0]) | set(per_seed[1])
    assert not any(key.startswith(("config", "seconds", "figures")) for key in summary["measurements"])
    entry = summary["measurements"]["turn_to_goal.900.success"]
    a, b = (m["turn_to_goal.900.success"] for m in per_seed)
    assert entry["values"] == [a, b] and entry["paper"] == 0.9
    assert entry["mean"] == pytest.approx((a + b) / 2) and entry["min"] == min(a, b) and entry["max"] == max(a, b)
    assert a != b  # (else the interval below is a point, and checks less)
    half = 12.706204736174698 * abs(a - b) / math.sqrt(2) / math.sqrt(2)  # t(0.975, 1) * sd / sqrt(n)
    # a success rate is a share: its interval is cut at 0 and 1
    assert entry["ci95"] == pytest.approx([max(0.0, (a + b) / 2 - half), min(1.0, (a + b) / 2 + half)])
    assert summary["measurements"]["coverage.localised_cells"]["paper"] == 0.188
    for key, entry in summary["measurements"].items():  # every measurement with two values: prediction and range
        xs = [v for v in entry["values"] if v is not None]
        if len(xs) < 2:
            assert entry["prediction95"] is None and entry["range"] is None, key
            continue
        mean, sd = sum(xs) / 2, abs(xs[0] - xs[1]) / math.sqrt(2)
        half = 12.706204736174698 * sd * math.sqrt(1 + 1 / 2)  # t(0.975, 1) * sd * sqrt(1 + 1/n)
        low, high = mean - half, mean + half
        if is_share(key) or is_non_negative(key):
            low, high = max(0.0, low), (min(1.0, high) if is_share(key) else high)
        assert entry["prediction95"] == pytest.approx([low, high]), key
        assert entry["range"] == [min(xs), max(xs)], key
    assert "turn_to_goal.900.ci95[1]" in summary["measurements"]  # list items by position
    text = (serial_sweep / "summary.md").read_text()
    assert "for 2 seeds (4, 9)" in text
    assert "| turn to a goal at 900 ms, Dir as in the paper | roughly 90% |" in text


def test_mean_interval_by_hand():
    assert mean_interval([1.0]) is None
    low, high = mean_interval([1.0, 2.0, 3.0, 4.0])  # mean 2.5, sd 1.2910, t(0.975, 3) = 3.1824
    assert low == pytest.approx(2.5 - 3.182446305284263 * 1.2909944487358056 / 2)
    assert high == pytest.approx(2.5 + 3.182446305284263 * 1.2909944487358056 / 2)


def test_the_interval_of_a_share_is_cut_at_0_and_1_and_no_other():
    from koala.experiment.summary import is_share

    results = [{"turn_to_goal": {"900": {"success": 0.9, "goals": 20}}, "coverage": {"localised_cells": 0.3}},
               {"turn_to_goal": {"900": {"success": 1.0, "goals": 40}}, "coverage": {"localised_cells": 0.1}}]
    m = summarize([0, 1], results, 900)["measurements"]
    half = 12.706204736174698 * math.sqrt(0.005) / math.sqrt(2)  # t(0.975, 1) * sd / sqrt(n)
    assert m["turn_to_goal.900.success"]["ci95"] == pytest.approx([0.95 - half, 1.0])
    assert m["coverage.localised_cells"]["ci95"] == [0.0, 1.0]  # 0.2 -/+ 1.27, cut at both ends
    goals_half = 12.706204736174698 * math.sqrt(200) / math.sqrt(2)  # 127: a count's interval is cut at 0 only
    assert m["turn_to_goal.900.goals"]["ci95"] == pytest.approx([0.0, 30 + goals_half])
    assert [is_share(k) for k in ("fig7.100", "behaviours.wall_following_left.at_intended_location",
                                  "turn_to_goal.900.success_by_prox.2", "coverage.minutes", "coverage.baseline.minutes",
                                  "coverage.baseline.true_cells",
                                  "behaviours.obstacle_avoidance.collisions_per_min",
                                  "turn_to_goal.900.median_seconds_to_reach")] == [True, True, True, False, False,
                                                                                  True, False, False]


def test_only_a_measurement_that_cannot_be_negative_is_cut_at_0():
    from koala.experiment.summary import is_non_negative

    results = [{"behaviours": {"wall_following_left": {"collisions_per_min": 0.0}}, "gain": -0.4},
               {"behaviours": {"wall_following_left": {"collisions_per_min": 0.2}}, "gain": 0.2}]
    m = summarize([0, 1], results, 900)["measurements"]
    half = 12.706204736174698 * math.sqrt(0.02) / math.sqrt(2)  # t(0.975, 1) * sd / sqrt(n) = 1.27
    assert m["behaviours.wall_following_left.collisions_per_min"]["ci95"] == pytest.approx([0.0, 0.1 + half])
    gain_half = 12.706204736174698 * math.sqrt(0.18) / math.sqrt(2)
    assert m["gain"]["ci95"] == pytest.approx([-0.1 - gain_half, -0.1 + gain_half])  # no bound known: as it is
    assert [is_non_negative(k) for k in ("superposition.reach_lamp.phototaxis.seconds_to_lamp[3]",
                                         "prediction_trimmed.plain.trimmed", "turn_to_goal.900.success",
                                         "abstraction.lamp_m")] == [True, True, False, False]


def test_a_seed_missing_a_value_counts_as_none():
    summary = summarize([0, 1], [{"a": {"b": 0.5, "c": None}}, {"a": {"b": 0.7}, "seconds": 9.0}], 900)
    assert summary["measurements"]["a.b"]["values"] == [0.5, 0.7]
    assert summary["measurements"]["a.c"] == {"values": [None, None], "mean": None, "min": None, "max": None,
                                              "ci95": None, "prediction95": None, "range": None, "paper": None}
    assert "seconds" not in summary["measurements"]


def test_local_workers_give_the_same_results_as_serially(serial_sweep, tmp_path):
    with LocalExecutor(2) as local:
        sweep(TINY, SEEDS, tmp_path / "local", local, stream=io.StringIO())
    for seed in SEEDS:
        assert results_of(tmp_path / "local", seed) == results_of(serial_sweep, seed)
        assert (tmp_path / "local" / f"seed-{seed}" / "data" / "exploration_series.csv").read_bytes() == \
            (serial_sweep / f"seed-{seed}" / "data" / "exploration_series.csv").read_bytes()
    assert (tmp_path / "local" / "summary.md").read_text() == (serial_sweep / "summary.md").read_text()


def test_a_restart_reuses_finished_seeds_and_reruns_the_rest(serial_sweep, tmp_path):
    out = tmp_path / "again"
    sweep(TINY, SEEDS[:1], out, SerialExecutor(), stream=io.StringIO())
    finished = (out / f"seed-{SEEDS[0]}" / "results.json").stat().st_mtime_ns
    (out / f".seed-{SEEDS[1]}.x1.partial").mkdir()  # what a killed sweep leaves: a seed begun, not renamed
    ran: list[int] = []

    def copying(config, folder):  # stands for run_seed: the serial sweep's folder, written aside then renamed
        ran.append(config.seed)
        aside = Path(folder) / f".seed-{config.seed}.x2.partial"
        shutil.copytree(serial_sweep / f"seed-{config.seed}", aside)
        aside.rename(Path(folder) / f"seed-{config.seed}")
        return config.seed

    progress = io.StringIO()
    sweep(TINY, SEEDS, out, SerialExecutor(), run=copying, stream=progress, progress=True)
    assert ran == [SEEDS[1]]
    assert (out / f"seed-{SEEDS[0]}" / "results.json").stat().st_mtime_ns == finished
    assert not list(out.glob(".seed-*"))
    assert results_of(out, SEEDS[1]) == results_of(serial_sweep, SEEDS[1])
    line = progress.getvalue().strip()
    assert line == "koala sweep: 2/2 seeds done (1 reused), 0 running, ETA 0 s"
    with pytest.raises(SweepError, match="holds a sweep with other settings \\(goals_per_dt\\)"):
        sweep(replace(TINY, goals_per_dt=5), SEEDS, out, SerialExecutor(), stream=io.StringIO())


def test_a_sweep_on_the_cluster_survives_a_lost_worker_with_the_same_results(serial_sweep, tmp_path, dask_cluster):
    out = tmp_path / "cluster"
    where = cluster_executor(dask_cluster.address)
    done: list = []
    thread = threading.Thread(target=lambda: done.append(sweep(TINY, SEEDS, out, where, stream=io.StringIO())))
    thread.start()
    try:
        deadline = time.monotonic() + 120
        while len(list(out.glob(".seed-*.partial"))) < 2:  # both seeds running, one on each worker
            assert time.monotonic() < deadline and thread.is_alive(), "the seeds did not start"
            time.sleep(0.02)
        assert not list(out.glob("seed-*"))  # neither has finished: the kill comes mid-sweep, mid-seed
        dask_cluster.kill_worker(0)
        thread.join(180)
        assert done, "the sweep did not finish"
    finally:
        where.shutdown()
        dask_cluster.add_worker()  # back to two workers for whatever runs next
    for seed in SEEDS:
        assert results_of(out, seed) == results_of(serial_sweep, seed)
    assert (out / "summary.md").read_text() == (serial_sweep / "summary.md").read_text()


def test_serial_progress_comes_seed_by_seed(serial_sweep, tmp_path):
    lines: list[str] = []

    class Lines(io.StringIO):
        def write(self, text: str) -> int:
            lines.append(text)
            return len(text)

    seen: list[int] = []

    def copying(config, folder):  # the serial sweep's folder, and how many progress lines were out before it
        seen.append(sum("seeds done" in line for line in lines))
        shutil.copytree(serial_sweep / f"seed-{config.seed}", Path(folder) / f"seed-{config.seed}")
        return config.seed

    sweep(TINY, SEEDS, tmp_path / "progress", SerialExecutor(), run=copying, stream=Lines(), progress=True)
    assert seen == [0, 1]  # the first seed's line came before the second seed ran
    assert [line.split(",")[0] for line in lines if "seeds done" in line] == \
        ["koala sweep: 1/2 seeds done (0 reused)", "koala sweep: 2/2 seeds done (0 reused)"]
