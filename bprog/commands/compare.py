"""bprog compare SPEC [SPEC ...] --data HELDOUT.csv [--question Q] [--train CSV] [--lag K ...]: score programs;
with --score S, score their structures (decompositions) on the data instead: log-likelihood, BIC, AIC, BDeu."""

from __future__ import annotations

import argparse
import json

from typing import TYPE_CHECKING

from ..files import FilePolicy
from . import Command
from .learn import add_lag_arguments, lag_from_args

if TYPE_CHECKING:
    from ..learn import Lag


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("specs", nargs="+", metavar="SPEC", help="the programs to compare (YAML specs)")
    parser.add_argument("--data", required=True, metavar="CSV", help="the records to score (held-out data)")
    parser.add_argument("--question", metavar="Q",
                        help="score log P(search | known) per record, e.g. 'P(Dir_next Prox_next | Dir Prox Rot)'; "
                             "default: the joint of all variables")
    parser.add_argument("--train", metavar="CSV", help="learn each program from this file first")
    parser.add_argument("--term", action="append", metavar="TERM", help="with --train: learn only this term")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--score", choices=("bic", "bdeu", "aic", "loglik"),
                        help="score each structure on --data, as bprog structure does (maximum-likelihood tables, "
                             "or BDeu), whatever the numbers of its forms; rank by this score")
    parser.add_argument("--ess", type=float, default=1.0, help="with --score: BDeu's equivalent sample size "
                        "(default 1)")
    add_lag_arguments(parser, many=True)


def run(args: argparse.Namespace) -> int:
    from ..api import Comparison, learn, load_any, score  # when the command runs, not when the parser is built

    if args.score:
        return _structures(args)
    scores = []
    for spec in args.specs:
        for k in args.lag or [None]:
            lag = lag_from_args(args, k)
            program = load_any(spec, args.files, cache=args.cache)
            if args.train:
                program = learn(program, _records(args.train, lag, args.files), args.term)
            name = spec + (f" lag={k}" if k is not None else "")
            scores.append(score(program, _records(args.data, lag, args.files), args.question, name))
    comparison = Comparison(tuple(scores))
    print(json.dumps(comparison.to_json()) if args.json else comparison.table())
    return 0


def _structures(args: argparse.Namespace) -> int:
    from ..api import load_any  # when the command runs, not when the parser is built
    from ..errors import DataError
    from ..learn.structure.ranking import Ranking, structure_score

    for flag, given in (("--question", args.question), ("--train", args.train), ("--term", args.term)):
        if given:
            raise DataError(f"--score scores each structure on --data whatever its numbers: drop {flag}")
    scores = {}
    for spec in args.specs:
        program = load_any(spec, args.files, cache=args.cache)
        for k in args.lag or [None]:
            records = _records(args.data, lag_from_args(args, k), args.files)
            scores[spec + (f" lag={k}" if k is not None else "")] = structure_score(program, records, args.ess)
    ranking = Ranking(scores, args.score)
    print(json.dumps(ranking.to_json()) if args.json else ranking.table())
    return 0


def _records(path: str, lag: Lag | None, files: FilePolicy):
    from ..data import read_csv

    data = read_csv(path, files=files)
    return lag.apply(data) if lag is not None else data


COMMAND = Command("compare", "score programs on held-out data: log-likelihood and BIC", configure, run)
