"""Parameters as expressions answer what the same numbers written out answer.

specs/examples/fusion.yaml (eight gaussian sensors whose means and sds are
expressions of Pos) against a numpy brute force in log space, and an
expression gaussian and an expression table against table forms written out by
hand from the same arithmetic.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SPECS

import bprog
from bprog.engine.oracle import enumerate_answer

FUSION = SPECS / "examples" / "fusion.yaml"
POS = np.arange(50.0)
READINGS = np.arange(80.0)
SENSORS = {  # (mean, sd) of each sensor over Pos, written again here in numpy, apart from the spec
    "S0": (POS + 10, np.full(50, 3.0)),
    "S1": (POS + 12, 1 + POS / 10),
    "S2": (1.5 * POS, np.full(50, 2.0)),
    "S3": (np.minimum(POS, 30) + 10, np.full(50, 2.0)),
    "S4": (POS + 10, np.full(50, 3.0)),
    "S5": (POS + 10, np.where(POS < 25, 2.0, 6.0)),
    "S6": (POS + 10, np.full(50, 3.0)),
    "S7": (POS + 10, np.full(50, 3.0)),
}


def discretised_log_gaussian(mean: np.ndarray, sd: np.ndarray, points: np.ndarray) -> np.ndarray:
    """log P(S = point | Pos) for each Pos (rows): the density at the points, normalised over them."""
    logp = -0.5 * ((points[None, :] - mean[:, None]) / sd[:, None]) ** 2
    top = logp.max(axis=1, keepdims=True)
    return logp - (top + np.log(np.exp(logp - top).sum(axis=1, keepdims=True)))


def brute_force_posterior(readings: dict[str, int]) -> np.ndarray:
    """log P(Pos | readings) for a uniform P(Pos), by numpy in log space."""
    log_post = np.full(50, -np.log(50))
    for name, reading in readings.items():
        mean, sd = SENSORS[name]
        log_post += discretised_log_gaussian(mean, sd, READINGS)[:, reading]
    top = log_post.max()
    return log_post - (top + np.log(np.exp(log_post - top).sum()))


def test_the_fusion_spec_is_short():
    assert len(FUSION.read_text().splitlines()) <= 25


@pytest.mark.parametrize("pos, seed", [(3, 0), (21, 1), (27, 2), (44, 3)])
def test_fusion_matches_numpy_brute_force(pos, seed):
    program = bprog.load(FUSION)
    rng = np.random.default_rng(seed)
    readings = {}
    for name, (mean, sd) in SENSORS.items():  # a reading drawn from each sensor's own model at Pos = pos
        p = np.exp(discretised_log_gaussian(mean, sd, READINGS)[pos])
        readings[name] = int(rng.choice(80, p=p / p.sum()))
    evidence = " ".join(f"{k}={v}" for k, v in readings.items())
    answer = program.ask(f"P(Pos | {evidence})")
    expected = brute_force_posterior(readings)
    np.testing.assert_allclose(answer.log_probs, expected, rtol=0, atol=1e-9)
    assert abs(int(answer.best()) - pos) <= 6  # and the readings do say where Pos is


def test_fusion_of_contradicting_readings_stays_exact_in_log_space():
    program = bprog.load(FUSION)
    readings = {"S0": 79, "S1": 0, "S2": 0, "S3": 79, "S4": 0, "S5": 79, "S6": 0, "S7": 79}
    answer = program.ask("P(Pos | " + " ".join(f"{k}={v}" for k, v in readings.items()) + ")")
    np.testing.assert_allclose(answer.log_probs, brute_force_posterior(readings), rtol=0, atol=1e-9)


def test_fusion_sensor_tables_are_the_discretised_gaussians():
    program = bprog.load(FUSION)
    for name, (mean, sd) in SENSORS.items():
        table = program.term_for(name).log_table  # axes (S, Pos)
        np.testing.assert_allclose(table.T, discretised_log_gaussian(mean, sd, READINGS), rtol=0, atol=1e-12)


EXPRESSION_SPEC = """variables:
  X: {range: [0, 3]}
  B: [off, on]
  Y: {values: [-2, 0, 1.5, 3, 7, 10]}
  Z: [no, yes]
decomposition: [P(X), P(B), P(Y | X B), P(Z | X B)]
forms:
  P(X): {table: [0.1, 0.2, 0.3, 0.4]}
  P(B): {table: [0.7, 0.3]}
