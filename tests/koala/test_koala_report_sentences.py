"""Every sentence of report.md and summary.md that says something about the run is computed from the results:
change the results, and the sentence changes."""

from __future__ import annotations

from dataclasses import replace

import pytest

from koala.experiment.config import ExperimentConfig, quick
from koala.experiment.report import crosses_seam, report_lines
from koala.experiment.summary import against_paper, difference_sentence

TINY = replace(quick(ExperimentConfig(seed=2)), samples_per_placement=10, exploration_steps=300,
               dts_ms=(100, 300, 900), goals_per_dt=3, goal_period_steps=30, behaviour_steps=60, ball_steps=30,
               coverage_steps=60, light_runs=2, light_steps=150, lamp_trials=2, lamp_steps=80, wall_light_trials=1,
               wall_light_steps=80, place_runs=2, place_steps_per_run=2, abstract_trials=2, abstract_steps=2,
               figures=False)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    from koala.experiment.reproduce import reproduce

    return reproduce(TINY, tmp_path_factory.mktemp("report"), progress=False)


def report(results) -> str:
    return "\n".join(report_lines(results, TINY))


def test_the_known_fixed_sentences_are_gone(run):
    text = report(run)
    for fixed in ("higher still", "oscillates between", "cross it more often", "Reading it honestly",
                  "rarely sees Prox 1 or 2", "stays far from 100% because", "already tends to keep the light",
                  "Smaller dt work worse, as the paper says", "decides the literal estimator's rate"):
        assert fixed not in text, fixed


def test_fig7_sentence_follows_the_fractions(run):
    records = {**run.records, "100": 1000}
    falling = replace(run, fig7={"100": 0.80, "300": 0.60, "900": 0.30}, records=records)
    assert "the fraction falls at every one of the 2 steps of dt; at 100 ms it is 80.0%, higher than the paper's" \
        in report(falling)
    rising = replace(run, fig7={"100": 0.65, "300": 0.60, "900": 0.62}, records=records)
    assert "the fraction falls at 1 of the 2 steps of dt (not at 300→900 ms); at 100 ms it is 65.0%, lower than " \
           "the paper's" in report(rising)
    tiny = replace(run, fig7={"100": 0.705, "300": 0.60, "900": 0.30}, records=records)  # 1000 records: within noise
    assert "at 100 ms it is 70.5%, not measurably different from the paper's" in report(tiny)


def test_turn_to_goal_sentence_compares_the_smallest_dt_with_the_main_one(run):
    def with_rates(small: float, main: float, goals: int = 100):
        tg = {**run.turn_to_goal, "100": replace(run.turn_to_goal["100"], success=small, goals=goals),
              "900": replace(run.turn_to_goal["900"], success=main, goals=goals)}
        return report(replace(run, turn_to_goal=tg, fig7={**run.fig7, "100": 0.9}))

    assert "the smallest dt, 100 ms, reaches 20.0% with Dir as in the paper, lower than the 80.0% at 900 ms " \
           "(as the paper finds" in with_rates(0.2, 0.8)
    assert "reaches 90.0% with Dir as in the paper, higher than the 50.0% at 900 ms (the reverse of the paper's " \
           "finding" in with_rates(0.9, 0.5)
    assert "reaches 85.0% with Dir as in the paper, not measurably different from the 88.0% at 900 ms (no " \
           "measurable difference, where the paper finds one" in with_rates(0.85, 0.88)
    assert "reaches 0.0% with Dir as in the paper, lower than the 100.0% at 900 ms" in with_rates(0.0, 1.0, 3)
    assert "and 90.0% of its records show no change." in with_rates(0.9, 0.5)


def test_seam_crossings_by_hand():
    assert crosses_seam(6, -5) and crosses_seam(-5, 6) and crosses_seam(5, -4)
    assert not crosses_seam(0, 3) and not crosses_seam(-5, -2) and not crosses_seam(6, 1)
    assert crosses_seam(4, -3)  # 4 -> 6 -> -3 is 5 sectors, 4 -> -3 through 0 would be 7


def test_estimator_sentence_counts_the_failures_across_the_seam(run):
    literal = {**run.turn_to_goal_literal,
               "plain": replace(run.turn_to_goal_literal["plain"], failures=((6, -5), (5, -4), (0, 2)))}
    specs = {**run.turn_to_goal, "900": replace(run.turn_to_goal["900"], failures=((0, 1),))}
    text = report(replace(run, turn_to_goal_literal=literal, turn_to_goal=specs))
    assert "crosses the −5/6 seam in 2 of the 3 listed for the literal estimator, and in 0 of the 1 listed for " \
           "the specs'." in text
    none = {**run.turn_to_goal, "900": replace(run.turn_to_goal["900"], failures=())}
    assert "and in none, as no goal failed for the specs'." in report(replace(run, turn_to_goal=none,
                                                                             turn_to_goal_literal=literal))


