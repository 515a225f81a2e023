"""``koala convert`` and ``koala view``, and the recorder ``koala run`` and ``koala sim`` write with ``--out``.

    koala convert run.csv run.mcap [--arena NAME]    a CSV log to an MCAP recording (and back: run.mcap run.csv)
    koala view RUN.mcap|RUN.csv -o run.html [--arena NAME]   a self-contained replay page

``--out`` chooses by suffix: ``.mcap`` an MCAP recording (the ``robotics`` extra; checked before any work),
anything else the CSV log. A file that cannot be read as a run (missing, empty, cut short, not CSV or MCAP,
not koala's) is one line and exit status 2, and nothing is written: the output is written whole, then
renamed over its name.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import bprog
from bprog.cli import add_file_options, file_policy
from bprog.outputs import open_stream, output_target

from koala.errors import CommandLineError
from koala.recording import CsvRecorder, Run
from koala.run_file import csv_text, kind_of, read_run
from koala.sim import Arena


def add_recording_commands(sub: argparse._SubParsersAction) -> None:
    convert = sub.add_parser("convert", help="a CSV log to an MCAP recording, or back (the suffixes choose)")
    convert.add_argument("input", help="run.csv or run.mcap")
    convert.add_argument("output", help="run.mcap or run.csv (written whole, then renamed)")
    _add_arena(convert)
    add_file_options(convert, debug=False)
    view = sub.add_parser("view", help="a replay page of a run: one HTML file, no network needed")
    view.add_argument("run", help="run.mcap or run.csv")
    view.add_argument("-o", "--out", required=True, help="the page to write, e.g. run.html")
    _add_arena(view)
    view.add_argument("--title", help="the page's title (default: the run's file name)")
    add_file_options(view, debug=False)


def _add_arena(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--arena", metavar="NAME",
                        help="the arena a CSV log ran in (single_wall, box_room, ball_room, lamp_room): a CSV log "
                             "does not say; an MCAP recording holds its own")


def check_out(path: str | None) -> None:
    """Before any work: an ``.mcap`` output needs the ``robotics`` extra."""
    if path is not None and Path(path).suffix.lower() == ".mcap":
        from koala.mcap_log import require_mcap

        require_mcap()


def open_recorder(path: str, arena: Arena | None = None, policy: object = None):
    """The recorder ``--out`` names: an MCAP recording (with the arena, and the belief and decision of a policy
    that explains itself) for ``.mcap``, else the CSV log. The target is checked by bprog's writer first (a
    folder, '', a file under /proc: one line); both write a device or a FIFO in place, never replacing it."""
    output_target(path)
    if Path(path).suffix.lower() != ".mcap":
        return CsvRecorder(path, opener=open_stream)
    from koala.mcap_log import McapRecorder

    explain = getattr(policy, "explanation", None)
    if explain is not None:
        policy.explaining = True  # type: ignore[attr-defined]
    return McapRecorder(path, arena, explain)


def _arena(args: argparse.Namespace, run: Run) -> Arena | None:
    if args.arena is None:
        return None
    if run.arena is not None:
        raise CommandLineError(f"--arena: {run.source} holds its own arena; --arena is for a CSV log")
    from koala.experiment.trials import arena_named

    return arena_named(args.arena)


def _convert(args: argparse.Namespace) -> int:
    kinds = {kind_of(args.input), kind_of(args.output)}
    if ".mcap" in kinds:
        check_out("run.mcap")
    run = read_run(args.input, file_policy(args))
    arena = _arena(args, run)
    if kind_of(args.output) == ".mcap":
        from koala.mcap_log import mcap_bytes

        bprog.atomic_write(args.output, mcap_bytes(run, arena))
    else:
        bprog.atomic_write(args.output, csv_text(run))
    _note_unclosed(args.command, run)
    print(f"{len(run)} steps: {args.input} -> {args.output}")
    return 0


def _view(args: argparse.Namespace) -> int:
    from koala.view import page

    if kind_of(args.run) == ".mcap":
        check_out(args.run)
    run = read_run(args.run, file_policy(args))
    text = page(run, _arena(args, run), title=args.title)
    bprog.atomic_write(args.out, text)
    _note_unclosed(args.command, run)
    print(f"{len(run)} steps -> {args.out}")
    return 0


def _note_unclosed(command: str, run: Run) -> None:
    if not run.closed:
        print(f"koala {command}: {run.source} was not closed (the run was stopped before its end); "
              f"its {len(run)} complete steps were read", file=sys.stderr)


COMMANDS = {"convert": _convert, "view": _view}
