"""Superposition on hand-made maps: answers worked out by hand, by the oracle, and after save and load.

The maps (specs/examples/maps): obstacle has P(Obs) = .5 .5, P(IrL = high | Obs) = .8 (near), .1 (far),
P(IrR = high | Obs) = .7, .4 and P(Obs_next = far | Rot Obs) = .3 (left, near), .8 (left, far),
.6 (right, near), .9 (right, far). light has P(Light) = .2 .3 .5 over ahead, side, behind,
P(Lum = bright | Light) = .7, .2, .05 and P(Light_next = ahead | Rot, Light = side) = .5 (left), .2 (right).
"""

from __future__ import annotations

import numpy as np
import pytest

import bprog
from bprog.maps import BayesianMap, MapError, superpose
from bprog.engine.oracle import enumerate_answer

from conftest import SPECS

MAPS = SPECS / "examples" / "maps"
RENAME_LIGHT = """\
program: light2
variables:
  Obs: [ahead, behind]
  Rot: [left, right]
  Lum: [dark, bright]
  Obs_next: {like: Obs}
decomposition: [P(Obs), P(Rot), P(Lum | Obs), P(Obs_next | Rot Obs)]
forms:
  P(Obs): {table: [0.4, 0.6]}
  P(Rot): uniform
  P(Lum | Obs): {table: {ahead: [0.1, 0.9], behind: [0.7, 0.3]}}
  P(Obs_next | Rot Obs): {table: {left: {ahead: [0.8, 0.2], behind: [0.5, 0.5]}, right: [[0.3, 0.7], [0.1, 0.9]]}}
map: {perception: [Lum], location: [Obs], next: [Obs_next], action: [Rot]}
"""


@pytest.fixture(scope="module")
def obstacle():
    return bprog.load(MAPS / "obstacle.yaml")


@pytest.fixture(scope="module")
def light():
    return bprog.load(MAPS / "light.yaml")


@pytest.fixture(scope="module")
def both(obstacle, light):
    return superpose(obstacle, light)


def test_localisation_is_the_product_of_the_sub_maps_localisations(both):
    near = 0.5 * 0.8 * 0.7 / (0.5 * 0.8 * 0.7 + 0.5 * 0.1 * 0.4)  # P(Obs = near | IrL = IrR = high) = .28 / .30
    ahead = 0.2 * 0.7 / (0.2 * 0.7 + 0.3 * 0.2 + 0.5 * 0.05)  # P(Light = ahead | Lum = bright) = .14 / .225
    answer = both.ask("P(Obs Light | IrL=high IrR=high Lum=bright)")
    assert answer["near", "ahead"] == pytest.approx(near * ahead, abs=1e-12)
    assert answer["far", "behind"] == pytest.approx((1 - near) * 0.5 * 0.05 / 0.225, abs=1e-12)
    obstacle_alone = bprog.load(MAPS / "obstacle.yaml").ask("P(Obs | IrL=high IrR=high)").probs
    light_alone = bprog.load(MAPS / "light.yaml").ask("P(Light | Lum=bright)").probs
    assert np.allclose(answer.probs, np.outer(obstacle_alone, light_alone), atol=1e-12)


def test_joint_goal_behaviour_is_the_product_of_the_prediction_terms(both):
    # P(Rot | Obs=near Light=side [Obs_next=far Light_next=ahead]) ∝ P(far | Rot near) P(ahead | Rot side)
    left, right = 0.3 * 0.5, 0.6 * 0.2
    answer = BayesianMap.of(both).behave({"Obs_next": "far", "Light_next": "ahead"}, Obs="near", Light="side")
    assert answer["left"] == pytest.approx(left / (left + right), abs=1e-12)
    # the sub-maps alone disagree: obstacle prefers right (.6 > .3), light prefers left (.5 > .2)
    assert BayesianMap.of(bprog.load(MAPS / "obstacle.yaml")).behave("flee", Obs="near").best() == "right"
    # a goal on one next variable only is that sub-map's behaviour
    only_light = BayesianMap.of(both).behave({"Light_next": "ahead"}, Obs="near", Light="side")
    assert only_light["left"] == pytest.approx(0.5 / (0.5 + 0.2), abs=1e-12)


