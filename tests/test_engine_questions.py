"""The engine's question modes on hand-made programs: best, sampling, soft evidence, the memory budget,
circular answers. Expected values are written as arithmetic; the property tests cover random programs."""

from __future__ import annotations

import math

import numpy as np
import pytest

import bprog
from bprog.engine.budget import MemoryBudgetError, parse_memory
from bprog.engine.semiring import MAX
from bprog.syntax import abbreviated
from conftest import SPECS, run_cli

EX = SPECS / "examples"


@pytest.fixture(scope="module")
def sprinkler():
    return bprog.load(EX / "sprinkler.yaml")


def independent(count: int, card: int, p_first: float) -> bprog.Program:
    """``count`` independent variables of ``card`` values; value 0 has probability ``p_first``."""
    rest = (1 - p_first) / (card - 1)
    row = ", ".join([str(p_first)] + [repr(rest)] * (card - 1))
    text = (f"variables:\n  X: {{range: [0, {card - 1}], count: {count}}}\n"
            f"decomposition: ['P(X[i]) for i in 0..{count - 1}']\n"
            f"forms:\n  'P(X[i]) for i in 0..{count - 1}': {{table: [{row}]}}\n")
    return bprog.read_spec(text)


# -- best ---------------------------------------------------------------------------------------------
def test_best_sums_free_variables_before_maximising(sprinkler):
    # P(Rain, Sprinkler | Wet=wet) (see test_engine_golden): yes/no 0.570 beats no/yes 0.292 and yes/yes 0.138.
    rain_wet = 0.5 * 0.2 * (0.5 * 0.9 + 0.5 * 0.99) + 0.5 * 0.8 * (0.9 * 0.9 + 0.1 * 0.99)
    dry_wet = 0.5 * 0.8 * (0.5 * 0.0 + 0.5 * 0.9) + 0.5 * 0.2 * (0.9 * 0.0 + 0.1 * 0.9)
    yes_no = 0.5 * 0.2 * 0.5 * 0.9 + 0.5 * 0.8 * 0.9 * 0.9  # Rain=yes Sprinkler=no, Wet=wet, Cloudy summed
    best = sprinkler.question(["Rain", "Sprinkler"], ["Wet"], tabulate=False).best(Wet="wet")
    assert best.values == {"Rain": "yes", "Sprinkler": "no"}
    assert best.p == pytest.approx(yes_no / (rain_wet + dry_wet), rel=1e-12)
    assert best.to_json() == {"search": ["Rain", "Sprinkler"], "known": {"Wet": "wet"},
                              "best": {"Rain": "yes", "Sprinkler": "no"}, "p": best.p}
    # marginal MAP differs from the MPE's projection: with Cloudy searched too the best Rain may change
    mpe = sprinkler.question(["Cloudy", "Rain", "Sprinkler"], ["Wet"]).best(Wet="wet")
    assert mpe.values == {"Cloudy": "yes", "Rain": "yes", "Sprinkler": "no"}
    assert mpe.p == pytest.approx(0.5 * 0.8 * 0.9 * 0.9 / (rain_wet + dry_wet), rel=1e-12)


def test_best_of_forty_variables_never_builds_their_joint():
    prog = independent(40, 2, 0.7)
    q = prog.question([f"X{i}" for i in range(40)])
    best = q.best()
    assert set(best.values.values()) == {0}
    assert best.log_p == pytest.approx(40 * math.log(0.7), rel=1e-12)
    assert q._compiler.compiled(MAX).plan.largest == 2  # each variable maxed out alone
    with pytest.raises(MemoryBudgetError, match=r"1,099,511,627,776 entries .* over the memory budget of 2 GiB, "
                                                 r"for P\(X0 X1 X2 and 37 more\); ask for the most probable values instead"):
        q()


def test_impossible_evidence_is_refused_by_best_and_sample(sprinkler):
    q = sprinkler.question(["Cloudy"], ["Wet", "Sprinkler", "Rain"])
    with pytest.raises(bprog.ImpossibleEvidence, match="Wet=wet Sprinkler=no Rain=no"):
        q.best(Wet="wet", Sprinkler="no", Rain="no")
    with pytest.raises(bprog.ImpossibleEvidence):
        q.sample(5, np.random.default_rng(0), Wet="wet", Sprinkler="no", Rain="no")


