"""The behaviour specs: they load, their goal rules are the paper's, bad specs give located errors."""

from __future__ import annotations

import numpy as np
import pytest

import bprog
from conftest import SPECS
from koala.behaviours.policy import BehaviourPolicy
from koala.behaviours.spec import load_behaviour
from koala.errors import BehaviourError, KoalaError

BEHAVIOURS = SPECS / "koala" / "behaviours"
ALL = ("turn_to_goal", "obstacle_avoidance", "wall_following_right", "wall_following_left", "ball_pushing",
       "ball_avoidance", "ball_orbiting")


@pytest.mark.parametrize("name", ALL)
def test_every_behaviour_loads_and_binds_to_the_map(name, learned_koala):
    behaviour = load_behaviour(BEHAVIOURS / f"{name}.yaml")
    assert behaviour.name == name
    assert behaviour.load_map().name == "koala_proximity_map"
    import numpy as np

    policy = BehaviourPolicy(behaviour, learned_koala["plain"], np.random.default_rng(0), {"goal": 0})
    assert policy.location_vars == ("Dir", "Prox")
    assert policy.goal_vars == ("Dir_next", "Prox_next")


def goals(name: str, **params):
    behaviour = load_behaviour(BEHAVIOURS / f"{name}.yaml")
    return {(d, p): tuple(behaviour.goal({"Dir": d, "Prox": p}, params).values())
            for d in range(-5, 7) for p in range(3)}


def test_obstacle_avoidance_goals_are_the_papers():
    # Section IV-B: Dir' = -5 when Dir <= 0, Dir' = 6 when Dir >= 1; Prox' = 0.
    for (d, p), goal in goals("obstacle_avoidance").items():
        assert goal == ((-5, 0) if d <= 0 else (6, 0))
    assert goals("ball_avoidance") == goals("obstacle_avoidance")


def test_wall_following_goals_are_the_papers_and_mirrored():
    right = goals("wall_following_right")
    left = goals("wall_following_left")
    for (d, p), goal in right.items():
        assert goal == {0: (2, 1), 1: (3, 1), 2: (4, 1)}[p]
        assert left[(d, p)] == (-goal[0], goal[1])
    assert goals("ball_orbiting") == right


def test_ball_pushing_and_turn_to_goal_goals():
    assert set(goals("ball_pushing").values()) == {(0, 2)}
    turn = goals("turn_to_goal", goal=-3)
    assert all(goal == (-3, p) for (d, p), goal in turn.items())  # Prox' = Prox


@pytest.mark.parametrize("text,line,message", [
    ("behaviour: b\nmap: ../proximity_map.yaml\nquestion: behaviour\nspeed: 3\ngoal:\n  - set: {Dir_next: 0}\n",
     4, "unknown key 'speed'"),
    ("behaviour: b\nmap: ../proximity_map.yaml\nquestion: behaviour\ngoal:\n  - when: {Dir: {range: [1]}}\n"
     "    set: {Dir_next: 0, Prox_next: 0}\n", 5, "range is [low, high]"),
    ("behaviour: b\nmap: ../proximity_map.yaml\nquestion: behaviour\ngoal:\n  - set: {Dir_next: {param: g}}\n",
     5, "parameter 'g' is not declared"),
    ("behaviour: b\nmap: ../proximity_map.yaml\nquestion: behaviour\nchoose: maybe\ngoal:\n  - set: {Dir_next: 0}\n",
     4, "choose must be one of: draw, best"),
])
def test_behaviour_spec_errors_are_located(tmp_path, text, line, message):
    path = tmp_path / "b.yaml"
    path.write_text(text)
    with pytest.raises(BehaviourError) as info:
        load_behaviour(path)
    assert info.value.line == line and info.value.source == str(path)
    assert str(info.value).startswith(f"{path}:{line}: ") and message in str(info.value)
    assert not isinstance(info.value, bprog.BprogError)  # koala's own error, not bprog's


def test_an_unreadable_or_broken_behaviour_file_is_a_behaviour_error(tmp_path):
    with pytest.raises(BehaviourError, match=r"missing\.yaml: no such file"):  # through bprog's file policy
        load_behaviour(tmp_path / "missing.yaml")
    (tmp_path / "broken.yaml").write_text("behaviour: b\ngoal: [\n")
    with pytest.raises(BehaviourError) as info:
        load_behaviour(tmp_path / "broken.yaml")
    assert info.value.source == str(tmp_path / "broken.yaml") and info.value.line is not None


def test_a_missing_parameter_or_unmatched_location_is_a_koala_error():
    turn = load_behaviour(BEHAVIOURS / "turn_to_goal.yaml")
    with pytest.raises(KoalaError, match="needs the parameter"):
        turn.goal({"Dir": 0, "Prox": 1})