def test_wall_following_sides_are_compared_as_measured(run):
    def sides(left: float, right: float, minutes: float = 5.0) -> str:
        b = {**run.behaviours, "wall_following_left": replace(run.behaviours["wall_following_left"],
                                                              at_intended_location=left, minutes=minutes),
             "wall_following_right": replace(run.behaviours["wall_following_right"], at_intended_location=right,
                                             minutes=minutes)}
        return report(replace(run, behaviours=b))

    assert "left wall following is at its intended location 90.0% of the steps, higher than right wall " \
           "following's 30.0%" in sides(0.9, 0.3)
    assert "at its intended location 10.0% of the steps, lower than right wall following's 60.0%" in sides(0.1, 0.6)
    # 5 minutes of steps count as 150 samples: 55% against 52.5% is within their noise, 66% is not
    assert "at its intended location 55.0% of the steps, not measurably different from right wall following's " \
           "52.5%" in sides(0.55, 0.525)
    assert "at its intended location 66.0% of the steps, higher than right wall following's 52.5%" in sides(0.66, 0.525)
    # a minute (30 samples): 66% against 52.5% is within the noise
    assert "66.0% of the steps, not measurably different from right wall following's" in sides(0.66, 0.525, 1.0)


def test_coverage_sentences_compare_like_for_like(run):
    from koala.experiment.results import Coverage, CoverageWindow

    def covered(true, localised, base_true, base_localised, minutes=5.0):
        return report(replace(run, coverage=Coverage(true, localised, minutes,
                                                     CoverageWindow(base_true, base_localised, minutes))))

    text = covered(0.5, 0.3, 0.4, 0.4)
    assert "visited at least 5 times in the same 5.0-minute window (the paper's is 5 minutes), by the true" in text
    assert "Here, by true cells, it covers more than one random-exploration phase; by localised cells, less " \
           "than it (a difference under 5 cells is no measurable difference)." in text
    assert "| obstacle avoidance | 50.0% | 30.0% (paper: 18.8%) |" in text
    tiny = covered(0.41, 0.4, 0.4, 0.4, minutes=1.0)  # one cell apart, and a zero difference
    assert "in the same 1.0-minute window (the paper's is 5 minutes; this run is shorter)" in tiny
    assert "by true cells, it covers no measurably different share from one random-exploration phase; by " \
           "localised cells, no measurably different share from it" in tiny
    assert "in 1.0 min (true cells 41.0%)" in tiny  # the summary table labels the real window


def test_hierarchy_sentences_follow_its_results(run):
    sup = run.hierarchy.superposition
    reach = dict(sup.reach_lamp)
    names = list(reach)
    first, second = names[0], names[1]
    reach[first] = replace(reach[first], success=1.0, ci95=(0.9, 1.0), collisions_per_min=5.0)
    reach[second] = replace(reach[second], success=0.0, ci95=(0.0, 0.1), collisions_per_min=0.0)
    for other in names[2:]:
        reach[other] = replace(reach[other], success=0.5, ci95=(0.2, 0.8), collisions_per_min=1.0)
    text = report(replace(run, hierarchy=replace(run.hierarchy, superposition=replace(sup, reach_lamp=reach))))
    assert f"Here {first.replace('_', ' ')} reaches the lamp most often (100.0%) and " \
           f"{second.replace('_', ' ')} collides least (0.00 per minute)." in text
    wl = dict(sup.wall_light_left)
    for value, words in ((0.9, "more than"), (0.0, "less than"), (0.31, "not measurably different from")):
        wl["wall_following_light_left"] = replace(wl["wall_following_light_left"], near_wall_light_left=value,
                                                  minutes=10.0)
        wl["wall_following_right"] = replace(wl["wall_following_right"], near_wall_light_left=0.3, minutes=10.0)
        text = report(replace(run, hierarchy=replace(run.hierarchy, superposition=replace(sup, wall_light_left=wl))))
        assert f"of the time, {words} right-hand wall following's 30.0%" in text
    assert "asks it to turn round" not in text and "which the map does not model" not in text
    lm = sup.light_map
    lags = {lag: replace(q, phototaxis_agreement=0.9 if int(lag) != lm.lag else 0.5) for lag, q in lm.lags.items()}
    text = report(replace(run, hierarchy=replace(run.hierarchy, superposition=replace(
        sup, light_map=replace(lm, lags=lags)))))
    assert len(lags) > 1 and f"than the lag used ({lm.lag}: 50.0%); {len(lags) - 1} of the {len(lags)} lags scored do." \
        in text


def test_the_abstraction_is_set_against_the_uniform_choice(run):
    ab = run.hierarchy.abstraction

    def verdict(best: float, uniform: float) -> str:
        reach = {"best": replace(ab.reach_lamp["best"], success=best, trials=20),
                 "uniform": replace(ab.reach_lamp["uniform"], success=uniform, trials=20)}
        return report(replace(run, hierarchy=replace(run.hierarchy, abstraction=replace(ab, reach_lamp=reach))))

    assert "The learned choice reaches the lamp less often than the uniform one (55.0% against 90.0%, 20 trials " \
           "each)." in verdict(0.55, 0.9)  # seed 41 of the issue: the reverse of a win
    assert "reaches the lamp more often than the uniform one (90.0% against 40.0%" in verdict(0.9, 0.4)
    assert "not measurably more or less often than the uniform one (0.0% against 0.0%" in verdict(0.0, 0.0)