# -- sampling ---------------------------------------------------------------------------------------------
def test_sample_checks_its_generator_and_count(sprinkler):
    q = sprinkler.question(["Rain"], ["Wet"])
    with pytest.raises(bprog.BprogError, match=r"rng=numpy.random.default_rng\(seed\)"):
        q.sample(3, 0, Wet="wet")
    with pytest.raises(bprog.BprogError, match=r"rng=numpy.random.default_rng\(seed\)"):
        sprinkler.sample(3, np.random.RandomState(0))
    for bad in (-1, 2.5, True, 10**9):
        with pytest.raises(bprog.BprogError, match="whole number from 0 to 10,000,000"):
            q.sample(bad, np.random.default_rng(0), Wet="wet")


def test_zero_draws_are_empty_arrays_of_the_dtype_of_any_other_draws(sprinkler):
    dice = bprog.load(EX / "dice.yaml")  # numeric values (A, B, Sum) and labels (Double)
    cases = [
        (lambda n: sprinkler.question(["Rain", "Sprinkler"], ["Wet"]).sample(n, np.random.default_rng(0), Wet="wet"),
         {"Rain", "Sprinkler"}),
        (lambda n: sprinkler.question(["Rain"], ["Wet"]).sample(n, np.random.default_rng(0), {"Cloudy": [0.2, 0.8]},
                                                                 Wet="wet"), {"Rain"}),
        (lambda n: dice.question(["A", "Double"], ["Sum"]).sample(n, np.random.default_rng(0), Sum=7), {"A", "Double"}),
        (lambda n: dice.sample(n, np.random.default_rng(0)), {"A", "B", "Sum", "Double"}),
        (lambda n: sprinkler.sample(n, np.random.default_rng(0)), set(sprinkler.variables)),
    ]
    for draw, names in cases:
        none, some = draw(0), draw(3)
        assert set(none) == set(some) == names
        for name in names:
            assert none[name].shape == (0,) and some[name].shape == (3,)
            assert none[name].dtype == some[name].dtype
    assert dice.ask("P(A | Sum=7)").draw(np.random.default_rng(0), 0) == []


def test_the_same_seed_draws_the_same_values(sprinkler):
    q = sprinkler.question(["Rain", "Cloudy"], ["Wet"])
    a = q.sample(50, np.random.default_rng(3), Wet="wet")
    b = q.sample(50, np.random.default_rng(3), Wet="wet")
    assert all(np.array_equal(a[n], b[n]) for n in a)
    assert set(a["Rain"]) <= {"yes", "no"}
    whole = sprinkler.sample(20, np.random.default_rng(4))
    assert set(whole) == {"Cloudy", "Sprinkler", "Rain", "Wet"} and all(len(v) == 20 for v in whole.values())


def test_samples_of_forty_variables_never_build_their_joint():
    prog = independent(40, 3, 0.5)
    drawn = prog.question([f"X{i}" for i in range(40)]).sample(20000, np.random.default_rng(0))
    freq = np.mean([np.mean(drawn[f"X{i}"] == 0) for i in range(40)])
    assert freq == pytest.approx(0.5, abs=5 * math.sqrt(0.25 / (20000 * 40)))


