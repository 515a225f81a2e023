"""The Koala hierarchy: light map, superposition of the proximity and light maps, the latent abstraction."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

import bprog
from koala.behaviours.spec import load_behaviour
from koala.experiment.config import SPECS
from koala.experiment.hierarchy import light as lt
from koala.experiment.hierarchy.superposed import superpose_maps

BEHAVIOURS = SPECS / "behaviours"


@pytest.fixture(scope="module")
def light_data(learned_koala):
    rng = np.random.default_rng(3)
    oa = load_behaviour(BEHAVIOURS / "obstacle_avoidance.yaml")
    return lt.gather_light_data(learned_koala["plain"], oa, 250, 6, rng)


@pytest.fixture(scope="module")
def light_map(light_data):
    """The light map from 2.5 simulated minutes. The prediction term here is learned from the *true* LightDir series:
    from so little data the localised series (what `koala reproduce` uses) is too noisy for a stable sign test."""
    sensed = lt.learn_light_sensors(bprog.load(SPECS / "light_map.yaml"), light_data)
    series = lt.light_series(light_data["light_dir"].astype(np.int64), light_data)
    return lt.learn_light_prediction(sensed, lt.light_records(series, 3))


def test_the_behaviour_specs_load():
    for name in ("phototaxis", "photophobia", "phototaxis_avoiding", "wall_following_light_left"):
        behaviour = load_behaviour(BEHAVIOURS / f"{name}.yaml")
        assert behaviour.name == name
    assert load_behaviour(BEHAVIOURS / "phototaxis.yaml").goal({"LightDir": 3}) == {"LightDir_next": 0}
    avoiding = load_behaviour(BEHAVIOURS / "phototaxis_avoiding.yaml")
    assert avoiding.goal({"Dir": 0, "Prox": 0, "LightDir": 2}) == {"LightDir_next": 0}       # Dir', Prox' free
    assert avoiding.goal({"Dir": 2, "Prox": 1, "LightDir": 2}) == {"Dir_next": 6, "Prox_next": 0, "LightDir_next": 0}


def test_the_light_data_hold_the_true_light_direction(light_data):
    assert set(np.unique(light_data["light_dir"])) <= set(range(-5, 7))
    assert len(np.unique(light_data["light_dir"])) >= 10          # the lamp positions show both sides
    assert {"amb0", "amb15", "lamp_distance", "run"} <= set(light_data)


def test_light_map_qualitative_answers(light_map):
    question = light_map.question(["Rot"], ["LightDir", "LightDir_next"])
    ahead = question(LightDir=0, LightDir_next=0)
    assert ahead[1] < 0.9 and ahead[-1] < 0.9                      # no strong turn when the light is ahead
    right = question(LightDir=2, LightDir_next=0)
    assert right.best() == 1 and right[1] > right[-1]              # light on the right: turn right, towards it
    left = question(LightDir=-2, LightDir_next=0)
    assert left[-1] > left[1]                                      # light on the left: turn left
    where = light_map.question(["LightDir"], list(lt.AMBIENT))
    assert where.text.startswith("P(LightDir |")


def test_superposed_behaviour_is_the_product_of_the_sub_maps(learned_koala, light_map):
    prox = learned_koala["plain"]
    both = superpose_maps(prox, light_map)
    joint = both.question(["Rot"], ["Dir", "Prox", "LightDir", "Dir_next", "Prox_next", "LightDir_next"])
    p1 = prox.question(["Dir_next", "Prox_next"], ["Rot", "Dir", "Prox"])
    p2 = light_map.question(["LightDir_next"], ["Rot", "LightDir"])
    for d, p, ld, gd, gp, gl in [(0, 1, 2, -5, 0, 0), (3, 2, -1, 6, 0, 0), (-2, 0, 6, 1, 1, 0)]:
        got = joint(Dir=d, Prox=p, LightDir=ld, Dir_next=gd, Prox_next=gp, LightDir_next=gl).probs
        product = np.array([p1(Rot=r, Dir=d, Prox=p)[gd, gp] * p2(Rot=r, LightDir=ld)[gl] for r in (-1, 0, 1)])
        assert np.allclose(got, product / product.sum(), atol=1e-9)
    free = both.question(["Rot"], ["Dir", "Prox", "LightDir", "LightDir_next"])(Dir=0, Prox=0, LightDir=2,
                                                                               LightDir_next=0)
    alone = light_map.question(["Rot"], ["LightDir", "LightDir_next"])(LightDir=2, LightDir_next=0)
    assert np.allclose(free.probs, alone.probs, atol=1e-9)         # Dir', Prox' free: the light map's own answer


SUB = """
program: {name}
variables:
  L: [a, b]
  A: [x, y]
  S1: [lo, hi]
  S2: [lo, mid, hi]
  L_next: {{like: L}}
decomposition: [P(L), P(A), P(S1 | L), P(S2 | L), P(L_next | A L)]
forms:
  P(L): {{table: {prior}}}
  P(A): uniform
  P(S1 | L): {{table: {{a: {s1a}, b: {s1b}}}}}
  P(S2 | L): {{table: {{a: {s2a}, b: {s2b}}}}}
  P(L_next | A L): uniform
