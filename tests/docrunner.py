"""Run the examples of a Markdown doc, so the docs stay true, as a reader runs them: from the repository root.

- A ```console block holds ``$ COMMAND`` lines, each followed by its expected
  output (stdout then stderr); ``bprog``/``koala`` run as this interpreter's modules.
- A ```python block is executed; it should assert what it shows. The blocks of
  one doc share one namespace, as a reader's session would.
- A ```yaml block whose first line is ``# file: PATH`` shows a file: a path
  in the repository (``specs/examples/maps/obstacle.yaml``) must hold exactly
  the rest of the block (after the file's own leading comment lines); a path
  under ``/tmp/`` is written there, for the examples after it.

Everything runs in the repository root, in document order, and may write only
under ``/tmp/``: the runner gives each run its own folder for it (the doc's
``/tmp/`` is that folder in commands, code and file paths, and the folder is
shown as ``/tmp/`` again in the outputs compared), and checks that the
repository has no new or changed file afterwards.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)
PROGRAMS = {"bprog": [sys.executable, "-m", "bprog.cli"], "koala": [sys.executable, "-m", "koala.cli"]}
ROOT = Path(__file__).resolve().parent.parent
TMP = "/tmp/"  # where the docs' examples write


@dataclass
class Block:
    lang: str
    text: str
    line: int


def blocks(markdown: str) -> list[Block]:
    return [Block(m.group(1), m.group(2), markdown[: m.start()].count("\n") + 1) for m in FENCE.finditer(markdown)]


def console_steps(text: str) -> list[tuple[str, str]]:
    steps: list[tuple[str, list[str]]] = []
    for line in text.splitlines():
        if line.startswith("$ "):
            steps.append((line[2:], []))
        elif steps:
            steps[-1][1].append(line)
    return [(cmd, "\n".join(out)) for cmd, out in steps]


def _body(text: str) -> str:
    """A file's text after its leading comment lines (where the doc writes its ``# file:`` line instead)."""
    lines = text.splitlines(keepends=True)
    while lines and lines[0].startswith("#"):
        lines.pop(0)
    return "".join(lines)


def run_command(command: str, cwd: Path, timeout: float = 120) -> str:
    argv = shlex.split(command)
    argv = PROGRAMS.get(argv[0], [argv[0]]) + argv[1:]
    done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    return "\n".join(line.rstrip() for line in (done.stdout + done.stderr).rstrip("\n").splitlines())


def repository_state() -> str:
    """Every changed or untracked file of the repository (git status), to see that a doc wrote none."""
    done = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT, text=True,
                          capture_output=True, check=True)
    return done.stdout


def run_doc(path: Path, scratch: Path) -> int:
    """Run every example from the repository root, ``/tmp/`` standing for ``scratch``; raise AssertionError
    naming the doc line on a mismatch. Returns the number of examples run."""
    before = repository_state()
    count = _run_blocks(path, scratch)
    after = repository_state()
    assert after == before, f"{path.name}: its examples wrote in the repository:\n{after}"
    return count


def _run_blocks(path: Path, scratch: Path) -> int:
    here = f"{scratch}/"
    mapped = lambda text: text.replace(TMP, here)  # noqa: E731
    count = 0
    namespace: dict = {"__name__": "__doc_example__"}
    for block in blocks(path.read_text()):
        where = f"{path.name}:{block.line}"
        if block.lang == "yaml" and block.text.startswith("# file:"):
            name = block.text.splitlines()[0].split(":", 1)[1].strip()
            if name.startswith(TMP):
                target = Path(mapped(name))
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text(block.text)
            else:
                shown = ROOT / name
                assert shown.is_file(), f"{where}: # file: {name} is not a file of the repository; write it " \
                                        f"under {TMP} (or add it to the repository)"
                assert _body(shown.read_text()) == block.text.split("\n", 1)[1], \
                    f"{where}: the doc does not show {name} as it is"
            count += 1
        elif block.lang == "console":
            for command, expected in console_steps(block.text):
                got = run_command(mapped(command), ROOT).replace(here, TMP).replace(str(scratch), TMP.rstrip("/"))
                want = "\n".join(line.rstrip() for line in expected.splitlines())
                assert got == want, f"{where}: `{command}` printed:\n{got}\n--- the doc says:\n{want}"
                count += 1
        elif block.lang == "python":
            code = compile(mapped(block.text), where, "exec")
            old = Path.cwd()
            os.chdir(ROOT)
            try:
                exec(code, namespace)
            finally:
                os.chdir(old)
            count += 1
    return count