# -- soft evidence ----------------------------------------------------------------------------------------
def test_soft_evidence_weighs_the_joint(sprinkler):
    # likelihood on Cloudy: weight 0.9 for yes, 0.1 for no; answer proportional to sum_C w(C) P(Rain, C, Wet=wet)
    def joint(rain: str, cloudy: str) -> float:
        pc = 0.5
        pr = {"yes": {"yes": 0.8, "no": 0.2}, "no": {"yes": 0.2, "no": 0.8}}[cloudy][rain]
        ps = {"yes": 0.1, "no": 0.5}[cloudy]
        wet = {("yes", "yes"): 0.99, ("yes", "no"): 0.9, ("no", "yes"): 0.9, ("no", "no"): 0.0}
        return pc * pr * (ps * wet[("yes", rain)] + (1 - ps) * wet[("no", rain)])
    w = {"yes": 0.9, "no": 0.1}
    weighted = {r: sum(w[c] * joint(r, c) for c in w) for r in ("no", "yes")}
    answer = sprinkler.ask("P(Rain | Wet=wet)", likelihood={"Cloudy": w})
    assert answer["yes"] == pytest.approx(weighted["yes"] / sum(weighted.values()), rel=1e-12)
    # the same as a weight vector, and on a batch (one weight row per evidence row)
    q = sprinkler.question(["Rain"], ["Wet"])
    assert q(Wet="wet", likelihood={"Cloudy": [0.1, 0.9]})["yes"] == pytest.approx(answer["yes"], rel=1e-12)
    rows = q.batch({"Wet": ["wet", "wet"]}, likelihood={"Cloudy": np.array([[0.5, 0.5], [0.1, 0.9]])})
    assert rows[1, 1] == pytest.approx(answer["yes"], rel=1e-12)
    assert rows[0, 1] == pytest.approx(q(Wet="wet")["yes"], rel=1e-12)  # equal weights change nothing


@pytest.mark.parametrize("weights,message", [
    ({"yes": -0.1, "no": 1}, "finite and non-negative"),
    ({"yes": float("nan")}, "finite and non-negative"),
    ({"yes": 0, "no": 0}, "the weights are all zero"),
    ({"maybe": 1.0}, "'maybe' is not a value of Cloudy"),
    ([1.0, 2.0, 3.0], "expected 2 weights"),
    ({"yes": "much"}, "a weight must be a number"),
])
def test_bad_soft_evidence_is_named(sprinkler, weights, message):
    with pytest.raises(bprog.EvidenceError, match=message):
        sprinkler.ask("P(Rain | Wet=wet)", likelihood={"Cloudy": weights})


def test_a_variable_is_hard_or_soft_evidence_not_both(sprinkler):
    with pytest.raises(bprog.EvidenceError, match="Wet is hard evidence in P\\(Rain \\| Wet\\)"):
        sprinkler.ask("P(Rain | Wet=wet)", likelihood={"Wet": {"wet": 1.0}})


# -- the memory budget -------------------------------------------------------------------------------------
def test_an_answer_over_the_budget_is_refused_before_any_work():
    prog = independent(4, 1000, 0.5)
    with pytest.raises(MemoryBudgetError) as info:
        prog.ask("P(X0 X1 X2 X3)")
    assert str(info.value).startswith("a table of 1,000,000,000,000 entries (21.8 TiB with working copies) is over "
                                      "the memory budget of 2 GiB, for P(X0 X1 X2 X3); ")
    assert "\n" not in str(info.value)
    assert prog.question(["X0", "X1", "X2", "X3"]).best().values == {f"X{i}": 0 for i in range(4)}


def test_a_refused_question_on_many_variables_says_the_size_and_the_limit_first_and_abbreviates_itself(
        write_spec, capsys):
    # As P(<40 variables of munin>) was: 45 long names, two values each; the answer table has 2^40 entries.
    names = [f"R_LNLW_MEDD2_DISP_WD_{i:02}" for i in range(45)]
    spec = write_spec("variables:\n" + "".join(f"  {n}: [no, yes]\n" for n in names)
                      + f"decomposition: [{', '.join(f'P({n})' for n in names)}]\n"
                      + "forms:\n" + "".join(f"  P({n}): uniform\n" for n in names))
    first = "R_LNLW_MEDD2_DISP_WD_00 R_LNLW_MEDD2_DISP_WD_01 R_LNLW_MEDD2_DISP_WD_02"
    expected = (f"a table of 1,099,511,627,776 entries (24 TiB with working copies) is over the memory budget of "
                f"2 GiB, for P({first} and 37 more); ask for the most probable values instead (best / --best), "
                f"fewer or smaller search variables, an approximate method (method= / --method), or a larger memory "
                f"budget (memory= / --memory)")
    program = bprog.load(spec)
    with pytest.raises(MemoryBudgetError) as info:
        program.ask(f"P({' '.join(names[:40])})")
    assert str(info.value) == expected  # whole: the advice is not cut off
    assert run_cli(capsys, "ask", str(spec), f"P({' '.join(names[:40])})") == (2, "", f"bprog: {expected}\n")
    # Known variables without values: the whole table of 2^45 entries, its 32 Known configurations named short too
    known = "R_LNLW_MEDD2_DISP_WD_40 R_LNLW_MEDD2_DISP_WD_41 R_LNLW_MEDD2_DISP_WD_42 and 2 more"
    with pytest.raises(MemoryBudgetError) as info:
        program.ask(f"P({' '.join(names[:40])} | {' '.join(names[40:])})")
    assert str(info.value) == (f"a table of 35,184,372,088,832 entries (768 TiB with working copies) is over the "
                               f"memory budget of 2 GiB, for P({first} and 37 more | {known}) for all 32 "
                               f"configurations of {known}; give values for more of the Known variables")
    four = "P(R_LNLW_MEDD2_DISP_WD_00 R_LNLW_MEDD2_DISP_WD_01 R_LNLW_MEDD2_DISP_WD_02 R_LNLW_MEDD2_DISP_WD_03)"
    assert abbreviated(f"10 draws of {four}") == f"10 draws of {four}"  # "and 1 more" would be no shorter


