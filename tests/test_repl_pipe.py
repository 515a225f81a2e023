"""The REPL driven through a pipe (stdin not a terminal): answers, evidence, errors, exit status."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bprog

ROOT = Path(__file__).resolve().parent.parent
SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")

# The sprinkler network by hand: P(C) = .5; P(R=yes | C) = .2, .8; P(S=yes | C) = .5, .1;
# P(W=wet | S, R) = 0 (no, no), .9 (no, yes), .9 (yes, no), .99 (yes, yes).
RAIN_YES_WET = 0.5 * 0.2 * (0.5 * 0.9 + 0.5 * 0.99) + 0.5 * 0.8 * (0.9 * 0.9 + 0.1 * 0.99)
RAIN_NO_WET = 0.5 * 0.8 * (0.5 * 0.0 + 0.5 * 0.9) + 0.5 * 0.2 * (0.9 * 0.0 + 0.1 * 0.9)
P_WET = RAIN_YES_WET + RAIN_NO_WET
RAIN_GIVEN_WET = RAIN_YES_WET / P_WET  # 0.4581 / 0.6471 = 0.708
# dry: P(R=yes, W=dry) = .5*.2*(.5*.1 + .5*.01) + .5*.8*(.9*.1 + .1*.01)
RAIN_GIVEN_DRY = (0.5 * 0.2 * (0.5 * 0.1 + 0.5 * 0.01) + 0.5 * 0.8 * (0.9 * 0.1 + 0.1 * 0.01)) / (1 - P_WET)
# best of P(Rain Sprinkler | wet): Rain=yes, Sprinkler=no with .5*.2*.5*.9 + .5*.8*.9*.9
BEST_CAUSE = (0.5 * 0.2 * 0.5 * 0.9 + 0.5 * 0.8 * 0.9 * 0.9) / P_WET

COIN = """\
program: coin
variables:
  Side: [heads, tails]
  Bent: [no, yes]
decomposition: [P(Bent), P(Side | Bent)]
forms:
  P(Bent): {table: [0.9, 0.1]}
  P(Side | Bent): {table: {no: [0.5, 0.5], yes: [0.2, 0.8]}}
"""

DIE = """\
program: die
variables:
  Face: [one, two, three, four, five, six]
decomposition: [P(Face)]
forms:
  P(Face): {table: [0.05, 0.10, 0.15, 0.20, 0.22, 0.28]}
