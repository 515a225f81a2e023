"""Map roles: the ``map:`` section, its structural checks, BayesianMap, and compose specs' errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

import bprog
from bprog.maps import BayesianMap, MapError, d_separated, independent_groups

from conftest import ROOT, SPECS

MAPS = SPECS / "examples" / "maps"
BASE = """\
variables:
  Obs: [near, far]
  Rot: [left, right]
  Ir: [low, high]
  Obs_next: {like: Obs}
decomposition: [P(Obs), P(Rot), P(Ir | Obs), P(Obs_next | Rot Obs)]
forms:
  P(Obs): uniform
  P(Rot): uniform
  P(Ir | Obs): {table: {near: [0.2, 0.8], far: [0.9, 0.1]}}
  P(Obs_next | Rot Obs): {table: {left: {near: [0.7, 0.3], far: [0.2, 0.8]}, right: [[0.4, 0.6], [0.1, 0.9]]}}
map:
  perception: [Ir]
  location: [Obs]
  next: [Obs_next]
  action: [Rot]
"""


def test_a_valid_map_section_gives_the_three_questions():
    m = BayesianMap.of(bprog.read_spec(BASE, "m.yaml"))
    assert (m.localisation().text, m.prediction().text, m.behaviour().text) == (
        "P(Obs | Ir)", "P(Obs_next | Rot Obs)", "P(Rot | Obs Obs_next)")
    # P(Obs = near | Ir = high) = .8 / (.8 + .1); P(Rot = left | near, [far]) = .3 / (.3 + .6)
    assert m.locate(Ir="high")["near"] == pytest.approx(0.8 / 0.9)
    assert m.behave({"Obs_next": "far"}, Obs="near")["left"] == pytest.approx(0.3 / 0.9)


UNIFORM_PREDICTION = "{table: {left: {near: [0.7, 0.3], far: [0.2, 0.8]}, right: [[0.4, 0.6], [0.1, 0.9]]}}"


@pytest.mark.parametrize("old, new, line, message", [
    ("  action: [Rot]\n", "  action: [Rot]\n  goals: []\n", 17, "map: unknown key 'goals'; valid: perception"),
    ("  action: [Rot]\n", "", 12, "map: missing 'action'"),
    ("  perception: [Ir]", "  perception: [Irr]", 13, "map: perception: unknown variable 'Irr' (did you mean Ir?)"),
    ("  perception: [Ir]", "  perception: []", 13, "map: perception is empty"),
    ("  location: [Obs]", "  location: [Obs, Ir]", 14, "map: Ir is both perception and location"),
    ("  next: [Obs_next]", "  next: [Obs_next, Rot]", 16, "map: Rot is both next and action"),
    ("  action: [Rot]\n", "  action: [Rot]\n  behaviours: {flee: {goal: {Obs: far}}}\n", 17,
     "map: behaviours: flee: goal 'Obs' is not a next variable; next: Obs_next"),
    ("  action: [Rot]\n", "  action: [Rot]\n  behaviours: {flee: {goal: {Obs_next: gone}}}\n", 17,
     "map: behaviours: flee: 'gone' is not a value of Obs_next; valid: near, far"),
    ("P(Ir | Obs)", "P(Ir)", 13, "map: the localisation question P(Obs | Ir) cannot use the perception: Ir and Obs "
                                 "are d-separated"),
    ("P(Obs_next | Rot Obs)", "P(Obs_next)", 15, "map: the prediction question P(Obs_next | Rot Obs) cannot depend "
                                                 "on the action or the location"),
    ("P(Obs_next | Rot Obs)", "P(Obs_next | Obs)", 16, "map: the behaviour question P(Rot | Obs Obs_next) cannot "
                                                       "depend on the goal: Rot is d-separated from Obs_next given Obs"),
])
def test_map_section_errors_are_located(old, new, line, message):
    text = BASE.replace(old, new)
    if new == "P(Ir)":
        text = text.replace("{table: {near: [0.2, 0.8], far: [0.9, 0.1]}}", "{table: [0.5, 0.5]}")
    if new in ("P(Obs_next)", "P(Obs_next | Obs)"):
        text = text.replace(UNIFORM_PREDICTION, "uniform")
    with pytest.raises(bprog.SpecError) as info:
        bprog.read_spec(text, "m.yaml")
    assert message in str(info.value)
    assert info.value.line == line, str(info.value)


def test_next_has_one_variable_per_location_variable():
    text = BASE.replace("  Ir: [low, high]\n", "  Ir: [low, high]\n  Ir2: [low, high]\n").replace(
        "P(Ir | Obs), ", "P(Ir | Obs), P(Ir2 | Obs), ").replace("  P(Ir | Obs):", "  P(Ir2 | Obs): uniform\n  P(Ir | Obs):")
    text = text.replace("  next: [Obs_next]", "  next: [Obs_next, Ir2]")
    with pytest.raises(bprog.SpecError, match="m.yaml:17: map: next has 2 variables but location has 1"):
        bprog.read_spec(text, "m.yaml")


def test_next_variables_have_the_location_domains():
    text = BASE.replace("  Obs_next: {like: Obs}", "  Obs_next: [close, away]").replace(
        UNIFORM_PREDICTION, "uniform")
    with pytest.raises(bprog.SpecError, match=r"m.yaml:\d+: map: next variable Obs_next \(close, away\) does not "
                                              r"have the values of location variable Obs \(near, far\)"):
        bprog.read_spec(text, "m.yaml")


def test_check_explains_a_map_that_cannot_answer_its_behaviour_question():
    done = subprocess.run([sys.executable, "-m", "bprog.cli", "check", "specs/examples/maps/deaf.yaml"],
                          cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.startswith("bprog: specs/examples/maps/deaf.yaml:18: map: the behaviour question "
                                  "P(Rot | Obs Obs_next) cannot depend on the goal: Rot is d-separated from Obs_next")
    assert len(done.stderr.splitlines()) == 1


def test_check_and_ask_work_on_compose_specs():
    run = lambda *args: subprocess.run([sys.executable, "-m", "bprog.cli", *args], cwd=MAPS,  # noqa: E731
                                       capture_output=True, text=True, timeout=60)
    checked = run("check", "both.yaml")
    assert checked.returncode == 0, checked.stderr
    assert "program 'both' is valid" in checked.stdout and "3 questions: localisation, prediction, behaviour" in checked.stdout
    asked = run("ask", "places.yaml", "P(Place | IrL=high IrR=high)", "--json")
    rows = {r["Place"]: r["p"] for r in __import__("json").loads(asked.stdout)["rows"]}
    assert rows["obstacle"] == pytest.approx(0.30 / (0.30 + 0.18))


def test_roles_can_be_declared_on_a_program_in_memory():
    plain = bprog.read_spec(BASE.split("map:")[0], "plain.yaml")
    with pytest.raises(MapError, match="program 'plain' has no map roles"):
        BayesianMap.of(plain)
    m = BayesianMap.with_roles(plain, ["Ir"], ["Obs"], ["Obs_next"], ["Rot"], {"stay": {"goal": {"Obs_next": "near"}}})
    assert m.program.extras["map"]["behaviours"] == {"stay": {"goal": {"Obs_next": "near"}}}
    assert m.behave("stay", Obs="far")["left"] == pytest.approx(0.2 / (0.2 + 0.1))
    with pytest.raises(MapError, match="plain: map: Obs is both location and next"):
        BayesianMap.with_roles(plain, ["Ir"], ["Obs"], ["Obs"], ["Rot"])


def test_d_separation_on_small_structures():
    prog = bprog.read_spec(BASE, "m.yaml")
    terms = prog.terms
    assert not d_separated(terms, ["Ir"], ["Obs_next"])  # through Obs
    assert d_separated(terms, ["Ir"], ["Obs_next"], ["Obs"])  # blocked by the location
    assert d_separated(terms, ["Rot"], ["Obs"])  # a collider at Obs_next, not observed
    assert not d_separated(terms, ["Rot"], ["Obs"], ["Obs_next"])  # explaining away
    assert not d_separated(terms, ["Rot"], ["Ir"], ["Obs_next"])
    assert independent_groups(terms, ["Ir", "Obs_next"], ["Obs"]) == [("Ir",), ("Obs_next",)]
    assert independent_groups(terms, ["Ir", "Obs_next"]) == [("Ir", "Obs_next")]


@pytest.mark.parametrize("text, message", [
    ("compose: {superposition: [obstacle.yaml, light.yaml]}\nvariables: {}\n",
     "c.yaml:2: a compose spec has the keys program, compose, questions"),
    ("compose: {superposition: [obstacle.yaml], abstraction: [light.yaml]}\n",
     "c.yaml:1: compose: give exactly one operator (superposition, abstraction), got superposition, abstraction"),
    ("compose:\n  superposition: [obstacle.yaml, light.yaml]\n  location: Place\n",
     "c.yaml:3: compose: unknown option 'location' for the superposition; valid: joint_prediction, behaviours"),
    ("compose:\n  superposition: [obstacle.yaml, plain.yaml]\n",
     "c.yaml:2: compose: plain.yaml: program 'plain' has no map roles"),
    ("compose:\n  superposition: [obstacle.yaml, wall.yaml]\n",
     "c.yaml:1: compose: superposition: 'obstacle' and 'wall' both have a variable IrL; rename one"),
    ("compose:\n  abstraction: [obstacle.yaml, wall.yaml]\n  location: [Place]\n",
     "c.yaml:3: compose: location is a variable name, got ['Place']"),
    ("compose:\n  abstraction: [obstacle.yaml, wall.yaml]\n  behaviours: {go: {map: nowhere}}\n",
     "c.yaml:1: compose: abstraction: behaviour 'go': map 'nowhere' is not a place; places: obstacle, wall"),
    ("compose:\n  superposition: [obstacle.yaml, light.yaml]\nquestions: {q: P(Nope)}\n",
     "c.yaml:3: questions: q: unknown variable 'Nope'"),
])
def test_compose_errors_are_located(tmp_path, text, message):
    for name in ("obstacle", "light", "wall"):
        (tmp_path / f"{name}.yaml").write_text((MAPS / f"{name}.yaml").read_text())
    (tmp_path / "plain.yaml").write_text(BASE.split("map:")[0])
    (tmp_path / "c.yaml").write_text(text)
    with pytest.raises(bprog.SpecError) as info:
        bprog.load(tmp_path / "c.yaml")
    assert str(info.value).startswith(str(tmp_path / message.split(":")[0]))
    assert message.split(":", 1)[1].lstrip() in str(info.value).split(".yaml:", 1)[1]
