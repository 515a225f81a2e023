"""The REPL on a pseudo-terminal: prompt, readline editing and completion, history, Ctrl-C, Ctrl-D."""

from __future__ import annotations

import os
import pty
import re
import select
import signal
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
PROMPT = "bprog> "
# P(Rain=yes | Wet=wet) = 0.4581 / 0.6471 by hand (see test_repl_pipe.py)
RAIN_GIVEN_WET = (0.5 * 0.2 * (0.5 * 0.9 + 0.5 * 0.99) + 0.5 * 0.8 * (0.9 * 0.9 + 0.1 * 0.99)) / (
    0.5 * 0.2 * (0.5 * 0.9 + 0.5 * 0.99) + 0.5 * 0.8 * (0.9 * 0.9 + 0.1 * 0.99)
    + 0.5 * 0.8 * 0.5 * 0.9 + 0.5 * 0.2 * 0.1 * 0.9)
# P(Rain=yes | Wet=dry) = P(R=yes, W=dry) / P(W=dry)
RAIN_GIVEN_DRY = (0.5 * 0.2 * (0.5 * 0.1 + 0.5 * 0.01) + 0.5 * 0.8 * (0.9 * 0.1 + 0.1 * 0.01)) / (
    0.5 * 0.2 * (0.5 * 0.1 + 0.5 * 0.01) + 0.5 * 0.8 * (0.9 * 0.1 + 0.1 * 0.01)
    + 0.5 * 0.8 * (0.5 * 1.0 + 0.5 * 0.1) + 0.5 * 0.2 * (0.9 * 1.0 + 0.1 * 0.1))
_ESCAPES = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]|\x1b[=>]|\x07")

pytestmark = pytest.mark.skipif(not hasattr(pty, "fork"), reason="needs a POSIX pseudo-terminal")


class Terminal:
    """A child process on a pseudo-terminal; ``expect`` reads its screen up to a text, with a timeout."""

    def __init__(self, args: list[str], history: Path, env: dict[str, str] | None = None) -> None:
        env = dict(os.environ, BPROG_HISTORY=str(history), TERM="dumb", HOME=str(history.parent), **(env or {}))
        self.pid, self.fd = pty.fork()
        if self.pid == 0:  # the child: become the REPL
            try:
                os.chdir(ROOT)
                # A shell that starts a job in the background (``make test &``, CI scripts) leaves SIGINT
                # ignored, and an ignored signal stays ignored across exec: Python would then never see
                # Ctrl-C. A user's terminal delivers it, so restore the default before becoming the REPL.
                signal.signal(signal.SIGINT, signal.SIG_DFL)
                os.execve(sys.executable, [sys.executable, "-m", "bprog.cli", "repl", *args], env)
            finally:
                os._exit(127)
        self.pending = ""  # read from the screen but not yet returned by expect
        self.status: int | None = None

    def send(self, keys: str | bytes) -> None:
        os.write(self.fd, keys if isinstance(keys, bytes) else keys.encode())

    def expect(self, text: str, timeout: float = 10.0) -> str:
        """Everything read until ``text`` appears (escape codes removed); fails after ``timeout``."""
        deadline = time.monotonic() + timeout
        while text not in self.pending:
            left = deadline - time.monotonic()
            if left <= 0 or not self._read(left):
                raise AssertionError(f"{text!r} not seen within {timeout}s; screen so far:\n{self.pending}")
        end = self.pending.index(text) + len(text)
        seen, self.pending = self.pending[:end], self.pending[end:]
        return seen.replace("\r\n", "\n")

    def line(self, keys: str | bytes) -> str:
        """Type a line and return what it printed before the next prompt."""
        self.send(keys + (b"\r" if isinstance(keys, bytes) else "\r"))
        return self.expect(PROMPT)

    def interrupt(self) -> str:
        """Press Ctrl-C at the prompt; what is printed up to the next prompt.

        CPython's input() notices a SIGINT that lands while readline is busy
        echoing a key only at the next signal, and on a loaded machine more than
        one press can be lost: press again, up to 20 times, until the prompt comes back.
        """
        time.sleep(0.1)
        for _ in range(5):  # a press at an idle prompt only redraws it, so pressing again is harmless
            self.send("\x03")
            try:
                return self.expect(PROMPT, timeout=1.0)  # what was read stays pending on a miss
            except AssertionError:
                continue
        return self.expect(PROMPT)

    def wait(self, timeout: float = 10.0) -> int:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self._read(0.05)
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.status = os.waitstatus_to_exitcode(status)
                return self.status
        raise AssertionError(f"the REPL did not exit within {timeout}s")

    def kill(self) -> None:
        if self.status is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
                os.waitpid(self.pid, 0)
            except (ChildProcessError, ProcessLookupError):
                pass
            self.status = -signal.SIGKILL

    def close(self) -> None:
        self.kill()
        os.close(self.fd)

    def _read(self, timeout: float) -> bool:
        ready, _, _ = select.select([self.fd], [], [], timeout)
        if not ready:
            return False
        try:
            data = os.read(self.fd, 4096)
        except OSError:  # the child closed the terminal
            return False
        self.pending = _ESCAPES.sub("", self.pending + data.decode(errors="replace"))
        return bool(data)


