"""How `bprog` starts a command (issue 14): the command given first gets its own parser, the same as the full
one gives it; argparse's formatter is told the width once; the console script runs the collector less and
leaves a plain ask without the teardown."""

from __future__ import annotations

import gc

import pytest

from bprog.cli import COMMAND_NAMES, build_parser, command, command_parser, discover, help_formatter
from bprog.console import raise_collection_threshold


def help_text(parser, argv: list[str], capsys) -> str:
    with pytest.raises(SystemExit) as exit_:
        parser.parse_args(argv)
    assert exit_.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("name", COMMAND_NAMES)
def test_a_command_given_first_has_the_help_the_full_parser_gives_it(name, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "100")
    alone = help_text(command_parser(command(name)), ["--help"], capsys)
    full = help_text(build_parser(discover(), name), [name, "--help"], capsys)
    assert alone == full and alone.startswith(f"usage: bprog {name} ")


def test_the_command_parser_parses_as_the_full_one(capsys):
    argv = ["specs/examples/sprinkler.yaml", "P(Rain | Wet=wet)", "--limit", "3", "--max", "spec_bytes=1M"]
    alone = vars(command_parser(command("ask")).parse_args(argv))
    full = vars(build_parser(discover(["ask"]), "ask").parse_args(["ask", *argv]))
    assert full.pop("version") is None  # the top-level --version's, which no command reads
    assert alone == full and alone["limit"] == 3 and alone["command"] == "ask"
    with pytest.raises(SystemExit):
        command_parser(command("ask")).parse_args(["x.yaml"])
    assert "bprog ask: error: the following arguments are required: question" in capsys.readouterr().err


def test_the_help_width_is_columns_less_two():
    assert help_formatter({"COLUMNS": "60"})(prog="bprog")._width == 58
    assert help_formatter({"COLUMNS": "200"})(prog="bprog")._width == 198


def test_the_collection_threshold_is_raised_never_lowered_and_an_off_collector_stays_off():
    before = gc.get_threshold()
    try:
        gc.set_threshold(700, 10, 10)
        raise_collection_threshold(50_000)
        assert gc.get_threshold() == (50_000, 10, 10)
        raise_collection_threshold(1_000)
        assert gc.get_threshold() == (50_000, 10, 10)
        gc.set_threshold(0, 10, 10)  # the collector off: it stays off
        raise_collection_threshold(50_000)
        assert gc.get_threshold() == (0, 10, 10)
    finally:
        gc.set_threshold(*before)


def test_only_a_plain_ask_is_done_at_return():
    ask = command("ask")
    assert ask.done_at_return(command_parser(ask).parse_args(["s.yaml", "P(A)"])) is True
    batch = command_parser(ask).parse_args(["s.yaml", "P(A)", "--batch", "e.csv", "--out", "a.csv"])
    assert ask.done_at_return(batch) is False
    assert not any(command(name).done_at_return(None) for name in COMMAND_NAMES if name != "ask")  # the default


def test_the_console_script_prints_the_whole_answer_and_its_status(tmp_path):
    """The console script leaves a plain ask without the interpreter's teardown: what it printed is all there
    (to a file too, whose buffer is flushed first), and an error still exits with status 2."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from conftest import ROOT

    script = Path(sys.executable).with_name("bprog")
    env = {**os.environ, "BPROG_CACHE_DIR": str(tmp_path / "cache")}
    argv = [str(script), "ask", "specs/examples/sprinkler.yaml", "P(Rain | Wet=wet)", "--limit", "0"]
    for _ in range(2):  # built, then from the cache
        out = tmp_path / "out.txt"
        with out.open("w") as handle:
            done = subprocess.run(argv, stdout=handle, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT,
                                  timeout=120)
        assert done.returncode == 0, done.stderr
        lines = out.read_text().splitlines()
        assert lines[0].split() == ["Rain", "P"] and [line.split()[:2] for line in lines[1:]] == [
            ["no", "0.292"], ["yes", "0.708"]]
    bad = subprocess.run(argv[:3] + ["P(Nope)"], capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
    assert bad.returncode == 2 and bad.stdout == "" and "unknown variable 'Nope'" in bad.stderr
