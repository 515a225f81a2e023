"""Run the examples of a Markdown doc, so the docs stay true.

- A ```yaml block whose first line is ``# file: NAME`` is written to NAME.
- A ```console block holds ``$ COMMAND`` lines, each followed by its expected
  output (stdout then stderr); ``bprog``/``koala`` run as this interpreter's modules.
- A ```python block is executed; it should assert what it shows. The blocks of
  one doc share one namespace, as a reader's session would.
All run in one working folder, in document order.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)
PROGRAMS = {"bprog": [sys.executable, "-m", "bprog.cli"], "koala": [sys.executable, "-m", "koala.cli"]}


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


def run_command(command: str, cwd: Path, timeout: float = 120) -> str:
    argv = shlex.split(command)
    argv = PROGRAMS.get(argv[0], [argv[0]]) + argv[1:]
    done = subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    return "\n".join(line.rstrip() for line in (done.stdout + done.stderr).rstrip("\n").splitlines())


def run_doc(path: Path, workdir: Path) -> int:
    """Run every example; raise AssertionError naming the doc line on a mismatch. Returns examples run."""
    count = 0
    namespace: dict = {"__name__": "__doc_example__"}
    for block in blocks(path.read_text()):
        where = f"{path.name}:{block.line}"
        if block.lang == "yaml" and block.text.startswith("# file:"):
            name = block.text.splitlines()[0].split(":", 1)[1].strip()
            (workdir / name).parent.mkdir(parents=True, exist_ok=True)
            (workdir / name).write_text(block.text)
            count += 1
        elif block.lang == "console":
            for command, expected in console_steps(block.text):
                got = run_command(command, workdir)
                want = "\n".join(line.rstrip() for line in expected.splitlines())
                assert got == want, f"{where}: `{command}` printed:\n{got}\n--- the doc says:\n{want}"
                count += 1
        elif block.lang == "python":
            code = compile(block.text, where, "exec")
            import os

            old = Path.cwd()
            os.chdir(workdir)
            try:
                exec(code, namespace)
            finally:
                os.chdir(old)
            count += 1
    return count
