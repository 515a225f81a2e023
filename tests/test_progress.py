"""The one progress reporter (bprog.progress): shown on a terminal, silent otherwise, off with --quiet.

A terminal is a real pseudo-terminal (``os.openpty``): the reporter asks the
stream ``isatty()`` as it would in a user's shell.
"""

from __future__ import annotations

import io
import os
import select
import sys
from pathlib import Path

import pytest

from bprog.cli import main as bprog_main
from bprog.progress import Progress
from koala.cli import main as koala_main
from test_learn_cli import SPEC  # the walker spec: two terms to learn from Mode, Rot

ROWS = 1000
LOG = "Mode,Rot\n" + "".join("walk,0\n" if i % 3 else "turn,1\n" for i in range(ROWS))


class Terminal:
    """A pseudo-terminal: ``stream`` is its writing end (a tty), ``read()`` what was written to it."""

    def __init__(self) -> None:
        self.master, slave = os.openpty()
        self.stream = os.fdopen(slave, "w", encoding="utf-8")

    def read(self) -> str:
        self.stream.flush()
        chunks = []
        while select.select([self.master], [], [], 0.5)[0]:
            data = os.read(self.master, 65536)
            if not data:
                break
            chunks.append(data)
        return b"".join(chunks).decode("utf-8")

    def close(self) -> None:
        self.stream.close()
        os.close(self.master)


def last_drawn(shown: str) -> str:
    """The last state drawn on the terminal line (each redraw starts with a carriage return)."""
    return [part for part in shown.replace("\r\n", "\n").split("\r") if part.strip()][-1]


@pytest.fixture
def terminal():
    tty = Terminal()
    yield tty
    tty.close()


@pytest.fixture
def work(tmp_path: Path) -> Path:
    (tmp_path / "walker.yaml").write_text(SPEC)
    (tmp_path / "log.csv").write_text(LOG)
    return tmp_path


def test_a_terminal_sees_the_count_redrawn_and_ended_by_a_newline(terminal):
    assert terminal.stream.isatty()
    with Progress("counting", total=4, unit="things", stream=terminal.stream) as bar:
        for _ in range(4):
            bar.advance()
    shown = terminal.read()
    assert "\r" in shown and shown.endswith("\n")
    assert "counting: 4/4 things" in last_drawn(shown)  # the last redraw is the finished count


def test_a_stream_that_is_no_terminal_gets_nothing_unless_asked():
    quiet, asked = io.StringIO(), io.StringIO()
    for stream, enabled in ((quiet, None), (asked, True)):
        with Progress("counting", total=3, unit="things", stream=stream, enabled=enabled) as bar:
            bar.advance(2, note="(1 skipped)")
            bar.advance()
    assert quiet.getvalue() == ""
    lines = asked.getvalue().splitlines()  # plain lines, no carriage return: fit for a log file
    assert [line.split(",")[0] for line in lines] == ["counting: 2/3 things (1 skipped)",
                                                       "counting: 3/3 things (1 skipped)"]
    assert "\r" not in asked.getvalue()


def test_quiet_silences_a_terminal_too(terminal):
    with Progress("counting", total=2, stream=terminal.stream, enabled=False) as bar:
        bar.advance(2)
    assert terminal.read() == ""


def test_the_time_left_comes_from_the_work_done_here_not_the_work_reused():
    bar = Progress("sweep", total=10, unit="seeds done", done=4, stream=io.StringIO(), enabled=True)
    assert bar.text().endswith("s") and "ETA" not in bar.text()  # nothing run yet: no estimate
    bar.advance()
    assert "5/10 seeds done, ETA" in bar.text()


def test_bprog_learn_shows_rows_read_on_a_terminal_only(work, terminal, monkeypatch, capsys):
    monkeypatch.chdir(work)
    args = ["learn", "walker.yaml", "--data", "log.csv", "--out", "learned.yaml"]
    monkeypatch.setattr(sys, "stderr", terminal.stream)
    assert bprog_main(args) == 0
    shown = terminal.read()
    assert f"bprog learn: {ROWS:,} rows read" in last_drawn(shown)
    assert bprog_main(args + ["--quiet"]) == 0
    assert terminal.read() == ""
    monkeypatch.setattr(sys, "stderr", io.StringIO())  # a pipe or a log: nothing
    assert bprog_main(args) == 0
    assert sys.stderr.getvalue() == ""
    assert "wrote learned.yaml" in capsys.readouterr().out


def test_bprog_ask_batch_shows_rows_answered_on_a_terminal_only(work, terminal, monkeypatch):
    monkeypatch.chdir(work)
    assert bprog_main(["learn", "walker.yaml", "--data", "log.csv", "--out", "learned.yaml", "--quiet"]) == 0
    Path("ev.csv").write_text("Mode\n" + "walk\nturn\n" * 50)
    args = ["ask", "learned.yaml", "P(Rot | Mode)", "--batch", "ev.csv", "--out", "answers.csv"]
    monkeypatch.setattr(sys, "stderr", terminal.stream)
    assert bprog_main(args) == 0
    assert "bprog ask --batch: 100 rows answered" in last_drawn(terminal.read())
    assert bprog_main(args + ["--quiet"]) == 0
    assert terminal.read() == ""
    assert len(Path("answers.csv").read_text().splitlines()) == 101


def test_koala_sim_shows_steps_on_a_terminal_and_quiet_silences_it(tmp_path, terminal, monkeypatch, capsys):
    monkeypatch.setattr(sys, "stderr", terminal.stream)
    args = ["sim", "--steps", "4", "--prox", "0", "1", "--out", str(tmp_path / "log.csv")]
    assert koala_main(args) == 0
    assert "koala sim: 8/8 steps" in last_drawn(terminal.read())
    assert koala_main(args + ["--quiet"]) == 0
    assert terminal.read() == ""
    assert "8 steps" in capsys.readouterr().out


@pytest.mark.parametrize("command", [["reproduce", "--out", "x"], ["sweep", "--seeds", "0", "--out", "x"],
                                     ["sim", "--steps", "1", "--out", "x"]])
def test_every_long_koala_command_takes_quiet(command):
    from koala.cli import _progress, build_parser

    assert _progress(build_parser().parse_args(command + ["--quiet"])) is False
    assert _progress(build_parser().parse_args(command)) is None  # on a terminal only
