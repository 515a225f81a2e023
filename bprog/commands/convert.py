"""bprog convert NETWORK [--out SPEC.yaml]: write a network file as an ordinary bprog spec."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import BprogError
from ..outputs import atomic_write, output_target
from . import Command


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("network", help="a network file (.bif, .bifxml, .xmlbif, .net, .uai, .dsl, .xdsl, "
                                        "optionally .gz) or a spec")
    parser.add_argument("--out", help="the spec file to write (default: print it)")


def run(args: argparse.Namespace) -> int:
    from ..api import load_any  # when the command runs, not when the parser is built
    from ..writing import dump_spec

    if args.out is not None:
        output_target(args.out)  # a target that may not be written is refused before any work
    program = load_any(args.network, args.files, cache=args.cache)
    from ..interop.networks import invalid_names  # after loading: the interop layer is needed anyway

    bad = invalid_names(program)
    if bad:
        shown = ", ".join(repr(n) for n in bad[:5]) + (f" and {len(bad) - 5} more" if len(bad) > 5 else "")
        raise BprogError(f"{args.network}: a spec names variables with letters, digits and _ only; "
                         f"cannot write {shown}")
    text = dump_spec(program, header=f"converted from {Path(args.network).name} by bprog convert")
    if args.out is None:
        sys.stdout.write(text)
        return 0
    atomic_write(args.out, text)
    print(f"{args.out}: {len(program.variables)} variables, {len(program.terms)} terms", file=sys.stderr)
    return 0


COMMAND = Command("convert", "write a network file (BIF, XMLBIF, NET, UAI, DSL, XDSL) as a bprog spec",
                  configure, run)
