"""The command line's side of scale-out: the arguments ``bprog ask`` and ``bprog learn`` add, and what they run."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ..engine.budget import parse_memory
from ..errors import BprogError
from ..outputs import output_target
from .options import add_executor_arguments, where_from_args

if TYPE_CHECKING:
    from ..learn import Lag, Learning
    from ..progress import Progress
    from .learn import FileReader


def add_batch_arguments(parser: argparse.ArgumentParser) -> None:
    """``--batch EVIDENCE.csv --out ANSWERS.csv [--keep-columns] [--workers N | --scheduler ADDRESS]``."""
    group = parser.add_argument_group("answering an evidence file (one row per question)")
    group.add_argument("--batch", metavar="EVIDENCE.csv",
                       help="answer every row of this CSV file (one column per Known variable)")
    group.add_argument("--out", metavar="ANSWERS.csv", help="with --batch: where the answers go")
    group.add_argument("--keep-columns", action="store_true", help="with --batch: echo the Known columns first")
    group.add_argument("--quiet", action="store_true",
                       help="with --batch: no progress (rows answered) on stderr; it is shown only on a terminal anyway")
    add_executor_arguments(group)


def ask_batch(args: argparse.Namespace) -> int | None:
    """Run ``bprog ask ... --batch``; None when the command was not given ``--batch``."""
    if args.batch is None:
        if args.out or args.keep_columns or args.quiet or args.workers is not None or args.scheduler is not None \
                or args.connect_timeout is not None:
            raise BprogError("--out, --keep-columns, --quiet, --workers, --scheduler and --connect-timeout go with "
                             "--batch EVIDENCE.csv")
        return None
    if args.out is None:
        raise BprogError("--batch needs --out ANSWERS.csv")
    if args.best or args.method != "exact" or args.json:
        raise BprogError("--batch answers exactly, one row of probabilities per evidence row: "
                         "it takes no --best, --method or --json")
    memory = parse_memory(args.memory) if args.memory is not None else None
    output_target(args.out)  # a target that may not be written is refused before any work
    where_from_args(args)  # checked before the spec is read and anything starts
    from ..api import asked_text, load_any  # when the command runs, not when the parser is built
    from ..progress import Progress
    from .batch import answer_file, batch_task
    from .executors import executor_from_args

    program = load_any(args.spec, args.files, memory=memory, cache=args.cache)
    task = batch_task(program, args.spec, asked_text(program, args.question), memory, args.keep_columns)
    with executor_from_args(args) as where, \
            Progress("bprog ask --batch", unit="rows answered", enabled=False if args.quiet else None) as bar:
        rows = answer_file(program, task, args.batch, args.out, where, progress=bar)
    print(f"answered {rows} rows -> {args.out}")
    return 0


def add_parallel_arguments(parser: argparse.ArgumentParser) -> None:
    """``[--workers N | --scheduler ADDRESS]`` for learning from many files."""
    add_executor_arguments(parser.add_argument_group("learning from many files in parallel"))


def learn_data(session: Learning, args: argparse.Namespace, lag: Lag | None, read: FileReader,
               progress: Progress | None = None) -> Learning:
    """``session`` after every ``--data`` file (a glob stands for its matches, sorted): serially in this process
    with ``--workers 1`` (or one file and no executor asked for), else on local workers or the cluster.

    ``progress`` is handed to ``read`` (as ``progress=``) in the serial case, where rows are counted as read;
    workers report nothing (their progress could not reach this terminal)."""
    from .executors import executor_from_args
    from .learn import expand_data, learn_files

    files = expand_data(args.data)
    asked = where_from_args(args)
    if asked.scheduler is None and (asked.workers == 1 or (asked.workers is None and len(files) == 1)):
        for path in files:
            session = read(session, path, lag, progress=progress)
        return session
    with executor_from_args(args) as where:
        return learn_files(session, args.spec, args.term, files, lag, read, where)
