"""BayesFilter against the unrolled program (exact engine and a log-space brute force), and its errors."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import bprog
from bprog import BayesFilter, ImpossibleEvidence
from bprog.engine.oracle import log_joint
from bprog.maps.filter import ImpossiblePerception

LOCATIONS = ("l0", "l1", "l2")
ACTIONS = ("a0", "a1")
SENSES = ("s0", "s1", "s2")
PRIOR = [0.5, 0.3, 0.2]
SENSOR = {  # two sensors, each P(S_i | L)
    "S1": {"l0": [0.7, 0.2, 0.1], "l1": [0.1, 0.8, 0.1], "l2": [0.25, 0.25, 0.5]},
    "S2": {"l0": [0.6, 0.3, 0.1], "l1": [0.3, 0.3, 0.4], "l2": [0.05, 0.15, 0.8]},
}
MOVE = {"a0": {"l0": [0.8, 0.15, 0.05], "l1": [0.1, 0.7, 0.2], "l2": [0.3, 0.1, 0.6]},
        "a1": {"l0": [0.2, 0.7, 0.1], "l1": [0.05, 0.15, 0.8], "l2": [0.6, 0.3, 0.1]}}


def _flat(x) -> str:
    return str(x).replace("'", "")


def map_text(sensor=SENSOR, move=MOVE, prior=PRIOR, action="uniform") -> str:
    return (f"program: small_map\nvariables:\n  L: {_flat(list(LOCATIONS))}\n  A: {_flat(list(ACTIONS))}\n"
            f"  S1: {_flat(list(SENSES))}\n  S2: {{like: S1}}\n  L_next: {{like: L}}\n"
            "decomposition: [P(L), P(A), P(S1 | L), P(S2 | L), P(L_next | A L)]\n"
            f"forms:\n  P(L): {{table: {prior}}}\n  P(A): {action}\n"
            f"  P(S1 | L): {{table: {_flat(sensor['S1'])}}}\n  P(S2 | L): {{table: {_flat(sensor['S2'])}}}\n"
            f"  P(L_next | A L): {{table: {_flat(move)}}}\n"
            "map: {perception: [S1, S2], location: [L], next: [L_next], action: [A]}\n")


def unrolled_text(steps: int, sensor=SENSOR, move=MOVE, prior=PRIOR) -> str:
    """The map unrolled over ``steps`` lags: L0..LT, the sensors at every step, the actions between them."""
    lines = [f"program: unrolled_{steps}", "variables:", f"  L0: {_flat(list(LOCATIONS))}",
             f"  S1_0: {_flat(list(SENSES))}"]
    lines += [f"  L{t}: {{like: L0}}" for t in range(1, steps + 1)]
    lines += [f"  S{i}_{t}: {{like: S1_0}}" for t in range(steps + 1) for i in (1, 2) if (i, t) != (1, 0)]
    lines += [f"  A{t}: {_flat(list(ACTIONS))}" for t in range(steps)]
    terms = ["P(L0)"] + [f"P(S{i}_{t} | L{t})" for t in range(steps + 1) for i in (1, 2)]
    terms += [term for t in range(steps) for term in (f"P(A{t})", f"P(L{t + 1} | A{t} L{t})")]
    lines.append("decomposition:")
    lines += [f"  - {term}" for term in terms]
    lines += ["forms:", f"  P(L0): {{table: {prior}}}"]
    lines += [f"  P(S{i}_{t} | L{t}): {{table: {_flat(sensor[f'S{i}'])}}}" for t in range(steps + 1) for i in (1, 2)]
    lines += [line for t in range(steps) for line in (f"  P(A{t}): uniform",
                                                      f"  P(L{t + 1} | A{t} L{t}): {{table: {_flat(move)}}}")]
    return "\n".join(lines) + "\n"


def evidence_for(steps: int, rng: np.random.Generator) -> tuple[list[dict], list[str]]:
    senses = [{"S1": str(rng.choice(SENSES)), "S2": str(rng.choice(SENSES))} for _ in range(steps + 1)]
    actions = [str(rng.choice(ACTIONS)) for _ in range(steps)]
    return senses, actions


def filtered(f: BayesFilter, senses: list[dict], actions: list[str]) -> bprog.Distribution:
    f.reset()
    f.update(**senses[0])
    for a, seen in zip(actions, senses[1:]):
        f.predict(A=a)
        f.update(**seen)
    return f.belief


def unrolled_evidence(senses: list[dict], actions: list[str]) -> dict[str, str]:
    out = {f"{name}_{t}": v for t, seen in enumerate(senses) for name, v in seen.items()}
    out.update({f"A{t}": a for t, a in enumerate(actions)})
    return out


def brute_log_answer(program: bprog.Program, steps: int, evidence: dict[str, str]) -> np.ndarray:
    """log P(L_T | evidence): every path of the hidden L0..LT through the unrolled program's log-joint."""
    fixed = {n: program.variables[n].index(v) for n, v in evidence.items()}
    by_last: list[list[float]] = [[] for _ in LOCATIONS]
    for path in itertools.product(range(len(LOCATIONS)), repeat=steps + 1):
        by_last[path[-1]].append(log_joint(program, {**fixed, **{f"L{t}": i for t, i in enumerate(path)}}))
    sums = [max(v) + math.log(math.fsum(math.exp(x - max(v)) for x in v)) for v in by_last]
    total = max(sums) + math.log(math.fsum(math.exp(s - max(sums)) for s in sums))
    return np.array(sums) - total


