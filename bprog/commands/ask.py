"""bprog ask SPEC QUESTION [--json]: answer one question."""

from __future__ import annotations

import argparse
import json

from ..format import render
from ..loading import load_any
from . import Command


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="a spec file (YAML), or a network file pgmpy/pyAgrum read (.bif, .xmlbif, .net, .uai, .xdsl)")
    parser.add_argument("question", help="e.g. 'P(Rain | Wet=wet)', or a name from the spec's questions")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--limit", type=int, default=40, help="rows shown at most in the table (default 40)")


def run(args: argparse.Namespace) -> int:
    program = load_any(args.spec, args.files)
    answer = program.ask(args.question)
    if args.json:
        print(json.dumps(answer.to_json()))
    else:
        print(render(answer, args.limit))
    return 0


COMMAND = Command("ask", "answer a question P(Search | Known)", configure, run)
