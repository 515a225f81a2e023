"""Golden answers on textbook programs, written as arithmetic a reader can check."""

from __future__ import annotations

import math

import numpy as np
import pytest

import bprog
from conftest import SPECS

EX = SPECS / "examples"


@pytest.fixture(scope="module")
def sprinkler():
    return bprog.load(EX / "sprinkler.yaml")


def test_sprinkler_rain_given_wet(sprinkler):
    # P(R=yes, W=wet) = sum_C P(C) P(R=yes|C) sum_S P(S|C) P(wet|S,R=yes)
    rain_wet = 0.5 * 0.2 * (0.5 * 0.9 + 0.5 * 0.99) + 0.5 * 0.8 * (0.9 * 0.9 + 0.1 * 0.99)
    dry_wet = 0.5 * 0.8 * (0.5 * 0.0 + 0.5 * 0.9) + 0.5 * 0.2 * (0.9 * 0.0 + 0.1 * 0.9)
    answer = sprinkler.ask("P(Rain | Wet=wet)")
    assert answer["yes"] == pytest.approx(rain_wet / (rain_wet + dry_wet), abs=1e-12)
    assert answer.best() == "yes"
    assert sprinkler.ask("rain_given_wet")["yes"] == answer["yes"]


def test_sprinkler_joint_causes(sprinkler):
    # P(R, S, W=wet) = sum_C P(C) P(R|C) P(S|C) P(wet|S,R)
    def joint(r_yes: bool, s_yes: bool) -> float:
        total = 0.0
        for p_c, p_r, p_s in ((0.5, 0.2, 0.5), (0.5, 0.8, 0.1)):  # C=no, C=yes
            pr = p_r if r_yes else 1 - p_r
            ps = p_s if s_yes else 1 - p_s
            wet = {(False, False): 0.0, (False, True): 0.9, (True, False): 0.9, (True, True): 0.99}[(s_yes, r_yes)]
            total += p_c * pr * ps * wet
        return total

    z = sum(joint(r, s) for r in (False, True) for s in (False, True))
    answer = sprinkler.ask("P(Rain Sprinkler | Wet=wet)")
    assert answer["yes", "no"] == pytest.approx(joint(True, False) / z, abs=1e-12)
    assert answer["no", "no"] == 0.0
    assert answer.best() == ("yes", "no")
    assert answer.probs.sum() == pytest.approx(1.0, abs=1e-12)


def test_diagnosis_bayes_theorem():
    prog = bprog.load(EX / "diagnosis.yaml")
    answer = prog.ask("after_positive")
    assert answer["present"] == pytest.approx(0.01 * 0.90 / (0.01 * 0.90 + 0.99 * 0.05), abs=1e-12)


def test_dice_deterministic_sum():
    prog = bprog.load(EX / "dice.yaml")
    answer = prog.ask("P(A | Sum=4)")  # (1,3) (2,2) (3,1)
    np.testing.assert_allclose(answer.probs, [1 / 3, 1 / 3, 1 / 3, 0, 0, 0], atol=1e-12)
    assert prog.ask("P(Sum)")[7] == pytest.approx(6 / 36, abs=1e-12)
    assert prog.ask("P(Double | Sum=6)")["yes"] == pytest.approx(1 / 5, abs=1e-12)  # (3,3) of 5 ways
    assert prog.ask("P(Sum)").expectation() == pytest.approx(7.0, abs=1e-12)


def test_conditional_table_when_known_left_unbound():
    prog = bprog.load(EX / "dice.yaml")
    table = prog.ask("P(Double | Sum)")
    assert table[2]["yes"] == 1.0
    assert table[8]["yes"] == pytest.approx(1 / 5, abs=1e-12)
    rows = table.to_json()["rows"]
    assert {"Sum": 4, "Double": "yes", "p": pytest.approx(1 / 3)} in rows
    assert len(rows) == 11 * 2


def test_indexed_family_and_override():
    prog = bprog.load(EX / "sensors.yaml")
    assert [n for n in prog.variables] == ["Pos", "S0", "S1", "S2", "S3"]
    # P(Pos | S) ∝ prod_i N(s_i; mean(Pos), sd_i) / Z_i(Pos), each normalised over 0..9
    means = np.array([1, 3, 5, 7, 9.0])
    values = np.arange(10.0)
    obs = {"S0": 5, "S1": 6, "S2": 4, "S3": 9}
    logp = np.zeros(5)
    for name, x in obs.items():
        sd = 3.0 if name == "S3" else 1.5
        dens = np.exp(-0.5 * ((values[None, :] - means[:, None]) / sd) ** 2)
        logp += np.log(dens[:, x] / dens.sum(axis=1))
    expected = np.exp(logp - logp.max())
    expected /= expected.sum()
    answer = prog.ask("P(Pos | S0=5 S1=6 S2=4 S3=9)")
    np.testing.assert_allclose(answer.probs, expected, atol=1e-12)
    # the four sensor terms are sliced by one gather (a grouped slice), in both execution spaces
    for log_space in (False, True):
        q = prog.question(["Pos"], list(obs), log_space=log_space)
        assert [(src.grouped, src.known) for src in q.plan.sources.values() if src.known] == [(True, ("S0", "S1", "S2", "S3"))]
        np.testing.assert_allclose(q(**obs).probs, expected, atol=1e-12)


