"""The REPL's pieces in-process: session evidence, the command table, completion candidates."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from bprog import ImpossibleEvidence, QuestionError
from bprog.repl import Reply, ReplCommand, ReplError, Session, default_table, execute, split_as
from bprog.repl.complete import line_candidates
from bprog.repl.loop import Streams, run_lines

ROOT = Path(__file__).resolve().parent.parent
SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
# P(Rain=yes | Wet=wet) by hand: 0.4581 / 0.6471
RAIN_YES_WET = 0.5 * 0.2 * (0.5 * 0.9 + 0.5 * 0.99) + 0.5 * 0.8 * (0.9 * 0.9 + 0.1 * 0.99)
RAIN_NO_WET = 0.5 * 0.8 * 0.5 * 0.9 + 0.5 * 0.2 * 0.1 * 0.9
# P(Rain=yes | Wet=wet, Cloudy=no) = .2*(.5*.9 + .5*.99) / (.2*(.5*.9 + .5*.99) + .8*.5*.9)
RAIN_WET_CLEAR_SKY = 0.2 * 0.945 / (0.2 * 0.945 + 0.8 * 0.5 * 0.9)


@pytest.fixture
def session() -> Session:
    s = Session()
    s.load(SPRINKLER)
    return s


def test_standing_evidence_is_merged_and_the_question_wins(session):
    session.give([("Wet", "wet")])
    assert session.ask("P(Rain)")["yes"] == pytest.approx(RAIN_YES_WET / (RAIN_YES_WET + RAIN_NO_WET))
    session.give([("Cloudy", "no")])
    assert session.ask("rain_given_wet")["yes"] == pytest.approx(RAIN_WET_CLEAR_SKY)
    assert session.ask("P(Rain | Cloudy)").known == {"Wet": "wet"}, "a bare Known name is a table, not evidence"
    # Wet is searched, so its evidence is left out; Cloudy=no stays: P(Wet=wet | Cloudy=no)
    assert session.ask("P(Wet)")["wet"] == pytest.approx(0.8 * 0.5 * 0.9 + 0.2 * (0.5 * 0.9 + 0.5 * 0.99))
    assert session.question("P(Rain)").text == "P(Rain | Wet Cloudy)"
    session.clear(["Cloudy"])
    assert dict(session.evidence) == {"Wet": "wet"}
    session.clear([])
    assert dict(session.evidence) == {}


def test_impossible_or_unknown_evidence_is_refused_whole(session):
    with pytest.raises(ImpossibleEvidence):
        session.give([("Sprinkler", "no"), ("Rain", "no"), ("Wet", "wet")])
    with pytest.raises(QuestionError, match="unknown variable 'Wat'"):
        session.give([("Rain", "yes"), ("Wat", "wet")])
    assert dict(session.evidence) == {}
    # every variable given: the check still sees that P(Wet=wet | S=no R=no C) = 0
    with pytest.raises(ImpossibleEvidence):
        session.give([("Cloudy", "no"), ("Sprinkler", "no"), ("Rain", "no"), ("Wet", "wet")])
    session.give([("Cloudy", "no"), ("Sprinkler", "no"), ("Rain", "no"), ("Wet", "dry")])
    assert len(session.evidence) == 4


def test_no_program_loaded_is_a_clear_error():
    with pytest.raises(ReplError, match="no program loaded"):
        execute(Session(), default_table(), "P(Rain)")


def test_the_table_refuses_duplicates_and_suggests_names():
    table = default_table()
    with pytest.raises(ValueError, match="already registered"):
        table.add(ReplCommand("exit", "", "again", lambda s, a: Reply()))
    with pytest.raises(ReplError, match="did you mean given"):
        table.get("givne")


def test_an_operator_command_is_one_entry(session, tmp_path):
    """Adding a command like ``combine A B as C`` is one entry, then it works, completes and shows in help."""

    def combine(s: Session, args: str) -> Reply:
        sources, alias = split_as(args.split(), "combine A B as C")
        if alias is None or len(sources) != 2:
            raise ReplError("expected: combine A B as C")
        s.add(alias, s.programs[sources[0]])  # stand-in for the real operator
        return Reply(f"{alias} = combine({', '.join(sources)})")

    def programs(s: Session, before: str, text: str) -> list[str]:
        return [a + " " for a in s.programs if a.startswith(text)]

    table = default_table()
    table.add(ReplCommand("combine", "A B as C", "combine two programs", combine, programs))
    session.add("other", session.program)
    assert execute(session, table, "combine sprinkler other as both").text == "both = combine(sprinkler, other)"
    assert session.current == "both"
    assert line_candidates(session, table, "combine ", "ot") == ["other "]
    assert "combine A B as C" in execute(session, table, "help").text
    with pytest.raises(ReplError, match="expected: combine A B as C"):
        execute(session, table, "combine a as")


@pytest.mark.parametrize("before, text, expected", [
    ("", "giv", ["given "]),
    ("", "rain", ["rain_given_wet "]),
    ("", "ex", ["exit ", "explain "]),
    ("P(", "Ra", ["Rain "]),
    ("P(Rain | ", "We", ["Wet=dry ", "Wet=wet "]),
    ("P(Rain | ", "Wet=w", ["Wet=wet "]),
    ("best P(Rain Sprinkler | Cloudy=no ", "W", ["Wet=dry ", "Wet=wet "]),
    ("given ", "", ["Cloudy=", "Rain=", "Sprinkler=", "Wet="]),
    ("given Rain=yes ", "Sp", ["Sprinkler=no ", "Sprinkler=yes "]),
    ("draw 5 P(", "S", ["Sprinkler "]),
    ("draw ", "5", []),
    ("explain ", "ca", ["causes "]),
    ("use ", "spr", ["sprinkler "]),
    ("help ", "dr", ["draw ", "draw-graph "]),
    ("nonsense ", "x", []),
])
def test_completion_candidates(session, before, text, expected):
    assert line_candidates(session, default_table(), before, text) == expected


def test_completion_of_files_and_evidence(session, tmp_path):
    (tmp_path / "coin.yaml").write_text("")
    (tmp_path / "specs").mkdir()
    assert line_candidates(session, default_table(), "load ", str(tmp_path) + "/") == [
        f"{tmp_path}/coin.yaml ", f"{tmp_path}/specs/"]
    assert line_candidates(session, default_table(), "load x.yaml ", "a") == ["as "]
    session.give([("Wet", "wet")])
    assert line_candidates(session, default_table(), "clear ", "") == ["Wet "]


def test_run_lines_counts_failures_and_goes_on(session):
    out, err = io.StringIO(), io.StringIO()
    status = run_lines(session, default_table(), ["vars\n", "bogus\n", "given Wet=wet\n", "vars\n"],
                       Streams(out, err))
    assert status == 1
    assert err.getvalue().splitlines() == ["error: unknown command 'bogus'; type 'help' for the list"]
    assert out.getvalue().splitlines()[-4:] == ["Cloudy      no, yes", "Rain        no, yes", "Sprinkler   no, yes",
                                                "Wet         dry, wet   given wet"]


def run_commands(session: Session, text: str) -> str:
    out, err = io.StringIO(), io.StringIO()
    run_lines(session, default_table(), io.StringIO(text), Streams(out, err))
    return out.getvalue() + err.getvalue()


def test_soft_evidence_stands_like_evidence_and_weighs_the_answer(session):
    out = run_commands(session, "given Wet=wet Cloudy~{yes: 0.9, no: 0.1}\n")
    assert "evidence: Wet=wet Cloudy~{yes: 0.9, no: 0.1}" in out
    expected = session.program.ask("P(Rain | Wet=wet)", likelihood={"Cloudy": {"yes": 0.9, "no": 0.1}})
    assert session.ask("P(Rain)")["yes"] == pytest.approx(expected["yes"], rel=1e-12)
    assert session.best("P(Rain)").p == pytest.approx(expected["yes"], rel=1e-12)
    assert session.ask("P(Rain | Cloudy=no)")["yes"] == pytest.approx(RAIN_WET_CLEAR_SKY)  # the question wins
    session.give([("Cloudy", "no")])  # a value replaces the likelihood
    assert session.soft == {} and session.evidence == {"Wet": "wet", "Cloudy": "no"}
    for bad, message in (("Cloudy~{yes: -1}", "finite and non-negative"), ("Cloudy~{yes: 0}", "all zero"),
                         ("Cloudy~{sunny: 1}", "'sunny' is not a value of Cloudy"), ("Cloudy~{yes}", "value: weight")):
        assert message in run_commands(session, f"given {bad}\n"), bad


def test_draw_samples_the_joint_and_refuses_too_many(session):
    out = run_commands(session, "draw 4 P(Rain Sprinkler | Wet=wet)\n")
    rows = out.splitlines()
    assert rows[0].split() == ["Rain", "Sprinkler"] and len(rows) == 5
    assert all(set(r.split()) <= {"yes", "no"} for r in rows[1:])
    assert "at most 100,000 draws at a time, asked for 1,000,000,000" in run_commands(
        session, "draw 1000000000 P(Rain | Wet=wet)\n")
    assert "needs a value for every Known variable; no value for: Wet" in run_commands(session, "best P(Rain | Wet)\n")
