"""The control step's fast path gives the decisions the plain question calls give, draw for draw.

``BehaviourPolicy.decide`` localises with ``Question.draw_at`` / ``best_at`` on the indices ``Question.index_array``
reads in one vectorised step, and keeps each (location, parameters)'s goal and action evidence. The reference below
is the step as it was written before: ``q(**perception)``, ``Distribution.draw`` / ``best``, ``Behaviour.goal`` and
``q(**location, **goal)`` every time. On readings recorded by the exploration, with the same seed, both must
give the same locations, goals and actions and leave the generator in the same state; bad perceptions must be
refused with the same message.
"""

from __future__ import annotations

from dataclasses import FrozenInstanceError, replace

import numpy as np
import pytest

import bprog
from conftest import SPECS
from koala.behaviours.policy import BehaviourPolicy, Decision
from koala.behaviours.spec import load_behaviour

BEHAVIOURS = SPECS / "koala" / "behaviours"
STEPS = 150


def recorded(learned_koala, steps: int = STEPS) -> list[dict[str, int]]:
    """``steps`` readings spread over the whole exploration (obstacles on every side, at every distance)."""
    log = learned_koala["log"]
    rows = np.linspace(0, len(log["px0"]) - 1, steps).astype(int)
    return [{f"Px{i}": int(log[f"px{i}"][k]) for i in range(16)} for k in rows]


def reference_decisions(behaviour, program: bprog.Program, perceptions, rng, params=None, schedule=None):
    """The decisions of the step as written before the fast path (plain question calls, a Distribution each)."""
    loc_text, beh_text = program.parse(behaviour.localisation), program.parse(behaviour.question)
    where = program.question(loc_text.search, loc_text.known_names)
    location_vars = loc_text.search
    belief = bprog.BayesFilter(program) if behaviour.localise == "filter" else None
    params = dict(params or {})
    done, out = None, []
    for step, perception in enumerate(perceptions):
        if schedule:
            params["goal"] = schedule(step)
        if belief is None:
            answer = where(**perception)
            loc = answer.draw(rng) if behaviour.localise == "draw" else answer.best()
        else:
            if done is not None:
                belief.predict(**done)
            loc = belief.update(**perception).best()
        location = dict(zip(location_vars, loc if isinstance(loc, tuple) else (loc,)))
        goal = behaviour.goal(location, params)
        goal_vars = tuple(goal)
        all_goal_vars = tuple(n for n in beh_text.known_names if n not in location_vars)
        known = beh_text.known_names if goal_vars == all_goal_vars else location_vars + goal_vars
        answer = program.question(beh_text.search, known)(**location, **goal)
        action = answer.draw(rng) if behaviour.choose == "draw" else answer.best()
        done = {behaviour.action: action}
        out.append(Decision(location, goal, action))
    return out


def fast_decisions(behaviour, program, perceptions, rng, params=None, schedule=None):
    policy = BehaviourPolicy(behaviour, program, rng, params)
    out = []
    for step, perception in enumerate(perceptions):
        if schedule:
            policy.params["goal"] = schedule(step)  # as koala.experiment.trials.GoalSchedule changes it
        out.append(policy.decide(perception))
    return out


