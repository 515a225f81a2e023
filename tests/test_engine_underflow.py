"""Products of many evidence terms and goals far from every mean: no underflow, no NaN."""

from __future__ import annotations

import numpy as np
import pytest

import bprog

SENSORS = """
variables:
  Loc: {range: [0, 11]}
  Px: {range: [0, 1023], count: 16}
decomposition:
  - P(Loc)
  - P(Px[i] | Loc) for i in 0..15
forms:
  P(Loc): uniform
  P(Px[i] | Loc):
    gaussian: {mean: {0: 40, 1: 120, 2: 200, 3: 280, 4: 360, 5: 440, 6: 520, 7: 600, 8: 680, 9: 760, 10: 840, 11: 920}, sd: 3}
"""


def discrete_normal_log(values: np.ndarray, mean: float, sd: float, x: int) -> float:
    logd = -0.5 * ((values - mean) / sd) ** 2
    m = logd.max()
    return float(logd[x] - (m + np.log(np.exp(logd - m).sum())))


def test_sixteen_sensor_terms_do_not_underflow():
    prog = bprog.read_spec(SENSORS)
    # Readings between means 5 and 6 (440, 520), far from all: each term is about exp(-180) or less.
    obs = {f"Px{i}": 478 + (i % 3) for i in range(16)}
    q = prog.question(["Loc"], list(obs))
    assert "execution: log space" in q.explain()  # its tables hold entries far below e**-600
    answer = q(**obs)
    values = np.arange(1024.0)
    means = 40 + 80 * np.arange(12)
    logp = np.array([sum(discrete_normal_log(values, mu, 3, x) for x in obs.values()) for mu in means])
    assert np.all(np.exp(logp) == 0.0)  # the naive product really underflows
    expected = np.exp(logp - logp.max())
    expected /= expected.sum()
    np.testing.assert_allclose(answer.probs, expected, atol=1e-12)
    assert answer.best() == 5
    np.testing.assert_allclose(answer.log_probs - answer.log_probs[5], logp - logp[5], rtol=1e-9)
    assert np.isfinite(answer.log_probs).all()


GOAL = """
variables:
  Rot: {values: [-1, 0, 1]}
  Dir_next: {range: [-5, 6]}
decomposition:
  - P(Rot)
  - P(Dir_next | Rot)
forms:
  P(Rot): uniform
  P(Dir_next | Rot):
    gaussian: {mean: {-1: 1, 0: 0, 1: -1}, sd: 0.05}
"""


def test_goal_far_from_every_mean_gives_ordered_answer():
    prog = bprog.read_spec(GOAL)
    answer = prog.ask("P(Rot | Dir_next=5)")  # 4 values from the nearest mean (1)
    assert answer.probs.sum() == pytest.approx(1.0)
    assert answer.best() == -1
    assert not np.isnan(answer.probs).any()
    values = np.arange(-5.0, 7.0)
    expected = np.array([discrete_normal_log(values, mu, 0.05, 10) for mu in (1, 0, -1)])
    # Each log-probability is thousands below zero, yet the order and the gaps are exact.
    assert expected.max() < -3000
    gaps = answer.log_probs - answer.log_probs[0]
    np.testing.assert_allclose(gaps, expected - expected[0], rtol=1e-9)
    assert answer.log_prob(-1) > answer.log_prob(0) > answer.log_prob(1)


def test_batch_of_far_goals_is_proper():
    prog = bprog.read_spec(GOAL)
    q = prog.question(["Rot"], ["Dir_next"])
    out = q.batch({"Dir_next": np.arange(-5, 7)})
    assert out.shape == (12, 3)
    np.testing.assert_allclose(out.sum(axis=1), 1.0)
    assert np.isfinite(out).all()
    assert list(out.argmax(axis=1)[:5]) == [2] * 5 and list(out.argmax(axis=1)[-5:]) == [0] * 5


def _chain(first: np.ndarray, links: int, rare: float) -> "bprog.Program":
    """A0 -> A1 -> ... -> A{links}: P(A0) = ``first``, each link keeps its value with 1 - ``rare``."""
    from bprog.forms import Scope, Table
    from bprog.program import Program
    from bprog.variables import Variable

    variables = {f"A{i}": Variable(f"A{i}", (0, 1)) for i in range(links + 1)}
    terms = [Table(Scope((variables["A0"],)), first)]
    for i in range(1, links + 1):
        terms.append(Table(Scope((variables[f"A{i}"],), (variables[f"A{i - 1}"],)),
                           np.array([[1 - rare, rare], [rare, 1 - rare]])))
    return Program("chain", variables, tuple(terms))


def test_linear_space_is_chosen_by_the_sum_of_the_smallest_entries():
    from bprog.engine.oracle import enumerate_log_answer

    # smallest logs: log(1e-60) = -138.2 once, log(0.2) = -1.61 six times: sum -147.8, above the floor of -600
    # (7 tables times the smallest, -967, is not: the bound before counted the rarest entry in every table)
    program = _chain(np.array([1 - 1e-60, 1e-60]), 6, 0.2)
    q = program.question(["A0"], ["A6"], tabulate=False)
    assert q.linear
    got = q(A6=1)
    expected = np.exp(enumerate_log_answer(program, ["A0"], {"A6": 1}))
    np.testing.assert_allclose(got.probs, expected, rtol=1e-12)
    assert got.probs[1] > 0  # about 1e-60 * 0.32 / 0.37: far from underflow in linear space
    # five tables whose rarest entry is e**-130: a product of them (e**-650) could come near the floor
    rare = _chain(np.array([0.5, 0.5]), 5, float(np.exp(-130)))
    assert not rare.question(["A0"], ["A5"], tabulate=False).linear
    np.testing.assert_allclose(rare.question(["A0"], ["A5"], tabulate=False)(A5=1).log_probs,
                               enumerate_log_answer(rare, ["A0"], {"A5": 1}), rtol=1e-12)


def test_a_log_space_plan_folds_its_safe_constant_steps_in_linear_space_to_the_same_numbers():
    from bprog.engine.bind import bind
    from bprog.engine.oracle import enumerate_log_answer
    from bprog.engine.semiring import LINEAR, LOG

    # every link's rarest entry is e**-130: summing out A0, A1, A2, A3 in turn stays above the floor
    # (-521 with P(A0)), A4 (-651) does not, so the plan of P(A6) has both linear folds and log steps
    program = _chain(np.array([0.5, 0.5]), 6, float(np.exp(-130)))
    q = program.question(["A6"], tabulate=False)
    assert not q.linear and q.plan.order == ("A0", "A1", "A2", "A3", "A4", "A5")
    planned, terms = q.plan, program.model.tables
    logs = {i: terms.encoded(i, LOG) for i in planned.kept}
    folded = bind(planned, logs, LOG, {i: (terms.encoded(i, LINEAR), terms.smallest(i)) for i in planned.kept})
    plain = bind(planned, logs, LOG)
    assert folded.constants.keys() == plain.constants.keys()
    for fid, table in plain.constants.items():
        np.testing.assert_allclose(folded.constants[fid], table, rtol=1e-12)
    np.testing.assert_allclose(q().log_probs, enumerate_log_answer(program, ["A6"], {}), rtol=1e-12)