def test_answers_agree_with_brute_force(both):
    cases = [("Obs", "Light"), {"IrL": "high", "Lum": "dim"}], [("Rot",), {"Obs": "far", "Light_next": "behind"}], \
        [("Obs_next", "Light"), {"Rot": "left", "IrR": "low"}]
    for search, evidence in cases:
        text = f"P({' '.join(search)} | {' '.join(f'{k}={v}' for k, v in evidence.items())})"
        assert np.allclose(both.ask(text).probs, enumerate_answer(both, search, evidence), atol=1e-12)


def test_the_superposition_is_a_map_with_the_joined_roles(both):
    m = BayesianMap.of(both)
    assert m.roles.perception == ("IrL", "IrR", "Lum")
    assert m.roles.location == ("Obs", "Light")
    assert m.roles.next == ("Obs_next", "Light_next")
    assert m.roles.action == ("Rot",)
    assert [t.scope.text() for t in both.terms] == [
        "P(Obs)", "P(Light)", "P(Rot)", "P(IrL | Obs)", "P(IrR | Obs)", "P(Lum | Light)",
        "P(Obs_next | Rot Obs)", "P(Light_next | Rot Light)"]  # one sensor term per independent sensor
    assert [t.kind for t in both.terms] == ["question"] * 2 + ["uniform"] + ["question"] * 5
    assert m.behaviour().text == "P(Rot | Obs Light Obs_next Light_next)"
    assert both.questions["behaviour"] == "P(Rot | Obs Light Obs_next Light_next)"  # named, askable by name


def test_saved_and_loaded_it_gives_identical_answers(both, tmp_path):
    both.save(tmp_path / "both.yaml")
    again = bprog.load(tmp_path / "both.yaml", allow_paths=[MAPS])  # it names the maps' files by their absolute paths
    assert BayesianMap.of(again).roles == BayesianMap.of(both).roles
    for text in ("P(Obs Light | IrL=high Lum=bright)", "P(Rot | Obs=near Light=behind Obs_next=far Light_next=side)"):
        assert np.array_equal(again.ask(text).probs, both.ask(text).probs)


def test_a_map_learned_in_memory_is_saved_with_its_numbers(obstacle, light, tmp_path):
    records = {"Light": ["ahead", "ahead", "side"], "Rot": ["left", "left", "right"],
               "Lum": ["dark", "dim", "dim"], "Light_next": ["side", "side", "behind"]}
    learned = bprog.learn(light, records, terms=["Light_next"])
    both = superpose(obstacle, learned)
    text = (tmp_path / "saved.yaml")
    both.save(text)
    assert "light.yaml" not in text.read_text()  # the file is not what the learned program is
    again = bprog.load(text, allow_paths=[MAPS])  # it names obstacle.yaml by its absolute path
    # P(Light_next | Rot = left, Light = ahead) with Laplace's rule: (0 + 1, 2 + 1, 0 + 1) / (2 + 3)
    answer = again.ask("P(Light_next | Rot=left Light=ahead)")
    assert np.allclose(answer.probs, [1 / 5, 3 / 5, 1 / 5], atol=1e-12)
    goal = "P(Rot | Obs=near Light=ahead Obs_next=far Light_next=side)"
    assert np.allclose(again.ask(goal).probs, both.ask(goal).probs, atol=1e-12)


def test_the_compose_spec_loads_as_the_same_program(both):
    composed = bprog.load(MAPS / "both.yaml")
    assert composed.name == "both"
    assert list(composed.variables) == list(both.variables)
    goal = "P(Rot | Obs=far Light=side Obs_next=far Light_next=ahead)"
    assert np.array_equal(composed.ask(goal).probs, both.ask(goal).probs)
    m = BayesianMap.of(composed)
    left, right = 0.8 * 0.5, 0.9 * 0.2
    assert m.behave("flee_to_light", Obs="far", Light="side")["left"] == pytest.approx(left / (left + right))


def test_shared_names_need_a_renaming(obstacle, write_spec):
    clash = bprog.load(write_spec(RENAME_LIGHT, "light2.yaml"))
    with pytest.raises(MapError, match="'obstacle' and 'light2' both have a variable Obs; rename one"):
        superpose(obstacle, clash)
    both = superpose(obstacle, clash, rename=[{}, {"Obs": "L", "Obs_next": "L_next"}])
    assert BayesianMap.of(both).roles.location == ("Obs", "L")
    # P(L = ahead | Lum = bright) = .4 * .9 / (.4 * .9 + .6 * .3) = .36 / .54
    assert both.ask("P(L | Lum=bright)")["ahead"] == pytest.approx(0.36 / 0.54)
    path = write_spec("compose:\n  superposition:\n    - obstacle.yaml\n"
                      "    - {spec: light2.yaml, rename: {Obs: L, Obs_next: L_next}}\n", "c.yaml")
    (path.parent / "obstacle.yaml").write_text((MAPS / "obstacle.yaml").read_text())
    assert bprog.load(path).ask("P(L | Lum=bright)")["ahead"] == pytest.approx(0.36 / 0.54)


