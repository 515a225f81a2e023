"""Approximate inference (bprog.engine.approximate) against brute-force enumeration on small programs."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from approximate_programs import ask, positive_programs, program_of, questions, with_virtual_evidence, within
from bprog.engine.approximate import METHODS, ApproximationError, approximate
from bprog.engine.approximate import gibbs as gibbs_module
from bprog.engine.approximate import importance as importance_module
from bprog.engine.approximate.model import build_model
from bprog.forms import Scope, Table
from bprog.engine.oracle import enumerate_answer
from bprog.program import Program
from bprog.variables import Variable

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "bprog" / "engine" / "approximate"


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def binary(*names: str) -> dict[str, Variable]:
    return {n: Variable(n, (0, 1)) for n in names}


def asia_like_tree(seed: int = 3) -> Program:
    """A polytree with asia's shape less its loop (dysp has one parent), cards 2-3, random tables."""
    variables = {n: Variable(n, tuple(range(c))) for n, c in
                 (("asia", 2), ("smoke", 3), ("tub", 2), ("lung", 2), ("bronc", 3), ("either", 2), ("xray", 2),
                  ("dysp", 2))}
    scopes = [(("asia",), ()), (("smoke",), ()), (("tub",), ("asia",)), (("lung",), ("smoke",)),
              (("bronc",), ()), (("either",), ("tub", "lung")), (("xray",), ("either",)), (("dysp",), ("bronc",))]
    return program_of(variables, scopes, rng(seed))


# -- the layer: what the package may import ------------------------------------------------------------

ALLOWED = ("numpy", "scipy", "bprog.forms", "bprog.variables", "bprog.errors", "bprog.engine.approximate")


def test_the_package_imports_only_numpy_scipy_forms_variables_and_errors():
    for path in PACKAGE.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""] if node.level == 0 else ["bprog.engine.approximate"]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                ok = top in ("__future__", "dataclasses", "math", "string", "typing") or any(
                    name == a or name.startswith(a + ".") for a in ALLOWED)
                assert ok, f"{path.name} imports {name}"


# -- errors ---------------------------------------------------------------------------------------------

def test_an_unknown_method_lists_the_valid_ones():
    program = asia_like_tree()
    with pytest.raises(bprog.QuestionError, match="unknown approximate method 'mcmc'; valid: lbp, gibbs, importance"):
        ask(program, ["lung"], {}, method="mcmc")
    assert METHODS == ("lbp", "gibbs", "importance")


@pytest.mark.parametrize("method", ["gibbs", "importance"])
@pytest.mark.parametrize("bad", [None, 0, np.random.RandomState(0)], ids=["none", "int", "RandomState"])
def test_a_sampling_method_needs_a_generator(method, bad):
    with pytest.raises(bprog.BprogError, match="pass rng, a numpy.random.Generator"):
        ask(asia_like_tree(), ["lung"], {}, method=method, rng=bad)


@pytest.mark.parametrize("samples", [0, -5, 2.5, True, "100"])
def test_samples_must_be_a_positive_integer(samples):
    with pytest.raises(bprog.BprogError, match="samples must be a positive integer"):
        ask(asia_like_tree(), ["lung"], {}, method="importance", samples=samples, rng=rng())


def test_lbp_options_are_checked():
    program = asia_like_tree()
    with pytest.raises(bprog.BprogError, match="does not sample"):
        ask(program, ["lung"], {}, method="lbp", samples=100)
    with pytest.raises(bprog.BprogError, match="damping must be a number in"):
        ask(program, ["lung"], {}, method="lbp", damping=1.0)
    with pytest.raises(bprog.BprogError, match="max_iterations must be a positive integer"):
        ask(program, ["lung"], {}, method="lbp", max_iterations=0)
    with pytest.raises(bprog.BprogError, match="tolerance must be a positive number"):
        ask(program, ["lung"], {}, method="lbp", tolerance=float("nan"))


def test_question_errors_name_the_problem():
    program = asia_like_tree()
    with pytest.raises(bprog.QuestionError, match="unknown variable 'lungs'"):
        ask(program, ["lungs"], {}, method="lbp")
    with pytest.raises(bprog.QuestionError, match="lung is both searched and known"):
        ask(program, ["lung"], {"lung": 0}, method="lbp")
    with pytest.raises(bprog.EvidenceError, match=r"evidence on smoke must be a value index in 0\.\.2, got 3"):
        ask(program, ["lung"], {"smoke": 3}, method="lbp")
    with pytest.raises(bprog.EvidenceError, match="likelihood on smoke must be 3 finite non-negative weights"):
        ask(program, ["lung"], {}, {"smoke": np.array([1.0, 0.5])}, method="lbp")