@pytest.mark.parametrize("steps", range(1, 9))
def test_filter_equals_the_unrolled_program(steps):
    rng = np.random.default_rng(100 + steps)
    senses, actions = evidence_for(steps, rng)
    belief = filtered(BayesFilter(bprog.read_spec(map_text(), "small_map.yaml")), senses, actions)
    program = bprog.read_spec(unrolled_text(steps), f"unrolled_{steps}.yaml")
    known = unrolled_evidence(senses, actions)
    asked = program.question([f"L{steps}"], list(known))(**known)
    assert belief.names == ("L",)
    assert np.allclose(belief.probs, asked.probs, rtol=0, atol=1e-12)
    brute = brute_log_answer(program, steps, known)
    assert np.allclose(belief.log_probs, brute, rtol=0, atol=1e-12)
    assert abs(belief.probs.sum() - 1) < 1e-12


def test_filter_stays_finite_where_linear_space_underflows():
    """Sensors with probabilities near 1e-200: the joint of a few steps underflows a double; the belief does not."""
    tiny = {"S1": {"l0": [1 - 2e-200, 1e-200, 1e-200], "l1": [1e-200, 1 - 2e-200, 1e-200],
                   "l2": [1e-200, 1e-200, 1 - 2e-200]},
            "S2": SENSOR["S2"]}
    steps = 4
    senses = [{"S1": "s1", "S2": "s2"}, {"S1": "s0", "S2": "s0"}, {"S1": "s2", "S2": "s1"}, {"S1": "s0", "S2": "s2"},
              {"S1": "s1", "S2": "s0"}]
    actions = ["a0", "a1", "a1", "a0"]
    f = BayesFilter(bprog.read_spec(map_text(sensor=tiny), "tiny.yaml"))
    belief = filtered(f, senses, actions)
    program = bprog.read_spec(unrolled_text(steps, sensor=tiny), "tiny_unrolled.yaml")
    brute = brute_log_answer(program, steps, unrolled_evidence(senses, actions))
    assert np.isfinite(belief.log_probs).all()
    assert np.allclose(belief.log_probs, brute, rtol=1e-12, atol=1e-9)  # log P about -460: relative 1e-12


