"""bprog repl [SPEC ...]: ask questions interactively (or from a piped script)."""

from __future__ import annotations

import argparse
import sys
from functools import partial

from ..engine.budget import parse_memory
from . import Command


def configure(parser: argparse.ArgumentParser) -> None:
    from ..repl import DEFAULT_LIMIT, DEFAULT_SEED  # the REPL is imported only when its command is built

    parser.add_argument("specs", nargs="*", metavar="SPEC", help="spec files to load; the first is current")
    parser.add_argument("--json", action="store_true", help="print each answer as one JSON object (as ask --json)")
    parser.add_argument("--limit", type=int, default=DEFAULT_LIMIT,
                        help=f"rows shown at most in a table (default {DEFAULT_LIMIT})")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED,
                        help=f"seed of the generator used by draw (default {DEFAULT_SEED}, so scripts repeat)")
    parser.add_argument("--memory", default=None, metavar="SIZE",
                        help="memory budget of every question, e.g. 512M or 4G (default 2G); over it is refused")
    parser.add_argument("--echo", action="store_true",
                        help="when reading a script, print each command after the prompt (for transcripts)")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..api import load_any
    from ..repl import Options, ReplError, Session, Streams, default_table, start

    if args.limit < 1:
        raise ReplError(f"--limit must be at least 1, got {args.limit}")
    options = Options(json=args.json, limit=args.limit, echo=args.echo)
    memory = parse_memory(args.memory) if args.memory is not None else None
    loader = load_any if args.cache else partial(load_any, cache=False)  # --no-cache: every spec the session loads
    session = Session(options=options, rng=np.random.default_rng(args.seed), files=args.files, memory=memory,
                      loader=loader)
    return start(session, args.specs, default_table(), sys.stdin, Streams(sys.stdout, sys.stderr))


COMMAND = Command("repl", "ask questions interactively (reads a script when stdin is not a terminal)", configure, run)
