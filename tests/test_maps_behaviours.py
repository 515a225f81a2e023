"""Named behaviours: asked by name (bprog ask, the REPL), and inherited by a superposition from its sub-maps.

The maps are specs/examples/maps: obstacle (flee: Obs_next = far), light (seek: Light_next = ahead) and
both, their superposition, which declares flee_to_light (Obs_next = far, Light_next = ahead). A behaviour
asked by name is P(Rot | location, [next = goal]): checked here against brute-force enumeration.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

import bprog
from bprog.cli import main
from bprog.engine.oracle import enumerate_answer
from bprog.maps import BayesianMap, MapError, behaviour_questions, named_question, superpose
from bprog.repl import Options, Session, Streams, default_table, run_lines

from conftest import SPECS

MAPS = SPECS / "examples" / "maps"


@pytest.fixture(scope="module")
def both():
    return bprog.load(MAPS / "both.yaml")


def probs(line: str) -> list[float]:
    """The probabilities of a JSON answer, in its rows' order (Rot: left, right)."""
    return [row["p"] for row in json.loads(line)["rows"]]


def oracle_rot(program, **evidence) -> np.ndarray:
    return enumerate_answer(program, ["Rot"], evidence)


def test_a_superposition_keeps_its_sub_maps_behaviours_and_its_own(both):
    goals = {b.name: dict(b.goal) for b in BayesianMap.of(both).roles.behaviours}
    assert goals == {"flee": {"Obs_next": "far"}, "seek": {"Light_next": "ahead"},
                     "flee_to_light": {"Obs_next": "far", "Light_next": "ahead"}}
    # an inherited goal on one sub-map's next variable asks what that sub-map alone asks
    obstacle = bprog.load(MAPS / "obstacle.yaml")
    alone = BayesianMap.of(obstacle).behave("flee", Obs="near").probs
    inherited = BayesianMap.of(both).behave("flee", Obs="near", Light="side").probs
    assert inherited == pytest.approx(alone) and alone == pytest.approx([0.3 / 0.9, 0.6 / 0.9])


def test_inherited_goals_are_renamed_and_same_names_are_told_apart():
    obstacle, light = bprog.load(MAPS / "obstacle.yaml"), bprog.load(MAPS / "light.yaml")
    renamed = superpose(obstacle, light, rename={"light": {"Light": "L", "Light_next": "L_next"}})
    assert {b.name: dict(b.goal) for b in BayesianMap.of(renamed).roles.behaviours} == \
        {"flee": {"Obs_next": "far"}, "seek": {"L_next": "ahead"}}
    twin = bprog.read_spec((MAPS / "light.yaml").read_text().replace("seek:", "flee:").replace("program: light",
                                                                                                 "program: lamp"))
    clash = superpose(obstacle, twin, behaviours={"go": {"goal": {"Light_next": "side"}}})
    assert [b.name for b in BayesianMap.of(clash).roles.behaviours] == ["obstacle_flee", "lamp_flee", "go"]
    declared = superpose(obstacle, light, behaviours={"seek": {"goal": {"Light_next": "behind"}}})
    assert [(b.name, dict(b.goal)) for b in BayesianMap.of(declared).roles.behaviours] == \
        [("flee", {"Obs_next": "far"}), ("seek", {"Light_next": "behind"})]  # the declared one wins


def test_an_abstraction_of_a_superposition_gets_the_inherited_behaviours_as_actions(both):
    wall = bprog.load(MAPS / "wall.yaml")
    places = bprog.abstract([both, wall], places=["open", "wall"], observe=["location"])
    assert [b.name for b in BayesianMap.of(places).roles.behaviours] == ["flee", "seek", "flee_to_light", "follow"]


def test_a_behaviour_is_asked_by_name_and_answers_as_the_enumeration(both):
    assert behaviour_questions(both)["flee_to_light"] == "P(Rot | Obs Light Obs_next=far Light_next=ahead)"
    for obs in ("near", "far"):
        for light in ("ahead", "side", "behind"):
            named = both.ask(named_question(both, "flee_to_light"), Obs=obs, Light=light)
            want = oracle_rot(both, Obs=obs, Light=light, Obs_next="far", Light_next="ahead")
            assert named.probs == pytest.approx(want, abs=1e-12)
    # by hand: P(left) ∝ P(far | left near) P(ahead | left side) = 0.3 · 0.5, P(right) ∝ 0.6 · 0.2
    assert both.ask(named_question(both, "flee_to_light"), Obs="near", Light="side")["left"] == \
        pytest.approx(0.15 / 0.27)


def test_bprog_ask_answers_a_composed_maps_behaviour_by_name(capsys):
    spec = str(MAPS / "both.yaml")
    assert main(["ask", spec, "flee_to_light", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    both = bprog.load(spec)
    assert got == both.ask("P(Rot | Obs Light Obs_next=far Light_next=ahead)").to_json()
    assert main(["ask", spec, "seek", "--explain"]) == 0
    assert capsys.readouterr().out.startswith("P(Rot | Obs Light Light_next)")


def test_an_abstract_behaviour_asked_by_name_says_what_to_ask_instead(capsys):
    assert main(["ask", str(MAPS / "places.yaml"), "flee"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "runs the sub-map 'obstacle'" in err and "P(Place_next | Behaviour=flee Place)" in err
    with pytest.raises(MapError, match="value of the action Behaviour"):
        named_question(bprog.load(MAPS / "places.yaml"), "flee")


def test_a_spec_question_of_the_same_name_wins_over_a_behaviour():
    obstacle = bprog.load(MAPS / "obstacle.yaml")
    mine = obstacle.replace_terms({}, questions={**obstacle.questions, "flee": "P(Obs | IrL=high)"})
    assert named_question(mine, "flee") == "P(Obs | IrL=high)"
    assert "flee" not in behaviour_questions(mine)


def test_the_repl_asks_behaviours_by_name_with_the_location_from_the_evidence(both):
    def run(script: list[str], as_json: bool) -> list[str]:
        out, err = io.StringIO(), io.StringIO()
        session = Session(options=Options(json=as_json))
        session.add("both", both)
        assert run_lines(session, default_table(), [line + "\n" for line in script], Streams(out, err)) == 0, \
            err.getvalue()
        return out.getvalue().splitlines()

    listed = run(["questions"], as_json=False)
    assert listed[-3:] == ["flee            P(Rot | Obs Light Obs_next=far)",
                           "seek            P(Rot | Obs Light Light_next=ahead)",
                           "flee_to_light   P(Rot | Obs Light Obs_next=far Light_next=ahead)"]
    shown, answer, best, flee = run(["given Obs=near Light=side", "flee_to_light", "best seek", "ask flee"], True)
    assert shown == "evidence: Obs=near Light=side"
    assert probs(answer) == pytest.approx(list(oracle_rot(both, Obs="near", Light="side",
                                                                        Obs_next="far", Light_next="ahead")))
    seek = oracle_rot(both, Obs="near", Light="side", Light_next="ahead")
    assert json.loads(best)["best"] == {"Rot": "left", "p": pytest.approx(seek.max())}
    assert probs(flee) == pytest.approx(list(oracle_rot(both, Obs="near", Obs_next="far",
                                                                      Light="side")))