@pytest.fixture
def terminal(tmp_path):
    opened: list[Terminal] = []

    def start(*args: str, env: dict[str, str] | None = None) -> Terminal:
        term = Terminal(list(args), tmp_path / "history", env)
        opened.append(term)
        return term

    yield start
    for term in opened:
        term.close()


def rain_yes(screen: str) -> str:
    match = re.search(r"^yes\s+(\d\.\d{3})", screen, re.M)
    if match is None:
        raise AssertionError(f"no 'yes' row in:\n{screen}")
    return match.group(1)


def test_prompt_answers_evidence_completion_errors_and_ctrl_d(terminal, tmp_path):
    term = terminal(SPRINKLER)
    banner = term.expect(PROMPT)
    assert "current: sprinkler" in banner and "error" not in banner
    assert rain_yes(term.line("P(Rain | Wet=wet)")) == f"{RAIN_GIVEN_WET:.3f}" == "0.708"
    # completion: giv -> "given ", We -> "Wet=" (both values), w -> "Wet=wet "
    term.send("giv\t")
    term.expect("given ")
    term.send("We\t")
    term.expect("t=")
    term.send("w\t")
    assert "evidence: Wet=wet" in term.line("")
    assert rain_yes(term.line("P(Rain)")) == "0.708", "the evidence must stay"
    error = term.line("P(Rian)")
    assert "error: unknown variable 'Rian' (did you mean Rain?)" in error
    assert "error: nosuch.yaml: no such file" in term.line("load nosuch.yaml")
    term.send("\x04")
    assert term.wait() == 0
    history = (tmp_path / "history").read_text().splitlines()
    assert "P(Rian)" in history


def test_ctrl_c_drops_the_line_being_typed(terminal, tmp_path):
    """Ctrl-C drops the line: the question with Wet=dry never runs, and the session goes on.

    CPython can miss a SIGINT that lands while readline is busy with a key, and in
    two full-suite runs on a loaded machine a session saw none of five presses
    (cause not found). Such a session says nothing about the REPL's handling of
    Ctrl-C, so it is started again, at most three times; every session that does
    see the interrupt must behave exactly as asserted.
    """
    for _ in range(3):
        term = terminal(SPRINKLER)
        term.expect(PROMPT)
        term.line("given Wet=wet")
        term.send("P(Rain | Wet=dry)")
        term.expect("Wet=dry)")
        try:
            cancelled = term.interrupt()
        except AssertionError:
            term.kill()
            continue
        assert "0." not in cancelled
        assert rain_yes(term.line("P(Rain)")) == "0.708"
        term.send("\x04")
        assert term.wait() == 0
        history = (tmp_path / "history").read_text().splitlines()
        assert "P(Rain | Wet=dry)" not in history and "given Wet=wet" in history
        return
    pytest.fail("Ctrl-C never reached the REPL in three sessions")


def test_history_persists_between_sessions(terminal):
    first = terminal(SPRINKLER)
    first.expect(PROMPT)
    first.line("P(Rain | Wet=dry)")
    first.send("quit\r")
    assert first.wait() == 0
    second = terminal(SPRINKLER)
    second.expect(PROMPT)
    second.send("\x1b[A\x1b[A")  # up twice: past "quit" to the question
    second.expect("Wet=dry)")
    answer = second.line("")
    assert rain_yes(answer) == f"{RAIN_GIVEN_DRY:.3f}" == "0.119"
    second.send("\x04")
    assert second.wait() == 0


def test_a_line_typed_that_is_not_utf8_is_one_located_error_in_strict_utf8_mode(terminal):
    term = terminal(SPRINKLER, env={"PYTHONIOENCODING": "utf-8:strict"})
    term.expect(PROMPT)
    term.line("given Wet=wet")
    assert "error: <stdin>:2:14: byte 0xff is not utf-8 text; the line is skipped" in term.line(b"P(Rain | Wet=\xff)")
    assert rain_yes(term.line("P(Rain)")) == f"{RAIN_GIVEN_WET:.3f}" == "0.708"  # the session went on
    term.send("\x04")
    assert term.wait() == 0