def test_first_update_is_the_maps_localisation_and_predict_its_prediction():
    program = bprog.read_spec(map_text(), "small_map.yaml")
    f = BayesFilter(program)
    assert np.allclose(f.belief.probs, PRIOR, atol=1e-15)
    located = f.update(S1="s0", S2="s2")
    assert np.allclose(located.probs, program.ask("P(L | S1=s0 S2=s2)").probs, atol=1e-15)
    # one predict from the localisation: sum_l P(L' | A=a1, l) P(l | s)
    expected = sum(located.probs[i] * np.array(MOVE["a1"][l]) for i, l in enumerate(LOCATIONS))
    assert np.allclose(f.predict(A="a1").probs, expected, atol=1e-15)


def test_a_perception_variable_left_out_is_summed_out():
    program = bprog.read_spec(map_text(), "small_map.yaml")
    f = BayesFilter(program)
    assert np.allclose(f.update(S2="s1").probs, program.ask("P(L | S2=s1)").probs, atol=1e-15)


def test_reset_to_a_given_prior_and_back():
    f = BayesFilter(bprog.read_spec(map_text(), "small_map.yaml"))
    f.reset(prior=[0, 1, 3])
    assert np.allclose(f.belief.probs, [0, 0.25, 0.75], atol=1e-15)
    f.update(S1="s1", S2="s1")
    f.reset()
    assert np.allclose(f.belief.probs, PRIOR, atol=1e-15)
    with pytest.raises(bprog.EvidenceError, match=r"reset: the prior has shape \(2,\); the location L needs \(3,\)"):
        f.reset(prior=[0.5, 0.5])
    with pytest.raises(bprog.EvidenceError, match="not all zero"):
        f.reset(prior=[0, 0, 0])


IMPOSSIBLE_AT_L2 = {"S1": {"l0": [0.5, 0.5, 0.0], "l1": [0.5, 0.5, 0.0], "l2": [0.0, 0.0, 1.0]}, "S2": SENSOR["S2"]}


def test_a_perception_impossible_everywhere_is_named_and_leaves_the_belief():
    zero = {"S1": SENSOR["S1"], "S2": {"l0": [0.5, 0.5, 0.0], "l1": [0.5, 0.5, 0.0], "l2": [0.5, 0.5, 0.0]}}
    f = BayesFilter(bprog.read_spec(map_text(sensor=zero), "zero.yaml"))
    before = f.update(S1="s1", S2="s0").log_probs
    with pytest.raises(ImpossibleEvidence, match=r"S1=s0 S2=s2 is impossible at every location; the belief is "
                                                 r"left unchanged") as caught:
        f.update(S1="s0", S2="s2")
    assert isinstance(caught.value, ImpossiblePerception) and isinstance(caught.value, bprog.BprogError)
    assert caught.value.evidence == {"S1": "s0", "S2": "s2"}
    assert np.array_equal(f.belief.log_probs, before)


def test_a_perception_possible_only_where_the_belief_is_zero():
    f = BayesFilter(bprog.read_spec(map_text(sensor=IMPOSSIBLE_AT_L2), "l2.yaml"))
    f.update(S1="s0", S2="s0")  # rules out l2
    before = f.belief.log_probs
    assert before[2] == -np.inf
    with pytest.raises(ImpossibleEvidence, match="S1=s2 S2=s0 is possible only at locations the belief rules out"):
        f.update(S1="s2", S2="s0")
    assert np.array_equal(f.belief.log_probs, before)
    f.predict(A="a0")  # the belief reaches l2 again; the same perception is now possible
    assert f.update(S1="s2", S2="s0").probs[2] == pytest.approx(1.0, abs=1e-15)


def test_bad_evidence_names_and_values():
    f = BayesFilter(bprog.read_spec(map_text(), "small_map.yaml"))
    with pytest.raises(bprog.EvidenceError, match="update: S3 is not a perception variable of small_map; "
                                                  "perception: S1, S2"):
        f.update(S3="s0")
    with pytest.raises(bprog.EvidenceError, match="s9"):
        f.update(S1="s9")
    with pytest.raises(bprog.EvidenceError, match="predict needs exactly the action A; got none"):
        f.predict()
    with pytest.raises(bprog.EvidenceError, match="a7"):
        f.predict(A="a7")


