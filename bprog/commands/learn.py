"""bprog learn SPEC --data CSV [--term TERM] [--out FILE] [--lag K --state ... --action ...]: learn terms from data."""

from __future__ import annotations

import argparse
from functools import partial
import sys
from typing import Sequence

from typing import TYPE_CHECKING

from ..errors import DataError
from ..files import FilePolicy
from ..outputs import atomic_write, output_target
from ..scale.commands import add_parallel_arguments
from . import Command

if TYPE_CHECKING:
    from ..learn import Lag, Learning
    from ..progress import Progress


def add_lag_arguments(parser: argparse.ArgumentParser, many: bool = False) -> None:
    group = parser.add_argument_group("time series (lagged records, as in the seed paper's Section III-C)")
    group.add_argument("--lag", type=int, nargs="+" if many else None, metavar="K",
                       help="build (state, action, state K samples later) records first"
                            + (" (several lags: one candidate each)" if many else ""))
    group.add_argument("--state", nargs="+", default=[], metavar="VAR", help="state columns, observed at t and t+K")
    group.add_argument("--action", nargs="+", default=[], metavar="VAR", help="action columns, held over the span")
    group.add_argument("--suffix", default="_next", help="suffix of the later state's columns (default _next)")
    group.add_argument("--segment", help="a column of run numbers: records never span a change")
    group.add_argument("--include-end", action="store_true", help="the action recorded at t+K must match too")


def lag_from_args(args: argparse.Namespace, lag: int | None) -> Lag | None:
    if lag is None:
        if args.state or args.action:
            raise DataError("--state and --action go with --lag K")
        return None
    if not args.state:
        raise DataError("--lag needs --state (the columns observed at t and t+K)")
    from ..learn import Lag  # when the command runs, not when the parser is built

    return Lag(tuple(args.state), tuple(args.action), lag, args.suffix, args.segment, args.include_end)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="a spec file (YAML) with terms to learn")
    parser.add_argument("--rename", action="append", default=[], metavar="OLD=NEW",
                        help="read the data column OLD as the variable NEW (repeatable); a koala log writes dir, prox,"
                             " rot where the map says Dir, Prox, Rot")
    parser.add_argument("--data", required=True, action="append", metavar="CSV",
                        help="a CSV file with a header naming the variables (repeat for several files; a glob "
                             "pattern such as 'logs/*.csv' stands for its files in sorted path order)")
    parser.add_argument("--term", action="append", metavar="TERM",
                        help="learn only this term, e.g. 'P(Rot | Dir)' or a Left variable (repeatable); "
                             "default: the terms declared 'learn' that are not learned yet")
    parser.add_argument("--out", metavar="FILE", help="write the learned spec here (default: standard output)")
    parser.add_argument("--quiet", action="store_true",
                        help="no progress (rows read) on stderr; it is shown only on a terminal anyway")
    add_lag_arguments(parser)
    add_parallel_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from ..api import learning, load_any  # when the command runs, not when the parser is built
    from ..progress import Progress
    from ..scale.commands import learn_data
    from ..roundtrip import spec_text

    if args.out is not None:
        output_target(args.out)  # a target that may not be written is refused before any work
    program = load_any(args.spec, args.files, cache=args.cache)
    session = learning(program, args.term)
    lag = lag_from_args(args, args.lag)
    if lag is not None:
        _refuse_double_lag(session)
    rename = renames(args.rename)
    with Progress("bprog learn", unit="rows read", enabled=False if args.quiet else None) as bar:
        session = learn_data(session, args, lag, partial(learn_file, files=args.files, rename=rename), bar)
    learned = session.finalize()
    text = spec_text(learned, header=f"learned by `bprog learn` from {args.spec} with data {', '.join(args.data)}"
                     + (f" (lag {lag.lag} of {' '.join(lag.state)})" if lag else ""))
    if args.out is None:
        sys.stdout.write(text)
        return 0
    atomic_write(args.out, text)  # a failed write leaves the old file as it was
    for line in summary(session):
        print(line)
    print(f"wrote {args.out}")
    return 0


def learn_file(session: Learning, path: str, lag: Lag | None, files: FilePolicy,
               rename: dict[str, str] | None = None, progress: Progress | None = None) -> Learning:
    """``session`` after the records of one CSV file (read a chunk at a time unless records pair rows)."""
    from ..data import iter_csv, read_csv

    if lag is not None:
        data = read_csv(path, _series_columns(lag), files=files, rename=rename)
        return _counted(session.update(lag.apply(data)), data.rows, progress)
    if any(term.learner.config.lag is not None for term in session.terms):  # pairs must not be cut at chunks
        data = read_csv(path, session.raw_columns(), session.purpose(), files=files, rename=rename)
        return _counted(session.update(data), data.rows, progress)
    for chunk in iter_csv(path, session.raw_columns(), purpose=session.purpose(), files=files, rename=rename):
        session = _counted(session.update(chunk), chunk.rows, progress)
    return session


def _counted(session: Learning, rows: int, progress: Progress | None) -> Learning:
    if progress is not None:
        progress.advance(rows)
    return session


def _series_columns(lag: Lag) -> list[str]:
    return list(lag.state + lag.action) + ([lag.segment] if lag.segment else [])


def _refuse_double_lag(session: Learning) -> None:
    for term in session.terms:
        if term.learner.config.lag is not None:
            raise DataError(f"{term.learner.scope.text()} builds its own lagged records (lagged: in the spec); "
                            "drop --lag, or learn it separately with --term")


def summary(session: Learning) -> Sequence[str]:
    lines = []
    for term in session.terms:
        cells = term.stats.cell_counts
        empty = int((cells == 0).sum())
        lines.append(f"learned {term.learner.scope.text()} ({term.learner.config.describe()}): "
                     f"{term.stats.rows} rows, {cells.size} cells" + (f", {empty} without data" if empty else ""))
    return lines




def renames(pairs: list[str], flag: str = "--rename") -> dict[str, str]:
    """``--rename old=new`` (repeatable): a data column's name in the file -> the variable it holds."""
    out: dict[str, str] = {}
    for pair in pairs:
        old, sep, new = pair.partition("=")
        if not sep or not old or not new:
            raise DataError(f"{flag}: expected OLD=NEW (a column of the file, a variable of the spec), got {pair!r:.60}")
        out[old] = new
    return out

COMMAND = Command("learn", "learn a spec's terms from data (CSV) and write the learned spec", configure, run)