def test_the_budget_is_set_on_load_and_per_question():
    prog = bprog.load(EX / "sprinkler.yaml", memory="1M")
    assert prog.memory == 1024**2
    assert prog.question(["Rain"], ["Wet"]).memory == 1024**2
    assert prog.question(["Rain"], ["Wet"], memory="3G").memory == 3 * 1024**3
    big = independent(2, 1000, 0.5)
    with pytest.raises(MemoryBudgetError, match="over the memory budget of 1 MiB"):
        bprog.program.with_memory(big, "1M").ask("P(X0 X1)")  # 10^6 entries * 24 bytes
    assert bprog.program.with_memory(big, "64M").ask("P(X0 X1)").probs.shape == (1000, 1000)


@pytest.mark.parametrize("text,expected", [("512M", 512 * 1024**2), ("2G", 2 * 1024**3), ("1.5GiB", 1.5 * 1024**3),
                                           ("800MB", 800 * 1000**2), (2**30, 2**30), (None, 2 * 1024**3)])
def test_memory_sizes(text, expected):
    assert parse_memory(text) == expected


@pytest.mark.parametrize("text", ["lots", "12Q", "-5M", "0.1K", True])
def test_bad_memory_sizes_are_named(text):
    with pytest.raises(MemoryBudgetError, match="memory:"):
        parse_memory(text)


def test_a_batch_over_the_budget_runs_in_chunks_with_the_same_answers(sprinkler):
    rows = {"Wet": ["wet", "dry"] * 50000}
    whole = sprinkler.question(["Rain"], ["Wet"], tabulate=False).batch(rows)
    chunked = bprog.program.with_memory(sprinkler, "1M").question(["Rain"], ["Wet"], tabulate=False)
    assert chunked.memory // (3 * 8 * chunked.plan.largest) < 100000  # the budget forces several chunks
    np.testing.assert_array_equal(chunked.batch(rows), whole)


# -- circular answers ----------------------------------------------------------------------------------------
def direction(probs: dict[int, float]) -> bprog.Distribution:
    var = bprog.Variable("Dir", tuple(range(-5, 7)), circular=True)
    p = np.zeros(12)
    for value, w in probs.items():
        p[value + 5] = w
    return bprog.Distribution((var,), p)


def test_the_circular_mean_of_a_symmetric_posterior_is_its_centre():
    assert direction({0: 0.5, -1: 0.25, 1: 0.25}).expectation() == pytest.approx(0.0, abs=1e-12)
    assert direction({6: 0.4, -5: 0.4, 5: 0.1, -4: 0.1}).expectation() == pytest.approx(-5.5, abs=1e-9)
    assert direction({6: 0.5, -5: 0.5}).expectation() == pytest.approx(-5.5, abs=1e-9)  # not 0.5, the linear mean
    assert direction({3: 1.0}).expectation() == pytest.approx(3.0, abs=1e-12)
    # a compass of 12 sectors symmetric about 0 (the case): linear mean 4.005 would be 120 degrees off
    spread = {v: math.exp(-abs(v) / 2) for v in range(-5, 7) if abs(v) < 6}
    total = sum(spread.values())
    assert direction({v: w / total for v, w in spread.items()}).expectation() == pytest.approx(0.0, abs=1e-12)