def test_the_maps_must_share_the_action(obstacle, write_spec):
    other = RENAME_LIGHT.replace("Rot: [left, right]", "Rot: [left, straight, right]").replace(
        "right: [[0.3, 0.7], [0.1, 0.9]]", "straight: [[0.3, 0.7], [0.1, 0.9]], right: [[0.3, 0.7], [0.1, 0.9]]")
    other = bprog.load(write_spec(other, "o.yaml"))
    with pytest.raises(MapError, match=r"the action Rot must have the same values in every map; 'obstacle': "
                                       r"left, right, 'light2': left, straight, right"):
        superpose(obstacle, other, rename=[{}, {"Obs": "L", "Obs_next": "L_next"}])
    with pytest.raises(MapError, match="must share their action; 'obstacle' has Rot and 'light2' has Turn"):
        superpose(obstacle, other, rename=[{}, {"Obs": "L", "Obs_next": "L_next", "Rot": "Turn"}])
    with pytest.raises(MapError, match="at least two maps"):
        superpose(obstacle)


def test_joint_prediction_is_learned_from_records_of_the_superposed_map(obstacle, light):
    both = superpose(obstacle, light, joint_prediction=True)
    assert both.terms[-1].scope.text() == "P(Obs_next Light_next | Rot Obs Light)"
    with pytest.raises(bprog.NotLearnedError):
        both.ask("P(Rot | Obs=near Light=side Obs_next=far Light_next=ahead)")
    # A time series: from (near, side) turning left, the robot ended twice in (far, ahead), once in (near, ahead).
    series = {"Obs": ["near", "far", "near", "far", "near", "near"],
              "Light": ["side", "ahead", "side", "ahead", "side", "ahead"],
              "Rot": ["left", "right", "left", "right", "left", "right"]}
    records = bprog.lagged(series, state=["Obs", "Light"], action=["Rot"])
    learned = bprog.learn(both, records)
    # Laplace over the 6 (Obs_next, Light_next) values: (far, ahead) (2 + 1) / (3 + 6), (near, ahead) (1 + 1) / 9
    p = learned.ask("P(Obs_next Light_next | Rot=left Obs=near Light=side)")
    assert p["far", "ahead"] == pytest.approx(3 / 9)
    assert p["near", "ahead"] == pytest.approx(2 / 9)
    # the behaviour now uses the joint term: P(Rot | near side [far ahead]) ∝ P(far ahead | Rot near side);
    # turning right was never seen from (near, side): 1 / 6
    left, right = 3 / 9, 1 / 6
    answer = learned.ask("P(Rot | Obs=near Light=side Obs_next=far Light_next=ahead)")
    assert answer["left"] == pytest.approx(left / (left + right))


def test_a_compose_spec_learns_its_joint_prediction_from_a_time_series(tmp_path):
    for name in ("obstacle", "light"):
        (tmp_path / f"{name}.yaml").write_text((MAPS / f"{name}.yaml").read_text())
    (tmp_path / "run.csv").write_text("Obs,Light,Rot\nnear,side,left\nfar,ahead,right\nnear,side,left\nfar,ahead,left\n")
    (tmp_path / "joint.yaml").write_text(
        "compose:\n  superposition: [obstacle.yaml, light.yaml]\n"
        "  joint_prediction: {form: table, data: run.csv, lagged: {state: [Obs, Light], action: [Rot]}}\n")
    joint = bprog.load(tmp_path / "joint.yaml")
    # records: (near side left) -> (far ahead) twice, (far ahead right) -> (near side) once; Laplace over 6 values
    p = joint.ask("P(Obs_next Light_next | Rot=left Obs=near Light=side)")
    assert p["far", "ahead"] == pytest.approx((2 + 1) / (2 + 6))
    assert joint.ask("P(Obs_next Light_next | Rot=right Obs=far Light=ahead)")["near", "side"] == pytest.approx(2 / 7)