def test_a_program_without_roles_is_refused():
    program = bprog.load("specs/examples/sprinkler.yaml")
    with pytest.raises(bprog.BprogError, match="has no map roles"):
        BayesFilter(program)


def test_an_action_the_map_rules_out_is_refused_and_leaves_the_belief():
    f = BayesFilter(bprog.read_spec(map_text(action="{table: [1.0, 0.0]}"), "a0_only.yaml"))
    before = f.update(S1="s0", S2="s1").log_probs
    with pytest.raises(ImpossibleEvidence, match="A=a1 has probability zero under the map at a location the belief "
                                                 "holds; the belief is left unchanged"):
        f.predict(A="a1")
    assert np.array_equal(f.belief.log_probs, before)
    expected = sum(np.exp(before[i]) * np.array(MOVE["a0"][l]) for i, l in enumerate(LOCATIONS))
    assert np.allclose(f.predict(A="a0").probs, expected, atol=1e-15)


def test_tables_over_the_limit_are_refused_before_they_are_built(monkeypatch):
    import bprog.maps.filter as filter_module

    monkeypatch.setattr(filter_module, "MAX_TABLE", 10)  # each sensor table has 3 x 3 entries, the prediction 2 x 3 x 3
    with pytest.raises(bprog.maps.MapError, match=r"the prediction P\(L_next \| A L\): 18 entries, more than 10"):
        BayesFilter(bprog.read_spec(map_text(), "small_map.yaml"))


def template_text(steps: int, sensor=SENSOR, move=MOVE, prior=PRIOR) -> str:
    """The same map over ``steps`` lags as a time template (unrolled on load): L, the sensors U (S1) and V (S2),
    and the action A at every step; the action of the last step is asked about by nobody and sums out."""
    labels = {"L": list(LOCATIONS), "A": list(ACTIONS), "U": list(SENSES), "V": list(SENSES)}
    variables = "".join(f"    {name}: {_flat(values)}\n" for name, values in labels.items())
    return (f"program: template_{steps}\nconstants: {{T: {steps + 1}}}\ntime:\n  steps: T\n  variables:\n{variables}"
            "  initial: ['P(L[t])', 'P(A[t])', 'P(U[t] | L[t])', 'P(V[t] | L[t])']\n"
            "  transition: ['P(A[t])', 'P(L[t] | A[t-1] L[t-1])', 'P(U[t] | L[t])', 'P(V[t] | L[t])']\n"
            f"forms:\n  P(L[t]): {{table: {prior}}}\n  P(A[t]): uniform\n"
            f"  P(U[t] | L[t]): {{table: {_flat(sensor['S1'])}}}\n  P(V[t] | L[t]): {{table: {_flat(sensor['S2'])}}}\n"
            f"  P(L[t] | A[t-1] L[t-1]): {{table: {_flat(move)}}}\n")


@pytest.mark.parametrize("steps", range(1, 9))
def test_filter_equals_the_unrolled_time_template(steps):
    rng = np.random.default_rng(200 + steps)
    senses, actions = evidence_for(steps, rng)
    belief = filtered(BayesFilter(bprog.read_spec(map_text(), "small_map.yaml")), senses, actions)
    program = bprog.read_spec(template_text(steps), f"template_{steps}.yaml")
    known = {f"U{t}": seen["S1"] for t, seen in enumerate(senses)}
    known.update({f"V{t}": seen["S2"] for t, seen in enumerate(senses)})
    known.update({f"A{t}": a for t, a in enumerate(actions)})
    asked = program.ask("P(L[T-1] | U[0..T-1] V[0..T-1] A[0..T-2])", **known)
    assert asked.names == (f"L{steps}",)
    assert np.allclose(belief.probs, asked.probs, rtol=0, atol=1e-12)