def test_conditional_2d_gaussian_with_circular_wrap():
    prog = bprog.load(EX / "prediction.yaml")
    answer = prog.ask("P(Rot | Dir=0 Dir_next=2 Prox_next=1)")
    # Rot=-1 mean (1,1): distance 1; Rot=0 mean (0,1): 2; Rot=+1 mean (-1,1): -1 -> 2 is 3 steps, wraps to 2.
    # Every mean has Prox 1, and the normalisers over the 5x3 grid are equal on a circle.
    w = np.exp(-0.5 * np.array([1, 4, 4]) / 0.5)
    np.testing.assert_allclose(answer.probs, w / w.sum(), atol=1e-12)
    assert answer.best() == -1


def test_distribution_api(sprinkler):
    answer = sprinkler.ask("P(Rain | Wet=wet)")
    p = answer["yes"]
    assert answer.entropy() == pytest.approx(-(p * math.log2(p) + (1 - p) * math.log2(1 - p)), abs=1e-12)
    rng = np.random.default_rng(0)
    draws = answer.draw(rng, size=4000)
    assert abs(draws.count("yes") / 4000 - p) < 0.03
    assert answer.draw(np.random.default_rng(1)) in ("no", "yes")
    with pytest.raises(bprog.BprogError, match="labels"):
        answer.expectation()
    with pytest.raises(bprog.BprogError, match="Generator"):
        answer.draw(1)
    assert answer.to_json() == {
        "search": ["Rain"],
        "known": {"Wet": "wet"},
        "rows": [{"Rain": "no", "p": pytest.approx(1 - p, abs=1e-15)}, {"Rain": "yes", "p": p}],
    }


def test_named_question_and_explain(sprinkler):
    q = sprinkler.question(["Rain"], ["Wet"])
    assert q is sprinkler.question(["Rain"], ["Wet"])  # compiled once
    text = q.explain()
    assert "elimination order: Cloudy Sprinkler" in text
    assert "largest intermediate table: 8 entries" in text


def test_barren_terms_are_pruned(sprinkler):
    q = sprinkler.question(["Rain"], [])
    assert [sprinkler.terms[i].scope.text() for i in q.plan.pruned] == ["P(Sprinkler | Cloudy)", "P(Wet | Sprinkler Rain)"]
    assert "pruned terms (barren, or cut off from the search by the evidence): P(Sprinkler | Cloudy), P(Wet | Sprinkler Rain)" in q.explain()
    assert q()["yes"] == pytest.approx(0.5 * 0.2 + 0.5 * 0.8, abs=1e-12)


def test_impossible_evidence_is_named(sprinkler):
    with pytest.raises(bprog.ImpossibleEvidence, match=r"Wet=wet Sprinkler=no Rain=no"):
        sprinkler.ask("P(Cloudy | Wet=wet Sprinkler=no Rain=no)")
    q = sprinkler.question(["Cloudy"], ["Wet", "Sprinkler", "Rain"])
    with pytest.raises(bprog.ImpossibleEvidence) as info:
        q.batch({"Wet": ["wet", "wet"], "Sprinkler": ["yes", "no"], "Rain": ["no", "no"]})
    assert info.value.row == 1


def test_tabulation_is_an_explicit_choice():
    prog = bprog.load(EX / "sprinkler.yaml")
    tabulated = prog.question(["Rain"], ["Wet"], tabulate=True)
    assert tabulated.answers is not None and tabulated.answers.probs.shape == (2, 2)  # built when compiled
    never = prog.question(["Rain"], ["Wet"], tabulate=False)
    assert never.answers is None
    never(Wet="dry"), never(Wet="dry")
    assert never.answers is None  # asking again changes nothing
    for wet in ("wet", "dry"):
        np.testing.assert_allclose(tabulated(Wet=wet).probs, never(Wet=wet).probs, rtol=0, atol=1e-15)
    assert "tabulated" in tabulated.explain() and "execution: linear space" in tabulated.explain()
    assert "per evidence row" in never.explain()
    # by default a question tabulates when its Known space is small; ask() compiles a question that does not
    assert prog.question(["Rain"], ["Wet"]).answers is not None
    assert prog.question(["Rain"], ["Wet"], tabulate=False) is never


def test_batch_of_labels_in_any_container(sprinkler):
    q = sprinkler.question(["Rain"], ["Wet"], tabulate=False)
    expected = q.batch({"Wet": ["wet", "dry"]})
    for column in (np.array(["wet", "dry"]), np.array(["wet", "dry"], dtype=object), ("wet", "dry")):
        np.testing.assert_array_equal(q.batch({"Wet": column}), expected)
    with pytest.raises(bprog.EvidenceError, match="'damp' is not a value of Wet; valid: dry, wet"):
        q.batch({"Wet": np.array(["wet", "damp"], dtype=object)})
    labelled = bprog.read_spec("variables:\n  N: [\"1\", \"2\"]\ndecomposition: [P(N)]\nforms:\n  P(N): {table: [0.25, 0.75]}\n")
    got = labelled.question(["N"], []).batch({})
    np.testing.assert_allclose(got, [[0.25, 0.75]])
    assert labelled.variables["N"].indices(np.array([2, 1], dtype=object)).tolist() == [1, 0]  # matched by text