def never_one() -> Program:
    """B is never 1 whatever A is: evidence B=1 is impossible, though no single table says so at a glance."""
    variables = binary("A", "B")
    return Program("never", variables, (Table(Scope((variables["A"],)), np.array([0.3, 0.7])),
                                        Table(Scope((variables["B"],), (variables["A"],)), np.array([[1.0, 0.0],
                                                                                                     [1.0, 0.0]]))))


def test_importance_says_when_every_weight_is_zero():
    with pytest.raises(ApproximationError, match="all 500 samples have weight 0 given B=1.*try method 'gibbs'"):
        ask(never_one(), ["A"], {"B": 1}, method="importance", samples=500, rng=rng())


def test_gibbs_and_lbp_say_when_the_evidence_is_out_of_reach():
    with pytest.raises(ApproximationError, match="no state to start the chains from"):
        ask(never_one(), ["A"], {"B": 1}, method="gibbs", samples=500, rng=rng())
    with pytest.raises(ApproximationError, match="vanished: the evidence is impossible"):
        ask(never_one(), ["A"], {"B": 1}, method="lbp")


@pytest.mark.parametrize("method", METHODS)
def test_evidence_a_known_table_rules_out_is_impossible(method):
    variables = binary("A", "B")
    program = Program("zero", variables, (Table(Scope((variables["A"],)), np.array([1.0, 0.0])),
                                          Table(Scope((variables["B"],), (variables["A"],)),
                                                np.array([[0.5, 0.5], [0.5, 0.5]]))))
    options = {} if method == "lbp" else {"rng": rng(), "samples": 100}
    with pytest.raises(bprog.ImpossibleEvidence):
        ask(program, ["B"], {"A": 1}, method=method, **options)
    with pytest.raises(bprog.ImpossibleEvidence):
        ask(program, ["B"], {"A": 0}, {"A": np.array([0.0, 1.0])}, method=method, **options)  # weight 0 at A=0


def test_lbp_answers_several_variables_only_when_they_share_a_term():
    program = asia_like_tree()
    with pytest.raises(ApproximationError, match="ask them one at a time"):
        ask(program, ["asia", "xray"], {}, method="lbp")
    answer = ask(program, ["lung", "tub", "either"], {"xray": 1}, method="lbp")
    np.testing.assert_allclose(answer.probs, enumerate_answer(program, ["lung", "tub", "either"], {"xray": 1}),
                               rtol=0, atol=1e-9)


# -- LBP is exact on trees ---------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_lbp_is_exact_on_an_asia_like_polytree(seed):
    program = asia_like_tree(seed)
    cases = [("lung", {}), ("asia", {"xray": 0}), ("tub", {"xray": 1, "smoke": 2, "dysp": 0}),
             ("bronc", {"dysp": 1, "either": 0}), ("either", {"asia": 1, "lung": 0}), ("smoke", {"tub": 1, "xray": 1})]
    for target, evidence in cases:
        answer = ask(program, [target], evidence, method="lbp")
        assert answer.converged and answer.change < 1e-10
        np.testing.assert_allclose(answer.probs, enumerate_answer(program, [target], evidence), rtol=0, atol=1e-9)


def test_lbp_with_soft_evidence_is_exact_on_a_tree():
    program = asia_like_tree(1)
    likelihood = {"xray": np.array([0.2, 0.9]), "smoke": np.array([1.0, 0.1, 0.4]), "tub": np.array([0.3, 0.6])}
    virtual, observed = with_virtual_evidence(program, likelihood)
    for target in ("lung", "either", "tub", "asia"):
        answer = ask(program, [target], {"dysp": 1}, likelihood, method="lbp")
        np.testing.assert_allclose(answer.probs, enumerate_answer(virtual, [target], {"dysp": 1, **observed}),
                                   rtol=0, atol=1e-9)


@settings(max_examples=60)
@given(data=st.data())
def test_lbp_is_exact_on_random_polytrees(data):
    program = data.draw(positive_programs(polytree=True))
    search, evidence, likelihood = data.draw(questions(program))
    virtual, observed = with_virtual_evidence(program, likelihood)
    answer = ask(program, search, evidence, likelihood, method="lbp")
    assert answer.converged
    np.testing.assert_allclose(answer.probs, enumerate_answer(virtual, search, {**evidence, **observed}),
                               rtol=0, atol=1e-9)


def test_lbp_reports_when_it_stopped_before_converging():
    """One parallel update on a loop has not settled: converged is False and change is the real last step."""
    variables = binary("A", "B", "C", "D")
    program = program_of(variables, [(("A",), ()), (("B",), ("A",)), (("C",), ("A",)), (("D",), ("B", "C"))], rng(5))
    one = ask(program, ["A"], {"D": 1}, method="lbp", max_iterations=1)
    assert one.converged is False and one.change > 1e-3
    settled = ask(program, ["A"], {"D": 1}, method="lbp")
    assert settled.converged and settled.change < 1e-10
    damped = ask(program, ["A"], {"D": 1}, method="lbp", damping=0.5)
    np.testing.assert_allclose(damped.probs, settled.probs, rtol=0, atol=1e-8)  # damping keeps the fixed point


