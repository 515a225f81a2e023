"""docs/repl.md stays true: each session shown there is run and its output compared exactly."""

from __future__ import annotations

import io
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from bprog.repl import PROMPT, Session, banner
from bprog.repl.loop import Streams

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "repl.md"
_BLOCK = re.compile(r"^```console\n(\$ bprog repl[^\n]*)\n(.*?)^```$", re.S | re.M)


@dataclass(frozen=True)
class Shown:
    """A session as the page shows it: the command line, its banner, then prompts and output."""

    args: list[str]
    banner: str
    transcript: str

    @property
    def commands(self) -> str:
        return "".join(line[len(PROMPT):] + "\n" for line in self.transcript.splitlines() if line.startswith(PROMPT))


def sessions() -> list[Shown]:
    found = []
    for command, body in _BLOCK.findall(DOC.read_text()):
        first, _, rest = body.partition("\n")
        found.append(Shown(shlex.split(command)[3:], first, rest))
    return found


def test_the_page_shows_sessions():
    shown = sessions()
    assert len(shown) >= 3
    assert all(s.commands for s in shown)


@pytest.mark.parametrize("shown", sessions(), ids=lambda s: " ".join(s.args))
def test_a_session_in_the_doc_is_what_the_repl_prints(shown, tmp_path):
    here = f"{tmp_path}/"  # the page's /tmp/ (where its sessions write) is this test's own folder
    result = subprocess.run([sys.executable, "-m", "bprog.cli", "repl", "--echo",
                             *(arg.replace("/tmp/", here).replace("/tmp", str(tmp_path)) for arg in shown.args)],
                            input=shown.commands.replace("/tmp/", here), text=True, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, cwd=ROOT, timeout=20)
    assert result.stdout.replace(here, "/tmp/") == shown.transcript
    session = Session()
    for arg in shown.args:
        if arg.endswith(".yaml"):
            session.load(str(ROOT / arg))
    session.use(next(iter(session.programs)))
    out = io.StringIO()
    banner(session, Streams(out, out))
    assert out.getvalue() == shown.banner + "\n"
