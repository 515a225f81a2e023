"""What the command line and Python can do, the REPL can too: learn, superpose with renaming, pictures.

Each script runs in a folder holding copies of specs/examples/maps, as a user's REPL would in theirs.
"""

from __future__ import annotations

import csv
import io
import shutil
from collections import Counter
from pathlib import Path

import pytest

import bprog
from bprog.drawing import program_picture
from bprog.engine.oracle import enumerate_answer
from bprog.repl import Options, Session, Streams, default_table, run_lines

from conftest import SPECS
from test_learn_cli import SPEC as WALKER  # P(Mode) learned with the default prior, P(Rot | Mode) with none

MAPS = SPECS / "examples" / "maps"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def maps(tmp_path, monkeypatch):
    for path in MAPS.iterdir():
        shutil.copy(path, tmp_path)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def repl(*lines: str, session: Session | None = None) -> tuple[Session, list[str], list[str]]:
    """Run a script; the session after it, and the lines of stdout and of stderr."""
    session = session or Session(options=Options())
    out, err = io.StringIO(), io.StringIO()
    run_lines(session, default_table(), [line + "\n" for line in lines], Streams(out, err))
    return session, out.getvalue().splitlines(), err.getvalue().splitlines()


def test_learn_from_a_csv_fills_an_abstractions_prediction_term_as_laplace_counts(maps):
    session, out, err = repl("load obstacle.yaml", "load wall.yaml", "abstract obstacle wall as places",
                             "learn Place_next from transitions.csv")
    assert err == []
    with open("transitions.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert out[-1] == f"learned P(Place_next | Behaviour Place) (table, prior laplace, unseen uniform): " \
                      f"{len(rows)} rows, 4 cells"
    counts = Counter((r["Place"], r["Behaviour"], r["Place_next"]) for r in rows)
    learned = session.programs["places"]
    for place in ("obstacle", "wall"):
        for behaviour in ("flee", "follow"):
            n = sum(counts[(place, behaviour, to)] for to in ("obstacle", "wall"))
            got = learned.ask(f"P(Place_next | Behaviour={behaviour} Place={place})")
            for to in ("obstacle", "wall"):  # Laplace: (count + 1) / (n + 2)
                assert got[to] == pytest.approx((counts[(place, behaviour, to)] + 1) / (n + 2))
    spec = bprog.load("places.yaml")  # the same abstraction, its prediction learned by the compose spec
    q = "P(Place Place_next | Behaviour=follow IrL=high IrR=low)"
    assert learned.ask(q).probs == pytest.approx(spec.ask(q).probs, abs=1e-12)


def test_learn_keeps_the_evidence_and_takes_terms_and_renamed_columns(maps):
    Path("walker.yaml").write_text(WALKER)
    Path("log.csv").write_text("mode,rot\nwalk,0\nwalk,0\nturn,1\nturn,-1\nturn,1\n")
    session, _, err = repl("load walker.yaml", "P(Mode)")
    assert len(err) == 1 and "P(Mode) must be learned" in err[0] and "in the REPL: learn TERM from FILE.csv" in err[0]
    session, out, err = repl("learn from log.csv rename mode=Mode rot=Rot", "given Mode=turn",
                             "learn P(Rot | Mode) from log.csv rename mode=Mode rot=Rot", session=session)
    assert err == [] and out[-1] == "learned P(Rot | Mode) (table, prior none, unseen uniform): 5 rows, 2 cells"
    assert session.evidence == {"Mode": "turn"}  # still possible: kept
    got = session.program.ask("P(Rot | Mode=turn)")  # prior none: the frequencies, 1 of 3 at -1, 2 of 3 at 1
    assert [got[-1], got[0], got[1]] == pytest.approx([1 / 3, 0, 2 / 3])
    assert session.program.ask("P(Mode)")["walk"] == pytest.approx((2 + 1) / (5 + 2))  # the default prior: Laplace


@pytest.mark.parametrize("line,message", [
    ("learn", "expected: learn [TERM ...] from FILE.csv"),
    ("learn Rot from", "expected: learn [TERM ...] from FILE.csv"),
    ("learn from transitions.csv rename", "expected: learn [TERM ...] from FILE.csv"),
    ("learn from transitions.csv rename Place", "rename: expected OLD=NEW"),
    ("learn P(Rot | from transitions.csv", "learn: expected terms like P(Rot | Dir) or Rot"),
    ("learn from ../elsewhere.csv", "learn: ../elsewhere.csv is outside the working folder"),
    ("learn from missing.csv", "missing.csv"),
])
def test_learn_mistakes_are_one_line(maps, line, message):
    Path("walker.yaml").write_text(WALKER)
    _, out, err = repl("load walker.yaml", line)
    assert len(err) == 1 and message in err[0], err


def test_superpose_with_rename_is_the_operator_with_rename(maps):
    obstacle = bprog.load("obstacle.yaml")
    session, out, err = repl("load obstacle.yaml", "load obstacle.yaml as other", "superpose obstacle other as twice")
    assert len(err) == 1 and "in the REPL: superpose ... as C rename obstacle.IrL=NEW_NAME" in err[0]  # the REPL's own syntax is suggested
    session, out, err = repl(
        "superpose obstacle other as twice rename other.Obs=Obs2 other.Obs_next=Obs2_next other.IrL=IrL2 "
        "other.IrR=IrR2", session=session)
    assert err == [] and out[-1].startswith("twice: superposition of obstacle, other; 9 variables")
    twice = session.programs["twice"]
    by_python = bprog.superpose(obstacle, obstacle, rename=[{}, {"Obs": "Obs2", "Obs_next": "Obs2_next",
                                                                 "IrL": "IrL2", "IrR": "IrR2"}])
    evidence = {"Obs": "near", "Obs2": "far", "Obs_next": "far", "Obs2_next": "far"}
    assert twice.ask("P(Rot | Obs Obs2 Obs_next Obs2_next)", **evidence).probs == pytest.approx(
        enumerate_answer(by_python, ["Rot"], evidence), abs=1e-12)


def test_superpose_rename_mistakes_are_one_line(maps):
    for line, message in [("superpose obstacle light as c rename", "expected: superpose A B ... as C"),
                          ("superpose obstacle light as c rename Obs=X", "rename: expected MAP.OLD=NEW"),
                          ("superpose obstacle light as c rename wall.Obs=X", "'wall' is not one of the maps"),
                          ("superpose obstacle light as c rename light.Nope=X", "'Nope' is not a variable")]:
        _, _, err = repl("load obstacle.yaml", "load light.yaml", line)
        assert len(err) == 1 and message in err[0], (line, err)


def test_draw_graph_writes_the_picture_bprog_draw_writes(maps):
    session, out, err = repl("load both.yaml", "draw-graph both.svg", "draw-graph both.png")
    assert err == []
    assert out[-2] == "wrote both.svg: the graph of both (8 variables, 8 terms)"
    assert (maps / "both.svg").read_text() == program_picture(session.program, ".svg")
    assert (maps / "both.png").read_bytes().startswith(PNG_MAGIC)


def test_plot_writes_an_answer_with_the_standing_evidence(maps):
    session, out, err = repl("load obstacle.yaml", "given Obs=near", "plot P(Rot | Obs_next=far) > flee.png",
                             "plot P(Rot Obs_next) > joint.svg")
    assert err == []
    assert out[-2] == "wrote flee.png: P(Rot | Obs_next=far Obs=near)"
    assert (maps / "flee.png").read_bytes().startswith(PNG_MAGIC)
    assert "<svg" in (maps / "joint.svg").read_text()


@pytest.mark.parametrize("line,message", [
    ("plot P(Rot) flee.png", "expected: plot P(Search | Known) > FILE.png"),
    ("plot P(Rot) > flee.gif", "unknown picture format '.gif'"),
    ("plot P(Rot) > nofolder/flee.png", "the folder nofolder does not exist"),
    ("plot P(Rot) > ../flee.png", "outside the working folder"),
    ("plot P(Rot Obs IrL) > three.png", "plot draws one or two searched variables"),
    ("plot P(Rot | Obs) > table.png", "plot needs a value for every Known variable"),
    ("draw-graph", "expected: draw-graph FILE.svg"),
    ("draw-graph ../g.svg", "outside the working folder"),
])
def test_picture_mistakes_are_one_line_and_write_nothing(maps, line, message):
    before = set(maps.iterdir())
    _, _, err = repl("load obstacle.yaml", line)
    assert len(err) == 1 and message in err[0], err
    assert set(maps.iterdir()) == before and not (maps.parent / "flee.png").exists()
