"""Simulation profiles (koala.sim.profile) and the failure flags (koala.experiment.failures).

The ideal profile is checked against a trace the simulator wrote before the profiles existed
(tests/koala/ideal_trace.py says how it was made); the realistic one against geometry and timing worked by hand.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from koala.errors import CommandLineError
from koala.experiment.failures import failures_of, sentence
from koala.sim import Arena, KoalaParams
from koala.sim.profile import IDEAL, REALISTIC, profile_named, realism_only, serial_latency

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))
from ideal_trace import trace  # noqa: E402


def test_the_ideal_profile_is_the_world_it_replaced_number_for_number():
    reference = json.loads((HERE / "data" / "ideal_trace.json").read_text())
    assert json.loads(json.dumps(trace(lambda arena, seed: IDEAL.simulator(arena, rng=seed)))) == reference
    realistic = json.loads(json.dumps(trace(lambda arena, seed: REALISTIC.simulator(arena, rng=seed))))
    assert realistic["box_room"] != reference["box_room"]  # the trace can tell the profiles apart


def test_profiles_by_name_and_a_clear_error():
    assert profile_named("ideal").params == KoalaParams() and profile_named("realistic") is REALISTIC
    assert profile_named("ideal+crosstalk").params.ir.crosstalk == REALISTIC.params.ir.crosstalk
    with pytest.raises(CommandLineError, match="valid: realistic, ideal"):
        profile_named("rough")
    with pytest.raises(CommandLineError, match="unknown realism factor 'x'"):
        realism_only("x")


def test_latency_is_the_serial_round_trip_at_38400_baud():
    # N reply "n" + 16 x ",999" + CRLF = 67 chars, "D,-29,29\r" = 9; 11 bits a char; 2 x 2 ms firmware + 3 ms host
    assert serial_latency() == pytest.approx(76 * 11 / 38400 + 0.007)
    assert serial_latency(9600) == pytest.approx(76 * 11 / 9600 + 0.007)


def test_realistic_turn_latency_acceleration_and_slip_by_hand():
    p = REALISTIC.params.noiseless()
    profile = type(REALISTIC)("test", p, REALISTIC.wall_materials, REALISTIC.box_material)
    sim = profile.simulator(Arena.single_wall(), rng=0)
    sim.place(0.0, 1.0, 0.0)
    sim.step(-29, 29)  # 3 substeps of latency, then each wheel ramps at 0.5 m/s^2 (5 mm/s a substep) to 87 mm/s
    speeds = [min(0.087, 0.005 * k) for k in range(1, 8)]  # 7 substeps after the latency
    omega = [2 * v / 0.30 for v in speeds]
    turned = sum(w * (1 - 0.10 - 0.20 * w) * 0.01 for w in omega)
    assert sim.pose.heading == pytest.approx(turned, rel=1e-9)
    for _ in range(20):  # at full speed: 0.58 rad/s less 10% + 20% x 0.58
        sim.step(-29, 29)
    before = sim.pose.heading
    sim.step(-29, 29)
    w = 2 * 0.087 / 0.30
    assert sim.pose.heading - before == pytest.approx(w * (1 - 0.10 - 0.20 * w) * 0.1, rel=1e-9)


def test_materials_dress_the_room_and_leave_the_calibration_wall_white():
    room = REALISTIC.dress(Arena.box_room())
    assert sorted(set(room.segments.reflectivity.tolist())) == [0.45, 0.7, 1.0]
    assert REALISTIC.dress(Arena.single_wall()).segments.reflectivity.tolist() == [1.0]
    assert IDEAL.dress(Arena.box_room()) == Arena.box_room()


def test_ambient_light_lowers_the_echo_and_a_lamp_lowers_it_more():
    p = REALISTIC.params.noiseless()
    profile = type(REALISTIC)("test", p)
    dark, lit = (profile.simulator(arena, rng=1) for arena in (Arena.single_wall(), Arena.single_wall().with_light(
        __import__("koala.sim", fromlist=["Light"]).Light((0.0, 0.6), 3.0))))
    for sim in (dark, lit):
        sim.place_at_location(0, 2)
    assert dark._hall == lit._hall  # the same seed, the same session's light
    assert lit.ambient_light().sum() > dark.ambient_light().sum() > 0
    assert np.all(dark.ambient_light() == dark._hall)  # no lamp: the hall's light alone
    for sim in (dark, lit):  # gain divided by 1 + light / 3, plus 3 units per unit of light, crosstalk 4%
        light = sim.ambient_light()
        gain = np.asarray(p.ir.gains) * p.ir.max_value
        expected = np.asarray(p.ir.offsets) + gain * with_crosstalk(sim.proximity_echo(), 0.04) / (1 + light / 3.0) \
            + 3.0 * light
        assert sim.read_proximity().tolist() == np.clip(np.rint(expected), 0, 1023).astype(int).tolist()


def with_crosstalk(echo, c):
    from koala.sim.sensors import with_crosstalk as add

    return add(echo, c)


# -- failures, on crafted traces ----------------------------------------------------------------------------------

def crafted(x, y, rot):
    return {"x": np.asarray(x, float), "y": np.asarray(y, float), "rot": np.asarray(rot)}


def kinds(found):
    return [f.kind for f in found]


def test_a_robot_held_still_for_20_s_is_stuck():
    moving = np.linspace(0, 29.9, 300)  # 10 cm a step
    x = np.concatenate([moving, np.full(250, 30.0) + 0.01 * np.sin(np.arange(250))])
    found = failures_of("ball_pushing", "plain", crafted(x, np.zeros(550), np.zeros(550)), 0, 0.9)
    assert kinds(found) == ["stuck"] and found[0].start_s == pytest.approx(30.0) and found[0].value <= 0.02
    assert "was stuck: from 30.0 s" in sentence(found[0], crafted(x, np.zeros(550), np.zeros(550)))
    almost = failures_of("ball_pushing", "plain", crafted(np.concatenate([moving, np.full(199, 30.0)]),
                                                         np.zeros(499), np.zeros(499)), 0, 0.9)
    assert almost == []  # 19.9 s is not 20 s


def test_circling_in_a_small_patch_is_spinning_but_a_wide_circle_is_not():
    t = np.arange(600) * 0.1
    rot = np.where(np.arange(600) % 10 < 8, -1, 0)  # left on 80% of the steps
    small = crafted(0.2 * np.cos(t), 0.2 * np.sin(t), rot)
    assert kinds(failures_of("wall_following_left", "circular", small, 0, 0.5)) == ["spinning"]
    wide = crafted(1.0 * np.cos(t), 1.0 * np.sin(t), rot)
    assert failures_of("wall_following_left", "circular", wide, 0, 0.5) == []
    assert failures_of("wall_following_left", "circular", crafted(small["x"], small["y"], rot * 0), 0, 0.5) == []


def test_a_collision_flags_only_the_behaviours_the_paper_ran_collision_free():
    line = crafted(np.linspace(0, 2, 100), np.zeros(100), np.zeros(100))
    seven = failures_of("wall_following_right", "plain", line, 7, 0.5)
    assert kinds(seven) == ["collisions"]
    assert "collided 7 times, where" in sentence(seven[0], line)
    assert "collided once, where" in sentence(failures_of("wall_following_right", "plain", line, 1, 0.5)[0], line)
    assert failures_of("ball_pushing", "plain", line, 7, 0.5) == []
    assert failures_of("obstacle_avoidance", "plain", line, 0, 0.5) == []


def test_under_10_percent_at_the_intended_location_is_lost():
    line = crafted(np.linspace(0, 2, 100), np.zeros(100), np.zeros(100))
    found = failures_of("wall_following_left", "circular", line, 0, 0.099)
    assert kinds(found) == ["lost"] and found[0].value == 0.099 and found[0].threshold == 0.10
    assert failures_of("wall_following_left", "circular", line, 0, 0.10) == []
    assert failures_of("obstacle_avoidance", "plain", line, 0, 0.0) == []  # it only passes through its goal
    assert "was lost: it spent 9.9% of its time" in sentence(found[0], line)


def test_seed_43_left_wall_following_with_circular_dir_is_flagged_lost(tmp_path):
    """The issue's case: `koala reproduce --seed 43 --sim-profile ideal`, left wall following with circular Dir
    circles in a small patch, never at its intended location. Phases 1-3 as reproduce runs them (the map at
    900 ms does not depend on the other dts, quick or full), then reproduce's draws up to that run: one for the
    turn-to-goal trials, one per behaviour before it; the run is quick's 600 steps (the first minute of the full
    run's 3000, from the same draws)."""
    from dataclasses import replace as changed

    from bprog.progress import Progress
    from koala.behaviours.spec import load_behaviour
    from koala.experiment import reproduce as rep
    from koala.experiment.config import ExperimentConfig, quick
    from koala.experiment.trials import run_behaviour

    config = changed(quick(ExperimentConfig(seed=43, sim_profile="ideal")), dts_ms=(900,), figures=False)
    for sub in ("data", "learned"):
        (tmp_path / sub).mkdir()
    bar = lambda label, total: Progress(label, total, enabled=False)  # noqa: E731
    rng = np.random.default_rng(config.seed)
    sensed = rep._sensor_model(config, rng, tmp_path, bar)
    series, _, _ = rep._exploration(config, sensed, rng, tmp_path, bar)
    learned, _, _ = rep._prediction_terms(config, series, sensed, bar)
    rng.integers(1 << 62)  # the turn-to-goal trials' seed
    seeds = [rng.integers(1 << 62) for _ in rep.BEHAVIOURS]
    name = "wall_following_left"
    behaviour = load_behaviour(config.behaviours / f"{name}.yaml")
    run = run_behaviour(learned["circular"][900], behaviour, config.behaviour_steps,
                        np.random.default_rng(seeds[rep.BEHAVIOURS.index(name)]), profile=IDEAL)
    found = failures_of(name, "circular", run.columns, run.collisions, run.at_intended_location)
    assert "lost" in kinds(found) and run.at_intended_location < 0.10
    assert "spinning" in kinds(found)  # turning left on most steps, in a patch under 0.6 m


