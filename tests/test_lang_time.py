"""Time templates: a slice of location, action and perception, unrolled on load, is the program the same model
written with families and for-clauses; its questions answer as the brute-force oracle; bprog check shows the size."""

from __future__ import annotations

import numpy as np
import pytest

import bprog
from bprog.engine.oracle import enumerate_answer

from conftest import run_cli

MOVE = """table:
      0: {-1: [0.1, 0.1, 0.8], 1: [0.1, 0.8, 0.1]}
      1: {-1: [0.8, 0.1, 0.1], 1: [0.1, 0.1, 0.8]}
      2: {-1: [0.1, 0.8, 0.1], 1: [0.8, 0.1, 0.1]}"""
SEE = "{table: {0: [0.9, 0.1], 1: [0.5, 0.5], 2: [0.2, 0.8]}}"
SLICE = f"""constants: {{T: 4}}
time:
  steps: T
  variables:
    Loc: {{range: [0, 2], circular: true}}
    Act: {{values: [-1, 1]}}
    Per: [dark, light]
  initial:
    - P(Loc[t])
    - P(Act[t])
    - P(Per[t] | Loc[t])
  transition:
    - P(Act[t])
    - P(Loc[t] | Loc[t-1] Act[t-1])
    - P(Per[t] | Loc[t])
variables:
  Goal: [stay, leave]
decomposition:
  - P(Goal | Loc[T-1])
forms:
  P(Loc[t]): {{table: [0.6, 0.3, 0.1]}}
  P(Act[t]): {{table: [0.4, 0.6]}}
  P(Per[t] | Loc[t]): {SEE}
  P(Loc[t] | Loc[t-1] Act[t-1]):
    {MOVE}
  P(Goal | Loc[T-1]): {{table: {{0: [0.7, 0.3], 1: [0.5, 0.5], 2: [0.1, 0.9]}}}}
"""
FAMILIES = f"""constants: {{T: 4}}
variables:
  Goal: [stay, leave]
  Loc: {{range: [0, 2], circular: true, count: T}}
  Act: {{values: [-1, 1], count: T}}
  Per: {{labels: [dark, light], count: T}}
decomposition:
  - P(Goal | Loc[T-1])
  - P(Loc[0])
  - P(Act[i]) for i in 0..T-1
  - P(Per[i] | Loc[i]) for i in 0..T-1
  - P(Loc[i] | Loc[i-1] Act[i-1]) for i in 1..T-1
forms:
  P(Loc[0]): {{table: [0.6, 0.3, 0.1]}}
  P(Act[i]): {{table: [0.4, 0.6]}}
  P(Per[i] | Loc[i]): {SEE}
  P(Loc[i] | Loc[i-1] Act[i-1]):
    {MOVE}
  P(Goal | Loc[T-1]): {{table: {{0: [0.7, 0.3], 1: [0.5, 0.5], 2: [0.1, 0.9]}}}}
"""


def by_name(program: bprog.Program) -> dict[str, tuple[str, np.ndarray]]:
    return {t.scope.left[0].name: (t.scope.text(), t.log_table) for t in program.terms}


def test_the_unrolled_template_is_the_program_written_with_families():
    unrolled, written = bprog.read_spec(SLICE, "slice.yaml"), bprog.read_spec(FAMILIES, "families.yaml")
    assert sorted(unrolled.variables) == sorted(written.variables) and len(unrolled.variables) == 3 * 4 + 1
    assert all(unrolled.variables[n] == written.variables[n] for n in written.variables)
    mine, theirs = by_name(unrolled), by_name(written)
    assert sorted(mine) == sorted(theirs)
    for name, (text, table) in theirs.items():
        assert mine[name][0] == text
        assert np.array_equal(mine[name][1], table), name
    assert unrolled.term_for("Loc2").scope.text() == "P(Loc2 | Loc1 Act1)"


@pytest.mark.parametrize("search,evidence", [
    (["Loc3"], {"Per0": "dark", "Act0": 1, "Per1": "light", "Act1": -1, "Per2": "light", "Per3": "dark"}),
    (["Loc0", "Goal"], {"Per1": "dark", "Act2": 1, "Per3": "light"}),
    (["Act1"], {"Loc0": 2, "Loc2": 0, "Goal": "leave"}),
])
def test_questions_on_the_unrolled_template_answer_as_the_oracle(search, evidence):
    prog = bprog.read_spec(SLICE, "slice.yaml")
    got = prog.question(search, list(evidence), tabulate=False)(**evidence).probs
    assert np.allclose(got.reshape(-1), enumerate_answer(prog, search, evidence).reshape(-1), rtol=0, atol=1e-12)


def test_a_key_naming_one_step_overrides_the_slice_there():
    prog = bprog.read_spec(SLICE + "  P(Per[0] | Loc[0]): uniform\n", "slice.yaml")
    assert np.allclose(np.exp(prog.term_for("Per0").log_table), 0.5)
    assert np.allclose(np.exp(prog.term_for("Per1").log_table), [[0.9, 0.5, 0.2], [0.1, 0.5, 0.8]])


def test_one_step_has_no_transition():
    prog = bprog.read_spec(SLICE.replace("{T: 4}", "{T: 1}"), "slice.yaml")
    assert [t.scope.text() for t in prog.terms] == ["P(Goal | Loc0)", "P(Loc0)", "P(Act0)", "P(Per0 | Loc0)"]


def test_check_shows_the_unrolled_size(write_spec, capsys):
    spec = write_spec(SLICE)
    status, out, err = run_cli(capsys, "check", str(spec))
    assert (status, err) == (0, "")
    assert out.splitlines()[1] == ("  13 variables: Goal, Loc0, Loc1, Loc2, Loc3, Act0, Act1, Act2, Act3, Per0, Per1, "
                                   "Per2, Per3")
    assert out.splitlines()[-1] == ("  time: 4 steps of Loc, Act, Per, 3 initial and 3 transition terms, unrolled to "
                                    "13 variables and 13 terms")


def test_a_learner_learns_each_step_of_the_unrolled_template_from_its_own_columns():
    # laplace prior: P(Per=v | Loc=l) = (count(l, v) + 1) / (count(l) + 2), for each step's own columns
    learnable = SLICE.replace(f"P(Per[t] | Loc[t]): {SEE}", "P(Per[t] | Loc[t]): {learn: {form: table}}")
    prog = bprog.read_spec(learnable, "slice.yaml")
    data = bprog.read_spec(SLICE, "slice.yaml").sample(400, np.random.default_rng(7))
    learned = bprog.learn(prog, data)
    for t in (0, 2, 3):
        loc, per = data[f"Loc{t}"], data[f"Per{t}"]
        table = np.exp(learned.term_for(f"Per{t}").log_table)  # axes: Per_t, Loc_t
        for column, l in enumerate((0, 1, 2)):
            light = np.sum((loc == l) & (per == "light"))
            assert table[1, column] == pytest.approx((light + 1) / (np.sum(loc == l) + 2), abs=1e-12)