def test_circular_spread_is_one_minus_the_resultant_length():
    assert direction({2: 1.0}).circular_spread() == pytest.approx(0.0, abs=1e-12)
    # two values 30 degrees apart, equal weights: resultant length cos(15 degrees)
    assert direction({0: 0.5, 1: 0.5}).circular_spread() == pytest.approx(1 - math.cos(math.pi / 12), abs=1e-12)
    assert direction({0: 0.5, 6: 0.5}).circular_spread() == pytest.approx(1.0, abs=1e-12)  # opposite: no direction
    with pytest.raises(bprog.BprogError, match="not circular"):
        bprog.Distribution((bprog.Variable("N", (0, 1)),), np.array([0.5, 0.5])).circular_spread()


# -- approximate answers through the public API --------------------------------------------------------
def test_approximate_answers_say_how_good_they_are(sprinkler):
    exact = sprinkler.ask("P(Rain | Wet=wet)")
    for method in ("importance", "gibbs"):
        answer = sprinkler.ask("P(Rain | Wet=wet)", method=method, samples=20000, rng=np.random.default_rng(1))
        assert answer.method == method and answer.stderr.shape == answer.probs.shape
        assert (np.abs(answer.probs - exact.probs) <= 4 * answer.stderr + 1e-4).all(), method
        assert answer.to_json()["method"] == method and "stderr" in answer.to_json()["rows"][0]
        assert answer.quality().startswith(f"{method}: largest standard error")
    lbp = sprinkler.ask("P(Rain | Wet=wet)", method="lbp")
    assert lbp.converged is True and lbp.change < 1e-9 and lbp.stderr is None
    assert lbp.to_json()["converged"] is True
    # the sprinkler has a loop (Cloudy -> Rain, Sprinkler -> Wet): LBP is close, not exact
    assert 0.0 < abs(lbp["yes"] - exact["yes"]) < 0.1
    with pytest.raises(bprog.BprogError, match="rng"):
        sprinkler.ask("P(Rain | Wet=wet)", method="gibbs")
    with pytest.raises(bprog.ImpossibleEvidence, match="Wet=wet Sprinkler=no Rain=no"):
        sprinkler.ask("P(Cloudy | Wet=wet Sprinkler=no Rain=no)", method="importance", rng=np.random.default_rng(0))
    assert exact.method == "exact" and exact.quality() == ""


# -- the memo of compiled questions -------------------------------------------------------------------
def test_a_program_keeps_a_bounded_memo_of_compiled_questions():
    from bprog.program import CompiledQuestions

    program = bprog.load(EX / "sprinkler.yaml")
    first = program.question(["Rain"], ["Wet"])
    assert program.question(["Rain"], ["Wet"]) is first  # compiled once
    memo = CompiledQuestions(size=2)
    made = []

    def compile_as(name):
        return lambda: made.append(name) or name

    assert memo.get(("a",), compile_as("a")) == "a" and memo.get(("b",), compile_as("b")) == "b"
    memo.get(("a",), compile_as("a"))  # a is now the most recently used
    memo.get(("c",), compile_as("c"))  # so b goes
    assert len(memo) == 2 and made == ["a", "b", "c"]
    memo.get(("a",), compile_as("a"))
    memo.get(("b",), compile_as("b"))  # compiled again
    assert made == ["a", "b", "c", "b"]
    with pytest.raises(ValueError, match="needs room for one"):
        CompiledQuestions(size=0)


def test_a_program_built_from_another_does_not_share_its_compiled_questions():
    from dataclasses import replace

    program = bprog.load(EX / "sprinkler.yaml")
    asked = program.question(["Rain"], ["Wet"])
    other = replace(program, questions={})
    assert other.question(["Rain"], ["Wet"]) is not asked
    assert other.question(["Rain"], ["Wet"]).program is other