"""


def repl(script: str, *args: str, timeout: float = 20) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bprog.cli", "repl", *args], input=script, text=True,
                          capture_output=True, timeout=timeout, cwd=ROOT)


def answers(stdout: str) -> list[dict]:
    return [json.loads(line) for line in stdout.splitlines()]


def p_of(answer: dict, **values: str) -> float:
    rows = [r for r in answer["rows"] if all(r[k] == v for k, v in values.items())]
    if len(rows) != 1:
        raise LookupError(f"{values} matches {len(rows)} rows")
    return rows[0]["p"]


def test_a_question_is_answered_as_a_table_with_three_decimals_and_no_prompt():
    result = repl("P(Rain | Wet=wet)\n", SPRINKLER)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == "Rain   P"
    assert lines[1].startswith(f"no     {1 - RAIN_GIVEN_WET:.3f}  █")
    assert lines[2].startswith(f"yes    {RAIN_GIVEN_WET:.3f}  █")
    assert f"{RAIN_GIVEN_WET:.3f}" == "0.708"
    assert "bprog>" not in result.stdout and result.stderr == ""


def test_json_answers_have_the_shape_of_ask_json():
    result = repl("P(Rain | Wet=wet)\ncauses\n", SPRINKLER, "--json")
    assert result.returncode == 0, result.stderr
    ask = subprocess.run([sys.executable, "-m", "bprog.cli", "ask", SPRINKLER, "causes", "--json"],
                         capture_output=True, text=True, timeout=20, check=True)
    first, second = answers(result.stdout)
    assert first["search"] == ["Rain"] and first["known"] == {"Wet": "wet"}
    assert p_of(first, Rain="yes") == pytest.approx(RAIN_GIVEN_WET)
    assert second == json.loads(ask.stdout)


def test_evidence_stays_until_cleared_and_a_question_overrides_it():
    script = "given Wet=wet\nP(Rain)\nP(Rain | Wet=dry)\nP(Rain)\nclear\nP(Rain)\n"
    result = repl(script, SPRINKLER, "--json")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == "evidence: Wet=wet" and lines[4] == "evidence: (none)"
    merged, overridden, still, cleared = (json.loads(lines[i]) for i in (1, 2, 3, 5))
    assert merged["known"] == {"Wet": "wet"} and p_of(merged, Rain="yes") == pytest.approx(RAIN_GIVEN_WET)
    assert overridden["known"] == {"Wet": "dry"} and p_of(overridden, Rain="yes") == pytest.approx(RAIN_GIVEN_DRY)
    assert still["known"] == {"Wet": "wet"}
    assert cleared["known"] == {} and p_of(cleared, Rain="yes") == pytest.approx(0.5 * 0.2 + 0.5 * 0.8)


def test_best_and_explain():
    result = repl("best P(Rain Sprinkler | Wet=wet)\ngiven Wet=wet\nexplain P(Rain)\n", SPRINKLER)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].split() == ["Rain", "Sprinkler", "P"]
    assert lines[1].split()[:3] == ["yes", "no", f"{BEST_CAUSE:.3f}"]
    assert "P(Rain | Wet)" in lines and "search: Rain" in lines and "known:  Wet" in lines


def test_draws_are_seeded_and_follow_the_answer():
    script = "draw 300 P(Rain | Wet=wet)\n"
    first = repl(script, SPRINKLER, "--json")
    again = repl(script, SPRINKLER, "--json")
    other = repl(script, SPRINKLER, "--json", "--seed", "7")
    assert first.returncode == again.returncode == other.returncode == 0
    assert first.stdout == again.stdout != other.stdout
    draws = [d["Rain"] for d in json.loads(first.stdout)["draws"]]
    expected = bprog.load(SPRINKLER).ask("P(Rain | Wet=wet)").draw(np.random.default_rng(0), 300)
    assert draws == list(expected)
    assert abs(draws.count("yes") / 300 - RAIN_GIVEN_WET) < 0.08


def test_long_answers_keep_the_most_probable_rows(write_spec):
    die = write_spec(DIE, "die.yaml")
    result = repl("P(Face)\ndraw 5 P(Face)\n", str(die), "--limit", "3")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert [line.split()[:2] for line in lines[1:4]] == [["four", "0.200"], ["five", "0.220"], ["six", "0.280"]]
    assert lines[4] == "... 3 less probable rows not shown"
    assert lines[5] == "Face" and len(lines[6:9]) == 3 and lines[9] == "... 2 more draws not shown"


def test_errors_print_one_line_each_and_the_script_goes_on_with_status_1(write_spec):
    script = "\n".join([
        "P(Rain | Wet=wet", "frobnicate", "P(Rian)", "given Wet=soaked", "given Sprinkler=no Rain=no Wet=wet",
        "best P(Rain | Wet)", "draw many P(Rain)", "load missing.yaml", "use nowhere", "P(Rain)",
    ]) + "\n"
    result = repl(script, SPRINKLER, "--json")
    assert result.returncode == 1
    errors = result.stderr.splitlines()
    assert len(errors) == 9 and all(e.startswith("error: ") for e in errors)
    assert "unknown command 'frobnicate'" in errors[1]
    assert "unknown variable 'Rian' (did you mean Rain?)" in errors[2]
    assert "'soaked' is not a value of Wet; valid: dry, wet" in errors[3]
    assert "impossible evidence" in errors[4]
    assert "missing.yaml: no such file" in errors[7]
    last = json.loads(result.stdout.splitlines()[-1])
    assert last["known"] == {}, "refused evidence must not stay"
    assert p_of(last, Rain="yes") == pytest.approx(0.5)


@pytest.mark.parametrize("flags, env", [((), {"PYTHONIOENCODING": "utf-8:strict"}), (("-X", "utf8"), {}), ((), {})],
                         ids=["PYTHONIOENCODING=utf-8:strict", "-X utf8", "default"])
def test_a_line_that_is_not_utf8_is_one_located_error_and_the_session_goes_on(flags, env):
    script = (b"given Wet=wet\nP(Rain)  # caf\xc3\xa9 is UTF-8\n\xe9t\xe9\nP(Rain | Wet=\xff)\n"
              b"P(Rain)\n")
    done = subprocess.run([sys.executable, *flags, "-m", "bprog.cli", "repl", SPRINKLER, "--json"], input=script,
                          capture_output=True, timeout=20, cwd=ROOT, env={**os.environ, **env})
    assert done.returncode == 1  # a line failed; the session went on
    assert done.stderr.decode().splitlines() == ["error: <stdin>:3:1: byte 0xe9 is not utf-8 text; the line is skipped",
                                                 "error: <stdin>:4:14: byte 0xff is not utf-8 text; the line is skipped"]
    given, *shown = done.stdout.decode().splitlines()
    assert given == "evidence: Wet=wet"
    first, last = answers("\n".join(shown))
    assert p_of(first, Rain="yes") == p_of(last, Rain="yes") == pytest.approx(RAIN_GIVEN_WET)  # the evidence stayed


def test_a_clean_script_exits_0_and_quit_stops_reading():
    result = repl("# a comment\n\nquestions\nquit\nP(Nothing)\n", SPRINKLER)
    assert result.returncode == 0 and result.stderr == ""
    assert result.stdout.splitlines() == ["rain_given_wet   P(Rain | Wet=wet)", "causes           P(Rain Sprinkler | Wet=wet)"]


def test_a_spec_that_fails_to_load_is_reported_and_the_session_goes_on(write_spec):
    broken = write_spec("program: broken\nvariables: {A: [x, y]}\ndecomposition: [P(B)]\n", "broken.yaml")
    result = repl(f"load {SPRINKLER}\nP(Rain | Wet=wet)\n", str(broken), "--json")
    assert result.returncode == 1
    assert len(result.stderr.splitlines()) == 1 and "broken.yaml" in result.stderr
    assert result.stdout.splitlines()[0] == "loaded sprinkler: 4 variables, 4 terms"
    assert p_of(json.loads(result.stdout.splitlines()[1]), Rain="yes") == pytest.approx(RAIN_GIVEN_WET)


def test_load_as_and_use_switch_programs_each_with_its_own_evidence(write_spec):
    coin = write_spec(COIN, "coin.yaml")
    script = f"given Wet=wet\nload {coin} as other\nP(Bent | Side=tails)\nuse sprinkler\nP(Rain)\nuse\n"
    result = repl(script, SPRINKLER, "--json", "--allow-path", str(coin.parent))  # coin.yaml is outside the cwd
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[1] == "loaded other: 2 variables, 2 terms"
    bent = json.loads(lines[2])
    assert p_of(bent, Bent="yes") == pytest.approx(0.1 * 0.8 / (0.1 * 0.8 + 0.9 * 0.5))
    assert lines[3] == "current: sprinkler"
    assert json.loads(lines[4])["known"] == {"Wet": "wet"}
    assert lines[5].split() == ["*", "sprinkler", SPRINKLER] and lines[6].split() == ["other", str(coin)]


def test_the_memory_budget_applies_to_every_question_of_the_session(tmp_path):
    spec = tmp_path / "big.yaml"
    spec.write_text("variables:\n  X: {range: [0, 999], count: 2}\ndecomposition: ['P(X[i]) for i in 0..1']\n"
                    "forms:\n  'P(X[i]) for i in 0..1': uniform\n")
    refused = repl("P(X0 X1)\nbest P(X0 X1)\n", "--memory", "8M", str(spec))
    assert "a table of 1,000,000 entries (22.9 MiB with working copies) is over the memory budget of 8 MiB, " \
           "for P(X0 X1); " in refused.stderr
    assert "X0   X1   P\n0    0    0.000" in refused.stdout  # best still answers: tables of 1000 entries
    answered = repl("P(X0)\n", "--memory", "8M", str(spec))
    assert answered.returncode == 0 and answered.stdout.count("0.001") == 40  # 40 of the 1000 rows shown
    bad = repl("", "--memory", "lots", str(spec))
    assert bad.returncode == 2 and "memory: expected a size such as 512M" in bad.stderr