map: {{perception: [S1, S2], location: [L], next: [L_next], action: [A]}}
"""
MAPS = {"wall": dict(prior=[0.3, 0.7], s1a=[0.9, 0.1], s1b=[0.2, 0.8], s2a=[0.6, 0.3, 0.1], s2b=[0.1, 0.2, 0.7]),
        "open": dict(prior=[0.5, 0.5], s1a=[0.4, 0.6], s1b=[0.7, 0.3], s2a=[0.2, 0.5, 0.3], s2b=[0.3, 0.3, 0.4])}
LATENT = """
program: latent
variables:
  Place: [wall, open]
  L: [a, b]
  S1: [lo, hi]
  S2: [lo, mid, hi]
decomposition: [P(Place), P(L | Place), P(S1 | L Place), P(S2 | L Place)]
forms:
  P(Place): uniform
  P(L | Place): {{table: {{wall: {w[prior]}, open: {o[prior]}}}}}
  P(S1 | L Place): {{table: {{a: {{wall: {w[s1a]}, open: {o[s1a]}}}, b: {{wall: {w[s1b]}, open: {o[s1b]}}}}}}}
  P(S2 | L Place): {{table: {{a: {{wall: {w[s2a]}, open: {o[s2a]}}}, b: {{wall: {w[s2b]}, open: {o[s2b]}}}}}}}
"""


def test_latent_abstraction_equals_the_abstraction_and_brute_force():
    """Sub-maps sharing their location: P(Place) P(L | Place) prod P(S | L Place) is the abstraction, exactly."""
    subs = [bprog.read_spec(SUB.format(name=n, **v), f"{n}.yaml") for n, v in MAPS.items()]
    abstraction = bprog.abstract(subs, {"go": {"map": "wall", "goal": {}}})
    latent = bprog.read_spec(LATENT.format(w=MAPS["wall"], o=MAPS["open"]), "latent.yaml")
    s1, s2 = ("lo", "hi"), ("lo", "mid", "hi")
    for v1, v2 in itertools.product(s1, s2):
        brute = []
        for m in MAPS.values():  # P_i(s1 s2) = sum_L P_i(L) P_i(s1 | L) P_i(s2 | L), by enumeration
            brute.append(sum(m["prior"][k] * m[f"s1{latent}"][s1.index(v1)] * m[f"s2{latent}"][s2.index(v2)]
                             for k, latent in enumerate("ab")))
        expected = np.array(brute) / sum(brute)
        got = latent.ask(f"P(Place | S1={v1} S2={v2})").probs
        assert np.allclose(got, expected, atol=1e-12)
        assert np.allclose(abstraction.ask(f"P(Place | S1={v1} S2={v2})").probs, expected, atol=1e-12)


def test_the_hierarchy_phase_end_to_end(learned_koala, tmp_path):
    from koala.experiment.hierarchy import run_hierarchy

    config = replace(learned_koala["config"], light_runs=6, light_steps=150, lamp_trials=2, lamp_steps=120,
                     wall_light_trials=1, wall_light_steps=80, place_runs=3, place_steps_per_run=2,
                     place_run_steps=40, abstract_trials=2, abstract_steps=2)
    learned_koala["plain"].save(tmp_path / "proximity_map.yaml")
    results, runs = run_hierarchy(config, learned_koala["plain"], np.random.default_rng(5), tmp_path)
    sup, ab = results.superposition, results.abstraction
    assert set(sup.reach_lamp) == {"phototaxis", "photophobia", "obstacle_avoidance", "phototaxis_avoiding"}
    for s in sup.reach_lamp.values():
        assert 0 <= s.success <= 1 and s.ci95[0] <= s.success <= s.ci95[1] and s.trials == 2
    assert all(0 <= s.near_wall_light_left <= 1 for s in sup.wall_light_left.values())
    assert 0 <= ab.localisation.accuracy <= 1 and ab.transitions == 6
    assert set(ab.reach_lamp) == {"best", "uniform"} and set(ab.choice_for_lamp) == {"lamp", "wall", "open"}
    assert sup.light_map.lags["1"].records >= sup.light_map.lags["9"].records
    assert (tmp_path / "light_map.yaml").exists() and sup.saved["superposition"] == "learned/superposition.yaml"
    again = bprog.load(tmp_path / "superposition.yaml")
    q = "P(Rot | Dir=0 Prox=1 LightDir=2 Dir_next=-5 Prox_next=0 LightDir_next=0)"
    light = bprog.load(tmp_path / "light_map.yaml")
    assert np.allclose(again.ask(q).probs, superpose_maps(learned_koala["plain"], light).ask(q).probs, atol=1e-9)
    assert len(runs.abstract_trials["best"]) == 2


def test_cli_run_of_a_light_behaviour_reads_the_ambient_sensors_over_the_port(peer_factory, tmp_path, capsys,
                                                                               light_map):
    pytest.importorskip("serial")
    from koala.cli import main
    from koala.firmware import SimulatedKoala
    from koala.recording import read_log
    from koala.sim import Arena, Simulator

    path = tmp_path / "light_map.yaml"
    light_map.save(path)

    firmware = SimulatedKoala(Simulator(Arena.lamp_room(), rng=0))
    peer = peer_factory(lambda line: [firmware.execute(line)])
    out = tmp_path / "run.csv"
    assert main(["run", "phototaxis", "--port", peer.path, "--steps", "3", "--map", str(path),
                 "--out", str(out)]) == 0
    assert "3 steps" in capsys.readouterr().out
    assert peer.received.count(b"O") == 3 and peer.received.count(b"N") == 3
    log = read_log(out)
    assert len(log["amb0"]) == 3 and len(log["t"]) == 3
