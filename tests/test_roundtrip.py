"""Saving keeps the source spec's comments and layout, rewrites only what changed, and loads to the same program."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import bprog
import bprog.writing
from bprog.forms import Scope, Table
from bprog.program import Program
from bprog.roundtrip import spec_text
from bprog.variables import Variable
from sameprogram import assert_same_program, spec_comments

ROOT = Path(__file__).resolve().parent.parent

SPEC = """\
# A walker: which way it turns, and where it heads.
# (two lines of header, then a blank line)

program: walker
variables:
  Mode: [walk, turn]       # what it is doing
  Rot: {range: [-1, 1]}
  Dir: {range: [-2, 2], circular: true}
decomposition:
  - P(Mode)                # a prior
  - P(Rot | Mode)
  - P(Dir | Rot)
forms:
  # the prior is written by hand
  P(Mode): {table: [0.5, 0.5]}   # even
  P(Rot | Mode):           # learned from the walker's log
    # a Laplace prior: no turn is ever impossible
    learn: {form: table, prior: laplace}   # settings
  P(Dir | Rot): {learn: {form: gaussian, min_sd: 0.5}}
questions:
  turn: P(Rot | Mode=turn)  # the question the robot asks
# the end
"""



def assert_saved_program(path: Path, program, **load) -> None:
    """The spec at ``path`` loads to ``program``, and to exactly what the same program written afresh loads to."""
    saved = bprog.load(path, **load)
    assert_same_program(saved, program, rtol=1e-15)
    fresh = path.with_name("fresh-" + path.name)
    fresh.write_text(bprog.writing.dump_spec(program))
    assert_same_program(saved, bprog.load(fresh, **load))


def log(rng: np.random.Generator, n: int = 200) -> dict[str, np.ndarray]:
    return {"Mode": rng.choice(["walk", "turn"], n), "Rot": rng.integers(-1, 2, n), "Dir": rng.integers(-2, 3, n)}


@pytest.fixture
def walker(tmp_path: Path) -> Path:
    (tmp_path / "walker.yaml").write_text(SPEC)
    return tmp_path / "walker.yaml"


def test_a_learned_spec_keeps_every_comment_and_loads_to_the_same_program(walker, tmp_path):
    learned = bprog.learn(bprog.load(walker), bprog.Data(log(np.random.default_rng(1)), "logs/walker.csv"))
    out = tmp_path / "elsewhere" / "learned.yaml"
    out.parent.mkdir()
    learned.save(out, header="learned for a test")
    text = out.read_text()
    for comment in spec_comments(SPEC):
        assert comment in text
    assert text.startswith("# learned for a test\n\n# A walker: which way it turns, and where it heads.\n")
    # what did not change is the source's own text, line for line
    assert SPEC[SPEC.index("program:"):SPEC.index("forms:")] in text
    assert "  # the prior is written by hand\n  P(Mode): {table: [0.5, 0.5]}   # even\n" in text
    assert "questions:\n  turn: P(Rot | Mode=turn)  # the question the robot asks\n# the end\n" in text
    # the learned entries: the mark (data as given, records), then the key with its comments, then the numbers
    entry = text[text.index("  # learned (table, prior laplace"):text.index("  # learned (gaussian")]
    assert entry.startswith("  # learned (table, prior laplace, unseen uniform) from logs/walker.csv: 200 rows\n")
    assert "\n  P(Rot | Mode):  # learned from the walker's log\n" \
           "    # a Laplace prior: no turn is ever impossible\n    # settings\n    table:\n" in entry
    assert "learn:" not in text
    assert_saved_program(out, learned)


def test_saved_unchanged_a_spec_is_its_own_text(walker, tmp_path):
    program = bprog.load(walker)
    program.save(tmp_path / "same.yaml")
    assert (tmp_path / "same.yaml").read_text() == SPEC
    assert_saved_program(tmp_path / "same.yaml", program)


def test_relearning_a_saved_spec_replaces_its_mark(walker, tmp_path):
    rng = np.random.default_rng(2)
    first = bprog.learn(bprog.load(walker), bprog.Data(log(rng, 200), "first.csv"))
    first.save(tmp_path / "first.yaml")
    again = bprog.learn(bprog.load(tmp_path / "first.yaml"), bprog.Data(log(rng, 90), "second.csv"),
                        terms=["Rot"])
    again.save(tmp_path / "second.yaml")
    text = (tmp_path / "second.yaml").read_text()
    assert text.count("# learned (table") == 1 and "from second.csv: 90 rows" in text
    assert text.count("# learned (gaussian") == 1 and "from first.csv: 200 rows" in text  # P(Dir | Rot): kept
    for comment in spec_comments(SPEC):
        assert comment in text
    assert_saved_program(tmp_path / "second.yaml", again)


def test_a_template_entry_becomes_one_entry_per_term_and_data_is_named_as_the_spec_names_it(tmp_path):
    (tmp_path / "data").mkdir()
    rng = np.random.default_rng(3)
    rows = [f"{d},{','.join(str(v) for v in rng.integers(0, 10, 3))}" for d in rng.integers(0, 3, 60)]
    (tmp_path / "data" / "s.csv").write_text("D,S0,S1,S2\n" + "\n".join(rows) + "\n")
    spec = ("variables:\n  D: {range: [0, 2]}\n  S: {range: [0, 9], count: 3}   # three sensors\n"
            "decomposition:\n  - P(D)\n  - P(S[i] | D) for i in 0..2\n"
            "forms:\n  P(D): uniform\n  P(S[i] | D):   # one gaussian per sensor\n"
            "    learn: {form: gaussian, data: data/s.csv, min_sd: 1}\n")
    (tmp_path / "sensors.yaml").write_text(spec)
    program = bprog.load(tmp_path / "sensors.yaml")  # learned as it loads, from the file the spec names
    out = tmp_path / "saved" / "sensors.yaml"
    out.parent.mkdir()
    program.save(out)
    text = out.read_text()
    assert text.startswith("program: sensors\nvariables:\n  D: {range: [0, 2]}\n  S: {range: [0, 9], count: 3}   "
                           "# three sensors\ndecomposition:\n  - P(D)\n  - P(S[i] | D) for i in 0..2\n")
    for i in range(3):
        mark = text.index(f"  # learned (gaussian, min_sd S{i} 1, unseen uniform) from data/s.csv: 60 rows\n")
        assert re.match(r"(  #.*\n)+  P\(S%d \| D\):" % i, text[mark:])  # the mark, then the term's own key
    assert text.count("# one gaussian per sensor") == 1
    assert str(tmp_path) not in text  # no path the user did not write
    assert_saved_program(out, program)


def test_a_changed_name_or_question_rewrites_that_section_only(walker, tmp_path):
    program = bprog.load(walker)
    renamed = replace(program, name="strider", questions={"turn": "P(Rot | Mode=walk)"})
    renamed.save(tmp_path / "renamed.yaml")
    text = (tmp_path / "renamed.yaml").read_text()
    assert "\nprogram: strider\n" in text and "  turn: P(Rot | Mode=walk)" in text
    assert "# the question the robot asks" in text  # kept, under the rewritten key
    assert SPEC[SPEC.index("variables:"):SPEC.index("questions:")] in text
    assert_saved_program(tmp_path / "renamed.yaml", renamed)


def test_a_spec_without_a_program_key_gets_one(tmp_path):
    (tmp_path / "coin.yaml").write_text("variables: {C: [h, t]}\ndecomposition: [P(C)]\nforms: {P(C): uniform}\n")
    program = bprog.load(tmp_path / "coin.yaml")
    program.save(tmp_path / "other.yaml")
    assert (tmp_path / "other.yaml").read_text() == "program: coin\n" + (tmp_path / "coin.yaml").read_text()
    assert bprog.load(tmp_path / "other.yaml").name == "coin"


def test_a_program_built_in_python_saves_afresh_with_each_term_on_one_line(tmp_path):
    causes = [Variable(name, ("no", "yes")) for name in ("Influenza", "CommonCold", "Coronavirus", "Measles",
                                                          "Whooping_cough_of_the_long_kind", "Bronchitis_chronic")]
    cough = Variable("Cough", ("no", "yes"))
    terms = [Table(Scope((c,)), np.array([0.9, 0.1])) for c in causes]
    probs = np.random.default_rng(4).dirichlet([1, 1], size=(2,) * len(causes))
    terms.append(Table(Scope((cough,), tuple(causes)), probs))
    program = Program("clinic", {v.name: v for v in causes + [cough]}, tuple(terms),
                      {"why": "P(Influenza CommonCold Coronavirus Measles | Cough=yes Bronchitis_chronic=no)"})
    program.save(tmp_path / "clinic.yaml")
    text = (tmp_path / "clinic.yaml").read_text()
    long_term = terms[-1].scope.text()
    assert len(long_term) > 100
    assert f"\n  - {long_term}\n" in text and f"\n  {long_term}:\n" in text
    assert "\n  why: P(Influenza CommonCold Coronavirus Measles | Cough=yes Bronchitis_chronic=no)\n" in text
    assert spec_text(program) == bprog.writing.dump_spec(program)  # no source: written afresh
    assert_saved_program(tmp_path / "clinic.yaml", program)


REFUSED = {"specs/examples/maps/deaf.yaml"}  # the example of a map the reader refuses (docs/operators.md)
EXAMPLES = sorted({str(p.relative_to(ROOT)) for p in [*ROOT.glob("specs/examples/*.yaml"),
                                                       *ROOT.glob("specs/examples/maps/*.yaml"),
                                                       *ROOT.glob("specs/koala/*.yaml")]} - REFUSED)


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_example_specs_save_and_load_to_the_same_program(name, tmp_path):
    program = bprog.load(ROOT / name)
    program.save(tmp_path / "saved.yaml")
    text = (tmp_path / "saved.yaml").read_text()
    source = (ROOT / name).read_text()
    if program.layout is not None:  # read section by section: every comment kept
        for comment in spec_comments(source):
            assert comment in text
    assert_saved_program(tmp_path / "saved.yaml", program, allow_paths=[ROOT / "specs"])  # sub-maps: real paths


def test_a_flow_forms_section_with_a_changed_form_is_rewritten_whole_in_the_source_line_ending(tmp_path):
    source = ("variables: {A: [x, y], B: [u, v]}  # two\r\ndecomposition: [P(A), P(B | A)]\r\n"
              "forms: {P(A): uniform, P(B | A): {learn: {form: table}}}  # one line\r\nquestions: {q: P(B | A=x)}")
    (tmp_path / "flow.yaml").write_bytes(source.encode())
    learned = bprog.learn(bprog.load(tmp_path / "flow.yaml"), {"A": ["x", "y", "x"], "B": ["u", "v", "v"]})
    learned.save(tmp_path / "saved.yaml", header="saved")
    text = (tmp_path / "saved.yaml").read_bytes().decode()
    assert text == ("# saved\r\n\r\nprogram: flow\r\nvariables: {A: [x, y], B: [u, v]}  # two\r\n"
                    "decomposition: [P(A), P(B | A)]\r\nforms:  # one line\r\n  P(A): uniform\r\n"
                    "  # learned (table, prior laplace, unseen uniform) from <data>: 3 rows\r\n"
                    "  # samples per cell, over A = x, y: 2 1\r\n"
                    '  P(B | A): {table: {x: [0.5, 0.5], "y": [0.3333333333333333, 0.6666666666666666]}}\r\n'
                    "questions: {q: P(B | A=x)}\r\n")  # (1+1)/(2+2) twice; (0+1)/(1+2), (1+1)/(1+2)
    assert_saved_program(tmp_path / "saved.yaml", learned)


def test_a_form_naming_a_file_is_saved_with_its_real_path_and_keeps_its_comment(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "other.yaml").write_text("variables: {A: [x, y]}\ndecomposition: [P(A)]\n"
                                                 "forms: {P(A): {table: [0.3, 0.7]}}\n")
    (tmp_path / "main.yaml").write_text("variables:\n  A: [x, y]\ndecomposition:\n  - P(A)\nforms:\n"
                                        "  P(A):   # from the other map\n"
                                        "    question: {spec: sub/other.yaml, ask: P(A)}\n")
    program = bprog.load(tmp_path / "main.yaml")
    (tmp_path / "out").mkdir()
    program.save(tmp_path / "out" / "main.yaml")  # elsewhere: sub/other.yaml would not be found from there
    text = (tmp_path / "out" / "main.yaml").read_text()
    real = (tmp_path / "sub" / "other.yaml").resolve()
    assert f"  P(A):  # from the other map\n    question: {{spec: {real}, ask: P(A)}}\n" in text
    assert_saved_program(tmp_path / "out" / "main.yaml", program, allow_paths=[tmp_path])


def test_a_source_with_an_unusual_line_break_is_written_afresh(tmp_path):
    (tmp_path / "odd.yaml").write_text("variables: {C: [h, t]}   # heads\u2028# or tails\n"
                                       "decomposition: [P(C)]\nforms: {P(C): {table: [0.5, 0.5]}}\n")
    program = bprog.load(tmp_path / "odd.yaml")
    program.save(tmp_path / "saved.yaml")
    assert (tmp_path / "saved.yaml").read_text() == bprog.writing.dump_spec(program)
    assert_saved_program(tmp_path / "saved.yaml", program)