def test_summary_sentences_follow_the_numbers():
    entry = {"values": [0.8, 0.9], "paper": 0.9, "ci95": [0.85, 0.95], "prediction95": [0.7, 1.0]}
    assert against_paper(entry) == ("the paper's 90.0% is inside the prediction interval: an ordinary single run "
                                    "here")
    assert against_paper({**entry, "prediction95": [0.91, 0.95]}) == "the paper's 90.0% is below the prediction " \
                                                                     "interval"
    assert against_paper({**entry, "prediction95": [0.5, 0.6]}) == "the paper's 90.0% is above the prediction interval"
    assert against_paper({**entry, "paper": None, "values": [0.0, 0.2, 0.0]}, counted="collisions") == \
        "collisions in 1 of 3 seeds"
    assert against_paper({**entry, "paper": None, "values": [0.0, 0.0]}, counted="collisions") == \
        "no collisions in any of the 2 seeds"
    a, b = {"values": [0.5, 0.6, 0.7]}, {"values": [0.7, 0.8, 0.9]}
    assert difference_sentence("x", a, b) == ("x: +20.0 points on average (95% interval +20.0 to +20.0); the "
                                              "interval excludes 0, so the seeds show a difference.")
    c = {"values": [0.7, 0.5, 0.8]}
    assert "the interval includes 0: no measurable change over these seeds" in difference_sentence("x", a, c)


def test_ties_are_named_together(run):
    sup = run.hierarchy.superposition
    reach = {n: replace(s, success=0.5, ci95=(0.2, 0.8), collisions_per_min=1.0) for n, s in sup.reach_lamp.items()}
    text = report(replace(run, hierarchy=replace(run.hierarchy, superposition=replace(sup, reach_lamp=reach))))
    names = [n.replace("_", " ") for n in reach]
    every = f"{', '.join(names[:-1])} and {names[-1]}"
    assert f"Here {every} reach the lamp most often (50.0%) and {every} collide least (1.00 per minute)." in text


def test_filtered_sentences_follow_the_results(run):
    from koala.experiment.results import LocalisationTrack

    def track(accuracy, flips, stuck=0, steps=10000):
        return LocalisationTrack(accuracy=accuracy, dir_accuracy=accuracy, seam_flip_rate=flips, steps=steps,
                                 stuck_at_seam=stuck)

    literal = replace(run.turn_to_goal_literal["plain"], success=0.5, goals=4)
    filtered = replace(literal, success=0.75)
    tracks = {**run.turn_to_goal_localisation,
              "literal": {**run.turn_to_goal_localisation["literal"],
                          "plain": {"instantaneous": track(0.7, 0.014), "filtered": track(0.95, 0.0141, stuck=1)}}}
    changed = replace(run, turn_to_goal_literal={**run.turn_to_goal_literal, "plain": literal},
                      turn_to_goal_literal_filtered={**run.turn_to_goal_literal_filtered, "plain": filtered},
                      turn_to_goal_localisation=tracks,
                      turn_to_goal_seam_toward_goal={"specs": 0.6, "literal": 0.655},
                      turn_to_goal_seam_still={"specs": 0.3, "literal": 0.199},
                      turn_to_goal_seam_away={"specs": 0.1, "literal": 0.146})
    text = report(changed)
    # a tiny change (1.4% -> 1.4%) is no change, and is not explained by its sign
    assert "by +25.0 points, no measurable change with the literal one (Dir as in the paper); with the literal one " \
           "it raises the localisation accuracy (70.0% → 95.0%) and makes no measurable change to the seam flip " \
           "rate (1.4% → 1.4%), within this run's noise. The seam flip rate is within this run's noise" in text
    assert "The belief carries" not in text and "follows the truth a step or more late" not in text
    assert "the paper's roughly 90% is within the noise of the literal estimator's filtered rate. Of its 1 goals " \
           "not held, 1 ended with the robot at the seam." in text
    # the numbers: of the 34.5% not toward the goal, 19.9% are Rot = 0 and only 14.6% turn away
    assert "gives the turn toward a goal off the seam 65.5% on average, Rot = 0 19.9% and the turn away 14.6% " \
           "(the specs': 60.0%, 30.0%, 10.0%)" in text
    assert "34.5% of its draws" not in text
    worse = {**tracks, "literal": {**tracks["literal"], "plain": {"instantaneous": track(0.9, 0.01),
                                                                  "filtered": track(0.6, 0.2)}}}
    text = report(replace(changed, turn_to_goal_localisation=worse))
    assert "lowers the localisation accuracy (90.0% → 60.0%) and raises the seam flip rate (1.0% → 20.0%). A filter " \
           "follows the truth a step or more late" in text
    better = {**tracks, "literal": {**tracks["literal"], "plain": {"instantaneous": track(0.9, 0.2),
                                                                   "filtered": track(0.9, 0.0)}}}
    text = report(replace(changed, turn_to_goal_localisation=better))
    assert "makes no measurable change to the localisation accuracy (90.0% → 90.0%), within this run's noise and " \
           "lowers the seam flip rate (20.0% → 0.0%). The belief carries" in text
