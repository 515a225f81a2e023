"""bprog draw SPEC -o FILE.svg|FILE.png: the decomposition as a graph (see :mod:`bprog.graph`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import BprogError
from ..outputs import atomic_write, output_target
from ..plot import require_matplotlib
from . import Command

FORMATS = (".svg", ".png")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="a spec file (YAML), or a network file pgmpy/pyAgrum read "
                                     "(.bif, .xmlbif, .net, ...)")
    parser.add_argument("-o", "--out", required=True, metavar="FILE",
                        help="the picture to write: FILE.svg (no extra needed) or FILE.png (extra bprog[figures])")


def picture_format(path: str, what: str, png_needs_matplotlib: bool = True) -> str:
    """The suffix of a picture to write (.svg or .png), checked before any work: format, folder, extra."""
    output_target(path)  # a folder, a missing folder, a file under /proc: refused here
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise BprogError(f"{path}: unknown picture format {suffix or '(none)'!r}; valid: {', '.join(FORMATS)}")
    if suffix == ".png" and png_needs_matplotlib:
        require_matplotlib(f"{what} FILE.png")
    return suffix


def run(args: argparse.Namespace) -> int:
    out = Path(args.out)
    suffix = picture_format(args.out, "bprog draw")
    from ..api import load_any  # when the command runs, not when the parser is built
    from ..drawing import program_picture

    program = load_any(args.spec, args.files, cache=args.cache)
    picture = program_picture(program, suffix)
    atomic_write(out, picture)
    print(f"wrote {args.out}: {_count(len(program.variables), 'variable')}, {_count(len(program.terms), 'term')}")
    return 0


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" + ("" if n == 1 else "s")


COMMAND = Command("draw", "draw a program's decomposition as a graph (SVG or PNG)", configure, run)