# -- sampling methods against the oracle -----------------------------------------------------------------------

@pytest.mark.parametrize("method", ["importance", "gibbs"])
@settings(max_examples=40)
@given(data=st.data())
def test_sampling_is_within_a_few_standard_errors_of_enumeration(method, data):
    """Five standard errors plus one sample's weight, on every probability of every drawn question
    (joint searches of up to two variables, hard and soft evidence)."""
    program = data.draw(positive_programs())
    search, evidence, likelihood = data.draw(questions(program, most_search=2))
    virtual, observed = with_virtual_evidence(program, likelihood)
    exact = enumerate_answer(virtual, search, {**evidence, **observed})
    answer = ask(program, search, evidence, likelihood, method=method, samples=4000, rng=rng(7))
    assert answer.probs.shape == exact.shape and answer.stderr.shape == exact.shape
    assert np.isclose(answer.probs.sum(), 1.0)
    assert within(answer, exact, 5.0), (answer.probs, exact, answer.stderr)


def test_importance_without_evidence_has_every_sample_effective():
    program = asia_like_tree()
    answer = ask(program, ["either"], {}, method="importance", samples=3000, rng=rng())
    assert answer.samples == 3000 and answer.effective_samples == pytest.approx(3000)
    p = answer.probs
    np.testing.assert_allclose(answer.stderr, np.sqrt(p * (1 - p) / 3000), rtol=1e-9)  # the binomial error
    assert within(answer, enumerate_answer(program, ["either"], {}), 4.0)


def test_importance_draws_in_chunks_as_it_would_at_once(monkeypatch):
    program = asia_like_tree(2)
    whole = ask(program, ["lung"], {"xray": 1, "dysp": 0}, method="importance", samples=5000, rng=rng(1))
    monkeypatch.setattr(importance_module, "CHUNK_ENTRIES", 8 * 700)  # chunks of 700 rows
    chunked = ask(program, ["lung"], {"xray": 1, "dysp": 0}, method="importance", samples=5000, rng=rng(1))
    exact = enumerate_answer(program, ["lung"], {"xray": 1, "dysp": 0})
    assert within(whole, exact, 4.0) and within(chunked, exact, 4.0)
    assert chunked.effective_samples < 5000 and not np.array_equal(chunked.probs, whole.probs)


def test_weight_sums_rescale_exactly_across_chunks():
    """Sums on a common scale: chunks whose weights differ by e^700 add up as one chunk would."""
    log_w = np.array([-700.0, -699.0, 0.0, 1.0, -2.0])
    index = np.array([0, 1, 1, 0, 2])
    once = importance_module._WeightSums(3)
    once.add(index, log_w)
    parts = importance_module._WeightSums(3)
    for rows in (slice(0, 2), slice(2, 4), slice(4, 5)):
        parts.add(index[rows], log_w[rows])
    for a, b in zip(once.estimate(), parts.estimate()):
        np.testing.assert_allclose(a, b, rtol=1e-12)
    w = np.exp(log_w - 1.0)
    np.testing.assert_allclose(once.estimate()[0], [w[[0, 3]].sum(), w[[1, 2]].sum(), w[4]] / w.sum(), rtol=1e-12)


def test_same_seed_same_answer_and_different_seed_different_answer():
    program = asia_like_tree()
    for method in ("importance", "gibbs"):
        a, b, c = (ask(program, ["lung"], {"xray": 1}, method=method, samples=2000, rng=rng(s)) for s in (4, 4, 5))
        np.testing.assert_array_equal(a.probs, b.probs)
        assert not np.array_equal(a.probs, c.probs)


# -- Gibbs: blocks, colours, chains ---------------------------------------------------------------------------

def test_gibbs_moves_a_joint_left_side_as_one_block():
    """P(A, B) puts all its mass on A = B: one variable at a time could never leave the starting state."""
    a, b, c = Variable("A", (0, 1)), Variable("B", (0, 1)), Variable("C", (0, 1, 2))
    joint = np.array([[0.4, 0.0], [0.0, 0.6]])  # axes A, B
    child = np.array([[0.7, 0.2, 0.1], [0.1, 0.3, 0.6]])  # axes B, C
    program = Program("joint", {"A": a, "B": b, "C": c}, (Table(Scope((a, b)), joint), Table(Scope((c,), (b,)), child)))
    for evidence in ({}, {"C": 1}):
        answer = ask(program, ["A"], evidence, method="gibbs", samples=3000, rng=rng())
        assert within(answer, enumerate_answer(program, ["A"], evidence), 4.0)
        assert 0.05 < answer.probs[0] < 0.95