def test_a_map_not_learned_yet_is_refused_clearly():
    import numpy as np

    behaviour = load_behaviour(BEHAVIOURS / "obstacle_avoidance.yaml")
    with pytest.raises(bprog.BprogError, match=r"P\(Px0 \| Dir Prox\) must be learned"):
        BehaviourPolicy(behaviour, behaviour.load_map(), np.random.default_rng(0))


def test_rules_must_set_exactly_the_goal_variables(tmp_path, learned_koala):
    import numpy as np

    spec = (BEHAVIOURS / "obstacle_avoidance.yaml").read_text().replace(
        "set: {Dir_next: 6, Prox_next: 0}", "set: {Dir_next: 6}")
    path = BEHAVIOURS.parent / "behaviours" / "obstacle_avoidance.yaml"
    (tmp_path / "b.yaml").write_text(spec.replace("../proximity_map.yaml", str(path.parent.parent / "proximity_map.yaml")))
    behaviour = load_behaviour(tmp_path / "b.yaml")
    with pytest.raises(BehaviourError, match=r"'set' must give exactly Dir_next, Prox_next \(a value, or free\), not all free; got Dir_next"):
        BehaviourPolicy(behaviour, learned_koala["plain"], np.random.default_rng(0))


def test_a_free_goal_variable_is_summed_out(tmp_path, learned_koala):
    import numpy as np

    spec = (BEHAVIOURS / "obstacle_avoidance.yaml").read_text().replace(
        "set: {Dir_next: 6, Prox_next: 0}", "set: {Dir_next: 6, Prox_next: free}").replace(
        "../proximity_map.yaml", str(BEHAVIOURS.parent / "proximity_map.yaml"))
    (tmp_path / "b.yaml").write_text(spec)
    behaviour = load_behaviour(tmp_path / "b.yaml")
    assert behaviour.goal({"Dir": 3, "Prox": 1}) == {"Dir_next": 6}
    policy = BehaviourPolicy(behaviour, learned_koala["plain"], np.random.default_rng(0))
    program = learned_koala["plain"]
    readings = {f"Px{i}": 100 for i in range(16)}
    location = dict(zip(("Dir", "Prox"), program.question(["Dir", "Prox"], list(readings))(**readings).best()))
    expected = program.ask(f"P(Rot | Dir={location['Dir']} Prox={location['Prox']} Dir_next=6)")
    got = policy._question_for(("Dir_next",))(**location, Dir_next=6)
    np.testing.assert_allclose(got.probs, expected.probs, atol=1e-12)


def test_localise_lists_its_choices(tmp_path):
    path = tmp_path / "b.yaml"
    path.write_text("behaviour: b\nmap: ../proximity_map.yaml\nquestion: behaviour\nlocalise: smooth\n"
                    "goal:\n  - set: {Dir_next: 0}\n")
    with pytest.raises(BehaviourError, match="localise must be one of: draw, best, filter") as info:
        load_behaviour(path)
    assert info.value.line == 4


def test_a_filtered_policy_is_the_bayes_filter_fed_the_readings_and_the_actions_taken(learned_koala):
    """localise: filter: step 0 updates the map's prior with the readings (= P(L | P)); each later step predicts with
    the Rot taken before it, then updates; the location is the belief's best value."""
    from dataclasses import replace

    from koala.experiment.trials import turn_to_goal

    turn = replace(load_behaviour(learned_koala["config"].behaviours / "turn_to_goal.yaml"), localise="filter")
    program = learned_koala["plain"]
    policy = BehaviourPolicy(turn, program, np.random.default_rng(3), {"goal": 2})
    oracle = bprog.BayesFilter(program)
    rng = np.random.default_rng(11)
    perceptions = [{f"Px{i}": int(v) for i, v in enumerate(rng.integers(0, 400, 16))} for _ in range(6)]
    located = program.question(["Dir", "Prox"], [f"Px{i}" for i in range(16)])
    for step, perceived in enumerate(perceptions):
        decision = policy.decide(perceived)
        belief = oracle.update(**perceived)
        if step == 0:
            assert np.allclose(belief.probs, located(**perceived).probs, atol=1e-12)
        assert (decision.location["Dir"], decision.location["Prox"]) == belief.best()
        oracle.predict(Rot=decision.action)
    outcomes = turn_to_goal(program, turn, goals=3, period=20, rng=np.random.default_rng(5), filter_map=program)
    assert len(outcomes) == 3  # the trials run with it, through the control loop


def test_a_filter_needs_the_map_roles(learned_koala, tmp_path):
    from dataclasses import replace

    turn = replace(load_behaviour(learned_koala["config"].behaviours / "turn_to_goal.yaml"), localise="filter")
    sprinkler = bprog.load("specs/examples/sprinkler.yaml")
    with pytest.raises(BehaviourError, match="localise: filter needs a map: program 'sprinkler' has no map roles"):
        BehaviourPolicy(turn, learned_koala["plain"], np.random.default_rng(0), {"goal": 0}, filter_map=sprinkler)
