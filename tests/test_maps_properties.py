"""Properties of the operators on random small maps, against the formulas and the brute-force oracle."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog import BayesianMap
from bprog.engine.oracle import enumerate_answer


def random_map(draw, name: str, loc: int, per: int, prefix: str) -> bprog.Program:
    """A map with location L (loc values), perception S (per values), action A (2 values), random tables."""
    def dist(n):
        w = np.array(draw(st.lists(st.integers(1, 9), min_size=n, max_size=n)), dtype=float)
        return (w / w.sum()).tolist()

    L, S = f"{prefix}L", f"{prefix}S"
    ls = [f"l{i}" for i in range(loc)]
    sensor = {v: dist(per) for v in ls}
    predict = {a: {v: dist(loc) for v in ls} for a in ("a0", "a1")}
    text = (f"program: {name}\nvariables:\n  {L}: {ls}\n  A: [a0, a1]\n  {S}: {[f's{i}' for i in range(per)]}\n"
            f"  {L}_next: {{like: {L}}}\n"
            f"decomposition: [P({L}), P(A), P({S} | {L}), P({L}_next | A {L})]\n"
            f"forms:\n  P({L}): {{table: {dist(loc)}}}\n  P(A): uniform\n"
            f"  P({S} | {L}): {{table: {sensor}}}\n  P({L}_next | A {L}): {{table: {predict}}}\n"
            f"map: {{perception: [{S}], location: [{L}], next: [{L}_next], action: [A]}}\n")
    return bprog.read_spec(text.replace("'", ""), f"{name}.yaml")


@st.composite
def two_maps(draw):
    sizes = [draw(st.integers(2, 3)) for _ in range(4)]
    return random_map(draw, "one", sizes[0], sizes[1], "X"), random_map(draw, "two", sizes[2], sizes[3], "Y")


@settings(max_examples=25)
@given(two_maps(), st.data())
def test_superposition_fuses_localisations_and_multiplies_predictions(maps, data):
    one, two = maps
    both = bprog.superpose(one, two)
    xs, ys = one.variables["XS"].values, two.variables["YS"].values
    x, y = data.draw(st.sampled_from(xs)), data.draw(st.sampled_from(ys))
    fused = both.ask(f"P(XL YL | XS={x} YS={y})").probs
    assert np.allclose(fused, np.outer(one.ask(f"P(XL | XS={x})").probs, two.ask(f"P(YL | YS={y})").probs), atol=1e-12)
    lx, gx = data.draw(st.sampled_from(one.variables["XL"].values)), data.draw(st.sampled_from(one.variables["XL"].values))
    ly, gy = data.draw(st.sampled_from(two.variables["YL"].values)), data.draw(st.sampled_from(two.variables["YL"].values))
    pred_x = one.ask(f"P(XL_next | A XL={lx})")
    pred_y = two.ask(f"P(YL_next | A YL={ly})")
    weights = np.array([pred_x[a][gx] * pred_y[a][gy] for a in ("a0", "a1")])
    answer = BayesianMap.of(both).behave({"XL_next": gx, "YL_next": gy}, XL=lx, YL=ly)
    assert np.allclose(answer.probs, weights / weights.sum(), atol=1e-12)
    evidence = {"XL": lx, "YL": ly, "XL_next": gx, "YL_next": gy}
    assert np.allclose(answer.probs, enumerate_answer(both, ["A"], evidence), atol=1e-12)


@settings(max_examples=25)
@given(two_maps())
def test_abstraction_recognises_the_map_whose_joint_explains_the_data(maps):
    one, two = maps
    places = bprog.abstract([one, two], ["b0", "b1"],
                            transitions={"Place": ["one"], "Behaviour": ["b0"], "Place_next": ["two"]})
    xs, ys = one.variables["XS"].values, two.variables["YS"].values
    for x, y in itertools.product(xs, ys):
        # P(p | one) = P_one(XS = x) / |YS|, P(p | two) = P_two(YS = y) / |XS|
        w = np.array([one.ask("P(XS)")[x] / len(ys), two.ask("P(YS)")[y] / len(xs)])
        answer = places.ask(f"P(Place | XS={x} YS={y})").probs
        assert np.allclose(answer, w / w.sum(), atol=1e-12)
        assert np.allclose(answer, enumerate_answer(places, ["Place"], {"XS": x, "YS": y}), atol=1e-12)