CASES = {
    "obstacle_avoidance": ("obstacle_avoidance", {}, None, None),
    "obstacle_avoidance, best location and action": ("obstacle_avoidance", {"localise": "best", "choose": "best"},
                                                     None, None),
    "turn_to_goal, the goal changing": ("turn_to_goal", {}, {"goal": 0}, lambda step: (step // 20) % 12 - 5),
    "turn_to_goal, filtered": ("turn_to_goal", {"localise": "filter"}, {"goal": 3}, None),
    "wall_following_right": ("wall_following_right", {}, None, None),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_fast_step_decides_as_the_plain_questions_on_recorded_readings(case, learned_koala):
    name, changes, params, schedule = CASES[case]
    behaviour = replace(load_behaviour(BEHAVIOURS / f"{name}.yaml"), **changes)
    program, perceptions = learned_koala["plain"], recorded(learned_koala)
    fast_rng, plain_rng = np.random.default_rng(12), np.random.default_rng(12)
    fast = fast_decisions(behaviour, program, perceptions, fast_rng, params, schedule)
    plain = reference_decisions(behaviour, program, perceptions, plain_rng, params, schedule)
    assert fast == plain
    assert fast_rng.bit_generator.state == plain_rng.bit_generator.state
    assert len({tuple(d.location.values()) for d in fast}) > 3  # the readings move the robot around
    if behaviour.choose == "draw":
        assert len({d.action for d in fast}) > 1


def test_a_rule_that_leaves_a_goal_variable_free_decides_as_before(learned_koala, tmp_path):
    path = tmp_path / "half_goal.yaml"
    path.write_text(f"behaviour: half_goal\nmap: {SPECS / 'koala' / 'proximity_map.yaml'}\nquestion: behaviour\n"
                    "goal:\n  - when: {Dir: {range: [-5, 0]}}\n    set: {Dir_next: -5, Prox_next: free}\n"
                    "  - set: {Dir_next: 6, Prox_next: 0}\n")
    behaviour = load_behaviour(path)
    program, perceptions = learned_koala["plain"], recorded(learned_koala, 80)
    fast = fast_decisions(behaviour, program, perceptions, np.random.default_rng(4))
    plain = reference_decisions(behaviour, program, perceptions, np.random.default_rng(4))
    assert fast == plain
    assert {tuple(d.goal) for d in fast} == {("Dir_next",), ("Dir_next", "Prox_next")}


def test_a_decision_is_frozen_and_cannot_change_the_location_and_goal_the_policy_keeps(learned_koala):
    behaviour = load_behaviour(BEHAVIOURS / "obstacle_avoidance.yaml")
    program, perception = learned_koala["plain"], recorded(learned_koala, 1)[0]
    policy = BehaviourPolicy(behaviour, program, np.random.default_rng(2))
    decision = policy.decide(perception)
    with pytest.raises(FrozenInstanceError):
        decision.action = 0
    for kept, name in ((decision.location, "Dir"), (decision.goal, "Dir_next")):
        with pytest.raises(TypeError):
            kept[name] = 99
    assert policy.decide(perception).goal == behaviour.goal(dict(decision.location))


def test_values_that_are_not_plain_integers_are_read_as_the_question_reads_them(learned_koala):
    behaviour = load_behaviour(BEHAVIOURS / "obstacle_avoidance.yaml")
    program, perception = learned_koala["plain"], recorded(learned_koala, 1)[0]
    expected = reference_decisions(behaviour, program, [perception], np.random.default_rng(1))
    for other in ({**perception, "Px3": float(perception["Px3"])}, {k: np.int64(v) for k, v in perception.items()}):
        assert fast_decisions(behaviour, program, [other], np.random.default_rng(1)) == expected


@pytest.mark.parametrize("change", [{"Px3": 1024}, {"Px0": -1}, {"Px7": True}, {"Px2": 3.5}, {"Px5": "far"},
                                    {"Px9": 1 << 70}, {"Px4": None}])
def test_a_bad_perception_is_refused_as_the_question_refuses_it(change, learned_koala):
    behaviour = load_behaviour(BEHAVIOURS / "obstacle_avoidance.yaml")
    program = learned_koala["plain"]
    perception = {**recorded(learned_koala, 1)[0], **change}
    with pytest.raises(bprog.EvidenceError) as plain:
        reference_decisions(behaviour, program, [perception], np.random.default_rng(0))
    with pytest.raises(bprog.EvidenceError) as fast:
        BehaviourPolicy(behaviour, program, np.random.default_rng(0)).decide(perception)
    assert str(fast.value) == str(plain.value)
    assert next(iter(change)) in str(fast.value)


@pytest.mark.parametrize("perception", [{f"Px{i}": 10 for i in range(15)},
                                        {**{f"Px{i}": 10 for i in range(16)}, "Px16": 10}])
def test_missing_or_extra_perception_is_refused_as_the_question_refuses_it(perception, learned_koala):
    behaviour = load_behaviour(BEHAVIOURS / "obstacle_avoidance.yaml")
    program = learned_koala["plain"]
    with pytest.raises(bprog.EvidenceError) as plain:
        reference_decisions(behaviour, program, [perception], np.random.default_rng(0))
    with pytest.raises(bprog.EvidenceError) as fast:
        BehaviourPolicy(behaviour, program, np.random.default_rng(0)).decide(perception)
    assert str(fast.value) == str(plain.value)


@pytest.mark.parametrize("dtype", [np.int64, np.uint16, np.float64])
def test_the_loop_step_reads_the_readings_as_before(dtype, learned_koala):
    """``policy(readings, t)``: the perception is each reading as an int, as it was built one by one before."""
    from koala.control import Readings
    from koala.motion import wheel_speeds

    behaviour = load_behaviour(BEHAVIOURS / "obstacle_avoidance.yaml")
    program, perceptions = learned_koala["plain"], recorded(learned_koala, 60)
    policy = BehaviourPolicy(behaviour, program, np.random.default_rng(9))
    plain = reference_decisions(behaviour, program, perceptions, np.random.default_rng(9))
    for perception, decision in zip(perceptions, plain):
        readings = Readings(0.0, np.array([perception[f"Px{i}"] for i in range(16)]).astype(dtype))
        action = policy(readings, 0.0)
        rot = decision.action
        assert (action.left, action.right) == wheel_speeds(rot, behaviour.translation)
        assert action.info == {"est_dir": decision.location["Dir"], "est_prox": decision.location["Prox"],
                               "goal_dir_next": decision.goal["Dir_next"],
                               "goal_prox_next": decision.goal["Prox_next"], "rot": rot, "trans": 20}
