"""Abstraction on hand-made maps: localisation is Bayesian model recognition, checked by hand and by brute force.

obstacle and wall (specs/examples/maps) see the same two sensors. Their joints, by hand:
obstacle: P(IrL IrR) = .5 P(IrL | near) P(IrR | near) + .5 P(IrL | far) P(IrR | far) with
P(high | near) = .8 (IrL), .7 (IrR) and P(high | far) = .1, .4;
wall: .5 P(IrL | left) P(IrR | left) + .5 P(IrL | right) P(IrR | right) with
P(high | left) = .9 (IrL), .2 (IrR) and P(high | right) = .2, .9.
light sees Lum only: P(Lum = bright) = .2 * .7 + .3 * .2 + .5 * .05 = .225.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import bprog
from bprog.maps import BayesianMap, MapError, abstract
from bprog.engine.oracle import enumerate_answer, joint_probability

from conftest import SPECS

MAPS = SPECS / "examples" / "maps"
OBSTACLE_HH = 0.5 * 0.8 * 0.7 + 0.5 * 0.1 * 0.4  # .30
WALL_HH = 0.5 * 0.9 * 0.2 + 0.5 * 0.2 * 0.9  # .18
OBSTACLE_HL = 0.5 * 0.8 * 0.3 + 0.5 * 0.1 * 0.6  # .15
WALL_HL = 0.5 * 0.9 * 0.8 + 0.5 * 0.2 * 0.1  # .37
TRANSITIONS = {"Place": ["obstacle", "obstacle", "obstacle", "wall"], "Behaviour": ["flee", "flee", "follow", "flee"],
               "Place_next": ["wall", "wall", "obstacle", "obstacle"]}


@pytest.fixture(scope="module")
def maps():
    return {name: bprog.load(MAPS / f"{name}.yaml") for name in ("obstacle", "wall", "light")}


@pytest.fixture(scope="module")
def places(maps):
    return abstract([maps["obstacle"], maps["wall"]], transitions=TRANSITIONS)


def test_localisation_picks_the_map_whose_joint_explains_the_data(places):
    where = BayesianMap.of(places).localisation()
    assert where(IrL="high", IrR="high")["obstacle"] == pytest.approx(OBSTACLE_HH / (OBSTACLE_HH + WALL_HH))
    assert where(IrL="high", IrR="low")["wall"] == pytest.approx(WALL_HL / (OBSTACLE_HL + WALL_HL))
    assert where(IrL="high", IrR="low").best() == "wall"


def test_localisation_agrees_with_brute_force_over_the_sub_maps(maps, places):
    def joint(program, **values):  # P_i(values) by enumerating the sub-map's joint
        names = list(program.variables)
        total = 0.0
        for combo in itertools.product(*(range(program.variables[n].card) for n in names)):
            a = dict(zip(names, combo))
            if all(program.variables[k].values[a[k]] == v for k, v in values.items()):
                total += joint_probability(program, a)
        return total

    for irl, irr in itertools.product(["low", "high"], repeat=2):
        o, w = joint(maps["obstacle"], IrL=irl, IrR=irr), joint(maps["wall"], IrL=irl, IrR=irr)
        answer = places.ask(f"P(Place | IrL={irl} IrR={irr})")
        assert np.allclose(answer.probs, [o / (o + w), w / (o + w)], atol=1e-12)
        assert np.allclose(answer.probs, enumerate_answer(places, ["Place"], {"IrL": irl, "IrR": irr}), atol=1e-12)


def test_maps_seeing_different_variables_are_uniform_over_the_others(maps):
    three = abstract([maps["obstacle"], maps["wall"], maps["light"]], ["flee", "follow", "seek"])
    assert [t.scope.text() for t in three.terms[2:4]] == ["P(IrL IrR | Place)", "P(Lum | Place)"]
    # P(p | obstacle) = .30 * 1/3 (Lum uniform), P(p | wall) = .18 * 1/3, P(p | light) = .225 * 1/4 (IrL IrR uniform)
    weights = np.array([OBSTACLE_HH / 3, WALL_HH / 3, 0.225 / 4])
    answer = three.ask("P(Place | IrL=high IrR=high Lum=bright)")
    assert np.allclose(answer.probs, weights / weights.sum(), atol=1e-12)
    # with only the light observed, every map but light predicts a uniform Lum
    weights = np.array([1 / 3, 1 / 3, 0.225])
    assert np.allclose(three.ask("P(Place | Lum=bright)").probs, weights / weights.sum(), atol=1e-12)


def test_the_prediction_term_is_learned_by_counting(places):
    # from obstacle, flee ended twice in wall: Laplace (2 + 1) / (2 + 2); follow once in obstacle: 1 / 3 wall
    assert places.ask("P(Place_next | Place=obstacle Behaviour=flee)")["wall"] == pytest.approx(3 / 4)
    assert places.ask("P(Place_next | Place=obstacle Behaviour=follow)")["wall"] == pytest.approx(1 / 3)
    # the abstract behaviour, by inference: to get from obstacle to wall, flee (3/4) rather than follow (1/3)
    answer = BayesianMap.of(places).behave({"Place_next": "wall"}, Place="obstacle")
    assert answer["flee"] == pytest.approx((3 / 4) / (3 / 4 + 1 / 3))


def test_abstract_behaviours_name_the_sub_map_they_run(maps, places):
    m = BayesianMap.of(places)
    assert [b.name for b in m.roles.behaviours] == ["flee", "follow"]  # the sub-maps' named behaviours
    flee = m.sub_behaviour("flee")
    assert (flee.map, dict(flee.goal)) == ("obstacle", {"Obs_next": "far"})
    run = BayesianMap.of(maps[flee.map]).behave(dict(flee.goal), Obs="near")
    assert run["right"] == pytest.approx(0.6 / (0.6 + 0.3))
    with pytest.raises(MapError, match="runs sub-map 'obstacle'"):
        m.behave("flee", Place="obstacle")


def test_the_prediction_term_waits_for_data(maps):
    bare = abstract([maps["obstacle"], maps["wall"]])
    assert bare.ask("P(Place | IrL=low IrR=low)").best() in ("obstacle", "wall")
    with pytest.raises(bprog.NotLearnedError):
        bare.ask("P(Behaviour | Place=wall Place_next=obstacle)")
    learned = bprog.learn(bare, TRANSITIONS)
    assert learned.ask("P(Place_next | Place=wall Behaviour=flee)")["obstacle"] == pytest.approx(2 / 3)


def test_saved_and_loaded_it_gives_identical_answers(places, tmp_path):
    places.save(tmp_path / "places.yaml")
    again = bprog.load(tmp_path / "places.yaml", allow_paths=[MAPS])  # it names the maps' files by their absolute paths
    assert BayesianMap.of(again).roles == BayesianMap.of(places).roles
    for text in ("P(Place | IrL=high IrR=low)", "P(Behaviour | Place=obstacle Place_next=wall)"):
        assert np.array_equal(again.ask(text).probs, places.ask(text).probs)


def test_the_compose_spec_learns_from_its_transitions_file(places):
    composed = bprog.load(MAPS / "places.yaml")
    assert composed.variables["Place"].values == ("obstacle", "wall")
    assert np.allclose(composed.ask("P(Place | IrL=high IrR=high)").probs, places.ask("P(Place | IrL=high IrR=high)").probs)
    # transitions.csv: from obstacle, flee ended in wall 2 times out of 3: (2 + 1) / (3 + 2)
    assert composed.ask("P(Place_next | Place=obstacle Behaviour=flee)")["wall"] == pytest.approx(3 / 5)


def test_bad_abstractions_are_refused(maps):
    with pytest.raises(MapError, match="two maps are called 'obstacle'"):
        abstract([maps["obstacle"], maps["obstacle"]], ["a"])
    with pytest.raises(MapError, match="behaviour 'go': map 'corner' is not a place; places: obstacle, wall"):
        abstract([maps["obstacle"], maps["wall"]], {"go": {"map": "corner"}})
    with pytest.raises(MapError, match="'Side_next' is not a next variable of 'obstacle'"):
        abstract([maps["obstacle"], maps["wall"]], {"go": {"map": "obstacle", "goal": {"Side_next": "left"}}})
    with pytest.raises(MapError, match="IrL is already a variable of the sub-maps"):
        abstract([maps["obstacle"], maps["wall"]], ["a"], location="IrL")
    with pytest.raises(MapError, match="observe lists roles"):
        abstract([maps["obstacle"], maps["wall"]], ["a"], observe=["sensors"])


def test_observed_roles_can_include_the_sub_maps_locations(maps):
    seen = abstract([maps["obstacle"], maps["wall"]], ["flee", "follow"], observe=["perception", "location"])
    assert BayesianMap.of(seen).roles.perception == ("IrL", "IrR", "Obs", "Side")
    # obstacle: P(high, high, near) = .5 * .8 * .7, times 1/2 for Side; wall: P(high, high, left) = .5 * .9 * .2, 1/2 for Obs
    obstacle, wall = 0.5 * 0.8 * 0.7 / 2, 0.5 * 0.9 * 0.2 / 2
    answer = seen.ask("P(Place | IrL=high IrR=high Obs=near Side=left)")
    assert answer["obstacle"] == pytest.approx(obstacle / (obstacle + wall))


def test_too_large_a_joint_is_refused_with_a_hint(maps, write_spec):
    wide = (MAPS / "obstacle.yaml").read_text().replace("IrR: [low, high]", "IrR: {range: [0, 4999]}").replace(
        "P(IrR | Obs): {table: {near: [0.3, 0.7], far: [0.6, 0.4]}}", "P(IrR | Obs): uniform")
    wide = wide.replace("  IrL: [low, high]", "  IrL: {range: [0, 999]}").replace(
        "P(IrL | Obs): {table: {near: [0.2, 0.8], far: [0.9, 0.1]}}", "P(IrL | Obs): {gaussian: {mean: {near: 800, far: 100}, sd: 50}}")
    program = bprog.load(write_spec(wide, "wide.yaml"))
    # 1000 * 5000 values of (IrL, IrR) for one place
    with pytest.raises(MapError, match=r"the term P\(IrL IrR \| Place\) would hold 5e\+06 numbers \(at most 4194304\)"
                                       r".*observe fewer \(e.g. observe=\['location'\]\)"):
        abstract([program], ["flee"])
    assert abstract([program], ["flee"], observe=["location"]).ask("P(Place | Obs=near)")["obstacle"] == 1.0
