"""The worst hostile inputs of issue 12, at bprog's default limits, for the tests and for bench/hostile.py.

``build(folder)`` writes the files into ``folder`` and returns the cases: the
command line, its standard input, and what the refusal must say (None: the
input is valid and must be answered). Every input is at most a few megabytes.
"""

from __future__ import annotations

import gzip
import os
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
ONE = "decomposition: [P(A)]\nforms:\n  P(A): uniform\n"
LEARN = "variables:\n  A: [x, y]\ndecomposition: [P(A)]\nforms:\n  P(A): {learn: {form: table, data: DATA}}\n"
EXPRESSION = ("variables:\n  X: {range: [0, 999]}\n  Y: [0, 1]\ndecomposition: [P(X), P(Y | X)]\nforms:\n"
              "  P(X): uniform\n  P(Y | X): {deterministic: \"EXPR\"}\n")


@dataclass(frozen=True)
class Case:
    name: str
    argv: tuple[str, ...]
    stdin: str = ""
    says: str | None = None  # a piece of the one-line refusal; None: answered (status 0)
    status: int = 2  # the REPL reads a script: 1 when a line failed


def _write(folder: Path, name: str, content: str | bytes) -> str:
    path = folder / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return str(path)


def build(folder: Path) -> list[Case]:
    folder.mkdir(parents=True, exist_ok=True)
    w = lambda name, content: _write(folder, name, content)  # noqa: E731
    cases = [
        Case("alias bomb (578 bytes)", ("check", w("bomb.yaml", _alias_bomb())), says="yaml_nodes"),
        Case("5 MB spec: a table of 990,000 numbers", ("check", w("table.yaml", _big_table(990_000))),
             says="probabilities sum to 0.99, not 1"),
        Case("range of 10^18 values", ("check", w("range.yaml", "variables:\n  A: {range: [0, 1000000000000000000]}\n"
                                                              + ONE)), says="domain_values"),
        Case("count: 1000000000", ("check", w("count.yaml", "variables:\n  A: {range: [0, 1], count: 1000000000}\n"
                                                          + ONE)), says="family_count"),
        Case("a 5000-digit integer", ("check", w("digits.yaml", "variables:\n  A: {range: [0, " + "9" * 5000 + "]}\n"
                                                              + ONE)), says="int_digits"),
        Case("an indexed term over 10^15 indices",
             ("check", w("indexed.yaml", "variables:\n  X: {range: [0, 1], count: 3}\n"
                                         "decomposition: ['P(X[i]) for i in 0..1000000000000000']\n"
                                         "forms:\n  P(X[i]): uniform\n")), says="family_count"),
        Case("YAML nested 5000 deep", ("check", w("deep.yaml", "a: " + "[" * 5000 + "]" * 5000 + "\n")),
             says="nesting depth"),
        Case("gzip: 200 kB inflating to 200 MB", ("check", w("bomb.bif.gz", _gzip_bomb(200))), says="network_bytes"),
        Case("gzip: 5 MB inflating to 5 GB", ("check", w("bigbomb.bif.gz", _gzip_bomb(5000))), says="network_bytes"),
        Case("learn data: /dev/zero", ("learn", w("zero.yaml", LEARN.replace(", data: DATA", "")), "--data",
                                       "/dev/zero"), says="not a regular file"),
        Case("learn data: a FIFO", ("check", w("fifo.yaml", LEARN.replace("DATA", _fifo(folder)))),
             says="not a regular file (a FIFO)"),
        Case("learn data: /proc/self/environ",
             ("check", w("environ.yaml", LEARN.replace("DATA", "/proc/self/environ"))),
             says="outside the spec's folder"),
        Case("learn data: a symlink loop", ("check", w("loop.yaml", LEARN.replace("DATA", _loop(folder)))),
             says="a loop of symbolic links"),
        Case("CSV: one 5 MB field", ("learn", w("field.yaml", LEARN.replace(", data: DATA", "")), "--data",
                                     w("field.csv", "A\n" + "x" * 5_000_000 + "\n")), says="csv_line_bytes"),
        Case("CSV: 5 MB of 70 kB cells", ("learn", w("cells.yaml", LEARN.replace(", data: DATA", "")), "--data",
                                          w("cells.csv", "A\n" + ("y" * 70_000 + "\n") * 70)), says="csv_field_chars"),
        Case("CSV: 5 MB of good rows (2.5 million)", ("learn", w("rows.yaml", LEARN.replace(", data: DATA", "")),
                                                       "--data", w("rows.csv", "A\n" + "x\ny\n" * 1_250_000))),
        Case("expression 'ab' * 2000000000",
             ("check", w("string.yaml", EXPRESSION.replace("EXPR", "'ab' * 2000000000"))), says="expression_string"),
        Case("expression X + 0 + ... (1000 terms)",
             ("check", w("plus.yaml", EXPRESSION.replace("EXPR", "X" + " + 0" * 1000))), says="expression_chars"),
        Case("expression with 990 nested -", ("check", w("minus.yaml", EXPRESSION.replace("EXPR", "-" * 990 + "X"))),
             says="expression_depth"),
        Case("expression over 10^6 configurations",
             ("check", w("grid.yaml", EXPRESSION.replace("[0, 1]\n", "{range: [0, 999]}\n  Z: [0, 1]\n")
                         .replace("[P(X), P(Y | X)]", "[P(X), P(Y), P(Z | X Y)]")
                         .replace("P(Y | X): {deterministic: \"EXPR\"}", "P(Y): uniform\n  P(Z | X Y): "
                                  "{deterministic: \"(X + Y) % 2\"}"))), says="expression_cells"),
        Case("REPL: a 1 MB unknown command", ("repl", SPRINKLER), stdin="x" * 1_000_000 + "\n",
             says="repl_line_chars", status=1),
        Case("REPL: 250,000 names", ("repl", SPRINKLER), stdin="P(" + " ".join(f"V{i}" for i in range(250_000)) + ")\n",
             says="repl_line_chars", status=1),
        Case("REPL: 15,000 names within the line limit", ("repl", SPRINKLER),
             stdin="P(Rain | " + " ".join(f"V{i}" for i in range(15_000)) + ")\n", says="unknown variable 'V0'",
             status=1),
        Case("XML entity bomb (.xmlbif)", ("check", w("lol.xmlbif", _xml_bomb())),
             says="limit on input amplification factor"),
    ]
    return cases