def test_the_cli_takes_a_profile_and_refuses_an_unknown_one_in_one_line(tmp_path, capsys):
    from koala.cli import main

    log = tmp_path / "log.csv"
    assert main(["sim", "--steps", "3", "--prox", "1", "--out", str(log), "--sim-profile", "ideal", "--quiet"]) == 0
    ideal = log.read_text()
    assert main(["sim", "--steps", "3", "--prox", "1", "--out", str(log), "--quiet"]) == 0  # realistic by default
    assert log.read_text() != ideal
    with pytest.raises(SystemExit) as stop:
        main(["reproduce", "--out", str(tmp_path / "r"), "--sim-profile", "rough"])
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.count("\n") == 1 and "unknown simulation profile 'rough'" in err
    assert not (tmp_path / "r").exists()  # refused before any work


def test_the_sensitivity_sweeps_take_every_factor_alone_and_render_their_table():
    from koala.experiment.sensitivity import PROFILES, extract, table_lines
    from koala.sim.profile import REALISM_FACTORS

    assert sorted(p.removeprefix("ideal+") for p in PROFILES if p.startswith("ideal+")) == sorted(REALISM_FACTORS)
    ideal = {"fig7.100": {"values": [0.9, 0.92], "mean": 0.91, "ci95": [0.8, 1.0]}}
    noisy = {"fig7.100": {"values": [0.8, 0.86], "mean": 0.83, "ci95": [0.6, 1.0]}}
    data = extract({"ideal": ideal, "ideal+ir_noise": noisy}, [0, 1])
    mean, low, high = data["profiles"]["ideal+ir_noise"]["fig7.100"]["difference"]
    half = 12.706204736174698 * (0.04 / math.sqrt(2)) / math.sqrt(2)  # differences -0.10, -0.06
    assert (mean, low, high) == pytest.approx((-0.08, -0.08 - half, -0.08 + half))
    lines = table_lines(data)
    assert lines[0].startswith("| profile (%) | localisation | Fig. 7 at 100 ms |")
    assert lines[2] == "| `ideal` | n/a | 91.0 | " + " | ".join(["n/a"] * 8) + " |"
    assert lines[3] == (f"| `ideal+ir_noise` | n/a | 83.0 (-8.0 [{100 * low:+.1f}, {100 * high:+.1f}]) | "
                        + " | ".join(["n/a"] * 8) + " |")


def test_the_docs_sensitivity_table_is_the_committed_sweeps():
    from koala.experiment.sensitivity import table_lines

    root = HERE.parent.parent
    data = json.loads((root / "bench" / "results" / "sensitivity.json").read_text())
    text = (root / "docs" / "koala-experiment.md").read_text()
    start = text.index("<!-- sensitivity table: bench/results/sensitivity.json -->\n") + len(
        "<!-- sensitivity table: bench/results/sensitivity.json -->\n")
    table = text[start:text.index("<!-- end of sensitivity table -->")].strip().splitlines()
    assert data["seeds"] == list(range(10)) and "ideal" in data["profiles"]
    assert table == table_lines(data)