"""
GAUSSIAN = '  P(Y | X B): {gaussian: {mean: "2*X + 1 if B == \'on\' else 3 - X", sd: "1 + X/2"}}\n'
NOISY_OR = '  P(Z | X B): {table: {p: "1 - (1 - 0.2)**X * (1 - (0.9 if B == \'on\' else 0))"}}\n'


def hand_written_tables() -> str:
    """The same two terms as table forms, their numbers computed here from the same arithmetic."""
    y = np.array([-2, 0, 1.5, 3, 7, 10])
    gaussian, noisy_or = {}, {}
    for x in range(4):
        gaussian[x], noisy_or[x] = {}, {}
        for b in ("off", "on"):
            mean, sd = (2 * x + 1, 1 + x / 2) if b == "on" else (3 - x, 1 + x / 2)
            density = np.exp(-0.5 * ((y - mean) / sd) ** 2)
            gaussian[x][b] = (density / density.sum()).tolist()
            p = 1 - 0.8**x * (0.1 if b == "on" else 1.0)
            noisy_or[x][b] = [1 - p, p]
    return (f"  P(Y | X B): {{table: {json.dumps(gaussian)}}}\n"  # JSON is YAML
            f"  P(Z | X B): {{table: {json.dumps(noisy_or)}}}\n")


def test_an_expression_gaussian_and_table_answer_as_their_hand_written_tables():
    by_expression = bprog.read_spec(EXPRESSION_SPEC + GAUSSIAN + NOISY_OR, "expr.yaml")
    by_hand = bprog.read_spec(EXPRESSION_SPEC + hand_written_tables(), "hand.yaml")
    for name in ("Y", "Z"):
        np.testing.assert_allclose(np.exp(by_expression.term_for(name).log_table),
                                   np.exp(by_hand.term_for(name).log_table), rtol=0, atol=1e-12)
    for search, evidence in ((["X"], {"Y": 7}), (["B"], {"Z": "yes", "Y": 3}), (["X", "B"], {"Z": "no"})):
        want = enumerate_answer(by_hand, search, evidence)
        got = by_expression.question(search, list(evidence))(**evidence).probs
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert by_expression.term_for("Z").log_table[1, 0, 0] == -np.inf  # X=0, B=off: no cause, never yes


def test_a_saved_program_writes_its_expressions_and_loads_to_the_same_tables(tmp_path):
    from bprog.writing import dump_spec

    program = bprog.load(FUSION)
    kept = tmp_path / "kept.yaml"
    program.save(kept)
    assert kept.read_text() == FUSION.read_text()  # unchanged, a program is saved as its source
    text = dump_spec(program)  # written afresh (a program built in Python, or one whose source cannot be edited)
    assert "min(Pos, 30) + 10" in text and "2 if Pos < 25 else 6" in text
    assert "gaussian: {mean: Pos + 12, sd: 1 + Pos/10}" in text and len(text) < 1500  # not 8 x 50 means and sds
    written = tmp_path / "fusion.yaml"
    written.write_text(text)
    again = bprog.load(written)
    for name in SENSORS:
        np.testing.assert_array_equal(again.term_for(name).log_table, program.term_for(name).log_table)
    assert again.to_spec()["forms"] == program.to_spec()["forms"]


def test_a_saved_expression_table_loads_to_the_same_table(tmp_path):
    program = bprog.read_spec(EXPRESSION_SPEC + GAUSSIAN + NOISY_OR, "expr.yaml")
    written = tmp_path / "expr.yaml"
    program.save(written)
    again = bprog.load(written)
    assert again.term_for("Z").to_spec() == {"table": {"p": "1 - (1 - 0.2)**X * (1 - (0.9 if B == 'on' else 0))"}}
    for name in ("Y", "Z"):
        np.testing.assert_array_equal(again.term_for(name).log_table, program.term_for(name).log_table)


def test_a_vector_of_expressions_gives_the_gaussian_of_its_nested_numbers():
    head = ("variables:\n  Pos: {range: [0, 3]}\n  X: {range: [0, 9]}\n  Y: {range: [-4, 4]}\n"
            "decomposition: [P(Pos), P(X Y | Pos)]\nforms:\n  P(Pos): uniform\n")
    by_expression = bprog.read_spec(head + '  P(X Y | Pos): {gaussian: {mean: ["2*Pos + 1", "1 - Pos"], '
                                    'cov: [[1, "Pos/4"], ["Pos/4", "1 + Pos"]]}}\n', "expr.yaml")
    means = {p: [2 * p + 1, 1 - p] for p in range(4)}
    covs = {p: [[1, p / 4], [p / 4, 1 + p]] for p in range(4)}
    by_hand = bprog.read_spec(head + f"  P(X Y | Pos): {{gaussian: {{mean: {json.dumps(means)}, "
                              f"cov: {json.dumps(covs)}}}}}\n", "hand.yaml")
    np.testing.assert_allclose(by_expression.term_for("X").log_table, by_hand.term_for("X").log_table,
                               rtol=0, atol=1e-12)
    assert by_expression.term_for("X").to_spec()["gaussian"]["cov"] == [[1, "Pos/4"], ["Pos/4", "1 + Pos"]]