def _alias_bomb() -> str:
    lines = ["a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for previous, name in zip("abcdefgh", "bcdefghi"):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{previous}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def _big_table(n: int) -> str:
    return (f"variables:\n  A: {{range: [1, {n}]}}\ndecomposition: [P(A)]\nforms:\n"
            f"  P(A): {{table: [{', '.join(['1e-6'] * n)}]}}\n")


def _gzip_bomb(megabytes: int) -> bytes:
    return gzip.compress(b"\0" * (1 << 20), 9) * megabytes  # one member per inflated megabyte


def _fifo(folder: Path) -> str:
    path = folder / "pipe.csv"
    if not path.exists():
        os.mkfifo(path)
    return path.name


def _loop(folder: Path) -> str:
    for a, b in (("loop1.csv", "loop2.csv"), ("loop2.csv", "loop1.csv")):
        if not (folder / a).is_symlink():
            (folder / a).symlink_to(folder / b)
    return "loop1.csv"


def _xml_bomb() -> str:
    entities = ['<!ENTITY lol "lol">'] + [
        f'<!ENTITY lol{i} "' + f"&lol{'' if i == 1 else i - 1};" * 10 + '">' for i in range(1, 10)]
    return ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n' + "\n".join(entities) + "\n]>\n"
            '<BIF VERSION="0.3"><NETWORK><NAME>&lol9;</NAME>\n'
            '<VARIABLE TYPE="nature"><NAME>A</NAME><OUTCOME>x</OUTCOME><OUTCOME>y</OUTCOME></VARIABLE>\n'
            "<DEFINITION><FOR>A</FOR><TABLE>0.5 0.5</TABLE></DEFINITION>\n</NETWORK></BIF>\n")