def test_the_colour_classes_of_a_grid_share_no_factor():
    variables = {f"X{i}_{j}": Variable(f"X{i}_{j}", (0, 1)) for i in range(5) for j in range(5)}
    scopes = [((f"X{i}_{j}",), tuple(f"X{a}_{b}" for a, b in ((i, j - 1), (i - 1, j)) if a >= 0 and b >= 0))
              for i in range(5) for j in range(5)]
    program = program_of(variables, scopes, rng())
    model = build_model(program.variables, program.terms, ["X4_4"], {"X0_0": 1}, {})
    factors = gibbs_module._factors(model)
    blocks = gibbs_module._blocks(model, 1)
    assert sorted(n for b in blocks for n in b) == sorted(model.hidden)
    classes = gibbs_module._colouring(blocks, factors)
    assert 2 <= len(classes) <= 5
    for group in classes:
        for factor in factors:
            assert sum(bool(set(b) & set(factor.names)) for b in group) <= 1


def test_gibbs_blocks_partition_the_hidden_variables_within_their_size():
    program = asia_like_tree()
    model = build_model(program.variables, program.terms, ["lung"], {"xray": 0}, {})
    cards = model.cards
    for most in (1, 4, 16):
        blocks = gibbs_module._blocks(model, most)
        assert sorted(n for b in blocks for n in b) == sorted(model.hidden)
        assert all(np.prod([cards[n] for n in b]) <= max(most, 3) for b in blocks)  # a term alone may be larger
    assert len(gibbs_module._blocks(model, 16)) < len(gibbs_module._blocks(model, 1))


def test_gibbs_reports_its_samples_after_burn_in_and_an_effective_size():
    program = asia_like_tree()
    answer = ask(program, ["asia", "tub"], {"xray": 1}, method="gibbs", samples=2560, rng=rng())
    assert answer.samples == 2560 and answer.method == "gibbs"
    assert answer.effective_samples is not None and answer.effective_samples > 100
    assert within(answer, enumerate_answer(program, ["asia", "tub"], {"xray": 1}), 4.0)


@pytest.mark.parametrize("method", METHODS)
def test_barren_terms_are_left_out_without_changing_the_answer(method):
    program = asia_like_tree()
    model = build_model(program.variables, program.terms, ["lung"], {"smoke": 1}, {})
    assert [f.scope.left[0].name for f in model.terms] == ["smoke", "lung"]
    options = {} if method == "lbp" else {"rng": rng(), "samples": 4000}
    answer = ask(program, ["lung"], {"smoke": 1}, method=method, **options)
    exact = enumerate_answer(program, ["lung"], {"smoke": 1})
    if method == "lbp":
        np.testing.assert_allclose(answer.probs, exact, rtol=0, atol=1e-12)
    else:
        assert within(answer, exact, 4.0)


def test_approximate_takes_the_program_parts_as_given():
    program = asia_like_tree()
    answer = approximate(program.variables, program.terms, ["dysp"], {"bronc": 2}, method="lbp")
    np.testing.assert_allclose(answer.probs, enumerate_answer(program, ["dysp"], {"bronc": 2}), atol=1e-12)
    assert answer.stderr is None and answer.samples is None and answer.method == "lbp"


@pytest.mark.parametrize("method", ["importance", "gibbs"])
def test_soft_evidence_weighs_samples_as_a_virtual_evidence_node_would(method):
    """Likelihoods on a hidden variable, on the searched one and on a known one (a constant there)."""
    program = asia_like_tree(1)
    likelihood = {"xray": np.array([0.2, 0.9]), "lung": np.array([1.0, 0.25]), "dysp": np.array([0.5, 0.1])}
    virtual, observed = with_virtual_evidence(program, likelihood)
    for target in ("lung", "either", "smoke"):
        exact = enumerate_answer(virtual, [target], {"dysp": 1, **observed})
        answer = ask(program, [target], {"dysp": 1}, likelihood, method=method, samples=8000, rng=rng(3))
        assert within(answer, exact, 4.0), (target, answer.probs, exact, answer.stderr)
    without = enumerate_answer(program, ["lung"], {"dysp": 1})
    assert np.abs(enumerate_answer(virtual, ["lung"], {"dysp": 1, **observed}) - without).max() > 0.05


def test_a_search_space_beyond_the_limit_is_refused_before_any_work():
    variables = {f"V{i}": Variable(f"V{i}", (0, 1)) for i in range(17)}
    program = program_of(variables, [((n,), ()) for n in variables], rng())
    with pytest.raises(bprog.QuestionError, match="131,072 joint configurations; approximate methods answer at most"):
        ask(program, list(variables), {}, method="importance", samples=10, rng=rng())
