"""The Koala experiment: the learned map's qualitative answers, the measures, an end-to-end run."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from conftest import ROOT
from koala.experiment.config import ExperimentConfig, quick
from koala.experiment.exploration import coverage
from koala.experiment.prediction import behaviour_answer, prediction_grid, records_for, unchanged_fraction
from koala.experiment.trials import judge_window, wilson
from koala.recording import read_log


def test_learned_prediction_term_matches_fig4(learned_koala):
    # Fig. 4: from Dir=0, Prox=1, turning left (Rot=-1) makes Dir'=1, Prox'=1 most probable;
    # not turning keeps (0, 1); turning right gives (-1, 1).
    for rot, expected in ((-1, (1, 1)), (0, (0, 1)), (1, (-1, 1))):
        grid = prediction_grid(learned_koala["plain"], 0, 1, rot)
        assert grid.shape == (12, 3)
        d, p = np.unravel_index(grid.argmax(), grid.shape)
        assert (d - 5, p) == expected
        assert grid.sum() == pytest.approx(1.0)


def test_behaviour_answers_match_fig5(learned_koala):
    # Fig. 5: from Dir=0, Prox=1: goal -5 -> Rot=+1 very probable; goal 0 -> Rot=0; goal 2 -> Rot=-1.
    for goal, best, least in ((-5, 2, 0.9), (0, 1, 0.5), (2, 0, 0.9)):
        probs = behaviour_answer(learned_koala["plain"], 0, 1, goal, 1)
        assert probs.argmax() == best
        assert probs.max() > least
    far = behaviour_answer(learned_koala["plain"], 0, 1, -5, 1)
    assert np.isfinite(far).all() and far.sum() == pytest.approx(1.0)


def test_localisation_is_precise_enough(learned_koala):
    confusion = learned_koala["plain_confusion"]
    assert confusion.accuracy > 0.8
    assert confusion.dir_within_one > 0.97
    assert confusion.prox_accuracy > 0.95
    assert sum(map(sum, confusion.dir_matrix)) == confusion.samples == len(learned_koala["log"]["rot"])


def test_unchanged_fraction_falls_with_dt(learned_koala):
    series = learned_koala["plain_series"]
    fractions = [unchanged_fraction(records_for(series, lag)) for lag in (1, 3, 6, 9)]
    assert all(a > b for a, b in zip(fractions, fractions[1:]))
    assert 0.6 < fractions[0] < 1.0


def test_lagged_records_never_cross_a_rot_change_or_a_phase():
    series = {"Dir": np.array([0, 1, 2, 3, 4, 5]), "Prox": np.zeros(6, int), "Rot": np.array([1, 1, 1, -1, -1, -1]),
              "phase": np.array([0, 0, 0, 0, 1, 1])}
    records = records_for(series, 2)
    # starts 0 (rot 1,1) kept; 1 (1,1 then the span t+1 -> t+2 holds rot 1) kept; 2, 3: rot changes or phase ends
    assert records.column("Dir").tolist() == [0, 1]
    assert records.column("Dir_next").tolist() == [2, 3]


def test_judge_window_by_hand():
    assert judge_window(np.array([0, 1, 2, 3, 3, 3]), 3).held
    assert judge_window(np.array([0, 1, 2, 3, 4, 3]), 3).held          # one sector of slack, back at the end
    assert not judge_window(np.array([0, 1, 2, 3, 3, 4]), 3).held      # not at the goal when the next one comes
    assert not judge_window(np.array([0, 3, 5, 3]), 3).held            # wandered two sectors away
    assert not judge_window(np.array([0, 1, 1]), 3).reached
    assert judge_window(np.array([5, 6, -5, -5]), -5).held             # across the back of the robot
    assert judge_window(np.array([-5, 6, -5]), -5).held                # 6 is one sector from -5
    assert judge_window(np.array([0, 1, 2, 3]), 3).steps_to_reach == 3


def test_coverage_by_hand():
    assert coverage([0, 0, 1], [0, 0, 2], [1, 1, -1]) == pytest.approx(2 / 108)
    all_cells = [(d, p, r) for d in range(-5, 7) for p in range(3) for r in (-1, 0, 1)]
    assert coverage(*zip(*all_cells)) == 1.0
    # a cell counts from min_visits visits: five of (0, 0, 1), four of (1, 0, 1)
    assert coverage([0] * 5 + [1] * 4, [0] * 9, [1] * 9, min_visits=5) == pytest.approx(1 / 108)


def test_turn_to_goal_shares_the_goals_over_one_placement_per_prox(learned_koala):
    from koala.behaviours.spec import load_behaviour
    from koala.experiment.trials import turn_to_goal

    turn = load_behaviour(learned_koala["config"].behaviours / "turn_to_goal.yaml")
    outcomes = turn_to_goal(learned_koala["circular"], turn, goals=4, period=20, rng=np.random.default_rng(5))
    assert [o.prox for o in outcomes] == [0, 1, 1, 2]  # 4 goals over 3 placements: 1, 2, 1
    assert all(-5 <= o.start <= 6 and -5 <= o.goal <= 6 for o in outcomes)
    again = turn_to_goal(learned_koala["circular"], turn, goals=4, period=20, rng=np.random.default_rng(5))
    assert again == outcomes  # seeded: the same goals, placements and outcomes


def test_wilson_interval():
    low, high = wilson(9, 10)  # textbook: 9/10 -> (0.596, 0.982)
    assert low == pytest.approx(0.5958, abs=1e-3) and high == pytest.approx(0.9821, abs=1e-3)
    assert wilson(0, 0) == (0.0, 1.0)
    for n in range(1, 200):  # the interval always holds the rate itself, at 0 and 1 too
        for k in (0, n // 3, n):
            low, high = wilson(k, n)
            assert low <= k / n <= high


def test_reproduce_end_to_end(tmp_path):
    from koala.experiment.reproduce import _plain, reproduce

    config = replace(quick(ExperimentConfig(seed=3)), exploration_steps=600, dts_ms=(300, 900), goals_per_dt=4,
                     behaviour_steps=120, ball_steps=60, coverage_steps=120,
                     light_runs=2, light_steps=200, lamp_trials=2, lamp_steps=100, wall_light_trials=1,
                     wall_light_steps=100, place_runs=2, place_steps_per_run=2, abstract_trials=2, abstract_steps=2)
    results = reproduce(config, tmp_path, progress=False)
    saved = json.loads((tmp_path / "results.json").read_text())
    # results.json is the frozen results object, key for key and in the file's order
    assert (tmp_path / "results.json").read_text() == json.dumps(results.to_json(saved["config"]), indent=2,
                                                                  default=_plain) + "\n"
    assert list(saved) == ["config", "localisation", "localisation_accuracy", "fig7", "records", "prediction_trimmed",
                           "turn_to_goal", "turn_to_goal_circular", "turn_to_goal_literal", "behaviours",
                           "behaviours_circular", "coverage", "superposition", "abstraction",
                           "turn_to_goal_filtered", "turn_to_goal_literal_filtered", "turn_to_goal_localisation",
                           "turn_to_goal_seam_toward_goal", "turn_to_goal_seam_still", "turn_to_goal_seam_away",
                           "fig4_most_probable", "failures", "seconds", "figures"]
    assert saved["config"]["sim_profile"] == "realistic"  # the default
    for who in ("specs", "literal"):  # toward, still and away share each draw at the seam
        assert sum(saved[f"turn_to_goal_seam_{p}"][who] for p in ("toward_goal", "still", "away")) == \
            pytest.approx(1.0)
    assert set(saved["fig4_most_probable"]) == {"-1", "0", "1"}
    assert all(f["kind"] in ("stuck", "spinning", "collisions", "lost") and f["map"] in ("plain", "circular")
               for f in saved["failures"])
    # filtered localisation (dts without 100 ms: the filter's 100 ms prediction term is learned for it)
    assert list(saved["turn_to_goal_filtered"]) == ["900"]
    assert list(saved["turn_to_goal_filtered"]["900"]) == list(saved["turn_to_goal"]["900"])
    assert list(saved["turn_to_goal_literal_filtered"]) == ["plain", "circular"]
    assert list(saved["turn_to_goal_literal_filtered"]["plain"]) == list(saved["turn_to_goal_literal"]["plain"])
    tracks = saved["turn_to_goal_localisation"]
    assert {k: set(v) for k, v in tracks.items()} == {"specs": {"plain"}, "literal": {"plain", "circular"}}
    for by_kind in tracks.values():
        for pair in by_kind.values():
            assert set(pair) == {"instantaneous", "filtered"}
            for t in pair.values():
                assert t["steps"] == 4 * 100 and 0 <= t["seam_flip_rate"] <= 1 and t["accuracy"] <= t["dir_accuracy"]
    assert all(0 <= v <= 1 for v in saved["turn_to_goal_seam_toward_goal"].values())
    assert list(saved["turn_to_goal"]["900"]) == ["success", "goals", "ci95", "reached", "median_seconds_to_reach",
                                                  "success_by_prox", "failures"]  # dt_ms only where the key is no dt
    assert list(saved["turn_to_goal_literal"]["plain"])[0] == "dt_ms"
    assert "ball_pushed_m" not in saved["behaviours"]["obstacle_avoidance"]  # no ball in that arena
    with pytest.raises(AttributeError):
        results.coverage.true_cells = 1.0  # frozen
    assert set(saved["fig7"]) == {"300", "900"} and all(0 <= v <= 1 for v in saved["fig7"].values())
    for key in ("turn_to_goal", "turn_to_goal_circular"):
        for dt in ("300", "900"):
            entry = saved[key][dt]
            assert entry["goals"] == 4 and 0 <= entry["success"] <= 1
            assert entry["ci95"][0] <= entry["success"] <= entry["ci95"][1]
            assert set(entry["success_by_prox"]) == {"0", "1", "2"}
    for kind in ("plain", "circular"):  # the paper's literal estimator, at the main dt, on the same goals
        entry = saved["turn_to_goal_literal"][kind]
        assert entry["dt_ms"] == 900 and entry["goals"] == 4 and 0 <= entry["success"] <= 1
        trimmed = saved["prediction_trimmed"][kind]
        assert 0 <= trimmed["trimmed"] < trimmed["records"] == saved["records"]["900"]
        assert trimmed["covariance"] == "tied" and trimmed["trim"] == {"Dir_next": 3.0}  # as the specs declare
        assert f"The specs learn it as {trimmed['settings']}." in (tmp_path / "report.md").read_text()
    coverage = saved["coverage"]
    assert list(coverage) == ["true_cells", "localised_cells", "minutes", "baseline"]
    assert list(coverage["baseline"]) == ["true_cells", "localised_cells", "minutes"]
    assert coverage["minutes"] == coverage["baseline"]["minutes"] == pytest.approx(120 * 0.1 / 60)  # one window
    assert all(0 <= c[k] <= 1 for c in (coverage, coverage["baseline"]) for k in ("true_cells", "localised_cells"))
    assert set(saved["behaviours_circular"]) == set(saved["behaviours"])
    assert {"superposition", "abstraction"} <= set(saved)  # phase 5 (its numbers: test_koala_hierarchy.py)
    for name, b in saved["behaviours"].items():
        assert b["minutes"] == pytest.approx((60 if name.startswith("ball") else 120) * 0.1 / 60)
        assert b["collisions_per_min"] >= 0 and math.isfinite(b["collisions_per_min"])
    assert 0.5 < saved["localisation_accuracy"] <= 1
    assert saved["behaviours"]["ball_pushing"]["ball_pushed_m"] >= 0
    report = (tmp_path / "report.md").read_text()
    for name in saved["behaviours"]:  # a replay page per behaviour run, linked from the report, of its logged run
        assert f"](replay/{name}.html)" in report
        page = (tmp_path / "replay" / f"{name}.html").read_text()
        shown = json.loads(page.split('<script type="application/json" id="run-data">')[1].split("</script>")[0])
        logged = read_log(tmp_path / "data" / f"{name}.csv")
        assert shown["px"] == np.column_stack([logged[f"px{i}"] for i in range(16)]).tolist()
        assert shown["pose"] == np.column_stack([logged[c] for c in ("x", "y", "heading")]).tolist()
    assert "| turn to a goal at dt = 900 ms | roughly 90% |" in report
    assert "| the paper: a covariance per cell, no trim |" in report
    assert "18.8%" in report
    for figure in results.figures.values():
        assert (tmp_path / figure).stat().st_size > 1000
    assert (tmp_path / "learned" / "proximity_map.yaml").exists()
    assert (tmp_path / "data" / "exploration.csv").read_text().count("\n") == 3 * 600 + 1
    # The learned map saved for `bprog ask` answers like the one in memory.
    import bprog

    reloaded = bprog.load(tmp_path / "learned" / "proximity_map.yaml")
    answer = reloaded.ask("P(Rot | Dir=0 Prox=1 Dir_next=2 Prox_next=1)")
    assert answer.probs.sum() == pytest.approx(1.0)


def koala(*args: str, cwd=ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "koala.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def test_cli_run_a_behaviour_in_the_simulator(tmp_path, learned_koala):
    path = tmp_path / "map.yaml"
    learned_koala["plain"].save(path)
    out = koala("run", "obstacle_avoidance", "--sim", "--steps", "50", "--map", str(path), "--out",
                str(tmp_path / "oa.csv"))
    assert out.returncode == 0, out.stderr
    assert "50 steps (0.1 simulated min)" in out.stdout
    log = (tmp_path / "oa.csv").read_text().splitlines()
    assert len(log) == 51 and "est_dir" in log[0] and "goal_dir_next" in log[0]


@pytest.mark.parametrize("behaviour,learned", [
    ("obstacle_avoidance", "proximity_map.yaml"),
    ("phototaxis", "light_map.yaml"),
    ("phototaxis_avoiding", "superposition.yaml"),
])
def test_cli_run_defaults_to_the_learned_copy_of_the_behaviours_own_map(tmp_path, behaviour, learned):
    # A light behaviour must not be bound to the proximity map: without --map, `koala run` looks for the
    # learned map named like the behaviour's `map:` under report/learned/ (where `make demo` writes them).
    out = koala("run", behaviour, "--sim", "--steps", "5", cwd=tmp_path)
    assert out.returncode == 2
    assert out.stderr.strip() == (f"koala run: no learned map at report/learned/{learned}: run `koala reproduce "
                                  "--out report/` (or `make demo`) first, or give --map")


@pytest.mark.parametrize("args,message", [
    (("run", "no_such_behaviour", "--sim", "--steps", "5"), "no behaviour 'no_such_behaviour'; valid: random, "),
    (("run", "obstacle_avoidance", "--sim", "--steps", "5", "--map", "missing.yaml"), "no learned map at missing.yaml"),
    (("run", "turn_to_goal", "--sim", "--steps", "5", "--param", "goal"), "expected NAME=INTEGER"),
])
def test_cli_errors_are_one_line(args, message, tmp_path):
    out = koala(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert message in out.stderr and "Traceback" not in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_report_says_whether_two_rates_can_be_told_apart():
    from koala.experiment.report import _overlap
    from koala.experiment.results import GoalSummary

    def rate(low: float, high: float) -> GoalSummary:
        return GoalSummary(success=(low + high) / 2, goals=10, ci95=(low, high), reached=1.0,
                           median_seconds_to_reach=None, success_by_prox={}, failures=())

    assert "do not overlap" in _overlap(rate(0.50, 0.69), rate(0.70, 0.90))
    assert "cannot tell" in _overlap(rate(0.50, 0.70), rate(0.70, 0.90))  # touching counts
    assert "cannot tell" in _overlap(rate(0.80, 0.95), rate(0.60, 0.85))


def test_the_experiments_own_faults_are_koala_errors():
    import bprog
    from koala.errors import ArenaError, PlacementError
    from koala.experiment.hierarchy.light import light_dir
    from koala.experiment.trials import arena_named, random_start
    from koala.sim import Arena, Box, Simulator

    with pytest.raises(ArenaError, match="unknown arena 'moon'; valid: single_wall, box_room, ball_room, lamp_room"):
        arena_named("moon")
    with pytest.raises(ArenaError, match="no lamp"):
        light_dir(Simulator(Arena.single_wall(), rng=0))
    # the only poses 0.45 m from the room's walls are inside the box in its middle
    tiny = Simulator(Arena.box_room(1.0, 1.0, obstacles=(Box((0.5, 0.5), (0.4, 0.4)),)), rng=0)
    with pytest.raises(PlacementError, match="no free start pose in the arena after 5 tries") as info:
        random_start(tiny, np.random.default_rng(0), tries=5)
    assert not isinstance(info.value, bprog.BprogError)


def test_seam_crossings_and_the_localisation_track():
    from koala.experiment.trials import localisation_track, seam_crossings

    dirs = np.array([5, 6, -5, -4, -5, 6, 0, 6])
    # 5->6 no, 6->-5 yes, -5->-4 no, -4->-5 no, -5->6 yes, 6->0 and 0->6 (6 sectors, half-way round:
    # no shortest way) no
    assert seam_crossings(dirs).tolist() == [False, True, False, False, True, False, False]
    assert seam_crossings(np.array([5, -4])).tolist() == [True]  # 5 -> 6 -> -5 -> -4: across the seam
    est = {"est_dir": np.array([6, -5, 6, 6]), "est_prox": np.array([1, 1, 1, 0]),
           "dir": np.array([6, 6, -5, 6]), "prox": np.array([1, 1, 1, 1])}
    other = {"est_dir": np.array([0, 1]), "est_prox": np.array([2, 2]), "dir": np.array([0, 0]),
             "prox": np.array([2, 2])}
    track = localisation_track([est, other])
    # est flips 6->-5, -5->6 (the truth flips at the second: 6->-5), 6->6: one flip of 3 + 1 pairs; the join of the
    # two runs is no pair
    assert track.seam_flip_rate == pytest.approx(1 / 4)
    assert track.steps == 6
    assert track.dir_accuracy == pytest.approx(3 / 6)  # steps 0, 3 and 4
    assert track.accuracy == pytest.approx(2 / 6)  # step 3 has the wrong Prox


def test_stuck_at_seam_counts_goals_missed_with_the_robot_left_at_the_seam():
    from koala.experiment.trials import GoalOutcome, stuck_at_seam

    outcomes = [GoalOutcome(goal=-1, start=-4, reached=False, held=False, steps_to_reach=None),  # ends at 6: stuck
                GoalOutcome(goal=6, start=2, reached=False, held=False, steps_to_reach=None),  # goal at the seam
                GoalOutcome(goal=3, start=3, reached=True, held=True, steps_to_reach=0),  # held
                GoalOutcome(goal=2, start=0, reached=False, held=False, steps_to_reach=None)]  # ends at 1
    dirs = np.array([-4, 6, 2, 5, 3, 3, 0, 1])
    assert stuck_at_seam(outcomes, dirs, period=2) == 1
