"""bprog check SPEC: load and validate a spec, print a short summary."""

from __future__ import annotations

import argparse

from ..api import load_any
from . import Command


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="a spec file (YAML), or a network file pgmpy/pyAgrum read (.bif, .xmlbif, .net, .uai, .xdsl)")


def run(args: argparse.Namespace) -> int:
    program = load_any(args.spec, args.files, cache=args.cache)
    print(f"{args.spec}: program {program.name!r} is valid")
    print(f"  {len(program.variables)} variables: " + _short(", ".join(program.variables)))
    print(f"  {len(program.terms)} terms: " + _short(" ".join(t.scope.text() for t in program.terms)))
    if program.questions:
        print(f"  {len(program.questions)} questions: " + ", ".join(program.questions))
    for note in program.notes:  # what the reader did: a time template unrolled, form keys read in their own order
        print(f"  {note}")
    return 0


def _short(text: str, limit: int = 160) -> str:
    return text if len(text) <= limit else text[: limit - 3] + "..."


COMMAND = Command("check", "validate a spec and summarise it", configure, run)
